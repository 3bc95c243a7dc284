/*
 * The online estimate: envelope tables against analytic parameter fields,
 * every malformed block, the query outside, and the refinement's budget.
 */
#include <check.h>
#include "check_main.h"
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include "granflow/granflow.h"
#include "builders.h"
#include "test_rng.h"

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
    ck_assert_int_eq(gf_env_table_write(b, *n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = log_mask, .scene_id = 42u })), GF_OK);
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

static void reseal(unsigned char *b, size_t n) { uint64_t h = fnv1a(FNV1A_BASIS, b, n - 8); memcpy(b + n - 8, &h, 8); }

static void expect_format(const void *b, size_t n, const char *want, const char *what)
{
    gf_env_table t;
    gf_fault f;
    gf_status st = gf_env_table_open(&t, b, n, &f);
    const char *why = f.problem;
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
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP,
            .period = per_bad, .nodes = nodes, .log_mask = 0u, .scene_id = 0u })), GF_ERR_ARG);
    ck_assert_int_eq(gf_env_table_write(c, n - 1, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP,
            .period = PER, .nodes = nodes, .log_mask = 0u, .scene_id = 0u })), GF_ERR_CAPACITY);
    nodes[3].sigma[1] = INFINITY;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = 0u, .scene_id = 0u })), GF_ERR_NANINF);
    nodes[3].sigma[1] = 0.0f;
    nodes[5].value[GF_ENV_ETA0] = -1.0f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = 1u << GF_ENV_ETA0, .scene_id = 0u })), GF_ERR_ARG);
    ck_assert_uint_eq(gf_env_table_bytes(1, 4), 0);
    free(b);
    free(c);
}
END_TEST

/* ---- a table a controller can trust: what open refuses, what it answers */

/* Where node (g, p) of an ng x np block is, and its value q, sigma q and
 * censor mask (granflow/envelope.h). */
static size_t node_off(int ng, int np, int g, int p) { return 48u + 4u * (size_t)(ng + np) + 76u * (size_t)(g + ng * p); }
#define AT_VALUE(g, p, q) (node_off(NG, NP, g, p) + 4u * (q))
#define AT_SIGMA(g, p, q) (node_off(NG, NP, g, p) + 36u + 4u * (q))
#define AT_CENSOR(g, p) (node_off(NG, NP, g, p) + 72u)
#define AT_GAMMA(g) (48u + 4u * (g))
#define AT_PERIOD(p) (48u + 4u * (NG + (p)))

/* The base table b with one float (or word) changed at off, resealed:
 * refused with GF_ERR_FORMAT, the reason exactly want, the fault at
 * (fg, fp, fq), and the table left unusable. */
static void refused_at(const unsigned char *b, size_t n, size_t off, const void *word, const char *want, int fg, int fp,
                       int fq, const char *what)
{
    unsigned char *c = malloc(n);
    memcpy(c, b, n);
    memcpy(c + off, word, 4);
    reseal(c, n);
    gf_env_table t;
    gf_fault f;
    gf_status st = gf_env_table_open(&t, c, n, &f);
    const char *why = f.problem;
    ck_assert_msg(st == GF_ERR_FORMAT, "%s: status %s", what, gf_status_str(st));
    ck_assert_msg(why && !strcmp(why, want), "%s: reason '%s', expected '%s'", what, why ? why : "(none)", want);
    ck_assert_msg(t.fault_g == fg && t.fault_p == fp && t.fault_q == fq, "%s: fault at (%d, %d, %d), expected (%d, %d, %d)",
                  what, t.fault_g, t.fault_p, t.fault_q, fg, fp, fq);
    if (fq >= 0) ck_assert_str_eq(f.key, gf_env_qty_name(fq));
    gf_env_estimate e;
    ck_assert_int_eq(gf_env_query(&t, GAM[1], PER[1], &e), GF_ERR_ARG);
    free(c);
}
static void refused_f(const unsigned char *b, size_t n, size_t off, float v, const char *want, int fg, int fp, int fq,
                      const char *what)
{
    refused_at(b, n, off, &v, want, fg, fp, fq, what);
}

/* Every fault of a table whose checksum is sound: its own status, message
 * and place. Before, open took any finite value, setting and mask: a node
 * of 5.7e34 in log (the first case) answered an infinite sigma and
 * interp_err, linear values of +-3e38 side by side an infinite one, Gamma
 * nodes -3e38 and 3e38 side by side (a cell wider than a float) NaN, and a
 * censor bit beyond the nine quantities was passed on to the estimate. */
START_TEST(test_refused_ranges)
{
    size_t n;
    unsigned char *b = make_table(&n, 1, LOG_MASK);
    const float subnormal = 1e-40f;
    /* values: huge, not finite, beyond 1e30; log ones not positive or tiny */
    refused_f(b, n, AT_VALUE(1, 2, GF_ENV_ETA0), 5.7e34f, "eta0: a node value not finite or beyond +-1e30", 1, 2,
              GF_ENV_ETA0, "eta0 of 5.7e34");
    refused_f(b, n, AT_VALUE(2, 1, GF_ENV_SLIP), -3e38f, "slip: a node value not finite or beyond +-1e30", 2, 1,
              GF_ENV_SLIP, "slip of -3e38");
    refused_f(b, n, AT_VALUE(0, 0, GF_ENV_C), INFINITY, "c: a node value not finite or beyond +-1e30", 0, 0, GF_ENV_C,
              "an infinite c");
    refused_f(b, n, AT_VALUE(4, 3, GF_ENV_UNMIXED), NAN, "unmixed: a node value not finite or beyond +-1e30", 4, 3,
              GF_ENV_UNMIXED, "a NaN unmixed");
    refused_f(b, n, AT_VALUE(3, 0, GF_ENV_RHO_C), 1.01e30f, "rho_c: a node value not finite or beyond +-1e30", 3, 0,
              GF_ENV_RHO_C, "rho_c just beyond 1e30");
    refused_f(b, n, AT_VALUE(1, 1, GF_ENV_P0), 0.0f, "p0: a log-interpolated value not positive or below 1e-30", 1, 1,
              GF_ENV_P0, "p0 of 0 in log");
    refused_f(b, n, AT_VALUE(1, 1, GF_ENV_DIFF), -2.0f, "diffusivity: a log-interpolated value not positive or below 1e-30",
              1, 1, GF_ENV_DIFF, "a negative diffusivity in log");
    refused_f(b, n, AT_VALUE(2, 3, GF_ENV_CYCLES_TB), 0.99e-30f,
              "cycles_tb: a log-interpolated value not positive or below 1e-30", 2, 3, GF_ENV_CYCLES_TB,
              "cycles_tb below 1e-30 in log");
    refused_f(b, n, AT_VALUE(0, 2, GF_ENV_CYCLES_LR), subnormal,
              "cycles_lr: a log-interpolated value not positive or below 1e-30", 0, 2, GF_ENV_CYCLES_LR,
              "a subnormal cycles_lr in log");
    /* uncertainties: negative, not finite, beyond 1e30 */
    refused_f(b, n, AT_SIGMA(3, 2, GF_ENV_RHO_C), -0.5f, "rho_c: a node uncertainty not finite, negative or beyond 1e30", 3,
              2, GF_ENV_RHO_C, "a negative sigma");
    refused_f(b, n, AT_SIGMA(0, 1, GF_ENV_ETA0), INFINITY, "eta0: a node uncertainty not finite, negative or beyond 1e30",
              0, 1, GF_ENV_ETA0, "an infinite sigma");
    refused_f(b, n, AT_SIGMA(4, 0, GF_ENV_SLIP), NAN, "slip: a node uncertainty not finite, negative or beyond 1e30", 4, 0,
              GF_ENV_SLIP, "a NaN sigma");
    refused_f(b, n, AT_SIGMA(2, 2, GF_ENV_C), 2e30f, "c: a node uncertainty not finite, negative or beyond 1e30", 2, 2,
              GF_ENV_C, "a sigma of 2e30");
    /* censor mask and log mask: bits beyond the nine quantities */
    uint32_t w = 1u << GF_ENV_NQ;
    refused_at(b, n, AT_CENSOR(3, 1), &w, "a censor mask with bits beyond the nine quantities", 3, 1, -1, "censor bit 9");
    w = 0x80000000u | 1u;
    refused_at(b, n, AT_CENSOR(0, 0), &w, "a censor mask with bits beyond the nine quantities", 0, 0, -1, "censor bit 31");
    w = LOG_MASK | 1u << 12;
    refused_at(b, n, 36, &w, "a log mask with bits beyond the nine quantities", -1, -1, -1, "log mask bit 12");
    /* Gamma nodes: not finite, beyond 1e30, subnormal, equal, descending */
    const char *g_range = "a Gamma node not finite, beyond +-1e30 or nonzero below 1e-30";
    refused_f(b, n, AT_GAMMA(0), -INFINITY, g_range, 0, -1, -1, "Gamma node -inf");
    refused_f(b, n, AT_GAMMA(2), NAN, g_range, 2, -1, -1, "a NaN Gamma node");
    refused_f(b, n, AT_GAMMA(0), -3e38f, g_range, 0, -1, -1, "Gamma node -3e38");
    refused_f(b, n, AT_GAMMA(4), 1.5e30f, g_range, 4, -1, -1, "Gamma node 1.5e30");
    refused_f(b, n, AT_GAMMA(0), subnormal, g_range, 0, -1, -1, "a subnormal Gamma node");
    refused_f(b, n, AT_GAMMA(0), -0.5e-30f, g_range, 0, -1, -1, "Gamma node -5e-31");
    refused_f(b, n, AT_GAMMA(3), GAM[2], "Gamma nodes not strictly ascending", 3, -1, -1, "two equal Gamma nodes");
    refused_f(b, n, AT_GAMMA(1), 0.5f, "Gamma nodes not strictly ascending", 1, -1, -1, "Gamma nodes descending");
    /* period nodes: 0, negative, subnormal, below 1e-30, infinite, beyond 1e30, equal, descending */
    const char *p_range = "a period node not finite or not within 1e-30 .. 1e30";
    refused_f(b, n, AT_PERIOD(0), 0.0f, p_range, -1, 0, -1, "period node 0");
    refused_f(b, n, AT_PERIOD(0), -4.0f, p_range, -1, 0, -1, "a negative period node");
    refused_f(b, n, AT_PERIOD(0), subnormal, p_range, -1, 0, -1, "a subnormal period node");
    refused_f(b, n, AT_PERIOD(0), 0.9e-30f, p_range, -1, 0, -1, "period node 9e-31");
    refused_f(b, n, AT_PERIOD(3), INFINITY, p_range, -1, 3, -1, "an infinite period node");
    refused_f(b, n, AT_PERIOD(3), 1.1e30f, p_range, -1, 3, -1, "period node 1.1e30");
    refused_f(b, n, AT_PERIOD(2), PER[1], "period nodes not strictly ascending", -1, 2, -1, "two equal period nodes");
    refused_f(b, n, AT_PERIOD(1), 3.0f, "period nodes not strictly ascending", -1, 1, -1, "period nodes descending");
    /* a fault of the header or the checksum is of no node */
    unsigned char *c = malloc(n);
    memcpy(c, b, n);
    c[n / 2] ^= 1;
    gf_env_table t;
    ck_assert_int_eq(gf_env_table_open(&t, c, n, NULL), GF_ERR_FORMAT);
    ck_assert(t.fault_g == -1 && t.fault_p == -1 && t.fault_q == -1 && t.block == NULL);
    ck_assert_int_eq(gf_env_table_open(&t, b, n, NULL), GF_OK);
    ck_assert(t.fault_g == -1 && t.fault_p == -1 && t.fault_q == -1);
    /* the writer refuses what the reader does */
    gf_env_node nodes[NG * NP];
    for (int k = 0; k < NG * NP; ++k) {
        for (int q = 0; q < GF_ENV_NQ; ++q) { nodes[k].value[q] = 1.0f; nodes[k].sigma[q] = 0.1f; }
        nodes[k].censored = 0;
    }
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_OK);
    nodes[7].value[GF_ENV_SLIP] = 5.7e34f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    nodes[7].value[GF_ENV_SLIP] = 1.0f;
    nodes[7].sigma[GF_ENV_C] = 2e30f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    nodes[7].sigma[GF_ENV_C] = 0.1f;
    nodes[7].value[GF_ENV_ETA0] = 1e-31f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK & ~(1u << GF_ENV_ETA0), .scene_id = 0u })), GF_OK);
    nodes[7].value[GF_ENV_ETA0] = 1.0f;
    nodes[7].censored = 1u << GF_ENV_NQ;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    nodes[7].censored = 0;
    float gam[NG], per[NP];
    memcpy(gam, GAM, sizeof gam);
    memcpy(per, PER, sizeof per);
    gam[0] = subnormal;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = gam, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    gam[0] = 0.0f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = gam, .np = NP, .period = PER,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_OK);
    per[NP - 1] = 2e30f;
    ck_assert_int_eq(gf_env_table_write(c, n, (&(gf_env_table_desc){ .ng = NG, .gamma = GAM, .np = NP, .period = per,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 0u })), GF_ERR_ARG);
    free(b);
    free(c);
}
END_TEST

/* Checks an estimate: status and inside agree, everything finite, the
 * uncertainties not negative, values within the quantity's node range.
 * (Plain tests, Check's assertions only on a failure: each of them costs a
 * write to Check's log, too many for the property test's queries.) */
static void check_estimate(gf_status st, const gf_env_estimate *e, const float lo[GF_ENV_NQ], const float hi[GF_ENV_NQ],
                           const char *what)
{
    if (!((st == GF_OK && e->inside) || (st == GF_ERR_RANGE && !e->inside)))
        ck_abort_msg("%s: status %s, inside %d", what, gf_status_str(st), e->inside);
    if (!isfinite(e->gamma) || !isfinite(e->period)) ck_abort_msg("%s: setting %g, %g", what, e->gamma, e->period);
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        if (!isfinite(e->value[q]) || !isfinite(e->sigma[q]) || !isfinite(e->interp_err[q]))
            ck_abort_msg("%s: %s value %g sigma %g interp_err %g", what, gf_env_qty_name(q), e->value[q], e->sigma[q],
                         e->interp_err[q]);
        if (!(e->sigma[q] >= 0.0f && e->interp_err[q] >= 0.0f && e->sigma[q] >= e->interp_err[q]))
            ck_abort_msg("%s: %s sigma %g interp_err %g", what, gf_env_qty_name(q), e->sigma[q], e->interp_err[q]);
        if (!(e->interp_err[q] <= GF_ENV_ERR_MAX))
            ck_abort_msg("%s: %s interp_err %g", what, gf_env_qty_name(q), e->interp_err[q]);
        const float slack = 1e-6f * fmaxf(fabsf(lo[q]), fabsf(hi[q]));
        if (!(e->value[q] >= lo[q] - slack && e->value[q] <= hi[q] + slack))
            ck_abort_msg("%s: %s value %g beyond %g .. %g", what, gf_env_qty_name(q), e->value[q], lo[q], hi[q]);
    }
}

/* The edges of the ranges are accepted and answered: linear values of
 * +-1e30 side by side with sigmas of 1e30, log values of 1e-30 beside 1e30
 * (their estimate is the ceiling), settings at +-1e30 and one float apart. */
START_TEST(test_extreme_edges_finite)
{
    enum { G = 4, P = 3 };
    const float gam[G] = { -GF_ENV_MAX, 0.0f, GF_ENV_TINY, nextafterf(GF_ENV_TINY, 1.0f) };
    const float per[P] = { GF_ENV_TINY, 1.0f, GF_ENV_MAX };
    gf_env_node nodes[G * P];
    for (int k = 0; k < G * P; ++k) {
        const int odd = (k % G + k / G) & 1;
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            nodes[k].value[q] = (LOG_MASK >> q & 1u) ? (odd ? GF_ENV_MAX : GF_ENV_TINY) : (odd ? GF_ENV_MAX : -GF_ENV_MAX);
            nodes[k].sigma[q] = GF_ENV_MAX;
        }
        nodes[k].censored = 0x1ffu;
    }
    const size_t n = gf_env_table_bytes(G, P);
    unsigned char *b = malloc(n);
    ck_assert_int_eq(gf_env_table_write(b, n, (&(gf_env_table_desc){ .ng = G, .gamma = gam, .np = P, .period = per,
            .nodes = nodes, .log_mask = LOG_MASK, .scene_id = 1u })), GF_OK);
    gf_env_table t;
    gf_fault f;
    ck_assert_msg(gf_env_table_open(&t, b, n, &f) == GF_OK, "refused: %s", f.problem);
    float lo[GF_ENV_NQ], hi[GF_ENV_NQ];
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        lo[q] = (LOG_MASK >> q & 1u) ? GF_ENV_TINY : -GF_ENV_MAX;
        hi[q] = GF_ENV_MAX;
    }
    int capped = 0;
    double worst_linear = 0.0;
    for (int a = -2; a <= 2 * G; ++a)
        for (int c = -2; c <= 2 * P; ++c) {
            /* nodes, midpoints between them (in double), and beyond */
            const int ga = a < 0 ? 0 : (a / 2 >= G - 1 ? G - 2 : a / 2), pc = c < 0 ? 0 : (c / 2 >= P - 1 ? P - 2 : c / 2);
            const float g = a < 0 ? -FLT_MAX : (a >= 2 * G - 1 ? FLT_MAX
                                  : (a & 1 ? (float)(0.5 * gam[ga] + 0.5 * gam[ga + 1]) : gam[a / 2]));
            const float p = c < 0 ? -1.0f : (c >= 2 * P - 1 ? FLT_MAX
                                  : (c & 1 ? (float)(0.5 * per[pc] + 0.5 * per[pc + 1]) : per[c / 2]));
            gf_env_estimate e;
            gf_status st = gf_env_query(&t, g, p, &e);
            char what[80];
            snprintf(what, sizeof what, "query %g, %g", g, p);
            check_estimate(st, &e, lo, hi, what);
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                if ((LOG_MASK >> q & 1u) && e.interp_err[q] == GF_ENV_ERR_MAX) capped++;
                if (!(LOG_MASK >> q & 1u) && e.interp_err[q] > worst_linear) worst_linear = e.interp_err[q];
            }
            ck_assert(e.censored == 0x1ffu);
        }
    ck_assert_msg(capped > 0, "no log estimate reached the ceiling");
    ck_assert_msg(worst_linear > GF_ENV_MAX && worst_linear <= 3.0 * GF_ENV_MAX, "linear interp_err up to %g",
                  worst_linear);
    free(b);
}
END_TEST

/* A float of the extreme kinds the ranges allow: the edges, 0 and -0,
 * random magnitudes over 60 decades, ordinary figures. */
static float extreme_float(trng *r, int positive)
{
    const double u = tr_unif(r);
    float v;
    if (u < 0.15) v = GF_ENV_MAX;
    else if (u < 0.25) v = GF_ENV_TINY;
    else if (u < 0.3) v = positive ? GF_ENV_TINY : (tr_unif(r) < 0.5 ? 0.0f : -0.0f);
    else if (u < 0.7) v = (float)pow(10.0, -30.0 + 60.0 * tr_unif(r));
    else v = (float)(0.1 + 10.0 * tr_unif(r));
    if (v > GF_ENV_MAX) v = GF_ENV_MAX;
    if (v < GF_ENV_TINY && v != 0.0f) v = GF_ENV_TINY;
    return (!positive && tr_unif(r) < 0.5) ? -v : v;
}

static int by_float(const void *a, const void *b)
{
    const float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* Ascending settings, strictly: extreme magnitudes, runs of adjacent
 * floats, or ordinary spacing. 0 when the draw has equal nodes. */
static int extreme_axis(trng *r, float *v, int n, int positive)
{
    const double u = tr_unif(r);
    if (u < 0.3) {
        float x = positive ? (float)pow(10.0, -30.0 + 59.0 * tr_unif(r)) : extreme_float(r, 0);
        if (x > 1e29f) x = 1e29f;
        for (int k = 0; k < n; ++k) { v[k] = x; x = nextafterf(x, INFINITY); if (x != 0.0f && fabsf(x) < GF_ENV_TINY) x = GF_ENV_TINY; }
    } else if (u < 0.7) {
        for (int k = 0; k < n; ++k) v[k] = extreme_float(r, positive);
        qsort(v, (size_t)n, sizeof *v, by_float);
    } else {
        const double x0 = positive ? 0.5 + tr_unif(r) : 4.0 * tr_unif(r) - 2.0;
        for (int k = 0; k < n; ++k) v[k] = (float)(x0 + k * (0.25 + tr_unif(r)));
    }
    for (int k = 1; k < n; ++k)
        if (!(v[k] > v[k - 1])) return 0;
    return 1;
}

/* A query setting: within the axis (uniform in double, at a node, between
 * two adjacent ones), just beyond it, or far out. */
static float extreme_query(trng *r, const float *v, int n)
{
    const double u = tr_unif(r);
    const int k = (int)(tr_unif(r) * (n - 1));
    if (u < 0.3) return (float)(v[0] + (v[n - 1] - (double)v[0]) * tr_unif(r));
    if (u < 0.45) return v[k];
    if (u < 0.7) return (float)(v[k] + (v[k + 1] - (double)v[k]) * tr_unif(r));
    if (u < 0.8) return nextafterf(tr_unif(r) < 0.5 ? v[0] : v[n - 1], tr_unif(r) < 0.5 ? -INFINITY : INFINITY);
    if (u < 0.9) return tr_unif(r) < 0.5 ? -FLT_MAX : FLT_MAX;
    return (float)(tr_gauss(r) * pow(10.0, 38.0 * tr_unif(r)));
}

/* The property: random valid-but-extreme blocks (built byte by byte, the
 * checksum recomputed), accepted by open, answer random queries inside and
 * outside with finite values and sigmas; and the writer accepts exactly
 * the node sets open accepts, writing the same bytes. */
START_TEST(test_extreme_blocks_property)
{
    trng r = { 0x5eed0e1e0f0ull };
    enum { MAXN = 9 };
    unsigned char *blk = malloc(gf_env_table_bytes(MAXN, MAXN)), *w = malloc(gf_env_table_bytes(MAXN, MAXN));
    int accepted = 0, refused = 0, queries = 0;
    for (int it = 0; it < 3000; ++it) {
        const int ng = 2 + (int)(tr_unif(&r) * (MAXN - 1)), np = 2 + (int)(tr_unif(&r) * (MAXN - 1));
        float gam[MAXN], per[MAXN];
        if (!extreme_axis(&r, gam, ng, 0) || !extreme_axis(&r, per, np, 1)) { --it; continue; }
        const uint32_t log_mask = (uint32_t)(tr_unif(&r) * 512.0);
        gf_env_node nodes[MAXN * MAXN];
        /* per quantity, a kind of field: all extreme, alternating, smooth */
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            const int lg = log_mask >> q & 1u, kind = (int)(tr_unif(&r) * 3.0);
            for (int k = 0; k < ng * np; ++k) {
                float v = extreme_float(&r, lg);
                if (kind == 1) v = ((k % ng + k / ng) & 1) ? GF_ENV_MAX : (lg ? GF_ENV_TINY : -GF_ENV_MAX);
                if (kind == 2) v = (float)(lg ? 1.0 + k : 0.5 * k);
                nodes[k].value[q] = v;
                nodes[k].sigma[q] = fabsf(extreme_float(&r, 0));
            }
        }
        for (int k = 0; k < ng * np; ++k) nodes[k].censored = (uint32_t)(tr_unif(&r) * 512.0);
        /* now and then a fault: open must refuse it, as must the writer */
        const int fault = tr_unif(&r) < 0.1;
        if (fault) {
            const int k = (int)(tr_unif(&r) * ng * np), q = (int)(tr_unif(&r) * GF_ENV_NQ);
            const float bad[] = { NAN, INFINITY, 1.5e30f, -3e38f, 1e-40f, -1.0f };
            const float f = bad[(int)(tr_unif(&r) * 6)];
            if (tr_unif(&r) < 0.5) nodes[k].sigma[q] = f < 0.0f || !(fabsf(f) <= GF_ENV_MAX) ? f : -f;
            else nodes[k].value[q] = (log_mask >> q & 1u) || !(fabsf(f) <= GF_ENV_MAX) ? f : 2e30f;
        }
        const size_t n = gf_env_table_bytes(ng, np);
        memset(blk, 0, 48);
        memcpy(blk, "GFENV1\0", 8);
        uint32_t u32[7] = { GF_ENV_VERSION, 0x01020304u, 0, 0, (uint32_t)ng, (uint32_t)np, GF_ENV_NQ };
        const uint64_t total = n, sid = 99u;
        memcpy(blk + 8, u32, 8);
        memcpy(blk + 16, &total, 8);
        memcpy(blk + 24, u32 + 4, 12);
        memcpy(blk + 36, &log_mask, 4);
        memcpy(blk + 40, &sid, 8);
        memcpy(blk + 48, gam, 4u * ng);
        memcpy(blk + 48 + 4 * ng, per, 4u * np);
        for (int k = 0; k < ng * np; ++k) {
            unsigned char *o = blk + node_off(ng, np, k % ng, k / ng);
            memcpy(o, nodes[k].value, 36);
            memcpy(o + 36, nodes[k].sigma, 36);
            memcpy(o + 72, &nodes[k].censored, 4);
        }
        reseal(blk, n);
        gf_env_table t;
        gf_fault f;
        const gf_status st = gf_env_table_open(&t, blk, n, &f);
        const char *why = f.problem;
        const gf_status wst = gf_env_table_write(w, n, (&(gf_env_table_desc){ .ng = ng, .gamma = gam, .np = np,
                .period = per, .nodes = nodes, .log_mask = log_mask, .scene_id = sid }));
        if ((st == GF_OK) != (wst == GF_OK))
            ck_abort_msg("block %d: open %s (%s), write %s", it, gf_status_str(st), why ? why : "", gf_status_str(wst));
        if (st != GF_OK) {
            if (!fault) ck_abort_msg("block %d: a valid block refused: %s", it, why);
            refused++;
            continue;
        }
        if (fault) ck_abort_msg("block %d: a faulty block accepted", it);
        if (memcmp(w, blk, n)) ck_abort_msg("block %d: the writer writes other bytes", it);
        accepted++;
        float lo[GF_ENV_NQ], hi[GF_ENV_NQ];
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            lo[q] = hi[q] = nodes[0].value[q];
            for (int k = 1; k < ng * np; ++k) {
                lo[q] = fminf(lo[q], nodes[k].value[q]);
                hi[q] = fmaxf(hi[q], nodes[k].value[q]);
            }
        }
        for (int k = 0; k < 40; ++k, ++queries) {
            const float g = extreme_query(&r, gam, ng), p = extreme_query(&r, per, np);
            gf_env_estimate e;
            const gf_status qs = gf_env_query(&t, g, p, &e);
            char what[96];
            snprintf(what, sizeof what, "block %d, query %.9g, %.9g", it, g, p);
            check_estimate(qs, &e, lo, hi, what);
        }
    }
    ck_assert_msg(accepted > 2000 && refused > 100, "%d accepted, %d refused", accepted, refused);
    printf("extreme blocks: %d accepted (%d queries, all finite), %d faulty ones refused\n", accepted, queries, refused);
    free(blk);
    free(w);
}
END_TEST

#if GF_HAVE_HYDRO && GF_HAVE_MIX
/* A small model of a shaken bed (plain scheme, 16 x 24 cells), the
 * estimate of vshake-2000-hydro's calibration. */
static gf_refine_config small_refine(int tracers, int periods)
{
    gf_hydro_config m = gf_hydro_config_defaults();
    m.nx = 16; m.nz = 24; m.width = 50.0; m.height = 75.0;
    m.drive = GF_SCENE_DRIVE_VERTICAL;
    m.phase = -0.5 * 3.14159265358979323846;
    m.walls_in_lab = 1;
    m.eta_max = 1e4;
    m.cfl = 0.5;
    for (int w = 0; w < 4; ++w) m.wall[w] = GF_HYDRO_NAVIER;
    gf_refine_config c = gf_refine_config_defaults(&m);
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

static Suite *online_suite(void)
{
    Suite *su = suite_create("online");
    TCase *tc = tcase_create("table");
    tcase_add_test(tc, test_nodes_exact);
    tcase_add_test(tc, test_between_nodes);
    tcase_add_test(tc, test_smooth_field_within_estimate);
    tcase_add_test(tc, test_outside_and_censor);
    tcase_add_test(tc, test_malformed_blocks);
    tcase_add_test(tc, test_refused_ranges);
    tcase_add_test(tc, test_extreme_edges_finite);
    tcase_add_test(tc, test_extreme_blocks_property);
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
    return su;
}

CHECK_MAIN(online_suite)
