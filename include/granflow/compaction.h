/**
 * @file compaction.h
 * @brief Slow compaction of a tapped granular column: Knight's law, the
 *        hydrodynamic log law, their fits, the reduced equation for the
 *        distance to close packing and its average over quenched noise.
 *
 * The laws (t in taps, rho a packing fraction or density):
 *     Knight et al. (1995):  rho(t) = rho_c - A / (1 + B ln(1 + t / tau))
 *     log law:               rho(t) = rho_c - c / ln(K t),   K = F / (c eta0)
 * and the reduced equation of the distance to close packing delta = rho_c - rho
 *     d delta / dt = -(F / eta0) exp(-c / delta),
 * whose late-time solution the log law approximates (see gf_compaction_ode()).
 *
 * How the two laws meet. For t >> tau, ln(1 + t/tau) = ln(t/tau) + tau/t + ...,
 * so Knight's law is
 *     rho_c - rho = (A/B) / (ln(K_k t) + tau/t + O(tau^2/t^2)),   K_k = exp(1/B) / tau:
 * a log law with c = A/B and K = exp(1/B) / tau. The hydrodynamic reading
 * tau = c eta0 / F = 1 / K holds only up to the factor exp(1/B), i.e. when
 * B >> 1; for B = 0.3 the two taus differ by exp(3.3) = 28.
 *
 * Memory: nothing to plan. The fits keep their state on the stack (a
 * gf_fit_lm() and a scan over a fixed grid), the integrators a few doubles;
 * every array is the caller's. Nothing is allocated, printed or timed.
 *
 * Data order: the fits take time series in non-decreasing t, so the points
 * with t >= from_t are one contiguous tail of the arrays (ties are allowed).
 */
#ifndef GRANFLOW_COMPACTION_H
#define GRANFLOW_COMPACTION_H

#include "core.h"
#include "fit.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the laws ---------------------------------------------------------- */

/**
 * Knight's law rho_c - A / (1 + B ln(1 + t / tau)).
 * Defined for tau > 0, t > -tau and 1 + B ln(1 + t/tau) != 0 (always for
 * t >= 0 and B >= 0); NaN elsewhere or for a NaN argument. Units: t and tau
 * the same (taps); rho_c and A the unit of rho; B dimensionless.
 */
double gf_compaction_knight_rho(double t, double rho_c, double A, double B, double tau);

/**
 * The log law rho_c - c / ln(K t). Defined for K t > 1 (the logarithm must
 * be positive; at K t = 1 it diverges); NaN for K t <= 1 or a NaN argument.
 * Units: K is 1 / (unit of t); c the unit of rho.
 */
double gf_compaction_loglaw_rho(double t, double rho_c, double c, double K);

/* ---- fits -------------------------------------------------------------- */

/** Parameter indices of gf_compaction_fit::p for gf_compaction_fit_knight(). */
enum { GF_COMPACTION_KNIGHT_RHO_C = 0, GF_COMPACTION_KNIGHT_A = 1, GF_COMPACTION_KNIGHT_B = 2, GF_COMPACTION_KNIGHT_TAU = 3 };
/** Parameter indices of gf_compaction_fit::p for gf_compaction_fit_loglaw(). */
enum { GF_COMPACTION_LOGLAW_RHO_C = 0, GF_COMPACTION_LOGLAW_C = 1, GF_COMPACTION_LOGLAW_K = 2 };

/** A trend is significant when the slope of rho against ln(1 + t / t_ref)
 *  is this many of its standard errors above zero (one-sided p ~ 0.0013
 *  for Gaussian noise). */
#define GF_COMPACTION_TREND_Z 3.0

/** What a compaction fit found, beyond its gf_status. */
typedef enum gf_compaction_issue {
    GF_COMPACTION_FIT_OK = 0,     /**< converged, every parameter determined */
    GF_COMPACTION_FIT_ARG,        /**< NULL arrays, n < 0, from_t NaN, w_i < 0, bad options (GF_ERR_ARG) */
    GF_COMPACTION_FIT_UNSORTED,   /**< t decreases somewhere (GF_ERR_ARG) */
    GF_COMPACTION_FIT_NEGATIVE_T, /**< a used point has t < 0 (GF_ERR_ARG) */
    GF_COMPACTION_FIT_FEW_POINTS, /**< fewer used points than parameters + 1, or all at one t (GF_ERR_ARG) */
    GF_COMPACTION_FIT_NANINF,     /**< a non-finite t anywhere, or rho or w at a used point (GF_ERR_NANINF) */
    GF_COMPACTION_FIT_CONSTANT,   /**< rho does not change over the used points (GF_ERR_NOCONV) */
    GF_COMPACTION_FIT_NO_TREND,   /**< rho does not rise significantly with ln t (GF_ERR_NOCONV) */
    GF_COMPACTION_FIT_UNDETERMINED, /**< the data do not determine every parameter: singular
                                       normal matrix at the result (GF_ERR_NOCONV) */
    GF_COMPACTION_FIT_NOCONV,     /**< no convergence within max_iter (GF_ERR_NOCONV) */
    GF_COMPACTION_FIT_AT_BOUND,   /**< converged with K t_min on its bound 1 (log law): the law
                                       does not bend the data's way (GF_OK) */
    GF_COMPACTION_FIT_WEAK        /**< converged, but a standard error exceeds its parameter (GF_OK) */
} gf_compaction_issue;

/** Short name of an issue, e.g. "ok", "no_trend", "few_points". Never NULL. */
const char *gf_compaction_issue_str(gf_compaction_issue issue);

/** Human description of an issue. Never NULL. */
const char *gf_compaction_issue_describe(gf_compaction_issue issue);

/** Outcome of gf_compaction_fit_knight() and gf_compaction_fit_loglaw(). Filled on every return;
 *  parameters are NaN when no fit was made (issues ARG .. NO_TREND). */
typedef struct gf_compaction_fit {
    gf_status status;           /**< the value the fit returned */
    gf_compaction_issue issue;  /**< what the fit found (see gf_compaction_issue) */
    int nparams;                /**< 4 (Knight) or 3 (log law) */
    double p[4];                /**< Knight: rho_c, A, B, tau; log law: rho_c, c, K (GF_COMPACTION_KNIGHT_*, GF_COMPACTION_LOGLAW_*) */
    double se[4];               /**< standard errors of p (delta method from the fitted form, see below) */
    double cov[4][4];           /**< covariance of p */
    double rms;                 /**< sqrt(SSR / sum w), units of rho (plain rms for unit weights) */
    double r2;                  /**< weighted R^2 of the used points */
    double ssr;                 /**< weighted sum of squared residuals */
    long first;                 /**< index of the first used point (the tail starts there) */
    long n_used;                /**< used points: index >= first, w_i > 0 */
    double t_min, t_max;        /**< t range of the used points */
    double rho_max;             /**< largest rho used (rho_c, the asymptote, may lie below it:
                                     noisy data scatter above the curve) */
    double trend_z;             /**< slope of rho on ln(1 + t / t_ref) over its standard error,
                                     t_ref the smallest positive used t (see GF_COMPACTION_TREND_Z) */
    double scan_ssr;            /**< SSR at the best grid point of the start scan */
    int iterations;             /**< Levenberg-Marquardt iterations */
    gf_fit_result lm;            /**< the fit in its own parameters q: Knight (rho_c, ln A, ln B, ln tau),
                                     log law (rho_c, ln c, ln K); bits of at_bound / undetermined refer to q */
} gf_compaction_fit;

/**
 * Fits Knight's law to the points with t >= @p from_t.
 *
 * Used points: the tail of the arrays from the first index with t_i >= from_t
 * (t must be non-decreasing), those with w_i > 0. Every t_i must be finite;
 * rho_i and w_i are read only on the tail. At least 5 used points.
 *
 * Checks, in this order (each stops the fit with its issue): arguments, order
 * of t, finite values, t >= 0 on the tail, point count, constant rho (range
 * <= 1e-12 of max |rho|), and a significant rise of rho with ln t
 * (weighted straight line in ln(1 + t/t_ref), slope > GF_COMPACTION_TREND_Z
 * standard errors), which turns away pure noise and decreasing data.
 * Caveat: on fewer than about 8 points the test is weak both ways: the
 * law's curvature counts as scatter (4 noise-free log-law points over three
 * decades give z = 2.6, "no_trend"), and on 6 points of pure noise z > 3
 * about 2 % of the time (Student's t with 4 degrees of freedom).
 *
 * Start point: for fixed (B, tau) the law is linear in (rho_c, A), solved in
 * closed form; a 48 x 48 grid of B in [1e-3, 1e3] and tau in
 * [1e-3 t_ref, 10 t_max] (both log-spaced) is scanned for the least SSR with
 * A > 0 (rho_c free: it is the curve's asymptote, and noisy data scatter
 * above the curve). On more than 2000 points the scan uses every k-th.
 *
 * Polish: gf_fit_lm() with the analytic Jacobian in q = (rho_c, ln A, ln B,
 * ln tau), so A, B, tau > 0 by construction. The
 * covariance of p = (rho_c, A, B, tau) is G cov(q) G, G = diag(1, A, B, tau)
 * (the linearised covariance does not depend on the parametrisation).
 *
 * @param t, rho  n values each (not NULL), t non-decreasing
 * @param w       n weights >= 0 (typically 1/sigma^2) or NULL (all 1)
 * @param from_t  first t to use (-INFINITY or 0: all)
 * @param opt     LM options (max_iter, tolerances) or NULL; its bounds are ignored
 * @param out     result (not NULL)
 * @return GF_OK (issue OK, WEAK or AT_BOUND); GF_ERR_ARG, GF_ERR_NANINF or
 *         GF_ERR_NOCONV with the issue saying why (see gf_compaction_issue).
 */
gf_status gf_compaction_fit_knight(const double *t, const double *rho, const double *w, long n, double from_t,
                        const gf_fit_options *opt, gf_compaction_fit *out);

/**
 * Fits the log law rho_c - c / ln(K t) to the points with t >= @p from_t and
 * t > 0 (t <= 0 lies outside the law's domain and is not used). At least 4
 * used points. Checks as gf_compaction_fit_knight().
 *
 * Start point: for fixed K the law is linear in (rho_c, c); ln(K t_min) is
 * scanned over 160 log-spaced values in [1e-2, 1e3] (K t_min > 1 keeps every
 * used point in the domain) with c > 0.
 *
 * Polish: gf_fit_lm() with the analytic Jacobian in q = (rho_c, ln c, ln K),
 * ln K >= -ln t_min (a trial point on that bound has an
 * infinite residual and is rejected). Covariance of p = (rho_c, c, K) by
 * G = diag(1, c, K).
 *
 * Parameters and return as gf_compaction_fit_knight().
 */
gf_status gf_compaction_fit_loglaw(const double *t, const double *rho, const double *w, long n, double from_t,
                        const gf_fit_options *opt, gf_compaction_fit *out);

/* ---- where the late-time law starts to hold --------------------------- */

/** Onset of the late-time law in one compaction curve (the paper's Fig. 1b:
 *  the line in the (rho, Gamma) plane above which the log law holds). */
typedef struct gf_compaction_onset {
    gf_status status;       /**< GF_OK, or the status of the late-time fit */
    long index;             /**< first point from which on every later point is within the tolerance */
    double t, rho;          /**< its time and density: the onset */
    double worst_before;    /**< relative deviation of the point just before the onset (NaN: none) */
} gf_compaction_onset;

/**
 * Given a late-time log-law fit @p fit (from gf_compaction_fit_loglaw on t >= some T),
 * walks back from the last point and stops at the first point where the fit
 * deviates from the data by more than @p percent per cent of the data,
 * |rho_fit(t_i) - rho_i| > percent / 100 rho_i (or where the law is not
 * defined, K t <= 1). The onset is the point after it: the earliest from
 * which on the fit holds for every later point.
 * @param t, rho  n points, t non-decreasing (as given to the fit)
 * @param percent tolerance in per cent of the density, > 0
 * @return GF_OK; GF_ERR_ARG for bad arguments or a fit that did not succeed
 *         (out->status then says which); GF_ERR_NOCONV when not even the last
 *         point is within the tolerance.
 */
gf_status gf_compaction_find_onset(const double *t, const double *rho, long n, const gf_compaction_fit *fit,
                                   double percent, gf_compaction_onset *out);

/* ---- the reduced equation ---------------------------------------------- */

/** How gf_compaction_ode() solves d delta/dt = -(F/eta0) exp(-c/delta). */
typedef enum gf_compaction_method {
    GF_COMPACTION_QUADRATURE = 0, /**< the exact t(delta) by Gauss-Legendre quadrature, inverted */
    GF_COMPACTION_RK45 = 1        /**< adaptive Dormand-Prince 5(4) in x = ln(1 + t / t_c) */
} gf_compaction_method;

/** Work figures of gf_compaction_ode() (and of one ensemble sample). */
typedef struct gf_compaction_ode_stats {
    long steps;        /**< RK45: accepted steps; quadrature: inversion iterations */
    long rejected;     /**< RK45: rejected steps; quadrature: 0 */
    long evaluations;  /**< right-hand side (RK45) or integrand (quadrature) evaluations */
} gf_compaction_ode_stats;

/** The equation gf_compaction_ode() solves and how (see there). */
typedef struct gf_compaction_ode_desc {
    double delta0;                /**< initial distance to close packing, > 0, with c / delta0 <= 690 */
    double r;                     /**< F / eta0, > 0, units of rho per tap */
    double c;                     /**< > 0, units of rho */
    gf_compaction_method method;  /**< GF_COMPACTION_QUADRATURE or GF_COMPACTION_RK45 */
    double rtol;                  /**< RK45 per-step relative tolerance in [1e-13, 1e-3]; 0 for 1e-10 */
} gf_compaction_ode_desc;

/**
 * delta(t) of d delta/dt = -r exp(-c / delta), r = F / eta0, delta(0) = delta0,
 * at the caller's times.
 *
 * In s = c / delta the solution is a quadrature:
 *     r t / c = integral_{s0}^{s} e^x / x^2 dx,   s0 = c / delta0,
 * and for large s, integral ~ e^s / s^2 (1 + 2/s + 6/s^2 + ...), so
 *     s = ln(K t) + 2 ln s - 2/s + O(1/s^2),   K = r / c = F / (c eta0):
 * the log law delta = c / ln(K t) is the leading term; its relative
 * difference from the exact delta is (s - ln(K t)) / ln(K t) ~ 2 ln s / ln(K t),
 * which decays like 2 ln ln(K t) / ln(K t), not like 1 / ln t.
 *
 * QUADRATURE: the integral over panels of width min(1, s/4) (10-point
 * Gauss-Legendre, relative error below 1e-15 a panel), marched from output
 * to output and inverted by safeguarded Newton in s to |ds| <= 4 eps s: delta
 * to about 1e-14 relative (rtol is not used).
 * RK45: Dormand-Prince 5(4) on d delta/dx = -exp(x + ln(r t_c) - c/delta),
 * x = ln(1 + t / t_c), t_c = delta0 e^{s0} / r (the initial rate closes delta0 in t_c),
 * per-step error <= rtol |delta|, stepping onto each output time; the
 * equation contracts, so the global error stays near rtol (measured against
 * the quadrature over K t = 1e-3 .. 1e20: 4e-11 at rtol 1e-10, 7e-7 at 1e-6).
 *
 * @param ode      delta0, r, c, method and rtol (gf_compaction_ode_desc)
 * @param n_out    number of output times, >= 0
 * @param t_out    n_out times, finite, >= 0, non-decreasing, r t / c <= 1e290
 * @param delta_out n_out values delta(t_out[k]) (may not alias t_out)
 * @param stats    work figures, or NULL
 * @return GF_OK; GF_ERR_ARG for a value out of range, NULL arrays with
 *         n_out > 0 or unsorted times; GF_ERR_BUDGET when RK45 takes more
 *         than 10^6 steps (outputs from there on are NaN).
 */
gf_status gf_compaction_ode(const gf_compaction_ode_desc *ode, long n_out, const double *t_out, double *delta_out,
                            gf_compaction_ode_stats *stats);

/* ---- average over quenched noise --------------------------------------- */

/** Which law each ensemble member follows. */
typedef enum gf_compaction_law {
    GF_COMPACTION_LAW_LOGLAW = 0, /**< rho_j = rho_c_j - c_j / ln(t r / c_j) (NaN where t r / c_j <= 1) */
    GF_COMPACTION_LAW_ODE = 1     /**< rho_j = rho_c_j - delta_j(t), delta_j(0) = rho_c_j - rho0 */
} gf_compaction_law;

/** An ensemble of columns that differ in (rho_c, c): quenched, non-local
 *  noise given as samples with weights. Take gf_compaction_ensemble_desc_defaults(). */
typedef struct gf_compaction_ensemble_desc {
    long n_samples;            /**< samples, >= 1 */
    const double *rho_c;       /**< n_samples close-packing densities (not NULL) */
    const double *c;           /**< n_samples values of c, > 0 (not NULL) */
    const double *weight;      /**< n_samples weights >= 0, not all 0, or NULL (equal) */
    double r;                  /**< F / eta0 shared by all, > 0 */
    double rho0;               /**< ODE: initial density shared by all, < every rho_c_j */
    gf_compaction_law law;     /**< default GF_COMPACTION_LAW_ODE */
    gf_compaction_method method; /**< ODE: default GF_COMPACTION_QUADRATURE */
    double rtol;               /**< ODE with RK45: see gf_compaction_ode(); default 0 (1e-10) */
} gf_compaction_ensemble_desc;

/** Defaults: no samples, r = 1, rho0 = 0.5, the ODE by quadrature. */
gf_compaction_ensemble_desc gf_compaction_ensemble_desc_defaults(void);

/**
 * Weighted mean and standard deviation of rho(t) over the ensemble:
 *     mean_k = sum_j w_j rho_j(t_k) / W,
 *     std_k  = sqrt(sum_j w_j (rho_j(t_k) - mean_k)^2 / W),   W = sum_j w_j
 * (the spread of the population, not of the mean). Accumulated sample by
 * sample with Welford's update in the two output arrays (mean_out holds the
 * running mean, std_out the running sum of squares until the end), so no
 * scratch memory is needed; a single sample gives its own curve bit for bit.
 * Samples with w_j == 0 are skipped. With the ODE, each sample is one
 * gf_compaction_ode() run over all t_out.
 *
 * @param def       the ensemble (not NULL)
 * @param n_out     output times, >= 0
 * @param t_out     n_out times (ODE: as gf_compaction_ode(); log law: any finite)
 * @param mean_out  n_out values (not NULL if n_out > 0)
 * @param std_out   n_out values, or NULL when the spread is not wanted
 *                  (mean and std must not alias each other or t_out)
 * @return GF_OK; GF_ERR_ARG for a bad definition (c_j <= 0, rho_c_j <= rho0
 *         with the ODE, negative or all-zero weights, non-finite values) or
 *         times; GF_ERR_BUDGET as gf_compaction_ode().
 */
gf_status gf_compaction_ensemble(const gf_compaction_ensemble_desc *def, long n_out, const double *t_out,
                                 double *mean_out, double *std_out);

#ifdef __cplusplus
}
#endif
#endif
