/*
 * Acceptance: convection rolls in a reduced vshake-2000 (the same grains,
 * contact law and drive, Gamma = 2 at T = 7; 400 disks in a box 20 wide
 * instead of 2000 in 50, 20 cycles). Cycle-averaged over the bed (cells whose
 * cycle-averaged solid fraction is at least 0.3), grains go up in the
 * central third and down within two diameters of the side walls, each by
 * more than a tenth of the bed's rms cycle-averaged vertical velocity, for
 * two seeds; and the analytic roll profile of gf_fit_roll describes the
 * bed's cycle-averaged v_z (R^2 > 0.6, v0 > 0: up in the centre).
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdlib.h>
#include "granflow/granflow.h"

static void rolls(uint64_t seed)
{
    gf_scene s = gf_scene_defaults();
    s.seed = seed;
    s.count = 400;
    s.width = 20.0;
    s.settle_time = 21.0;
    s.cycles = 20;
    s.frames_per_cycle = 20;
    size_t n1 = gf_dem_bytes(&s), n2 = gf_fields_bytes(&s);
    void *b1 = malloc(n1), *b2 = malloc(n2);
    gf_dem *d;
    gf_fields *f;
    ck_assert_int_eq(gf_dem_init(&d, &s, b1, n1), GF_OK);
    ck_assert_int_eq(gf_fields_init(&f, &s, b2, n2), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    ck_assert_int_eq(gf_dem_step(d, gf_scene_settle_steps(&s)), GF_OK);
    const long per = gf_scene_cycle_steps(&s), every = 100;
    for (long k = 0; k < per * s.cycles / every; ++k) {
        ck_assert_int_eq(gf_dem_step(d, every), GF_OK);
        ck_assert_int_eq(gf_fields_sample(f, d, NULL), GF_OK);
    }
    gf_fields_dims k = gf_fields_get_dims(f);
    double up = 0, down = 0, sq = 0;
    double *fx = malloc(sizeof(double) * 3 * (size_t)k.nx * k.ny), *fz = fx + k.nx * k.ny, *fv = fz + k.nx * k.ny;
    long nf = 0;
    int nu = 0, nd = 0, nb = 0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            ck_assert_int_eq(gf_fields_cell(f, -1, ix, iy, &c), GF_OK);
            if (c.phi < 0.3) continue;
            double x = (ix + 0.5) * k.cx, wall = fmin(x, s.width - x);
            sq += c.vy * c.vy; nb++;
            fx[nf] = x - 0.5 * s.width; fz[nf] = (iy + 0.5) * k.cy; fv[nf] = c.vy; nf++;
            if (x > s.width / 3 && x < 2 * s.width / 3) { up += c.vy; nu++; }
            if (wall < 2.0 * 0.5 * (s.diameter_min + s.diameter_max)) { down += c.vy; nd++; }
        }
    ck_assert_int_gt(nu, 50);
    ck_assert_int_gt(nd, 30);
    up /= nu; down /= nd;
    double rms = sqrt(sq / nb);
    ck_assert_msg(up > 0.1 * rms, "seed %llu: centre %g (rms %g): grains do not rise in the middle",
                  (unsigned long long)seed, up, rms);
    ck_assert_msg(down < -0.1 * rms, "seed %llu: walls %g (rms %g): grains do not sink at the walls",
                  (unsigned long long)seed, down, rms);
    gf_fit_roll_result rf;
    ck_assert_int_eq(gf_fit_roll((&(gf_fit_roll_desc){ .x = fx, .z = fz, .v = fv, .n = nf,
            .L = 0.5 * s.width }), NULL, &rf), GF_OK);
    ck_assert_msg(rf.r2 > 0.6 && rf.v0 > 0, "seed %llu: roll fit R^2 %g, v0 %g", (unsigned long long)seed, rf.r2, rf.v0);
    free(fx);
    free(b1);
    free(b2);
}

START_TEST(test_rolls) { rolls(_i == 0 ? 12345u : 777u); }
END_TEST

static Suite *convection_suite(void)
{
    Suite *su = suite_create("fields.convection");
    TCase *tc = tcase_create("convection");
    tcase_set_timeout(tc, 600);
    tcase_add_loop_test(tc, test_rolls, 0, 2);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(convection_suite)
