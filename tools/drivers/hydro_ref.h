/*
 * Exact steady states of the hydrodynamic model, in double precision and
 * libm only, and the state's largest speed (header-only, so
 * tests/test_hydro.c and granflow report take the same formulas without
 * linking the tools).
 *
 * Hydrostatic column. With p = p0 / (1 - u), u = rho / rho_c, the balance
 * dp/dz = -rho_s g rho reads (dp/drho / rho) drho = -rho_s g dz, and
 *   int p0 / (rho_c u (1 - u)^2) du = (p0 / rho_c) [ln(u / (1 - u)) + 1 / (1 - u)]
 * (partial fractions 1/u + 1/(1-u) + 1/(1-u)^2), so the steady profile is
 *   F(u(z)) = F(u(0)) - K z,  F(u) = ln(u / (1 - u)) + 1 / (1 - u),  K = rho_s g rho_c / p0,
 * implicit in u; F increases from -inf to +inf on (0, 1), so it inverts by
 * bisection. u(0) follows from the column's integral of u (its mass).
 *
 * Channel. Steady flow driven by a body force g_x between no-slip floor and
 * lid (z = 0, H), periodic along x, density fixed at rho(z) = a + b z / H,
 * eta = eta0 exp(c / (1 - rho / rho_c)):
 *   d/dz (eta dvx/dz) = -rho_s g_x rho,  tau = eta vx' = tau0 - rho_s g_x M(z),
 *   M(z) = int_0^z rho,  vx(z) = int_0^z (tau0 - rho_s g_x M) / eta,
 * tau0 from vx(H) = 0, every integral by Simpson's rule.
 */
#ifndef GF_TOOLS_HYDRO_REF_H
#define GF_TOOLS_HYDRO_REF_H
#include <math.h>
#include "granflow/hydro.h"

/* Largest |velocity| on any face of the stepper's state (how close to rest). */
static inline double hydro_max_face_speed(const gf_hydro *h)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    double m = 0.0;
    for (int k = 0; k < v.nz; ++k)
        for (int i = 0; i <= v.nx; ++i) m = fmax(m, fabs(v.vx_face[k * v.stride + i]));
    for (int k = 0; k <= v.nz; ++k)
        for (int i = 0; i < v.nx; ++i) m = fmax(m, fabs(v.vz_face[k * v.stride + i]));
    return m;
}

static inline double hs_F(double u) { return log(u / (1.0 - u)) + 1.0 / (1.0 - u); }

/* u with hs_F(u) = y */
static inline double hs_F_inv(double y)
{
    double lo = 1e-300, hi = 1.0 - 1e-16;
    for (int it = 0; it < 200; ++it) {
        double mid = 0.5 * (lo + hi);
        if (hs_F(mid) < y) lo = mid; else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* integral of u(z) over [0, H] for u(0) = u0 */
static inline double hs_u_integral(double u0, double K, double H)
{
    const int n = 4000;
    double f0 = hs_F(u0), h = H / n, sum = 0.0;
    for (int j = 0; j <= n; ++j) {
        double w = (j == 0 || j == n) ? 1.0 : (j % 2 ? 4.0 : 2.0);
        sum += w * hs_F_inv(f0 - K * j * h);
    }
    return sum * h / 3.0;
}

/* u(0) of the column of height H whose u integral is U */
static inline double hs_u0(double U, double K, double H)
{
    double lo = 1e-6, hi = 1.0 - 1e-9;
    for (int it = 0; it < 100; ++it) {
        double mid = 0.5 * (lo + hi);
        if (hs_u_integral(mid, K, H) < U) lo = mid; else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* rho(z) of the column: rho_c u(z) */
static inline double hs_rho(double z, double u0, double K, double rho_c) { return rho_c * hs_F_inv(hs_F(u0) - K * z); }

typedef struct channel_ref { double a, b, rho_c, c, eta0, H; } channel_ref;

static inline double channel_rho(const channel_ref *q, double z) { return q->a + q->b * z / q->H; }

static inline double channel_eta(const channel_ref *q, double z)
{
    double u = channel_rho(q, z) / q->rho_c;
    return q->eta0 * exp(q->c / (1.0 - u));
}

/* Simpson over [0, z] of f / eta, f = 1 or (with_mass) M(z') */
static inline double channel_int(const channel_ref *q, double z, int with_mass)
{
    const int n = 2000;
    double h = z / n, sum = 0.0;
    for (int j = 0; j <= n; ++j) {
        double y = j * h, w = (j == 0 || j == n) ? 1.0 : (j % 2 ? 4.0 : 2.0);
        double m = with_mass ? q->a * y + 0.5 * q->b * y * y / q->H : 1.0;
        sum += w * m / channel_eta(q, y);
    }
    return sum * h / 3.0;
}

/* wall stress tau0 for the force density rho_s g_x */
static inline double channel_tau0(const channel_ref *q, double rho_s_gx)
{
    return rho_s_gx * channel_int(q, q->H, 1) / channel_int(q, q->H, 0);
}

static inline double channel_vx(const channel_ref *q, double rho_s_gx, double tau0, double z)
{
    return tau0 * channel_int(q, z, 0) - rho_s_gx * channel_int(q, z, 1);
}
#endif
