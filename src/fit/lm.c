/*
 * Levenberg-Marquardt least squares.
 *
 * Problem: minimise SSR(p) = sum_i w_i (y_i - f_i(p))^2 over p (P <= 8
 * parameters, n points). With d_i = df_i/dp (a P-vector) the Gauss-Newton
 * model of SSR around p is
 *     SSR(p + dp) ~ SSR(p) - 2 b.dp + dp^T A dp,
 *     A = sum_i w_i d_i d_i^T  (= J^T W J),   b = sum_i w_i (y_i - f_i) d_i,
 * so A and b are sums over points and the points are visited one at a time,
 * with no per-point storage.
 *
 * Step (Marquardt): (A + lambda D) dp = b, D = diag(A) (floored at 1e-16 of
 * its largest entry so a parameter without influence still gets a finite
 * pivot), solved by Cholesky in double precision; a non-positive pivot
 * raises lambda. The predicted reduction of a step is
 *     pred = 2 b.dp - dp^T A dp   (= dp^T A dp + 2 lambda dp^T D dp > 0),
 * the actual one act = SSR(p) - SSR(p + dp). A step is kept when act > 0,
 * and lambda follows the gain rho = act / pred (Nielsen 1999):
 *     kept:     lambda *= max(1/3, 1 - (2 rho - 1)^3),  nu = 2
 *     rejected: lambda *= nu, nu *= 2.
 *
 * Bounds: p + dp is clamped into [lower, upper]; a parameter at a bound with
 * b pointing out of the box (or with lower == upper) is held (its row and
 * column of the system replaced by the identity, its right-hand side 0).
 *
 * Jacobian: analytic from the model, or central differences
 *     d_ij = (f_i(p + h_j e_j) - f_i(p - h_j e_j)) / (2 h_j),
 *     h_j = fd_step max(|p_j|, fd_floor),
 * truncation error O(h^2), with h_j rounded to a representable step, and a
 * one-sided difference when p_j -+ h_j would leave the box.
 *
 * Tests: converged when (i) |S dp| <= xtol |S p| with S = sqrt(diag A),
 * (ii) act <= ftol SSR and pred <= ftol SSR on a kept step, (iii) SSR == 0,
 * (iv) the projected b is 0, or (v) no step improves p (a step small by (i)
 * is rejected, or lambda passes 1e100).
 *
 * Covariance at the result: C = S^-1 A S^-1 (unit diagonal) is factorised by
 * Cholesky in parameter order; a pivot <= rank_tol means that parameter is
 * (to that tolerance) a combination of the earlier ones, and it is dropped.
 * For the kept set K, cov_KK = s^2 S^-1 C_KK^-1 S^-1, s^2 = SSR / (m - |K|),
 * m the points with w_i > 0.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "granflow/fit.h"

enum { NP = GF_FIT_MAX_PARAMS };

typedef struct lm_work {
    const gf_fit_problem *pr;
    const gf_fit_options *o;
    int np;
    long nfev;
    double A[NP][NP];   /* normal matrix at the current point */
    double b[NP];       /* right-hand side at the current point */
} lm_work;

gf_fit_options gf_fit_options_defaults(void)
{
    gf_fit_options o;
    o.max_iter = 200;
    o.xtol = 1e-10;
    o.ftol = 1e-12;
    o.lambda0 = 1e-3;
    o.fd_step = 6.0554544523933395e-06;  /* DBL_EPSILON^(1/3): balances O(h^2) truncation and eps/h rounding */
    o.fd_floor = 1e-6;
    o.rank_tol = 1e-10;
    for (int j = 0; j < NP; ++j) {
        o.lower[j] = -INFINITY;
        o.upper[j] = INFINITY;
    }
    return o;
}

static double weight(const gf_fit_problem *pr, long i) { return pr->w ? pr->w[i] : 1.0; }
static double datum(const gf_fit_problem *pr, long i) { return pr->y ? pr->y[i] : 0.0; }

/* SSR at p; NaN or an infinity when the model is not finite somewhere. */
static double ssr_at(lm_work *wk, const double *p)
{
    const gf_fit_problem *pr = wk->pr;
    double s = 0.0;
    for (long i = 0; i < pr->n; ++i) {
        double w = weight(pr, i);
        if (w == 0.0) continue;
        double r = datum(pr, i) - pr->model(pr->ctx, i, p, NULL);
        wk->nfev++;
        s += w * r * r;
    }
    return s;
}

/* Derivatives of f_i at p by differences; f0 = f_i(p). Returns 0 if any is not finite. */
static int fd_gradient(lm_work *wk, long i, const double *p, double f0, double *d)
{
    const gf_fit_problem *pr = wk->pr;
    const gf_fit_options *o = wk->o;
    double q[NP];
    memcpy(q, p, sizeof(double) * (size_t)wk->np);
    for (int j = 0; j < wk->np; ++j) {
        double lo = o->lower[j], hi = o->upper[j];
        if (lo == hi) { d[j] = 0.0; continue; }
        double h = o->fd_step * fmax(fabs(p[j]), o->fd_floor);
        double up = p[j] + h, dn = p[j] - h;
        int can_up = up <= hi, can_dn = dn >= lo;
        if (!can_up && !can_dn) {   /* box narrower than 2h: the wider side */
            if (hi - p[j] >= p[j] - lo) { up = hi; can_up = 1; }
            else { dn = lo; can_dn = 1; }
        }
        double fu = f0, fd = f0, xu = p[j], xd = p[j];
        if (can_up) { q[j] = up; fu = pr->model(pr->ctx, i, q, NULL); xu = up; wk->nfev++; }
        if (can_dn) { q[j] = dn; fd = pr->model(pr->ctx, i, q, NULL); xd = dn; wk->nfev++; }
        q[j] = p[j];
        /* xu - xd is the step actually taken, exact in binary */
        d[j] = (fu - fd) / (xu - xd);
        if (!isfinite(d[j])) return 0;
    }
    return 1;
}

/* A, b and SSR at p. Returns 0 when a value or derivative is not finite. */
static int normal_at(lm_work *wk, const double *p, double *ssr)
{
    const gf_fit_problem *pr = wk->pr;
    const int np = wk->np;
    double s = 0.0;
    memset(wk->A, 0, sizeof wk->A);
    memset(wk->b, 0, sizeof wk->b);
    for (long i = 0; i < pr->n; ++i) {
        double w = weight(pr, i);
        if (w == 0.0) continue;
        double d[NP];
        double f = pr->model(pr->ctx, i, p, pr->analytic ? d : NULL);
        wk->nfev++;
        if (!isfinite(f)) return 0;
        if (pr->analytic) {
            for (int j = 0; j < np; ++j)
                if (!isfinite(d[j])) return 0;
        } else if (!fd_gradient(wk, i, p, f, d)) {
            return 0;
        }
        double r = datum(pr, i) - f;
        s += w * r * r;
        for (int j = 0; j < np; ++j) {
            double wd = w * d[j];
            wk->b[j] += wd * r;
            for (int k = 0; k <= j; ++k) wk->A[j][k] += wd * d[k];
        }
    }
    for (int j = 0; j < np; ++j)
        for (int k = j + 1; k < np; ++k) wk->A[j][k] = wk->A[k][j];
    *ssr = s;
    return isfinite(s);
}

/* In-place Cholesky M = L L^T of the leading n x n block (L in the lower
 * triangle). Returns 0 on a non-positive or non-finite pivot. */
static int cholesky(double M[NP][NP], int n)
{
    for (int j = 0; j < n; ++j) {
        double piv = M[j][j];
        for (int k = 0; k < j; ++k) piv -= M[j][k] * M[j][k];
        if (!(piv > 0.0) || !isfinite(piv)) return 0;
        double l = sqrt(piv);
        M[j][j] = l;
        for (int i = j + 1; i < n; ++i) {
            double s = M[i][j];
            for (int k = 0; k < j; ++k) s -= M[i][k] * M[j][k];
            M[i][j] = s / l;
        }
    }
    return 1;
}

/* Solves L L^T x = r with the factor of cholesky(). */
static void cholesky_solve(double L[NP][NP], int n, const double *r, double *x)
{
    double t[NP];
    for (int i = 0; i < n; ++i) {
        double s = r[i];
        for (int k = 0; k < i; ++k) s -= L[i][k] * t[k];
        t[i] = s / L[i][i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = t[i];
        for (int k = i + 1; k < n; ++k) s -= L[k][i] * x[k];
        x[i] = s / L[i][i];
    }
}

static int options_ok(const gf_fit_options *o, int np)
{
    if (o->max_iter < 1) return 0;
    if (!(o->xtol >= 0.0) || !(o->ftol >= 0.0) || !isfinite(o->xtol) || !isfinite(o->ftol)) return 0;
    if (!(o->lambda0 > 0.0) || !isfinite(o->lambda0)) return 0;
    if (!(o->fd_step > 0.0) || !isfinite(o->fd_step)) return 0;
    if (!(o->fd_floor > 0.0) || !isfinite(o->fd_floor)) return 0;
    if (!(o->rank_tol >= 0.0) || !(o->rank_tol < 1.0)) return 0;
    for (int j = 0; j < np; ++j) {
        double lo = o->lower[j], hi = o->upper[j];
        if (isnan(lo) || isnan(hi) || lo > hi || lo == INFINITY || hi == -INFINITY) return 0;
    }
    return 1;
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* Fills se, cov, rank, undetermined from A at the result. */
static void covariance(const lm_work *wk, double ssr, long m, gf_fit_result *res)
{
    const int np = wk->np;
    const gf_fit_options *o = wk->o;
    double sc[NP], C[NP][NP];
    int idx[NP], nk = 0, nfree = 0;
    unsigned undet = 0;
    for (int j = 0; j < np; ++j) {
        sc[j] = sqrt(wk->A[j][j]);
        if (o->lower[j] == o->upper[j]) continue;   /* fixed by its bounds */
        nfree++;
        if (!(sc[j] > 0.0) || !isfinite(sc[j])) { undet |= 1u << j; continue; }
        /* left-looking Cholesky of the unit-diagonal matrix over the kept
         * parameters so far; a small pivot means dependence on them */
        double row[NP];
        for (int a = 0; a < nk; ++a) {
            int k = idx[a];
            double s = wk->A[j][k] / (sc[j] * sc[k]);
            for (int c = 0; c < a; ++c) s -= row[c] * C[a][c];
            row[a] = s / C[a][a];
        }
        double piv = 1.0;
        for (int a = 0; a < nk; ++a) piv -= row[a] * row[a];
        if (!(piv > o->rank_tol)) { undet |= 1u << j; continue; }
        for (int a = 0; a < nk; ++a) C[nk][a] = row[a];
        C[nk][nk] = sqrt(piv);
        idx[nk++] = j;
    }
    res->undetermined = undet;
    res->rank = np - (nfree - nk);
    res->degenerate = nk < nfree;
    long dof = m - nk;
    res->s2 = dof > 0 ? ssr / (double)dof : NAN;
    for (int j = 0; j < np; ++j) {
        res->se[j] = 0.0;
        for (int k = 0; k < np; ++k) res->cov[j][k] = 0.0;
    }
    for (int j = 0; j < np; ++j)
        if (undet & (1u << j)) {
            res->se[j] = INFINITY;
            for (int k = 0; k < np; ++k) res->cov[j][k] = res->cov[k][j] = NAN;
            res->cov[j][j] = INFINITY;
        }
    /* inverse of C_KK column by column */
    for (int a = 0; a < nk; ++a) {
        double e[NP] = { 0 }, x[NP];
        e[a] = 1.0;
        cholesky_solve(C, nk, e, x);
        for (int c = a; c < nk; ++c) {   /* lower half, mirrored: exactly symmetric */
            int j = idx[c], k = idx[a];
            res->cov[j][k] = res->cov[k][j] = res->s2 * x[c] / (sc[j] * sc[k]);
        }
    }
    for (int a = 0; a < nk; ++a) res->se[idx[a]] = sqrt(res->cov[idx[a]][idx[a]]);
}

double gf_fit_r2(const double *y, const double *w, long n, double ssr)
{
    if (!y || n < 1 || !isfinite(ssr)) return NAN;
    double sw = 0.0, swy = 0.0;
    for (long i = 0; i < n; ++i) {
        double wi = w ? w[i] : 1.0;
        if (wi == 0.0) continue;
        sw += wi;
        swy += wi * y[i];
    }
    if (!(sw > 0.0)) return NAN;
    double ybar = swy / sw, tot = 0.0;
    for (long i = 0; i < n; ++i) {
        double wi = w ? w[i] : 1.0;
        if (wi == 0.0) continue;
        double d = y[i] - ybar;
        tot += wi * d * d;
    }
    if (!(tot > 0.0) || !isfinite(tot)) return NAN;
    return 1.0 - ssr / tot;
}

static gf_status finish(gf_fit_result *res, gf_status s)
{
    res->status = s;
    return s;
}

gf_status gf_fit_lm(const gf_fit_problem *pr, const gf_fit_options *opt, const double *p0, gf_fit_result *res)
{
    if (!res) return GF_ERR_ARG;
    memset(res, 0, sizeof *res);
    for (int j = 0; j < NP; ++j) {
        res->p[j] = res->se[j] = NAN;
        for (int k = 0; k < NP; ++k) res->cov[j][k] = NAN;
    }
    res->ssr = res->s2 = res->rms = res->r2 = NAN;
    if (!pr || !p0 || !pr->model || pr->nparams < 1 || pr->nparams > NP || pr->n < pr->nparams)
        return finish(res, GF_ERR_ARG);
    const gf_fit_options defaults = gf_fit_options_defaults();
    const gf_fit_options *o = opt ? opt : &defaults;
    const int np = pr->nparams;
    for (int j = 0; j < np; ++j) res->p[j] = p0[j];
    if (!options_ok(o, np)) return finish(res, GF_ERR_ARG);
    for (int j = 0; j < np; ++j)
        if (!isfinite(p0[j])) return finish(res, GF_ERR_ARG);

    /* data: weights >= 0 and finite, y finite where used */
    long m = 0;
    double sumw = 0.0;
    int nonfinite = 0;
    for (long i = 0; i < pr->n; ++i) {
        double w = weight(pr, i);
        if (isnan(w) || isinf(w)) { nonfinite = 1; continue; }
        if (w < 0.0) return finish(res, GF_ERR_ARG);
        if (w == 0.0) continue;
        if (!isfinite(datum(pr, i))) nonfinite = 1;
        m++;
        sumw += w;
    }
    if (nonfinite) return finish(res, GF_ERR_NANINF);
    if (m < np) return finish(res, GF_ERR_ARG);

    lm_work wk;
    wk.pr = pr;
    wk.o = o;
    wk.np = np;
    wk.nfev = 0;
    double p[NP];
    for (int j = 0; j < np; ++j) p[j] = res->p[j] = clamp(p0[j], o->lower[j], o->upper[j]);

    double ssr;
    if (!normal_at(&wk, p, &ssr)) {
        res->evaluations = wk.nfev;
        return finish(res, GF_ERR_NANINF);
    }

    double lambda = o->lambda0, nu = 2.0;
    int converged = ssr == 0.0, fresh = 1, iter = 0;
    while (!converged && iter < o->max_iter) {
        /* held parameters: fixed, or at a bound with the descent pointing out */
        int held[NP];
        int any_free = 0;
        for (int j = 0; j < np; ++j) {
            double lo = o->lower[j], hi = o->upper[j];
            held[j] = lo == hi || (p[j] <= lo && wk.b[j] < 0.0) || (p[j] >= hi && wk.b[j] > 0.0);
            if (!held[j] && wk.b[j] != 0.0) any_free = 1;
        }
        if (!any_free) { converged = 1; break; }
        iter++;
        double dmax = 0.0, D[NP], S[NP];
        for (int j = 0; j < np; ++j) {
            S[j] = sqrt(wk.A[j][j]);
            if (!held[j]) dmax = fmax(dmax, wk.A[j][j]);
        }
        for (int j = 0; j < np; ++j) D[j] = dmax > 0.0 ? fmax(wk.A[j][j], 1e-16 * dmax) : 1.0;
        double Sp = 0.0;
        for (int j = 0; j < np; ++j) Sp += (S[j] * p[j]) * (S[j] * p[j]);
        Sp = sqrt(Sp);

        for (;;) {
            double M[NP][NP], rhs[NP], dp[NP], pt[NP];
            for (int j = 0; j < np; ++j) {
                for (int k = 0; k < np; ++k) M[j][k] = (held[j] || held[k]) ? 0.0 : wk.A[j][k];
                M[j][j] = held[j] ? 1.0 : wk.A[j][j] + lambda * D[j];
                rhs[j] = held[j] ? 0.0 : wk.b[j];
            }
            if (!cholesky(M, np)) {
                lambda *= nu;
                nu *= 2.0;
                if (!(lambda < 1e100)) { converged = 1; break; }
                continue;
            }
            cholesky_solve(M, np, rhs, dp);
            int moved = 0;
            double Sdp = 0.0;
            for (int j = 0; j < np; ++j) {
                pt[j] = clamp(p[j] + dp[j], o->lower[j], o->upper[j]);
                dp[j] = pt[j] - p[j];
                if (dp[j] != 0.0) moved = 1;
                Sdp += (S[j] * dp[j]) * (S[j] * dp[j]);
            }
            if (!moved) { converged = 1; break; }
            int small = sqrt(Sdp) <= o->xtol * Sp;
            double st = ssr_at(&wk, pt);
            if (isfinite(st) && st < ssr) {
                double pred = 0.0;
                for (int j = 0; j < np; ++j) {
                    double Adp = 0.0;
                    for (int k = 0; k < np; ++k) Adp += wk.A[j][k] * dp[k];
                    pred += dp[j] * (2.0 * wk.b[j] - Adp);
                }
                double act = ssr - st;
                double rho = pred > 0.0 ? act / pred : 0.0;
                double t = 2.0 * rho - 1.0;
                lambda *= fmax(1.0 / 3.0, 1.0 - t * t * t);
                nu = 2.0;
                if (small || st == 0.0 || (act <= o->ftol * ssr && pred <= o->ftol * ssr)) converged = 1;
                memcpy(p, pt, sizeof(double) * (size_t)np);
                ssr = st;
                fresh = 0;
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if (small || !(lambda < 1e100)) { converged = 1; break; }
        }
        if (!fresh && !converged) {
            if (!normal_at(&wk, p, &ssr)) {
                memcpy(res->p, p, sizeof(double) * (size_t)np);
                res->iterations = iter;
                res->evaluations = wk.nfev;
                return finish(res, GF_ERR_NANINF);
            }
            fresh = 1;
        }
    }

    memcpy(res->p, p, sizeof(double) * (size_t)np);
    res->iterations = iter;
    if (!fresh && !normal_at(&wk, p, &ssr)) {
        res->evaluations = wk.nfev;
        res->ssr = ssr;
        return finish(res, GF_ERR_NANINF);
    }
    res->evaluations = wk.nfev;
    res->ssr = ssr;
    res->rms = sqrt(ssr / sumw);
    res->r2 = pr->y ? gf_fit_r2(pr->y, pr->w, pr->n, ssr) : NAN;
    for (int j = 0; j < np; ++j)
        if (p[j] == o->lower[j] || p[j] == o->upper[j]) res->at_bound |= 1u << j;
    covariance(&wk, ssr, m, res);
    if (!converged || res->degenerate) return finish(res, GF_ERR_NOCONV);
    return finish(res, GF_OK);
}
