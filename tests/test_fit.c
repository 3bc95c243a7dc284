/*
 * Levenberg-Marquardt and the convection-roll fit against closed-form and
 * independent results.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "builders.h"
#include "test_rng.h"



/* ---- models ------------------------------------------------------------ */

/* xy (the abscissae) and m_exp, a exp(-b x) + c: builders.h */

/* c0 + c1 x + c2 x^2 */
static double m_quad(void *ctx, long i, const double *p, double *d)
{
    double x = ((const xy *)ctx)->x[i];
    if (d) { d[0] = 1.0; d[1] = x; d[2] = x * x; }
    return p[0] + p[1] * x + p[2] * x * x;
}

/* c0 + c1 x + 0 * c2: c2 does not enter */
static double m_line_dead(void *ctx, long i, const double *p, double *d)
{
    double x = ((const xy *)ctx)->x[i];
    if (d) { d[0] = 1.0; d[1] = x; d[2] = 0.0; }
    return p[0] + p[1] * x;
}

/* Rosenbrock residuals (10 (p1 - p0^2), 1 - p0), y = 0 */
static double m_rosen(void *ctx, long i, const double *p, double *d)
{
    (void)ctx;
    if (i == 0) {
        if (d) { d[0] = -20.0 * p[0]; d[1] = 10.0; }
        return 10.0 * (p[1] - p[0] * p[0]);
    }
    if (d) { d[0] = -1.0; d[1] = 0.0; }
    return 1.0 - p[0];
}

/* log(p0 x): undefined for p0 <= 0 */
static double m_log(void *ctx, long i, const double *p, double *d)
{
    double x = ((const xy *)ctx)->x[i];
    if (d) d[0] = 1.0 / p[0];
    return log(p[0] * x);
}

static void grid(double *x, int n, double lo, double hi)
{
    for (int i = 0; i < n; ++i) x[i] = lo + (hi - lo) * i / (n - 1);
}

/* ---- Levenberg-Marquardt ----------------------------------------------- */

START_TEST(test_exp_exact)
{
    enum { N = 50 };
    double x[N], y[N];
    const double tru[3] = { 2.5, 0.7, 0.3 };
    grid(x, N, 0.0, 10.0);
    for (int i = 0; i < N; ++i) y[i] = tru[0] * exp(-tru[1] * x[i]) + tru[2];
    xy c = { x };
    gf_fit_problem pr = { 3, N, m_exp, 1, y, NULL, &c };
    const double p0[3] = { 1.0, 1.0, 0.0 };
    gf_fit_result r;
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_OK);
    ck_assert_int_eq(r.status, GF_OK);
    for (int j = 0; j < 3; ++j) ck_assert_msg(close_rel(r.p[j], tru[j], 1e-6), "p%d = %.12g, true %g", j, r.p[j], tru[j]);
    ck_assert(r.ssr < 1e-20);
    ck_assert(r.r2 > 1.0 - 1e-12);
    ck_assert_int_eq(r.rank, 3);
    ck_assert_int_eq(r.degenerate, 0);
    ck_assert_int_gt(r.iterations, 0);
    ck_assert_int_gt(r.evaluations, 0);
}
END_TEST

/* weighted ordinary least squares by normal equations, Gauss-Jordan with
 * partial pivoting: parameters, covariance s^2 (X^T W X)^-1 */
static void ols3(const double *x, const double *y, const double *w, int n, double *c, double se[3], double *ssr)
{
    double M[3][7];
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 7; ++k) M[j][k] = 0.0;
    for (int i = 0; i < n; ++i) {
        double f[3] = { 1.0, x[i], x[i] * x[i] };
        for (int j = 0; j < 3; ++j) {
            for (int k = 0; k < 3; ++k) M[j][k] += w[i] * f[j] * f[k];
            M[j][3] += w[i] * f[j] * y[i];
        }
    }
    for (int j = 0; j < 3; ++j) M[j][4 + j] = 1.0;
    for (int col = 0; col < 3; ++col) {
        int piv = col;
        for (int r = col + 1; r < 3; ++r)
            if (fabs(M[r][col]) > fabs(M[piv][col])) piv = r;
        for (int k = 0; k < 7; ++k) { double t = M[col][k]; M[col][k] = M[piv][k]; M[piv][k] = t; }
        double d = M[col][col];
        for (int k = 0; k < 7; ++k) M[col][k] /= d;
        for (int r = 0; r < 3; ++r) {
            if (r == col) continue;
            double f = M[r][col];
            for (int k = 0; k < 7; ++k) M[r][k] -= f * M[col][k];
        }
    }
    for (int j = 0; j < 3; ++j) c[j] = M[j][3];
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
        double e = y[i] - (c[0] + c[1] * x[i] + c[2] * x[i] * x[i]);
        s += w[i] * e * e;
    }
    *ssr = s;
    for (int j = 0; j < 3; ++j) se[j] = sqrt(s / (n - 3) * M[j][4 + j]);
}

START_TEST(test_quadratic_matches_ols)
{
    enum { N = 60 };
    double x[N], y[N], w[N];
    trng g = { 12345 };
    grid(x, N, -2.0, 3.0);
    for (int i = 0; i < N; ++i) {
        double sig = 0.05 + 0.1 * tr_unif(&g);
        w[i] = 1.0 / (sig * sig);
        y[i] = 1.5 - 0.8 * x[i] + 0.3 * x[i] * x[i] + sig * tr_gauss(&g);
    }
    double c[3], se[3], ssr;
    ols3(x, y, w, N, c, se, &ssr);
    xy ctx = { x };
    for (int analytic = 1; analytic >= 0; --analytic) {
        gf_fit_problem pr = { 3, N, m_quad, analytic, y, w, &ctx };
        const double p0[3] = { 0.0, 0.0, 0.0 };
        gf_fit_result r;
        ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_OK);
        for (int j = 0; j < 3; ++j) {
            ck_assert_msg(close_rel(r.p[j], c[j], 1e-6), "analytic %d: c%d = %.12g, OLS %.12g", analytic, j, r.p[j],
                          c[j]);
            ck_assert_msg(close_rel(r.se[j], se[j], 1e-6), "analytic %d: se%d = %.12g, OLS %.12g", analytic, j,
                          r.se[j], se[j]);
        }
        ck_assert(close_rel(r.ssr, ssr, 1e-9));
        ck_assert(close_rel(r.s2, ssr / (N - 3), 1e-9));
        double sw = 0.0;
        for (int i = 0; i < N; ++i) sw += w[i];
        ck_assert(close_rel(r.rms, sqrt(ssr / sw), 1e-9));
        ck_assert(close_rel(r.r2, gf_fit_r2(y, w, N, ssr), 1e-12));
        ck_assert(r.r2 > 0.9 && r.r2 < 1.0);
        /* covariance symmetric, its diagonal the squared standard errors */
        for (int j = 0; j < 3; ++j) {
            ck_assert(close_rel(r.cov[j][j], r.se[j] * r.se[j], 1e-12));
            for (int k = 0; k < 3; ++k) ck_assert(r.cov[j][k] == r.cov[k][j]);
        }
    }
}
END_TEST

START_TEST(test_rosenbrock)
{
    for (int analytic = 1; analytic >= 0; --analytic) {
        gf_fit_problem pr = { 2, 2, m_rosen, analytic, NULL, NULL, NULL };
        const double p0[2] = { -1.2, 1.0 };
        gf_fit_result r;
        ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_OK);
        ck_assert_msg(fabs(r.p[0] - 1.0) < 1e-6 && fabs(r.p[1] - 1.0) < 1e-6, "analytic %d: (%.12g, %.12g)", analytic,
                      r.p[0], r.p[1]);
        ck_assert(r.ssr < 1e-20);
        ck_assert(isnan(r.s2));             /* two residuals, two parameters: no degrees of freedom */
        ck_assert(isnan(r.r2));             /* no y given */
        ck_assert_int_eq(r.degenerate, 0);
    }
}
END_TEST

START_TEST(test_fd_matches_analytic)
{
    enum { N = 80 };
    double x[N], y[N];
    trng g = { 777 };
    grid(x, N, 0.0, 8.0);
    for (int i = 0; i < N; ++i) y[i] = 3.0 * exp(-0.45 * x[i]) - 0.2 + 0.02 * tr_gauss(&g);
    xy c = { x };
    const double p0[3] = { 1.0, 1.0, 0.0 };
    gf_fit_problem pa = { 3, N, m_exp, 1, y, NULL, &c }, pf = pa;
    pf.analytic = 0;
    gf_fit_result ra, rf;
    ck_assert_int_eq(gf_fit_lm(&pa, NULL, p0, &ra), GF_OK);
    ck_assert_int_eq(gf_fit_lm(&pf, NULL, p0, &rf), GF_OK);
    for (int j = 0; j < 3; ++j) {
        ck_assert_msg(close_rel(rf.p[j], ra.p[j], 1e-6), "p%d: differences %.12g, analytic %.12g", j, rf.p[j], ra.p[j]);
        ck_assert_msg(close_rel(rf.se[j], ra.se[j], 1e-6), "se%d: differences %.12g, analytic %.12g", j, rf.se[j],
                      ra.se[j]);
    }
    ck_assert_int_gt(rf.evaluations, ra.evaluations);
}
END_TEST

START_TEST(test_bad_arguments)
{
    enum { N = 20 };
    double x[N], y[N];
    grid(x, N, 0.0, 4.0);
    for (int i = 0; i < N; ++i) y[i] = 2.0 * exp(-x[i]) + 1.0;
    xy c = { x };
    const double p0[3] = { 1.0, 1.0, 0.0 };
    gf_fit_result r;
    gf_fit_problem pr = { 3, N, m_exp, 1, y, NULL, &c };
    ck_assert_int_eq(gf_fit_lm(NULL, NULL, p0, &r), GF_ERR_ARG);
    ck_assert_int_eq(r.status, GF_ERR_ARG);
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, NULL, &r), GF_ERR_ARG);
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, NULL), GF_ERR_ARG);
    gf_fit_problem q = pr;
    q.model = NULL;
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    q = pr; q.nparams = 0;
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    q = pr; q.nparams = GF_FIT_MAX_PARAMS + 1; q.n = 100;
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    q = pr; q.n = 2;                              /* fewer points than parameters */
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    double w[N];
    for (int i = 0; i < N; ++i) w[i] = i < 2 ? 1.0 : 0.0;   /* only two points count */
    q = pr; q.w = w;
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    w[5] = -1.0;
    ck_assert_int_eq(gf_fit_lm(&q, NULL, p0, &r), GF_ERR_ARG);
    const double pnan[3] = { 1.0, NAN, 0.0 };
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, pnan, &r), GF_ERR_ARG);
    gf_fit_options o = gf_fit_options_defaults();
    o.lower[1] = 2.0; o.upper[1] = 1.0;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_ERR_ARG);
    o = gf_fit_options_defaults(); o.max_iter = 0;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_ERR_ARG);
    o = gf_fit_options_defaults(); o.fd_step = 0.0;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_ERR_ARG);
    o = gf_fit_options_defaults(); o.lambda0 = NAN;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_ERR_ARG);
}
END_TEST

START_TEST(test_nonfinite)
{
    enum { N = 20 };
    double x[N], y[N], w[N];
    grid(x, N, 0.5, 4.0);
    for (int i = 0; i < N; ++i) { y[i] = 2.0 * exp(-x[i]) + 1.0; w[i] = 1.0; }
    xy c = { x };
    const double p0[3] = { 1.0, 1.0, 0.0 };
    gf_fit_result r;
    y[7] = NAN;
    gf_fit_problem pr = { 3, N, m_exp, 1, y, w, &c };
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_ERR_NANINF);
    ck_assert_int_eq(r.status, GF_ERR_NANINF);
    w[7] = 0.0;                                   /* a masked point may hold anything */
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_OK);
    ck_assert(close_rel(r.p[0], 2.0, 1e-6) && close_rel(r.p[1], 1.0, 1e-6) && close_rel(r.p[2], 1.0, 1e-6));
    w[3] = INFINITY;
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_ERR_NANINF);
    /* model undefined at the start point */
    for (int i = 0; i < N; ++i) y[i] = log(3.0 * x[i]);
    gf_fit_problem pl = { 1, N, m_log, 1, y, NULL, &c };
    const double bad = -1.0, good = 1.0;
    ck_assert_int_eq(gf_fit_lm(&pl, NULL, &bad, &r), GF_ERR_NANINF);
    ck_assert_int_eq(gf_fit_lm(&pl, NULL, &good, &r), GF_OK);
    ck_assert(close_rel(r.p[0], 3.0, 1e-9));
    /* ... and by differences */
    pl.analytic = 0;
    ck_assert_int_eq(gf_fit_lm(&pl, NULL, &good, &r), GF_OK);
    ck_assert(close_rel(r.p[0], 3.0, 1e-9));
}
END_TEST

START_TEST(test_singular)
{
    enum { N = 30 };
    double x[N], y[N];
    trng g = { 99 };
    grid(x, N, 0.0, 3.0);
    for (int i = 0; i < N; ++i) y[i] = 0.5 + 2.0 * x[i] + 0.1 * tr_gauss(&g);
    xy c = { x };
    const double p0[3] = { 0.0, 0.0, 1.0 };
    gf_fit_result r;
    /* c2 has no influence on the model */
    gf_fit_problem pr = { 3, N, m_line_dead, 1, y, NULL, &c };
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_ERR_NOCONV);
    ck_assert_int_eq(r.degenerate, 1);
    ck_assert_int_eq(r.rank, 2);
    ck_assert_uint_eq(r.undetermined, 1u << 2);
    ck_assert(isinf(r.se[2]));
    ck_assert(r.p[2] == 1.0);                     /* left where it started */
    /* the determined two are the straight-line fit, with its standard errors */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < N; ++i) { sx += x[i]; sy += y[i]; sxx += x[i] * x[i]; sxy += x[i] * y[i]; }
    double det = N * sxx - sx * sx, b1 = (N * sxy - sx * sy) / det, b0 = (sy - b1 * sx) / N;
    ck_assert(close_rel(r.p[0], b0, 1e-6) && close_rel(r.p[1], b1, 1e-6));
    double s2 = 0.0;
    for (int i = 0; i < N; ++i) s2 += (y[i] - b0 - b1 * x[i]) * (y[i] - b0 - b1 * x[i]);
    ck_assert(close_rel(r.ssr, s2, 1e-9));
    s2 /= N - 2;                                  /* two parameters determined */
    ck_assert(close_rel(r.s2, s2, 1e-9));
    ck_assert(close_rel(r.se[1], sqrt(s2 * N / det), 1e-6));
    ck_assert(close_rel(r.se[0], sqrt(s2 * sxx / det), 1e-6));
    /* same by differences */
    pr.analytic = 0;
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_ERR_NOCONV);
    ck_assert_int_eq(r.degenerate, 1);
    /* every point at the same x: intercept and slope are one combination */
    for (int i = 0; i < N; ++i) x[i] = 1.5;
    gf_fit_problem pq = { 3, N, m_quad, 1, y, NULL, &c };
    ck_assert_int_eq(gf_fit_lm(&pq, NULL, p0, &r), GF_ERR_NOCONV);
    ck_assert_int_eq(r.degenerate, 1);
    ck_assert_int_eq(r.rank, 1);
    ck_assert(fabs(r.p[0] + 1.5 * r.p[1] + 2.25 * r.p[2] - sy / N) < 1e-9);  /* fits the mean */
}
END_TEST

START_TEST(test_max_iter)
{
    gf_fit_problem pr = { 2, 2, m_rosen, 1, NULL, NULL, NULL };
    const double p0[2] = { -1.2, 1.0 };
    gf_fit_options o = gf_fit_options_defaults();
    o.max_iter = 1;
    gf_fit_result r;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_ERR_NOCONV);
    ck_assert_int_eq(r.degenerate, 0);
    ck_assert_int_eq(r.iterations, 1);
    ck_assert(isfinite(r.p[0]) && isfinite(r.p[1]) && isfinite(r.ssr));
    ck_assert(r.ssr < 24.2 * 1.0000001);          /* never worse than the start (SSR 24.2) */
}
END_TEST

START_TEST(test_bounds)
{
    enum { N = 50 };
    double x[N], y[N];
    grid(x, N, 0.0, 10.0);
    for (int i = 0; i < N; ++i) y[i] = 2.5 * exp(-0.7 * x[i]) + 0.3;
    xy c = { x };
    gf_fit_problem pr = { 3, N, m_exp, 1, y, NULL, &c };
    const double p0[3] = { 1.0, 0.2, 0.0 };
    gf_fit_result r;
    /* the decay rate held below its true value: ends on the bound */
    gf_fit_options o = gf_fit_options_defaults();
    o.upper[1] = 0.5;
    gf_status s = gf_fit_lm(&pr, &o, p0, &r);
    ck_assert_int_eq(s, GF_OK);
    ck_assert(r.p[1] == 0.5);
    ck_assert_uint_eq(r.at_bound, 1u << 1);
    pr.analytic = 0;                              /* one-sided differences at the bound */
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_OK);
    ck_assert(r.p[1] == 0.5);
    /* a start outside the box is clamped into it */
    const double out[3] = { 1.0, 3.0, 0.0 };
    ck_assert_int_eq(gf_fit_lm(&pr, &o, out, &r), GF_OK);
    ck_assert(r.p[1] == 0.5);
    /* lower == upper fixes a parameter: the others fit, its se is 0 */
    pr.analytic = 1;
    o = gf_fit_options_defaults();
    o.lower[2] = o.upper[2] = 0.3;
    ck_assert_int_eq(gf_fit_lm(&pr, &o, p0, &r), GF_OK);
    ck_assert(close_rel(r.p[0], 2.5, 1e-6) && close_rel(r.p[1], 0.7, 1e-6) && r.p[2] == 0.3);
    ck_assert(r.se[2] == 0.0);
    ck_assert_int_eq(r.rank, 3);
}
END_TEST

START_TEST(test_r2)
{
    const double y[5] = { 1.0, 2.0, 4.0, 3.0, 5.0 }, w[5] = { 1.0, 2.0, 1.0, 0.0, 3.0 };
    /* weighted mean (1 + 4 + 4 + 15) / 7, SStot by hand */
    double ybar = 24.0 / 7.0, tot = 0.0;
    for (int i = 0; i < 5; ++i) tot += w[i] * (y[i] - ybar) * (y[i] - ybar);
    ck_assert(close_rel(gf_fit_r2(y, w, 5, 1.5), 1.0 - 1.5 / tot, 1e-14));
    ck_assert(close_rel(gf_fit_r2(y, NULL, 5, 2.0), 1.0 - 2.0 / 10.0, 1e-14));   /* SStot = 10 */
    const double flat[3] = { 2.0, 2.0, 2.0 };
    ck_assert(isnan(gf_fit_r2(flat, NULL, 3, 0.0)));
    ck_assert(isnan(gf_fit_r2(NULL, NULL, 3, 0.0)));
    ck_assert(isnan(gf_fit_r2(y, NULL, 0, 0.0)));
}
END_TEST

/* ---- convection roll --------------------------------------------------- */

START_TEST(test_roll_profile)
{
    const double L = 25.0;
    /* small kL: the series limit (u^2 / 6)(1 - 3 s^2) - u^4 (s^4 / 24 - s^2 / 12 + 7 / 360) */
    for (int q = 0; q < 3; ++q) {
        double u = q == 0 ? 1e-6 : (q == 1 ? 1e-3 : 2e-2), k = u / L;
        for (int t = 0; t <= 10; ++t) {
            double s = -1.0 + 0.2 * t, s2 = s * s;
            double lim = u * u / 6.0 * (1.0 - 3.0 * s2) - u * u * u * u * (s2 * s2 / 24.0 - s2 / 12.0 + 7.0 / 360.0);
            double v = gf_fit_roll_profile(1.0, k, 0.0, L, s * L, 0.0);
            ck_assert_msg(fabs(v - lim) <= 1e-9 * u * u, "u %g s %g: %.17g vs limit %.17g", u, s, v, lim);
        }
    }
    ck_assert(gf_fit_roll_profile(1.0, 0.0, 0.0, L, 3.0, 0.0) == 0.0);
    /* moderate kL: the textbook form has no cancellation there */
    for (int t = 0; t <= 10; ++t) {
        double u = 0.5 + 0.4 * t, s = -1.0 + 0.2 * t;
        double direct = 1.0 - u * cosh(u * s) / sinh(u);
        double v = gf_fit_roll_profile(1.0, u / L, 0.0, L, s * L, 0.0);
        ck_assert_msg(fabs(v - direct) <= 1e-13 * fmax(1.0, fabs(direct)), "u %g s %g: %.17g vs %.17g", u, s, v, direct);
    }
    /* both sides of the branch switch at kL = 1 */
    for (int t = 0; t <= 10; ++t) {
        double s = 0.1 * t;
        double a = gf_fit_roll_profile(1.0, (1.0 - 1e-13) / L, 0.0, L, s * L, 0.0);
        double b = gf_fit_roll_profile(1.0, (1.0 + 1e-13) / L, 0.0, L, s * L, 0.0);
        ck_assert_msg(fabs(a - b) < 1e-12, "s %g: %.17g | %.17g", s, a, b);
    }
    /* zero mean over the width (Simpson, 2000 intervals), height factor exp(k^2 l_z z) */
    for (int q = 0; q < 4; ++q) {
        double u = q == 0 ? 0.01 : (q == 1 ? 0.7 : (q == 2 ? 3.0 : 30.0)), k = u / L;
        double h = 2.0 * L / 2000, sum = 0.0, amp = 0.0;
        for (int i = 0; i <= 2000; ++i) {
            double v = gf_fit_roll_profile(1.0, k, 0.0, L, -L + i * h, 0.0);
            sum += (i == 0 || i == 2000 ? 1.0 : (i % 2 ? 4.0 : 2.0)) * v;
            amp = fmax(amp, fabs(v));
        }
        ck_assert_msg(fabs(sum * h / 3.0) < 1e-6 * amp * 2.0 * L, "u %g: mean %g", u, sum * h / 3.0 / (2 * L));
        double z = 7.0, lz = 1.5;
        ck_assert(close_rel(gf_fit_roll_profile(0.3, k, lz, L, 4.0, z), 0.3 * exp(k * k * lz * z) *
                            gf_fit_roll_profile(1.0, k, 0.0, L, 4.0, 0.0), 1e-14));
    }
    /* large kL: no overflow; flat in the centre, 1 - kL at the wall */
    double c = gf_fit_roll_profile(1.0, 400.0 / L, 0.0, L, 0.0, 0.0), wall = gf_fit_roll_profile(1.0, 400.0 / L, 0.0, L, L, 0.0);
    ck_assert(isfinite(c) && fabs(c - 1.0) < 1e-12);
    ck_assert(close_rel(wall, 1.0 - 400.0, 1e-12));
}
END_TEST

enum { GX = 40, GZ = 20, GN = GX * GZ };
static const double GL = 25.0;

static void roll_grid(double *x, double *z)
{
    for (int i = 0; i < GX; ++i)
        for (int j = 0; j < GZ; ++j) {
            x[i * GZ + j] = -GL + (i + 0.5) * 2.0 * GL / GX;
            z[i * GZ + j] = 20.0 * j / (GZ - 1);
        }
}

START_TEST(test_roll_exact)
{
    /* the two of the brief, a wide roll (kL = 0.2) and a narrow one (kL = 12, beyond the scan) */
    static const double sets[4][3] = { { 0.05, 0.08, 2.0 }, { 0.02, 0.2, -1.0 }, { -0.03, 0.008, 50.0 },
                                       { 0.04, 0.48, 0.05 } };
    double x[GN], z[GN], v[GN];
    roll_grid(x, z);
    for (int q = 0; q < 4; ++q) {
        const double *t = sets[q];
        for (int i = 0; i < GN; ++i) v[i] = gf_fit_roll_profile(t[0], t[1], t[2], GL, x[i], z[i]);
        gf_fit_roll_result f;
        ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
                .L = GL }), NULL, &f), GF_OK);
        ck_assert_int_eq(f.status, GF_OK);
        ck_assert_msg(close_rel(f.v0, t[0], 1e-4) && close_rel(f.k, t[1], 1e-4) && close_rel(f.lz, t[2], 1e-4),
                      "set %d: (%.10g, %.10g, %.10g)", q, f.v0, f.k, f.lz);
        ck_assert(f.r2 > 0.9999);
        ck_assert(f.rms < 1e-10);
    }
    /* the same samples 100 above the floor: v0 is the value extrapolated to z = 0 */
    for (int i = 0; i < GN; ++i) {
        z[i] += 100.0;
        v[i] = gf_fit_roll_profile(0.05, 0.08, 2.0, GL, x[i], z[i]);
    }
    gf_fit_roll_result f;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN, .L = GL }), NULL, &f), GF_OK);
    ck_assert(close_rel(f.v0, 0.05, 1e-4) && close_rel(f.k, 0.08, 1e-4) && close_rel(f.lz, 2.0, 1e-4));
    ck_assert(close_rel(f.z_ref, 110.0, 1e-12));
}
END_TEST

START_TEST(test_roll_noise)
{
    static const double sets[2][3] = { { 0.05, 0.08, 2.0 }, { 0.02, 0.2, -1.0 } };
    double x[GN], z[GN], v[GN], w[GN];
    roll_grid(x, z);
    trng g = { 2024 };
    for (int q = 0; q < 2; ++q) {
        const double *t = sets[q];
        const double sig = 0.05 * t[0];
        for (int i = 0; i < GN; ++i) {
            double si = sig * (0.5 + tr_unif(&g));   /* unequal errors, known weights */
            w[i] = 1.0 / (si * si);
            v[i] = gf_fit_roll_profile(t[0], t[1], t[2], GL, x[i], z[i]) + si * tr_gauss(&g);
        }
        gf_fit_roll_result f;
        ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .w = w, .n = GN,
                .L = GL }), NULL, &f), GF_OK);
        double est[3] = { f.v0, f.k, f.lz }, se[3] = { f.se_v0, f.se_k, f.se_lz };
        for (int j = 0; j < 3; ++j)
            ck_assert_msg(fabs(est[j] - t[j]) < 3.0 * se[j] && se[j] < 0.2 * fabs(t[j]),
                          "set %d p%d: %.6g +- %.3g, true %g", q, j, est[j], se[j], t[j]);
        ck_assert(f.r2 > 0.9 && f.r2 < 1.0);
        ck_assert(fabs(f.lm.s2 - 1.0) < 0.2);        /* weights are 1/sigma^2: reduced chi^2 ~ 1 */
    }
}
END_TEST

/* the roll's analytic Jacobian against central differences of the profile */
typedef struct roll_data { const double *x, *z; } roll_data;
static double m_roll(void *ctx, long i, const double *p, double *d)
{
    const roll_data *c = ctx;
    (void)d;
    return gf_fit_roll_profile(p[0], p[1], p[2], GL, c->x[i], c->z[i]);
}

START_TEST(test_roll_jacobian)
{
    double x[GN], z[GN], v[GN];
    roll_grid(x, z);
    trng g = { 31 };
    for (int i = 0; i < GN; ++i) v[i] = gf_fit_roll_profile(0.03, 0.12, 1.0, GL, x[i], z[i]) + 0.003 * tr_gauss(&g);
    gf_fit_roll_result f;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN, .L = GL }), NULL, &f), GF_OK);
    roll_data c = { x, z };
    gf_fit_problem pr = { 3, GN, m_roll, 0, v, NULL, &c };
    const double p0[3] = { f.v0, f.k, f.lz };
    gf_fit_result r;
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, p0, &r), GF_OK);
    const double est[3] = { f.v0, f.k, f.lz }, se[3] = { f.se_v0, f.se_k, f.se_lz };
    for (int j = 0; j < 3; ++j) {
        ck_assert_msg(close_rel(r.p[j], est[j], 1e-6), "p%d %.12g vs %.12g", j, r.p[j], est[j]);
        ck_assert_msg(close_rel(r.se[j], se[j], 1e-5), "se%d %.12g vs %.12g", j, r.se[j], se[j]);
    }
}
END_TEST

START_TEST(test_roll_pure_noise)
{
    double x[GN], z[GN], v[GN];
    roll_grid(x, z);
    trng g = { 5 };
    for (int i = 0; i < GN; ++i) v[i] = 0.01 * tr_gauss(&g);
    gf_fit_roll_result f;
    gf_status s = gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN, .L = GL }), NULL, &f);
    ck_assert(s == GF_OK || s == GF_ERR_NOCONV);
    ck_assert_int_eq(f.status, s);
    ck_assert_msg(f.r2 < 0.05, "R^2 %g on noise", f.r2);
    ck_assert(isfinite(f.rms) && isfinite(f.v0) && isfinite(f.k));
    /* no signal at all */
    for (int i = 0; i < GN; ++i) v[i] = 0.0;
    s = gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN, .L = GL }), NULL, &f);
    ck_assert_int_eq(s, GF_ERR_NOCONV);
    ck_assert_int_eq(f.lm.degenerate, 1);
    ck_assert(isnan(f.r2));
}
END_TEST

START_TEST(test_roll_bad_input)
{
    double x[GN], z[GN], v[GN], w[GN];
    roll_grid(x, z);
    for (int i = 0; i < GN; ++i) { v[i] = gf_fit_roll_profile(0.05, 0.08, 2.0, GL, x[i], z[i]); w[i] = 1.0; }
    gf_fit_roll_result f;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = 2,
            .L = GL }), NULL, &f), GF_ERR_ARG);   /* too few points */
    ck_assert_int_eq(f.status, GF_ERR_ARG);
    for (int i = 2; i < GN; ++i) w[i] = 0.0;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .w = w, .n = GN,
            .L = GL }), NULL, &f), GF_ERR_ARG);    /* two that count */
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .z = z, .v = v, .n = GN, .L = GL }), NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = 0.0 }), NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = NAN }), NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = GL }), NULL, NULL), GF_ERR_ARG);
    gf_fit_options o = gf_fit_options_defaults();
    o.max_iter = 0;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = GL }), &o, &f), GF_ERR_ARG);
    v[17] = NAN;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = GL }), NULL, &f), GF_ERR_NANINF);
    /* every sample at one height: l_z is not determined */
    v[17] = 0.0;
    for (int i = 0; i < GN; ++i) { z[i] = 5.0; v[i] = gf_fit_roll_profile(0.05, 0.08, 2.0, GL, x[i], z[i]); }
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = GN,
            .L = GL }), NULL, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.lm.degenerate, 1);
}
END_TEST

static Suite *fit_suite(void)
{
    Suite *su = suite_create("fit");
    TCase *lm = tcase_create("lm");
    tcase_add_test(lm, test_exp_exact);
    tcase_add_test(lm, test_quadratic_matches_ols);
    tcase_add_test(lm, test_rosenbrock);
    tcase_add_test(lm, test_fd_matches_analytic);
    tcase_add_test(lm, test_bad_arguments);
    tcase_add_test(lm, test_nonfinite);
    tcase_add_test(lm, test_singular);
    tcase_add_test(lm, test_max_iter);
    tcase_add_test(lm, test_bounds);
    tcase_add_test(lm, test_r2);
    tcase_set_timeout(lm, 60);
    suite_add_tcase(su, lm);
    TCase *roll = tcase_create("roll");
    tcase_add_test(roll, test_roll_profile);
    tcase_add_test(roll, test_roll_exact);
    tcase_add_test(roll, test_roll_noise);
    tcase_add_test(roll, test_roll_jacobian);
    tcase_add_test(roll, test_roll_pure_noise);
    tcase_add_test(roll, test_roll_bad_input);
    tcase_set_timeout(roll, 60);
    suite_add_tcase(su, roll);
    return su;
}

CHECK_MAIN(fit_suite)
