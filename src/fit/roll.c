/*
 * Fit of the cycle-averaged convection roll.
 *
 * Profile (x from the centre, L the half width, z above the floor):
 *     v(x, z) = v0 exp(a z) B(u, s),   a = k^2 l_z,  u = kL,  s = x / L,
 *     B(u, s) = 1 - u cosh(u s) / sinh(u).
 * B has zero mean over s in [-1, 1] and B -> (u^2 / 6)(1 - 3 s^2) as u -> 0.
 *
 * B without cancellation: sinh(u) - u cosh(us) = sum_{m>=1} u^(2m+1)/(2m)!
 * (1/(2m+1) - s^(2m)) (the m = 0 terms cancel exactly), so for small u
 *     B  = N / sinh(u),          N  = sum_{m>=1} u^(2m+1)/(2m)! (1/(2m+1) - s^(2m)),
 *     B' = (N' - B cosh u) / sinh(u),  N' = sum_{m>=1} u^(2m)/(2m)! (1 - (2m+1) s^(2m)),
 * used for u < 1 and u|s| < 4 (terms fall off like 1/(2m)!). Elsewhere
 * cosh(us)/sinh(u) = exp(u(|s| - 1)) (1 + exp(-2u|s|)) / (1 - exp(-2u)),
 * which never overflows inside the container, and
 *     B = 1 - u R,  B' = -R (1 + u|s| tanh(u|s|) - u / tanh u),   R = cosh(us)/sinh(u).
 *
 * Jacobian: df/dv0 = exp(az) B, df/dk = v0 exp(az) (2 k l_z z B + L B'),
 * df/dl_z = v0 exp(az) B k^2 z.
 *
 * Fitted form: q = (c, k, a) with z_ref = (z_min + z_max) / 2 and the shape
 * normalised in the centre, Bn = B(u, s) / B(u, 0):
 *     v = c exp(a (z - z_ref)) Bn(u, s),
 *     dv/dc = exp(a dz) Bn,  dv/dk = c exp(a dz) L dBn/du,  dv/da = c exp(a dz) Bn dz,
 *     dBn/du = (B'(s) B(0) - B(s) B'(0)) / B(0)^2.
 * (In (v0, k, l_z) small u is a curved valley v0 u^2 ~ const, l_z = a / k^2,
 * where LM crawls; in q it is straight.) Back: v0 = c exp(-a z_ref) / B(u, 0),
 * l_z = a / k^2, and with G = d(v0, k, l_z)/d(c, k, a),
 *     G = [ e/B0   -v0 L B0'/B0   -z_ref v0 ]
 *         [ 0       1              0        ]      e = exp(-a z_ref),
 *         [ 0      -2a/k^3         1/k^2    ]
 * cov(v0, k, l_z) = G cov(q) G^T.
 *
 * Start: for fixed (u, a) the model is g_i c with g_i = exp(a dz_i) Bn_i, so
 * c = sum w g v / sum w g^2 and SSR = sum w v^2 - (sum w g v)^2 / sum w g^2.
 * These are scanned over a grid of (u, a) (see fit.h) and the best grid
 * point is polished by Levenberg-Marquardt in q.
 */
#include <math.h>
#include <string.h>
#include "granflow/fit.h"

enum { SCAN_K = 48, SCAN_A = 41 };
static const double SCAN_U_LO = 0.05, SCAN_U_HI = 8.0, SCAN_AZ = 8.0;
static const double POLISH_U_LO = 1e-3, POLISH_U_HI = 50.0;

/* B(u, s) and dB/du, u >= 0 */
static double bracket(double u, double s, double *dbdu)
{
    double as = fabs(s);
    if (u == 0.0) {
        if (dbdu) *dbdu = 0.0;
        return 0.0;
    }
    if (u < 1.0 && u * as < 4.0) {
        double u2 = u * u, s2 = s * s;
        double t = 0.5 * u2;     /* u^(2m) / (2m)!, m = 1 */
        double s2m = s2;         /* s^(2m) */
        double N = 0.0, Np = 0.0;
        for (int m = 1; m < 60; ++m) {
            double c = 1.0 / (2 * m + 1) - s2m;
            double dN = t * u * c, dNp = t * (1.0 - (2 * m + 1) * s2m);
            N += dN;
            Np += dNp;
            if (fabs(dN) <= 1e-18 * fabs(N) && fabs(dNp) <= 1e-18 * fabs(Np) && t < 1e-18) break;
            t *= u2 / ((2.0 * m + 1.0) * (2.0 * m + 2.0));
            s2m *= s2;
        }
        double sh = sinh(u), B = N / sh;
        if (dbdu) *dbdu = (Np - B * cosh(u)) / sh;
        return B;
    }
    double R = exp(u * (as - 1.0)) * (1.0 + exp(-2.0 * u * as)) / -expm1(-2.0 * u);
    if (dbdu) *dbdu = -R * (1.0 + u * as * tanh(u * as) - u / tanh(u));
    return 1.0 - u * R;
}

double gf_fit_roll_profile(double v0, double k, double lz, double L, double x, double z)
{
    double u = fabs(k) * L;
    return v0 * exp(k * k * lz * z) * bracket(u, x / L, NULL);
}

/* Shape normalised to 1 in the centre, Bn = B(u, s) / B(u, 0), and dBn/du.
 * B(u, 0) = 1 - u / sinh(u) > 0 for u > 0. */
static double shape(double u, double s, double *dbn)
{
    double db0, db, b0 = bracket(u, 0.0, dbn ? &db0 : NULL), b = bracket(u, s, dbn ? &db : NULL);
    if (dbn) *dbn = (db * b0 - b * db0) / (b0 * b0);
    return b / b0;
}

typedef struct roll_ctx {
    const double *x, *z;
    double L, zref;
} roll_ctx;

/* the polished form: q = (c, k, a), f = c exp(a (z - zref)) Bn(kL, x / L) */
static double roll_model(void *vctx, long i, const double *q, double *d)
{
    const roll_ctx *c = vctx;
    double dz = c->z[i] - c->zref;
    double dbn, bn = shape(q[1] * c->L, c->x[i] / c->L, d ? &dbn : NULL);
    double e = exp(q[2] * dz);
    if (d) {
        d[0] = e * bn;
        d[1] = q[0] * e * c->L * dbn;
        d[2] = q[0] * e * bn * dz;
    }
    return q[0] * e * bn;
}

static gf_status done(gf_fit_roll_result *out, gf_status s)
{
    out->status = s;
    return s;
}

gf_status gf_fit_roll(const gf_fit_roll_desc *in, const gf_fit_options *opt, gf_fit_roll_result *out)
{
    if (!out) return GF_ERR_ARG;
    const double *x = in ? in->x : NULL, *z = in ? in->z : NULL, *v = in ? in->v : NULL, *w = in ? in->w : NULL;
    const long n = in ? in->n : 0;
    const double L = in ? in->L : 0.0;
    memset(out, 0, sizeof *out);
    out->v0 = out->k = out->lz = NAN;
    out->se_v0 = out->se_k = out->se_lz = NAN;
    out->r2 = out->rms = out->ssr = out->scan_kL = out->scan_a = out->z_ref = NAN;
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) out->cov[j][k] = NAN;
    out->lm.status = GF_ERR_ARG;
    if (!x || !z || !v || n < 3 || !(L > 0.0) || !isfinite(L)) return done(out, GF_ERR_ARG);

    long m = 0;
    int nonfinite = 0;
    double zmin = INFINITY, zmax = -INFINITY;
    for (long i = 0; i < n; ++i) {
        double wi = w ? w[i] : 1.0;
        if (!isfinite(wi)) { nonfinite = 1; continue; }
        if (wi < 0.0) return done(out, GF_ERR_ARG);
        if (wi == 0.0) continue;
        if (!isfinite(x[i]) || !isfinite(z[i]) || !isfinite(v[i])) { nonfinite = 1; continue; }
        m++;
        zmin = fmin(zmin, z[i]);
        zmax = fmax(zmax, z[i]);
    }
    if (nonfinite) return done(out, GF_ERR_NANINF);
    if (m < 3) return done(out, GF_ERR_ARG);
    gf_fit_options o = opt ? *opt : gf_fit_options_defaults();
    if (o.max_iter < 1) return done(out, GF_ERR_ARG);   /* before the scan's work */

    /* scan: for every u, Bn_i once, then exp(a_j dz_i) by repeated products */
    const double zref = 0.5 * (zmin + zmax), zspan = zmax - zmin;
    out->z_ref = zref;
    int na = zspan > 0.0 ? SCAN_A : 1;
    double a_lo = zspan > 0.0 ? -SCAN_AZ / zspan : 0.0;
    double da = zspan > 0.0 ? 2.0 * SCAN_AZ / zspan / (SCAN_A - 1) : 0.0;
    double svv = 0.0;
    for (long i = 0; i < n; ++i) {
        double wi = w ? w[i] : 1.0;
        if (wi != 0.0) svv += wi * v[i] * v[i];
    }
    double best = INFINITY, best_u = 1.0, best_a = 0.0, best_c = 0.0;
    for (int q = 0; q < SCAN_K; ++q) {
        double u = SCAN_U_LO * pow(SCAN_U_HI / SCAN_U_LO, (double)q / (SCAN_K - 1));
        double sgv[SCAN_A] = { 0 }, sgg[SCAN_A] = { 0 };
        for (long i = 0; i < n; ++i) {
            double wi = w ? w[i] : 1.0;
            if (wi == 0.0) continue;
            double dz = z[i] - zref;
            double g = shape(u, x[i] / L, NULL) * exp(a_lo * dz), step = exp(da * dz);
            for (int j = 0; j < na; ++j) {
                sgv[j] += wi * g * v[i];
                sgg[j] += wi * g * g;
                g *= step;
            }
        }
        for (int j = 0; j < na; ++j) {
            if (!(sgg[j] > 0.0)) continue;
            double ssr = svv - sgv[j] * sgv[j] / sgg[j];
            if (ssr < best) {
                best = ssr;
                best_u = u;
                best_a = a_lo + j * da;
                best_c = sgv[j] / sgg[j];
            }
        }
    }
    out->scan_kL = best_u;
    out->scan_a = best_a;

    for (int j = 0; j < GF_FIT_MAX_PARAMS; ++j) {
        o.lower[j] = -INFINITY;
        o.upper[j] = INFINITY;
    }
    o.lower[1] = POLISH_U_LO / L;
    o.upper[1] = POLISH_U_HI / L;
    const double q0[3] = { best_c, best_u / L, best_a };
    roll_ctx c = { x, z, L, zref };
    gf_fit_problem pr = { 3, n, roll_model, 1, v, w, &c };
    gf_status s = gf_fit_lm(&pr, &o, q0, &out->lm);
    if (s == GF_ERR_ARG) return done(out, s);   /* options the caller gave */
    const gf_fit_result *r = &out->lm;

    /* back to (v0, k, l_z): v0 = c exp(-a zref) / B(kL, 0), l_z = a / k^2;
     * G = d(v0, k, l_z) / d(c, k, a), cov = G cov_q G^T */
    double cq = r->p[0], k = r->p[1], a = r->p[2];
    double db0, b0 = bracket(k * L, 0.0, &db0);
    double v0 = cq * exp(-a * zref) / b0;
    const double G[3][3] = {
        { exp(-a * zref) / b0, -v0 * L * db0 / b0, -zref * v0 },
        { 0.0, 1.0, 0.0 },
        { 0.0, -2.0 * a / (k * k * k), 1.0 / (k * k) },
    };
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double sum = 0.0;
            int inf = 0;
            for (int p = 0; p < 3; ++p) {
                if (G[i][p] == 0.0) continue;
                if (r->undetermined & (1u << p)) { inf = 1; continue; }
                for (int q = 0; q < 3; ++q) {
                    if (G[j][q] == 0.0) continue;
                    if (r->undetermined & (1u << q)) { inf = 1; continue; }
                    sum += G[i][p] * r->cov[p][q] * G[j][q];
                }
            }
            out->cov[i][j] = inf ? (i == j ? INFINITY : NAN) : sum;
        }
    out->v0 = v0;
    out->k = k;
    out->lz = a / (k * k);
    out->se_v0 = sqrt(out->cov[0][0]);
    out->se_k = sqrt(out->cov[1][1]);
    out->se_lz = sqrt(out->cov[2][2]);
    out->r2 = r->r2;
    out->rms = r->rms;
    out->ssr = r->ssr;
    return done(out, s);
}
