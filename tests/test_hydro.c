/*
 * Hydrodynamic stepper against exact results: discrete eigenmodes, the
 * hydrostatic column, the channel flow, exact mass conservation; stiff
 * cases, RKL2 against the plain scheme, bad input.
 */
#include <check.h>
#include "check_main.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "hydro_ref.h"
#include "builders.h"

static void set_uniform(hydro_rig *r, float rho)
{
    size_t n = (size_t)r->c.nx * r->c.nz;
    float *a = malloc(sizeof(float) * n);
    for (size_t j = 0; j < n; ++j) a[j] = rho;
    ck_assert_int_eq(gf_hydro_set_density(r->h, a), GF_OK);
    free(a);
}

/* density from a function of the cell-centre height */
static void set_profile(hydro_rig *r, double (*f)(double z, const void *ctx), const void *ctx)
{
    const int nx = r->c.nx, nz = r->c.nz;
    const double dz = r->c.height / nz;
    float *a = malloc(sizeof(float) * (size_t)nx * nz);
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) a[k * nx + i] = (float)f((k + 0.5) * dz, ctx);
    ck_assert_int_eq(gf_hydro_set_density(r->h, a), GF_OK);
    free(a);
}

/* The divergence-free mode of stream function sin(a pi x/W) sin(b pi z/H)
 * taken at the corners: with free-slip walls an exact eigenvector of the
 * discrete viscous operator, eigenvalue eta (kx^2 + kz^2) / (rho_s rho) with
 * kx^2 = (2 - 2 cos(a pi dx/W)) / dx^2, kz^2 alike. */
static void stream_mode(const gf_hydro_config *c, int a, int b, double amp, float *vx, float *vz)
{
    const int nx = c->nx, nz = c->nz;
    const double dx = c->width / nx, dz = c->height / nz;
#define PSI(i, k) (sin(a * PI * (i) * dx / c->width) * sin(b * PI * (k) * dz / c->height))
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i <= nx; ++i) vx[k * (nx + 1) + i] = (float)(amp * (PSI(i, k + 1) - PSI(i, k)) / dz);
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i < nx; ++i) vz[k * nx + i] = (float)(-amp * (PSI(i + 1, k) - PSI(i, k)) / dx);
#undef PSI
}

/* amplitude of the state along the mode (vx, vz): least squares over the faces */
static double project(const gf_hydro *h, const float *mx, const float *mz)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    double num = 0.0, den = 0.0;
    for (int k = 0; k < v.nz; ++k)
        for (int i = 0; i <= v.nx; ++i) {
            double m = mx[k * (v.nx + 1) + i];
            num += m * v.vx_face[k * v.stride + i];
            den += m * m;
        }
    for (int k = 0; k <= v.nz; ++k)
        for (int i = 0; i < v.nx; ++i) {
            double m = mz[k * v.nx + i];
            num += m * v.vz_face[k * v.stride + i];
            den += m * m;
        }
    return num / den;
}

static gf_hydro_config wave_config(gf_hydro_scheme scheme)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 16; c.nz = 16; c.width = 16.0; c.height = 16.0;
    c.p0 = 0.0; c.c = 0.0;            /* constant eta = eta0, no pressure */
    c.eta0 = 0.5; c.zeta0 = 0.3; c.rho_s = 1.0; c.g = 0.0;
    for (int k = 0; k < 4; ++k) c.wall[k] = GF_HYDRO_FREESLIP;
    c.lid = 1;
    c.viscous_scheme = scheme;
    return c;
}

static double mode_lambda(const gf_hydro_config *c, int a, int b, double rho)
{
    double dx = c->width / c->nx, dz = c->height / c->nz;
    double kx2 = (2.0 - 2.0 * cos(a * PI * dx / c->width)) / (dx * dx);
    double kz2 = (2.0 - 2.0 * cos(b * PI * dz / c->height)) / (dz * dz);
    return c->eta0 * (kx2 + kz2) / (c->rho_s * rho);
}

/* Decaying shear wave, plain scheme: every step multiplies the mode by
 * exactly 1 - dt lambda (forward Euler on an eigenvector). Tolerance 1e-4
 * relative per step (float state: measured about 1e-7). */
START_TEST(test_shear_wave_plain)
{
    gf_hydro_config c = wave_config(GF_HYDRO_PLAIN);
    hydro_rig r = make_hydro(&c);
    set_uniform(&r, 0.5f);
    const int a = 1, b = 5;
    float mx[17 * 16], mz[16 * 17];
    stream_mode(&c, a, b, 1e-3, mx, mz);
    ck_assert_int_eq(gf_hydro_set_velocity(r.h, mx, mz), GF_OK);
    const double lam = mode_lambda(&c, a, b, 0.5);
    double amp = project(r.h, mx, mz), worst = 0.0;
    ck_assert(fabs(amp - 1.0) < 1e-6);
    for (int n = 0; n < 50; ++n) {
        double tick = 0.9 * gf_hydro_dt_limit(r.h, NULL, NULL, NULL);
        ck_assert_int_eq(gf_hydro_advance(r.h, tick, 10), GF_OK);
        ck_assert_int_eq(gf_hydro_get_stats(r.h).substeps_last, 1);
        double next = project(r.h, mx, mz), G = 1.0 - tick * lam;
        double err = fabs(next / amp / G - 1.0);
        worst = fmax(worst, err);
        ck_assert_msg(err < 1e-4, "step %d: ratio %.9g, exact %.9g", n, next / amp, G);
        amp = next;
    }
    ck_assert(amp < 0.5);   /* it did decay */
    drop_hydro(&r);
}
END_TEST

/* A longitudinal wave vx = A sin(a pi x / W), vz = 0 (free-slip walls, no
 * pressure, g = 0): an eigenvector of the discrete viscous operator with
 * eigenvalue (zeta + (2 - k) eta) kx^2 / (rho_s rho), k = 2/3 for the
 * paper's stress and 1 for the 2D deviator (gf_hydro_stress): every plain
 * step multiplies it by 1 - dt lambda. The amplitude is small, so the
 * density it moves changes lambda by about 1e-6 a step. 1e-4 relative. */
START_TEST(test_longitudinal_wave_stress)
{
    for (int form = 0; form < 2; ++form) {
        gf_hydro_config c = wave_config(GF_HYDRO_PLAIN);
        c.stress = form ? GF_HYDRO_STRESS_2D : GF_HYDRO_STRESS_PAPER;
        hydro_rig r = make_hydro(&c);
        set_uniform(&r, 0.5f);
        const int a = 3;
        const double dx = c.width / c.nx;
        float mx[17 * 16], mz[16 * 17];
        for (int k = 0; k < c.nz; ++k)
            for (int i = 0; i <= c.nx; ++i) mx[k * (c.nx + 1) + i] = (float)(1e-4 * sin(a * PI * i * dx / c.width));
        memset(mz, 0, sizeof mz);
        ck_assert_int_eq(gf_hydro_set_velocity(r.h, mx, mz), GF_OK);
        const double kx2 = (2.0 - 2.0 * cos(a * PI * dx / c.width)) / (dx * dx);
        const double kk = form ? 1.0 : 2.0 / 3.0;
        const double lam = (c.zeta0 + (2.0 - kk) * c.eta0) * kx2 / (c.rho_s * 0.5);
        double amp = project(r.h, mx, mz);
        for (int n = 0; n < 20; ++n) {
            double tick = 0.9 * gf_hydro_dt_limit(r.h, NULL, NULL, NULL);
            ck_assert_int_eq(gf_hydro_advance(r.h, tick, 10), GF_OK);
            double next = project(r.h, mx, mz), G = 1.0 - tick * lam;
            ck_assert_msg(fabs(next / amp / G - 1.0) < 1e-4, "%s stress, step %d: ratio %.9g, exact %.9g",
                          form ? "2D" : "paper", n, next / amp, G);
            amp = next;
        }
        drop_hydro(&r);
    }
}
END_TEST

/* The defaults run the simple case: the library's default grid and
 * budget, cells of 0.2, p0 = rho_c = g = 1, eta0 = zeta0 = c = 0.1, RKL2,
 * a uniform fill at 0.5 under a lid: one call of 200 time units settles it
 * (measured: 8614 sub-steps under the default budget of 1e6, 0.15 %) to within 1 %
 * of the exact hydrostatic profile in every cell the bed fills. */
START_TEST(test_default_budget_settles)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.p0 = 1.0; c.rho_c = 1.0; c.c = 0.1; c.eta0 = 0.1; c.zeta0 = 0.1; c.g = 1.0; c.rho_s = 1.0;
    c.viscous_scheme = GF_HYDRO_RKL2;
    c.width = c.nx * 0.2; c.height = c.nz * 0.2;
    c.lid = 1;
    hydro_rig r = make_hydro(&c);
    set_uniform(&r, 0.5f);
    ck_assert_int_eq(gf_hydro_advance(r.h, 200.0, 1000000), GF_OK);
    ck_assert_msg(hydro_max_face_speed(r.h) < 1e-4, "not at rest: |v| = %g", hydro_max_face_speed(r.h));
    gf_hydro_view w = gf_hydro_get_view(r.h);
    double U = 0.0;
    for (int k = 0; k < c.nz; ++k) U += w.rho[k * w.stride] / c.rho_c * w.dz;
    const double K = c.rho_s * c.g * c.rho_c / c.p0, u0 = hs_u0(U, K, c.height);
    double worst = 0.0;
    for (int k = 0; k < c.nz; ++k) {
        const double exact = hs_rho((k + 0.5) * w.dz, u0, K, c.rho_c);
        for (int i = 0; i < c.nx; ++i) worst = fmax(worst, fabs(w.rho[k * w.stride + i] / exact - 1.0));
    }
    ck_assert_msg(worst < 0.01, "profile off by %g", worst);
    fprintf(stderr, "default budget: %ld sub-steps for 200 time units, profile within %.3g\n",
            gf_hydro_get_stats(r.h).substeps_last, worst);
    drop_hydro(&r);
}
END_TEST

/* R_s(z) = a_s + b_s P_s(1 + w1 z), the RKL2 stability polynomial */
static double rkl2_poly(int s, double z)
{
    double bs = (double)(s * s + s - 2) / (2.0 * s * (s + 1)), w1 = 4.0 / (s * s + s - 2);
    double x = 1.0 + w1 * z, p0 = 1.0, p1 = x;
    for (int j = 2; j <= s; ++j) {
        double p = ((2.0 * j - 1.0) * x * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p;
    }
    return 1.0 - bs + bs * p1;
}

/* The same wave with RKL2 super-steps 30 times the plain viscous limit: one
 * sub-step a tick, the mode multiplied by R_s(-dt lambda). 1e-4 relative. */
START_TEST(test_shear_wave_rkl2)
{
    gf_hydro_config c = wave_config(GF_HYDRO_RKL2);
    hydro_rig r = make_hydro(&c);
    set_uniform(&r, 0.5f);
    const int modes[2][2] = { { 1, 3 }, { 2, 7 } };
    float mx[17 * 16], mz[16 * 17];
    for (int m = 0; m < 2; ++m) {
        const int a = modes[m][0], b = modes[m][1];
        stream_mode(&c, a, b, 1e-3, mx, mz);
        ck_assert_int_eq(gf_hydro_set_velocity(r.h, mx, mz), GF_OK);
        const double lam = mode_lambda(&c, a, b, 0.5);
        double amp = project(r.h, mx, mz);
        for (int n = 0; n < 6; ++n) {
            double visc;
            gf_hydro_dt_limit(r.h, NULL, NULL, &visc);
            double tick = 30.0 * visc;
            ck_assert_int_eq(gf_hydro_advance(r.h, tick, 10), GF_OK);
            gf_hydro_stats st = gf_hydro_get_stats(r.h);
            ck_assert_int_eq(st.substeps_last, 1);
            ck_assert_int_ge(st.rkl_stages, 8);
            ck_assert_int_eq(st.rhs_evals_last, st.rkl_stages);
            double next = project(r.h, mx, mz), R = rkl2_poly(st.rkl_stages, -tick * lam);
            ck_assert_msg(fabs(next / amp / R - 1.0) < 1e-4, "mode (%d,%d) step %d, s = %d: ratio %.9g, R %.9g", a,
                          b, n, st.rkl_stages, next / amp, R);
            amp = next;
        }
    }
    drop_hydro(&r);
}
END_TEST

/* ------------------------------------------------------ hydrostatic column */

/* The exact profile: tools/drivers/hydro_ref.h. */

/* Closed column of 64 cells (two wide, free-slip sides) from a uniform
 * start, damped by viscosity to rest: the profile matches the implicit
 * solution with the same mass within 1 % in every cell (measured: 0.01 %). */
START_TEST(test_hydrostatic_column)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = 64; c.width = 20.0; c.height = 6.0;
    c.p0 = 1.0; c.rho_c = 1.0; c.c = 0.1; c.eta0 = 0.3; c.zeta0 = 0.3; c.rho_s = 1.0; c.g = 1.0;
    c.wall[GF_HYDRO_LEFT] = c.wall[GF_HYDRO_RIGHT] = GF_HYDRO_FREESLIP;
    c.lid = 1;
    hydro_rig r = make_hydro(&c);
    set_uniform(&r, 0.5f);
    const double M = gf_hydro_get_stats(r.h).mass;
    double v = 1.0;
    for (int n = 0; n < 200 && (n < 10 || v > 1e-7); ++n) {
        ck_assert_int_eq(gf_hydro_advance(r.h, 1.0, 1000000), GF_OK);
        v = hydro_max_face_speed(r.h);
    }
    ck_assert_msg(v < 1e-6, "not at rest: |v| = %g", v);
    gf_hydro_stats st = gf_hydro_get_stats(r.h);
    ck_assert(fabs(st.mass - M) < 1e-5 * M);
    /* the column's u integral, from the cells */
    gf_hydro_view w = gf_hydro_get_view(r.h);
    double U = 0.0;
    for (int k = 0; k < c.nz; ++k) U += w.rho[k * w.stride] / c.rho_c * w.dz;
    const double K = c.rho_s * c.g * c.rho_c / c.p0;
    const double u0 = hs_u0(U, K, c.height);
    double worst = 0.0;
    for (int k = 0; k < c.nz; ++k) {
        double z = (k + 0.5) * w.dz, exact = hs_rho(z, u0, K, c.rho_c);
        for (int i = 0; i < c.nx; ++i) {
            double e = fabs(w.rho[k * w.stride + i] / exact - 1.0);
            worst = fmax(worst, e);
        }
    }
    ck_assert_msg(worst < 0.01, "hydrostatic profile off by %g (u(0) = %g)", worst, u0);
    fprintf(stderr, "hydrostatic: worst relative error %.3g, u(0) %.4f, u(H) %.4f, t %.0f\n", worst, u0,
            hs_F_inv(hs_F(u0) - K * c.height), st.t);
    drop_hydro(&r);
}
END_TEST

/* ------------------------------------------------------------ channel flow */

typedef channel_ref channel;

static double ch_rho(double z, const void *p) { return channel_rho(p, z); }

/* Steady flow driven by the body force g_x between no-slip floor and lid,
 * periodic in x, density rising linearly across the channel (fixed: nothing
 * varies along x and there is no pressure, so the fluxes cancel exactly) and
 * eta = eta0 exp(c / (1 - rho/rho_c)) varying 14-fold. Exact:
 *   d/dz (eta dvx/dz) = -rho_s g_x rho,  tau = eta vx' = tau0 - rho_s g_x M(z),
 *   vx(z) = int_0^z (tau0 - rho_s g_x M) / eta,  tau0 from vx(H) = 0,
 * by quadrature. Both schemes within 1 % of the peak speed (measured: 0.09 %,
 * the O(dz^2) error of the grid; plain 320000 sub-steps, RKL2 20 of ~250 stages). */
START_TEST(test_channel_flow)
{
    const channel q = { 0.3, 0.55, 1.0, 0.5, 1.0, 1.0 };
    for (int scheme = 0; scheme < 2; ++scheme) {
        gf_hydro_config c = gf_hydro_config_defaults();
        c.nx = 2; c.nz = 48; c.width = 2.0; c.height = q.H;
        c.periodic_x = 1; c.lid = 1;
        c.p0 = 0.0; c.g = 0.0; c.g_x = 1.0; c.rho_s = 1.0;
        c.rho_c = q.rho_c; c.c = q.c; c.eta0 = q.eta0; c.zeta0 = 0.2;
        c.viscous_scheme = scheme ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
        hydro_rig r = make_hydro(&c);
        set_profile(&r, ch_rho, &q);
        ck_assert_int_eq(gf_hydro_advance(r.h, 1.0, 2000000), GF_OK);
        double tau0 = channel_tau0(&q, c.rho_s * c.g_x);
        gf_hydro_view w = gf_hydro_get_view(r.h);
        double vmax = 0.0, worst = 0.0;
        double exact[48];
        for (int k = 0; k < c.nz; ++k) {
            double z = (k + 0.5) * w.dz;
            exact[k] = channel_vx(&q, c.rho_s * c.g_x, tau0, z);
            vmax = fmax(vmax, fabs(exact[k]));
        }
        for (int k = 0; k < c.nz; ++k)
            for (int i = 0; i <= c.nx; ++i) worst = fmax(worst, fabs(w.vx_face[k * w.stride + i] - exact[k]));
        ck_assert_msg(worst < 0.01 * vmax, "scheme %d: channel flow off by %g of %g", scheme, worst, vmax);
        ck_assert(hydro_max_face_speed(r.h) < 1.5 * vmax);
        for (int k = 0; k <= c.nz; ++k) ck_assert(w.vz_face[k * w.stride] == 0.0f);
        gf_hydro_stats st = gf_hydro_get_stats(r.h);
        fprintf(stderr, "channel (%s): error %.3g of peak %.4g, %ld sub-steps, %ld viscous evaluations\n",
                scheme ? "rkl2" : "plain", worst / vmax, vmax, st.steps, st.rhs_evals);
        drop_hydro(&r);
    }
}
END_TEST

/* Navier walls, constant eta, uniform density: u(0) = L u'(0) at the floor
 * (and the mirror at the lid) with eta u'' = -G, G = rho_s rho g_x, gives
 *   u(z) = G / (2 eta) (z (H - z) + L H).
 * The ghost form (2L - h)/(2L + h) imposes the condition on the mean of the
 * two values beside the wall, so the grid is off by O(h^2): within 0.5 % of
 * the peak on 32 cells (measured: 0.07 %). */
START_TEST(test_navier_slip)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    const double H = 1.0, L = 0.1, eta = 2.0, rho = 0.5;
    c.nx = 2; c.nz = 32; c.width = 2.0; c.height = H;
    c.periodic_x = 1; c.lid = 1;
    c.p0 = 0.0; c.g = 0.0; c.g_x = 1.0; c.rho_s = 1.0; c.c = 0.0; c.eta0 = eta; c.zeta0 = 0.0;
    c.wall[GF_HYDRO_FLOOR] = c.wall[GF_HYDRO_LID] = GF_HYDRO_NAVIER;
    c.slip[GF_HYDRO_FLOOR] = c.slip[GF_HYDRO_LID] = L;
    hydro_rig r = make_hydro(&c);
    set_uniform(&r, (float)rho);
    ck_assert_int_eq(gf_hydro_advance(r.h, 1.0, 1000000), GF_OK);
    const double G = c.rho_s * rho * c.g_x, peak = G / (2.0 * eta) * (0.25 * H * H + L * H);
    gf_hydro_view w = gf_hydro_get_view(r.h);
    double worst = 0.0;
    for (int k = 0; k < c.nz; ++k) {
        double z = (k + 0.5) * w.dz, exact = G / (2.0 * eta) * (z * (H - z) + L * H);
        worst = fmax(worst, fabs(w.vx_face[k * w.stride] - exact));
    }
    fprintf(stderr, "navier: error %.3g of peak %.4g\n", worst / peak, peak);
    ck_assert_msg(worst < 0.005 * peak, "Navier channel off by %g of %g", worst, peak);
    drop_hydro(&r);
}
END_TEST

/* Start-up of the same channel, viscous-dominated: RKL2 reaches the plain
 * scheme's profile at t = 0.01 within 0.5 % of the peak speed (measured:
 * 0.04 %) with fewer than a fifth of its viscous evaluations (measured:
 * 3200 against 360, 8.9x). */
START_TEST(test_rkl2_against_plain)
{
    const channel q = { 0.3, 0.55, 1.0, 0.5, 1.0, 1.0 };
    float prof[2][48];
    long evals[2];
    for (int scheme = 0; scheme < 2; ++scheme) {
        gf_hydro_config c = gf_hydro_config_defaults();
        c.nx = 2; c.nz = 48; c.width = 2.0; c.height = q.H;
        c.periodic_x = 1; c.lid = 1;
        c.p0 = 0.0; c.g = 0.0; c.g_x = 1.0; c.rho_s = 1.0;
        c.rho_c = q.rho_c; c.c = q.c; c.eta0 = q.eta0; c.zeta0 = 0.2;
        c.viscous_scheme = scheme ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
        hydro_rig r = make_hydro(&c);
        set_profile(&r, ch_rho, &q);
        for (int n = 0; n < 10; ++n) ck_assert_int_eq(gf_hydro_advance(r.h, 0.001, 100000), GF_OK);
        gf_hydro_view w = gf_hydro_get_view(r.h);
        for (int k = 0; k < c.nz; ++k) prof[scheme][k] = w.vx_face[k * w.stride];
        evals[scheme] = gf_hydro_get_stats(r.h).rhs_evals;
        drop_hydro(&r);
    }
    double vmax = 0.0, diff = 0.0;
    for (int k = 0; k < 48; ++k) {
        vmax = fmax(vmax, fabs(prof[0][k]));
        diff = fmax(diff, fabs(prof[0][k] - prof[1][k]));
    }
    fprintf(stderr, "rkl2 vs plain: difference %.3g of peak %.4g; viscous evaluations %ld plain, %ld rkl2 (%.1fx)\n",
            diff / vmax, vmax, evals[0], evals[1], (double)evals[0] / evals[1]);
    ck_assert_msg(diff < 0.005 * vmax, "RKL2 differs by %g of %g", diff, vmax);
    ck_assert_msg(evals[1] * 5 < evals[0], "RKL2 %ld evaluations, plain %ld", evals[1], evals[0]);
}
END_TEST

/* ------------------------------------------------------- mass conservation */

static double bed(double z, const void *p)
{
    (void)p;
    return z < 16.0 ? 0.6 : 0.02;
}

/* 1e5 sub-steps of a horizontally shaken, stratified box with advection and
 * noise, closed walls: the mass drifts by less than 1e-5 relative (measured
 * 4e-11 with the compensated update; 2e-8 without it), and the drift is the
 * accumulated rounding of the cell updates to 1e-12 (measured 4e-16: the
 * flux differences cancel exactly). */
START_TEST(test_mass_conservation)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 32; c.nz = 32; c.width = 32.0; c.height = 32.0; c.lid = 1;
    c.drive = GF_SCENE_DRIVE_HORIZONTAL; c.gamma = 1.0; c.period = 7.0;
    c.advection = 1; c.noise = 0.02; c.seed = 99;
    hydro_rig r = make_hydro(&c);
    set_profile(&r, bed, NULL);
    const double M = gf_hydro_get_stats(r.h).mass;
    double vpeak = 0.0;
    while (gf_hydro_get_stats(r.h).steps < 100000) {
        ck_assert_int_eq(gf_hydro_advance(r.h, 0.1, 100000), GF_OK);
        vpeak = fmax(vpeak, hydro_max_face_speed(r.h));
    }
    gf_hydro_stats st = gf_hydro_get_stats(r.h);
    double drift = st.mass - M;
    fprintf(stderr, "mass: %ld steps to t = %.1f, peak speed %.3g, drift %.3g relative, drift - rounding %.3g\n",
            st.steps, st.t, vpeak, drift / M, (drift - st.mass_rounding) / M);
    ck_assert_msg(fabs(drift) < 1e-5 * M, "mass drift %g of %g", drift, M);
    ck_assert_msg(fabs(drift - st.mass_rounding) < 1e-12 * M, "drift %g, rounding %g", drift, st.mass_rounding);
    ck_assert_msg(vpeak > 0.1, "not lively: peak speed %g", vpeak);
    drop_hydro(&r);
}
END_TEST

/* ------------------------------------------------------------- stiff cases */

/* A bed near its hydrostatic balance (the profile of the column test)
 * with u = 0.999 on the floor: p0 is set so the weight above is carried
 * there, the bed is about 11 high and the space above it empty. */
static const double STIFF_P0 = 0.012, STIFF_U0 = 0.999;

static double stiff_rho(double z, const void *p)
{
    (void)p;
    const double rc = 0.85, K = (4.0 / PI) * 1.0 * rc / STIFF_P0;
    return rc * hs_F_inv(hs_F(STIFF_U0) - K * z);
}

static gf_hydro_config stiff_config(gf_hydro_scheme scheme, double cfl)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 16; c.nz = 16; c.width = 16.0; c.height = 16.0; c.lid = 1;
    c.p0 = STIFF_P0; c.rho_c = 0.85;
    /* eta from 1e-6 (u = 0) to 1e4 (u = 0.999): ten decades */
    c.eta0 = 1e-6; c.zeta0 = 1e-6; c.c = log(1e10) / (1.0 / (1.0 - STIFF_U0) - 1.0);
    c.eta_max = 1e5; c.rho_max_frac = 0.9995;
    c.drive = GF_SCENE_DRIVE_HORIZONTAL; c.gamma = 0.5; c.period = 1.0;
    c.viscous_scheme = scheme; c.cfl = cfl;
    return c;
}

typedef struct snap { float rho[256], vx[17 * 16], vz[16 * 17]; double t; long steps; } snap;

static void take(const gf_hydro *h, snap *s)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    memset(s, 0, sizeof *s);
    for (int k = 0; k < 16; ++k)
        for (int i = 0; i < 16; ++i) s->rho[k * 16 + i] = v.rho[k * v.stride + i];
    for (int k = 0; k < 16; ++k)
        for (int i = 0; i <= 16; ++i) s->vx[k * 17 + i] = v.vx_face[k * v.stride + i];
    for (int k = 0; k <= 16; ++k)
        for (int i = 0; i < 16; ++i) s->vz[k * 16 + i] = v.vz_face[k * v.stride + i];
    s->t = v.t;
    s->steps = gf_hydro_get_stats(h).steps;
}

static int same(const snap *a, const snap *b) { return !memcmp(a, b, sizeof *a); }

/* The bed above (rho to 0.999 rho_c, eta across ten decades, an empty
 * space over it) shaken sideways, a tick of 0.2: thousands of plain viscous
 * limits. Both schemes: GF_OK within the budget, every value finite, rho
 * within [0, rho_c]; GF_ERR_BUDGET below it with the state unchanged.
 * Against a plain run at cfl 0.1 (8x smaller steps) at t = 0.2, the largest
 * difference of any face velocity over the peak speed (0.10) and of any cell
 * density over rho_c, measured: plain (cfl 0.8) 9e-5 and 5e-7, RKL2 (cfl 0.8,
 * steps 200x longer, s = 33) 2.3e-2 and 1e-4, largest near the free
 * surface; asserted: 1e-3, 1e-5 and 5e-2, 1e-3. */
START_TEST(test_stiff)
{
    const double tick = 0.2;
    snap ref, s0, s1;
    {
        gf_hydro_config c = stiff_config(GF_HYDRO_PLAIN, 0.1);
        hydro_rig r = make_hydro(&c);
        set_profile(&r, stiff_rho, NULL);
        ck_assert_int_eq(gf_hydro_advance(r.h, tick, 10000000), GF_OK);
        take(r.h, &ref);
        drop_hydro(&r);
    }
    double vref = 0.0;
    for (int j = 0; j < 17 * 16; ++j) vref = fmax(vref, fmax(fabs(ref.vx[j]), fabs(ref.vz[j])));
    ck_assert(vref > 0.01);
    for (int scheme = 0; scheme < 2; ++scheme) {
        gf_hydro_config c = stiff_config(scheme ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN, 0.8);
        hydro_rig r = make_hydro(&c);
        set_profile(&r, stiff_rho, NULL);
        double adv, ac, visc, dt = gf_hydro_dt_limit(r.h, &adv, &ac, &visc);
        ck_assert_msg(tick > 1000.0 * visc, "tick not stiff: viscous limit %g", visc);
        ck_assert(visc < 1e-2 * ac);    /* viscosity is the stiff part */
        /* too small a budget: refused at once, state unchanged */
        take(r.h, &s0);
        long need = (long)ceil(tick / dt);
        ck_assert_int_eq(gf_hydro_advance(r.h, tick, need / 2), GF_ERR_BUDGET);
        take(r.h, &s1);
        ck_assert(same(&s0, &s1));
        /* the budget the start admits: the limit shrinks as the bed moves, so
         * the call overruns inside its loop, and restores the start */
        gf_status st = gf_hydro_advance(r.h, tick, need);
        take(r.h, &s1);
        if (st == GF_ERR_BUDGET) ck_assert(same(&s0, &s1));
        else ck_assert_int_eq(st, GF_OK);
        if (st == GF_OK) {   /* start again */
            drop_hydro(&r);
            r = make_hydro(&c);
            set_profile(&r, stiff_rho, NULL);
        }
        ck_assert_int_eq(gf_hydro_advance(r.h, tick, 10 * need), GF_OK);
        gf_hydro_stats sts = gf_hydro_get_stats(r.h);
        take(r.h, &s1);
        double dv = 0.0, dr = 0.0;
        for (int j = 0; j < 17 * 16; ++j) {
            ck_assert(isfinite(s1.vx[j]) && isfinite(s1.vz[j]));
            dv = fmax(dv, fmax(fabs(s1.vx[j] - ref.vx[j]), fabs(s1.vz[j] - ref.vz[j])));
        }
        for (int j = 0; j < 256; ++j) {
            ck_assert(s1.rho[j] >= 0.0f && s1.rho[j] <= 0.85f);
            dr = fmax(dr, fabs(s1.rho[j] - ref.rho[j]) / 0.85);
        }
        fprintf(stderr,
                "stiff (%s): dt %.3g (adv %.3g, acoustic %.3g, viscous %.3g), %ld sub-steps, %ld evaluations, "
                "s = %d, overrun in the loop: %s; vs reference: v %.3g of peak %.3g, rho %.3g of rho_c\n",
                scheme ? "rkl2" : "plain", dt, adv, ac, visc, sts.steps, sts.rhs_evals, sts.rkl_stages,
                st == GF_ERR_BUDGET ? "yes" : "no", dv / vref, vref, dr);
        ck_assert_msg(dv < (scheme ? 5e-2 : 1e-3) * vref, "velocity off the reference by %g of %g", dv, vref);
        ck_assert_msg(dr < (scheme ? 1e-3 : 1e-5), "density off the reference by %g of rho_c", dr);
        drop_hydro(&r);
    }
}
END_TEST

/* rho -> rho_c: the stiff bed with its lowest two rows at rho = rho_c itself
 * (u = 1: p and eta only finite through the clip at rho_max_frac = 0.9995;
 * eta capped at eta_max = 1e5, eleven decades above the empty space's 1e-6),
 * shaken sideways and advanced by fixed control ticks with a fixed budget of
 * sub-steps per tick. Each tick either completes (GF_OK) or says
 * GF_ERR_BUDGET with the state of its start, bit for bit; the caller then
 * repeats it with twice the budget, until it completes. After every completed tick: every value
 * finite, rho in [0, rho_c] (the clip keeps the pressure finite, nothing is
 * pushed past rho_c), and the mass conserved to 1e-6 relative (the drift is
 * the float rounding the compensated update reports, to 1e-12).
 * RKL2: five ticks of 0.2, budget 60 super-steps. The plain viscous limit
 * is 1.2e-6 here (the step 0.8 of it: 270 000 sub-steps a tick of 0.2): that
 * tick is refused at once with a budget of 1e4 and no work done, and two
 * ticks of 0.005 are taken instead (budget: the start's sub-step plus a
 * quarter, 6738; measured 5390 sub-steps a tick). Measured with RKL2: 16
 * refusals in the 5 ticks, at most 86 super-steps a tick; mass drift 3e-13
 * (plain 4e-15); the floor rows stay at rho_c, 32 cells clipped.
 * Noticed: from rest the RKL2 stepper starts at the plain sub-step and
 * doubles it each super-step, but its up-front budget check divides the
 * tick by that first sub-step, so the first tick is refused (13 times here)
 * until the budget reaches 270 000, though it then takes only about 90
 * super-steps. Conservative, so it stays as it is. */
static void ticks_at_rho_c(gf_hydro_scheme scheme, double tick, int nticks, long budget)
{
    gf_hydro_config c = stiff_config(scheme, 0.8);
    hydro_rig r = make_hydro(&c);
    set_profile(&r, stiff_rho, NULL);
    float rho[256];
    gf_hydro_copy_density(r.h, rho);
    for (int j = 0; j < 32; ++j) rho[j] = 0.85f;
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_OK);
    double visc;
    (void)gf_hydro_dt_limit(r.h, NULL, NULL, &visc);
    ck_assert_msg(tick > 1000.0 * visc, "tick not stiff: viscous limit %g", visc);
    if (budget <= 0) budget = (long)ceil(1.25 * tick / gf_hydro_dt_limit(r.h, NULL, NULL, NULL));
    const double M = gf_hydro_get_stats(r.h).mass;
    int refused = 0;
    long most = 0, clamped = 0;
    double rmax = 0.0, drift = 0.0;
    for (int t = 0; t < nticks; ++t) {
        snap s0, s1;
        take(r.h, &s0);
        gf_status st = gf_hydro_advance(r.h, tick, budget);
        for (long b = 2 * budget; st == GF_ERR_BUDGET && b <= 16384 * budget; b *= 2) {
            take(r.h, &s1);
            ck_assert(same(&s0, &s1));
            ++refused;
            st = gf_hydro_advance(r.h, tick, b);
        }
        ck_assert_msg(st == GF_OK, "tick %d: %s", t, gf_status_str(st));
        take(r.h, &s1);
        ck_assert(fabs(s1.t - (t + 1) * tick) < 1e-9);
        for (int j = 0; j < 17 * 16; ++j) ck_assert(isfinite(s1.vx[j]) && isfinite(s1.vz[j]));
        for (int j = 0; j < 256; ++j) {
            ck_assert_msg(s1.rho[j] >= 0.0f && s1.rho[j] <= 0.85f, "rho %g in cell %d", s1.rho[j], j);
            rmax = fmax(rmax, s1.rho[j] / 0.85);
        }
        gf_hydro_stats hs = gf_hydro_get_stats(r.h);
        drift = hs.mass - M;
        ck_assert_msg(fabs(drift) < 1e-6 * M, "mass drift %g of %g", drift, M);
        ck_assert_msg(fabs(drift - hs.mass_rounding) < 1e-12 * M, "drift %g, rounding %g", drift, hs.mass_rounding);
        if (hs.substeps_last > most) most = hs.substeps_last;
        if (hs.clamped_rho > clamped) clamped = hs.clamped_rho;
    }
    fprintf(stderr, "at rho_c (%s): viscous limit %.3g, tick %g, budget %ld, %d refusals in %d ticks, "
            "most sub-steps a tick %ld, largest rho %.6f rho_c, clipped cells up to %ld, mass drift %.3g relative\n",
            scheme == GF_HYDRO_RKL2 ? "rkl2" : "plain", visc, tick, budget, refused, nticks, most, rmax, clamped,
            drift / M);
    drop_hydro(&r);
}

START_TEST(test_stiff_at_rho_c)
{
    ticks_at_rho_c(GF_HYDRO_RKL2, 0.2, 5, 60);
    /* the plain scheme: a tick of 0.2 is far over a budget of 1e4, refused at once */
    gf_hydro_config c = stiff_config(GF_HYDRO_PLAIN, 0.8);
    hydro_rig r = make_hydro(&c);
    set_profile(&r, stiff_rho, NULL);
    float rho[256];
    gf_hydro_copy_density(r.h, rho);
    for (int j = 0; j < 32; ++j) rho[j] = 0.85f;
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_OK);
    snap s0, s1;
    take(r.h, &s0);
    ck_assert_int_eq(gf_hydro_advance(r.h, 0.2, 10000), GF_ERR_BUDGET);
    take(r.h, &s1);
    ck_assert(same(&s0, &s1));
    ck_assert_int_eq(gf_hydro_get_stats(r.h).rhs_evals, 0); /* refused before any work */
    drop_hydro(&r);
    ticks_at_rho_c(GF_HYDRO_PLAIN, 0.005, 2, 0);
}
END_TEST

/* Regularisation is never silent: cells past rho_max_frac rho_c and cells
 * whose eta or zeta hit eta_max are counted. */
START_TEST(test_clamps_counted)
{
    gf_hydro_config c = stiff_config(GF_HYDRO_PLAIN, 0.8);
    c.rho_max_frac = 0.999; c.eta_max = 100.0;
    hydro_rig r = make_hydro(&c);
    float rho[256];
    for (int j = 0; j < 256; ++j) rho[j] = 0.3f;
    rho[3] = 0.85f * 0.9999f;   /* past rho_max_frac: p, eta, zeta use 0.999 */
    rho[4] = 0.85f * 0.9989f;   /* eta = 1e-6 e^(c / 0.0011) = 1e-6 e^21 > 100, u not clamped */
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(r.h, 1e-4, 100000), GF_OK);
    gf_hydro_stats st = gf_hydro_get_stats(r.h);
    ck_assert_int_eq(st.clamped_rho, 1);
    ck_assert_int_eq(st.clamped_eta, 2);
    gf_hydro_view v = gf_hydro_get_view(r.h);
    ck_assert(fabs(v.p[3] - c.p0 / (1.0 - 0.999)) < 1e-3 * v.p[3]);
    ck_assert(v.eta[3] == 100.0f && v.eta[4] == 100.0f);
    drop_hydro(&r);
}
END_TEST

/* -------------------------------------------------------- non-finite input */

START_TEST(test_naninf)
{
    gf_hydro_config c = stiff_config(GF_HYDRO_PLAIN, 0.8);
    hydro_rig r = make_hydro(&c);
    set_profile(&r, stiff_rho, NULL);
    ck_assert_int_eq(gf_hydro_advance(r.h, 0.01, 100000), GF_OK);
    snap s0, s1;
    take(r.h, &s0);
    float rho[256];
    gf_hydro_copy_density(r.h, rho);
    rho[77] = NAN;
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_ERR_NANINF);
    rho[77] = INFINITY;
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_ERR_NANINF);
    rho[77] = -0.1f;
    ck_assert_int_eq(gf_hydro_set_density(r.h, rho), GF_ERR_ARG);
    float vx[17 * 16] = { 0 };
    vx[40] = NAN;
    ck_assert_int_eq(gf_hydro_set_velocity(r.h, vx, NULL), GF_ERR_NANINF);
    take(r.h, &s1);
    ck_assert(same(&s0, &s1));
    drop_hydro(&r);
    /* a noise stress beyond float range overflows inside the call: the call
     * fails and the state is the one at its start */
    c.noise = 1e30;
    r = make_hydro(&c);
    set_profile(&r, stiff_rho, NULL);
    take(r.h, &s0);
    ck_assert_int_eq(gf_hydro_advance(r.h, 0.5, 100000), GF_ERR_NANINF);
    ck_assert_int_gt(gf_hydro_get_stats(r.h).substeps_last, 0);
    take(r.h, &s1);
    ck_assert(same(&s0, &s1));
    drop_hydro(&r);
}
END_TEST

/* The noise depends on (seed, step, place) only: the same seed gives the
 * same bits whatever else happens, another seed other bits. */
START_TEST(test_noise_reproducible)
{
    gf_hydro_config c = wave_config(GF_HYDRO_PLAIN);
    c.p0 = 1.0; c.noise = 0.05; c.seed = 7;
    snap a, b;
    hydro_rig r1 = make_hydro(&c), r2 = make_hydro(&c);
    set_uniform(&r1, 0.5f);
    set_uniform(&r2, 0.5f);
    ck_assert_int_eq(gf_hydro_advance(r1.h, 1.0, 100000), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(r2.h, 1.0, 100000), GF_OK);
    take(r1.h, &a);
    take(r2.h, &b);
    ck_assert(same(&a, &b));
    ck_assert(hydro_max_face_speed(r1.h) > 0.0);
    drop_hydro(&r2);
    c.seed = 8;
    r2 = make_hydro(&c);
    set_uniform(&r2, 0.5f);
    ck_assert_int_eq(gf_hydro_advance(r2.h, 1.0, 100000), GF_OK);
    take(r2.h, &b);
    ck_assert(!same(&a, &b));
    drop_hydro(&r1);
    drop_hydro(&r2);
}
END_TEST

/* gf_hydro_advance_within, the bounded control tick: the stiff bed above
 * (RKL2 super-steps of about 30 stages, and the plain scheme) advanced over
 * 0.05 in calls of a few passes each (budgets cycling 4, 5, ..., 10) ends
 * with the same bits as one gf_hydro_advance over the same interval; no call
 * makes more passes than its budget; between calls the view is the state
 * of a completed sub-step (t only on sub-step ends, step count consistent);
 * the call that needs the next piece says so (GF_ERR_BUDGET, 0 passes with a
 * budget below gf_hydro_next_passes). A call with another end drops the
 * super-step in progress and still gives the state of advance over the new
 * interval. */
START_TEST(test_advance_within_same_bits)
{
    const double tick = 0.05;
    for (int scheme = 0; scheme < 2; ++scheme) {
        gf_hydro_config c = stiff_config(scheme ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN, 0.8);
        snap ref, got;
        hydro_rig a = make_hydro(&c), b = make_hydro(&c);
        set_profile(&a, stiff_rho, NULL);
        set_profile(&b, stiff_rho, NULL);
        ck_assert_int_eq(gf_hydro_advance(a.h, tick, 10000000), GF_OK);
        take(a.h, &ref);
        const long steps = gf_hydro_get_stats(a.h).steps;
        if (scheme) ck_assert_int_ge(gf_hydro_get_stats(a.h).rkl_stages, 10);
        long calls = 0, total = 0, most = 0;
        gf_status st;
        do {
            const long budget = GF_HYDRO_PASSES_RKL_BEGIN + calls % 7;
            long used = -1;
            const long need = gf_hydro_next_passes(b.h, tick);
            ck_assert_int_ge(need, 1);
            ck_assert_int_le(need, GF_HYDRO_PASSES_RKL_BEGIN);
            if (need > 1) {   /* below the next piece: nothing happens */
                snap s0, s1;
                take(b.h, &s0);
                ck_assert_int_eq(gf_hydro_advance_within(b.h, tick, need - 1, &used), GF_ERR_BUDGET);
                ck_assert_int_eq(used, 0);
                take(b.h, &s1);
                ck_assert(same(&s0, &s1));
            }
            st = gf_hydro_advance_within(b.h, tick, budget, &used);
            ck_assert(st == GF_OK || st == GF_ERR_BUDGET);
            ck_assert_int_le(used, budget);
            ck_assert_int_ge(used, 1);
            total += used;
            most = used > most ? used : most;
            ck_assert(gf_hydro_get_view(b.h).t <= tick);
            ck_assert_int_le(++calls, 1000000);
        } while (st == GF_ERR_BUDGET);
        take(b.h, &got);
        ck_assert_msg(same(&ref, &got), "scheme %d: advance_within differs from advance", scheme);
        ck_assert_int_eq(gf_hydro_get_stats(b.h).steps, steps);
        if (scheme) ck_assert_int_gt(calls, steps);   /* the super-steps were cut */
        /* another end drops the super-step in progress */
        drop_hydro(&a);
        a = make_hydro(&c);
        set_profile(&a, stiff_rho, NULL);
        hydro_rig d = make_hydro(&c);
        set_profile(&d, stiff_rho, NULL);
        long used;
        ck_assert_int_eq(gf_hydro_advance_within(d.h, 2.0 * tick, GF_HYDRO_PASSES_RKL_BEGIN + 1, &used), GF_ERR_BUDGET);
        while ((st = gf_hydro_advance_within(d.h, tick, 5, &used)) == GF_ERR_BUDGET) {}
        ck_assert_int_eq(st, GF_OK);
        ck_assert_int_eq(gf_hydro_advance(a.h, tick, 10000000), GF_OK);
        take(a.h, &ref);
        take(d.h, &got);
        ck_assert(same(&ref, &got));
        /* bad arguments */
        ck_assert_int_eq(gf_hydro_advance_within(d.h, tick, 5, &used), GF_ERR_ARG);   /* not after t */
        ck_assert_int_eq(gf_hydro_advance_within(d.h, NAN, 5, &used), GF_ERR_ARG);
        ck_assert_int_eq(gf_hydro_advance_within(d.h, 2.0 * tick, -1, &used), GF_ERR_ARG);
        ck_assert_int_eq(gf_hydro_advance_within(NULL, 1.0, 5, &used), GF_ERR_ARG);
        ck_assert_int_eq(gf_hydro_next_passes(d.h, tick), 0);
        drop_hydro(&a);
        drop_hydro(&b);
        drop_hydro(&d);
    }
}
END_TEST

/* Walls at rest in the lab (walls_in_lab), horizontal drive, uniform
 * material between a no-slip floor and lid, periodic in x: in the lab the
 * material stays at rest (nothing moves it), so in the container's frame it
 * moves as a whole at -v_drive(t) = -A w sin(w t) (phase -pi/2): the body
 * force -a_wall and the sliding walls agree. With the walls at rest in the
 * container's frame instead, the walls hold the material back and it does
 * not follow -v_drive. The walls' velocity is held over a sub-step (at most
 * period / GF_HYDRO_DRIVE_STEPS), first order in time: measured 2.5 % of
 * A w over two periods on 16 cells, both schemes; asserted within 4 %. */
START_TEST(test_walls_in_lab)
{
    for (int run = 0; run < 3; ++run) {
        const int lab = run > 0;
        gf_hydro_config c = gf_hydro_config_defaults();
        c.nx = 2; c.nz = 16; c.width = 2.0; c.height = 4.0;
        c.periodic_x = 1; c.lid = 1; c.walls_in_lab = lab;
        c.p0 = 0.0; c.g = 1.0; c.rho_s = 1.0; c.c = 0.0; c.eta0 = 0.5; c.zeta0 = 0.0;
        c.drive = GF_SCENE_DRIVE_HORIZONTAL; c.gamma = 1.0; c.period = 2.0; c.phase = -0.5 * PI;
        c.viscous_scheme = run == 2 ? GF_HYDRO_PLAIN : GF_HYDRO_RKL2;
        hydro_rig r = make_hydro(&c);
        set_uniform(&r, 0.6f);
        const double w = 2.0 * PI / c.period, A = c.gamma * c.g / (w * w);
        double worst = 0.0;
        for (int q = 1; q <= 40; ++q) {
            ck_assert_int_eq(gf_hydro_advance(r.h, 0.1, 1000000), GF_OK);
            gf_hydro_view v = gf_hydro_get_view(r.h);
            double target = -A * w * sin(w * v.t);
            for (int k = 0; k < c.nz; ++k) worst = fmax(worst, fabs(v.vx_face[k * v.stride] - target));
        }
        if (lab) ck_assert_msg(worst < 0.04 * A * w, "walls in the lab: off -v_drive by %g of %g", worst, A * w);
        else ck_assert_msg(worst > 0.2 * A * w, "walls moving with the container: off -v_drive by only %g", worst);
        drop_hydro(&r);
    }
}
END_TEST

/* The bed of the lift-off cases: 2 x 32 cells of 0.25, periodic in x, open
 * top, no pressure, gravity away from the floor (g = -1), a viscous medium
 * (eta0 = zeta0 = 20, c = 0) whose empty cells carry no stress. */
static gf_hydro_config lift_config(gf_hydro_scheme scheme)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = 32; c.width = 0.5; c.height = 8.0;
    c.periodic_x = 1; c.lid = 0;
    c.p0 = 0.0; c.g = -1.0; c.rho_s = 1.0; c.c = 0.0; c.eta0 = 20.0; c.zeta0 = 20.0;
    c.empty_inviscid = 1;
    c.viscous_scheme = scheme;
    return c;
}

/* Its stepper, the lower 16 rows at 0.5 and the rest empty (into a, 64 values). */
static hydro_rig lift_bed(const gf_hydro_config *c, float *a)
{
    hydro_rig r = make_hydro(c);
    for (int k = 0; k < 32; ++k) a[2 * k] = a[2 * k + 1] = k < 16 ? 0.5f : 0.0f;
    ck_assert_int_eq(gf_hydro_set_density(r.h, a), GF_OK);
    return r;
}

/* A bed pulled off the floor (g = -1: gravity away from it, no pressure,
 * periodic in x, so the floor is the only body that can hold it). Grains
 * have no cohesion: with no_tension nothing holds the bed, every face
 * inside it accelerates at |g| (within 1 %: the cells keep their length and
 * the stretched floor cell's pull is cut to p = 0; measured 0.2 %, from the
 * donor-cell smearing of the bed's top into the empty cell above it, whose
 * compression reaches down the viscous bed) and its centre of mass
 * rises by |g| t^2 / 2 (within 10 %, measured 6.6 % too far: the same
 * smearing carries mass ahead of the top). The paper's viscous stress pulls
 * on the floor instead: the bed stays, its faces slower than a quarter of
 * |g| t (measured 0.16). Both schemes. */
START_TEST(test_no_tension_lift_off)
{
    for (int run = 0; run < 4; ++run) {
        const int cut = run & 1;
        gf_hydro_config c = lift_config(run < 2 ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN);
        c.no_tension = cut;
        float a[2 * 32];
        hydro_rig r = lift_bed(&c, a);
        const double dz = c.height / c.nz, t = 0.5;
        double m0 = 0.0, z0 = 0.0, m1 = 0.0, z1 = 0.0;
        for (int k = 0; k < 32; ++k) { m0 += a[2 * k]; z0 += a[2 * k] * (k + 0.5) * dz; }
        ck_assert_int_eq(gf_hydro_advance(r.h, t, 1000000), GF_OK);
        gf_hydro_view v = gf_hydro_get_view(r.h);
        double worst = 0.0, most = 0.0;
        for (int k = 2; k <= 12; ++k) {
            double w = v.vz_face[k * v.stride];
            worst = fmax(worst, fabs(w - t));
            most = fmax(most, fabs(w));
        }
        for (int k = 0; k < 32; ++k) { m1 += v.rho[k * v.stride]; z1 += v.rho[k * v.stride] * (k + 0.5) * dz; }
        double rise = z1 / m1 - z0 / m0, exact = 0.5 * t * t;
        ck_assert_msg(fabs(m1 / m0 - 1.0) < 1e-6, "mass %g -> %g", m0, m1);
        if (cut) {
            ck_assert_msg(worst < 0.01 * t, "%s, no tension: the bed's faces off |g| t = %g by %g",
                          run < 2 ? "RKL2" : "plain", t, worst);
            ck_assert_msg(fabs(rise / exact - 1.0) < 0.1, "%s, no tension: the centre of mass rose %g, exact %g",
                          run < 2 ? "RKL2" : "plain", rise, exact);
        } else {
            ck_assert_msg(most < 0.25 * t && rise < 0.25 * exact,
                          "%s, viscous tension: the floor should hold the bed (faces up to %g, rise %g)",
                          run < 2 ? "RKL2" : "plain", most, rise);
        }
        drop_hydro(&r);
    }
}
END_TEST

/* x-momentum of the medium above corner row k0 (0: all of it): rho_s sum
 * rho_face vx dx dz over the vx faces of rows k0 .. nz - 1 (periodic x:
 * faces 0 .. nx - 1) */
static double momentum_x(const gf_hydro_config *c, const gf_hydro *h, int k0)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    double sum = 0.0;
    for (int k = k0; k < c->nz; ++k)
        for (int i = 0; i < c->nx; ++i) {
            int il = i == 0 ? c->nx - 1 : i - 1;
            sum += 0.5 * (v.rho[k * v.stride + il] + v.rho[k * v.stride + i]) * v.vx_face[k * v.stride + i];
        }
    return sum * c->rho_s * v.dx * v.dz;
}

/* The grip of corner row k over the width, mu times the pressure there:
 * the floor's (k = 0), mu sum_i p(i, 0) dx, the normal stress the floor
 * cells press with, their viscous normal stress being nil in a bed at
 * vertical rest that slides along x; inside (k > 0), the corners' pressure,
 * the mean of their four cells' p. */
static double row_grip(const gf_hydro_config *c, const gf_hydro *h, int k, double mu)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    double sum = 0.0;
    for (int i = 0; i < c->nx; ++i) {
        int il = i == 0 ? c->nx - 1 : i - 1;
        sum += k == 0 ? v.p[i]
                      : 0.25 * (v.p[(k - 1) * v.stride + il] + v.p[(k - 1) * v.stride + i] + v.p[k * v.stride + il] +
                                v.p[k * v.stride + i]);
    }
    return mu * sum * v.dx;
}

/* The bed of the tilt cases: 4 x 16 cells of 0.25, periodic in x, open top,
 * the pressure setting in at 0.3, g = 1 and the tilt g_x. */
static gf_hydro_config tilt_config(double gx, gf_hydro_scheme scheme)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 4; c.nz = 16; c.width = 1.0; c.height = 4.0;
    c.periodic_x = 1; c.lid = 0;
    c.p0 = 1.0; c.rho_c = 1.0; c.rho_onset = 0.3; c.rho_s = 1.0; c.g = 1.0; c.g_x = gx;
    c.c = 0.1; c.eta0 = 1.0; c.zeta0 = 1.0; c.empty_inviscid = 1;
    c.viscous_scheme = scheme;
    return c;
}

/* Its stepper, the lower 8 rows at 0.5 and the rest empty, settled (and
 * sliding) for 10 time units. */
static hydro_rig tilt_bed(const gf_hydro_config *c)
{
    hydro_rig r = make_hydro(c);
    float a[4 * 16];
    for (int j = 0; j < 4 * 16; ++j) a[j] = j < 4 * 8 ? 0.5f : 0.0f;
    ck_assert_int_eq(gf_hydro_set_density(r.h, a), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(r.h, 10.0, 10000000), GF_OK);
    return r;
}

/* 400 ticks of 0.01 from the present state; the grip of corner row k
 * integrated over them (trapezoid) */
static double gripped_interval(hydro_rig *r, int k, double mu)
{
    const double tick = 0.01;
    double grip = 0.0, g_prev = row_grip(&r->c, r->h, k, mu);
    for (int q = 0; q < 400; ++q) {
        ck_assert_int_eq(gf_hydro_advance(r->h, tick, 1000000), GF_OK);
        double g_now = row_grip(&r->c, r->h, k, mu);
        grip += 0.5 * (g_prev + g_now) * tick;
        g_prev = g_now;
    }
    return grip;
}

/* A block on a rough floor under a tilt (g_x along the floor, periodic x,
 * no side walls): with Coulomb friction mu and g_x > mu g the bed slides,
 * and its x-momentum grows at M g_x less the floor's grip, mu times the
 * normal stress on it (the only force along x: the internal stresses
 * cancel), exactly in the momentum balance: within 1 % over t 10 .. 14,
 * both schemes, the grip integrated from the pressures the view shows. A
 * no-slip floor without friction holds the same bed in viscous creep: its
 * momentum levels off (grows at less than a fifth of M g_x). Under the
 * threshold (g_x = 0.1 g, mu = 0.5) the friction never binds: the same
 * bits as no friction. And a floor cell that pulls gives no grip (below). */
START_TEST(test_wall_coulomb_friction)
{
    for (int run = 0; run < 5; ++run) {
        const double mu = run < 4 ? (run & 1 ? 0.2 : 0.0) : 0.5, gx = run < 4 ? 0.5 : 0.1;
        gf_hydro_config c = tilt_config(gx, run < 2 || run == 4 ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN);
        c.friction[GF_HYDRO_FLOOR] = mu;
        hydro_rig r = tilt_bed(&c);
        const double M = 0.5 * 8 * 4 * c.rho_s * 0.25 * 0.25;
        double p_start = momentum_x(&c, r.h, 0), grip = gripped_interval(&r, 0, mu);
        double gain = momentum_x(&c, r.h, 0) - p_start, drive = M * gx * 4.0;
        const char *sch = c.viscous_scheme == GF_HYDRO_RKL2 ? "RKL2" : "plain";
        if (run == 4) {
            c.friction[GF_HYDRO_FLOOR] = 0.0;
            hydro_rig q = tilt_bed(&c);
            (void)gripped_interval(&q, 0, 0.0);
            gf_hydro_view v1 = gf_hydro_get_view(r.h), v2 = gf_hydro_get_view(q.h);
            for (int k = 0; k < c.nz; ++k)
                for (int i = 0; i <= c.nx; ++i)
                    ck_assert_msg(v1.vx_face[k * v1.stride + i] == v2.vx_face[k * v2.stride + i],
                                  "under the threshold the friction changed vx(%d, %d): %.9g against %.9g", i, k,
                                  v1.vx_face[k * v1.stride + i], v2.vx_face[k * v2.stride + i]);
            drop_hydro(&q);
        } else if (mu > 0.0) {
            ck_assert_msg(grip > 0.1 * drive && grip < 0.9 * drive, "%s: the grip %g against the drive %g", sch, grip, drive);
            ck_assert_msg(fabs(gain / (drive - grip) - 1.0) < 0.01,
                          "%s, friction %g: momentum gained %.6g, M g_x t - grip = %.6g", sch, mu, gain, drive - grip);
        } else {
            ck_assert_msg(gain < 0.2 * drive, "%s, no-slip without friction: the bed slid (momentum %g of %g)", sch, gain, drive);
        }
        drop_hydro(&r);
    }
    /* A floor cell that pulls gives the floor no grip: the bed of
     * test_no_tension_lift_off, held on the floor by the paper's viscous
     * tension (g = -1, no pressure), under a tilt g_x = 0.5 along a floor of
     * friction 0.5: nothing acts along x but g_x, so the bed's faces move at
     * g_x t (within 1 %, measured 0.1 %: the smeared top's dilute faces, whose
     * body force is scaled down by rho_floor, drag a little; a grip of mu |N|
     * slows them by 98 %). */
    for (int sch = 0; sch < 2; ++sch) {
        gf_hydro_config c = lift_config(sch ? GF_HYDRO_PLAIN : GF_HYDRO_RKL2);
        c.g_x = 0.5; c.friction[GF_HYDRO_FLOOR] = 0.5;
        float a[2 * 32];
        hydro_rig r = lift_bed(&c, a);
        const double t = 0.5;
        ck_assert_int_eq(gf_hydro_advance(r.h, t, 1000000), GF_OK);
        gf_hydro_view v = gf_hydro_get_view(r.h);
        double worst = 0.0;
        for (int k = 0; k <= 12; ++k)
            for (int i = 0; i < 2; ++i) worst = fmax(worst, fabs(v.vx_face[k * v.stride + i] - c.g_x * t));
        ck_assert_msg(worst < 0.01 * c.g_x * t, "%s: a floor pulled on gripped the bed: vx off g_x t = %g by %g",
                      sch ? "plain" : "RKL2", c.g_x * t, worst);
        drop_hydro(&r);
    }
}
END_TEST

/* Internal Coulomb friction: the same bed on a rough (no-slip) floor under
 * a tilt g_x = 0.5 g with internal_friction 0.2. Above the corner row k = 4
 * the bed yields (and above row 1, the first off the floor): its x-momentum
 * grows at its weight's share of g_x less the grip of that row, 0.2 times
 * the corners' pressure (the mean of their four cells' p) over the width,
 * within 1 % over t 10 .. 14, both schemes. With
 * no internal friction the same part creeps (less than a fifth of that). */
START_TEST(test_internal_friction)
{
    for (int run = 0; run < 4; ++run) {
        const double mu = run < 2 || run == 3 ? 0.2 : 0.0, gx = 0.5;
        const int k0 = run == 3 ? 1 : 4;
        gf_hydro_config c = tilt_config(gx, run == 1 ? GF_HYDRO_PLAIN : GF_HYDRO_RKL2);
        c.internal_friction = mu;
        hydro_rig r = tilt_bed(&c);
        gf_hydro_view v0 = gf_hydro_get_view(r.h);
        double m_above = 0.0;
        for (int k = k0; k < c.nz; ++k)
            for (int i = 0; i < c.nx; ++i) m_above += v0.rho[k * v0.stride + i];
        m_above *= c.rho_s * v0.dx * v0.dz;
        double p_start = momentum_x(&c, r.h, k0), grip = gripped_interval(&r, k0, mu);
        double drive = m_above * gx * 4.0, gain = momentum_x(&c, r.h, k0) - p_start;
        const char *sch = run == 1 ? "plain" : "RKL2";
        if (mu > 0.0) {
            ck_assert_msg(grip > 0.1 * drive && grip < 0.9 * drive, "%s: the grip %g against the drive %g", sch, grip, drive);
            ck_assert_msg(fabs(gain / (drive - grip) - 1.0) < 0.01,
                          "%s, internal friction %g: momentum above row %d gained %.6g, M g_x t - grip = %.6g", sch,
                          mu, k0, gain, drive - grip);
        } else {
            ck_assert_msg(gain < 0.2 * drive, "%s, no internal friction: the bed yielded (momentum %g of %g)", sch, gain, drive);
        }
        drop_hydro(&r);
    }
}
END_TEST

START_TEST(test_bad_config)
{
    gf_fault f;
    gf_hydro_config c = gf_hydro_config_defaults();
    ck_assert_int_eq(gf_hydro_check(&c, &f), GF_OK);
    ck_assert_ptr_null(f.key);
    gf_hydro_config b;
    b = c; b.nx = 1;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "nx"); ck_assert_str_eq(f.accepted, "an integer in 2 .. 16384");
    ck_assert_uint_eq(gf_hydro_bytes(&b), 0);
    b = c; b.nz = 0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "nz");
    b = c; b.rho_c = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "rho_c");
    b = c; b.rho_c = -0.5;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "rho_c");
    b = c; b.eta0 = -1e-3;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "eta0");
    b = c; b.zeta0 = NAN;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "zeta0");
    b = c; b.rho_max_frac = 1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "rho_max_frac");
    b = c; b.rho_max_frac = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "rho_max_frac");
    b = c; b.cfl = 1.5;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "cfl");
    /* allow_unstable lifts the cap to GF_HYDRO_CFL_UNSTABLE_MAX, no further */
    b = c; b.cfl = 1.5; b.allow_unstable = 1;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_OK);
    b.cfl = 2.0 * GF_HYDRO_CFL_UNSTABLE_MAX;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "cfl");
    b = c; b.allow_unstable = 2;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "allow_unstable");
    b = c; b.rho_floor = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "rho_floor");
    b = c; b.eta_max = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "eta_max");
    b = c; b.width = INFINITY;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "width");
    b = c; b.drive = (gf_scene_drive)7;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "drive");
    b = c; b.wall[GF_HYDRO_RIGHT] = (gf_hydro_wall)9;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "wall[2]");
    b = c; b.slip[GF_HYDRO_LID] = -1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "slip[3]");
    b = c; b.viscous_scheme = (gf_hydro_scheme)3;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "viscous_scheme");
    b = c; b.noise = -1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &f), GF_ERR_ARG); ck_assert_str_eq(f.key, "noise");
    /* init refuses the same configurations, and a short buffer */
    gf_hydro *h;
    char small[256];
    b = c; b.nx = 1;
    ck_assert_int_eq(gf_hydro_init(&h, &b, small, sizeof small), GF_ERR_ARG);
    ck_assert_int_eq(gf_hydro_init(&h, &c, small, sizeof small), GF_ERR_CAPACITY);
    size_t n = gf_hydro_bytes(&c);
    void *buf = malloc(n);
    ck_assert_int_eq(gf_hydro_init(&h, &c, buf, n - 1), GF_ERR_CAPACITY);
    ck_assert_int_eq(gf_hydro_init(&h, &c, buf, n), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(h, -1.0, 10), GF_ERR_ARG);
    ck_assert_int_eq(gf_hydro_advance(h, 1.0, 0), GF_ERR_ARG);
    free(buf);
}
END_TEST

static Suite *hydro_suite(void)
{
    Suite *su = suite_create("hydro");
    TCase *tc = tcase_create("hydro");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_bad_config);
    tcase_add_test(tc, test_shear_wave_plain);
    tcase_add_test(tc, test_shear_wave_rkl2);
    tcase_add_test(tc, test_hydrostatic_column);
    tcase_add_test(tc, test_longitudinal_wave_stress);
    tcase_add_test(tc, test_default_budget_settles);
    tcase_add_test(tc, test_channel_flow);
    tcase_add_test(tc, test_navier_slip);
    tcase_add_test(tc, test_rkl2_against_plain);
    tcase_add_test(tc, test_mass_conservation);
    tcase_add_test(tc, test_stiff);
    tcase_add_test(tc, test_stiff_at_rho_c);
    tcase_add_test(tc, test_clamps_counted);
    tcase_add_test(tc, test_naninf);
    tcase_add_test(tc, test_noise_reproducible);
    tcase_add_test(tc, test_walls_in_lab);
    tcase_add_test(tc, test_no_tension_lift_off);
    tcase_add_test(tc, test_wall_coulomb_friction);
    tcase_add_test(tc, test_internal_friction);
    tcase_add_test(tc, test_advance_within_same_bits);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(hydro_suite)
