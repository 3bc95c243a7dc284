/*
 * Compaction laws of a tapped column, their fits, the reduced equation and
 * the ensemble average.
 *
 * Laws (t in taps):
 *     Knight:   f = rho_c - A / D,        D = 1 + B L,  L = ln(1 + t/tau)
 *     log law:  f = rho_c - c / M,        M = ln(K t)
 *
 * Fitted forms and Jacobians. Knight in q = (rho_c, ln A, ln B, ln tau):
 *     df/drho_c = 1,  df/dlnA = -A/D,  df/dlnB = A B L / D^2,
 *     df/dlntau = -A B t / (D^2 (tau + t))      (dL/dtau = -t / (tau (tau + t)));
 * log law in q = (rho_c, ln c, ln K):
 *     df/drho_c = 1,  df/dlnc = -c/M,  df/dlnK = c / M^2.
 * Logarithms keep A, B, tau, c, K positive without bounds and make the
 * long valleys of these laws (tau and B trade off; K spans decades) straighter.
 *
 * Start points: with the shape parameters fixed each law is linear in
 * (rho_c, amplitude), y = rho_c - a g_i, whose weighted least squares is
 * closed form; the shape parameters are scanned on a log grid (compaction.h
 * gives the ranges) and the best feasible grid point (a > 0)
 * starts Levenberg-Marquardt.
 *
 * Trend test: the weighted straight line rho = b0 + b1 x, x = ln(1 + t/t_ref),
 * with s^2 = SSR / (m - 2) and se(b1) = sqrt(s^2 / Sxx); the data must have
 * b1 / se(b1) > GF_COMPACTION_TREND_Z.
 *
 * Reduced equation d delta/dt = -r exp(-c/delta), r = F/eta0. With s = c/delta,
 * ds/dt = r s^2 e^{-s} / c, so
 *     r t / c = I(s0, s) = integral_{s0}^{s} e^x / x^2 dx.
 * QUADRATURE evaluates I by 10-point Gauss-Legendre on panels of width
 * min(1, x/4) (e^x / x^2 is then within a factor 3.5 over a panel and nearly
 * a polynomial of degree 19 on it) and finds s(t_k) by Newton on
 * ln I(s_{k-1}, s) = ln(r (t_k - t_{k-1}) / c), bracketed, from the previous
 * output on. RK45 integrates d delta/dx = -exp(x + ln(r t_c) - c/delta) with
 * x = ln(1 + t/t_c) (dt/dx = t + t_c), t_c = delta0 e^{s0} / r, which is
 * smooth over the whole run: d ln(delta)/dx = -1 at the start and, late on,
 * d delta/dx ~ -delta^2 / c.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "granflow/compaction.h"

/* ---- laws -------------------------------------------------------------- */

double gf_compaction_knight_rho(double t, double rho_c, double A, double B, double tau)
{
    if (!(tau > 0.0) || !(t > -tau)) return NAN;
    double D = 1.0 + B * log1p(t / tau);
    if (D == 0.0) return NAN;
    return rho_c - A / D;
}

double gf_compaction_loglaw_rho(double t, double rho_c, double c, double K)
{
    double kt = K * t;
    if (!(kt > 1.0)) return NAN;
    return rho_c - c / log(kt);
}

const char *gf_compaction_issue_str(gf_compaction_issue issue)
{
    switch (issue) {
    case GF_COMPACTION_FIT_OK: return "ok";
    case GF_COMPACTION_FIT_ARG: return "bad_argument";
    case GF_COMPACTION_FIT_UNSORTED: return "unsorted";
    case GF_COMPACTION_FIT_NEGATIVE_T: return "negative_t";
    case GF_COMPACTION_FIT_FEW_POINTS: return "few_points";
    case GF_COMPACTION_FIT_NANINF: return "nan_or_inf";
    case GF_COMPACTION_FIT_CONSTANT: return "constant";
    case GF_COMPACTION_FIT_NO_TREND: return "no_trend";
    case GF_COMPACTION_FIT_UNDETERMINED: return "undetermined";
    case GF_COMPACTION_FIT_NOCONV: return "no_convergence";
    case GF_COMPACTION_FIT_AT_BOUND: return "at_bound";
    case GF_COMPACTION_FIT_WEAK: return "weak";
    }
    return "unknown";
}

const char *gf_compaction_issue_describe(gf_compaction_issue issue)
{
    switch (issue) {
    case GF_COMPACTION_FIT_OK: return "converged, every parameter determined";
    case GF_COMPACTION_FIT_ARG: return "an argument is out of range";
    case GF_COMPACTION_FIT_UNSORTED: return "t decreases somewhere; the data must be in non-decreasing t";
    case GF_COMPACTION_FIT_NEGATIVE_T: return "a used point has t < 0";
    case GF_COMPACTION_FIT_FEW_POINTS: return "fewer used points than the law's parameters + 1, or all at one t";
    case GF_COMPACTION_FIT_NANINF: return "a value is NaN or infinite";
    case GF_COMPACTION_FIT_CONSTANT: return "rho does not change over the used points";
    case GF_COMPACTION_FIT_NO_TREND:
        return "rho does not rise significantly with ln t (slope below 3 standard errors): noise or dilation";
    case GF_COMPACTION_FIT_UNDETERMINED: return "the data do not determine every parameter";
    case GF_COMPACTION_FIT_NOCONV: return "the fit did not converge";
    case GF_COMPACTION_FIT_AT_BOUND: return "K t_min ended on its bound 1: the law does not bend the data's way";
    case GF_COMPACTION_FIT_WEAK: return "a standard error exceeds its parameter";
    }
    return "unknown issue";
}

/* ---- fits -------------------------------------------------------------- */

enum { LAW_KNIGHT = 0, LAW_LOG = 1 };
enum { SCAN_KB = 48, SCAN_KT = 48, SCAN_LU = 160, SCAN_POINTS = 2000 };

typedef struct law_ctx {
    const double *t;   /* the tail */
} law_ctx;

static double knight_model(void *vctx, long i, const double *q, double *d)
{
    const law_ctx *cx = vctx;
    double t = cx->t[i], A = exp(q[1]), B = exp(q[2]), tau = exp(q[3]);
    double L = log1p(t / tau), D = 1.0 + B * L, f = q[0] - A / D;
    if (d) {
        double g = A / (D * D);
        d[0] = 1.0;
        d[1] = -A / D;
        d[2] = g * B * L;
        d[3] = -g * B * t / (tau + t);
    }
    return f;
}

static double loglaw_model(void *vctx, long i, const double *q, double *d)
{
    const law_ctx *cx = vctx;
    double c = exp(q[1]), M = q[2] + log(cx->t[i]);
    if (!(M > 0.0)) {
        if (d) d[0] = d[1] = d[2] = NAN;
        return NAN;
    }
    if (d) {
        d[0] = 1.0;
        d[1] = -c / M;
        d[2] = c / (M * M);
    }
    return q[0] - c / M;
}

/* What the checks found about the tail: counts, ranges, weighted moments. */
typedef struct tail_info {
    long first, m;
    double t_min, t_max, t_ref, rho_min, rho_max, sw, ybar;
} tail_info;

static double wt(const double *w, long i) { return w ? w[i] : 1.0; }

static void reset(gf_compaction_fit *out, int np)
{
    memset(out, 0, sizeof *out);
    out->nparams = np;
    for (int j = 0; j < 4; ++j) {
        out->p[j] = out->se[j] = NAN;
        for (int k = 0; k < 4; ++k) out->cov[j][k] = NAN;
    }
    out->rms = out->r2 = out->ssr = NAN;
    out->t_min = out->t_max = out->rho_max = out->trend_z = out->scan_ssr = NAN;
    out->lm.status = GF_ERR_ARG;
}

static gf_status stop(gf_compaction_fit *out, gf_status s, gf_compaction_issue issue)
{
    out->status = s;
    out->issue = issue;
    return s;
}

/* The checks shared by both fits, in the order of compaction.h. Returns
 * GF_OK or the status to stop with (issue set). */
static gf_status check_tail(const double *t, const double *rho, const double *w, long n, double from_t, int law,
                            int np, tail_info *ti, gf_compaction_fit *out)
{
    if (!t || !rho || n < 0 || isnan(from_t)) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_ARG);
    for (long i = 0; i < n; ++i)
        if (!isfinite(t[i])) return stop(out, GF_ERR_NANINF, GF_COMPACTION_FIT_NANINF);
    for (long i = 1; i < n; ++i)
        if (t[i] < t[i - 1]) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_UNSORTED);
    long first = 0;
    while (first < n && (t[first] < from_t || (law == LAW_LOG && !(t[first] > 0.0)))) first++;
    ti->first = out->first = first;
    ti->m = 0;
    ti->t_min = ti->rho_min = INFINITY;
    ti->t_max = ti->rho_max = -INFINITY;
    ti->t_ref = INFINITY;
    ti->sw = 0.0;
    double swy = 0.0;
    int nonfinite = 0;
    for (long i = first; i < n; ++i) {
        double wi = wt(w, i);
        if (!isfinite(wi)) { nonfinite = 1; continue; }
        if (wi < 0.0) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_ARG);
        if (wi == 0.0) continue;
        if (!isfinite(rho[i])) { nonfinite = 1; continue; }
        if (t[i] < 0.0) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_NEGATIVE_T);
        ti->m++;
        ti->t_min = fmin(ti->t_min, t[i]);
        ti->t_max = fmax(ti->t_max, t[i]);
        if (t[i] > 0.0) ti->t_ref = fmin(ti->t_ref, t[i]);
        ti->rho_min = fmin(ti->rho_min, rho[i]);
        ti->rho_max = fmax(ti->rho_max, rho[i]);
        ti->sw += wi;
        swy += wi * rho[i];
    }
    if (nonfinite) return stop(out, GF_ERR_NANINF, GF_COMPACTION_FIT_NANINF);
    out->n_used = ti->m;
    if (ti->m < np + 1) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_FEW_POINTS);
    out->t_min = ti->t_min;
    out->t_max = ti->t_max;
    out->rho_max = ti->rho_max;
    if (!(ti->t_max > ti->t_min) || !isfinite(ti->t_ref)) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_FEW_POINTS);
    if (ti->rho_max - ti->rho_min <= 1e-12 * fmax(fabs(ti->rho_max), fabs(ti->rho_min)))
        return stop(out, GF_ERR_NOCONV, GF_COMPACTION_FIT_CONSTANT);
    ti->ybar = swy / ti->sw;

    /* trend: weighted straight line in x = ln(1 + t/t_ref), two passes */
    double sx = 0.0;
    for (long i = first; i < n; ++i) {
        double wi = wt(w, i);
        if (wi > 0.0) sx += wi * log1p(t[i] / ti->t_ref);
    }
    double xbar = sx / ti->sw, sxx = 0.0, sxy = 0.0;
    for (long i = first; i < n; ++i) {
        double wi = wt(w, i);
        if (!(wi > 0.0)) continue;
        double dx = log1p(t[i] / ti->t_ref) - xbar;
        sxx += wi * dx * dx;
        sxy += wi * dx * (rho[i] - ti->ybar);
    }
    double b1 = sxy / sxx, ssr = 0.0;
    for (long i = first; i < n; ++i) {
        double wi = wt(w, i);
        if (!(wi > 0.0)) continue;
        double e = rho[i] - ti->ybar - b1 * (log1p(t[i] / ti->t_ref) - xbar);
        ssr += wi * e * e;
    }
    double se_b1 = sqrt(ssr / (double)(ti->m - 2) / sxx);
    double z = se_b1 > 0.0 ? b1 / se_b1 : (b1 > 0.0 ? INFINITY : 0.0);
    out->trend_z = z;
    if (!(z > GF_COMPACTION_TREND_Z)) return stop(out, GF_ERR_NOCONV, GF_COMPACTION_FIT_NO_TREND);
    return GF_OK;
}

/* Best rho_c, a for y = rho_c - a g over the strided tail at one grid point,
 * with a > 0 (rho_c free). The sums are of yc = y - ybar. Returns
 * the SSR, or INFINITY when infeasible. */
typedef struct lin_sums { double sw, sg, sgg, sy, sgy, syy; } lin_sums;

static double lin_best(const lin_sums *S, double ybar, double rho_max, double *rho_c, double *a)
{
    double var_g = S->sgg - S->sg * S->sg / S->sw;
    if (!(var_g > 1e-14 * S->sgg)) return INFINITY;   /* g nearly constant: a and rho_c trade off */
    double cov = S->sgy - S->sg * S->sy / S->sw;
    double A = -cov / var_g, off = (S->sy + A * S->sg) / S->sw;
    double ssr = S->syy - S->sy * S->sy / S->sw - cov * cov / var_g;
    (void)rho_max;   /* rho_c is the curve's asymptote: noisy data may lie above it */
    if (!(A > 0.0) || !isfinite(ssr)) return INFINITY;
    *rho_c = ybar + off;
    *a = A;
    return fmax(ssr, 0.0);
}

static void add_point(lin_sums *S, double wi, double g, double yc)
{
    S->sw += wi;
    S->sg += wi * g;
    S->sgg += wi * g * g;
    S->sy += wi * yc;
    S->sgy += wi * g * yc;
    S->syy += wi * yc * yc;
}

static double log_grid(double lo, double hi, int k, int nk) { return lo * pow(hi / lo, (double)k / (nk - 1)); }

/* Scan of Knight's (B, tau); q0 = (rho_c, ln A, ln B, ln tau). Returns the SSR or INFINITY. */
static double scan_knight(const double *t, const double *rho, const double *w, long n, const tail_info *ti,
                          double *q0)
{
    long stride = (n - ti->first + SCAN_POINTS - 1) / SCAN_POINTS;
    if (stride < 1) stride = 1;
    double best = INFINITY;
    for (int jt = 0; jt < SCAN_KT; ++jt) {
        double tau = log_grid(1e-3 * ti->t_ref, 10.0 * ti->t_max, jt, SCAN_KT);
        for (int jb = 0; jb < SCAN_KB; ++jb) {
            double B = log_grid(1e-3, 1e3, jb, SCAN_KB);
            lin_sums S = { 0 };
            for (long i = ti->first; i < n; i += stride) {
                double wi = wt(w, i);
                if (!(wi > 0.0)) continue;
                add_point(&S, wi, 1.0 / (1.0 + B * log1p(t[i] / tau)), rho[i] - ti->ybar);
            }
            if (!(S.sw > 0.0)) continue;
            double rc = 0.0, A = 0.0, s = lin_best(&S, ti->ybar, ti->rho_max, &rc, &A);
            if (s < best) {
                best = s;
                q0[0] = rc; q0[1] = log(A); q0[2] = log(B); q0[3] = log(tau);
            }
        }
    }
    return best;
}

/* Scan of the log law's u = ln(K t_min); q0 = (rho_c, ln c, ln K). */
static double scan_loglaw(const double *t, const double *rho, const double *w, long n, const tail_info *ti,
                          double *q0)
{
    long stride = (n - ti->first + SCAN_POINTS - 1) / SCAN_POINTS;
    if (stride < 1) stride = 1;
    double best = INFINITY, lt0 = log(ti->t_min);
    for (int ju = 0; ju < SCAN_LU; ++ju) {
        double u = log_grid(1e-2, 1e3, ju, SCAN_LU);
        lin_sums S = { 0 };
        for (long i = ti->first; i < n; i += stride) {
            double wi = wt(w, i);
            if (!(wi > 0.0)) continue;
            add_point(&S, wi, 1.0 / (u + (log(t[i]) - lt0)), rho[i] - ti->ybar);
        }
        if (!(S.sw > 0.0)) continue;
        double rc = 0.0, c = 0.0, s = lin_best(&S, ti->ybar, ti->rho_max, &rc, &c);
        if (s < best) {
            best = s;
            q0[0] = rc; q0[1] = log(c); q0[2] = u - lt0;
        }
    }
    return best;
}

static gf_status fit_law(const double *t, const double *rho, const double *w, long n, double from_t,
                         const gf_fit_options *opt, gf_compaction_fit *out, int law)
{
    const int np = law == LAW_KNIGHT ? 4 : 3;
    if (!out) return GF_ERR_ARG;
    reset(out, np);
    if (opt && opt->max_iter < 1) return stop(out, GF_ERR_ARG, GF_COMPACTION_FIT_ARG);
    tail_info ti;
    gf_status s = check_tail(t, rho, w, n, from_t, law, np, &ti, out);
    if (s != GF_OK) return s;

    double q0[4];
    double best = law == LAW_KNIGHT ? scan_knight(t, rho, w, n, &ti, q0) : scan_loglaw(t, rho, w, n, &ti, q0);
    out->scan_ssr = best;
    if (!isfinite(best)) return stop(out, GF_ERR_NOCONV, GF_COMPACTION_FIT_NOCONV);

    gf_fit_options o = opt ? *opt : gf_fit_options_defaults();
    for (int j = 0; j < GF_FIT_MAX_PARAMS; ++j) {
        o.lower[j] = -INFINITY;
        o.upper[j] = INFINITY;
    }
    if (law == LAW_LOG) o.lower[2] = -log(ti.t_min);
    law_ctx cx = { t + ti.first };
    gf_fit_problem pr = { np, n - ti.first, law == LAW_KNIGHT ? knight_model : loglaw_model, 1, rho + ti.first,
                         w ? w + ti.first : NULL, &cx };
    s = gf_fit_lm(&pr, &o, q0, &out->lm);
    out->iterations = out->lm.iterations;
    if (s == GF_ERR_ARG) return stop(out, s, GF_COMPACTION_FIT_ARG);

    /* back to p: rho_c as is, the others exp(q), covariance by G = diag(1, p) */
    double G[4];
    for (int j = 0; j < np; ++j) {
        out->p[j] = j == 0 ? out->lm.p[0] : exp(out->lm.p[j]);
        G[j] = j == 0 ? 1.0 : out->p[j];
    }
    for (int j = 0; j < np; ++j) {
        out->se[j] = G[j] * out->lm.se[j];
        for (int k = 0; k < np; ++k) out->cov[j][k] = G[j] * G[k] * out->lm.cov[j][k];
    }
    out->rms = out->lm.rms;
    out->r2 = out->lm.r2;
    out->ssr = out->lm.ssr;
    if (s == GF_ERR_NOCONV)
        return stop(out, s, out->lm.degenerate ? GF_COMPACTION_FIT_UNDETERMINED : GF_COMPACTION_FIT_NOCONV);
    if (s != GF_OK) return stop(out, s, GF_COMPACTION_FIT_NOCONV);
    unsigned bound_bits = law == LAW_LOG ? 1u << 2 : 0u;
    if (out->lm.at_bound & bound_bits) return stop(out, GF_OK, GF_COMPACTION_FIT_AT_BOUND);
    for (int j = 0; j < np; ++j)
        if (!(out->se[j] <= fabs(out->p[j]))) return stop(out, GF_OK, GF_COMPACTION_FIT_WEAK);
    return stop(out, GF_OK, GF_COMPACTION_FIT_OK);
}

gf_status gf_compaction_fit_knight(const double *t, const double *rho, const double *w, long n, double from_t,
                        const gf_fit_options *opt, gf_compaction_fit *out)
{
    return fit_law(t, rho, w, n, from_t, opt, out, LAW_KNIGHT);
}

gf_status gf_compaction_fit_loglaw(const double *t, const double *rho, const double *w, long n, double from_t,
                        const gf_fit_options *opt, gf_compaction_fit *out)
{
    return fit_law(t, rho, w, n, from_t, opt, out, LAW_LOG);
}

/* ---- the reduced equation ---------------------------------------------- */

static const double GL_X[5] = { 0.14887433898163121088, 0.43339539412924719080, 0.67940956829902440623,
                                0.86506336668898451073, 0.97390652851717172008 };
static const double GL_W[5] = { 0.29552422471475287017, 0.26926671930999635509, 0.21908636251598204400,
                                0.14945134915058059315, 0.06667134430868813759 };

enum { RK_MAX_STEPS = 1000000, NEWTON_MAX = 200 };
static const double S0_MAX = 690.0, Y_MAX = 1e290;

typedef struct ode_state {
    gf_compaction_method method;
    double r, c, s0, t;
    double s;                       /* quadrature: s = c/delta at t */
    double x, delta, h, k1, ln_rtc, ln_tc, rtol; /* RK45 */
    gf_compaction_ode_stats st;
} ode_state;

static double integrand(double x) { return exp(x) / (x * x); }

/* integral of e^x / x^2 from a to b >= a > 0 */
static double quad_I(ode_state *o, double a, double b)
{
    double sum = 0.0;
    while (a < b) {
        double h = fmin(1.0, 0.25 * a), e = a + h < b ? a + h : b;
        double m = 0.5 * (a + e), hw = 0.5 * (e - a), p = 0.0;
        for (int k = 0; k < 5; ++k) p += GL_W[k] * (integrand(m - hw * GL_X[k]) + integrand(m + hw * GL_X[k]));
        o->st.evaluations += 10;
        sum += hw * p;
        a = e;
    }
    return sum;
}

/* s with I(s_prev, s) = dy > 0, by Newton on ln I, bracketed */
static double quad_invert(ode_state *o, double s_prev, double dy)
{
    /* guesses: e^s / s^2 ~ dy + e^{s_prev} / s_prev^2 for large s (a few
     * fixed-point sweeps), and the tangent s_prev + dy / g(s_prev); the
     * smaller of the two */
    double ly = log(dy + integrand(s_prev)), s = fmax(s_prev, 2.0);
    for (int k = 0; k < 4; ++k) s = ly + 2.0 * log(s);
    s = fmin(s, s_prev + dy / integrand(s_prev));
    if (!(s > s_prev)) s = nextafter(s_prev, INFINITY);
    double lo = s_prev, I_lo = 0.0, hi = INFINITY, ldy = log(dy);
    for (int it = 0; it < NEWTON_MAX; ++it) {
        o->st.steps++;
        double I = I_lo + quad_I(o, lo, s);
        if (I < dy) { lo = s; I_lo = I; }
        else hi = s;
        double sn = s - (log(I) - ldy) * I / integrand(s);
        /* converged before the bracket test: near the root the sign of
         * I - dy is rounding noise and sn may land on a bracket end */
        if (fabs(sn - s) <= 4.0 * DBL_EPSILON * s) return sn;
        if (!(sn > lo && sn < hi)) sn = isfinite(hi) ? 0.5 * (lo + hi) : lo + fmax(1.0, lo - s_prev);
        if (hi - lo <= 4.0 * DBL_EPSILON * lo) return sn;
        s = sn;
    }
    return s;
}

static double rk_rhs(ode_state *o, double x, double d)
{
    o->st.evaluations++;
    if (!(d > 0.0)) return NAN;
    return -exp(x + o->ln_rtc - o->c / d);
}

/* Dormand-Prince 5(4) */
static const double DP_C[7] = { 0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0 };
static const double DP_A[7][6] = {
    { 0 },
    { 1.0 / 5 },
    { 3.0 / 40, 9.0 / 40 },
    { 44.0 / 45, -56.0 / 15, 32.0 / 9 },
    { 19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729 },
    { 9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656 },
    { 35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84 },
};
/* 5th-order weights minus the embedded 4th-order ones */
static const double DP_E[7] = { 71.0 / 57600, 0.0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525,
                                -1.0 / 40 };

static gf_status rk_advance(ode_state *o, double xt)
{
    while (o->x < xt) {
        if (o->st.steps + o->st.rejected >= RK_MAX_STEPS) return GF_ERR_BUDGET;
        double h = fmin(o->h, xt - o->x);
        int last = h >= xt - o->x;
        double k[7], y = o->delta;
        k[0] = o->k1;
        for (int s = 1; s < 7; ++s) {
            double yi = y;
            for (int j = 0; j < s; ++j) yi += h * DP_A[s][j] * k[j];
            k[s] = rk_rhs(o, o->x + DP_C[s] * h, yi);
        }
        double yn = y;
        for (int j = 0; j < 6; ++j) yn += h * DP_A[6][j] * k[j];
        double e = 0.0;
        for (int j = 0; j < 7; ++j) e += DP_E[j] * k[j];
        double err = fabs(h * e) / (o->rtol * fmax(fabs(y), fabs(yn)));
        if (!(err <= 1.0) || !(yn > 0.0)) {
            o->st.rejected++;
            double f = isfinite(err) ? fmax(0.2, 0.9 * pow(err, -0.2)) : 0.2;
            o->h = h * fmin(f, 1.0);
            continue;
        }
        o->st.steps++;
        o->x = last ? xt : o->x + h;
        o->delta = yn;
        o->k1 = k[6];   /* FSAL: f at (x + h, yn) */
        double f = err > 0.0 ? 0.9 * pow(err, -0.2) : 5.0;
        o->h = h * fmin(5.0, fmax(0.2, f));
    }
    return GF_OK;
}

static gf_status ode_start(ode_state *o, double delta0, double r, double c, gf_compaction_method method, double rtol)
{
    if (!(delta0 > 0.0) || !isfinite(delta0) || !(r > 0.0) || !isfinite(r) || !(c > 0.0) || !isfinite(c))
        return GF_ERR_ARG;
    if (method != GF_COMPACTION_QUADRATURE && method != GF_COMPACTION_RK45) return GF_ERR_ARG;
    if (rtol == 0.0) rtol = 1e-10;
    if (!(rtol >= 1e-13 && rtol <= 1e-3)) return GF_ERR_ARG;
    memset(o, 0, sizeof *o);
    o->method = method;
    o->r = r;
    o->c = c;
    o->s0 = c / delta0;
    if (!(o->s0 <= S0_MAX)) return GF_ERR_ARG;
    o->t = 0.0;
    o->s = o->s0;
    o->delta = delta0;
    o->rtol = rtol;
    /* t_c = delta0 e^{s0} / r: the initial rate would close delta0 in t_c,
     * so d ln(delta)/dx = -1 at the start whatever s0 */
    o->ln_rtc = log(delta0) + o->s0;
    o->ln_tc = o->ln_rtc - log(r);
    o->x = 0.0;
    o->h = 0.01;
    o->k1 = rk_rhs(o, 0.0, delta0);
    return GF_OK;
}

/* delta at t >= o->t */
static gf_status ode_advance(ode_state *o, double t, double *delta)
{
    gf_status s = GF_OK;
    if (t > o->t) {
        if (o->method == GF_COMPACTION_QUADRATURE) {
            o->s = quad_invert(o, o->s, o->r * (t - o->t) / o->c);
            o->delta = o->c / o->s;
        } else {
            double xt = log1p(exp(log(t) - o->ln_tc));
            s = rk_advance(o, xt);
        }
        o->t = t;
    }
    *delta = s == GF_OK ? o->delta : NAN;
    return s;
}

static int times_ok(long n_out, const double *t_out, double r, double c)
{
    if (n_out < 0 || (n_out > 0 && !t_out)) return 0;
    for (long k = 0; k < n_out; ++k) {
        if (!isfinite(t_out[k]) || t_out[k] < 0.0 || (k > 0 && t_out[k] < t_out[k - 1])) return 0;
        if (!(r * t_out[k] / c <= Y_MAX)) return 0;
    }
    return 1;
}

gf_status gf_compaction_ode(const gf_compaction_ode_desc *ode, long n_out, const double *t_out, double *delta_out,
                            gf_compaction_ode_stats *stats)
{
    if (stats) memset(stats, 0, sizeof *stats);
    if (!ode) return GF_ERR_ARG;
    const double delta0 = ode->delta0, r = ode->r, c = ode->c, rtol = ode->rtol;
    const gf_compaction_method method = ode->method;
    if (n_out > 0 && !delta_out) return GF_ERR_ARG;
    ode_state o;
    gf_status s = ode_start(&o, delta0, r, c, method, rtol);
    if (s != GF_OK) return s;
    if (!times_ok(n_out, t_out, r, c)) return GF_ERR_ARG;
    for (long k = 0; k < n_out; ++k) {
        if (s == GF_OK) s = ode_advance(&o, t_out[k], &delta_out[k]);
        else delta_out[k] = NAN;
    }
    if (stats) *stats = o.st;
    return s;
}

/* ---- ensemble ---------------------------------------------------------- */

gf_compaction_ensemble_desc gf_compaction_ensemble_desc_defaults(void)
{
    gf_compaction_ensemble_desc d;
    memset(&d, 0, sizeof d);
    d.r = 1.0;
    d.rho0 = 0.5;
    d.law = GF_COMPACTION_LAW_ODE;
    d.method = GF_COMPACTION_QUADRATURE;
    d.rtol = 0.0;
    return d;
}

gf_status gf_compaction_ensemble(const gf_compaction_ensemble_desc *def, long n_out, const double *t_out,
                                 double *mean_out, double *std_out)
{
    if (!def || def->n_samples < 1 || !def->rho_c || !def->c || n_out < 0) return GF_ERR_ARG;
    if (n_out > 0 && (!t_out || !mean_out)) return GF_ERR_ARG;
    if (!(def->r > 0.0) || !isfinite(def->r)) return GF_ERR_ARG;
    if (def->law != GF_COMPACTION_LAW_LOGLAW && def->law != GF_COMPACTION_LAW_ODE) return GF_ERR_ARG;
    const int ode = def->law == GF_COMPACTION_LAW_ODE;
    if (ode && !isfinite(def->rho0)) return GF_ERR_ARG;
    double W = 0.0;
    for (long j = 0; j < def->n_samples; ++j) {
        double wj = def->weight ? def->weight[j] : 1.0;
        if (!isfinite(wj) || wj < 0.0) return GF_ERR_ARG;
        if (!isfinite(def->rho_c[j]) || !(def->c[j] > 0.0) || !isfinite(def->c[j])) return GF_ERR_ARG;
        if (ode && !(def->rho_c[j] > def->rho0)) return GF_ERR_ARG;
        W += wj;
    }
    if (!(W > 0.0)) return GF_ERR_ARG;
    for (long k = 0; k < n_out; ++k)
        if (!isfinite(t_out[k])) return GF_ERR_ARG;
    if (ode)   /* every sample's times at once, so no sample fails half way */
        for (long j = 0; j < def->n_samples; ++j)
            if (!times_ok(n_out, t_out, def->r, def->c[j])) return GF_ERR_ARG;

    /* Welford, weighted: mean += (w/W) (x - mean), M2 += w (x - mean_old)(x - mean_new) */
    double Wrun = 0.0;
    for (long j = 0; j < def->n_samples; ++j) {
        double wj = def->weight ? def->weight[j] : 1.0;
        if (wj == 0.0) continue;
        ode_state o;
        if (ode) {
            gf_status s = ode_start(&o, def->rho_c[j] - def->rho0, def->r, def->c[j], def->method, def->rtol);
            if (s != GF_OK) return s;
        }
        double Wnew = Wrun + wj, f = wj / Wnew;
        for (long k = 0; k < n_out; ++k) {
            double x;
            if (ode) {
                double d;
                gf_status s = ode_advance(&o, t_out[k], &d);
                if (s != GF_OK) return s;
                x = def->rho_c[j] - d;
            } else {
                x = gf_compaction_loglaw_rho(t_out[k], def->rho_c[j], def->c[j], def->r / def->c[j]);
            }
            if (Wrun == 0.0) {
                mean_out[k] = x;
                if (std_out) std_out[k] = 0.0;
            } else {
                double dm = x - mean_out[k];
                mean_out[k] += f * dm;
                if (std_out) std_out[k] += wj * dm * (x - mean_out[k]);
            }
        }
        Wrun = Wnew;
    }
    if (std_out)
        for (long k = 0; k < n_out; ++k) std_out[k] = sqrt(fmax(std_out[k], 0.0) / Wrun);
    return GF_OK;
}

gf_status gf_compaction_find_onset(const double *t, const double *rho, long n, const gf_compaction_fit *fit,
                                   double percent, gf_compaction_onset *out)
{
    if (!out) return GF_ERR_ARG;
    out->status = GF_ERR_ARG;
    out->index = -1;
    out->t = out->rho = out->worst_before = NAN;
    if (!t || !rho || !fit || n < 1 || !(percent > 0.0) || fit->nparams != 3) return GF_ERR_ARG;
    if (fit->status != GF_OK) { out->status = fit->status; return GF_ERR_ARG; }
    const double rc = fit->p[GF_COMPACTION_LOGLAW_RHO_C], c = fit->p[GF_COMPACTION_LOGLAW_C], K = fit->p[GF_COMPACTION_LOGLAW_K];
    long i = n;
    while (i > 0) {
        double r = gf_compaction_loglaw_rho(t[i - 1], rc, c, K);
        double dev = isfinite(r) ? fabs(r - rho[i - 1]) / fabs(rho[i - 1]) : INFINITY;
        if (!(dev <= 0.01 * percent)) { out->worst_before = dev; break; }
        --i;
    }
    if (i == n) { out->status = GF_ERR_NOCONV; return GF_ERR_NOCONV; }   /* not even the last point agrees */
    out->index = i;
    out->t = t[i];
    out->rho = rho[i];
    out->status = GF_OK;
    return GF_OK;
}
