/*
 * Compaction laws, their fits, the reduced equation and the ensemble average
 * against closed forms and independent results.
 *
 * Measured on the reference machine (the asserts are looser, as stated at
 * each): Knight noise-free recovery to 2.5e-14 relative; with sigma = 1e-3
 * (six seeds, three with unequal known weights) the parameters sit at most
 * 1.44 standard errors from the truth (se: rho_c 0.003, A 0.004, B 0.04,
 * tau 0.5); the log-law fit of a noise-free Knight curve gives
 * c / (A/B) - 1 = 0.81 % for t >= 1000 of 1..1e4 (60 points) and 0.26 % of
 * 1..1e6; the quadrature matches the closed form (Ei) to 2e-14; RK45
 * (rtol 1e-10) and the quadrature agree to 4e-11; the log law's relative
 * error in delta against the reduced equation is 0.50 at K t = 6e4 and 0.17
 * at 1e20, within 1.5e-3 of the asymptote (2 ln s - 2/s) / ln(K t).
 */
#include <check.h>
#include "check_main.h"
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "test_rng.h"



/* the brief's curve: rho_c 0.64, A 0.07, B 0.3, tau 2 on 60 log-spaced taps 1 .. 1e4 */
static const double KN[4] = { 0.64, 0.07, 0.3, 2.0 };
enum { NK = 60 };

static void logspace(double *t, int n, double lo, double hi)
{
    for (int i = 0; i < n; ++i) t[i] = lo * pow(hi / lo, (double)i / (n - 1));
}

static void knight_curve(const double *t, double *rho, int n, const double *p)
{
    for (int i = 0; i < n; ++i) rho[i] = gf_compaction_knight_rho(t[i], p[0], p[1], p[2], p[3]);
}

/* ---- the laws ---------------------------------------------------------- */

START_TEST(test_laws)
{
    ck_assert(gf_compaction_knight_rho(0.0, 0.64, 0.07, 0.3, 2.0) == 0.64 - 0.07);
    double t = 50.0, v = 0.64 - 0.07 / (1.0 + 0.3 * log(1.0 + 25.0));
    ck_assert(close_rel(gf_compaction_knight_rho(t, 0.64, 0.07, 0.3, 2.0), v, 1e-15));
    ck_assert(isnan(gf_compaction_knight_rho(1.0, 0.64, 0.07, 0.3, 0.0)));      /* tau > 0 */
    ck_assert(isnan(gf_compaction_knight_rho(-3.0, 0.64, 0.07, 0.3, 2.0)));     /* t > -tau */
    ck_assert(isnan(gf_compaction_knight_rho(NAN, 0.64, 0.07, 0.3, 2.0)));
    ck_assert(close_rel(gf_compaction_loglaw_rho(100.0, 0.64, 0.2, 0.5), 0.64 - 0.2 / log(50.0), 1e-15));
    ck_assert(isnan(gf_compaction_loglaw_rho(2.0, 0.64, 0.2, 0.5)));             /* K t = 1: diverges */
    ck_assert(isnan(gf_compaction_loglaw_rho(1.0, 0.64, 0.2, 0.5)));             /* K t < 1 */
    ck_assert(isnan(gf_compaction_loglaw_rho(0.0, 0.64, 0.2, 0.5)));
    ck_assert(isnan(gf_compaction_loglaw_rho(10.0, 0.64, 0.2, -1.0)));
    /* Knight's law is the log law in t + tau: c = A/B, K = exp(1/B) / tau */
    for (int i = 0; i <= 20; ++i) {
        double ti = pow(10.0, -1.0 + 0.3 * i);
        double k = gf_compaction_knight_rho(ti, KN[0], KN[1], KN[2], KN[3]);
        double l = gf_compaction_loglaw_rho(ti + KN[3], KN[0], KN[1] / KN[2], exp(1.0 / KN[2]) / KN[3]);
        ck_assert_msg(fabs(k - l) < 1e-15, "t %g: Knight %.17g, log law in t + tau %.17g", ti, k, l);
    }
}
END_TEST

/* ---- Knight fits ------------------------------------------------------- */

START_TEST(test_knight_exact)
{
    double t[NK], rho[NK];
    logspace(t, NK, 1.0, 1e4);
    knight_curve(t, rho, NK, KN);
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_OK);
    ck_assert_int_eq(f.status, GF_OK);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_OK);
    ck_assert_int_eq(f.nparams, 4);
    ck_assert_int_eq(f.n_used, NK);
    for (int j = 0; j < 4; ++j)   /* brief: 1 %; measured 1e-9 */
        ck_assert_msg(close_rel(f.p[j], KN[j], 1e-6), "p%d = %.12g, true %g", j, f.p[j], KN[j]);
    ck_assert(f.rms < 1e-12);
    ck_assert(f.trend_z > GF_COMPACTION_TREND_Z);
    ck_assert_int_gt(f.iterations, 0);
    /* t = 0 is in Knight's domain: a column that starts at rho_c - A */
    double t0[NK + 1], r0[NK + 1];
    t0[0] = 0.0;
    memcpy(t0 + 1, t, sizeof t);
    knight_curve(t0, r0, NK + 1, KN);
    ck_assert_int_eq(gf_compaction_fit_knight(t0, r0, NULL, NK + 1, 0.0, NULL, &f), GF_OK);
    for (int j = 0; j < 4; ++j) ck_assert(close_rel(f.p[j], KN[j], 1e-6));
}
END_TEST

START_TEST(test_knight_noise)
{
    /* sigma = 1e-3 in rho, unit weights, then known weights on unequal noise */
    double t[NK], rho[NK], w[NK];
    logspace(t, NK, 1.0, 1e4);
    for (uint64_t seed = 1; seed <= 6; ++seed) {
        trng g = { 0x9E3779B97F4A7C15ull * seed };
        int weighted = seed > 3;
        for (int i = 0; i < NK; ++i) {
            double sig = weighted ? 1e-3 * (0.5 + tr_unif(&g)) : 1e-3;
            w[i] = 1.0 / (sig * sig);
            rho[i] = gf_compaction_knight_rho(t[i], KN[0], KN[1], KN[2], KN[3]) + sig * tr_gauss(&g);
        }
        gf_compaction_fit f;
        gf_status s = gf_compaction_fit_knight(t, rho, weighted ? w : NULL, NK, 0.0, NULL, &f);
        ck_assert_msg(s == GF_OK && f.issue == GF_COMPACTION_FIT_OK, "seed %d: %s %s", (int)seed, gf_status_str(s),
                      gf_compaction_issue_str(f.issue));
        for (int j = 0; j < 4; ++j)
            ck_assert_msg(fabs(f.p[j] - KN[j]) < 3.0 * f.se[j] && f.se[j] > 0.0,
                          "seed %d p%d: %.6g +- %.3g, true %g", (int)seed, j, f.p[j], f.se[j], KN[j]);
        if (weighted) ck_assert_msg(fabs(f.lm.s2 - 1.0) < 0.4, "reduced chi^2 %g", f.lm.s2);
        else ck_assert_msg(f.rms > 0.7e-3 && f.rms < 1.3e-3, "rms %g, sigma 1e-3", f.rms);
        ck_assert(f.r2 > 0.99 && f.r2 < 1.0);
    }
}
END_TEST

/* Knight's law in its own parameters, by differences: an independent fit */
typedef struct tdata { const double *t; } tdata;
static double m_knight_plain(void *ctx, long i, const double *p, double *d)
{
    (void)d;
    return gf_compaction_knight_rho(((const tdata *)ctx)->t[i], p[0], p[1], p[2], p[3]);
}
static double m_loglaw_plain(void *ctx, long i, const double *p, double *d)
{
    (void)d;
    return gf_compaction_loglaw_rho(((const tdata *)ctx)->t[i], p[0], p[1], p[2]);
}

START_TEST(test_jacobians_and_errors)
{
    /* the same optimum and the same standard errors as a plain fit in
     * (rho_c, A, B, tau) by central differences: the analytic Jacobian in
     * logarithms and the delta-method map back are right */
    double t[NK], rho[NK];
    logspace(t, NK, 1.0, 1e4);
    trng g = { 4711 };
    for (int i = 0; i < NK; ++i) rho[i] = gf_compaction_knight_rho(t[i], KN[0], KN[1], KN[2], KN[3]) + 1e-3 * tr_gauss(&g);
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_OK);
    tdata c = { t };
    gf_fit_problem pr = { 4, NK, m_knight_plain, 0, rho, NULL, &c };
    gf_fit_result r;
    ck_assert_int_eq(gf_fit_lm(&pr, NULL, f.p, &r), GF_OK);
    for (int j = 0; j < 4; ++j) {
        ck_assert_msg(close_rel(r.p[j], f.p[j], 1e-6), "p%d %.12g vs %.12g", j, r.p[j], f.p[j]);
        ck_assert_msg(close_rel(r.se[j], f.se[j], 1e-4), "se%d %.12g vs %.12g", j, r.se[j], f.se[j]);
    }
    /* the log law the same way, t >= 10 */
    double tl[NK], rl[NK];
    logspace(tl, NK, 10.0, 1e5);
    for (int i = 0; i < NK; ++i) rl[i] = gf_compaction_loglaw_rho(tl[i], 0.64, 0.2, 0.3) + 5e-4 * tr_gauss(&g);
    ck_assert_int_eq(gf_compaction_fit_loglaw(tl, rl, NULL, NK, 0.0, NULL, &f), GF_OK);
    tdata cl = { tl };
    gf_fit_problem pl = { 3, NK, m_loglaw_plain, 0, rl, NULL, &cl };
    ck_assert_int_eq(gf_fit_lm(&pl, NULL, f.p, &r), GF_OK);
    for (int j = 0; j < 3; ++j) {
        ck_assert_msg(close_rel(r.p[j], f.p[j], 1e-6), "log law p%d %.12g vs %.12g", j, r.p[j], f.p[j]);
        ck_assert_msg(close_rel(r.se[j], f.se[j], 1e-4), "log law se%d %.12g vs %.12g", j, r.se[j], f.se[j]);
    }
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) ck_assert(close_rel(f.cov[j][k], r.cov[j][k], 1e-3));
}
END_TEST

START_TEST(test_from_t)
{
    /* early points of another curve are not used */
    double t[NK], rho[NK];
    logspace(t, NK, 1.0, 1e4);
    knight_curve(t, rho, NK, KN);
    for (int i = 0; i < 10; ++i) rho[i] = 0.3 + 0.01 * i;   /* garbage before t = from_t */
    rho[3] = NAN;                                           /* even a NaN */
    double from = t[10];
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, from, NULL, &f), GF_OK);
    ck_assert_int_eq(f.first, 10);
    ck_assert_int_eq(f.n_used, NK - 10);
    ck_assert(f.t_min == from && f.t_max == t[NK - 1]);
    for (int j = 0; j < 4; ++j) ck_assert_msg(close_rel(f.p[j], KN[j], 1e-5), "p%d = %.12g", j, f.p[j]);
    /* zero weights inside the tail are skipped too */
    double w[NK];
    for (int i = 0; i < NK; ++i) w[i] = i % 3 ? 1.0 : 0.0;
    rho[30] = NAN;
    w[30] = 0.0;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, w, NK, from, NULL, &f), GF_OK);
    ck_assert_int_eq(f.n_used, 34);   /* 10 .. 59 less the 16 multiples of 3 */
    for (int j = 0; j < 4; ++j) ck_assert(close_rel(f.p[j], KN[j], 1e-5));
}
END_TEST

/* ---- log-law fits and the identity ------------------------------------- */

START_TEST(test_loglaw_exact_and_noise)
{
    double t[NK], rho[NK];
    const double P[3] = { 0.62, 0.15, 0.8 };
    logspace(t, NK, 2.0, 1e6);
    for (int i = 0; i < NK; ++i) rho[i] = gf_compaction_loglaw_rho(t[i], P[0], P[1], P[2]);
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 0.0, NULL, &f), GF_OK);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_OK);
    ck_assert_int_eq(f.nparams, 3);
    for (int j = 0; j < 3; ++j) ck_assert_msg(close_rel(f.p[j], P[j], 1e-6), "p%d = %.12g", j, f.p[j]);
    for (uint64_t seed = 11; seed <= 14; ++seed) {
        trng g = { seed * 0xD1B54A32D192ED03ull };
        for (int i = 0; i < NK; ++i) rho[i] = gf_compaction_loglaw_rho(t[i], P[0], P[1], P[2]) + 1e-3 * tr_gauss(&g);
        ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 0.0, NULL, &f), GF_OK);
        for (int j = 0; j < 3; ++j)
            ck_assert_msg(fabs(f.p[j] - P[j]) < 3.0 * f.se[j], "seed %d p%d: %.6g +- %.3g, true %g", (int)seed, j,
                          f.p[j], f.se[j], P[j]);
    }
    /* t <= 0 is outside the log law's domain and not used */
    double t0[NK + 1], r0[NK + 1];
    t0[0] = 0.0;
    r0[0] = 0.5;
    for (int i = 0; i < NK; ++i) { t0[i + 1] = t[i]; r0[i + 1] = gf_compaction_loglaw_rho(t[i], P[0], P[1], P[2]); }
    ck_assert_int_eq(gf_compaction_fit_loglaw(t0, r0, NULL, NK + 1, 0.0, NULL, &f), GF_OK);
    ck_assert_int_eq(f.first, 1);
    ck_assert_int_eq(f.n_used, NK);
    for (int j = 0; j < 3; ++j) ck_assert(close_rel(f.p[j], P[j], 1e-6));
}
END_TEST

START_TEST(test_identity_c_is_A_over_B)
{
    /* The log law fitted to a noise-free Knight curve at t >= T = 1000 gives
     * c = A/B within 1 %: Knight's law is the log law in t + tau, so the only
     * misfit is ln(1 + tau/t) ~ 2e-3 at T, which the three correlated
     * parameters spread into c. Measured: 0.81 % on the brief's 60 points
     * (1 .. 1e4, 15 used), 0.26 % on 1 .. 1e6 (15 a decade, 46 used), 0.046 %
     * there from T = 1e4. K tends to exp(1/B) / tau = 14.02 (14.70, 14.27),
     * not to the hydrodynamic 1 / tau = 0.5. */
    const double cab = KN[1] / KN[2], Kk = exp(1.0 / KN[2]) / KN[3];
    double t[NK], rho[NK];
    logspace(t, NK, 1.0, 1e4);
    knight_curve(t, rho, NK, KN);
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 1000.0, NULL, &f), GF_OK);
    ck_assert_int_eq(f.n_used, 15);
    ck_assert_msg(close_rel(f.p[GF_COMPACTION_LOGLAW_C], cab, 0.01), "c %.6g, A/B %.6g", f.p[GF_COMPACTION_LOGLAW_C], cab);
    ck_assert_msg(close_rel(f.p[GF_COMPACTION_LOGLAW_K], Kk, 0.1), "K %.6g, exp(1/B)/tau %.6g", f.p[GF_COMPACTION_LOGLAW_K], Kk);
    enum { NL = 91 };
    double tl[NL], rl[NL];
    logspace(tl, NL, 1.0, 1e6);
    knight_curve(tl, rl, NL, KN);
    ck_assert_int_eq(gf_compaction_fit_loglaw(tl, rl, NULL, NL, 1000.0, NULL, &f), GF_OK);
    ck_assert_msg(close_rel(f.p[GF_COMPACTION_LOGLAW_C], cab, 0.005), "c %.6g, A/B %.6g", f.p[GF_COMPACTION_LOGLAW_C], cab);
    ck_assert_msg(close_rel(f.p[GF_COMPACTION_LOGLAW_K], Kk, 0.03), "K %.6g, exp(1/B)/tau %.6g", f.p[GF_COMPACTION_LOGLAW_K], Kk);
    ck_assert(close_rel(f.p[GF_COMPACTION_LOGLAW_RHO_C], KN[0], 1e-4));
    /* and the error shrinks as T grows (the misfit is ~ tau / T) */
    double e3 = fabs(f.p[GF_COMPACTION_LOGLAW_C] / cab - 1.0);
    ck_assert_int_eq(gf_compaction_fit_loglaw(tl, rl, NULL, NL, 1e4, NULL, &f), GF_OK);
    ck_assert(fabs(f.p[GF_COMPACTION_LOGLAW_C] / cab - 1.0) < 0.5 * e3);
}
END_TEST

/* ---- degenerate data --------------------------------------------------- */

START_TEST(test_degenerate)
{
    double t[NK], rho[NK];
    logspace(t, NK, 1.0, 1e4);
    gf_compaction_fit f;
    /* too few points: Knight needs 5, the log law 4 */
    knight_curve(t, rho, NK, KN);
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, 4, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_FEW_POINTS);
    ck_assert(isnan(f.p[0]));
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, 3, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_FEW_POINTS);
    double t5[5] = { 1, 10, 100, 1000, 10000 }, r5[5];
    knight_curve(t5, r5, 5, KN);
    ck_assert_int_eq(gf_compaction_fit_knight(t5, r5, NULL, 5, 0.0, NULL, &f), GF_OK);    /* 5 do */
    for (int j = 0; j < 4; ++j) ck_assert(close_rel(f.p[j], KN[j], 1e-6));
    /* 4 noise-free log-law points over three decades: the straight line's
     * scatter is the curvature (z = 2.56), too little to call a trend;
     * a status, not a crash */
    for (int i = 0; i < 4; ++i) r5[i] = gf_compaction_loglaw_rho(t5[i + 1], 0.64, 0.2, 0.5);
    ck_assert_int_eq(gf_compaction_fit_loglaw(t5 + 1, r5, NULL, 4, 0.0, NULL, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NO_TREND);
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, 0, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_FEW_POINTS);
    /* from_t beyond the data */
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 2e4, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_FEW_POINTS);
    ck_assert_int_eq(f.n_used, 0);
    ck_assert_int_eq(f.first, NK);
    /* all at one t */
    double same[8] = { 5, 5, 5, 5, 5, 5, 5, 5 }, r8[8] = { 0.60, 0.61, 0.62, 0.63, 0.6, 0.61, 0.62, 0.6 };
    ck_assert_int_eq(gf_compaction_fit_knight(same, r8, NULL, 8, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_FEW_POINTS);
    /* constant rho */
    for (int i = 0; i < NK; ++i) rho[i] = 0.62;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_CONSTANT);
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_CONSTANT);
    /* pure noise without a trend, several seeds */
    for (uint64_t seed = 1; seed <= 8; ++seed) {
        trng g = { seed * 0xBF58476D1CE4E5B9ull };
        for (int i = 0; i < NK; ++i) rho[i] = 0.62 + 1e-3 * tr_gauss(&g);
        gf_status s = gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f);
        ck_assert_msg(s == GF_ERR_NOCONV && f.issue == GF_COMPACTION_FIT_NO_TREND, "seed %d: %s %s z %g", (int)seed,
                      gf_status_str(s), gf_compaction_issue_str(f.issue), f.trend_z);
        ck_assert(isfinite(f.trend_z) && isnan(f.p[0]));
        ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NOCONV);
        ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NO_TREND);
    }
    /* dilation: rho falls */
    for (int i = 0; i < NK; ++i) rho[i] = 0.64 - 0.01 * log(t[i]);
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NO_TREND);
    ck_assert(f.trend_z < 0.0);
    /* NaN and infinities */
    knight_curve(t, rho, NK, KN);
    rho[20] = NAN;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NANINF);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NANINF);
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NANINF);
    rho[20] = INFINITY;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NANINF);
    knight_curve(t, rho, NK, KN);
    double tn[NK];
    memcpy(tn, t, sizeof t);
    tn[7] = NAN;
    ck_assert_int_eq(gf_compaction_fit_knight(tn, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_NANINF);
    double w[NK];
    for (int i = 0; i < NK; ++i) w[i] = 1.0;
    w[9] = NAN;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, w, NK, 0.0, NULL, &f), GF_ERR_NANINF);
    w[9] = -1.0;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, w, NK, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_ARG);
    /* order, sign of t, arguments */
    memcpy(tn, t, sizeof t);
    tn[30] = tn[31] + 1.0;
    ck_assert_int_eq(gf_compaction_fit_knight(tn, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_UNSORTED);
    memcpy(tn, t, sizeof t);
    tn[0] = -1.0;
    ck_assert_int_eq(gf_compaction_fit_knight(tn, rho, NULL, NK, -INFINITY, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NEGATIVE_T);
    ck_assert_int_eq(gf_compaction_fit_knight(tn, rho, NULL, NK, 0.0, NULL, &f), GF_OK);   /* t < from_t: not used */
    ck_assert_int_eq(gf_compaction_fit_knight(NULL, rho, NULL, NK, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_ARG);
    ck_assert_int_eq(gf_compaction_fit_knight(t, NULL, NULL, NK, 0.0, NULL, &f), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, NAN, NULL, &f), GF_ERR_ARG);
    gf_fit_options o = gf_fit_options_defaults();
    o.max_iter = 0;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, &o, &f), GF_ERR_ARG);
    o = gf_fit_options_defaults();
    o.max_iter = 1;
    ck_assert_int_eq(gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, &o, &f), GF_ERR_NOCONV);
    ck_assert_int_eq(f.issue, GF_COMPACTION_FIT_NOCONV);
    ck_assert(isfinite(f.p[0]) && isfinite(f.rms));
    /* a straight line in ln t rises, but has no Knight bend: never a crash,
     * always a status and finite figures */
    for (int i = 0; i < NK; ++i) rho[i] = 0.55 + 0.005 * log(t[i]);
    gf_status s = gf_compaction_fit_knight(t, rho, NULL, NK, 0.0, NULL, &f);
    ck_assert_int_eq(f.status, s);
    ck_assert(isfinite(f.p[0]) && isfinite(f.rms));
    ck_assert_msg(f.issue != GF_COMPACTION_FIT_OK || f.rms < 1e-6, "%s %s rms %g", gf_status_str(s),
                  gf_compaction_issue_str(f.issue), f.rms);
    /* names of every issue */
    for (int k = GF_COMPACTION_FIT_OK; k <= GF_COMPACTION_FIT_WEAK; ++k) {
        ck_assert(strcmp(gf_compaction_issue_str((gf_compaction_issue)k), "unknown") != 0);
        ck_assert(strcmp(gf_compaction_issue_describe((gf_compaction_issue)k), "unknown issue") != 0);
    }
}
END_TEST

/* ---- the reduced equation ---------------------------------------------- */

/* Ei(x) = gamma + ln x + sum_k x^k / (k k!) for x > 0: positive terms, no
 * cancellation; and J(s) = Ei(s) - e^s / s, the antiderivative of e^x / x^2 */
static double ei(double x)
{
    double term = 1.0, sum = 0.0;
    for (int k = 1; k < 500; ++k) {
        term *= x / k;
        double a = term / k;
        sum += a;
        if (a < 1e-18 * sum) break;
    }
    return 0.57721566490153286061 + log(x) + sum;
}
static double J(double s) { return ei(s) - exp(s) / s; }

START_TEST(test_ode_exact)
{
    /* the quadrature against the closed form t = (c/r) (J(s) - J(s0)),
     * s = c / delta, up to s = 35 (K t ~ 1e12) */
    enum { N = 50 };
    const double c = 0.1, r = 0.05, d0 = 0.1, K = r / c;
    double t[N], d[N];
    for (int i = 0; i < N; ++i) t[i] = pow(10.0, -2.0 + 14.0 * i / (N - 1)) / K;
    gf_compaction_ode_stats st;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), N, t, d, &st), GF_OK);
    double worst = 0.0;
    for (int i = 0; i < N; ++i) {
        double s = c / d[i], te = (c / r) * (J(s) - J(c / d0));
        worst = fmax(worst, fabs(te - t[i]) / t[i]);
        ck_assert(i == 0 || d[i] < d[i - 1]);
    }
    /* t is exponential in s: an error eps in s is s eps in t; measured 2e-14 */
    ck_assert_msg(worst < 1e-12, "closed form vs quadrature: %g", worst);
    ck_assert_int_le(st.steps, 6 * N);        /* Newton: 3 to 5 a point */
    /* t = 0 gives delta0; repeated times repeat the value */
    double t2[3] = { 0.0, 5.0, 5.0 }, d2[3];
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), 3, t2, d2, NULL), GF_OK);
    ck_assert(d2[0] == d0 && d2[1] == d2[2] && d2[1] < d0);
    /* early on, delta = delta0 - r e^{-s0} t + O(t^2) */
    double te[1] = { 1e-6 }, de[1];
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), 1, te, de, NULL), GF_OK);
    ck_assert(close_rel(d0 - de[0], r * exp(-c / d0) * 1e-6, 1e-5));
}
END_TEST

START_TEST(test_ode_methods_agree)
{
    /* RK45 against the quadrature over K t = 1e-3 .. 1e20, several starts;
     * measured: 4e-11 (rtol 1e-10), 7e-7 (rtol 1e-6), 3e-14 (rtol 1e-13) */
    enum { N = 60 };
    static const double starts[4][3] = { { 0.1, 0.05, 0.1 }, { 0.02, 1.0, 0.2 }, { 1e5, 0.05, 0.1 },
                                         { 0.003, 2.0, 0.05 } };
    for (int q = 0; q < 4; ++q) {
        double d0 = starts[q][0], r = starts[q][1], c = starts[q][2], K = r / c;
        double t[N], dq[N], dr[N];
        t[0] = 0.0;
        for (int i = 1; i < N; ++i) t[i] = pow(10.0, -3.0 + 23.0 * (i - 1) / (N - 2)) / K;
        ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
                .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), N, t, dq, NULL), GF_OK);
        const double tols[2] = { 1e-10, 1e-6 };
        for (int k = 0; k < 2; ++k) {
            gf_compaction_ode_stats st;
            ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
                    .method = GF_COMPACTION_RK45, .rtol = tols[k] }), N, t, dr, &st), GF_OK);
            double worst = 0.0;
            for (int i = 0; i < N; ++i) worst = fmax(worst, fabs(dr[i] - dq[i]) / dq[i]);
            ck_assert_msg(worst < 10.0 * tols[k], "start %d rtol %g: %g", q, tols[k], worst);
            ck_assert_int_gt(st.steps, 0);
            ck_assert_int_lt(st.steps, 5000);
        }
    }
}
END_TEST

START_TEST(test_ode_late_time)
{
    /* The log law c / ln(K t), K = F / (c eta0), against the reduced equation.
     * With s = c / delta and S = ln(K t):
     *     S = s - 2 ln s + 2/s + 4/s^2 + O(1/s^3)   (+ the start's share, which fades),
     * so the log law's relative error in delta,
     *     e = (c/S - c/s) / (c/s) = (s - S) / S,
     * lies in [(2 ln s - 2/s - 8/s^2) / S, 2 ln s / S] once s >= 12 (the
     * next terms are -4/s^2 - 14.7/s^3 - ...; measured (s - S - 2 ln s + 2/s) s^2
     * = -6.3 at s = 12.7, -4.3 at s = 54) and decays like 2 ln ln(K t) / ln(K t).
     * Measured: e = 0.50 at K t = 6e4, 0.42 at 1.4e6, 0.17 at 1e20. */
    enum { N = 40 };
    const double c = 0.1, r = 0.05, d0 = 0.1, K = r / c;
    double t[N], d[N];
    for (int i = 0; i < N; ++i) t[i] = pow(10.0, 4.0 + 16.0 * i / (N - 1)) / K;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = d0, .r = r, .c = c,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), N, t, d, NULL), GF_OK);
    double prev = INFINITY;
    for (int i = 0; i < N; ++i) {
        double s = c / d[i], S = log(K * t[i]), e = (c / S - d[i]) / d[i];
        ck_assert(s >= 12.0);
        double lo = (2.0 * log(s) - 2.0 / s - 8.0 / (s * s)) / S, hi = 2.0 * log(s) / S;
        ck_assert_msg(e >= lo && e <= hi, "K t %g: e %.6g outside [%.6g, %.6g]", K * t[i], e, lo, hi);
        ck_assert_msg(e < prev, "K t %g: e %.6g did not fall", K * t[i], e);
        prev = e;
    }
    ck_assert_msg(prev < 0.18, "e at K t = 1e20: %g", prev);
}
END_TEST

START_TEST(test_ode_bad_input)
{
    double t[3] = { 0.0, 1.0, 2.0 }, d[3];
    const gf_compaction_method Q = GF_COMPACTION_QUADRATURE, R = GF_COMPACTION_RK45;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.0, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 0.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = -0.1, .method = Q,
            .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = NAN, .method = Q,
            .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1,
            .method = (gf_compaction_method)7, .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = R,
            .rtol = 1e-20 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = R,
            .rtol = 0.1 }), 3, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 1e-4, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, t, d, NULL), GF_ERR_ARG);   /* c/delta0 > 690 */
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, NULL, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, t, NULL, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), -1, t, d, NULL), GF_ERR_ARG);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 0, NULL, NULL, NULL), GF_OK);
    double tb[3] = { 0.0, 2.0, 1.0 };
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, tb, d, NULL), GF_ERR_ARG);   /* unsorted */
    tb[2] = NAN;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, tb, d, NULL), GF_ERR_ARG);
    tb[2] = 1e300;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, tb, d, NULL), GF_ERR_ARG);   /* r t / c > 1e290 */
    tb[0] = -1.0;
    tb[2] = 3.0;
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 3, tb, d, NULL), GF_ERR_ARG);
    /* the far end of the range works, both ways */
    double tf[2] = { 0.0, 1e289 }, df[2], dg[2];
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = Q,
            .rtol = 0.0 }), 2, tf, df, NULL), GF_OK);
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.1, .method = R,
            .rtol = 1e-10 }), 2, tf, dg, NULL), GF_OK);
    ck_assert(isfinite(df[1]) && df[1] > 0.0 && close_rel(dg[1], df[1], 1e-9));
}
END_TEST

/* ---- ensemble ---------------------------------------------------------- */

START_TEST(test_ensemble_single_and_pair)
{
    enum { N = 30 };
    double t[N], m[N], sd[N], d[N], one[N], two[N];
    for (int i = 0; i < N; ++i) t[i] = i == 0 ? 0.0 : pow(10.0, 0.25 * i);
    const double r = 0.02, rho0 = 0.55;
    double rc[2] = { 0.64, 0.66 }, c[2] = { 0.1, 0.15 }, w[2] = { 0.3, 0.9 };
    for (int law = 0; law < 2; ++law)
        for (int meth = 0; meth < 2; ++meth) {
            gf_compaction_ensemble_desc e = gf_compaction_ensemble_desc_defaults();
            e.law = (gf_compaction_law)law;
            e.method = (gf_compaction_method)meth;
            e.r = r;
            e.rho0 = rho0;
            e.rho_c = rc;
            e.c = c;
            e.n_samples = 1;
            ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_OK);
            /* one sample: its own curve, bit for bit, and no spread */
            for (int j = 0; j < 2; ++j) {
                double *cur = j ? two : one;
                if (law == GF_COMPACTION_LAW_ODE) {
                    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = rc[j] - rho0, .r = r,
                            .c = c[j], .method = e.method, .rtol = 0.0 }), N, t, d, NULL), GF_OK);
                    for (int i = 0; i < N; ++i) cur[i] = rc[j] - d[i];
                } else {
                    for (int i = 0; i < N; ++i) cur[i] = gf_compaction_loglaw_rho(t[i], rc[j], c[j], r / c[j]);
                }
            }
            for (int i = 0; i < N; ++i) {
                if (isnan(one[i])) { ck_assert(isnan(m[i])); continue; }
                ck_assert_msg(m[i] == one[i], "law %d method %d t %g: %.17g vs %.17g", law, meth, t[i], m[i], one[i]);
                ck_assert(sd[i] == 0.0);
            }
            /* two samples: the weighted mean and the population spread
             * |x1 - x2| sqrt(w1 w2) / (w1 + w2), to rounding */
            e.n_samples = 2;
            e.weight = w;
            ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_OK);
            int finite = 0;
            for (int i = 0; i < N; ++i) {
                double W = w[0] + w[1], mean = (w[0] * one[i] + w[1] * two[i]) / W;
                double spread = fabs(one[i] - two[i]) * sqrt(w[0] * w[1]) / W;
                if (isnan(mean)) { ck_assert(isnan(m[i])); continue; }
                finite++;
                ck_assert_msg(fabs(m[i] - mean) <= 4.0 * DBL_EPSILON * fabs(mean), "law %d t %g: %.17g vs %.17g", law,
                              t[i], m[i], mean);
                ck_assert_msg(fabs(sd[i] - spread) <= 1e-12 * fmax(spread, 1e-300) + 1e-15, "law %d t %g: %.17g vs %.17g",
                              law, t[i], sd[i], spread);
            }
            ck_assert_int_gt(finite, N / 2);
            /* without std_out, the same mean */
            double m2[N];
            ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m2, NULL), GF_OK);
            for (int i = 0; i < N; ++i) ck_assert(m2[i] == m[i] || (isnan(m2[i]) && isnan(m[i])));
            e.weight = NULL;
        }
}
END_TEST

START_TEST(test_ensemble_many)
{
    /* a spread of c widens the curves' spread; zero weights drop samples */
    enum { N = 12, S = 64 };
    double t[N], m[N], sd[N], m1[N], sd1[N];
    for (int i = 0; i < N; ++i) t[i] = pow(10.0, 0.5 * (i + 1));
    double rc[S], c[S], w[S];
    trng g = { 99 };
    for (int j = 0; j < S; ++j) {
        rc[j] = 0.64 + 0.005 * tr_gauss(&g);
        c[j] = 0.1 * exp(0.2 * tr_gauss(&g));
        w[j] = j < S / 2 ? 1.0 : 0.0;
    }
    gf_compaction_ensemble_desc e = gf_compaction_ensemble_desc_defaults();
    e.r = 0.05;
    e.rho0 = 0.58;
    e.rho_c = rc;
    e.c = c;
    e.n_samples = S;
    e.weight = w;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_OK);
    e.n_samples = S / 2;
    e.weight = NULL;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m1, sd1), GF_OK);
    for (int i = 0; i < N; ++i) {
        ck_assert(close_rel(m[i], m1[i], 1e-14) && close_rel(sd[i], sd1[i], 1e-12));
        ck_assert(sd[i] > 0.0 && sd[i] < 0.05);
        ck_assert(m[i] > e.rho0 && m[i] < 0.66);
        ck_assert(i == 0 || m[i] > m[i - 1]);   /* the mean compacts too */
    }
    /* bad definitions */
    ck_assert_int_eq(gf_compaction_ensemble(NULL, N, t, m, sd), GF_ERR_ARG);
    e.rho0 = 0.7;                          /* above rho_c */
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);
    e.law = GF_COMPACTION_LAW_LOGLAW;      /* rho0 is not used by the log law */
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_OK);
    e.law = GF_COMPACTION_LAW_ODE;
    e.rho0 = 0.58;
    for (int j = 0; j < S; ++j) w[j] = 0.0;
    e.weight = w;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);   /* all weights 0 */
    w[3] = -1.0;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);
    e.weight = NULL;
    c[5] = 0.0;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);
    c[5] = 0.1;
    e.n_samples = 0;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);
    e.n_samples = S;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, NULL, sd), GF_ERR_ARG);
    t[4] = t[3] * 0.5;
    ck_assert_int_eq(gf_compaction_ensemble(&e, N, t, m, sd), GF_ERR_ARG);   /* ODE: unsorted times */
}
END_TEST

/* The onset of the late-time law: data that follow the log law exactly from
 * t1 = 100 on and lie 2 % lower before it. The late-time fit (t >= 200)
 * recovers the law, and the onset found is the first point at or after t1
 * (1 % tolerance): exactly where the construction put it. */
START_TEST(test_onset)
{
    const double rc = 0.84, c = 0.05, K = 3.0;
    double t[80], rho[80];
    long first_law = -1;
    for (int i = 0; i < 80; ++i) {
        t[i] = pow(10.0, 4.0 * i / 79.0);   /* 1 .. 1e4 */
        rho[i] = gf_compaction_loglaw_rho(t[i], rc, c, K);
        if (t[i] < 100.0) rho[i] *= 0.98;
        else if (first_law < 0) first_law = i;
    }
    gf_compaction_fit f;
    ck_assert_int_eq(gf_compaction_fit_loglaw(t, rho, NULL, 80, 200.0, NULL, &f), GF_OK);
    ck_assert(close_rel(f.p[GF_COMPACTION_LOGLAW_C], c, 1e-6));
    gf_compaction_onset o;
    ck_assert_int_eq(gf_compaction_find_onset(t, rho, 80, &f, 1.0, &o), GF_OK);
    ck_assert_int_eq(o.index, first_law);
    ck_assert(o.t >= 100.0 && o.t == t[first_law]);
    ck_assert(o.worst_before > 0.019 && o.worst_before < 0.021);   /* the 2 % step just before */
    /* a failed fit and a bad tolerance are refused */
    gf_compaction_fit bad = f;
    bad.status = GF_ERR_NOCONV;
    ck_assert_int_eq(gf_compaction_find_onset(t, rho, 80, &bad, 1.0, &o), GF_ERR_ARG);
    ck_assert_int_eq(o.status, GF_ERR_NOCONV);
    ck_assert_int_eq(gf_compaction_find_onset(t, rho, 80, &f, 0.0, &o), GF_ERR_ARG);
}
END_TEST

/* The one-dimensional column: the hydrodynamic stepper (gf_hydro, reused)
 * on a column of 8 cells (periodic in x, no pressure, c = 0.3, eta0 = 1,
 * rho_c = 0.85), filled to 6 cells at rho = 0.68 and compacting under its
 * weight with a periodic forcing (gravity modulated by a vertical drive,
 * Gamma = 0.5, period 1). The bottom cell's delta = 1 - rho/rho_c follows the
 * reduced equation d delta/dt = -r exp(-c/delta) with r = (rho/rho_c) S / (4/3
 * eta0), S the weight above the cell's centre, since in 1D sigma_zz = (4/3)
 * eta dv/dz: measured delta / delta_ode = 1.039, 1.012, 1.005, 1.0016 at
 * t = 3, 10, 30, 100 (asserted within 5 %, then 1.5 % from t = 10, and
 * closing). Both differ from the bare log law c / ln(t r / c) early and
 * approach it slowly: (log law - ode) / ode = 1.01, 0.87, 0.77, 0.68 at those
 * times (asserted falling; its leading order is 2 ln s / ln(K t), see above). */
START_TEST(test_column_reduced_equation)
{
    const int nz = 8;
    const double rc = 0.85, cc = 0.3;
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = nz; c.width = 2.0; c.height = 8.0; c.periodic_x = 1; c.lid = 1;
    c.p0 = 0.0; c.rho_c = rc; c.c = cc; c.eta0 = 1.0; c.zeta0 = 0.0; c.rho_s = 1.0; c.g = 1.0;
    c.drive = GF_SCENE_DRIVE_VERTICAL; c.gamma = 0.5; c.period = 1.0;
    c.viscous_scheme = GF_HYDRO_RKL2; c.eta_max = 1e30; c.rho_max_frac = 0.999999;
    size_t b = gf_hydro_bytes(&c);
    void *buf = malloc(b);
    gf_hydro *h;
    ck_assert_int_eq(gf_hydro_init(&h, &c, buf, b), GF_OK);
    float rho[16];
    for (int i = 0; i < 2 * nz; ++i) rho[i] = i / 2 < 6 ? 0.68f : 0.001f;
    ck_assert_int_eq(gf_hydro_set_density(h, rho), GF_OK);
    const double ts[4] = { 3, 10, 30, 100 };
    double dl[4], t = 0.0;
    for (int q = 0; q < 4; ++q) {
        ck_assert_int_eq(gf_hydro_advance(h, ts[q] - t, 100000000), GF_OK);
        t = ts[q];
        dl[q] = 1.0 - gf_hydro_get_view(h).rho[0] / rc;
    }
    gf_hydro_view v = gf_hydro_get_view(h);
    double M = 0.0;
    for (int k = 0; k < nz; ++k) M += v.rho[k * v.stride] * v.dz;
    const double S = (M - 0.5 * v.rho[0] * v.dz) * c.g, r = (1.0 - dl[3]) * S * 0.75 / c.eta0;
    double ode[4];
    ck_assert_int_eq(gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.2, .r = r, .c = cc,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 1e-10 }), 4, ts, ode, NULL), GF_OK);
    double prev_gap = INFINITY, prev_log = INFINITY;
    for (int q = 0; q < 4; ++q) {
        double gap = fabs(dl[q] / ode[q] - 1.0), lg = cc / log(ts[q] * r / cc), off = lg / ode[q] - 1.0;
        ck_assert_msg(gap < (q == 0 ? 0.05 : 0.015), "t %g: column delta %g, reduced equation %g", ts[q], dl[q], ode[q]);
        ck_assert_msg(q < 2 || gap < prev_gap, "t %g: the column does not close on the reduced equation", ts[q]);
        ck_assert_msg(off > 0.0 && off < prev_log, "t %g: the log law's offset %g does not fall", ts[q], off);
        prev_gap = gap;
        prev_log = off;
    }
    free(buf);
}
END_TEST

static Suite *compaction_suite(void)
{
    Suite *su = suite_create("compaction");
    TCase *laws = tcase_create("laws");
    tcase_add_test(laws, test_laws);
    tcase_set_timeout(laws, 60);   /* Check's default 4 s is too short on a loaded machine */
    suite_add_tcase(su, laws);
    TCase *fits = tcase_create("fits");
    tcase_add_test(fits, test_knight_exact);
    tcase_add_test(fits, test_knight_noise);
    tcase_add_test(fits, test_jacobians_and_errors);
    tcase_add_test(fits, test_from_t);
    tcase_add_test(fits, test_loglaw_exact_and_noise);
    tcase_add_test(fits, test_identity_c_is_A_over_B);
    tcase_add_test(fits, test_degenerate);
    tcase_add_test(fits, test_onset);
    tcase_set_timeout(fits, 60);   /* Check's default 4 s is too short on a loaded machine */
    suite_add_tcase(su, fits);
    TCase *ode = tcase_create("ode");
    tcase_add_test(ode, test_ode_exact);
    tcase_add_test(ode, test_ode_methods_agree);
    tcase_add_test(ode, test_ode_late_time);
    tcase_add_test(ode, test_ode_bad_input);
    tcase_add_test(ode, test_column_reduced_equation);
    tcase_set_timeout(ode, 60);   /* Check's default 4 s is too short on a loaded machine */
    suite_add_tcase(su, ode);
    TCase *ens = tcase_create("ensemble");
    tcase_add_test(ens, test_ensemble_single_and_pair);
    tcase_add_test(ens, test_ensemble_many);
    tcase_set_timeout(ens, 60);   /* Check's default 4 s is too short on a loaded machine */
    suite_add_tcase(su, ens);
    return su;
}

CHECK_MAIN(compaction_suite)
