/*
 * The online estimate: envelope tables against analytic parameter fields,
 * every malformed block, the query outside, and the refinement's budget.
 */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include "granflow/granflow.h"

enum { NG = 5, NP = 4 };
static const float GAM[NG] = { 1.0f, 1.5f, 2.0f, 2.5f, 3.0f };
static const float PER[NP] = { 4.0f, 6.0f, 8.0f, 10.0f };
static const uint32_t LOG_MASK = 1u << GF_ENV_P0 | 1u << GF_ENV_ETA0 | 1u << GF_ENV_DIFF | 1u << GF_ENV_CYCLES_LR |
                                 1u << GF_ENV_CYCLES_TB;

/* A smooth field per quantity: quadratic in each axis (in log for the log
 * quantities), so that the second differences are exact and the error
 * estimate of the query is the error itself; and a non-polynomial one. */
static double field(int q, double g, double p, int smooth)
{
    if (smooth) return 2.0 + sin(0.9 * g + 0.1 * q) * cos(0.2 * p);
    const double base = 0.3 + 0.1 * q;
    const double v = base + 0.2 * g + 0.05 * g * g + 0.01 * p + 0.002 * p * p + 0.01 * g * p;
    return (LOG_MASK >> q & 1u) ? exp(v) : v;
}

static void *make_table(size_t *n, int smooth, uint32_t log_mask)
{
    gf_env_node nodes[NG * NP];
    for (int p = 0; p < NP; ++p)
        for (int g = 0; g < NG; ++g) {
            gf_env_node *o = &nodes[g + NG * p];
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                o->value[q] = (float)field(q, GAM[g], PER[p], smooth);
                o->sigma[q] = 0.01f * (float)(1 + q);
            }
            o->censored = (g == NG - 1 && p == 0) ? 1u << GF_ENV_CYCLES_LR : 0u;
        }
    *n = gf_env_table_bytes(NG, NP);
    ck_assert_uint_gt(*n, 0);
    void *b = malloc(*n);
    ck_assert_int_eq(gf_env_table_write(b, *n, NG, GAM, NP, PER, nodes, log_mask, 42u), GF_OK);
    return b;
}

START_TEST(test_nodes_exact)
{
    size_t n;
    void *b = make_table(&n, 1, LOG_MASK);
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, b, n, NULL), GF_OK);
    ck_assert_int_eq(t.ng, NG);
    ck_assert(t.scene_id == 42u);
    for (int p = 0; p < NP; ++p)
        for (int g = 0; g < NG; ++g) {
            gf_env_estimate e;
            ck_assert_int_eq(gf_env_query(&t, GAM[g], PER[p], &e), GF_OK);
            ck_assert(e.inside);
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                ck_assert_msg(e.value[q] == (float)field(q, GAM[g], PER[p], 1), "node %d,%d q %d: %.9g", g, p, q,
                              e.value[q]);
                ck_assert(e.sigma[q] == 0.01f * (float)(1 + q));   /* no interpolation error at a node */
                ck_assert(e.interp_err[q] == 0.0f);
            }
        }
    free(b);
}
END_TEST

/* Between the nodes: a field quadratic in each axis, with curvatures of one
 * sign, has second differences h^2 f'' exactly, so the reported
 * interpolation error is the true error of the bilinear read (which is
 * exact for the cross term g p), up to float rounding and, for the log
 * quantities, the second order of exp (relative 1e-4 here). */
START_TEST(test_between_nodes)
{
    size_t n;
    void *b = make_table(&n, 0, LOG_MASK);
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, b, n, NULL), GF_OK);
    double worst_rel = 0.0, worst_est = 0.0;
    for (int a = 0; a <= 40; ++a)
        for (int c = 0; c <= 30; ++c) {
            const float g = 1.0f + 2.0f * a / 40.0f, p = 4.0f + 6.0f * c / 30.0f;
            gf_env_estimate e;
            ck_assert_int_eq(gf_env_query(&t, g, p, &e), GF_OK);
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                const double f = field(q, g, p, 0), err = fabs(e.value[q] - f);
                if (err / fabs(f) > worst_rel) worst_rel = err / fabs(f);
                /* the estimate matches the error (tolerance: float rounding) */
                const double d = fabs(err - e.interp_err[q]);
                if (d / fabs(f) > worst_est) worst_est = d / fabs(f);
                ck_assert(e.sigma[q] >= e.interp_err[q]);
            }
        }
    ck_assert_msg(worst_est < 1e-4, "error estimate off by %g (relative)", worst_est);
    ck_assert_msg(worst_rel > 1e-4, "the field is not curved enough to test (%g)", worst_rel);
    ck_assert_msg(worst_rel < 0.01, "bilinear error %g", worst_rel);
    free(b);
}
END_TEST

/* A non-polynomial field: the error stays within the reported uncertainty
 * (stated: within 1.5 times the estimate plus 1e-3 of the value). */
START_TEST(test_smooth_field_within_estimate)
{
    size_t n;
    void *b = make_table(&n, 1, 0u);
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, b, n, NULL), GF_OK);
    int over = 0, total = 0;
    for (int a = 0; a <= 40; ++a)
        for (int c = 0; c <= 30; ++c) {
            const float g = 1.0f + 2.0f * a / 40.0f, p = 4.0f + 6.0f * c / 30.0f;
            gf_env_estimate e;
            ck_assert_int_eq(gf_env_query(&t, g, p, &e), GF_OK);
            for (int q = 0; q < GF_ENV_NQ; ++q, ++total) {
                const double f = field(q, g, p, 1);
                if (fabs(e.value[q] - f) > 1.5 * e.interp_err[q] + 1e-3 * fabs(f)) over++;
            }
        }
    ck_assert_msg(over == 0, "%d of %d values outside 1.5 x the estimate", over, total);
    free(b);
}
END_TEST

START_TEST(test_outside_and_censor)
{
    size_t n;
    void *b = make_table(&n, 1, LOG_MASK);
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, b, n, NULL), GF_OK);
    gf_env_estimate e, edge;
    ck_assert_int_eq(gf_env_query(&t, 3.5f, 7.0f, &e), GF_ERR_RANGE);
    ck_assert(!e.inside && e.gamma == 3.0f && e.period == 7.0f);
    ck_assert_int_eq(gf_env_query(&t, 3.0f, 7.0f, &edge), GF_OK);
    for (int q = 0; q < GF_ENV_NQ; ++q) ck_assert(e.value[q] == edge.value[q]);   /* clamped, not extrapolated */
    ck_assert_int_eq(gf_env_query(&t, 2.0f, 2.0f, &e), GF_ERR_RANGE);
    ck_assert(e.period == 4.0f);
    ck_assert_int_eq(gf_env_query(&t, NAN, 7.0f, &e), GF_ERR_NANINF);
    ck_assert_int_eq(gf_env_query(&t, 2.0f, INFINITY, &e), GF_ERR_NANINF);
    ck_assert_int_eq(gf_env_query(NULL, 2.0f, 7.0f, &e), GF_ERR_ARG);
    /* the corner (3, 4) holds a lower bound of cycles_lr: cells touching it say so */
    ck_assert_int_eq(gf_env_query(&t, 2.9f, 4.5f, &e), GF_OK);
    ck_assert(e.censored & (1u << GF_ENV_CYCLES_LR));
    ck_assert_int_eq(gf_env_query(&t, 1.2f, 9.0f, &e), GF_OK);
    ck_assert(e.censored == 0);
    free(b);
}
END_TEST

static uint64_t fnv(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}
static void reseal(unsigned char *b, size_t n) { uint64_t h = fnv(b, n - 8); memcpy(b + n - 8, &h, 8); }

static void expect_format(const void *b, size_t n, const char *want, const char *what)
{
    gf_env_table t;
    const char *why = NULL;
    gf_status st = gf_env_table_open(&t, b, n, &why);
    ck_assert_msg(st == GF_ERR_FORMAT, "%s: status %s", what, gf_status_str(st));
    ck_assert_msg(why && strstr(why, want), "%s: reason '%s', expected '%s'", what, why ? why : "(none)", want);
}

START_TEST(test_malformed_blocks)
{
    size_t n;
    unsigned char *b = make_table(&n, 1, LOG_MASK), *c = malloc(n + 16);
    memcpy(c, b, n);
    c[n / 2] ^= 0x10;
    expect_format(c, n, "checksum", "a flipped byte");
    expect_format(b, n - 1, "truncated", "one byte short");
    expect_format(b, 70, "truncated", "cut after the header");
    expect_format(b, 30, "shorter", "less than a header");
    memcpy(c, b, n);
    memset(c + n, 0, 16);
    expect_format(c, n + 16, "extended", "bytes after the table");
    memcpy(c, b, n);
    uint32_t v = GF_ENV_VERSION + 1;
    memcpy(c + 8, &v, 4);
    reseal(c, n);
    expect_format(c, n, "version", "another version");
    memcpy(c, b, n);
    c[0] = 'X';
    expect_format(c, n, "magic", "another magic");
    memcpy(c, b, n);
    uint32_t e = 0x04030201u;
    memcpy(c + 12, &e, 4);
    expect_format(c, n, "byte order", "the other byte order");
    memcpy(c, b, n);
    float bad = NAN;
    memcpy(c + 48 + 4 * (NG + NP) + 8, &bad, 4);   /* node 0, quantity 2 */
    reseal(c, n);
    expect_format(c, n, "not finite", "a NaN value");
    memcpy(c, b, n);
    float g1 = 0.5f;
    memcpy(c + 48 + 4, &g1, 4);   /* Gamma node 1 below node 0 */
    reseal(c, n);
    expect_format(c, n, "ascending", "Gamma nodes out of order");
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, NULL, n, NULL), GF_ERR_ARG);
    /* the writer refuses what the reader would */
    gf_env_node nodes[NG * NP];
    memset(nodes, 0, sizeof nodes);
    for (int k = 0; k < NG * NP; ++k)
        for (int q = 0; q < GF_ENV_NQ; ++q) nodes[k].value[q] = 1.0f;
    float per_bad[NP] = { 4.0f, 4.0f, 8.0f, 10.0f };
    ck_assert_int_eq(gf_env_table_write(c, n, NG, GAM, NP, per_bad, nodes, 0u, 0u), GF_ERR_ARG);
    ck_assert_int_eq(gf_env_table_write(c, n - 1, NG, GAM, NP, PER, nodes, 0u, 0u), GF_ERR_CAPACITY);
    nodes[3].sigma[1] = INFINITY;
    ck_assert_int_eq(gf_env_table_write(c, n, NG, GAM, NP, PER, nodes, 0u, 0u), GF_ERR_NANINF);
    nodes[3].sigma[1] = 0.0f;
    nodes[5].value[GF_ENV_ETA0] = -1.0f;
    ck_assert_int_eq(gf_env_table_write(c, n, NG, GAM, NP, PER, nodes, 1u << GF_ENV_ETA0, 0u), GF_ERR_ARG);
    ck_assert_uint_eq(gf_env_table_bytes(1, 4), 0);
    free(b);
    free(c);
}
END_TEST

#if GF_HAVE_HYDRO && GF_HAVE_MIX
/* A small model of a shaken bed (plain scheme, 16 x 24 cells), the
 * estimate of vshake-2000-hydro's calibration. */
static gf_refine_config small_refine(int tracers, int periods)
{
    gf_hydro_config m = gf_hydro_default_config();
    m.nx = 16; m.nz = 24; m.width = 50.0; m.height = 75.0;
    m.drive = GF_DRIVE_VERTICAL;
    m.phase = -0.5 * 3.14159265358979323846;
    m.walls_in_lab = 1;
    m.eta_max = 1e4;
    m.cfl = 0.5;
    for (int w = 0; w < 4; ++w) m.wall[w] = GF_HYDRO_NAVIER;
    gf_refine_config c = gf_refine_default_config(&m);
    c.fill_height = 39.8f;
    c.fill_phi = 0.8f;
    c.settle_periods = 1;
    c.frames = 8;
    c.tracers = tracers;
    c.max_periods = periods;
    c.steps_per_period = 40;
    c.noise = 0;
    return c;
}

static gf_env_estimate vshake_estimate(float gamma)
{
    gf_env_estimate e;
    memset(&e, 0, sizeof e);
    e.gamma = gamma; e.period = 7.0f; e.inside = 1;
    e.value[GF_ENV_P0] = 1.01957f; e.value[GF_ENV_RHO_C] = 0.847511f; e.value[GF_ENV_C] = 0.141786f;
    e.value[GF_ENV_ETA0] = 2.81373f; e.value[GF_ENV_SLIP] = 2.75512f; e.value[GF_ENV_DIFF] = 0.01f;
    return e;
}

typedef struct refine_run { gf_refine_status st; long ticks, worst_tick; float x0, y0; } refine_run;

static refine_run run_refine(const gf_refine_config *c, const gf_env_estimate *e, long budget)
{
    refine_run out;
    memset(&out, 0, sizeof out);
    const size_t n = gf_refine_bytes(c);
    ck_assert_uint_gt(n, 0);
    void *buf = malloc(n);
    gf_refiner *r;
    ck_assert_int_eq(gf_refine_init(&r, c, e, buf, n), GF_OK);
    gf_status st;
    do {
        st = gf_refine_tick(r, budget, &out.st);
        ck_assert_msg(st == GF_OK || st == GF_ERR_BUDGET, "tick %ld: %s", out.ticks, gf_status_str(st));
        ck_assert_msg(out.st.work_tick <= budget, "tick %ld spent %ld of %ld", out.ticks, out.st.work_tick, budget);
        ck_assert_msg(out.st.work_tick > 0 || st == GF_OK, "tick %ld made no progress (next %ld)", out.ticks,
                      out.st.next_work);
        if (out.st.work_tick > out.worst_tick) out.worst_tick = out.st.work_tick;
        out.ticks++;
    } while (st == GF_ERR_BUDGET && out.ticks < 2000000);
    ck_assert_int_eq(st, GF_OK);
    ck_assert_int_eq(out.st.phase, GF_REFINE_DONE);
    free(buf);
    return out;
}

/* Every tick within its budget, whatever the budget, and the same result
 * for two budgets (the work is the same pieces, in the same order; noise
 * off, so tracer chunks do not change the draws). */
START_TEST(test_refine_budget)
{
    gf_refine_config c = small_refine(400, 6);
    gf_env_estimate e = vshake_estimate(2.0f);
    refine_run a = run_refine(&c, &e, 500000), b = run_refine(&c, &e, 20000000);
    ck_assert_int_gt(a.ticks, b.ticks);
    ck_assert_int_eq(a.st.periods_mixed, 6);
    ck_assert(a.st.lacey_lr == b.st.lacey_lr && a.st.lacey_tb == b.st.lacey_tb);
    ck_assert(a.st.cycles_lr == b.st.cycles_lr && a.st.cycles_tb == b.st.cycles_tb);
    ck_assert(a.st.model_time == b.st.model_time);
    /* the same pieces but for the tracers' steps, cut into more chunks by
     * the smaller budget: each chunk pays the step's blend (a unit a cell),
     * at most one more chunk a tick */
    ck_assert_int_ge(a.st.work_total, b.st.work_total);
    ck_assert_int_le(a.st.work_total - b.st.work_total, a.ticks * 16L * 24L);
    /* a budget below the next piece makes no progress and says what it needs */
    const size_t n = gf_refine_bytes(&c);
    void *buf = malloc(n);
    gf_refiner *r;
    gf_refine_status s;
    ck_assert_int_eq(gf_refine_init(&r, &c, &e, buf, n), GF_OK);
    ck_assert_int_eq(gf_refine_tick(r, 10, &s), GF_ERR_BUDGET);
    ck_assert_int_eq(s.work_tick, 0);
    ck_assert_int_gt(s.next_work, 10);
    ck_assert_int_eq(gf_refine_tick(r, -1, &s), GF_ERR_ARG);
    free(buf);
}
END_TEST

/* The smallest budget that never stalls (gf_refine_status.min_budget, the
 * largest piece) carries a refinement through, with RKL2 super-steps cut
 * between their stages, to the same result as one huge budget; the plain
 * scheme likewise. Every tick within its budget and making progress
 * (run_refine). */
START_TEST(test_refine_min_budget)
{
    for (int scheme = 0; scheme < 2; ++scheme) {
        gf_refine_config c = small_refine(400, 2);
        c.model.viscous_scheme = scheme ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
        gf_env_estimate e = vshake_estimate(2.0f);
        const size_t n = gf_refine_bytes(&c);
        void *buf = malloc(n);
        gf_refiner *r;
        gf_refine_status s;
        ck_assert_int_eq(gf_refine_init(&r, &c, &e, buf, n), GF_OK);
        ck_assert_int_eq(gf_refine_tick(r, 0, &s), GF_ERR_BUDGET);
        ck_assert_int_eq(s.work_tick, 0);
        const long cells = 16 * 24;
        ck_assert_int_ge(s.min_budget, 10 * cells);   /* at least the build's finish */
        ck_assert_int_ge(s.min_budget, s.next_work);
        free(buf);
        refine_run a = run_refine(&c, &e, s.min_budget), b = run_refine(&c, &e, 1L << 40);
        ck_assert_int_gt(a.ticks, 10 * b.ticks);
        ck_assert_int_le(a.worst_tick, s.min_budget);
        ck_assert(a.st.lacey_lr == b.st.lacey_lr && a.st.lacey_tb == b.st.lacey_tb);
        ck_assert(a.st.model_time == b.st.model_time);
        ck_assert_int_eq(a.st.periods_mixed, b.st.periods_mixed);
    }
}
END_TEST

/* A bed not driven (Gamma 0) barely flows: without noise the indices stay
 * at their start (which is not 0: sample cells across the colours'
 * boundary are partly mixed); a driven one mixes top and bottom well
 * beyond its start within the periods followed. */
START_TEST(test_refine_physics)
{
    gf_refine_config c = small_refine(1000, 30);
    c.settle_periods = 2;
    gf_env_estimate rest = vshake_estimate(0.0f);
    refine_run a = run_refine(&c, &rest, 1L << 40);
    ck_assert_msg(fabsf(a.st.lacey_lr - a.st.lacey0_lr) < 0.05f && fabsf(a.st.lacey_tb - a.st.lacey0_tb) < 0.05f,
                  "a bed at rest mixed: left/right %g -> %g, top/bottom %g -> %g", a.st.lacey0_lr, a.st.lacey_lr,
                  a.st.lacey0_tb, a.st.lacey_tb);
    ck_assert(a.st.cycles_lr < 0.0f && a.st.cycles_tb < 0.0f);
    gf_env_estimate drv = vshake_estimate(2.0f);
    refine_run b = run_refine(&c, &drv, 1L << 40);
    ck_assert_msg(b.st.lacey_tb > b.st.lacey0_tb + 0.1f, "driven bed: top/bottom %g from %g", b.st.lacey_tb,
                  b.st.lacey0_tb);
}
END_TEST

START_TEST(test_refine_bad_input)
{
    gf_refine_config c = small_refine(400, 3);
    gf_env_estimate e = vshake_estimate(2.0f);
    const size_t n = gf_refine_bytes(&c);
    void *buf = malloc(n);
    gf_refiner *r;
    ck_assert_int_eq(gf_refine_init(&r, &c, &e, buf, n / 2), GF_ERR_CAPACITY);
    gf_refine_config bad = c;
    bad.tracers = 10;
    ck_assert_uint_eq(gf_refine_bytes(&bad), 0);
    ck_assert_int_eq(gf_refine_init(&r, &bad, &e, buf, n), GF_ERR_ARG);
    bad = c;
    bad.fill_height = 1000.0f;   /* above the domain */
    ck_assert_int_eq(gf_refine_init(&r, &bad, &e, buf, n), GF_ERR_ARG);
    gf_env_estimate eb = e;
    eb.value[GF_ENV_ETA0] = NAN;
    ck_assert_int_eq(gf_refine_init(&r, &c, &eb, buf, n), GF_ERR_ARG);
    eb = e;
    eb.value[GF_ENV_RHO_C] = 2.0f;   /* the model refuses rho_c > 1 */
    ck_assert_int_eq(gf_refine_init(&r, &c, &eb, buf, n), GF_ERR_ARG);
    ck_assert_int_eq(gf_refine_tick(NULL, 10, NULL), GF_ERR_ARG);
    free(buf);
}
END_TEST
#endif

int main(void)
{
    Suite *su = suite_create("online");
    TCase *tc = tcase_create("table");
    tcase_add_test(tc, test_nodes_exact);
    tcase_add_test(tc, test_between_nodes);
    tcase_add_test(tc, test_smooth_field_within_estimate);
    tcase_add_test(tc, test_outside_and_censor);
    tcase_add_test(tc, test_malformed_blocks);
    tcase_set_timeout(tc, 60);
    suite_add_tcase(su, tc);
#if GF_HAVE_HYDRO && GF_HAVE_MIX
    TCase *rf = tcase_create("refine");
    tcase_set_timeout(rf, 300);
    tcase_add_test(rf, test_refine_budget);
    tcase_add_test(rf, test_refine_min_budget);
    tcase_add_test(rf, test_refine_physics);
    tcase_add_test(rf, test_refine_bad_input);
    suite_add_tcase(su, rf);
#endif
    SRunner *sr = srunner_create(su);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
