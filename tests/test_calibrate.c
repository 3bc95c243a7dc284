/*
 * granflow calibrate against a synthetic accumulator whose fields follow the
 * model's laws exactly: p = p0 / (1 - rho/rho_c) as the mean stress, shear
 * stress eta(rho) times the discrete shear rate the calibration measures,
 * side-wall forces eta(rho) times the wall gradient. The fit must return the
 * laws' parameters (the fixed point of the sums rounds at 2^-24).
 */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "calibrate.h"

static const char SCENE[] =
    "[scene]\nname = synth\ndimension = 2\nseed = 1\n"
    "[particles]\ncount = 200\ndiameter_min = 0.8\ndiameter_max = 1.2\nareal_density = 1.2732395447351628\n"
    "placement = lattice\nlattice_spacing = 1.25\nlattice_jitter = 0.02\n"
    "[contact]\nmodel = hooke_history\nkn = 1e5\ngamma_n = 63.4\nkt = 28571\ngamma_t = 31.7\nmu = 0.5\n"
    "[container]\nwidth = 24\nheight = 20\n[drive]\nmode = vertical\ngamma = 2\nperiod = 7\n[gravity]\ng = 1\n"
    "[run]\ndt = 1.4e-4\nsettle_time = 1\ncycles = 1\nframes_per_cycle = 4\n[grid]\ncell = 1\n";

static const double P0 = 1.2, RHO_C = 0.85, C = 0.15, ETA0 = 2.5;

static double phi_at(int ix, int iy) { return 0.80 - 0.28 * iy / 19.0 + 0.004 * ((ix * 7 + iy * 3) % 5); }
static double vz_at(int ix) { return 0.2 * sin(2.0 * 3.14159265358979 * (ix + 0.5) / 24.0); }
static double shape(double phi) { return exp(C / (1.0 - phi / RHO_C)); }
static int64_t fx(double v) { return (int64_t)llround(v * 16777216.0); }

START_TEST(test_recovers_laws)
{
    scene_file sf;
    char err[2048];
    ck_assert_int_eq(scene_parse(&sf, "synth.ini", SCENE, NULL, 0, err, sizeof err), 0);
    fields_file ff;
    ck_assert_int_eq(fields_file_new(&ff, &sf, err, sizeof err), 0);
    gf_fields_dims k = gf_fields_get_dims(ff.f);
    ck_assert_int_eq(k.nx, 24);
    ck_assert_int_eq(k.ny, 20);
    int64_t *s = gf_fields_sums_mut(ff.f);
    s[0] = 1;   /* one sample, in frame 0 */
    int64_t *cells = s + 1, *walls = cells + (size_t)k.nx * k.ny * GF_FS_COUNT;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            int64_t *c = cells + ((size_t)iy * k.nx + ix) * GF_FS_COUNT;
            double phi = phi_at(ix, iy), M = 1.2732395447351628 * phi, v = vz_at(ix);
            double rate = ix > 0 && ix + 1 < k.nx ? (vz_at(ix + 1) - vz_at(ix - 1)) / 2.0 : 0.0;
            double p = P0 / (1.0 - phi / RHO_C), eta = ETA0 * shape(phi);
            c[GF_FS_AREA] = fx(phi);
            c[GF_FS_MASS] = fx(M);
            c[GF_FS_PY] = fx(M * v);
            c[GF_FS_KYY] = fx(M * v * v);
            c[GF_FS_CXX] = fx(p);
            c[GF_FS_CYY] = fx(p);
            c[GF_FS_CXY] = fx(-eta * rate);   /* sigma_xz = eta rate, s = -sigma */
        }
    for (int side = 0; side < 2; ++side)
        for (int iy = 0; iy < k.ny; ++iy) {
            int i0 = side ? k.nx - 1 : 0, i1 = side ? k.nx - 2 : 1;
            double tau = ETA0 * shape(phi_at(i0, iy)) * fabs(vz_at(i1) - vz_at(i0));
            walls[2 * (2 * k.nx + side * k.ny + iy) + 1] = fx(side ? -tau : tau);
        }
    calib_result r;
    ck_assert_int_eq(calibrate_fields(&ff, -1, -1, &r), 0);
    ck_assert_int_eq(r.st_pressure, GF_OK);
    ck_assert_int_eq(r.st_visc, GF_OK);
    ck_assert_msg(fabs(r.p0 / P0 - 1) < 1e-5 && fabs(r.rho_c / RHO_C - 1) < 1e-6, "p0 %.9g rho_c %.9g", r.p0, r.rho_c);
    ck_assert_msg(fabs(r.c / C - 1) < 1e-4 && fabs(r.eta0 / ETA0 - 1) < 1e-4, "c %.9g eta0 %.9g", r.c, r.eta0);
    ck_assert_msg(fabs(r.eta0_wall / ETA0 - 1) < 1e-4, "eta0 at the walls %.9g", r.eta0_wall);
    ck_assert_int_gt(r.n_pressure, 100);
    ck_assert_int_gt(r.n_visc, 50);
    ck_assert_int_eq(r.n_wall, 2 * k.ny);
    calib_result_free(&r);
    fields_file_free(&ff);
    scene_free(&sf);
}
END_TEST

/* An empty accumulator: no bed, so no fit, and a clear status, no crash. */
START_TEST(test_empty)
{
    scene_file sf;
    char err[2048];
    ck_assert_int_eq(scene_parse(&sf, "synth.ini", SCENE, NULL, 0, err, sizeof err), 0);
    fields_file ff;
    ck_assert_int_eq(fields_file_new(&ff, &sf, err, sizeof err), 0);
    calib_result r;
    ck_assert_int_eq(calibrate_fields(&ff, -1, -1, &r), 0);
    ck_assert_int_eq(r.st_pressure, GF_ERR_ARG);
    ck_assert_int_ne(r.st_visc, GF_OK);
    calib_result_free(&r);
    fields_file_free(&ff);
    scene_free(&sf);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("calibrate");
    TCase *tc = tcase_create("calibrate");
    tcase_add_test(tc, test_recovers_laws);
    tcase_add_test(tc, test_empty);
    tcase_set_timeout(tc, 60);
    suite_add_tcase(su, tc);
    SRunner *sr = srunner_create(su);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
