/*
 * Mixing stage against exact and independent results: rigid rotation
 * (closed orbits, no mixing without noise, interface diffusion with it),
 * the time-periodic double gyre (area conservation, chaos outside islands
 * against an independent double-precision integration of the analytic
 * field), walls, the noise drift, the indices, bad input.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "builders.h"
#include "test_rng.h"

/* flow, make_flow, init_flow, drop_flow: builders.h */

/* ---- rigid rotation ---------------------------------------------------- */

typedef struct rot { double xc, yc, om, r1, r2; } rot;

/* rigid rotation for r < r1, falling as cos^2 to rest at r2 */
static void rot_field(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)t;
    const rot *p = ctx;
    double dx = x - p->xc, dy = y - p->yc, r = sqrt(dx * dx + dy * dy), w = 1.0;
    if (r > p->r2) w = 0.0;
    else if (r > p->r1) { double c = cos(0.5 * PI * (r - p->r1) / (p->r2 - p->r1)); w = c * c; }
    *u = -p->om * dy * w;
    *v = p->om * dx * w;
}

/* n points uniform in the disk of radius r0 around (xc, yc) */
static void disk_points(float *x, float *y, int n, double xc, double yc, double r0, uint64_t seed)
{
    trng g = { 0x9E3779B97F4A7C15ull ^ (uint64_t)(seed) };
    for (int i = 0; i < n;) {
        double a = 2.0 * tr_unif(&g) - 1.0, b = 2.0 * tr_unif(&g) - 1.0;
        if (a * a + b * b >= 1.0) continue;
        x[i] = (float)(xc + r0 * a);
        y[i] = (float)(yc + r0 * b);
        ++i;
    }
}

START_TEST(test_rotation_closed_orbits)
{
    /* a turn takes 8 periods; a point in the rigid core comes back to where it
     * started after each turn, to the RK4 error and float rounding:
     * RK4 at Omega h = 2 pi / 160 errs by about r (Omega h)^5 / 120 per step,
     * 1e-8 r, so the tolerance 2e-3 is float rounding over 1280 steps of
     * positions near 20 (1e-6 each, summed at random) with margin */
    rot p = { 20.0, 20.0, 2.0 * PI / 80.0, 15.0, 19.0 };
    flow fl = make_flow(80, 80, 1, 40.0, 40.0, 10.0, rot_field, &p);
    init_flow(&fl);
    enum { N = 2000 };
    float x[N], y[N], x0[N], y0[N];
    disk_points(x, y, N, 20.0, 20.0, 13.0, 1);
    memcpy(x0, x, sizeof x); memcpy(y0, y, sizeof y);
    double worst = 0.0, worst_r = 0.0;
    for (int turn = 0; turn < 8; ++turn) {
        ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = turn * 80.0, .periods = 8,
                .steps = 20, .noise = 0 })), GF_OK);
        for (int i = 0; i < N; ++i) {
            worst = fmax(worst, hypot(x[i] - x0[i], y[i] - y0[i]));
            double r = hypot(x[i] - 20.0, y[i] - 20.0), r0 = hypot(x0[i] - 20.0, y0[i] - 20.0);
            worst_r = fmax(worst_r, fabs(r - r0));
        }
    }
    ck_assert_msg(worst < 2e-3, "a core point misses its start by %g after whole turns", worst);
    ck_assert_msg(worst_r < 2e-3, "radius drifts by %g", worst_r);

    /* the finite-time Lyapunov exponent of a rigid rotation is 0: the map is
     * a rotation, every singular value 1 (float differences at delta = 0.01
     * over 8 periods: |lambda| below 1e-3) */
    float lam[200];
    ck_assert_int_eq(gf_mix_ftle(fl.m, x0, y0, 200, (&(gf_mix_ftle_desc){ .t0 = 0.0, .periods = 8, .steps = 20,
            .delta = 0.01f }), lam), GF_OK);
    for (int i = 0; i < 200; ++i) ck_assert_msg(fabsf(lam[i]) < 1e-3f, "lambda %g at seed %d", lam[i], i);
    ck_assert(gf_mix_ftle_threshold(8) > 1e-3);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_rotation_no_mixing_without_noise)
{
    /* left and right halves of the disk turn rigidly: the Lacey index of the
     * advected tracers equals that of the start rotated exactly (the sample
     * cells cut the turned interface) within 0.01, and stays far below 0.9 */
    rot p = { 20.0, 20.0, 2.0 * PI / 80.0, 15.0, 19.0 };
    flow fl = make_flow(80, 80, 1, 40.0, 40.0, 10.0, rot_field, &p);
    fl.d.sample_cell = 1.0f;
    init_flow(&fl);
    enum { N = 40000 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    float *xe = malloc(N * sizeof(float)), *ye = malloc(N * sizeof(float));
    uint8_t *col = malloc(N);
    disk_points(x, y, N, 20.0, 20.0, 13.0, 2);
    ck_assert_int_eq(gf_mix_colour_halves(fl.m, x, y, N, 0, col), GF_OK);
    double lac, seg;
    ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
    ck_assert_msg(fabs(lac) < 0.01, "segregated start: Lacey %g", lac);
    double x0 = 0, y0 = 0;
    for (int per = 1; per <= 12; ++per) {
        ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = (per - 1) * 10.0, .periods = 1,
                .steps = 20, .noise = 1 })), GF_OK);
        /* exact rotation of the start by Omega t */
        disk_points(xe, ye, N, 20.0, 20.0, 13.0, 2);
        double th = p.om * per * 10.0;
        for (int i = 0; i < N; ++i) {
            double dx = xe[i] - 20.0, dy = ye[i] - 20.0;
            xe[i] = (float)(20.0 + cos(th) * dx - sin(th) * dy);
            ye[i] = (float)(20.0 + sin(th) * dx + cos(th) * dy);
        }
        double le, se;
        ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
        ck_assert_int_eq(gf_mix_indices(fl.m, xe, ye, col, N, &le, &se), GF_OK);
        ck_assert_msg(fabs(lac - le) < 0.01, "period %d: Lacey %g, exact rotation %g", per, lac, le);
        ck_assert_msg(lac < 0.3, "period %d: Lacey %g without noise", per, lac);
        x0 += lac; y0 += le;
    }
    free(x); free(y); free(xe); free(ye); free(col);
    drop_flow(&fl);
}
END_TEST

/* integral of 1 - erf(u)^2 over the real line (midpoint rule, |u| < 8) */
static double erf_gap_integral(void)
{
    double s = 0.0, du = 1e-4;
    for (double u = -8.0 + 0.5 * du; u < 8.0; u += du) s += (1.0 - erf(u) * erf(u)) * du;
    return s;
}

START_TEST(test_rotation_noise_diffuses)
{
    /* With noise the interface between the halves spreads as erf(s / sqrt(4 D t))
     * while it turns: the fraction c of colour 1 loses variance c (1 - c)
     * per area, so for tracers uniform in a disk of radius R and a diameter
     * as interface,
     *     M(t) = 4 S = 2 R sqrt(4 D t) I / (pi R^2),  I = int (1 - erf^2) du,
     * as long as sqrt(4 D t) is small against R and large against the
     * sample cell (cell averaging then costs under 1 %). Lacey's
     * normalisation removes the binomial noise of the cells exactly. The
     * interface's two ends at the rim, where tracers thin out, and the
     * sampling noise (0.5 % at 60000 tracers) make the tolerance 8 %. */
    rot p = { 20.0, 20.0, 2.0 * PI / 40.0, 16.0, 19.5 };
    flow fl = make_flow(80, 80, 1, 40.0, 40.0, 1.0, rot_field, &p);
    const double D = 0.01, R = 14.0;
    fl.d.diffusivity = (float)D;
    fl.d.sample_cell = 0.4f;
    init_flow(&fl);
    enum { N = 60000 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    uint8_t *col = malloc(N);
    disk_points(x, y, N, 20.0, 20.0, R, 3);
    ck_assert_int_eq(gf_mix_colour_halves(fl.m, x, y, N, 0, col), GF_OK);
    const double I = erf_gap_integral();
    ck_assert_msg(fabs(I - 2.0 * sqrt(2.0 / PI)) < 1e-6, "quadrature %g", I);   /* closed form 2 sqrt(2 / pi) */
    const int at[3] = { 9, 25, 49 };   /* sqrt(4 D t) = 0.6, 1.0, 1.4 */
    int done = 0;
    double prev = 0.0;
    for (int k = 0; k < 3; ++k) {
        ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = done, .periods = at[k] - done,
                .steps = 4, .noise = 1 })), GF_OK);
        done = at[k];
        double lac, seg;
        ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
        double pred = 2.0 * R * sqrt(4.0 * D * done) * I / (PI * R * R);
        fprintf(stderr, "rotation with noise, t = %d: Lacey %g, diffusion %g\n", done, lac, pred);
        ck_assert_msg(fabs(lac / pred - 1.0) < 0.08, "t = %d: Lacey %g, diffusion predicts %g", done, lac, pred);
        ck_assert(lac > prev);
        prev = lac;
    }
    free(x); free(y); free(col);
    drop_flow(&fl);
}
END_TEST

/* ---- double gyre -------------------------------------------------------- */

typedef struct gyre { double A, eps, om; } gyre;

static void gyre_field(double x, double y, double t, const void *ctx, double *u, double *v)
{
    const gyre *g = ctx;
    double a = g->eps * sin(g->om * t), b = 1.0 - 2.0 * a;
    double f = a * x * x + b * x, df = 2.0 * a * x + b;
    *u = -PI * g->A * sin(PI * f) * cos(PI * y);
    *v = PI * g->A * cos(PI * f) * sin(PI * y) * df;
}

/* the period map of the analytic field in double precision (RK4, 400 steps) */
static void gyre_map(const gyre *g, double *x, double *y, double t0, int periods)
{
    const double T = 2.0 * PI / g->om;
    const int steps = 400;
    const double h = T / steps;
    for (int p = 0; p < periods; ++p)
        for (int s = 0; s < steps; ++s) {
            double t = t0 + p * T + s * h, u1, v1, u2, v2, u3, v3, u4, v4;
            gyre_field(*x, *y, t, g, &u1, &v1);
            gyre_field(*x + 0.5 * h * u1, *y + 0.5 * h * v1, t + 0.5 * h, g, &u2, &v2);
            gyre_field(*x + 0.5 * h * u2, *y + 0.5 * h * v2, t + 0.5 * h, g, &u3, &v3);
            gyre_field(*x + h * u3, *y + h * v3, t + h, g, &u4, &v4);
            *x += h / 6.0 * (u1 + 2 * u2 + 2 * u3 + u4);
            *y += h / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4);
        }
}

/* the independent FTLE of the analytic map (same stencil and renormalising) */
static double gyre_ftle(const gyre *g, double x, double y, int periods, double delta)
{
    double M[4] = { 1, 0, 0, 1 }, ls = 0.0;
    for (int p = 0; p < periods; ++p) {
        double xc = fmin(fmax(x, delta), 2.0 - delta), yc = fmin(fmax(y, delta), 1.0 - delta);
        double X[5] = { x, xc + delta, xc - delta, x, x }, Y[5] = { y, y, y, yc + delta, yc - delta };
        for (int k = 0; k < 5; ++k) gyre_map(g, &X[k], &Y[k], p * 2.0 * PI / g->om, 1);
        double j00 = (X[1] - X[2]) / (2 * delta), j10 = (Y[1] - Y[2]) / (2 * delta);
        double j01 = (X[3] - X[4]) / (2 * delta), j11 = (Y[3] - Y[4]) / (2 * delta);
        double a = j00 * M[0] + j01 * M[2], b = j00 * M[1] + j01 * M[3];
        double c = j10 * M[0] + j11 * M[2], d = j10 * M[1] + j11 * M[3];
        double sc = fmax(fmax(fabs(a), fabs(b)), fmax(fabs(c), fabs(d)));
        M[0] = a / sc; M[1] = b / sc; M[2] = c / sc; M[3] = d / sc;
        ls += log(sc);
        x = X[0]; y = Y[0];
    }
    double A = M[0] * M[0] + M[2] * M[2], B = M[0] * M[1] + M[2] * M[3], Dd = M[1] * M[1] + M[3] * M[3];
    double ev = 0.5 * (A + Dd) + sqrt(0.25 * (A - Dd) * (A - Dd) + B * B);
    return (0.5 * log(ev) + ls) / periods;
}

static flow gyre_flow(int nx, const gyre *g)
{
    flow fl = make_flow(nx, nx / 2, 40, 2.0, 1.0, 2.0 * PI / g->om, gyre_field, g);
    fl.d.sample_cell = 0.1f;
    init_flow(&fl);
    return fl;
}

/* Mean relative change of area over one period of 12 material disks
 * (radius 0.08, boundaries of 4000 tracers, shoelace areas). A region's area
 * is conserved exactly by a divergence-free flow whatever its size, so this
 * measures the map alone, with no difference stencil. Disks whose boundary
 * the period stretches past 0.01 between neighbouring tracers (two of them,
 * drawn into filaments through the hyperbolic region) are left out: their
 * polygons no longer resolve the curve. */
static double gyre_area_error(flow *fl)
{
    enum { B = 4000, R = 12 };
    float *x = malloc(sizeof(float) * B * R), *y = malloc(sizeof(float) * B * R);
    double a0[R];
    for (int r = 0; r < R; ++r) {
        const double xc = 0.25 + 0.3 * (r % 6), yc = r < 6 ? 0.3 : 0.7, rad = 0.08;
        for (int k = 0; k < B; ++k) {
            x[r * B + k] = (float)(xc + rad * cos(2.0 * PI * k / B));
            y[r * B + k] = (float)(yc + rad * sin(2.0 * PI * k / B));
        }
    }
    for (int r = 0; r < R; ++r) {
        double a = 0.0;
        for (int k = 0; k < B; ++k) {
            int q = (k + 1) % B;
            a += (double)x[r * B + k] * y[r * B + q] - (double)x[r * B + q] * y[r * B + k];
        }
        a0[r] = 0.5 * a;
    }
    ck_assert_int_eq(gf_mix_advect(fl->m, x, y, B * R, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 1, .steps = 200,
            .noise = 0 })), GF_OK);
    double sum = 0.0;
    int used = 0;
    for (int r = 0; r < R; ++r) {
        double a = 0.0, seg = 0.0;
        for (int k = 0; k < B; ++k) {
            int q = (k + 1) % B;
            a += (double)x[r * B + k] * y[r * B + q] - (double)x[r * B + q] * y[r * B + k];
            seg = fmax(seg, hypot(x[r * B + q] - x[r * B + k], y[r * B + q] - y[r * B + k]));
        }
        if (seg > 0.01) continue;
        sum += fabs(0.5 * a / a0[r] - 1.0);
        ++used;
    }
    free(x); free(y);
    ck_assert_int_ge(used, 8);
    return sum / used;
}

START_TEST(test_gyre_area)
{
    /* The analytic field is divergence-free; the gridded one only to
     * O(cell^2): the faces take the mean of two cell-centre samples, and
     * the staggered bilinear interpolant is divergence-free over each cell
     * but not at every point in it (blending two frames linearly in phase
     * adds nothing; RK4 at 200 steps a period errs by O(h^4), 1e-9). So
     * areas change little (measured 1.5e-4 at 100 x 50 cells) and about
     * fourfold less when the cells halve (3.8e-5). */
    gyre g = { 0.1, 0.25, 2.0 * PI / 10.0 };
    flow c = gyre_flow(100, &g), f = gyre_flow(200, &g);
    double ec = gyre_area_error(&c), ef = gyre_area_error(&f);
    fprintf(stderr, "area error coarse %g fine %g\n", ec, ef);
    ck_assert_msg(ef < 1e-4, "fine grid: mean relative area change %g", ef);
    ck_assert_msg(ec / ef > 2.5, "coarse %g, fine %g: not second order", ec, ef);
    drop_flow(&c); drop_flow(&f);
}
END_TEST

START_TEST(test_gyre_chaos_and_islands)
{
    /* FTLE over 15 periods on a grid of seeds: the gridded flow's verdict
     * (above or below gf_mix_ftle_threshold) against the analytic field's
     * in double precision agrees on at least 90 % of the seeds (the two
     * differ near the threshold only); chaos covers over 90 % of the
     * container and both find the same islands (at these parameters they are
     * small: about 2 % of the seeds at 15 periods, near (0.9, 0.46) and
     * (1.65, 0.56)). */
    gyre g = { 0.1, 0.25, 2.0 * PI / 10.0 };
    flow fl = gyre_flow(200, &g);
    enum { SX = 24, SY = 12, S = SX * SY, K = 15 };
    float x[S], y[S], lam[S];
    for (int s = 0; s < S; ++s) {
        x[s] = (float)(2.0 * ((s % SX) + 0.5) / SX);
        y[s] = (float)(1.0 * ((s / SX) + 0.5) / SY);
    }
    ck_assert_int_eq(gf_mix_ftle(fl.m, x, y, S, (&(gf_mix_ftle_desc){ .t0 = 0.0, .periods = K, .steps = 100,
            .delta = 1e-3f }), lam), GF_OK);
    const double thr = gf_mix_ftle_threshold(K);
    int agree = 0, chaotic = 0, chaotic_ref = 0, island = 0;
    for (int s = 0; s < S; ++s) {
        double ref = gyre_ftle(&g, x[s], y[s], K, 1e-5);
        int a = lam[s] > thr, b = ref > thr;
        agree += a == b;
        chaotic += a;
        chaotic_ref += b;
        island += !a && !b;
    }
    fprintf(stderr, "gyre FTLE: %d of %d seeds chaotic (analytic %d), verdicts agree on %d\n", chaotic, S,
            chaotic_ref, agree);
    ck_assert_msg(agree >= 0.9 * S, "verdicts agree on %d of %d seeds", agree, S);
    ck_assert_msg(chaotic_ref > 0.9 * S, "reference: %d of %d chaotic", chaotic_ref, S);
    ck_assert_msg(chaotic > 0.9 * S, "gridded: %d of %d chaotic", chaotic, S);
    ck_assert_msg(island >= 2, "%d seeds regular in both", island);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_gyre_mixes_steady_does_not)
{
    /* Left against right: the oscillating separatrix carries lobes across
     * x = 1, the steady gyres (eps = 0) never cross it. Without noise, the
     * time-periodic flow's Lacey index climbs past 0.5 in 30 periods; the
     * steady flow's stays below 0.1. */
    gyre g = { 0.1, 0.25, 2.0 * PI / 10.0 }, s0 = { 0.1, 0.0, 2.0 * PI / 10.0 };
    flow fl = gyre_flow(200, &g), st = gyre_flow(200, &s0);
    enum { N = 20000 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    float *x2 = malloc(N * sizeof(float)), *y2 = malloc(N * sizeof(float));
    uint8_t *col = malloc(N);
    ck_assert_int_eq(gf_mix_seed(fl.m, x, y, N), GF_OK);
    memcpy(x2, x, N * sizeof(float)); memcpy(y2, y, N * sizeof(float));
    ck_assert_int_eq(gf_mix_colour_halves(fl.m, x, y, N, 0, col), GF_OK);
    ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 30, .steps = 100,
            .noise = 0 })), GF_OK);
    ck_assert_int_eq(gf_mix_advect(st.m, x2, y2, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 30, .steps = 100,
            .noise = 0 })), GF_OK);
    double lt, ls, seg;
    ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lt, &seg), GF_OK);
    ck_assert_int_eq(gf_mix_indices(st.m, x2, y2, col, N, &ls, &seg), GF_OK);
    fprintf(stderr, "gyre left/right Lacey after 30 periods: %g (steady: %g)\n", lt, ls);
    ck_assert_msg(lt > 0.5, "time-periodic gyre: Lacey %g after 30 periods", lt);
    ck_assert_msg(ls < 0.1, "steady gyre: Lacey %g after 30 periods", ls);
    free(x); free(y); free(x2); free(y2); free(col);
    drop_flow(&fl); drop_flow(&st);
}
END_TEST

/* Total variation distance between the tracers' distribution over 10 x 5
 * boxes of [0, 2] x [0, 1] and the uniform one. */
static double uniform_deviation(const float *x, const float *y, int n)
{
    int cnt[50] = { 0 };
    for (int i = 0; i < n; ++i) {
        int a = (int)(x[i] * 5.0f), b = (int)(y[i] * 5.0f);
        a = a > 9 ? 9 : a; b = b > 4 ? 4 : b;
        cnt[b * 10 + a]++;
    }
    double d = 0.0;
    for (int c = 0; c < 50; ++c) d += fabs((double)cnt[c] / n - 0.02);
    return 0.5 * d;
}

START_TEST(test_projection_keeps_density)
{
    /* The steady gyre (eps = 0) on 40 x 20 cells, sampled with frozen noise
     * of 0.03 per cell (a particle field's sampling error; the flow's top
     * speed is 0.31): the noise has a divergence, and over 150 periods
     * tracers that start uniform gather in its sinks. The projection removes
     * the divergence of the mean flux (to the solver's tolerance: no face is
     * empty here), the conservative interpolation keeps it removed inside
     * the cells, and the tracers stay uniform to their scatter over the 50
     * boxes (about 0.03 for 10000 tracers after the flow has shuffled them;
     * measured 0.028 at 150 periods, against 0.36 unprojected and bilinear). */
    gyre g = { 0.1, 0.0, 2.0 * PI / 10.0 };
    flow a = make_flow(40, 20, 1, 2.0, 1.0, 10.0, gyre_field, &g), b;
    trng r = { 12345 };
    for (int c = 0; c < 40 * 20; ++c) { a.vx[c] += (float)(0.03 * tr_gauss(&r)); a.vy[c] += (float)(0.03 * tr_gauss(&r)); }
    b = a;
    b.vx = malloc(sizeof(float) * 800); b.vy = malloc(sizeof(float) * 800);
    memcpy(b.vx, a.vx, sizeof(float) * 800); memcpy(b.vy, a.vy, sizeof(float) * 800);
    b.d.vx = b.vx; b.d.vy = b.vy;
    b.d.project = 1;
    b.d.interp = GF_MIX_CONSERVATIVE;
    init_flow(&a);
    init_flow(&b);
    int it;
    float d0, d1;
    gf_mix_projection(b.m, &it, &d0, &d1);
    ck_assert_msg(d1 < 1e-4f * d0, "divergence %g before, %g after (%d iterations)", d0, d1, it);
    enum { N = 10000, P = 150 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    float *x2 = malloc(N * sizeof(float)), *y2 = malloc(N * sizeof(float));
    ck_assert_int_eq(gf_mix_seed(a.m, x, y, N), GF_OK);
    memcpy(x2, x, N * sizeof(float)); memcpy(y2, y, N * sizeof(float));
    const int sa = gf_mix_steps_per_period(a.m), sb = gf_mix_steps_per_period(b.m);
    ck_assert_int_eq(gf_mix_advect(a.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = P, .steps = sa,
            .noise = 0 })), GF_OK);
    ck_assert_int_eq(gf_mix_advect(b.m, x2, y2, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = P, .steps = sb,
            .noise = 0 })), GF_OK);
    double ua = uniform_deviation(x, y, N), ub = uniform_deviation(x2, y2, N);
    fprintf(stderr, "projection: divergence %g -> %g in %d iterations; deviation from uniform after %d periods "
            "(%d, %d steps each): %.3f without, %.3f with\n", d0, d1, it, P, sa, sb, ua, ub);
    ck_assert_msg(ub < 0.045, "projected: deviation %g", ub);
    ck_assert_msg(ua > 2.0 * ub, "unprojected %g against projected %g", ua, ub);
    free(x); free(y); free(x2); free(y2);
    drop_flow(&a); drop_flow(&b);
}
END_TEST

/* u = A(x) cos(w t) + B(x) sin(w t), A = U sin(k x), B = U sin(2 k x): no
 * Eulerian mean, but a Lagrangian one (to second order in U / w)
 * u_S = (A B' - A' B) / (2 w) = -U^2 k sin^3(k x) / w, towards the left wall */
typedef struct drift1d { double U, k, w; } drift1d;

static void drift_field(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)y;
    const drift1d *p = ctx;
    *u = p->U * (sin(p->k * x) * cos(p->w * t) + sin(2.0 * p->k * x) * sin(p->w * t));
    *v = 0.0;
}

/* 0.5 sum |fraction - 1/10| over ten columns of a width w */
static double column_deviation(const float *x, int n, double w)
{
    int cnt[10] = { 0 };
    for (int i = 0; i < n; ++i) {
        int a = (int)(x[i] / w * 10.0);
        cnt[a < 0 ? 0 : (a > 9 ? 9 : a)]++;
    }
    double d = 0.0;
    for (int c = 0; c < 10; ++c) d += fabs((double)cnt[c] / n - 0.1);
    return 0.5 * d;
}

START_TEST(test_restore_density)
{
    /* An oscillating flow along x on 40 x 4 cells of 0.25 (32 frames, period
     * 1, U = 0.6, k = pi / 10; the top row empty): its period-mean flux is 0, so the projection
     * has nothing to take off, and yet its period map carries tracers
     * towards the left wall at the Stokes drift u_S above (0.018 at most).
     * The restore must find the steady correction -u_S (measured: rms
     * departure 0.012 of its rms, held to 0.1) and the tracers then keep their density:
     * uniform ones spread over ten columns are counted after 60 periods. */
    const double W = 10.0;
    drift1d p = { 0.6, PI / W, 2.0 * PI };
    flow a = make_flow(40, 4, 32, W, 1.0, 1.0, drift_field, &p), b = make_flow(40, 4, 32, W, 1.0, 1.0, drift_field, &p);
    /* the top row empty (a free surface: the probes' cloud-in-cell deposit
     * at the start is not rho there, and the gain is taken against it) */
    float rho[160];
    for (int c = 0; c < 160; ++c) rho[c] = c < 120 ? 0.6f : 0.0f;
    a.rho = malloc(sizeof(float) * 160 * 32);
    b.rho = malloc(sizeof(float) * 160 * 32);
    for (int k = 0; k < 32; ++k) { memcpy(a.rho + 160 * k, rho, sizeof rho); memcpy(b.rho + 160 * k, rho, sizeof rho); }
    a.d.rho = a.rho; b.d.rho = b.rho;
    a.d.rho_min = b.d.rho_min = 0.1f;
    a.d.project = b.d.project = 1;
    init_flow(&a);
    init_flow(&b);
    const int steps = 64;
    gf_mix_restore_desc rd = { rho, 4, 8, 3, steps };
    const size_t bytes = gf_mix_restore_bytes(b.m, &rd);
    ck_assert_uint_gt(bytes, 0);
    void *work = malloc(bytes);
    gf_mix_restore_report rep;
    gf_fault where;
    ck_assert_int_eq(gf_mix_restore_density(b.m, &rd, work, bytes, &rep, &where), GF_OK);
    /* the added flow is steady: the change of every frame's face values */
    double e2 = 0.0, s2 = 0.0, vmax = 0.0;
    for (int i = 1; i < 40; ++i)
        for (int f = 0; f < 3; ++f) {
            const float x = (float)(i * 0.25), y = 0.3f;
            const double t = (f + 0.3) / 3.0;
            float ua, va, ub, vb;
            gf_mix_velocity(a.m, x, y, t, &ua, &va);
            gf_mix_velocity(b.m, x, y, t, &ub, &vb);
            const double sk = sin(p.k * x), want = p.U * p.U * p.k * sk * sk * sk / p.w;
            e2 += (ub - ua - want) * (ub - ua - want);
            s2 += want * want;
            vmax = fmax(vmax, fabs(vb - va));
        }
    const double rel = sqrt(e2 / s2);
    enum { N = 20000, P = 60 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    float *x2 = malloc(N * sizeof(float)), *y2 = malloc(N * sizeof(float));
    ck_assert_int_eq(gf_mix_seed_density(a.m, rho, x, y, N), GF_OK);
    memcpy(x2, x, N * sizeof(float)); memcpy(y2, y, N * sizeof(float));
    ck_assert_int_eq(gf_mix_advect(a.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = P, .steps = steps })), GF_OK);
    ck_assert_int_eq(gf_mix_advect(b.m, x2, y2, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = P, .steps = steps })), GF_OK);
    const double da = column_deviation(x, N, W), db = column_deviation(x2, N, W);
    fprintf(stderr, "restore: gain %.3g -> %.3g a period in %d rounds (%d iterations); correction against -u_S: "
            "rms %.3f of its rms; after %d periods the columns' deviation %.4f without, %.4f with\n",
            rep.gain_before, rep.gain_after, rep.rounds, rep.iterations, rel, P, da, db);
    ck_assert_msg(rel < 0.1, "correction departs from -u_S by %g of its rms", rel);
    ck_assert_msg(vmax < 1e-4, "the correction has a y part %g", vmax);   /* u_S is 0.018 at most */
    ck_assert_msg(rep.rounds >= 1 && rep.gain_after < 0.2f * rep.gain_before, "gain %g -> %g", rep.gain_before,
                  rep.gain_after);
    ck_assert_msg(da > 0.05, "the drift gathers too few tracers to test (%g)", da);
    ck_assert_msg(db < 0.15 * da && db < 0.01, "restored: deviation %g against %g", db, da);
    free(x); free(y); free(x2); free(y2); free(work);
    drop_flow(&a); drop_flow(&b);
}
END_TEST

START_TEST(test_restore_bad_input)
{
    /* each refusal names what it refuses and leaves the mixer as it was */
    drift1d p = { 0.6, PI / 10.0, 2.0 * PI };
    flow fl = make_flow(40, 4, 8, 10.0, 1.0, 1.0, drift_field, &p);
    init_flow(&fl);
    float rho[160], vx0, vy0, vx1, vy1;
    for (int c = 0; c < 160; ++c) rho[c] = 0.5f;
    gf_mix_velocity(fl.m, 2.6f, 0.5f, 0.3, &vx0, &vy0);
    const gf_mix_restore_desc good = { rho, 2, 2, 1, 16 };
    const size_t bytes = gf_mix_restore_bytes(fl.m, &good);
    ck_assert_uint_gt(bytes, 0);
    char *work = malloc(bytes);
    gf_fault w;
    gf_mix_restore_desc r;
    struct { int field, value; const char *key; } bad[] = {
        { 0, 0, "lattice" }, { 0, 17, "lattice" }, { 1, 0, "periods" }, { 1, 1001, "periods" },
        { 2, -1, "rounds" }, { 2, 101, "rounds" }, { 3, 0, "steps" } };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        r = good;
        int *f[] = { &r.lattice, &r.periods, &r.rounds, &r.steps };
        *f[bad[k].field] = bad[k].value;
        ck_assert_int_eq(gf_mix_restore_density(fl.m, &r, work, bytes, NULL, &w), GF_ERR_ARG);
        ck_assert_str_eq(w.key, bad[k].key);
        ck_assert_ptr_nonnull(w.accepted);
    }
    ck_assert_uint_eq(gf_mix_restore_bytes(fl.m, &(gf_mix_restore_desc){ rho, 0, 2, 1, 16 }), 0);
    ck_assert_uint_eq(gf_mix_restore_bytes(NULL, &good), 0);
    ck_assert_int_eq(gf_mix_restore_density(NULL, &good, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "mixer");
    ck_assert_int_eq(gf_mix_restore_density(fl.m, NULL, work, bytes, NULL, &w), GF_ERR_ARG);
    r = good; r.rho = NULL;
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &r, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "rho");
    rho[77] = NAN;
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, work, bytes, NULL, &w), GF_ERR_NANINF);
    ck_assert_str_eq(w.key, "rho");
    ck_assert_int_eq(w.index, 77);
    rho[77] = -0.1f;
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_int_eq(w.index, 77);
    for (int c = 0; c < 160; ++c) rho[c] = 0.0f;
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "rho");
    for (int c = 0; c < 160; ++c) rho[c] = 0.5f;
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, NULL, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "work");
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, work, bytes / 2, NULL, &w), GF_ERR_CAPACITY);
    ck_assert_str_eq(w.key, "size");
    gf_mix_velocity(fl.m, 2.6f, 0.5f, 0.3, &vx1, &vy1);
    ck_assert(vx1 == vx0 && vy1 == vy0);
    char *odd = malloc(bytes + 1);   /* any base: gf_mix_restore_bytes holds the slack of aligning it */
    ck_assert_int_eq(gf_mix_restore_density(fl.m, &good, odd + 1, bytes, NULL, &w), GF_OK);
    free(odd);
    free(work);
    drop_flow(&fl);
}
END_TEST

static void at_rest(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)x; (void)y; (void)t; (void)ctx;
    *u = 0.0; *v = 0.0;
}

START_TEST(test_confine)
{
    /* 10 x 10 cells of 0.5: the bed fills rows 0 .. 4 from column 2 on
     * (rows 0 .. 1 only in columns 0 .. 1); every tracer outside goes to
     * the nearest point of the nearest filled cell, every one inside stays
     * (the same bits) */
    flow fl = make_flow(10, 10, 1, 5.0, 5.0, 1.0, at_rest, NULL);
    init_flow(&fl);
    float rho[100];
    for (int j = 0; j < 10; ++j)
        for (int i = 0; i < 10; ++i) rho[j * 10 + i] = (j < 5 && i >= 2) || j < 2 ? 0.6f : 0.0f;
    enum { N = 6 };
    float x[N] = { 2.3f, 4.1f, 0.3f, 0.7f, 1.3f, 3.9f }, y[N] = { 4.2f, 1.1f, 0.4f, 1.8f, 1.2f, 2.4f };
    /* above the bed (col 4, row 8): to row 4, x kept; inside; inside (col 0, row 0); col 1, row 3: to
     * row 1 straight down (2 steps) before col 2 (1 step): col 2, y kept; col 2, row 2: inside; inside */
    const float wx[N] = { 2.3f, 4.1f, 0.3f, 1.0005f, 1.3f, 3.9f };
    const float wy[N] = { 2.4995f, 1.1f, 0.4f, 1.8f, 1.2f, 2.4f };
    const size_t bytes = gf_mix_confine_bytes(fl.m);
    ck_assert_uint_gt(bytes, 0);
    void *work = malloc(bytes);
    long moved = -1;
    gf_fault w;
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes, &moved, &w), GF_OK);
    ck_assert_int_eq(moved, 2);
    for (int k = 0; k < N; ++k) {
        ck_assert_msg(fabsf(x[k] - wx[k]) < 1e-5f && fabsf(y[k] - wy[k]) < 1e-5f, "tracer %d at (%g, %g), want (%g, %g)",
                      k, x[k], y[k], wx[k], wy[k]);
        const int i = (int)(x[k] / 0.5f), j = (int)(y[k] / 0.5f);
        ck_assert_msg(rho[j * 10 + i] > 0.0f, "tracer %d left outside", k);
    }
    /* refusals leave the tracers as they are */
    float x0[N], y0[N];
    memcpy(x0, x, sizeof x); memcpy(y0, y, sizeof y);
    x[0] = 4.9f; y[0] = 4.9f;   /* outside: would move */
    x0[0] = x[0]; y0[0] = y[0];
    ck_assert_int_eq(gf_mix_confine(fl.m, NULL, x, y, N, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "rho");
    ck_assert_int_eq(gf_mix_confine(NULL, rho, x, y, N, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "mixer");
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, NULL, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "work");
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes / 4, NULL, &w), GF_ERR_CAPACITY);
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, -1, work, bytes, NULL, &w), GF_ERR_ARG);
    rho[55] = NAN;
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes, NULL, &w), GF_ERR_NANINF);
    ck_assert_int_eq(w.index, 55);
    rho[55] = -1.0f;
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert_int_eq(w.index, 55);
    rho[55] = 0.0f;
    y[3] = INFINITY;
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes, NULL, &w), GF_ERR_NANINF);
    ck_assert_int_eq(w.index, 3);
    y[3] = y0[3];
    float zero[100] = { 0 };
    ck_assert_int_eq(gf_mix_confine(fl.m, zero, x, y, N, work, bytes, NULL, &w), GF_ERR_ARG);
    ck_assert(!memcmp(x, x0, sizeof x) && !memcmp(y, y0, sizeof y));
    ck_assert_int_eq(gf_mix_confine(fl.m, rho, x, y, N, work, bytes, &moved, &w), GF_OK);
    ck_assert_int_eq(moved, 1);   /* (4.9, 4.9): col 9, row 9, to row 4 */
    ck_assert(fabsf(x[0] - 4.9f) < 1e-6f && fabsf(y[0] - 2.4995f) < 1e-5f);
    free(work);
    drop_flow(&fl);
}
END_TEST

/* ---- walls, noise drift, fill, indices ---------------------------------- */

static void push_out(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)ctx;
    *u = 3.0 * (x - 5.0) + sin(t);
    *v = -2.0 + 3.0 * (y - 2.0);
}

START_TEST(test_tracers_stay_inside)
{
    /* a flow that pushes out through every wall, and strong noise */
    flow fl = make_flow(10, 4, 5, 10.0, 4.0, 2.0, push_out, NULL);
    fl.d.diffusivity = 5.0f;
    init_flow(&fl);
    enum { N = 5000 };
    float x[N], y[N];
    trng g = { 0x9E3779B97F4A7C15ull ^ (uint64_t)(7) };
    for (int i = 0; i < N; ++i) { x[i] = (float)(10.0 * tr_unif(&g)); y[i] = (float)(4.0 * tr_unif(&g)); }
    for (int rep = 0; rep < 20; ++rep) {
        ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = rep * 2.0, .periods = 1, .steps = 7,
                .noise = rep & 1 })), GF_OK);
        for (int i = 0; i < N; ++i)
            ck_assert_msg(x[i] >= 0.0f && x[i] <= 10.0f && y[i] >= 0.0f && y[i] <= 4.0f,
                          "tracer %d at (%g, %g)", i, x[i], y[i]);
    }
    /* the interpolated normal velocity vanishes on the walls */
    float u, v;
    gf_mix_velocity(fl.m, 0.0f, 2.0f, 0.3, &u, &v);
    ck_assert_float_eq_tol(u, 0.0f, 1e-6f);
    gf_mix_velocity(fl.m, 10.0f, 1.0f, 0.3, &u, &v);
    ck_assert_float_eq_tol(u, 0.0f, 1e-6f);
    gf_mix_velocity(fl.m, 3.0f, 0.0f, 0.3, &u, &v);
    ck_assert_float_eq_tol(v, 0.0f, 1e-6f);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_drift_keeps_density)
{
    /* At rest, with rho rising linearly with height (1 to 3) and D = 0.05,
     * tracers seeded in proportion to rho keep that profile under noise: the
     * drift grad(rho D) / rho balances the diffusion. Without it they would
     * spread evenly. Chi-square of 10 height bins after a diffusion time
     * H^2 / D against the seeded profile, 9 degrees of freedom: below 30
     * (p = 0.0004); a uniform end state gives thousands. */
    flow fl = make_flow(8, 20, 1, 8.0, 10.0, 1.0, at_rest, NULL);
    fl.rho = malloc(8 * 20 * sizeof(float));
    for (int j = 0; j < 20; ++j)
        for (int i = 0; i < 8; ++i) fl.rho[j * 8 + i] = 1.0f + 2.0f * (j + 0.5f) / 20.0f;
    fl.d.rho = fl.rho;
    fl.d.diffusivity = 0.05f;
    init_flow(&fl);
    enum { N = 40000 };
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    ck_assert_int_eq(gf_mix_seed(fl.m, x, y, N), GF_OK);
    ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 2000, .steps = 2,
            .noise = 1 })), GF_OK);
    double chi = 0.0;
    for (int b = 0; b < 10; ++b) {
        long k = 0;
        for (int i = 0; i < N; ++i) k += (int)(y[i] / 1.0f) == b;
        double lo = b * 1.0, hi = lo + 1.0;   /* rho = 1 + 0.2 y: mass share of the bin */
        double e = N * ((hi - lo) + 0.1 * (hi * hi - lo * lo)) / (10.0 + 0.1 * 100.0);
        chi += (k - e) * (k - e) / e;
    }
    ck_assert_msg(chi < 30.0, "chi-square %g against the density profile", chi);
    free(x); free(y);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_seed_density)
{
    /* Seeding by a given density, not the frames' average: the frames say
     * rho = 1 everywhere, the given density is 0 in the bottom half and
     * rises linearly (0 to 3) along x in the top half. Every tracer lies in
     * the top half, and the counts of the 8 columns of cells follow the
     * linear profile, N (2 c + 1) / 64, to within one tracer per cell (the
     * seeding is stratified: a cell gets its share to within one; 5 cells a
     * column). Bad input: a negative, a non-finite or an all-zero
     * density, a NULL array. */
    flow fl = make_flow(8, 10, 1, 8.0, 10.0, 1.0, at_rest, NULL);
    init_flow(&fl);
    enum { N = 4000 };
    float rho[80], *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    for (int j = 0; j < 10; ++j)
        for (int i = 0; i < 8; ++i) rho[j * 8 + i] = j < 5 ? 0.0f : 3.0f * (i + 0.5f) / 8.0f;
    ck_assert_int_eq(gf_mix_seed_density(fl.m, rho, x, y, N), GF_OK);
    int col[8] = { 0 }, below = 0;
    for (int k = 0; k < N; ++k) {
        below += y[k] < 5.0f;
        col[(int)x[k] < 8 ? (int)x[k] : 7]++;
    }
    ck_assert_int_eq(below, 0);
    for (int c = 0; c < 8; ++c) {
        const double e = N * (2.0 * c + 1.0) / 64.0;
        ck_assert_msg(fabs(col[c] - e) <= 5.0, "column %d: %d tracers, expected %g", c, col[c], e);
    }
    rho[13] = -1.0f;
    ck_assert_int_eq(gf_mix_seed_density(fl.m, rho, x, y, N), GF_ERR_ARG);
    rho[13] = NAN;
    ck_assert_int_eq(gf_mix_seed_density(fl.m, rho, x, y, N), GF_ERR_NANINF);
    for (int c = 0; c < 80; ++c) rho[c] = 0.0f;
    ck_assert_int_eq(gf_mix_seed_density(fl.m, rho, x, y, N), GF_ERR_ARG);
    ck_assert_int_eq(gf_mix_seed_density(fl.m, NULL, x, y, N), GF_ERR_ARG);
    free(x); free(y);
    drop_flow(&fl);
}
END_TEST

static void shear(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)x; (void)t; (void)ctx;
    *u = 0.5 + 0.1 * y;
    *v = 0.0;
}

START_TEST(test_empty_cells_filled)
{
    /* the upper half is empty in every frame: its cells take the velocity of
     * the highest filled row (mean of filled neighbours, layer by layer) */
    flow fl = make_flow(6, 10, 2, 6.0, 10.0, 1.0, shear, NULL);
    fl.rho = malloc(6 * 10 * 2 * sizeof(float));
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 6; ++i) fl.rho[(k * 10 + j) * 6 + i] = j < 5 ? 0.8f : 0.0f;
    fl.d.rho = fl.rho;
    fl.d.rho_min = 0.05f;
    init_flow(&fl);
    float u, v;
    for (int j = 5; j < 10; ++j) {
        gf_mix_velocity(fl.m, 3.0f, j + 0.5f, 0.25, &u, &v);
        ck_assert_float_eq_tol(u, 0.5f + 0.1f * 4.5f, 1e-6f);
        ck_assert_float_eq_tol(v, 0.0f, 1e-7f);
    }
    gf_mix_velocity(fl.m, 3.0f, 2.5f, 0.25, &u, &v);
    ck_assert_float_eq_tol(u, 0.5f + 0.1f * 2.5f, 1e-6f);
    /* seeding follows rho: nothing in the empty half */
    float x[1000], y[1000];
    ck_assert_int_eq(gf_mix_seed(fl.m, x, y, 1000), GF_OK);
    for (int i = 0; i < 1000; ++i) ck_assert(y[i] <= 5.0f);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_indices_exact)
{
    /* Against a direct count: one tracer colour pattern on a 4 x 4 sample
     * grid, computed here from the definitions. */
    flow fl = make_flow(4, 4, 1, 4.0, 4.0, 1.0, at_rest, NULL);
    fl.d.sample_cell = 1.0f;
    init_flow(&fl);
    enum { N = 1600 };
    float x[N], y[N];
    uint8_t col[N];
    trng g = { 0x9E3779B97F4A7C15ull ^ (uint64_t)(11) };
    int cnt[16] = { 0 }, one[16] = { 0 }, ones = 0;
    for (int i = 0; i < N; ++i) {
        x[i] = (float)(4.0 * tr_unif(&g));
        y[i] = (float)(4.0 * tr_unif(&g));
        int c = (int)y[i] * 4 + (int)x[i];
        col[i] = tr_unif(&g) < 0.2 + 0.04 * c;
        cnt[c]++; one[c] += col[i]; ones += col[i];
    }
    double p = (double)ones / N, s2 = 0.0;
    for (int c = 0; c < 16; ++c) s2 += cnt[c] * pow((double)one[c] / cnt[c] - p, 2.0);
    s2 /= N;
    double s0 = p * (1 - p), sr = s0 * 16.0 / N;
    double lac, seg;
    ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
    ck_assert_double_eq_tol(lac, (s0 - s2) / (s0 - sr), 1e-12);
    ck_assert_double_eq_tol(seg, s2 / s0, 1e-12);
    /* colours drawn at random: s2 / sr follows chi2_15 / 15 nearly, so
     * Lacey is 1 within 4 sqrt(2 / 15) sr / (s0 - sr) */
    for (int i = 0; i < N; ++i) col[i] = tr_unif(&g) < 0.5;
    ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
    ck_assert_msg(fabs(lac - 1.0) < 4.0 * sqrt(2.0 / 15.0) * (16.0 / N) / (1.0 - 16.0 / N),
                  "random colours: Lacey %g", lac);
    /* segregated by halves: 0 */
    ck_assert_int_eq(gf_mix_colour_halves(fl.m, x, y, N, 1, col), GF_OK);
    ck_assert_int_eq(gf_mix_indices(fl.m, x, y, col, N, &lac, &seg), GF_OK);
    ck_assert_double_eq_tol(lac, 0.0, 0.02);   /* the median height cuts a row of cells */
    drop_flow(&fl);
}
END_TEST

START_TEST(test_enskog)
{
    /* D = sigma sqrt(pi T) / (8 phi chi), chi = (1 - 7 phi / 16) / (1 - phi)^2: at phi = 0.5,
     * chi = 0.78125 / 0.25 = 3.125, T = 0.04, sigma = 1: D = sqrt(0.04 pi) / 12.5 */
    ck_assert_float_eq_tol(gf_mix_enskog_diffusivity(0.5f, 0.04f, 1.0f), (float)(sqrt(0.04 * PI) / 12.5), 1e-6f);
    ck_assert_float_eq(gf_mix_enskog_diffusivity(0.0f, 0.04f, 1.0f), 0.0f);
    ck_assert_float_eq(gf_mix_enskog_diffusivity(0.5f, -1.0f, 1.0f), 0.0f);
}
END_TEST

/* Particles with a known diffusivity D_x(x) = D0 (1 + x / W), D_y = 2 D_x
 * displaced over a period T by a sheared mean map (dx = s y, dy = a sin x)
 * plus Gaussian steps of variance 2 D T per axis: the dispersion field
 * gives D back. The shear spreads the displacements of one cell by
 * (s cy)^2 / 12, two thirds of 2 D_x T here, which must be taken off. */
START_TEST(test_dispersion_recovers_diffusivity)
{
    enum { NX = 10, NY = 8, PER_CELL = 1000 };
    const float cx = 1.0f, cy = 1.0f, T = 2.0f;
    const double D0 = 0.02, sh = 0.8, amp = 0.3, W = NX * cx;
    double *sums = calloc((size_t)NX * NY * GF_MIX_DISP_SUMS, sizeof(double));
    const int n = NX * NY * PER_CELL;
    float *x0 = malloc(sizeof(float) * n), *y0 = malloc(sizeof(float) * n);
    float *x1 = malloc(sizeof(float) * n), *y1 = malloc(sizeof(float) * n);
    trng r = { 0x9e3779b97f4a7c15ull };
    for (int k = 0; k < n; ++k) {
        x0[k] = (float)(tr_unif(&r) * W);
        y0[k] = (float)(tr_unif(&r) * NY * cy);
        const double Dx = D0 * (1.0 + x0[k] / W), Dy = 2.0 * Dx;
        x1[k] = (float)(x0[k] + sh * y0[k] + sqrt(2.0 * Dx * T) * tr_gauss(&r));
        y1[k] = (float)(y0[k] + amp * sin(x0[k]) + sqrt(2.0 * Dy * T) * tr_gauss(&r));
    }
    ck_assert_int_eq(gf_mix_dispersion_add((&(gf_mix_moves_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy, .x0 = x0,
            .y0 = y0, .x1 = x1, .y1 = y1, .n = n }), sums), GF_OK);
    float *D = malloc(sizeof(float) * NX * NY), *Dx = malloc(sizeof(float) * NX * NY);
    float *Dy = malloc(sizeof(float) * NX * NY);
    gf_mix_dispersion_stats st;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 1, .min_dof = 100.0 }), D, Dx, Dy, &st), GF_OK);
    ck_assert_double_eq_tol(st.samples, n, 0.5);
    /* interior cells: a 3 x 3 block pools about 9000 samples, whose raw
     * variance (1.5 times 2 D_x T with the shear's spread) has a relative
     * standard error of sqrt(2 / 9000) = 1.5 %, 2.2 % of D_x; 9 % is four
     * of them */
    for (int j = 1; j < NY - 1; ++j)
        for (int i = 1; i < NX - 1; ++i) {
            const size_t c = (size_t)j * NX + i;
            const double want = D0 * (1.0 + (i + 0.5) * cx / W);
            ck_assert_msg(close_rel(Dx[c], want, 0.09), "D_x of cell (%d, %d): %g, want %g", i, j, Dx[c], want);
            ck_assert_msg(close_rel(Dy[c], 2.0 * want, 0.09), "D_y of cell (%d, %d): %g, want %g", i, j, Dy[c],
                          2.0 * want);
            ck_assert_float_eq_tol(D[c], 0.5f * (Dx[c] + Dy[c]), 1e-6f * D[c]);
        }
    /* the whole grid: 80 000 samples, 0.7 % standard error; the mean D_x is 1.5 D0 */
    ck_assert_msg(close_rel(st.dx, 1.5 * D0, 0.03), "grid D_x %g, want %g", st.dx, 1.5 * D0);
    ck_assert_msg(close_rel(st.dy, 3.0 * D0, 0.03), "grid D_y %g, want %g", st.dy, 3.0 * D0);
    /* the spread taken off: (s cy)^2 / 12 + <(a cos x)^2> / 12 of a raw
     * variance of 2 (1.5 D0) T + 2 (3 D0) T plus that: 0.057 / 0.417 = 0.137 */
    ck_assert_msg(fabs(st.bias_share - 0.137) < 0.01, "bias share %g, want 0.137", st.bias_share);
    /* a cell never visited takes the grid's value */
    memset(sums + (size_t)(3 * NX + 4) * GF_MIX_DISP_SUMS, 0, sizeof(double) * GF_MIX_DISP_SUMS);
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 0, .min_dof = 100.0 }), D, Dx, Dy, &st), GF_OK);
    ck_assert_float_eq_tol(Dx[3 * NX + 4], (float)st.dx, 1e-6f);
    /* bad input: named statuses, nothing added */
    x0[7] = NAN;
    ck_assert_int_eq(gf_mix_dispersion_add((&(gf_mix_moves_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy, .x0 = x0,
            .y0 = y0, .x1 = x1, .y1 = y1, .n = n }), sums), GF_ERR_NANINF);
    ck_assert_double_eq(sums[GF_MIX_DISP_N], sums[GF_MIX_DISP_N]);
    const double before = st.samples;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 0, .min_dof = 100.0 }), D, NULL, NULL, &st), GF_OK);
    ck_assert_double_eq(st.samples, before);
    ck_assert_int_eq(gf_mix_dispersion_add((&(gf_mix_moves_desc){ .nx = 0, .ny = NY, .cx = cx, .cy = cy, .x0 = x0,
            .y0 = y0, .x1 = x1, .y1 = y1, .n = n }), sums), GF_ERR_ARG);
    ck_assert_int_eq(gf_mix_dispersion_add((&(gf_mix_moves_desc){ .nx = NX, .ny = NY, .cx = -1.0f, .cy = cy, .x0 = x0,
            .y0 = y0, .x1 = x1, .y1 = y1, .n = n }), sums), GF_ERR_ARG);
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = 0.0f, .sums = sums, .pool = 0, .min_dof = 1.0 }), D, NULL, NULL, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 65, .min_dof = 1.0 }), D, NULL, NULL, NULL), GF_ERR_ARG);
    sums[5 * GF_MIX_DISP_SUMS + GF_MIX_DISP_XX] = -1.0;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 0, .min_dof = 1.0 }), D, NULL, NULL, NULL), GF_ERR_ARG);
    sums[5 * GF_MIX_DISP_SUMS + GF_MIX_DISP_XX] = INFINITY;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = cx, .cy = cy,
            .period = T, .sums = sums, .pool = 0, .min_dof = 1.0 }), D, NULL, NULL, NULL), GF_ERR_NANINF);
    free(sums); free(x0); free(y0); free(x1); free(y1); free(D); free(Dx); free(Dy);
}
END_TEST

/* Neighbour pairs a distance l apart, their relative displacement over
 * sqrt 2 over a period T: a strain of the mean map (dx = s r_y, dy = a r_x
 * for a separation r) plus each particle's own Gaussian steps of variance
 * 2 D T per axis. The strain's part has a cell mean of 0 and no gradient,
 * so the g^2 / 12 of a one-particle map cannot see it; the same pairs under
 * the mean map alone (flow sums, noise-free) carry it, and taking their
 * variance off gives D back. */
static void strained_pairs(double *sums, int nx, int ny, int n, double D, int noisy, trng *r)
{
    const double s = 0.5, a = 0.4, l = 1.0, T = 2.0;
    float *x0 = malloc(sizeof(float) * n), *y0 = malloc(sizeof(float) * n);
    float *x1 = malloc(sizeof(float) * n), *y1 = malloc(sizeof(float) * n);
    for (int k = 0; k < n; ++k) {
        x0[k] = (float)(tr_unif(r) * nx);
        y0[k] = (float)(tr_unif(r) * ny);
        const double th = 2.0 * PI * tr_unif(r), rx = l * cos(th), ry = l * sin(th);
        const double Dx = D * (1.0 + x0[k] / nx), Dy = 2.0 * Dx;
        x1[k] = (float)(x0[k] + s * ry / sqrt(2.0) + (noisy ? sqrt(2.0 * Dx * T) * tr_gauss(r) : 0.0));
        y1[k] = (float)(y0[k] + a * rx / sqrt(2.0) + (noisy ? sqrt(2.0 * Dy * T) * tr_gauss(r) : 0.0));
    }
    ck_assert_int_eq(gf_mix_dispersion_add((&(gf_mix_moves_desc){ .nx = nx, .ny = ny, .cx = 1.0f, .cy = 1.0f, .x0 = x0,
            .y0 = y0, .x1 = x1, .y1 = y1, .n = n }), sums), GF_OK);
    free(x0); free(y0); free(x1); free(y1);
}

START_TEST(test_dispersion_less_the_flow)
{
    enum { NX = 10, NY = 8, PER_CELL = 1000 };
    const float T = 2.0f;
    const double D0 = 0.02;
    double *g = calloc((size_t)NX * NY * GF_MIX_DISP_SUMS, sizeof(double));
    double *f = calloc((size_t)NX * NY * GF_MIX_DISP_SUMS, sizeof(double));
    trng r = { 0x243f6a8885a308d3ull };
    strained_pairs(g, NX, NY, NX * NY * PER_CELL, D0, 1, &r);
    strained_pairs(f, NX, NY, NX * NY * 2 * PER_CELL, D0, 0, &r);
    float *D = malloc(sizeof(float) * NX * NY), *Dx = malloc(sizeof(float) * NX * NY);
    float *Dy = malloc(sizeof(float) * NX * NY);
    gf_mix_dispersion_stats st;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = 1.0f, .cy = 1.0f,
            .period = T, .sums = g, .flow_sums = f, .pool = 1, .min_dof = 100.0 }), D, Dx, Dy, &st), GF_OK);
    /* the flow's own: (s l)^2 / 4 and (a l)^2 / 4 over 2 T */
    ck_assert_msg(close_rel(st.flow_dx, 0.25 * 0.25 / 4.0, 0.02), "flow D_x %g, want %g", st.flow_dx, 0.25 / 16.0);
    ck_assert_msg(close_rel(st.flow_dy, 0.16 * 0.25 / 4.0, 0.02), "flow D_y %g, want %g", st.flow_dy, 0.16 / 16.0);
    /* the grains' raw: their own 1.5 D0, 3 D0 and the flow's */
    ck_assert_msg(close_rel(st.raw_dx, 1.5 * D0 + 0.25 / 16.0, 0.03), "raw D_x %g", st.raw_dx);
    ck_assert_msg(close_rel(st.raw_dy, 3.0 * D0 + 0.16 / 16.0, 0.03), "raw D_y %g", st.raw_dy);
    /* a 3 x 3 block: 9000 grain samples of a raw variance 1.5 (x) and 1.2
     * (y) times 2 D T, 18 000 flow samples: a standard error of about 3 %
     * of D_x and 2 % of D_y; 12 % is four of them */
    for (int j = 1; j < NY - 1; ++j)
        for (int i = 1; i < NX - 1; ++i) {
            const size_t c = (size_t)j * NX + i;
            const double want = D0 * (1.0 + (i + 0.5) / NX);
            ck_assert_msg(close_rel(Dx[c], want, 0.12), "D_x of cell (%d, %d): %g, want %g", i, j, Dx[c], want);
            ck_assert_msg(close_rel(Dy[c], 2.0 * want, 0.12), "D_y of cell (%d, %d): %g, want %g", i, j, Dy[c],
                          2.0 * want);
        }
    ck_assert_msg(close_rel(st.dx, 1.5 * D0, 0.03), "grid D_x %g, want %g", st.dx, 1.5 * D0);
    ck_assert_msg(close_rel(st.dy, 3.0 * D0, 0.03), "grid D_y %g, want %g", st.dy, 3.0 * D0);
    /* without the flow's pairs the strain counts as diffusion: D_x too
     * large by the flow's 0.0156, half the grains' own */
    gf_mix_dispersion_stats s0;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = 1.0f, .cy = 1.0f,
            .period = T, .sums = g, .pool = 1, .min_dof = 100.0 }), D, Dx, Dy, &s0), GF_OK);
    ck_assert_msg(s0.dx > 1.3 * st.dx, "without the flow D_x %g, with %g", s0.dx, st.dx);
    /* a flow stronger than the grains' motion: 0, never negative */
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = 1.0f, .cy = 1.0f,
            .period = T, .sums = f, .flow_sums = g, .pool = 1, .min_dof = 100.0 }), D, Dx, Dy, &st), GF_OK);
    for (int c = 0; c < NX * NY; ++c) ck_assert_float_eq(D[c], 0.0f);
    /* bad flow sums: named statuses */
    f[3 * GF_MIX_DISP_SUMS + GF_MIX_DISP_YY] = NAN;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = 1.0f, .cy = 1.0f,
            .period = T, .sums = g, .flow_sums = f, .pool = 1, .min_dof = 100.0 }), D, NULL, NULL, NULL),
                     GF_ERR_NANINF);
    f[3 * GF_MIX_DISP_SUMS + GF_MIX_DISP_YY] = -1.0;
    ck_assert_int_eq(gf_mix_dispersion_field((&(gf_mix_dispersion_desc){ .nx = NX, .ny = NY, .cx = 1.0f, .cy = 1.0f,
            .period = T, .sums = g, .flow_sums = f, .pool = 1, .min_dof = 100.0 }), D, NULL, NULL, NULL), GF_ERR_ARG);
    free(g); free(f); free(D); free(Dx); free(Dy);
}
END_TEST

START_TEST(test_bad_input)
{
    flow fl = make_flow(6, 5, 3, 6.0, 5.0, 1.0, shear, NULL);
    gf_fault w;
    /* NaN and infinity in a velocity: named with their index */
    fl.vx[17] = NAN;
    ck_assert_int_eq(gf_mix_check(&fl.d, &w), GF_ERR_NANINF);
    ck_assert_str_eq(w.key, "vx");
    ck_assert_int_eq(w.index, 17);
    ck_assert_uint_eq(gf_mix_bytes(&fl.d), 0);
    fl.vx[17] = 0.0f;
    fl.vy[89] = INFINITY;
    ck_assert_int_eq(gf_mix_check(&fl.d, &w), GF_ERR_NANINF);
    ck_assert_str_eq(w.key, "vy");
    ck_assert_int_eq(w.index, 89);
    fl.vy[89] = 0.0f;
    /* the wrong size: a grid of one cell, no frames, no period */
    gf_mix_flow_desc d = fl.d;
    d.nx = 1;
    ck_assert_int_eq(gf_mix_check(&d, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "nx");
    d = fl.d; d.frames = 0;
    ck_assert_int_eq(gf_mix_check(&d, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "frames");
    d = fl.d; d.period = -1.0f;
    ck_assert_int_eq(gf_mix_check(&d, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "period");
    d = fl.d; d.vy = NULL;
    ck_assert_int_eq(gf_mix_check(&d, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "vy");
    d = fl.d; d.diffusivity = NAN;
    ck_assert_int_eq(gf_mix_check(&d, &w), GF_ERR_ARG);
    ck_assert_str_eq(w.key, "diffusivity");
    /* a short buffer */
    size_t bytes = gf_mix_bytes(&fl.d);
    void *buf = malloc(bytes);
    gf_mixer *m;
    ck_assert_int_eq(gf_mix_init(&m, &fl.d, buf, bytes / 2, &w), GF_ERR_CAPACITY);
    ck_assert_ptr_null(m);
    ck_assert_int_eq(gf_mix_init(&m, &fl.d, buf, bytes, &w), GF_OK);
    /* a NaN tracer: refused, nothing moved */
    float x[3] = { 1.0f, NAN, 2.0f }, y[3] = { 1.0f, 1.0f, 1.0f };
    ck_assert_int_eq(gf_mix_advect(m, x, y, 3, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 1, .steps = 4,
            .noise = 0 })), GF_ERR_NANINF);
    ck_assert_float_eq(x[0], 1.0f);
    ck_assert_float_eq(x[2], 2.0f);
    ck_assert_int_eq(gf_mix_advect(m, x, y, 3, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 1, .steps = 0,
            .noise = 0 })), GF_ERR_NANINF);
    x[1] = 3.0f;
    ck_assert_int_eq(gf_mix_advect(m, x, y, 3, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 1, .steps = 0,
            .noise = 0 })), GF_ERR_ARG);
    float lam[3];
    ck_assert_int_eq(gf_mix_ftle(m, x, y, 3, (&(gf_mix_ftle_desc){ .t0 = 0.0, .periods = 1, .steps = 4,
            .delta = 0.0f }), lam), GF_ERR_ARG);
    uint8_t col[3] = { 1, 1, 1 };
    double l, s;
    ck_assert_int_eq(gf_mix_indices(m, x, y, col, 3, &l, &s), GF_ERR_ARG);   /* one colour only */
    free(buf);
    drop_flow(&fl);
}
END_TEST

/* ---- frame phase --------------------------------------------------------- */

typedef struct osc { double U, T; } osc;

/* spatially uniform, oscillating in time: u = U cos(2 pi t / T), v = 0 */
static void oscillate(double x, double y, double t, const void *ctx, double *u, double *v)
{
    (void)x; (void)y;
    const osc *p = ctx;
    *u = p->U * cos(2.0 * PI * t / p->T);
    *v = 0.0;
}

/* The mixer's reading of centre-sampled frames: frame k holds u((k + 1/2) T / F),
 * linear in between (periodically wrapped). Computed here independently. */
static double osc_interp(const osc *p, int F, double t)
{
    double s = t / p->T * F - 0.5, k = floor(s), a = s - k;
    double u0 = p->U * cos(2.0 * PI * (k + 0.5) / F), u1 = p->U * cos(2.0 * PI * (k + 1.5) / F);
    return u0 + a * (u1 - u0);
}

/* Integral of osc_interp over [0, t] for t a multiple of T / (2F): the
 * breakpoints (k + 1/2) T / F are multiples of T / (2F), so the trapezoid
 * rule with that step is exact for the piecewise-linear interpolant. */
static double osc_interp_integral(const osc *p, int F, double t)
{
    const double hs = p->T / (2.0 * F);
    const long n = lround(t / hs);
    double sum = 0.0;
    for (long i = 0; i < n; ++i) sum += 0.5 * hs * (osc_interp(p, F, i * hs) + osc_interp(p, F, (i + 1) * hs));
    return sum;
}

/* The frames are phase-resolved at their centres, (k + 1/2) T / F (as the
 * fields sampler writes them): a uniform u(t) = U cos(2 pi t / T) sampled
 * there must come back from gf_mix_velocity and move a tracer as the
 * analytic x0 + U T / (2 pi) sin(2 pi t / T). Reading the frames at k T / F
 * (or any shift of a fraction of a frame) shifts u in time by T / (2F). */
START_TEST(test_frame_phase_centres)
{
    enum { F = 16, NX = 16, NY = 4, STEPS = 128 };
    const osc p = { 0.2 * PI, 1.0 };               /* amplitude U T / (2 pi) = 0.1 */
    flow fl = make_flow(NX, NY, F, 1.0, 0.25, p.T, oscillate, &p);
    init_flow(&fl);
    /* piecewise-linear interpolation error of cos: h^2 / 8 max|u''| with
     * h = T / F, i.e. U (2 pi / F)^2 / 8 = 0.0193 U (F = 16). A shift of the
     * frames by half a frame moves u by up to U sin(pi / F) = 0.195 U (10x),
     * a quarter frame by U sin(pi / 2F) = 0.098 U (5x). */
    const double tol_u = p.U * (2.0 * PI / F) * (2.0 * PI / F) / 8.0;
    const float x0 = 0.45f, y0 = 0.125f;          /* >= 6 cells from the side walls, mid-height */
    double worst = 0.0;
    for (int j = -8; j < 8 * F + 8; ++j) {        /* eighths of a frame, across the wrap at t = 0 and t = T */
        const double t = j * p.T / (8.0 * F);
        float u, v;
        gf_mix_velocity(fl.m, x0, y0, t, &u, &v);
        const double exact = p.U * cos(2.0 * PI * t / p.T);
        ck_assert_msg(fabs(u - osc_interp(&p, F, t)) < 2e-6,
                      "t = %g: u = %.7f, centre-sampled interpolant %.7f", t, u, osc_interp(&p, F, t));
        ck_assert_msg(fabs(u - exact) <= tol_u + 1e-6, "t = %g: u = %.6f, U cos(2 pi t / T) = %.6f (tol %.4f)", t, u, exact,
                      tol_u);
        ck_assert_float_eq_tol(v, 0.0f, 1e-7f);
        if (fabs(u - exact) > worst) worst = fabs(u - exact);
    }
    /* at the frames' centres the frames' own values */
    for (int k = 0; k < F; ++k) {
        float u, v;
        gf_mix_velocity(fl.m, x0, y0, (k + 0.5) * p.T / F, &u, &v);
        ck_assert_float_eq_tol(u, (float)(p.U * cos(2.0 * PI * (k + 0.5) / F)), 1e-6f);
    }
    /* displacement from t = 0 over T/8, T/4, T/2, 3T/4: RK4 steps of T / 128
     * put the breakpoints on step boundaries and integrate the linear pieces
     * exactly, so x - x0 is the interpolant's integral to float rounding; the
     * interpolant's integral is within t U (2 pi / F)^2 / 8 of the analytic
     * one (0.0030 at t = T/4, amplitude 0.1). A half-frame shift changes the
     * displacement at T/4 by 0.1 (1 - cos(pi/16) + sin(pi/16)) = 0.021 (7x),
     * a quarter frame by 0.010 (3.4x); at T/2 by 0.039 and 0.020. */
    static const int lasts[4] = { 16, 32, 64, 96 };
    for (int c = 0; c < 4; ++c) {
        float x = x0, y = y0;
        ck_assert_int_eq(gf_mix_advect_steps(fl.m, &x, &y, 1, (&(gf_mix_steps_desc){ .t0 = 0.0, .steps = STEPS,
                .first = 0, .last = lasts[c], .noise = 0 })), GF_OK);
        const double t = lasts[c] * p.T / STEPS;
        const double exact = p.U * p.T / (2.0 * PI) * sin(2.0 * PI * t / p.T);
        const double interp = osc_interp_integral(&p, F, t);
        const double tol_x = t * tol_u;
        ck_assert_msg(fabs((x - x0) - interp) < 1e-5, "t = %g: dx = %.7f, interpolant's integral %.7f", t, x - x0,
                      interp);
        ck_assert_msg(fabs((x - x0) - exact) <= tol_x, "t = %g: dx = %.6f, U T / (2 pi) sin = %.6f (tol %.4f)", t,
                      x - x0, exact, tol_x);
        ck_assert_float_eq_tol(y, y0, 1e-6f);
    }
    fprintf(stderr, "frame phase: worst |u - U cos| %.4f U (tol %.4f U)\n", worst / p.U, tol_u / p.U);
    drop_flow(&fl);
}
END_TEST

/* Same bits on every SIMD level: the flow's loops vectorise without
 * reordering any sum, and the noise draws are scalar. The hash of the
 * tracers after three noisy periods of the double gyre is the build's
 * golden value (tests/meson.build), which every level must reproduce. */
START_TEST(test_determinism)
{
    gyre g = { 0.1, 0.25, 2.0 * PI / 10.0 };
    flow fl = make_flow(60, 30, 8, 2.0, 1.0, 10.0, gyre_field, &g);
    fl.d.diffusivity = 1e-4f;
    init_flow(&fl);
    enum { N = 3000 };
    float x[N], y[N];
    ck_assert_int_eq(gf_mix_seed(fl.m, x, y, N), GF_OK);
    ck_assert_int_eq(gf_mix_advect(fl.m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 3, .steps = 37,
            .noise = 1 })), GF_OK);
    uint64_t h = 0xcbf29ce484222325ull;
    for (int i = 0; i < N; ++i) {
        uint32_t a, b;
        memcpy(&a, &x[i], 4);
        memcpy(&b, &y[i], 4);
        h = (h ^ a) * 0x100000001b3ull;
        h = (h ^ b) * 0x100000001b3ull;
    }
    fprintf(stderr, "mix hash 0x%016llx (simd %s)\n", (unsigned long long)h, gf_simd_level());
#ifdef GF_TEST_MIX_GOLDEN
    ck_assert_msg(h == GF_TEST_MIX_GOLDEN, "hash 0x%016llx, golden 0x%016llx", (unsigned long long)h,
                  (unsigned long long)GF_TEST_MIX_GOLDEN);
#endif
    drop_flow(&fl);
}
END_TEST

/* ---- the bed's collective motion (gf_mix_eddies) ------------------------ */

#if GF_HAVE_NOISE
/* A lattice of n = 100 x 80 tracers over [0, 50] x [0, 40] (cell centres). */
enum { EDDY_N = 100 * 80 };
static void eddy_lattice(float *x, float *y)
{
    for (int j = 0; j < 80; ++j)
        for (int i = 0; i < 100; ++i) { x[j * 100 + i] = (i + 0.5f) * 0.5f; y[j * 100 + i] = (j + 0.5f) * 0.5f; }
}

/* A mixer at rest over [0, 50] x [0, 40] (with noise, so that eddies are
 * allowed) and the lattice in *x, *y (to free). */
static flow eddy_bed(float **x, float **y)
{
    flow fl = make_flow(10, 8, 1, 50.0, 40.0, 1.0, at_rest, NULL);
    fl.d.diffusivity = 0.01f;
    init_flow(&fl);
    *x = malloc(EDDY_N * sizeof(float));
    *y = malloc(EDDY_N * sizeof(float));
    eddy_lattice(*x, *y);
    return fl;
}

/* The box means of dx^2 and dy^2 of e's displacement of the lattice x0, y0
 * (EDDY_N points), over the draws of periods 0 .. 299; x, y scratch. */
static void eddy_mean_squares(const flow *fl, const float *x0, const float *y0, float *x, float *y,
                              const gf_mix_eddy_desc *e, double *sx, double *sy)
{
    enum { N = EDDY_N };
    *sx = *sy = 0.0;
    for (uint64_t p = 0; p < 300; ++p) {
        memcpy(x, x0, sizeof(float) * N); memcpy(y, y0, sizeof(float) * N);
        ck_assert_int_eq(gf_mix_eddies(fl->m, x, y, N, e, p), GF_OK);
        for (int i = 0; i < N; ++i) {
            *sx += (double)(x[i] - x0[i]) * (x[i] - x0[i]);
            *sy += (double)(y[i] - y0[i]) * (y[i] - y0[i]);
        }
    }
    *sx /= 300.0 * N; *sy /= 300.0 * N;
}

START_TEST(test_eddies_mean_square)
{
    /* The box mean of dx^2 and of dy^2 is msd in expectation: over 300
     * periods' draws of a lattice it is within 8 % (measured: 0.0394, with
     * dx^2 0.0411 and dy^2 0.0377). dx and dy each carry half of it within 25 % (the box has
     * 1.25 times more modes across than up). */
    enum { N = EDDY_N };
    float *x0, *y0;
    flow fl = eddy_bed(&x0, &y0);
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    const gf_mix_eddy_desc e = { .msd = 0.04f, .length = 7.0f, .height = 40.0f, .seed = 5 };
    double sx, sy;
    eddy_mean_squares(&fl, x0, y0, x, y, &e, &sx, &sy);
    ck_assert_msg(fabs(0.5 * (sx + sy) / 0.04 - 1.0) < 0.08, "mean square %g per component, expected 0.04", 0.5 * (sx + sy));
    ck_assert_msg(sx > 0.75 * 0.04 && sy > 0.75 * 0.04 && sx < 1.25 * 0.04 && sy < 1.25 * 0.04,
                  "dx^2 %g, dy^2 %g: not near 0.04 each", sx, sy);
    free(x0); free(y0); free(x); free(y);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_eddies_ratio)
{
    /* With a ratio the spectrum is stretched along one axis: over 300
     * periods' draws of a lattice, dy^2 / dx^2 is the ratio asked for (10
     * and 0.1) within 25 %, the mean of the two is msd within 8 %, and the
     * field stays divergence-free (a uniform lattice stays uniform after
     * 100 periods of ratio 10: distance from uniform below 0.05). */
    enum { N = EDDY_N };
    float *x0, *y0;
    flow fl = eddy_bed(&x0, &y0);
    float *x = malloc(N * sizeof(float)), *y = malloc(N * sizeof(float));
    const float ratios[2] = { 10.0f, 0.1f };
    for (int q = 0; q < 2; ++q) {
        const gf_mix_eddy_desc e = { .msd = 0.04f, .length = 7.0f, .height = 40.0f, .seed = 5, .ratio = ratios[q] };
        double sx, sy;
        eddy_mean_squares(&fl, x0, y0, x, y, &e, &sx, &sy);
        fprintf(stderr, "eddies of ratio %g: dx^2 %g, dy^2 %g (ratio %g)\n", ratios[q], sx, sy, sy / sx);
        ck_assert_msg(fabs(sy / sx / ratios[q] - 1.0) < 0.25, "ratio %g, asked %g", sy / sx, ratios[q]);
        ck_assert_msg(fabs(0.5 * (sx + sy) / 0.04 - 1.0) < 0.08, "mean square %g per component", 0.5 * (sx + sy));
    }
    const gf_mix_eddy_desc e = { .msd = 0.5f, .length = 7.0f, .height = 40.0f, .seed = 9, .ratio = 10.0f };
    memcpy(x, x0, sizeof(float) * N); memcpy(y, y0, sizeof(float) * N);
    for (uint64_t p = 0; p < 100; ++p) ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &e, p), GF_OK);
    int cnt[80] = { 0 };
    int inside = 0;
    for (int i = 0; i < N; ++i) {
        if (y[i] >= 40.0f) continue;
        const int a = (int)(x[i] / 5.0f) > 9 ? 9 : (int)(x[i] / 5.0f), b = (int)(y[i] / 5.0f) > 7 ? 7 : (int)(y[i] / 5.0f);
        cnt[b * 10 + a]++;
        ++inside;
    }
    double dist = 0.0;
    for (int c = 0; c < 80; ++c) dist += fabs((double)cnt[c] / inside - 1.0 / 80.0);
    fprintf(stderr, "eddies of ratio 10, 100 periods: distance from uniform %g\n", 0.5 * dist);
    ck_assert_msg(0.5 * dist < 0.05, "distance from uniform %g", 0.5 * dist);
    free(x0); free(y0); free(x); free(y);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_eddies_keep_density)
{
    /* Divergence-free: 150 periods of displacements of rms 0.7 (as large as
     * the grains' collective motion in a period at Gamma 2.5) keep a uniform
     * lattice uniform: the total variation distance from uniform over
     * 10 x 8 boxes stays below 0.05 (measured 0.010; independent draws of
     * 8000 tracers would give about 0.04). The field with its y part's sign
     * reversed (divergent) gives 0.48. A tracer on a wall or the floor stays
     * on it. */
    enum { N = EDDY_N };
    float *x, *y;
    flow fl = eddy_bed(&x, &y);
    x[0] = 0.0f; y[1] = 0.0f; x[2] = 50.0f;
    const gf_mix_eddy_desc e = { .msd = 0.25f, .length = 7.0f, .height = 40.0f, .seed = 11 };
    for (uint64_t p = 0; p < 150; ++p) ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &e, p), GF_OK);
    int cnt[80] = { 0 };
    for (int i = 0; i < N; ++i) {
        int a = (int)(x[i] / 5.0f), b = (int)(y[i] / 5.0f);
        a = a > 9 ? 9 : a; b = b > 7 ? 7 : b;
        cnt[b * 10 + a]++;
    }
    double d = 0.0;
    for (int c = 0; c < 80; ++c) d += fabs((double)cnt[c] / N - 1.0 / 80);
    ck_assert_msg(0.5 * d < 0.05, "distance from uniform %g after 150 periods", 0.5 * d);
    ck_assert_msg(x[0] == 0.0f && y[1] == 0.0f && x[2] == 50.0f, "off the wall: %g, %g, %g", x[0], y[1], x[2]);
    free(x); free(y);
    drop_flow(&fl);
}
END_TEST

START_TEST(test_eddies_draw)
{
    /* The draw depends on (seed, period) only: the tracers in two parts
     * get the same bits as all at once; another period, another field;
     * msd 0 moves nothing; above the height nothing moves. Bad settings
     * are refused with nothing moved. */
    enum { N = EDDY_N };
    float *x, *y;
    flow fl = eddy_bed(&x, &y);
    float *a = malloc(N * sizeof(float)), *b = malloc(N * sizeof(float));
    memcpy(a, x, sizeof(float) * N); memcpy(b, y, sizeof(float) * N);
    gf_mix_eddy_desc e = { .msd = 0.25f, .length = 7.0f, .height = 30.0f, .seed = 3 };
    ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &e, 7), GF_OK);
    ck_assert_int_eq(gf_mix_eddies(fl.m, a, b, 1000, &e, 7), GF_OK);
    ck_assert_int_eq(gf_mix_eddies(fl.m, a + 1000, b + 1000, N - 1000, &e, 7), GF_OK);
    ck_assert(!memcmp(x, a, sizeof(float) * N) && !memcmp(y, b, sizeof(float) * N));
    for (int i = 0; i < N; ++i)
        if ((i / 100 + 0.5f) * 0.5f >= 30.0f) ck_assert(y[i] == (i / 100 + 0.5f) * 0.5f && x[i] == (i % 100 + 0.5f) * 0.5f);
    ck_assert_int_eq(gf_mix_eddies(fl.m, a, b, N, &e, 8), GF_OK);
    ck_assert(memcmp(x, a, sizeof(float) * N));
    memcpy(a, x, sizeof(float) * N); memcpy(b, y, sizeof(float) * N);
    e.msd = 0.0f;
    ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &e, 9), GF_OK);
    ck_assert(!memcmp(x, a, sizeof(float) * N) && !memcmp(y, b, sizeof(float) * N));
    const gf_mix_eddy_desc bad[] = { { -1.0f, 7.0f, 30.0f, 1, 0.0f }, { 0.1f, 0.0f, 30.0f, 1, 0.0f },
                                     { 0.1f, 7.0f, 0.0f, 1, 0.0f }, { NAN, 7.0f, 30.0f, 1, 0.0f },
                                     { 0.1f, INFINITY, 30.0f, 1, 0.0f }, { 0.1f, 7.0f, 30.0f, 1, -1.0f },
                                     { 0.1f, 7.0f, 30.0f, 1, NAN } };
    const gf_status want[] = { GF_ERR_ARG, GF_ERR_ARG, GF_ERR_ARG, GF_ERR_NANINF, GF_ERR_NANINF, GF_ERR_ARG,
                               GF_ERR_NANINF };
    for (int k = 0; k < 7; ++k) ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &bad[k], 1), want[k]);
    ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, NULL, 1), GF_ERR_ARG);
    x[5] = NAN;
    e.msd = 0.25f;
    ck_assert_int_eq(gf_mix_eddies(fl.m, x, y, N, &e, 1), GF_ERR_NANINF);
    ck_assert(!memcmp(y, b, sizeof(float) * N));
    free(x); free(y); free(a); free(b);
    drop_flow(&fl);
}
END_TEST
#endif

static Suite *mix_suite(void)
{
    Suite *su = suite_create("mix");
    TCase *rot = tcase_create("rotation");
    tcase_add_test(rot, test_rotation_closed_orbits);
    tcase_add_test(rot, test_rotation_no_mixing_without_noise);
    tcase_add_test(rot, test_rotation_noise_diffuses);
    tcase_set_timeout(rot, 120);
    suite_add_tcase(su, rot);
    TCase *gy = tcase_create("gyre");
    tcase_add_test(gy, test_gyre_area);
    tcase_add_test(gy, test_gyre_chaos_and_islands);
    tcase_add_test(gy, test_gyre_mixes_steady_does_not);
    tcase_add_test(gy, test_projection_keeps_density);
    tcase_add_test(gy, test_restore_density);
    tcase_add_test(gy, test_restore_bad_input);
    tcase_set_timeout(gy, 120);
    suite_add_tcase(su, gy);
    TCase *misc = tcase_create("misc");
    tcase_add_test(misc, test_tracers_stay_inside);
    tcase_add_test(misc, test_drift_keeps_density);
    tcase_add_test(misc, test_seed_density);
    tcase_add_test(misc, test_confine);
    tcase_add_test(misc, test_empty_cells_filled);
    tcase_add_test(misc, test_indices_exact);
    tcase_add_test(misc, test_enskog);
    tcase_add_test(misc, test_dispersion_recovers_diffusivity);
    tcase_add_test(misc, test_dispersion_less_the_flow);
    tcase_add_test(misc, test_bad_input);
    tcase_add_test(misc, test_frame_phase_centres);
#if GF_HAVE_NOISE
    tcase_add_test(misc, test_eddies_mean_square);
    tcase_add_test(misc, test_eddies_ratio);
    tcase_add_test(misc, test_eddies_keep_density);
    tcase_add_test(misc, test_eddies_draw);
#endif
    TCase *det = tcase_create("determinism");
    tcase_add_test(det, test_determinism);
    tcase_set_timeout(det, 60);
    suite_add_tcase(su, det);
    tcase_set_timeout(misc, 120);
    suite_add_tcase(su, misc);
    return su;
}

CHECK_MAIN(mix_suite)
