/**
 * @file fit.h
 * @brief Nonlinear least squares (Levenberg-Marquardt) and the fit of the
 *        cycle-averaged convection roll.
 *
 * Memory: nothing to plan. The fitter calls the model one point at a time
 * and accumulates the normal equations as it goes, so it keeps no per-point
 * storage; its whole state (at most GF_FIT_MAX_PARAMS^2 doubles) lives on the
 * stack of the call. The caller's data arrays are only read.
 *
 * Determinism: points are always visited in index order, so the same inputs
 * give the same bits.
 */
#ifndef GRANFLOW_FIT_H
#define GRANFLOW_FIT_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Most parameters one fit can have. */
#define GF_FIT_MAX_PARAMS 8

/**
 * Model of point @p i at parameters @p p (nparams values).
 * Returns f_i(p). When @p dfdp is not NULL (only if the problem says
 * `analytic`), also stores df_i/dp_j in dfdp[j] for every parameter j.
 * A point where the model is undefined may return NaN or an infinity: at the
 * start point that is an error (GF_ERR_NANINF); at a trial point the step is
 * rejected and a shorter one tried.
 */
typedef double (*gf_fit_model_fn)(void *ctx, long i, const double *p, double *dfdp);

/**
 * A least-squares problem: minimise
 *     SSR(p) = sum_i w_i (y_i - f_i(p))^2,   i = 0 .. n-1,
 * over p. With y == NULL every y_i is 0, so a caller with a residual
 * vector r_i(p) of its own returns it as f_i and minimises sum w_i r_i^2.
 * With w == NULL every w_i is 1. Points with w_i == 0 are skipped entirely
 * (the model is not called there and y_i may be anything, NaN included).
 */
typedef struct gf_fit_problem {
    int nparams;           /**< parameters, 1 .. GF_FIT_MAX_PARAMS */
    long n;                /**< points; at least nparams of them with w_i > 0 */
    gf_fit_model_fn model;  /**< required */
    int analytic;          /**< nonzero: model fills dfdp; 0: central differences */
    const double *y;       /**< n data values, or NULL (all 0) */
    const double *w;       /**< n weights >= 0 (typically 1 / sigma_i^2), or NULL (all 1) */
    void *ctx;             /**< passed to model untouched */
} gf_fit_problem;

/** Options of gf_fit_lm(); take gf_fit_options_defaults() and change fields. */
typedef struct gf_fit_options {
    int max_iter;          /**< most iterations (Jacobian evaluations), >= 1; default 200 */
    double xtol;           /**< converged when |S dp| <= xtol |S p|, S = sqrt(diag(J^T W J)); default 1e-10 */
    double ftol;           /**< converged when the actual and the predicted reduction of SSR
                                over a step are both <= ftol SSR; default 1e-12 */
    double lambda0;        /**< initial damping, relative to diag(J^T W J); > 0; default 1e-3 */
    double fd_step;        /**< central-difference step h_j = fd_step * max(|p_j|, fd_floor);
                                default 6.0555e-6 (cube root of DBL_EPSILON) */
    double fd_floor;       /**< smallest |p_j| the step is scaled by (so p_j = 0 still gets
                                a step); default 1e-6 */
    double rank_tol;       /**< a pivot of the unit-diagonal normal matrix below this marks a
                                parameter the data do not determine; default 1e-10 */
    double lower[GF_FIT_MAX_PARAMS]; /**< lower bounds; default -INFINITY */
    double upper[GF_FIT_MAX_PARAMS]; /**< upper bounds; default +INFINITY */
} gf_fit_options;

/** Outcome of gf_fit_lm(). Filled on every return; on GF_ERR_ARG and on
 *  GF_ERR_NANINF at the start point, p is the start point (or NaN) and the
 *  figures are NaN. */
typedef struct gf_fit_result {
    gf_status status;      /**< the value gf_fit_lm() returned */
    double p[GF_FIT_MAX_PARAMS];   /**< best parameters found (within the bounds) */
    double se[GF_FIT_MAX_PARAMS];  /**< standard errors sqrt(cov_jj) */
    double cov[GF_FIT_MAX_PARAMS][GF_FIT_MAX_PARAMS]; /**< covariance s^2 (J^T W J)^-1 at p */
    double ssr;            /**< sum_i w_i (y_i - f_i(p))^2 at p */
    double s2;             /**< residual variance SSR / (m - r), m = points with w_i > 0,
                                r = free parameters the data determine (nparams less the
                                fixed and the undetermined ones); NaN when m == r */
    double rms;            /**< sqrt(SSR / sum_i w_i), in units of y (plain rms for unit weights) */
    double r2;             /**< 1 - SSR / SStot (see gf_fit_r2()) when y was given, else NaN */
    int iterations;        /**< iterations taken; each forms J^T W J once and tries one or more steps */
    long evaluations;      /**< calls of the model */
    int rank;              /**< parameters the data determine (nparams unless degenerate) */
    int degenerate;        /**< 1 when rank < nparams (singular J^T W J at p) */
    unsigned undetermined; /**< bit j set: parameter j is not determined by the data */
    unsigned at_bound;     /**< bit j set: p_j is at one of its bounds */
} gf_fit_result;

/** Default options: 200 iterations, xtol 1e-10, ftol 1e-12, lambda0 1e-3,
 *  fd_step cbrt(DBL_EPSILON), fd_floor 1e-6, rank_tol 1e-10, no bounds. */
gf_fit_options gf_fit_options_defaults(void);

/**
 * Fits @p pr from the start point @p p0 (nparams values) by Levenberg-Marquardt.
 *
 * Each iteration solves the damped normal equations
 *     (J^T W J + lambda D) dp = J^T W (y - f),   D = diag(J^T W J),
 * by a Cholesky factorisation in double precision, tries p + dp and keeps it
 * when SSR decreases (lambda then shrinks), else raises lambda and tries again.
 * Jacobian: the model's (analytic) or central differences with step h_j (see
 * gf_fit_options; one-sided next to a bound), 2 nparams + 1 model calls per
 * point and iteration.
 *
 * Bounds: the start point and every trial point are clamped into
 * [lower, upper]; a parameter at a bound whose descent direction points out
 * of the box is held for that step. Standard errors are those of the
 * unconstrained problem at the final point (at_bound says which are held).
 *
 * Covariance: cov = s^2 (J^T W J)^-1 at the result, with the residual
 * variance s^2 = SSR / (m - r), m the points with w_i > 0 and r the free
 * parameters the data determine, so se is right when the weights are only
 * known up to a common factor (with right weights 1 / sigma_i^2, s^2 ~ 1).
 * A parameter fixed by lower == upper has se = 0 and is not counted in r.
 * When the data do not determine some parameters (a pivot at or below
 * rank_tol in the Cholesky factorisation, in parameter order, of the
 * unit-diagonal J^T W J: that parameter is a combination of earlier ones),
 * those get se = INFINITY and their undetermined bits, and the others the
 * standard errors with those held fixed.
 *
 * @param pr   the problem (not NULL)
 * @param opt  options, or NULL for gf_fit_options_defaults()
 * @param p0   start point, nparams finite values (not NULL)
 * @param res  result (not NULL), filled on every return
 * @return GF_OK converged (xtol or ftol test, SSR == 0 or no step improves p);
 *         GF_ERR_ARG for NULL pointers, nparams out of 1..GF_FIT_MAX_PARAMS,
 *         fewer than nparams points with w_i > 0, w_i < 0, a non-finite p0,
 *         lower > upper or bad options;
 *         GF_ERR_NANINF for a non-finite w_i, or y_i at a point with w_i > 0,
 *         or a non-finite model value or derivative at the start point (or
 *         derivative at an accepted point); res->p is the last finite point;
 *         GF_ERR_NOCONV when max_iter iterations did not converge, or when the
 *         data do not determine all parameters (res->degenerate == 1, checked
 *         after convergence); res holds the best point found.
 */
gf_status gf_fit_lm(const gf_fit_problem *pr, const gf_fit_options *opt, const double *p0, gf_fit_result *res);

/**
 * Coefficient of determination R^2 = 1 - SSR / SStot with
 * SStot = sum_i w_i (y_i - ybar)^2 and ybar = sum w_i y_i / sum w_i.
 * Points with w_i == 0 are skipped. @p w may be NULL (all 1).
 * @return R^2 (<= 1; negative when the fit is worse than the mean), or NaN
 *         when n < 1, y is NULL, SStot == 0 or a used value is not finite.
 */
double gf_fit_r2(const double *y, const double *w, long n, double ssr);

/* ------------------------------------------------------------------------ */

/**
 * The cycle-averaged convection roll: vertical velocity
 *     v_z(x, z) = v0 exp(k^2 l_z z) [1 - kL cosh(k x) / sinh(kL)]
 * with x measured from the container's centre (|x| <= L inside), L the half
 * width, z the height above the floor. v0 > 0 means upward flow in the
 * centre (and downward flow near the walls, where the bracket is negative):
 * the bracket averages to zero over -L..L, so there is no net flux. k > 0
 * sets how narrow the downward wall layers are (about 1/k); l_z sets the
 * growth (> 0) or decay (< 0) with height, through exp(a z), a = k^2 l_z.
 * Units: x, z, L and 1/k the same length unit, v0 a velocity, l_z a length.
 * Evaluated without overflow or cancellation for any kL > 0 (series below
 * kL = 1, exponential forms above); 0 for k == 0.
 */
double gf_fit_roll_profile(double v0, double k, double lz, double L, double x, double z);

/** Outcome of gf_fit_roll(). */
typedef struct gf_fit_roll_result {
    gf_status status;      /**< the value gf_fit_roll() returned */
    double v0, k, lz;      /**< fitted parameters */
    double se_v0, se_k, se_lz; /**< their standard errors (see gf_fit_lm()) */
    double r2;             /**< weighted R^2 */
    double rms;            /**< weighted rms residual, units of v */
    double ssr;            /**< weighted sum of squared residuals */
    double cov[3][3];      /**< covariance of (v0, k, l_z) (INFINITY / NaN where undetermined) */
    double z_ref;          /**< reference height of the polish, (z_min + z_max) / 2 */
    double scan_kL, scan_a; /**< best grid point of the scan: kL and a = k^2 l_z */
    gf_fit_result lm;       /**< the polishing fit in its own parameters q = (c, k, a):
                                c the centre velocity at z_ref, a = k^2 l_z (iterations,
                                rank, degenerate, undetermined bits refer to q) */
} gf_fit_roll_result;

/** The samples gf_fit_roll() fits. */
typedef struct gf_fit_roll_desc {
    const double *x, *z, *v;   /**< n samples each (not NULL); x from the centre, z from the floor */
    const double *w;           /**< n weights >= 0, or NULL (all 1) */
    long n;                    /**< samples; at least 3 with w_i > 0 */
    double L;                  /**< half width of the container, > 0 and finite */
} gf_fit_roll_desc;

/**
 * Fits gf_fit_roll_profile() to samples (x_i, z_i, v_i) with weights w_i.
 *
 * No start point is needed. For fixed k and a = k^2 l_z the model is linear
 * in its amplitude, whose best value and SSR follow in closed form; the fit scans
 * kL over 48 log-spaced values in [0.05, 8] and a (z_max - z_min) over 41
 * values in [-8, 8] (z range of the points with w_i > 0), takes the grid
 * point of least SSR and polishes it with gf_fit_lm() (analytic Jacobian)
 * with kL held in [1e-3, 50]. The polish works in q = (c, k, a),
 *     v = c exp(a (z - z_ref)) B(kL, x/L) / B(kL, 0),   B the bracket above,
 * where the three are nearly independent even for small kL (in (v0, k, l_z)
 * the data fix only v0 (kL)^2 / 6 there, a long curved valley); v0, l_z and
 * their covariance follow from q by the exact linear map (delta method):
 * v0 = c exp(-a z_ref) / B(kL, 0), l_z = a / k^2.
 *
 * Caveat: for kL below about 0.5 the bracket is nearly (kL)^2 (1 - 3 x^2/L^2) / 6
 * for every k, so noisy data determine v0 (kL)^2 well but k (and with it v0
 * and l_z) poorly; the standard errors are then large and, being linearised,
 * only indicative. The fit may then end on the bound kL = 1e-3 (see
 * out->lm.at_bound).
 *
 * @param in       the samples x, z, v, weights w, count n and half width L (gf_fit_roll_desc)
 * @param opt      LM options (iterations, tolerances) or NULL for the defaults;
 *                 its bounds are ignored (the fit sets its own, above)
 * @param out      result (not NULL), filled on every return
 * @return GF_OK; GF_ERR_ARG for NULL arrays, n too small, L <= 0, w_i < 0 or
 *         bad options; GF_ERR_NANINF for a non-finite x_i, z_i, w_i or v_i
 *         (at a point with w_i > 0); GF_ERR_NOCONV when the polish did not
 *         converge or the data do not determine the three parameters
 *         (out->lm.degenerate), e.g. all samples at one height.
 */
gf_status gf_fit_roll(const gf_fit_roll_desc *in, const gf_fit_options *opt, gf_fit_roll_result *out);

#ifdef __cplusplus
}
#endif
#endif
