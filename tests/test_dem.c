/*
 * DEM solver against analytic and independent results.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "dem/dem_internal.h"

#include "builders.h"
#include "test_solver.h"
#include "test_bed.h"

/* Head-on: restitution and contact time of two disks and of a disk on a wall.
 * Each scene's diameter range is that of its disks, so equal disks run the
 * monodisperse kernel (constant radius and mass) and unequal ones the
 * per-particle one; a build without polydispersity runs the equal ones.
 * Collisions sit near the origin, where single-precision positions resolve the
 * overlap (1e-3 of a diameter) to 1e-4 of itself. dt = t_c / 500. */
START_TEST(test_head_on)
{
    const double params[2][2] = { { 1.0e5, 63.4 }, { 4.0e4, 20.0 } };
    const double diam[][2] = { { 1.0, 1.0 }, { 1.0, 2.0 }, { 0.5, 2.0 }, { 0.8, 1.2 } };
    int mono_runs = 0;
    for (int p = 0; p < 2; ++p) {
        for (size_t q = 0; q < sizeof diam / sizeof diam[0]; ++q) {
            double kn = params[p][0], gn = params[p][1];
            const double lo = fmin(diam[q][0], diam[q][1]), hi = fmax(diam[q][0], diam[q][1]);
            if (!GF_HAVE_POLYDISPERSE && lo != hi) continue;
            gf_scene s0 = free_scene(2, 40.0, lo, hi);
            double m1 = mass_of(&s0, diam[q][0]), m2 = mass_of(&s0, diam[q][1]);
            double tc = gf_dem_contact_time(kn, gn, m1, m2);
            gf_scene s = free_scene(2, 40.0, lo, hi);
            s.kn = kn; s.gamma_n = gn; s.dt = tc / 500.0;
            solver v = make(&s);
            ck_assert_int_eq(v.d->mono, lo == hi);
            mono_runs += v.d->mono;
            float x[2] = { 1.2f, 1.2f + 0.5f * (float)(diam[q][0] + diam[q][1]) + 0.002f };
            float y[2] = { 20.0f, 20.0f }, vx[2] = { 1.0f, -1.0f }, vy[2] = { 0, 0 };
            float d[2] = { (float)diam[q][0], (float)diam[q][1] };
            ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 2, .x = x, .y = y, .vx = vx,
                    .vy = vy, .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
            crossing c = { 0 };
            for (int k = 0; k < 20000 && !c.have_out; ++k) {
                gf_dem_view w = gf_dem_get_view(v.d);
                int a = w.slot[0], b = w.slot[1];
                crossing_feed(&c, (double)gf_dem_view_r(&w, a) + gf_dem_view_r(&w, b) - ((double)w.x[b] - w.x[a]), s.dt);
                ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
            }
            ck_assert(c.have_out);
            gf_dem_view w = gf_dem_get_view(v.d);
            int a = w.slot[0], b = w.slot[1];
            double e = (w.vx[b] - w.vx[a]) / 2.0;
            double e_th = gf_dem_contact_restitution(kn, gn, m1, m2);
            ck_assert_msg(fabs(e / e_th - 1.0) < 0.005, "restitution %g vs %g (kn %g, d %g/%g)", e, e_th, kn,
                          diam[q][0], diam[q][1]);
            ck_assert_msg(fabs((c.t_out - c.t_in) / tc - 1.0) < 0.005, "contact time %g vs %g",
                          c.t_out - c.t_in, tc);
            double p0 = m1 - m2, p1 = m1 * w.vx[a] + m2 * w.vx[b];
            ck_assert_msg(fabs(p1 - p0) < 1e-5 * (m1 + m2), "momentum %g vs %g", p1, p0);
            free(v.buf);
        }
        /* a disk on the floor: m_eff = m */
        for (size_t q = 0; q < 3; ++q) {
            double kn = params[p][0], gn = params[p][1];
            double dia = diam[q][1];
            gf_scene s0 = free_scene(1, 40.0, dia, dia);
            double m = mass_of(&s0, dia);
            double tc = gf_dem_contact_time(kn, gn, m, 0.0);
            gf_scene s = free_scene(1, 40.0, dia, dia);
            s.kn = kn; s.gamma_n = gn; s.dt = tc / 500.0;
            solver v = make(&s);
            float x = 20.0f, y = 0.5f * (float)dia + 0.002f, vx = 0.0f, vy = -1.0f, d = (float)dia;
            ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
                    .vy = &vy, .d = &d, .max_overlap = 0.0f }), NULL), GF_OK);
            crossing c = { 0 };
            for (int k = 0; k < 20000 && !c.have_out; ++k) {
                gf_dem_view w = gf_dem_get_view(v.d);
                crossing_feed(&c, (double)gf_dem_view_r(&w, 0) - w.y[0], s.dt);
                ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
            }
            ck_assert(c.have_out);
            gf_dem_view w = gf_dem_get_view(v.d);
            double e = w.vy[0] / 1.0, e_th = gf_dem_contact_restitution(kn, gn, m, 0.0);
            ck_assert_msg(fabs(e / e_th - 1.0) < 0.005, "wall restitution %g vs %g", e, e_th);
            ck_assert_msg(fabs((c.t_out - c.t_in) / tc - 1.0) < 0.005, "wall contact time %g vs %g",
                          c.t_out - c.t_in, tc);
            free(v.buf);
        }
    }
    ck_assert_int_eq(mono_runs, 2);   /* the pair of diameter-1 disks, at both stiffnesses */
    /* the formulas the runs are held to, against the reference scenes'
     * figures (SCENES.md: kn 1e5, gamma_n 63.4, two diameter-1 disks of mass
     * 1: e = 0.7999, t_c = 7.04e-3) and against e = exp(-gamma_n t_c / 2),
     * t_c = pi / sqrt(kn / m_eff - gamma_n^2 / 4) written out here */
    ck_assert_msg(fabs(gf_dem_contact_restitution(1e5, 63.4, 1.0, 1.0) - 0.7999) < 1e-4, "e of the reference pair");
    ck_assert_msg(fabs(gf_dem_contact_time(1e5, 63.4, 1.0, 1.0) - 7.04e-3) < 0.005e-3, "t_c of the reference pair");
    const double tc_ref = PI / sqrt(2.0 * 4.0e4 / 1.5 - 0.25 * 20.0 * 20.0);   /* m_eff = 0.75 */
    ck_assert(fabs(gf_dem_contact_time(4.0e4, 20.0, 1.0, 3.0) / tc_ref - 1.0) < 1e-12);
    ck_assert(fabs(gf_dem_contact_restitution(4.0e4, 20.0, 1.0, 3.0) / exp(-0.5 * 20.0 * tc_ref) - 1.0) < 1e-12);
}
END_TEST

/* Total energy of a conservative system: kinetic + elastic (pairs and walls). */
static double total_energy(const gf_dem *dm, const gf_scene *s)
{
    gf_dem_view v = gf_dem_get_view(dm);
    double e = 0.0;
    for (int i = 0; i < v.n; ++i) {
        const double m = gf_dem_view_m(&v, i), r = gf_dem_view_r(&v, i), w = gf_dem_view_w(&v, i);
        e += 0.5 * m * ((double)v.vx[i] * v.vx[i] + (double)v.vy[i] * v.vy[i]);
        e += 0.25 * m * r * r * w * w;
        e += m * s->g * v.y[i];
        double gaps[4] = { v.y[i], v.x[i], s->width - v.x[i], s->height > 0 ? s->height - v.y[i] : 1e9 };
        for (int k = 0; k < 4; ++k)
            if (gaps[k] < v.r[i]) e += 0.5 * s->kn * (v.r[i] - gaps[k]) * (v.r[i] - gaps[k]);
        for (int j = i + 1; j < v.n; ++j) {
            double dx = v.x[i] - v.x[j], dy = v.y[i] - v.y[j];
            double ov = v.r[i] + v.r[j] - sqrt(dx * dx + dy * dy);
            if (ov > 0) e += 0.5 * s->kn * ov * ov;
        }
    }
    return e;
}

START_TEST(test_energy_conservation)
{
    /* a dense closed box: 300 disks at solid fraction ~0.5, random velocities */
    gf_scene s = gf_scene_defaults();
    s.count = 300;
    s.kn = 1e5; s.gamma_n = 0.0; s.kt = 0.0; s.gamma_t = 0.0; s.mu = 0.0;
    s.width = 20.0; s.height = 25.0;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.g = 0.0;
    s.settle_time = 0.0;
    solver v = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    gf_dem_view w = gf_dem_get_view(v.d);
    float *vx = malloc(sizeof(float) * 300), *vy = malloc(sizeof(float) * 300), *d = malloc(sizeof(float) * 300);
    float *x = malloc(sizeof(float) * 300), *y = malloc(sizeof(float) * 300);
    unsigned seed = 12345;
    for (int i = 0; i < 300; ++i) {
        seed = seed * 1103515245u + 12345u; vx[i] = (float)((seed >> 8) % 2001) / 1000.0f - 1.0f;
        seed = seed * 1103515245u + 12345u; vy[i] = (float)((seed >> 8) % 2001) / 1000.0f - 1.0f;
        int k = w.slot[i];
        x[i] = w.x[k]; y[i] = w.y[k]; d[i] = 2.0f * w.r[k];
    }
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 300, .x = x, .y = y, .vx = vx, .vy = vy,
            .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
    ck_assert_int_eq(gf_dem_step(v.d, 0), GF_OK);
    double e0 = total_energy(v.d, &s), worst = 0.0;
    for (int k = 0; k < 100; ++k) {
        ck_assert_int_eq(gf_dem_step(v.d, 1000), GF_OK);
        double e = total_energy(v.d, &s);
        if (fabs(e / e0 - 1.0) > worst) worst = fabs(e / e0 - 1.0);
    }
    ck_assert_msg(worst < 1e-3, "energy drift %g over 1e5 steps", worst);
    ck_assert_int_gt(gf_dem_get_stats(v.d).rebuilds, 10); /* the list was rebuilt along the way */
    free(vx); free(vy); free(d); free(x); free(y); free(v.buf);
}
END_TEST

/* One disk of diameter 1 resting on the floor of a still box 60 wide at
 * x = 5, sliding at vx without spin; s gives the contact law and the
 * settling (count, placement, width and drive are set here). */
static solver floor_disk(gf_scene s, float vx)
{
    s.count = 1;
    s.placement = GF_SCENE_PLACE_FILE;
    s.width = 60.0;
    s.drive = GF_SCENE_DRIVE_NONE;
    solver v = make(&s);
    float x = 5.0f, d = 1.0f, vy = 0.0f;
    float y = (float)(0.5 - 1.0 / s.kn); /* resting overlap m g / kn */
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
            .vy = &vy, .d = &d, .max_overlap = 0.01f }), NULL), GF_OK);
    return v;
}

/* A disk sliding without spin ends rolling at 2/3 of its speed (I = m r^2 / 2). */
START_TEST(test_slide_to_roll)
{
    const double mus[2] = { 0.5, 0.2 };
    for (int q = 0; q < 2; ++q) {
        gf_scene s = gf_scene_defaults();
        s.mu = mus[q];
        s.settle_time = 0.0;
        solver v = floor_disk(s, 2.0f);
        /* sliding lasts v0 / (3 mu g); run five times that */
        long steps = (long)(5.0 * 2.0 / (3.0 * mus[q]) / s.dt);
        ck_assert_int_eq(gf_dem_step(v.d, steps), GF_OK);
        gf_dem_view w = gf_dem_get_view(v.d);
        ck_assert_msg(fabs(w.vx[0] / 2.0 - 2.0 / 3.0) < 0.005, "mu %g: rolling speed %g, expected %g", mus[q],
                      w.vx[0], 4.0 / 3.0);
        /* rolling: contact point at rest, w r = -v for rolling to +x */
        ck_assert_msg(fabs(w.w[0] * w.r[0] + w.vx[0]) < 0.005 * w.vx[0], "not rolling: w r = %g, v = %g",
                      w.w[0] * w.r[0], w.vx[0]);
        free(v.buf);
    }
}
END_TEST

/* The settling friction (contact.settle_mu) holds for the settling steps
 * and mu after them, in the wall law: a disk sliding on the floor from
 * v0 = 1 without spin decelerates at mu g while its spin w r grows at
 * 2 mu g (I = m r^2 / 2). With settle_mu 0.2 for the first 0.5 time units
 * and mu 0.6 after: v = 0.9 and w r = 0.2 at t = 0.5, then
 * v = 0.9 - 0.6 (t - 0.5) until it rolls at t = 0.889; v(0.8) = 0.72 (one
 * friction for both phases would give 0.84 or 0.52). Within 0.003. The
 * pair law by an impact that slides while settling; and settle_mu = mu
 * gives the default's bits. */
START_TEST(test_settle_friction)
{
    gf_scene s = gf_scene_defaults();
    s.mu = 0.6;
    s.settle_mu = 0.2;
    s.settle_time = 0.5;
    ck_assert_double_eq(gf_scene_settle_mu(&s), 0.2);
    solver v = floor_disk(s, 1.0f);
    ck_assert_int_eq(gf_dem_step(v.d, gf_scene_settle_steps(&s)), GF_OK);
    gf_dem_view w = gf_dem_get_view(v.d);
    ck_assert_msg(fabs(w.vx[0] - 0.9) < 0.003, "after settling at settle_mu 0.2: v = %g, expected 0.9", w.vx[0]);
    ck_assert_msg(fabs(-w.w[0] * w.r[0] - 0.2) < 0.003, "after settling: w r = %g, expected 0.2", -w.w[0] * w.r[0]);
    ck_assert_int_eq(gf_dem_step(v.d, lround(0.3 / s.dt)), GF_OK);
    w = gf_dem_get_view(v.d);
    ck_assert_msg(fabs(w.vx[0] - 0.72) < 0.003, "0.3 after settling at mu 0.6: v = %g, expected 0.72", w.vx[0]);
    free(v.buf);

    /* the pair law: an oblique impact of two disks in free space that
     * slides throughout (test_sliding_impulse_mu), while settling at
     * settle_mu 0.2 with mu 0.8: sum |F_t| = 0.2 sum |F_n| within 0.2 % */
    gf_scene p = free_scene(2, 40.0, 1.0, 1.0);
    p.kt = 2.0 / 7.0 * 1e5; p.gamma_t = 31.7; p.mu = 0.8; p.settle_mu = 0.2; p.settle_time = 1.0;
    solver u = make(&p);
    float px[2] = { 10.0f, 11.002f }, py[2] = { 20.0f, 20.0f }, pvx[2] = { 0.5f, -0.5f }, pvy[2] = { 5.0f, -5.0f };
    float pd[2] = { 1.0f, 1.0f };
    ck_assert_int_eq(gf_dem_set_particles(u.d, (&(gf_dem_particles_desc){ .n = 2, .x = px, .y = py, .vx = pvx,
            .vy = pvy, .d = pd, .max_overlap = 0.0f }), NULL), GF_OK);
    double ft_sum = 0.0, fn_sum = 0.0;
    for (long k = 0; k < gf_scene_settle_steps(&p); ++k) {
        ck_assert_int_eq(gf_dem_step(u.d, 1), GF_OK);
        gf_dem_view q = gf_dem_get_view(u.d);
        const int ia = q.slot[0], ib = q.slot[1];
        const double dx = (double)q.x[ia] - q.x[ib], dy = (double)q.y[ia] - q.y[ib], r = sqrt(dx * dx + dy * dy);
        const double fn = (q.fx[ia] * dx + q.fy[ia] * dy) / r, ft = (-q.fx[ia] * dy + q.fy[ia] * dx) / r;
        if (fabs(fn) < 0.05 * p.kn * 1e-3) continue;   /* out of contact, or its first and last steps */
        ft_sum += fabs(ft);
        fn_sum += fabs(fn);
    }
    ck_assert(fn_sum > 0.0);
    ck_assert_msg(fabs(ft_sum / (0.2 * fn_sum) - 1.0) < 0.002, "pair contact while settling: sum |F_t| / sum |F_n| = %g, "
                  "expected settle_mu 0.2 (mu is 0.8)", ft_sum / fn_sum);
    free(u.buf);

    /* settle_mu = mu is the default: the same bits (the smoke bed, 20000
     * steps of settling) */
    gf_scene b = gf_scene_defaults();
    b.settle_time = 20000 * b.dt;
    uint64_t h[2];
    for (int q = 0; q < 2; ++q) {
        gf_scene c = b;
        c.settle_mu = q == 0 ? -1.0 : c.mu;
        solver w2 = make(&c);
        ck_assert_int_eq(gf_dem_place_lattice(w2.d), GF_OK);
        ck_assert_int_eq(gf_dem_step(w2.d, 20000), GF_OK);
        h[q] = particle_hash(w2.d, 0);
        free(w2.buf);
    }
    ck_assert_msg(h[0] == h[1], "settle_mu = mu changed the bits");
}
END_TEST

/* The rain (placement = rain): every disk inside the container and above
 * the floor, no two overlapping, diameters within the scene's range, at
 * rest; the same seed gives the same column and another seed another; the
 * column's packing fraction (disk area over width times the top of the
 * highest disk) within [0.8, 1.0] of rain_fraction; a lid below the column
 * refused. */
START_TEST(test_rain_placement)
{
    const double fr[2] = { 0.2, 0.45 };
    for (int q = 0; q < 2; ++q) {
        gf_scene s = gf_scene_defaults();
        s.count = 600;
        s.width = 25.0;
        s.placement = GF_SCENE_PLACE_RAIN;
        s.rain_fraction = fr[q];
        solver v = make(&s);
        ck_assert_int_eq(gf_dem_place_rain(v.d), GF_OK);
        ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_ERR_ARG);   /* not this scene's placement */
        gf_dem_view w = gf_dem_get_view(v.d);
        double area = 0.0, top = 0.0;
        for (int p = 0; p < w.n; ++p) {
            const int i = w.slot[p];
            const double r = gf_dem_view_r(&w, i);
            ck_assert(2.0 * r >= s.diameter_min - 1e-6 && 2.0 * r <= s.diameter_max + 1e-6);
            ck_assert_msg(w.x[i] >= r - 1e-6 && w.x[i] <= s.width - r + 1e-6 && w.y[i] >= r - 1e-6,
                          "disk %d at (%g, %g), r %g, outside the container", p, w.x[i], w.y[i], r);
            ck_assert(w.vx[i] == 0.0f && w.vy[i] == 0.0f);
            for (int o = 0; o < p; ++o) {
                const int j = w.slot[o];
                const double dx = (double)w.x[i] - w.x[j], dy = (double)w.y[i] - w.y[j];
                const double rr = r + gf_dem_view_r(&w, j);
                ck_assert_msg(dx * dx + dy * dy >= rr * rr * (1.0 - 1e-6), "disks %d and %d overlap", p, o);
            }
            area += PI * r * r;
            if (w.y[i] + r > top) top = w.y[i] + r;
        }
        const double phi = area / (s.width * top);
        ck_assert_msg(phi >= 0.8 * fr[q] && phi <= fr[q], "rain_fraction %g: the column is at %g", fr[q], phi);
        const uint64_t h = particle_hash(v.d, 0);
        ck_assert_int_eq(gf_dem_place_rain(v.d), GF_OK);
        ck_assert(particle_hash(v.d, 0) == h);
        free(v.buf);
        s.seed += 1;
        v = make(&s);
        ck_assert_int_eq(gf_dem_place_rain(v.d), GF_OK);
        ck_assert(particle_hash(v.d, 0) != h);
        free(v.buf);
        s.height = 0.5 * top;
        v = make(&s);
        ck_assert_int_eq(gf_dem_place_rain(v.d), GF_ERR_ARG);
        free(v.buf);
    }
}
END_TEST

/* The friction coefficient, independently of the rolling end state: an
 * oblique impact whose tangential slip is large enough to last the whole
 * contact (relative tangential speed 10 against the 3 mu (1 + e) v_n that
 * rolling contact would need for disks, I = m r^2 / 2: 2.7 at mu 0.5, 4.3
 * at 0.8) slides at every step, so the tangential force is mu |F_n| at
 * every step of the contact. Taken from the force on the disk step by step,
 * split along the line of centres as it turns (the slip turns it by 0.07
 * over the contact): sum |F_t| = mu sum |F_n| within 0.2 % (the first and
 * last steps of the contact, where the force is small, aside), and the
 * forces are the ones applied: their sum times dt is the momentum change
 * within 1e-4. Both the pair law (contact.c), a pair of equal disks, and
 * the wall law (integrate.c), a disk striking the floor. The rolling state
 * (test_slide_to_roll) does not depend on mu. */
START_TEST(test_sliding_impulse_mu)
{
    const double mus[3] = { 0.5, 0.2, 0.8 };
    for (int q = 0; q < 3; ++q) {
        for (int wall = 0; wall < 2; ++wall) {
            gf_scene s = free_scene(wall ? 1 : 2, 40.0, 1.0, 1.0);
            s.kn = 1e5; s.gamma_n = 63.4; s.dt = 1.4e-4;
            s.mu = mus[q]; s.kt = 2.0 / 7.0 * 1e5; s.gamma_t = 31.7;
            solver v = make(&s);
            float x[2] = { 10.0f, 11.002f }, y[2] = { 20.0f, 20.0f };
            float vx[2] = { 0.5f, -0.5f }, vy[2] = { 5.0f, -5.0f }, d[2] = { 1.0f, 1.0f };
            if (wall) { x[0] = 10.0f; y[0] = 0.502f; vx[0] = 10.0f; vy[0] = -1.0f; }
            ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = wall ? 1 : 2, .x = x, .y = y,
                    .vx = vx, .vy = vy, .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
            gf_dem_view w = gf_dem_get_view(v.d);
            const int a = w.slot[0];
            const double m = gf_dem_view_m(&w, a), u0 = w.vx[a], w0 = w.vy[a];
            double ft_sum = 0.0, fn_sum = 0.0, px = 0.0, py = 0.0;
            int touching = 0, done = 0, steps = 0;
            for (int k = 0; k < 20000 && !done; ++k) {
                ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
                w = gf_dem_get_view(v.d);
                /* the normal: along the line of centres (pair), +y (floor) */
                double nx = 0.0, ny = 1.0;
                if (!wall) {
                    const int b = w.slot[1];
                    const double dx = (double)w.x[a] - w.x[b], dy = (double)w.y[a] - w.y[b], r = sqrt(dx * dx + dy * dy);
                    nx = dx / r; ny = dy / r;
                }
                const double fn = w.fx[a] * nx + w.fy[a] * ny, ft = -w.fx[a] * ny + w.fy[a] * nx;
                px += w.fx[a] * s.dt;
                py += w.fy[a] * s.dt;
                if (fn == 0.0 && ft == 0.0) { done = touching; continue; }
                touching = 1;
                ++steps;
                if (fabs(fn) < 0.05 * s.kn * 1e-3) continue;   /* the first and last steps */
                ft_sum += fabs(ft);
                fn_sum += fabs(fn);
            }
            ck_assert(done && steps > 20);
            w = gf_dem_get_view(v.d);
            ck_assert_msg(fabs(m * (w.vx[a] - u0) - px) < 1e-4 * m * 10.0 && fabs(m * (w.vy[a] - w0) - py) < 1e-4 * m * 10.0,
                          "mu %g %s: momentum change (%g, %g), forces times dt (%g, %g)", mus[q],
                          wall ? "floor" : "pair", m * (w.vx[a] - u0), m * (w.vy[a] - w0), px, py);
            ck_assert_msg(fabs(ft_sum / (mus[q] * fn_sum) - 1.0) < 0.002,
                          "mu %g %s: sum |F_t| %g, mu sum |F_n| %g (ratio %g)", mus[q], wall ? "floor" : "pair",
                          ft_sum, mus[q] * fn_sum, ft_sum / (mus[q] * fn_sum));
            free(v.buf);
        }
    }
}
END_TEST

/* The tangential spring and its damping: a disk resting on the floor and
 * nudged sideways (v0 = 0.002: the spring force stays below mu m g, it
 * sticks) rocks on its contact spring. The slip velocity u = v + w r obeys
 * u'' = -(3 kt / m) u - 3 gamma_t u' (the force -(kt xi + m gamma_t u)
 * acts on both the translation, 1/m, and the spin, r^2 / I = 2 / m), so it
 * rings at w0 = sqrt(3 kt / m) with damping ratio z = 3 gamma_t / (2 w0).
 * Measured from the zero crossings of u (the period, within 0.3 %) and
 * from the ratio of successive peaks (the log decrement 2 pi z / sqrt(1 -
 * z^2), within 3 %); without damping the peaks stay within 1 %. */
START_TEST(test_tangential_ringing)
{
    const double gts[2] = { 0.0, 15.0 };
    for (int q = 0; q < 2; ++q) {
        gf_scene s = gf_scene_defaults();
        s.count = 1;
        s.placement = GF_SCENE_PLACE_FILE;
        s.diameter_min = s.diameter_max = 1.0;
        s.drive = GF_SCENE_DRIVE_NONE;
        s.gamma_t = gts[q];
        s.settle_time = 0.0;
        solver v = make(&s);
        float x = 5.0f, y = (float)(0.5 - 1.0 / s.kn), vx = 0.002f, vy = 0.0f, d = 1.0f;
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
                .vy = &vy, .d = &d, .max_overlap = 0.01f }), NULL), GF_OK);
        const double m = 1.0, w0 = sqrt(3.0 * s.kt / m), z = 3.0 * s.gamma_t / (2.0 * w0);
        double prev = 0.0, t_first = -1.0, t_last = -1.0, peak = 0.0, peaks[8];
        int crossings = 0, npk = 0;
        for (long k = 1; k <= 40000 && crossings < 9; ++k) {
            ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
            gf_dem_view w = gf_dem_get_view(v.d);
            const double u = w.vx[0] + w.w[0] * 0.5;
            if (k > 1 && ((prev > 0.0 && u <= 0.0) || (prev < 0.0 && u >= 0.0))) {
                const double t = s.dt * ((double)k - 1.0 + prev / (prev - u));
                if (crossings == 0) t_first = t;
                t_last = t;
                if (crossings > 0 && npk < 8) peaks[npk++] = peak;
                crossings++;
                peak = 0.0;
            }
            peak = fmax(peak, fabs(u));
            prev = u;
        }
        ck_assert_int_eq(crossings, 9);
        const double period = 2.0 * (t_last - t_first) / 8.0, want = 2.0 * PI / (w0 * sqrt(1.0 - z * z));
        ck_assert_msg(fabs(period / want - 1.0) < 0.003, "gamma_t %g: period %g, expected 2 pi / w_d = %g", gts[q],
                      period, want);
        /* peaks of |u| half a period apart: each the last by exp(-pi z / sqrt(1 - z^2)) */
        const double dec = log(peaks[1] / peaks[npk - 1]) / (npk - 2), want_dec = PI * z / sqrt(1.0 - z * z);
        if (q == 0)
            ck_assert_msg(fabs(dec) < 0.01, "undamped: peaks fall by %g a half period", dec);
        else
            ck_assert_msg(fabs(dec / want_dec - 1.0) < 0.03, "gamma_t %g: decrement %g a half period, expected %g",
                          gts[q], dec, want_dec);
        free(v.buf);
    }
}
END_TEST

/* The drive as a disk feels it: disks held by the moving walls follow the
 * wall offset A (1 - cos(2 pi t / T)) with A = Gamma g (T / 2 pi)^2,
 * computed here from the scene's Gamma and T. Sideways: three disks of
 * diameter 1 side by side between the side walls of a box 2.996 wide, on a
 * frictionless floor (their mean position); vertical: one disk resting on
 * the floor at Gamma 0.5 < 1, so it never leaves it. The displacement from
 * the rest position is asserted within 1e-3 A + 2e-5 (the contacts'
 * compression changes with the load: m a / kn < 3e-5) over one period,
 * every 50 steps, and the velocity within 1.5 % of the peak wall speed (the
 * drive starts at its full acceleration and rings the contact springs:
 * measured 0.2 % vertical, 0.6 % for the chain of three): a wrong
 * amplitude, period or phase (sin for 1 - cos) fails by 30 % and more. */
START_TEST(test_drive_followed)
{
    for (int mode = 0; mode < 2; ++mode) {
        gf_scene s = gf_scene_defaults();
        const int n = mode ? 3 : 1;
        s.count = n;
        s.placement = GF_SCENE_PLACE_FILE;
        s.diameter_min = s.diameter_max = 1.0;
        s.drive = mode ? GF_SCENE_DRIVE_HORIZONTAL : GF_SCENE_DRIVE_VERTICAL;
        s.gamma = mode ? 3.0 : 0.5;
        s.period = mode ? 3.5 : 7.0;
        s.width = mode ? 2.996 : 10.0;
        s.settle_time = 1.0;
        if (mode) { s.mu = 0.0; s.kt = 0.0; s.gamma_t = 0.0; }   /* sideways: a frictionless floor */
        solver v = make(&s);
        const float yr = (float)(0.5 - 1.0 / s.kn);
        float x[3] = { mode ? 0.499f : 5.0f, 1.498f, 2.497f }, y[3] = { yr, yr, yr }, z[3] = { 0, 0, 0 };
        float d[3] = { 1, 1, 1 };
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = z, .vy = z,
                .d = d, .max_overlap = 0.01f }), NULL), GF_OK);
        ck_assert_int_eq(gf_dem_step(v.d, gf_scene_settle_steps(&s)), GF_OK);
        const double om = 2.0 * PI / s.period, A = s.gamma * s.g / (om * om);
        double rest = 0.0;
        gf_dem_view w = gf_dem_get_view(v.d);
        for (int i = 0; i < n; ++i) rest += (mode ? w.x[i] : w.y[i]) / n;
        const long per = gf_scene_cycle_steps(&s);
        double worst = 0.0, worst_v = 0.0;
        for (long k = 50; k <= per; k += 50) {
            ck_assert_int_eq(gf_dem_step(v.d, 50), GF_OK);
            w = gf_dem_get_view(v.d);
            const double t = k * s.dt, off = A * (1.0 - cos(om * t)), vel = A * om * sin(om * t);
            double got = -rest, gv = 0.0;
            for (int i = 0; i < n; ++i) {
                got += (mode ? w.x[i] : w.y[i]) / n;
                gv += (mode ? w.vx[i] : w.vy[i]) / n;
            }
            worst = fmax(worst, fabs(got - off));
            worst_v = fmax(worst_v, fabs(gv - vel));
        }
        ck_assert_msg(worst < 1e-3 * A + 2e-5, "%s drive: the disk is %g off A (1 - cos w t), A = %g",
                      mode ? "sideways" : "vertical", worst, A);
        ck_assert_msg(worst_v < 0.015 * A * om, "%s drive: velocity %g off A w sin w t, A w = %g",
                      mode ? "sideways" : "vertical", worst_v, A * om);
        free(v.buf);
    }
}
END_TEST

/* The wall's velocity in the contact law: a disk meeting a wall that moves
 * towards it at u leaves at u + e (u - v_in) (restitution relative to the
 * wall, e of the wall contact, m_eff = m). The wall moves at its peak speed
 * u = A w = 1 when they meet (t = T/4: the wall's acceleration is 0 there
 * and changes by A w^3 t_c = 6e-3 of u over the contact, symmetrically).
 * The left wall under sideways drive (gravity along the wall, the floor
 * frictionless), the disk coming at v_in = -0.5; the floor under vertical
 * drive, the disk falling from v = -0.5 to v_in = -0.5 - g T/4 and losing
 * g t_c more while in contact. The velocity is read at the step the
 * contact ends. Asserted within 0.5 %: a law that left the wall's velocity
 * out of the damping term rebounds 1.6 % slower, one with twice the
 * wall's velocity 2.7 % faster. */
START_TEST(test_moving_wall_rebound)
{
    for (int mode = 0; mode < 2; ++mode) {
        gf_scene s = free_scene(1, 40.0, 1.0, 1.0);
        s.kn = 1e5; s.gamma_n = 63.4; s.dt = 1.4e-4;
        s.drive = mode ? GF_SCENE_DRIVE_HORIZONTAL : GF_SCENE_DRIVE_VERTICAL;
        s.period = 7.0;
        s.g = 1.0;
        const double om = 2.0 * PI / s.period, A = 1.0 / om;   /* peak wall speed 1 */
        s.gamma = A * om * om / s.g;
        s.settle_time = 0.0;
        solver v = make(&s);
        /* the wall is at A (1 - cos(pi / 2)) = A at T/4: the disk starts
         * where it reaches the wall then */
        const double meet = 0.25 * s.period, fall = mode ? 0.0 : 0.5 * s.g * meet * meet;
        const double at = A + 0.5 + 0.5 * meet + fall + 1e-3;
        float x = mode ? (float)at : 20.0f, y = mode ? (float)(0.5 - 1.0 / s.kn) : (float)at, d = 1.0f;
        float vx = mode ? -0.5f : 0.0f, vy = mode ? 0.0f : -0.5f;
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
                .vy = &vy, .d = &d, .max_overlap = 0.01f }), NULL), GF_OK);
        gf_dem_view w = gf_dem_get_view(v.d);
        const double m = gf_dem_view_m(&w, 0), e = gf_dem_contact_restitution(s.kn, s.gamma_n, m, 0.0);
        const double tc = gf_dem_contact_time(s.kn, s.gamma_n, m, 0.0);
        ck_assert_int_eq(gf_dem_step(v.d, lround((meet - 20.0 * tc) / s.dt)), GF_OK);
        int in = 0, out = 0;
        for (int k = 0; k < 100000 && !out; ++k) {   /* to the step the contact ends */
            ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
            w = gf_dem_get_view(v.d);
            const gf_dem_stats st = gf_dem_get_stats(v.d);
            const double gap = mode ? w.x[0] - st.wall_x - 0.5 : w.y[0] - st.wall_y - 0.5;
            if (gap < 0.0) in = 1;
            else out = in;
        }
        ck_assert(out);
        const double vin = mode ? -0.5 : -0.5 - s.g * meet, got = mode ? w.vx[0] : w.vy[0];
        const double want = 1.0 + e * (1.0 - vin) - (mode ? 0.0 : s.g * tc);
        ck_assert_msg(fabs(got / want - 1.0) < 0.005, "%s wall: rebound %g, expected u + e (u - v) = %g",
                      mode ? "left" : "floor", got, want);
        free(v.buf);
    }
}
END_TEST

/* Only the driven walls move: under horizontal shaking a disk resting on the
 * floor, away from the side walls, feels no drag (the floor is at rest). */
START_TEST(test_static_walls_stay_static)
{
    gf_scene s = gf_scene_defaults();
    s.count = 1;
    s.placement = GF_SCENE_PLACE_FILE;
    s.width = 30.0;
    s.drive = GF_SCENE_DRIVE_HORIZONTAL;
    s.gamma = 9.0; s.period = 3.5;
    s.settle_time = 0.0;
    solver v = make(&s);
    float x = 15.0f, d = 1.0f, z = 0.0f, y = (float)(0.5 - 1.0 / s.kn);
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &z, .vy = &z,
            .d = &d, .max_overlap = 0.01f }), NULL), GF_OK);
    ck_assert_int_eq(gf_dem_step(v.d, gf_scene_cycle_steps(&s) / 2), GF_OK);
    gf_dem_view w = gf_dem_get_view(v.d);
    gf_dem_stats st = gf_dem_get_stats(v.d);
    ck_assert_msg(st.wall_x > 1.0, "side walls did not move: offset %g", st.wall_x);
    ck_assert_msg(fabsf(w.vx[0]) < 1e-5f && fabsf(w.w[0]) < 1e-5f, "disk dragged: vx %g w %g", w.vx[0], w.w[0]);
    free(v.buf);
}
END_TEST

/* Cell of a position, clamped into the grid as the solver does. */
static int cell_of(const gf_dem *d, float x, float y)
{
    float fx = (x - d->grid_x0) * d->cell_inv, fy = (y - d->grid_y0) * d->cell_inv;
    int cx = fx < 0 ? 0 : (fx > d->ncx - 1 ? d->ncx - 1 : (int)fx);
    int cy = fy < 0 ? 0 : (fy > d->ncy - 1 ? d->ncy - 1 : (int)fy);
    return cy * d->ncx + cx;
}

/* The neighbour list built through the cell list equals an O(N^2) search. */
START_TEST(test_cells_vs_brute_force)
{
    for (int trial = 0; trial < 6; ++trial) {
        gf_scene s = gf_scene_defaults();
        s.count = 400;
        s.diameter_min = 0.5; s.diameter_max = 1.5;
        s.placement = GF_SCENE_PLACE_FILE;
        s.width = 20.0; s.height = trial % 2 ? 0.0 : 30.0;
        s.skin = trial < 3 ? 0.2 : 0.5;
        s.neighbors = 40;   /* random, overlapping configurations are crowded */
        solver v = make(&s);
        float x[400], y[400], z[400], d[400];
        unsigned seed = 99u + (unsigned)trial;
        for (int i = 0; i < 400; ++i) {
            seed = seed * 1664525u + 1013904223u; d[i] = 0.5f + (float)(seed >> 8) / 16777216.0f;
            seed = seed * 1664525u + 1013904223u; x[i] = 0.75f + 18.5f * (float)(seed >> 8) / 16777216.0f;
            seed = seed * 1664525u + 1013904223u;
            /* open-top trials put particles far above the planned grid too */
            y[i] = 0.75f + (trial % 2 ? 200.0f : 28.5f) * (float)(seed >> 8) / 16777216.0f;
            z[i] = 0.0f;
        }
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 400, .x = x, .y = y, .vx = z,
                .vy = z, .d = d, .max_overlap = 10.0f }), NULL), GF_OK);
        ck_assert_int_eq(gf_dem_step(v.d, 0), GF_OK); /* builds the list for the first forces */
        const gf_dem *dm = v.d;
        const gf_pairs *P = &dm->pairs[dm->cur];
        int listed = 0, expected = 0;
        static unsigned char in_list[400][400];
        memset(in_list, 0, sizeof in_list);
        for (int p = 0; p < dm->npairs; ++p) {
            ck_assert_int_lt(P->i[p], P->j[p]);
            int a = dm->id[P->i[p]], b = dm->id[P->j[p]];   /* slots -> the particles we placed */
            if (a > b) { int t = a; a = b; b = t; }
            ck_assert_int_eq(in_list[a][b], 0); /* no duplicates */
            in_list[a][b] = 1;
            listed++;
        }
        /* the slots are in cell order: cells never decrease along the slots */
        for (int k = 1; k < 400; ++k) {
            int ca = cell_of(dm, dm->x[k - 1], dm->y[k - 1]), cb = cell_of(dm, dm->x[k], dm->y[k]);
            ck_assert_int_le(ca, cb);
        }
        for (int i = 0; i < 400; ++i)
            for (int j = i + 1; j < 400; ++j) {
                float dx = x[i] - x[j], dy = y[i] - y[j], cut = 0.5f * (d[i] + d[j]) + (float)s.skin;
                int near = dx * dx + dy * dy < cut * cut;
                expected += near;
                ck_assert_msg(near == in_list[i][j], "pair %d %d: brute force %d, cell list %d", i, j, near,
                              in_list[i][j]);
            }
        ck_assert_int_eq(listed, expected);
        ck_assert_int_gt(expected, 100);
        free(v.buf);
        if (trial % 2 == 0) {
            /* the dense crowd with room for only 4 pairs a particle: a status, not a crash */
            s.neighbors = 4;
            v = make(&s);
            ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 400, .x = x, .y = y, .vx = z,
                    .vy = z, .d = d, .max_overlap = 10.0f }), NULL), GF_ERR_CAPACITY);
            free(v.buf);
        }
    }
}
END_TEST

/* The renumbering at a rebuild carries every tangential spring to its pair:
 * seen from the lower particle number, the spring after the rebuild equals
 * the one before, bit for bit, including pairs whose slot order flipped. */
START_TEST(test_history_follows_renumbering)
{
    gf_scene s = gf_scene_defaults();
    s.count = 600; s.width = 25.0; s.settle_time = 0.3;
    solver v = make(&s);
    gf_dem *d = v.d;
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    const int n = s.count;
    float *hx = calloc((size_t)n * n, sizeof(float)), *hy = calloc((size_t)n * n, sizeof(float));
    unsigned char *had = calloc((size_t)n * n, 1);
    int32_t *slot_before = malloc(sizeof(int32_t) * (size_t)n);
    ck_assert(hx && hy && had && slot_before);
    long flipped = 0, moved = 0, carried = 0;
    ck_assert_int_eq(gf_dem_step(d, 20000), GF_OK);   /* a settled, then shaken bed */
    for (int round = 0; round < 60; ++round) {
        ck_assert_int_eq(gf_dem_step(d, 97), GF_OK);
        const gf_pairs *P = &d->pairs[d->cur];
        memcpy(slot_before, d->slot, sizeof(int32_t) * (size_t)n);
        memset(had, 0, (size_t)n * n);
        for (int p = 0; p < d->npairs; ++p) {       /* springs seen from the lower particle number */
            int a = d->id[P->i[p]], b = d->id[P->j[p]];
            float sg = a < b ? 1.0f : -1.0f;
            size_t key = a < b ? (size_t)a * n + b : (size_t)b * n + a;
            hx[key] = sg * P->hx[p];
            hy[key] = sg * P->hy[p];
            had[key] = 1;
        }
        ck_assert_int_eq(gf_dem_rebuild(d, 1), GF_OK);
        P = &d->pairs[d->cur];
        for (int k = 0; k < n; ++k) moved += d->slot[k] != slot_before[k];
        for (int p = 0; p < d->npairs; ++p) {
            int a = d->id[P->i[p]], b = d->id[P->j[p]];   /* P->i < P->j: slot order now */
            float sg = a < b ? 1.0f : -1.0f;
            size_t key = a < b ? (size_t)a * n + b : (size_t)b * n + a;
            float ex = had[key] ? hx[key] : 0.0f, ey = had[key] ? hy[key] : 0.0f;
            ck_assert_msg(sg * P->hx[p] == ex && sg * P->hy[p] == ey,
                          "round %d: spring of %d-%d (%g, %g) became (%g, %g)", round, a, b, ex, ey,
                          sg * P->hx[p], sg * P->hy[p]);
            if (had[key] && (ex != 0.0f || ey != 0.0f)) {
                carried++;
                flipped += slot_before[a] > slot_before[b];  /* a came after b before the rebuild */
            }
        }
    }
    /* the test must have seen renumbering and flips of loaded springs */
    ck_assert_msg(moved > 1000 && carried > 5000 && flipped > 20, "moved %ld, carried %ld, flipped %ld", moved,
                  carried, flipped);
    free(hx); free(hy); free(had); free(slot_before); free(v.buf);
}
END_TEST

/* The settled reference bed, undriven, comes to rest with small overlaps:
 * kinetic energy falls by four orders of magnitude from the fall, stays below
 * 1e-4 m g d per particle, and the centre of mass stops sinking. */
START_TEST(test_settled_bed_rests)
{
    gf_scene s = gf_scene_defaults();
    s.count = 2000; s.width = 50.0;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.seed = 12345;
    solver v = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    double peak = 0.0;
    for (int k = 0; k < 20; ++k) {             /* 14 time units: the bed falls and settles */
        ck_assert_int_eq(gf_dem_step(v.d, 5000), GF_OK);
        double ke = gf_dem_get_stats(v.d).ke / s.count;
        if (ke > peak) peak = ke;
    }
    double y1 = gf_dem_get_stats(v.d).com_y;
    gf_dem_reset_max_overlap(v.d);
    ck_assert_int_eq(gf_dem_step(v.d, 50000), GF_OK);
    gf_dem_stats st = gf_dem_get_stats(v.d);
    double ke = st.ke / s.count;
    ck_assert_msg(ke < 1e-4 * peak && ke < 1e-4, "bed not at rest: KE per particle %g (peak %g)", ke, peak);
    ck_assert_msg(fabs(st.com_y - y1) < 0.005, "centre of mass still moving: %g -> %g", y1, st.com_y);
    ck_assert_msg(st.max_overlap < 0.01, "max overlap %g of d", st.max_overlap);
    free(v.buf);
}
END_TEST

/* What the bed's contacts do at the state a step leaves (x_{n+1},
 * v_{n+1/2}: what the next force evaluation reads): pairs in contact, of
 * them those whose trial tangential force exceeds mu |F_n| (they slide at
 * that evaluation; the contact law redone in double from the pair's spring),
 * and disks that touch another disk or a wall. */
typedef struct bed_counts { int contacts, sliding, touched; } bed_counts;

static bed_counts count_bed(const gf_dem *d)
{
    const gf_pairs *P = &d->pairs[d->cur];
    unsigned char *t = calloc((size_t)d->n, 1);
    ck_assert_ptr_nonnull(t);
    bed_counts c = { 0, 0, 0 };
    for (int p = 0; p < d->npairs; ++p) {
        const int i = P->i[p], j = P->j[p];
        const double ri = d->mono ? d->mono_r : P->ri[p], rj = d->mono ? d->mono_r : P->rj[p];
        const double meff = d->mono ? d->mono_meff : P->meff[p];
        const double dx = (double)d->x[i] - d->x[j], dy = (double)d->y[i] - d->y[j];
        const double rsq = dx * dx + dy * dy, R = ri + rj;
        if (rsq >= R * R) continue;
        c.contacts++;
        t[i] = t[j] = 1;
        if (!P->hx) continue;
        const double r = sqrt(rsq), vx = (double)d->vx[i] - d->vx[j], vy = (double)d->vy[i] - d->vy[j];
        const double vn = (vx * dx + vy * dy) / rsq, fn = d->kn * (R - r) - meff * d->gn * vn * r;
        double vtx = vx - dx * vn, vty = vy - dy * vn;
        if (d->w) {
            const double wr = (ri * d->w[i] + rj * d->w[j]) / r;
            vtx += dy * wr;
            vty -= dx * wr;
        }
        double hx = P->hx[p] + vtx * d->dt, hy = P->hy[p] + vty * d->dt;
        const double along = (hx * dx + hy * dy) / rsq;
        hx -= along * dx;
        hy -= along * dy;
        const double f1 = d->kt * hx + meff * d->gt * vtx, f2 = d->kt * hy + meff * d->gt * vty;
        c.sliding += sqrt(f1 * f1 + f2 * f2) > d->mu * fabs(fn);
    }
    const gf_wall_state ws = gf_dem_walls_at(d, d->step);
    const gf_dem_view v = gf_dem_get_view(d);
    for (int k = 0; k < d->n; ++k) {
        const float r = gf_dem_view_r(&v, k);
        t[k] |= d->y[k] - ws.floor_y < r || d->x[k] - ws.left_x < r || ws.right_x - d->x[k] < r;
        c.touched += t[k];
    }
    free(t);
    return c;
}

/* Steps to step @p to in calls of @p chunk steps (the last one shorter). */
static void step_to(gf_dem *d, long to, long chunk)
{
    for (long k = gf_dem_get_stats(d).step; k < to; k += chunk)
        ck_assert_int_eq(gf_dem_step(d, to - k < chunk ? to - k : chunk), GF_OK);
}

/* The contacts of the dense bed over its driven cycle, sampled every 500
 * steps from the end of settling to @p end: asserted to be a bed where most
 * disks touch and many contacts slide, and printed (the test log). */
static void assert_dense_driven(gf_dem *d, long end, const char *what)
{
    const int n = d->n;
    const bed_counts at_rest = count_bed(d);
    long contacts = 0, sliding = 0, touched = 0, k = 0;
    int fewest = n * 10;
    for (long at = gf_dem_get_stats(d).step; at < end;) {
        const long m = end - at < 500 ? end - at : 500;
        ck_assert_int_eq(gf_dem_step(d, m), GF_OK);
        at += m;
        const bed_counts c = count_bed(d);
        contacts += c.contacts; sliding += c.sliding; touched += c.touched; ++k;
        fewest = c.contacts < fewest ? c.contacts : fewest;
    }
    printf("%s: settled %d contacts (%.2f a disk), %d of %d disks touching, %d sliding; driven cycle (%ld samples): "
           "%.1f contacts, %.1f sliding, %.1f disks touching on average, fewest contacts %d\n",
           what, at_rest.contacts, 2.0 * at_rest.contacts / n, at_rest.touched, n, at_rest.sliding, k,
           (double)contacts / k, (double)sliding / k, (double)touched / k, fewest);
    fflush(stdout);
    /* settled: a jammed packing of disks has 3-4 contacts a disk less its
     * rattlers; asked for at least 2.2 and 75 % touching (measured: 2.45
     * to 3.1, 82 to 99 %) */
    ck_assert_msg(at_rest.contacts >= 1.1 * n && at_rest.touched >= 0.75 * n, "%s: not a settled bed", what);
    /* driven: most disks touch at every sample, and a tenth of the contacts
     * slide on average (without friction: nothing slides) */
    ck_assert_msg(fewest >= n / 4 && touched >= 0.6 * n * k, "%s: not a bed in contact while driven", what);
    if (d->mu > 0.0f) ck_assert_msg(sliding >= contacts / 10, "%s: %ld of %ld contacts slide", what, sliding, contacts);
}

/* Same scene, same seed, same build: same bits; two instances do not
 * interfere. On the dense bed (tests/test_bed.h): settled, then one cycle
 * of sideways shaking. */
START_TEST(test_determinism)
{
    gf_scene s = dense_bed_scene();
    gf_scene s2 = s;
    s2.seed = 8;
    const long settle = gf_scene_settle_steps(&s), end = dense_bed_steps(&s);
    solver a = make(&s), b = make(&s), c = make(&s2);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(b.d), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(c.d), GF_OK);
    for (long k = 0; k < settle; k += 10000) {   /* interleaved, in different chunkings */
        const long to = k + 10000 < settle ? k + 10000 : settle;
        step_to(a.d, to, 1000);
        step_to(c.d, to, 700);
        step_to(b.d, to, 250);
    }
    assert_dense_driven(a.d, end, "determinism");
    step_to(b.d, end, 333);
    step_to(c.d, end, 5000);
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(b.d, 0));
    ck_assert_uint_ne(particle_hash(a.d, 0), particle_hash(c.d, 0));
    /* Golden hash of this run. The wide-float layer gives the same bits for
     * every SIMD level; a deliberate change of the physics or of the
     * operation order updates this value. */
    uint64_t h = particle_hash(a.d, 0);
    ck_assert_msg(h == GF_TEST_GOLDEN_HASH, "state hash 0x%016llxull differs from the golden 0x%016llxull",
                  (unsigned long long)h, (unsigned long long)GF_TEST_GOLDEN_HASH);
    free(a.buf); free(b.buf); free(c.buf);
}
END_TEST

/* The kernel variants on every SIMD level: the dense bed as monodisperse
 * with friction, polydisperse without and monodisperse without, to the end
 * of its driven cycle; the hashes must be the same on every level (inlined
 * variants there, one function with flags on the portable body). Goldens
 * as for test_determinism; each variant is checked against the general
 * kernel in its own test. */
#ifndef GF_TEST_GOLDEN_VARIANTS
#define GF_TEST_GOLDEN_VARIANTS { 0, 0, 0 }
#endif
START_TEST(test_determinism_variants)
{
    static const uint64_t golden[3] = GF_TEST_GOLDEN_VARIANTS;
    static const char *const names[3] = { "monodisperse", "frictionless", "monodisperse frictionless" };
    for (int v = 0; v < 3; ++v) {
        gf_scene s = dense_bed_scene();
        if (v != 1) s.diameter_min = s.diameter_max = 1.0;
        if (v != 0) { s.mu = 0.0; s.kt = 0.0; s.gamma_t = 0.0; }
        /* a build without friction or polydispersity runs the variants it
         * can hold (dense_bed_scene has already made the scene fit the build:
         * decide by the variant, not by the scene) */
        if ((!GF_HAVE_FRICTION || !GF_HAVE_ROTATION) && v == 0) continue;
        if (!GF_HAVE_POLYDISPERSE && v == 1) continue;
        solver a = make(&s);
        ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
        step_to(a.d, gf_scene_settle_steps(&s), 10000);
        assert_dense_driven(a.d, dense_bed_steps(&s), names[v]);
        uint64_t h = particle_hash(a.d, 0);
        ck_assert_msg(h == golden[v], "variant %d: state hash 0x%016llxull differs from the golden 0x%016llxull", v,
                      (unsigned long long)h, (unsigned long long)golden[v]);
        free(a.buf);
    }
}
END_TEST

/* Whether this build runs teams on threads (TEAM, builders.h, from meson's
 * GF_TEST_THREADS): gf_dem_step_threads must take two workers where it does
 * and refuse them with GF_ERR_ARG where it does not; the tests of the
 * threads skip themselves there. */
static int threads_built(void)
{
    gf_scene s = gf_scene_defaults();
    s.count = 50;
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    const gf_status st = gf_dem_step_threads(a.d, 1, 2);
    ck_assert_int_eq(st, TEAM == 2 ? GF_OK : GF_ERR_ARG);
    free(a.buf);
    if (st != GF_OK) printf("this build runs no threads: the test of two workers on threads is skipped\n");
    return st == GF_OK;
}

/* What a team's layout keeps apart so that no worker reads what another
 * writes in the same step (neighbor.c, lay_out; dem.c, layout), on a
 * settled bed of 1200 disks laid out for 2 and 3 workers:
 *  - every incidence slot past a particle's count (the pass loads them for
 *    all lanes of a chunk and masks them off) names the first entry of its
 *    own worker's segment, and every slot within the count an entry of
 *    that segment;
 *  - in a build with threads (gf_dem_step_threads takes a team), the
 *    arrays a step touches start at least a page (GF_DEM_GAP) after the end
 *    of the array before them, so that no prefetch past one array's end
 *    (the last band) reaches another's start (the first band); a scene of
 *    200 disks, whose arrays are under a page, keeps them packed (under 64
 *    bytes of alignment apart). */
static long gap_after(const void *end, const void *next)
{
    return (long)((const char *)next - (const char *)end);
}

START_TEST(test_team_layout_apart)
{
    gf_scene s = dense_bed_scene();
    s.count = 1200; s.width = 40.0; s.settle_time = 4.0;
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    step_to(a.d, gf_scene_settle_steps(&s), 10000);
    gf_dem *d = a.d;
    for (int nt = 2; nt <= 3; ++nt) {
        ck_assert_int_eq(gf_dem_rebuild(d, nt), GF_OK);
        long unused = 0;
        for (int t = 0; t < nt; ++t) {
            ck_assert_int_lt(d->seg_lo[t], d->seg_hi[t]);
            for (int k = d->part_lo[t]; k < d->part_hi[t]; ++k) {
                const int cnt = k < d->n ? (int)d->inc_cnt[k] : 0;
                for (int q = 0; q < d->inc_k; ++q) {
                    const int e = d->inc_t[((size_t)(k / GF_W) * d->inc_k + q) * GF_W + k % GF_W];
                    if (q >= cnt) {
                        ck_assert_msg(e == d->seg_lo[t], "%d workers: particle %d (band %d) slot %d past its count %d "
                                      "names entry %d, not its segment's first, %d", nt, k, t, q, cnt, e, d->seg_lo[t]);
                        unused++;
                    } else {
                        ck_assert(e >= d->seg_lo[t] && e < d->seg_hi[t]);
                    }
                }
            }
        }
        ck_assert_int_gt(unused, d->n);   /* most of the K slots are past the counts */
    }
    /* the arrays of a step, of a page or more, in the order of their
     * addresses (rebuilds swap the particle arrays with their spares) */
    const size_t np = (size_t)d->np, cp = (size_t)d->cap_pairs;
    struct { const char *p; size_t n; } arr[64];
    int na = 0;
    const float *pa[] = { d->x, d->y, d->vx, d->vy, d->w, d->r, d->m, d->hdtm, d->hdti, d->fx, d->fy, d->tq,
                          d->x0, d->y0, d->xlo, d->ylo, d->wall_h[0], d->wall_h[1], d->wall_h[2], d->wall_h[3],
                          d->sort_x, d->sort_y, d->sort_r, d->x_alt, d->y_alt, d->vx_alt, d->vy_alt, d->w_alt };
    for (size_t q = 0; q < sizeof pa / sizeof pa[0]; ++q)
        if (pa[q]) { arr[na].p = (const char *)pa[q]; arr[na++].n = 4 * np; }
    for (int b = 0; b < 2; ++b) {
        const gf_pairs *P = &d->pairs[b];
        const void *pp[] = { P->i, P->j, P->meff, P->ri, P->rj, P->hx, P->hy };
        for (size_t q = 0; q < sizeof pp / sizeof pp[0]; ++q)
            if (pp[q]) { arr[na].p = pp[q]; arr[na++].n = 4 * cp; }
    }
    const float *pe[] = { d->pfx, d->pfy, d->ptq };
    for (size_t q = 0; q < sizeof pe / sizeof pe[0]; ++q)
        if (pe[q]) { arr[na].p = (const char *)pe[q]; arr[na++].n = 4 * cp; }
    for (int q = 1; q < na; ++q)   /* insertion sort by address */
        for (int r = q; r > 0 && arr[r].p < arr[r - 1].p; --r) {
            const char *tp = arr[r].p; size_t tn = arr[r].n;
            arr[r].p = arr[r - 1].p; arr[r].n = arr[r - 1].n; arr[r - 1].p = tp; arr[r - 1].n = tn;
        }
    long least = -1, most = -1;
    for (int q = 0; q + 1 < na; ++q) {
        const long g = gap_after(arr[q].p + arr[q].n, arr[q + 1].p);
        ck_assert_int_ge(g, 0);
        if (least < 0 || g < least) least = g;
        if (g > most) most = g;
    }
    ck_assert_int_ge(na, 30);
    const int team = threads_built();
    printf("team layout: %d arrays, %ld to %ld bytes apart, team %d\n", na, least, most, team);
    /* (the test is built without GF_HAVE_PTHREADS, so its GF_DEM_GAP is 0:
     * the page is written out) */
    if (team) ck_assert_msg(least >= 4096, "%d arrays, %ld bytes apart at the least, under a page", na, least);
    else ck_assert_msg(least < 64, "%d arrays, packed, but %ld bytes apart at the least", na, least);
    free(a.buf);
    /* a small scene packs them */
    gf_scene small = gf_scene_defaults();
    small.count = 200;
    solver b = make(&small);
    const long g = gap_after(b.d->x + b.d->np, b.d->y);
    ck_assert_msg(g >= 0 && g < 64, "200 disks: x and y %ld bytes apart", g);
    free(b.buf);
}
END_TEST

/* Two workers give the same bits as one, whatever the chunking of calls,
 * on a dense bed of 600 disks: settled once (12 time units), restored from
 * its checkpoint into every instance, then shaken for 8000 steps. */
START_TEST(test_threads_same_bits)
{
    if (!threads_built()) return;
    gf_scene s = dense_bed_scene();
    s.count = 600; s.width = 30.0; s.settle_time = 12.0;
    const long settle = gf_scene_settle_steps(&s);
    solver a = make(&s), b = make(&s), c = make(&s), e = make(&s), f = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    step_to(a.d, settle, 20000);
    const size_t nck = gf_dem_checkpoint_bytes(a.d);
    void *ck = malloc(nck);
    ck_assert_int_eq(gf_dem_checkpoint(a.d, ck, nck), GF_OK);
    gf_dem *all[4] = { b.d, c.d, e.d, f.d };
    for (int k = 0; k < 4; ++k) ck_assert_int_eq(gf_dem_restore(all[k], ck, nck), GF_OK);
    assert_dense_driven(a.d, settle + 8000, "threads");
    for (int k = 0; k < 8; ++k) ck_assert_int_eq(gf_dem_step_threads(b.d, 1000, 2), GF_OK);
    /* the team changes between calls: the list is laid out again each time */
    for (int k = 0; k < 8; ++k) ck_assert_int_eq(gf_dem_step_threads(c.d, 1000, 1 + (k + 1) % 2), GF_OK);
    /* more workers than cores: three and five bands */
    for (int k = 0; k < 4; ++k) ck_assert_int_eq(gf_dem_step_threads(e.d, 2000, 3), GF_OK);
    for (int k = 0; k < 4; ++k) ck_assert_int_eq(gf_dem_step_threads(f.d, 2000, 5), GF_OK);
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(b.d, 0));
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(c.d, 0));
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(e.d, 0));
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(f.d, 0));
    gf_dem_stats sa = gf_dem_get_stats(a.d), sb = gf_dem_get_stats(b.d), sf = gf_dem_get_stats(f.d);
    ck_assert(sa.ke == sb.ke && sa.com_y == sb.com_y && sa.max_overlap == sb.max_overlap);
    ck_assert(sa.mean_ke_driven == sb.mean_ke_driven && sa.contacts == sb.contacts);
    ck_assert(sa.ke == sf.ke && sa.ke_rot == sf.ke_rot && sa.contacts == sf.contacts);
    free(ck); free(a.buf); free(b.buf); free(c.buf); free(e.buf); free(f.buf);
}
END_TEST

/* The drive in float (gf_dem_walls_at, for cores whose FPU is single
 * precision): against A (1 - cos omega t), A omega sin omega t in double at
 * t = n dt, 20 001 steps spread over the first 10^7 driven steps (and the
 * 1000 around step 10^7), vertical, horizontal and taps (the rest of a tap
 * exactly at rest). Tolerance 1e-6 A and 1e-6 A omega: the phase is exact in
 * fixed point, cut to 2^-24 period (3.7e-7 rad), then two float sines.
 * Measured: largest errors printed. */
START_TEST(test_drive_float)
{
    const gf_scene_drive drives[3] = { GF_SCENE_DRIVE_VERTICAL, GF_SCENE_DRIVE_HORIZONTAL, GF_SCENE_DRIVE_TAPS };
    for (int q = 0; q < 3; ++q) {
        gf_scene s = gf_scene_defaults();
        s.drive = drives[q];
        s.count = 64; s.width = 12.0; s.settle_time = 1.0;
        s.period = 7.0; s.gamma = 2.0; s.tap_rest = q == 2 ? 3.3 : 0.0;
        solver a = make(&s);
        const gf_dem *d = a.d;
        const double A = gf_scene_amplitude(&s), w = 2.0 * 3.14159265358979323846 / s.period;
        const long settle = gf_scene_settle_steps(&s), cyc = gf_scene_cycle_steps(&s);
        const long motion = lround(s.period / s.dt);
        double e_off = 0.0, e_vel = 0.0;
        for (long k = 0; k <= 21000; ++k) {
            const long n = k <= 20000 ? k * 500 + 1 : 10000000 - 500 + (k - 20000);
            gf_wall_state ws = gf_dem_walls_at(d, settle + n);
            long in = q == 2 ? n % cyc : n;
            double t = (q == 2 && in >= motion) ? 0.0 : (double)in * (double)d->dt;
            const double off = A * (1.0 - cos(w * t)), vel = A * w * sin(w * t);
            const double got_off = q == 1 ? ws.left_x : ws.floor_y, got_vel = q == 1 ? ws.vx : ws.vy;
            if (q == 2 && in >= motion) ck_assert(got_off == 0.0 && got_vel == 0.0);
            e_off = fmax(e_off, fabs(got_off - off));
            e_vel = fmax(e_vel, fabs(got_vel - vel));
        }
        fprintf(stderr, "drive in float (%s): largest error %.2e A in the offset, %.2e A omega in the velocity\n",
                q == 0 ? "vertical" : q == 1 ? "horizontal" : "taps", e_off / A, e_vel / (A * w));
        ck_assert_msg(e_off <= 1e-6 * A && e_vel <= 1e-6 * A * w, "drive %d: %g %g", q, e_off / A, e_vel / (A * w));
        gf_wall_state z = gf_dem_walls_at(d, settle);
        ck_assert(z.floor_y == 0.0f && z.vy == 0.0f && z.vx == 0.0f);
        free(a.buf);
    }
}
END_TEST

/* The step's sums in float pairs (gf_ff_add, take_figures): 10^6 terms of
 * mixed size (a float sum of them is off by about 1e-4) summed within
 * 1e-11 of the exact sum (measured 8e-13; a plain float sum 2e-3); and a pair goes through a double and
 * back unchanged (checkpoints store the figures as doubles). */
START_TEST(test_figures_float_pairs)
{
    gf_ff s = { 0.0f, 0.0f };
    double exact = 0.0, comp = 0.0;   /* compensated (Neumaier) double sum: the reference */
    float plain = 0.0f;
    uint32_t z = 12345u;
    for (int k = 0; k < 1000000; ++k) {
        z = z * 1664525u + 1013904223u;
        const float v = (float)(z >> 8) * 0x1p-24f * (k % 7 == 0 ? 1000.0f : 0.37f);
        s = gf_ff_add(s, (gf_ff){ v, 0.0f });
        const double t = exact + v;
        comp += fabs(exact) >= fabs((double)v) ? (exact - t) + v : ((double)v - t) + exact;
        exact = t;
        plain += v;
    }
    exact += comp;
    const double rel = fabs(gf_ff_double(s) - exact) / exact;
    fprintf(stderr, "float pairs: relative error %.2e over 1e6 terms (plain float %.2e)\n", rel,
            fabs(plain - exact) / exact);
    ck_assert_msg(rel < 1e-11, "relative error %g", rel);
    const gf_ff back = gf_ff_of(gf_ff_double(s));
    ck_assert(back.hi == s.hi && back.lo == s.lo);
}
END_TEST

/* A team that leaves its calls (as it does when another process holds the
 * cores: here forced by a leave score below zero, so that it leaves at the
 * second step of every call) hands the rest of each call, and the next
 * calls, to one worker: the same bits as one worker all along, every step
 * past the first two of each team call counted as solo (16 calls alone
 * after the first leave, 32 after the second in a row). A failure in the solo part: dem.extreme's
 * test_allow_unstable_dt. */
START_TEST(test_threads_leave_same_bits)
{
    if (!threads_built()) return;
    gf_scene s = dense_bed_scene();
    s.count = 600; s.width = 30.0; s.settle_time = 12.0;
    const long settle = gf_scene_settle_steps(&s);
    solver a = make(&s), b = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    step_to(a.d, settle, 20000);
    const size_t nck = gf_dem_checkpoint_bytes(a.d);
    void *ck = malloc(nck);
    ck_assert_int_eq(gf_dem_checkpoint(a.d, ck, nck), GF_OK);
    ck_assert_int_eq(gf_dem_restore(b.d, ck, nck), GF_OK);
    b.d->leave_at = -1;
    assert_dense_driven(a.d, settle + 8000, "leave");
    /* 40 calls of 200: calls 0 and 17 start a team, which leaves after 2 steps
     * (then 16 and 32 calls alone) */
    for (int k = 0; k < 40; ++k) ck_assert_int_eq(gf_dem_step_threads(b.d, 200, 2), GF_OK);
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(b.d, 0));
    gf_dem_stats sa = gf_dem_get_stats(a.d), sb = gf_dem_get_stats(b.d);
    ck_assert(sa.ke == sb.ke && sa.com_y == sb.com_y && sa.contacts == sb.contacts && sa.step == sb.step);
    ck_assert(sa.mean_ke_driven == sb.mean_ke_driven);
    ck_assert_int_eq(sa.solo_steps, 0);
    ck_assert_int_eq(sb.solo_steps, 8000 - 2 * 2);
    /* a team that keeps its call (told never to leave) starts the count again */
    b.d->leave_at = 1 << 30;
    b.d->solo_calls = 0;
    ck_assert_int_eq(gf_dem_step_threads(b.d, 20, 2), GF_OK);
    ck_assert_int_eq(b.d->solo_backoff, 0);
    free(ck); free(a.buf); free(b.buf);
}
END_TEST

/* Too little memory is a status; the lattice fills rows from the floor. */
/* Taps: each cycle is one period of the vertical wall motion A (1 - cos w t)
 * followed by tap_rest at rest (the floor back at 0, at rest); the cycle is
 * (period + tap_rest) / dt steps. Checked step by step over three cycles
 * against the formula; and a tapped bed ends every rest near rest. */
START_TEST(test_taps_drive)
{
    gf_scene s = gf_scene_defaults();
    s.drive = GF_SCENE_DRIVE_TAPS;
    s.period = 1.0;
    s.tap_rest = 3.0;
    s.settle_time = 4.0;
    s.cycles = 3;
    ck_assert_int_eq(gf_scene_check(&s, NULL), GF_OK);
    ck_assert_int_eq(gf_scene_cycle_steps(&s), lround((1.0 + s.tap_rest) / s.dt));
    size_t n = gf_dem_bytes(&s);
    void *buf = malloc(n);
    gf_dem *d;
    ck_assert_int_eq(gf_dem_init(&d, &s, buf, n), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    const long settle = gf_scene_settle_steps(&s), per = gf_scene_cycle_steps(&s), tap = lround(s.period / s.dt);
    const double A = gf_scene_amplitude(&s), w = 2.0 * 3.14159265358979323846 / s.period;
    for (long k = 0; k <= 3 * per; k += 7) {
        gf_wall_state ws = gf_dem_walls_at(d, settle + k);
        long in = k % per;
        double t = in * s.dt, off = in < tap ? A * (1.0 - cos(w * t)) : 0.0, vel = in < tap ? A * w * sin(w * t) : 0.0;
        ck_assert_msg(fabs(ws.floor_y - off) < 1e-5 && fabs(ws.vy - vel) < 1e-4, "step %ld: floor %g v %g, expected %g %g",
                      k, ws.floor_y, ws.vy, off, vel);
        ck_assert(ws.moving_vertical);
    }
    ck_assert_int_eq(gf_dem_step(d, settle + tap / 2), GF_OK);
    double ke_tap = gf_dem_get_stats(d).ke;
    ck_assert_int_eq(gf_dem_step(d, per - tap / 2), GF_OK);   /* to the end of the first rest */
    double ke_rest = gf_dem_get_stats(d).ke;
    ck_assert_msg(ke_rest < 0.05 * ke_tap, "after the rest ke %g, during the tap %g", ke_rest, ke_tap);
    s.tap_rest = -1.0;
    gf_fault is;
    ck_assert_int_eq(gf_scene_check(&s, &is), GF_ERR_ARG);
    ck_assert_str_eq(is.key, "drive.tap_rest");
    free(buf);
}
END_TEST

START_TEST(test_memory_and_lattice)
{
    gf_scene s = gf_scene_defaults();
    size_t n = gf_dem_bytes(&s);
    char *raw = malloc(n + 2 * GF_ALIGN);
    /* the worst alignment: one byte past a 64-byte boundary */
    char *odd = raw + (GF_ALIGN - (uintptr_t)raw % GF_ALIGN) % GF_ALIGN + 1;
    void *buf = odd;
    gf_dem *d = NULL;
    ck_assert_int_eq(gf_dem_init(&d, &s, buf, n / 2), GF_ERR_CAPACITY);
    ck_assert_ptr_null(d);
    ck_assert_int_eq(gf_dem_init(&d, &s, odd, n - 1), GF_ERR_CAPACITY);
    ck_assert_int_eq(gf_dem_init(&d, &s, odd, n), GF_OK); /* the plan holds the alignment slack */
    ck_assert_uint_eq((uintptr_t)d % GF_ALIGN, 0);
    ck_assert_int_eq(gf_dem_init(&d, &s, buf, n), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    gf_dem_view v = gf_dem_get_view(d);
    int cols = (int)floor(s.width / s.lattice_spacing);
    for (int p = 0; p < v.n; ++p) {
        int i = v.slot[p];
        double sx = (p % cols + 0.5) * s.lattice_spacing, sy = (p / cols + 0.5) * s.lattice_spacing;
        ck_assert(fabs(v.x[i] - sx) <= s.lattice_jitter + 1e-5);
        ck_assert(fabs(v.y[i] - sy) <= s.lattice_jitter + 1e-5);
        ck_assert(2.0 * v.r[i] >= s.diameter_min - 1e-6 && 2.0 * v.r[i] <= s.diameter_max + 1e-6);
        ck_assert(fabs(v.m[i] - s.areal_density * PI * v.r[i] * v.r[i]) < 1e-5);
    }
    gf_scene bad = s;
    bad.dt = 0.5; /* passes the scene check (14 steps a cycle), fails the stability limit */
    ck_assert_int_eq(gf_dem_init(&d, &bad, buf, n), GF_ERR_UNSTABLE);
    bad = s;
    bad.count = 0;
    ck_assert_uint_eq(gf_dem_bytes(&bad), 0);
    ck_assert_int_eq(gf_dem_init(&d, &bad, buf, n), GF_ERR_ARG);
    free(raw);
}
END_TEST

#if (GF_HAVE_FRICTION && GF_HAVE_ROTATION) || GF_HAVE_POLYDISPERSE
/* Bytes a kernel variant leaves out, as a range: at least the arrays
 * themselves (f floats a pair slot, q floats a particle slot, a arrays in
 * all), at most that and the 64-byte alignment slack of each array. */
static void assert_saving(size_t spec, size_t gen, const gf_dem *d, int f, int q, int a, const char *what)
{
    /* each array left out saves its bytes, its alignment (under 64) and,
     * in a build with threads and a scene of 1024 disks on, its gap
     * (GF_DEM_GAP and a stagger of up to 6 lines) */
    const size_t lo = sizeof(float) * ((size_t)f * d->cap_pairs + (size_t)q * d->np);
    const size_t hi = lo + (64u + 4096u + 6u * 64u) * (size_t)a;
    ck_assert_msg(gen > spec && gen - spec >= lo && gen - spec <= hi,
                  "%s: specialised %zu bytes, general %zu: saving %zu outside [%zu, %zu]", what, spec, gen,
                  gen - spec, lo, hi);
}

/* A scene run by the kernel specialised to it and by the general one
 * (solver.general_kernel = 1) on a shaken, dense bed: the same bits in
 * positions, velocities, spins and figures after 40000 steps. */
static void assert_kernels_same_bits(const gf_scene *s, solver *spec, solver *gen)
{
    gf_scene g = *s;
    g.general_kernel = 1;
    *spec = make(s);
    *gen = make(&g);
    ck_assert_int_eq(gf_dem_place_lattice(spec->d), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(gen->d), GF_OK);
    int most = 0;
    /* the contacts looked at every 100 steps (a shaken bed is in flight for
     * part of each period, and one look in 1000 steps may miss the impacts) */
    for (int k = 0; k < 400; ++k) {
        ck_assert_int_eq(gf_dem_step(spec->d, 100), GF_OK);
        ck_assert_int_eq(gf_dem_step(gen->d, 100), GF_OK);
        gf_dem_stats st = gf_dem_get_stats(spec->d);
        most = st.contacts > most ? st.contacts : most;
    }
    ck_assert_msg(most > 100, "at most %d contacts: not a bed in contact", most);
    gf_dem_view va = gf_dem_get_view(spec->d), vb = gf_dem_get_view(gen->d);
    ck_assert_int_eq(va.n, vb.n);
    for (int p = 0; p < va.n; ++p) {
        const int i = va.slot[p], j = vb.slot[p];
        ck_assert(va.x[i] == vb.x[j] && va.y[i] == vb.y[j] && va.vx[i] == vb.vx[j] && va.vy[i] == vb.vy[j]);
        ck_assert(gf_dem_view_w(&va, i) == gf_dem_view_w(&vb, j));
        ck_assert(gf_dem_view_r(&va, i) == gf_dem_view_r(&vb, j) && gf_dem_view_m(&va, i) == gf_dem_view_m(&vb, j));
    }
    gf_dem_stats sa = gf_dem_get_stats(spec->d), sb = gf_dem_get_stats(gen->d);
    ck_assert_int_eq(sa.contacts, sb.contacts);
    ck_assert(sa.ke == sb.ke && sa.ke_rot == sb.ke_rot && sa.com_y == sb.com_y && sa.mean_ke_driven == sb.mean_ke_driven);
    ck_assert_int_eq(sa.rebuilds, sb.rebuilds);
}

#endif

/* Spins, torques and wall springs a frictionless instance leaves out: per
 * pair slot the springs (hx, hy in both buffers and the undo copy) and the
 * torque factor with its copy; per particle w, its spare, tq, dt/(2I), four
 * wall springs and the undo copies of w, tq, the wall springs and dt/(2I). */
enum { NOSPIN_F = 6 + 2, NOSPIN_Q = 4 + 4 + 2 + 4 + 1, NOSPIN_A = NOSPIN_F + NOSPIN_Q };
/* Radii and masses a monodisperse instance leaves out: per pair slot m_eff,
 * r_i, r_j in both buffers; per particle r, m, dt/(2m), dt/(2I), the
 * rebuild's gather buffer of r and the undo copies of the first four. */
enum { MONO_F = 6, MONO_Q = 9, MONO_A = MONO_F + MONO_Q };

#if GF_HAVE_FRICTION && GF_HAVE_ROTATION
/* The kernel specialised to a frictionless scene keeps no tangential
 * springs and no spins; the general one runs the full tangential path,
 * whose forces are zero when mu = 0 (the Coulomb bound is 0), and
 * integrates spins whose torques are zero. */
START_TEST(test_frictionless_kernel_same_bits)
{
    gf_scene s = gf_scene_defaults();
    s.mu = 0.0;
    s.settle_time = 3.0;   /* the lattice falls and packs, then the floor shakes */
    solver a, b;
    assert_kernels_same_bits(&s, &a, &b);
    ck_assert(!a.d->mono && !a.d->spin && b.d->spin);
    ck_assert_ptr_null(a.d->pairs[0].hx);
    ck_assert_ptr_null(gf_dem_get_view(a.d).w);
    ck_assert_ptr_null(a.d->ptq);
    ck_assert_ptr_null(a.d->wall_h[0]);
    ck_assert_ptr_nonnull(b.d->pairs[0].hx);
    ck_assert_ptr_nonnull(gf_dem_get_view(b.d).w);
    gf_scene g = s;
    g.general_kernel = 1;
    assert_saving(gf_dem_bytes(&s), gf_dem_bytes(&g), a.d, NOSPIN_F, NOSPIN_Q, NOSPIN_A, "frictionless");
    free(a.buf);
    free(b.buf);
}
END_TEST
#endif

#if GF_HAVE_POLYDISPERSE
/* One diameter: the kernel keeps one radius and mass (and the lanes of the
 * ghost chunk from constant rows); the general one keeps them per particle
 * and per pair. With friction and spins, 207 disks (a last chunk of real
 * disks, then one of ghosts only, at 16 lanes); without friction, 200 (a
 * chunk of real disks and ghosts). */
START_TEST(test_monodisperse_kernel_same_bits)
{
    for (int fr = GF_HAVE_FRICTION ? 0 : 1; fr < 2; ++fr) {
        gf_scene s = gf_scene_defaults();
        s.diameter_min = s.diameter_max = 1.0;
        s.count = fr == 0 ? 207 : 200;
        s.mu = fr == 0 ? 0.5 : 0.0;
        s.settle_time = 3.0;
        solver a, b;
        assert_kernels_same_bits(&s, &a, &b);
        ck_assert(a.d->mono && !b.d->mono);
        ck_assert_ptr_null(gf_dem_get_view(a.d).r);
        ck_assert_ptr_null(a.d->pairs[0].ri);
        ck_assert(gf_dem_get_view(a.d).radius == 0.5f);
        gf_scene g = s;
        g.general_kernel = 1;
        const int nospin = b.d->spin && !a.d->spin;
        /* dt/(2I) and its undo copy: in the mono list where the general
         * kernel keeps spins, and then in both lists when the specialised
         * one keeps none; none of them where neither keeps spins */
        const int q = MONO_Q - (b.d->spin ? 0 : 2) + (nospin ? NOSPIN_Q - 2 : 0);
        const int na = MONO_A - (b.d->spin ? 0 : 2) + (nospin ? NOSPIN_A - 2 : 0);
        assert_saving(gf_dem_bytes(&s), gf_dem_bytes(&g), a.d, MONO_F + (nospin ? NOSPIN_F : 0), q, na,
                      fr == 0 ? "monodisperse" : "monodisperse, frictionless");
        free(a.buf);
        free(b.buf);
    }
}
END_TEST
#endif

/* A checkpoint of a monodisperse, frictionless instance (which keeps no
 * radii, springs or spins) restores into a fresh instance and goes on with
 * the same bits; it is smaller than the general kernel's. */
START_TEST(test_checkpoint_mono_frictionless)
{
    gf_scene s = gf_scene_defaults();
    s.diameter_min = s.diameter_max = 1.0;
    s.mu = 0.0; s.kt = 0.0; s.gamma_t = 0.0;
    s.settle_time = 0.3;
    solver a = make(&s), b = make(&s);
    ck_assert(a.d->mono && !a.d->spin);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    ck_assert_int_eq(gf_dem_step(a.d, 3000), GF_OK);
    const size_t n = gf_dem_checkpoint_bytes(a.d);
    void *ck = malloc(n);
    ck_assert_int_eq(gf_dem_checkpoint(a.d, ck, n), GF_OK);
    ck_assert_int_eq(gf_dem_step(a.d, 2000), GF_OK);
    ck_assert_int_eq(gf_dem_restore(b.d, ck, n), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 2000), GF_OK);
    ck_assert_uint_eq(particle_hash(a.d, 0), particle_hash(b.d, 0));
    ck_assert(gf_dem_get_stats(a.d).mean_ke_driven == gf_dem_get_stats(b.d).mean_ke_driven);
#if GF_HAVE_POLYDISPERSE
    gf_scene g = s;
    g.general_kernel = 1;
    solver c = make(&g);
    ck_assert_int_eq(gf_dem_place_lattice(c.d), GF_OK);
    ck_assert_int_eq(gf_dem_step(c.d, 3000), GF_OK);
    ck_assert_uint_lt(n, gf_dem_checkpoint_bytes(c.d));
    /* the general kernel's instance is of another layout: refused */
    ck_assert_int_eq(gf_dem_restore(c.d, ck, n), GF_ERR_ARG);
    free(c.buf);
#endif
    free(ck);
    free(a.buf);
    free(b.buf);
}
END_TEST

/* A spin for an instance that keeps none is refused with its index, and
 * the particles the solver had are kept. */
START_TEST(test_spin_refused_without_spin)
{
    gf_scene s = gf_scene_defaults();
    s.mu = 0.0;
    s.kt = 0.0;
    if (!GF_HAVE_POLYDISPERSE) s.diameter_min = s.diameter_max = 1.0;
    if (!GF_HAVE_LID) s.height = 0.0;
    solver v = make(&s);
    ck_assert_ptr_null(gf_dem_get_view(v.d).w);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    const int n = s.count;
    float *x = malloc(sizeof(float) * 6 * n);
    float *y = x + n, *vx = y + n, *vy = vx + n, *w = vy + n, *d = w + n;
    gf_dem_view v0 = gf_dem_get_view(v.d);
    for (int p = 0; p < n; ++p) {
        const int k = v0.slot[p];
        x[p] = v0.x[k]; y[p] = v0.y[k]; vx[p] = 0.25f; vy[p] = 0.0f; w[p] = 0.0f; d[p] = 2.0f * gf_dem_view_r(&v0, k);
    }
    const float x3 = v0.x[v0.slot[3]];
    w[7] = 0.5f;
    gf_fault bad;
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy,
            .w = w, .d = d, .max_overlap = 0.01f }), &bad), GF_ERR_ARG);
    ck_assert_int_eq(bad.index, 7);
    ck_assert_str_eq(bad.key, "w");
    gf_dem_view v1 = gf_dem_get_view(v.d);
    ck_assert(v1.x[v1.slot[3]] == x3 && v1.vx[v1.slot[3]] == 0.0f);   /* the lattice, at rest, is kept */
    w[7] = 0.0f;   /* zero spins are what the instance holds: accepted */
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy,
            .w = w, .d = d, .max_overlap = 0.01f }), &bad), GF_OK);
    free(x);
    free(v.buf);
}
END_TEST

/* ---- the kernels read what the list names -------------------------------
 * However a kernel fetches its operands (the contact kernel: first disks
 * from a window of slots, the second disks' x, y, vx, vy from xv, four side
 * by side; the particle pass: second-disk slots gathered, then the
 * first-disk entries from a window of the pair forces; gathers wherever a
 * window does not fit), its results are checked here against a scalar
 * evaluation of the same law, operation by operation in the same order,
 * straight from the particle arrays and the pair list: every pair force,
 * torque factor and spring, and every particle's force and torque sum
 * (those of the disks no wall touches). */

/* xv holds x, y, vx, vy of every slot of the current state */
static void assert_xv_fresh(const gf_dem *d, const char *what)
{
    if (!d->xv) return;   /* a build that keeps none */
    for (int k = 0; k < d->np; ++k)
        ck_assert_msg(d->xv[4 * k] == d->x[k] && d->xv[4 * k + 1] == d->y[k] && d->xv[4 * k + 2] == d->vx[k] &&
                      d->xv[4 * k + 3] == d->vy[k], "%s: xv of slot %d is stale", what, k);
}

typedef struct { float fx, fy, tq, hx, hy; } pair_ref;

/* The contact law of src/dem/contact.c for entry p of the live list, in
 * scalar float, from springs h (the list's before the call) */
static pair_ref pair_law(const gf_dem *d, int p, float hx0, float hy0)
{
    const gf_pairs *P = &d->pairs[d->cur];
    const int i = P->i[p], j = P->j[p];
    const int mono = d->mono, friction = P->hx != NULL, spin = d->spin;
    const float ri = mono ? d->mono_r : P->ri[p], rj = mono ? d->mono_r : P->rj[p];
    const float meff = mono ? d->mono_meff : P->meff[p];
    pair_ref o = { 0.0f, 0.0f, 0.0f, 0.0f, 0.0f };
    const float dx = d->x[i] - d->x[j], dy = d->y[i] - d->y[j];
    const float rsq = dx * dx + dy * dy, radsum = ri + rj;
    if (!(rsq < radsum * radsum)) return o;
    const float r = sqrtf(rsq), rinv = 1.0f / r, rsqinv = rinv * rinv;
    const float vrx = d->vx[i] - d->vx[j], vry = d->vy[i] - d->vy[j];
    const float vnnr = vrx * dx + vry * dy;
    const float damp = meff * d->gn * vnnr * rsqinv;
    const float ccel = d->kn * (radsum - r) * rinv - damp;
    float fx = dx * ccel, fy = dy * ccel;
    if (friction) {
        const float vtx = vrx - dx * vnnr * rsqinv, vty = vry - dy * vnnr * rsqinv;
        float vtrx = vtx, vtry = vty;
        if (spin) {
            const float wr = (ri * d->w[i] + rj * d->w[j]) * rinv;
            vtrx = vtx + dy * wr;
            vtry = vty - dx * wr;
        }
        float hx = hx0 + vtrx * d->dt, hy = hy0 + vtry * d->dt;
        const float shrsq = hx * hx + hy * hy;
        const float rsht = (hx * dx + hy * dy) * rsqinv;
        hx = hx - rsht * dx;
        hy = hy - rsht * dy;
        const float mgt = meff * d->gt, ikt = d->kt > 0.0f ? 1.0f / d->kt : 0.0f;
        float fs1 = 0.0f - (d->kt * hx + mgt * vtrx), fs2 = 0.0f - (d->kt * hy + mgt * vtry);
        const float fs = sqrtf(fs1 * fs1 + fs2 * fs2), fn = d->mu * fabsf(ccel * r);
        if (fs > fn) {
            const float ratio = fn / fs, ax = mgt * vtrx * ikt, ay = mgt * vtry * ikt;
            if (shrsq != 0.0f) {
                hx = ratio * (hx + ax) - ax;
                hy = ratio * (hy + ay) - ay;
                fs1 = fs1 * ratio;
                fs2 = fs2 * ratio;
            } else {
                fs1 = fs2 = 0.0f;
            }
        }
        fx = fx + fs1;
        fy = fy + fs2;
        if (spin) o.tq = 0.0f - rinv * (dx * fs2 - dy * fs1);
        o.hx = hx;
        o.hy = hy;
    }
    o.fx = fx;
    o.fy = fy;
    return o;
}

typedef struct { long near_i, far_i, split, whole, over; } read_paths;

/* One force evaluation of the current state checked entry by entry and
 * particle by particle; counts which way the kernels read. */
static void check_reads(gf_dem *d, read_paths *rp, const char *what)
{
    assert_xv_fresh(d, what);
    gf_pairs *P = &d->pairs[d->cur];
    const int e = d->seg_hi[d->seg_team - 1], n = d->n;
    ck_assert_msg(d->npairs > 0, "%s: no pairs", what);
    pair_ref *ref = malloc(sizeof(pair_ref) * (size_t)e);
    double *sum = calloc(3 * (size_t)d->np, sizeof(double));
    float *fs = calloc(3 * (size_t)d->np, sizeof(float));
    ck_assert(ref && sum && fs);
    for (int p = 0; p < e; ++p) ref[p] = pair_law(d, p, P->hx ? P->hx[p] : 0.0f, P->hy ? P->hy[p] : 0.0f);
    /* which way the contact kernel reads the first disks (contact.c) */
    for (int p = 0; p < e; p += GF_W) {
        const int lo = P->i[p] & ~(GF_W - 1);
        int fits = GF_NEAR && lo <= d->np - 2 * GF_W;
        for (int l = 0; l < GF_W; ++l) fits &= P->i[p + l] >= lo && P->i[p + l] < lo + 2 * GF_W;
        if (fits) rp->near_i++; else rp->far_i++;
    }
    gf_pstate cur = gf_dem_cur(d), alt = gf_dem_alt(d);
    int contacts = 0;
    (void)gf_dem_pair_forces(d, &cur, 0, e, gf_dem_walls_at(d, d->step).mu, &contacts);
    for (int p = 0; p < e; ++p) {
        ck_assert_msg(d->pfx[p] == ref[p].fx && d->pfy[p] == ref[p].fy, "%s: pair force of entry %d (%d, %d): %a %a, law %a %a",
                      what, p, P->i[p], P->j[p], (double)d->pfx[p], (double)d->pfy[p], (double)ref[p].fx, (double)ref[p].fy);
        if (d->ptq) ck_assert_msg(d->ptq[p] == ref[p].tq, "%s: torque factor of entry %d", what, p);
        if (P->hx) ck_assert_msg(P->hx[p] == ref[p].hx && P->hy[p] == ref[p].hy, "%s: spring of entry %d", what, p);
    }
    /* each particle's sum: its entries of its own worker's segment in
     * ascending order, + where it is the first disk, - where the second;
     * torques times its radius */
    for (int t = 0; t < d->seg_team; ++t)
        for (int p = d->seg_lo[t]; p < d->seg_hi[t]; ++p) {
            const int ends[2] = { P->i[p], P->j[p] };
            if (ends[0] >= n) continue;   /* padding */
            for (int q = 0; q < 2; ++q) {
                const int k = ends[q];
                if (k < d->part_lo[t] || k >= d->part_hi[t]) continue;
                const float sg = q == 0 ? 1.0f : -1.0f;
                fs[3 * k] = fs[3 * k] + sg * d->pfx[p];
                fs[3 * k + 1] = fs[3 * k + 1] + sg * d->pfy[p];
                if (d->ptq) fs[3 * k + 2] = fs[3 * k + 2] + gf_dem_r(d, k) * d->ptq[p];
            }
        }
    gf_wall_state ws = gf_dem_walls_at(d, d->step);
    for (int t = 0; t < d->seg_team; ++t)
        (void)gf_dem_particle_pass(d, &cur, &alt, d->part_lo[t], d->part_hi[t], &ws, 0, 0, 0);
    int checked = 0;
    for (int k = 0; k < n; ++k) {
        const float r = gf_dem_r(d, k);
        const int wall = d->x[k] - ws.left_x < r || ws.right_x - d->x[k] < r || d->y[k] - ws.floor_y < r ||
                         (d->lid_y > 0.0f && ws.lid_y - d->y[k] < r);
        if (wall) continue;
        checked++;
        ck_assert_msg(d->fx[k] == fs[3 * k] && d->fy[k] == fs[3 * k + 1] - gf_dem_m(d, k) * d->g,
                      "%s: force sum of slot %d: %a %a, expected %a %a", what, k, (double)d->fx[k], (double)d->fy[k],
                      (double)fs[3 * k], (double)(fs[3 * k + 1] - gf_dem_m(d, k) * d->g));
        if (d->tq) ck_assert_msg(d->tq[k] == fs[3 * k + 2], "%s: torque sum of slot %d", what, k);
    }
    ck_assert_msg(checked >= n / 2, "%s: only %d of %d disks away from the walls", what, checked, n);
    for (int c = 0; c < d->np / GF_W; ++c) {
        if (d->chunk_split && d->chunk_split[4 * c + 2] >= 0) rp->split++; else rp->whole++;
        /* chunks whose first-disk entries span just over the window */
        int lo = -1, hi = -1;
        for (int k = c * GF_W; k < (c + 1) * GF_W && k < n; ++k) {
            if (P->stop[k] == P->start[k]) continue;
            if (lo < 0) lo = P->start[k];
            hi = P->stop[k];
        }
        if (lo >= 0 && hi - (lo - lo % GF_W) > 4 * GF_W && hi - (lo - lo % GF_W) <= 5 * GF_W) rp->over++;
    }
    free(ref); free(sum); free(fs);
}

/* check_reads on a fresh instance of s placed on its lattice and run for
 * steps (calls of 1000) */
static void check_reads_after(const gf_scene *s, long steps, read_paths *rp, const char *what)
{
    solver a = make(s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    step_to(a.d, steps, 1000);
    check_reads(a.d, rp, what);
    free(a.buf);
}

START_TEST(test_kernel_reads)
{
    read_paths rp = { 0, 0, 0, 0, 0 };
    /* the dense bed, settled and shaken for a while: most disks touch and
     * turn, contacts slide; its first-disk runs fit the windows */
    gf_scene s = dense_bed_scene();
    s.settle_time = 3.0;
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    step_to(a.d, gf_scene_settle_steps(&s) + 3000, 1000);
    check_reads(a.d, &rp, "dense bed");
    /* after a rebuild (the particles in new slots) and after a checkpoint
     * restored into a fresh instance */
    ck_assert_int_eq(gf_dem_rebuild(a.d, 1), GF_OK);
    check_reads(a.d, &rp, "dense bed, rebuilt");
    size_t cb = gf_dem_checkpoint_bytes(a.d);
    void *ck = malloc(cb);
    ck_assert_int_eq(gf_dem_checkpoint(a.d, ck, cb), GF_OK);
    solver b = make(&s);
    ck_assert_int_eq(gf_dem_restore(b.d, ck, cb), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 0), GF_OK);   /* a call of no steps: the restored state as it is */
    check_reads(b.d, &rp, "dense bed, restored");
    ck_assert_int_eq(gf_dem_step(b.d, 1), GF_OK);
    check_reads(b.d, &rp, "dense bed, restored, a step on");
    /* two workers' layout: every band's entries and particles (laid out
     * alone where the build runs no threads) */
    if (threads_built()) ck_assert_int_eq(gf_dem_step_threads(b.d, 300, 2), GF_OK);
    else ck_assert_int_eq(gf_dem_relayout(b.d, 2), GF_OK);
    check_reads(b.d, &rp, "dense bed, two workers' layout");
    free(ck); free(a.buf); free(b.buf);
    /* a wide skin: a chunk's first-disk entries overflow the pass's window,
     * some of them by less than GF_W */
    s.skin = 1.0;
    s.neighbors = 64;
    check_reads_after(&s, 4000, &rp, "wide skin");
    /* a sparse fall: few pairs, so the first disks of GF_W entries lie
     * beyond a window of slots */
    s = dense_bed_scene();
    s.skin = 0.15;
    s.lattice_spacing = 1.3;
    s.lattice_jitter = 0.02;
    check_reads_after(&s, 1000, &rp, "sparse fall");
    fprintf(stderr, "kernel reads: first disks from a window %ld, gathered %ld; chunks in two runs %ld, in one %ld "
            "(%ld just over the window)\n", rp.near_i, rp.far_i, rp.split, rp.whole, rp.over);
    if (GF_NEAR) {
        ck_assert_msg(rp.near_i > 0 && rp.far_i > 0, "both ways of reading the first disks are checked");
        ck_assert_msg(rp.split > 0 && rp.whole > 0 && rp.over > 0,
                      "both ways of summing a chunk are checked, and chunks just over the window");
    }
}
END_TEST

/* A settling step forms its figures only when it ends its call (nobody
 * reads the others): after calls of 1, 7, 250 and 1000 steps, all within
 * the settling, the kinetic energies and the centre of mass are those of
 * the state the call left, summed here in double. */
START_TEST(test_figures_end_of_settling_call)
{
    gf_scene s = dense_bed_scene();
    solver a = make(&s);
    gf_dem *d = a.d;
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    const long lens[] = { 1, 7, 250, 1000 };
    for (int q = 0; q < 4; ++q) {
        ck_assert_int_eq(gf_dem_step(d, lens[q]), GF_OK);
        const gf_dem_stats st = gf_dem_get_stats(d);
        ck_assert_int_lt(st.step, gf_scene_settle_steps(&s));
        double ke = 0.0, kr = 0.0, my = 0.0, mass = 0.0;
        for (int k = 0; k < d->n; ++k) {
            const double m = gf_dem_m(d, k), r = gf_dem_r(d, k), w = gf_dem_w(d, k);
            ke += 0.5 * m * ((double)d->vx[k] * d->vx[k] + (double)d->vy[k] * d->vy[k]);
            kr += 0.25 * m * r * r * w * w;
            my += m * d->y[k];
            mass += m;
        }
        ck_assert_msg(fabs(st.ke - ke) <= 1e-5 * ke && fabs(st.ke_rot - kr) <= 1e-5 * kr + 1e-30 &&
                      fabs(st.com_y - my / mass) <= 1e-5 * (my / mass),
                      "after %ld steps: ke %.9g (state %.9g), ke_rot %.9g (%.9g), com_y %.9g (%.9g)", st.step, st.ke, ke,
                      st.ke_rot, kr, st.com_y, my / mass);
    }
    free(a.buf);
}
END_TEST

static Suite *dem_suite(void)
{
    Suite *su = suite_create("dem");
    TCase *det = tcase_create("determinism");
    tcase_set_timeout(det, 300);
    tcase_add_test(det, test_determinism);
    tcase_add_test(det, test_threads_same_bits);
    tcase_add_test(det, test_team_layout_apart);
    tcase_add_test(det, test_threads_leave_same_bits);
    tcase_add_test(det, test_drive_float);
    tcase_add_test(det, test_figures_float_pairs);
    tcase_add_test(det, test_determinism_variants);
    tcase_add_test(det, test_kernel_reads);   /* here: on every SIMD level */
    tcase_add_test(det, test_figures_end_of_settling_call);
    suite_add_tcase(su, det);
    /* the variants alone, for the reduced profiles (CK_RUN_CASE=variants):
     * a build that compiles features out gives the full build's bits */
    TCase *var = tcase_create("variants");
    tcase_set_timeout(var, 300);
    tcase_add_test(var, test_determinism_variants);
    suite_add_tcase(su, var);
    /* what a build without friction runs too (CK_RUN_CASE=frictionless) */
    TCase *fl = tcase_create("frictionless");
    tcase_set_timeout(fl, 300);
    tcase_add_test(fl, test_head_on);
#if GF_HAVE_LID
    tcase_add_test(fl, test_energy_conservation);   /* a gas in a closed box */
#else
    (void)test_energy_conservation;
#endif
#if GF_HAVE_FRICTION && GF_HAVE_ROTATION
    tcase_add_test(fl, test_frictionless_kernel_same_bits);
#endif
#if GF_HAVE_POLYDISPERSE
    tcase_add_test(fl, test_monodisperse_kernel_same_bits);
#endif
    tcase_add_test(fl, test_spin_refused_without_spin);
    tcase_add_test(fl, test_checkpoint_mono_frictionless);
    suite_add_tcase(su, fl);
    TCase *tc = tcase_create("physics");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_slide_to_roll);
    tcase_add_test(tc, test_sliding_impulse_mu);
    tcase_add_test(tc, test_settle_friction);
    tcase_add_test(tc, test_rain_placement);
    tcase_add_test(tc, test_tangential_ringing);
    tcase_add_test(tc, test_drive_followed);
    tcase_add_test(tc, test_moving_wall_rebound);
    tcase_add_test(tc, test_static_walls_stay_static);
    tcase_add_test(tc, test_cells_vs_brute_force);
    tcase_add_test(tc, test_history_follows_renumbering);
    tcase_add_test(tc, test_settled_bed_rests);
    tcase_add_test(tc, test_memory_and_lattice);
    tcase_add_test(tc, test_taps_drive);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(dem_suite)
