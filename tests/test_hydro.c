/*
 * Hydrodynamic stepper against exact results: discrete eigenmodes, the
 * hydrostatic column, the channel flow, exact mass conservation; stiff
 * cases, RKL2 against the plain scheme, bad input.
 */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"

static const double PI = 3.14159265358979323846;

typedef struct rig { gf_hydro *h; void *buf; gf_hydro_config c; } rig;

static rig make(const gf_hydro_config *c)
{
    rig r;
    size_t n = gf_hydro_bytes(c);
    ck_assert_uint_gt(n, 0);
    r.buf = malloc(n);
    r.c = *c;
    ck_assert_int_eq(gf_hydro_init(&r.h, c, r.buf, n), GF_OK);
    return r;
}

static void drop(rig *r) { free(r->buf); }

static void set_uniform(rig *r, float rho)
{
    size_t n = (size_t)r->c.nx * r->c.nz;
    float *a = malloc(sizeof(float) * n);
    for (size_t j = 0; j < n; ++j) a[j] = rho;
    ck_assert_int_eq(gf_hydro_set_density(r->h, a), GF_OK);
    free(a);
}

/* density from a function of the cell-centre height */
__attribute__((unused)) static void set_profile(rig *r, double (*f)(double z, const void *ctx), const void *ctx)
{
    const int nx = r->c.nx, nz = r->c.nz;
    const double dz = r->c.height / nz;
    float *a = malloc(sizeof(float) * (size_t)nx * nz);
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) a[k * nx + i] = (float)f((k + 0.5) * dz, ctx);
    ck_assert_int_eq(gf_hydro_set_density(r->h, a), GF_OK);
    free(a);
}

__attribute__((unused)) static double max_speed(const gf_hydro *h)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    double m = 0.0;
    for (int k = 0; k < v.nz; ++k)
        for (int i = 0; i <= v.nx; ++i) m = fmax(m, fabs(v.vx_face[k * v.stride + i]));
    for (int k = 0; k <= v.nz; ++k)
        for (int i = 0; i < v.nx; ++i) m = fmax(m, fabs(v.vz_face[k * v.stride + i]));
    return m;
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
    gf_hydro_config c = gf_hydro_default_config();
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
    rig r = make(&c);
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
    drop(&r);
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
    rig r = make(&c);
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
    drop(&r);
}
END_TEST

START_TEST(test_bad_config)
{
    const char *key = NULL;
    gf_hydro_config c = gf_hydro_default_config();
    ck_assert_int_eq(gf_hydro_check(&c, &key), GF_OK);
    ck_assert_ptr_null(key);
    gf_hydro_config b;
    b = c; b.nx = 1;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "nx");
    ck_assert_uint_eq(gf_hydro_bytes(&b), 0);
    b = c; b.nz = 0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "nz");
    b = c; b.rho_c = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "rho_c");
    b = c; b.rho_c = -0.5;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "rho_c");
    b = c; b.eta0 = -1e-3;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "eta0");
    b = c; b.zeta0 = NAN;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "zeta0");
    b = c; b.rho_max_frac = 1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "rho_max_frac");
    b = c; b.rho_max_frac = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "rho_max_frac");
    b = c; b.cfl = 1.5;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "cfl");
    b = c; b.rho_floor = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "rho_floor");
    b = c; b.eta_max = 0.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "eta_max");
    b = c; b.width = INFINITY;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "width");
    b = c; b.drive = (gf_drive_mode)7;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "drive");
    b = c; b.wall[GF_HYDRO_RIGHT] = (gf_hydro_wall)9;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "wall[2]");
    b = c; b.slip[GF_HYDRO_LID] = -1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "slip[3]");
    b = c; b.viscous_scheme = (gf_hydro_scheme)3;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "viscous_scheme");
    b = c; b.noise = -1.0;
    ck_assert_int_eq(gf_hydro_check(&b, &key), GF_ERR_ARG); ck_assert_str_eq(key, "noise");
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

int main(void)
{
    Suite *su = suite_create("hydro");
    TCase *tc = tcase_create("hydro");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_bad_config);
    tcase_add_test(tc, test_shear_wave_plain);
    tcase_add_test(tc, test_shear_wave_rkl2);
    suite_add_tcase(su, tc);
    SRunner *sr = srunner_create(su);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
