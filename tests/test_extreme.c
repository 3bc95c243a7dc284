/*
 * Stiff and extreme cases of the particle solver (issue 8): what each does,
 * asserted against bounds that follow from the physics.
 *
 *   stiff_collisions  contacts 100 times stiffer than vshake-2000 (kn 1e7,
 *                     gamma_n 634: the same restitution) at dt = t_c / 50 of
 *                     the lightest pair: restitution, contact time and peak
 *                     overlap of the damped oscillator
 *   stiff_bed         a bed of those contacts settling: mechanical energy
 *                     never above its start, overlaps below the impact bound
 *   dt_limit          gf_dem_dt_limit against its formula; init refuses a dt
 *                     above it and accepts one at it; a collision at the limit
 *                     keeps the restitution within 3 %
 *   allow_unstable_dt the flag that insists on a dt above the limit: a
 *                     blow-up is found and stops the step (GF_ERR_UNSTABLE)
 *   gamma20           Gamma = 20, vertical and horizontal: in the box, energy
 *                     below the bouncing-ball bound, overlaps below impact
 *   lid_full          a lid on a bed that fills the container, Gamma = 20
 *   column_10000      10 000 disks stacked in 10 columns of a width-10
 *                     container: the chain's static overlaps, exactly
 *   ratio_1_5         diameters 0.4 .. 2.0: capacity 12 fails with a status
 *                     and the state kept; capacity 48 settles within bounds
 *
 * Figures measured on the development machine are quoted where asserted.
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

/* The reference contacts (vshake-2000) made f times stiffer, the dashpots
 * scaled by sqrt(f) so the restitution stays 0.80. */
static void stiffen(gf_scene *s, double f)
{
    s->kn = 1.0e5 * f; s->gamma_n = 63.4 * sqrt(f);
    s->kt = 2.0 / 7.0 * 1.0e5 * f; s->gamma_t = 31.7 * sqrt(f);
}

/* Lightest pair's contact time (two disks of diameter_min). */
static double tc_lightest(const gf_scene *s)
{
    double m = mass_of(s, s->diameter_min);
    return gf_dem_contact_time(s->kn, s->gamma_n, m, m);
}

/* Energy of translation, rotation and height (no elastic part: it is >= 0,
 * so without a drive this sum can only stay below its start). */
static double mech_energy(const gf_dem *d, double g)
{
    gf_dem_view v = gf_dem_get_view(d);
    double e = 0.0;
    for (int i = 0; i < v.n; ++i)
        e += 0.5 * gf_dem_view_m(&v, i) * ((double)v.vx[i] * v.vx[i] + (double)v.vy[i] * v.vy[i]) +
             0.25 * gf_dem_view_m(&v, i) * gf_dem_view_r(&v, i) * gf_dem_view_r(&v, i) * (double)gf_dem_view_w(&v, i) *
                 gf_dem_view_w(&v, i) +
             gf_dem_view_m(&v, i) * g * v.y[i];
    return e;
}

/* Every disk finite and inside the container as it is now (walls moved by
 * the drive), each allowed to reach into a wall by at most @p ov. */
static void assert_inside(const gf_dem *d, const gf_scene *s, double ov)
{
    gf_dem_view v = gf_dem_get_view(d);
    gf_dem_stats st = gf_dem_get_stats(d);
    for (int i = 0; i < v.n; ++i) {
        ck_assert_msg(isfinite(v.x[i]) && isfinite(v.y[i]) && isfinite(v.vx[i]) && isfinite(v.vy[i]) &&
                      isfinite(gf_dem_view_w(&v, i)), "slot %d not finite", i);
        const double r = gf_dem_view_r(&v, i);
        double lo = st.wall_x + r - ov, hi = st.wall_x + s->width - r + ov;
        ck_assert_msg(v.x[i] >= lo && v.x[i] <= hi, "slot %d at x = %g outside [%g, %g]", i, v.x[i], lo, hi);
        ck_assert_msg(v.y[i] >= st.wall_y + r - ov, "slot %d at y = %g below the floor %g", i, v.y[i],
                      st.wall_y);
        if (s->height > 0.0)
            ck_assert_msg(v.y[i] <= st.wall_y + s->height - r + ov, "slot %d at y = %g above the lid %g", i,
                          v.y[i], st.wall_y + s->height);
    }
}

/* Peak overlap of delta'' + gamma delta' + w0^2 delta = 0 from delta = 0,
 * delta' = v: delta = v / wd e^(-gamma t / 2) sin(wd t), largest where
 * tan(wd t) = 2 wd / gamma. */
static double peak_overlap(double kn, double gn, double meff, double v)
{
    double wd = sqrt(kn / meff - 0.25 * gn * gn);
    double t = atan2(2.0 * wd, gn) / wd;
    return v / wd * exp(-0.5 * gn * t) * sin(wd * t);
}

typedef struct collision { double e, tc, peak; } collision;

/* Head-on collision at relative speed 2 (disks) or of a disk at speed 1 onto
 * the floor (d2 = 0), near the origin where floats resolve the overlap. */
static collision collide(gf_scene s, double d1, double d2)
{
    solver v = make(&s);
    collision out;
    crossing c = { 0 };
    if (d2 > 0.0) {
        float x[2] = { 1.2f, 1.2f + 0.5f * (float)(d1 + d2) + 0.01f }, y[2] = { 3.0f, 3.0f };
        float vx[2] = { 1.0f, -1.0f }, vy[2] = { 0, 0 }, d[2] = { (float)d1, (float)d2 };
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 2, .x = x, .y = y, .vx = vx,
                .vy = vy, .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
        for (int k = 0; k < 100000 && !c.have_out; ++k) {
            gf_dem_view w = gf_dem_get_view(v.d);
            int a = w.slot[0], b = w.slot[1];
            crossing_feed(&c, (double)w.r[a] + w.r[b] - ((double)w.x[b] - w.x[a]), s.dt);
            ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
        }
        gf_dem_view w = gf_dem_get_view(v.d);
        out.e = ((double)w.vx[w.slot[1]] - w.vx[w.slot[0]]) / 2.0;
    } else {
        float x = 5.0f, y = 0.5f * (float)d1 + 0.01f, vx = 0.0f, vy = -1.0f, d = (float)d1;
        ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
                .vy = &vy, .d = &d, .max_overlap = 0.0f }), NULL), GF_OK);
        for (int k = 0; k < 100000 && !c.have_out; ++k) {
            gf_dem_view w = gf_dem_get_view(v.d);
            crossing_feed(&c, (double)w.r[0] - w.y[0], s.dt);
            ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
        }
        out.e = gf_dem_get_view(v.d).vy[0];
    }
    ck_assert(c.have_out);
    out.tc = c.t_out - c.t_in;
    out.peak = c.peak;
    free(v.buf);
    return out;
}

/* kn = 1e7 (100 x vshake-2000), gamma_n = 634, dt = t_c / 50 of the lightest
 * pair (two d = 0.8 disks: t_c = 5.63e-4, dt = 1.13e-5). Heavier pairs and the
 * floor get more steps per contact. The integrator must give the analytic
 * damped oscillator: restitution e = exp(-gamma_n t_c / 2), contact time t_c
 * and peak overlap (peak_overlap: 2.2e-4 .. 4.7e-4 here, below the undamped
 * impact estimate v sqrt(m_eff / kn), also asserted). Measured:
 * |e / e_th - 1| <= 5.0e-3 (0.8 on 1.2), |t / t_c - 1| <= 2.0e-3 (every pair
 * 1.7e-3 .. 2.0e-3 short), |peak / peak_th - 1| <= 1.2e-3 (the peak is
 * sampled once a step); asserted 1e-2, 5e-3, 1e-2. */
START_TEST(test_stiff_collisions)
{
    const double pairs[][2] = { { 0.8, 0.8 }, { 0.8, 1.2 }, { 1.2, 1.2 }, { 0.8, 0.0 }, { 1.2, 0.0 } };
    gf_scene s = free_scene(2, 10.0, 0.8, 1.2);
    stiffen(&s, 100.0);
    s.dt = tc_lightest(&s) / 50.0;
    ck_assert(s.dt < 1.2e-5 && s.dt > 1.1e-5);
    for (size_t q = 0; q < sizeof pairs / sizeof pairs[0]; ++q) {
        gf_scene sq = s;
        double m1 = mass_of(&s, pairs[q][0]), m2 = pairs[q][1] > 0.0 ? mass_of(&s, pairs[q][1]) : 0.0;
        double meff = m2 > 0.0 ? m1 * m2 / (m1 + m2) : m1;
        if (m2 == 0.0) sq.count = 1;
        collision c = collide(sq, pairs[q][0], pairs[q][1]);
        double e_th = gf_dem_contact_restitution(s.kn, s.gamma_n, m1, m2);
        double tc_th = gf_dem_contact_time(s.kn, s.gamma_n, m1, m2);
        double v = m2 > 0.0 ? 2.0 : 1.0, pk_th = peak_overlap(s.kn, s.gamma_n, meff, v);
        fprintf(stderr, "stiff collision %.1f/%.1f: e %.5f (th %.5f), t_c %.4g (th %.4g), peak %.4g (th %.4g, "
                "impact estimate %.4g)\n", pairs[q][0], pairs[q][1], c.e, e_th, c.tc, tc_th, c.peak, pk_th,
                v * sqrt(meff / s.kn));
        ck_assert_msg(fabs(c.e / e_th - 1.0) < 1e-2, "restitution %g vs %g", c.e, e_th);
        ck_assert_msg(fabs(c.tc / tc_th - 1.0) < 5e-3, "contact time %g vs %g", c.tc, tc_th);
        ck_assert_msg(fabs(c.peak / pk_th - 1.0) < 1e-2, "peak overlap %g vs %g", c.peak, pk_th);
        ck_assert(c.peak < v * sqrt(meff / s.kn));
    }
}
END_TEST

/* The smoke scene (200 disks, 0.8 .. 1.2, friction 0.5) with contacts 100
 * times stiffer, undriven, at dt = t_c / 50 of the lightest pair, settling
 * from its lattice for 9 time units (800 000 steps). The bed only loses
 * energy: KE + rotation + m g y stays below its start (the elastic part it
 * leaves out is >= 0); asserted with 1e-6 of the start for rounding.
 * Overlaps: a disk falls at most the lattice's gaps of the rows below it,
 * h <= rows (s - d_min) = 13 x 0.45, so impacts are slower than
 * v = sqrt(2 g h) = 3.4, and an impact on the floor (m_eff = m, the largest)
 * compresses less than v sqrt(m_max / kn) = 1.3e-3; the weight of the bed adds
 * rows m_max g / kn = 1.9e-6. Measured: energy 1565.71 -> 1028.77, never
 * above the start; largest overlap 5.3e-4; every disk in the box; at the end
 * KE 0.10 and 215 contacts (settled: asserted more contacts than disks). */
START_TEST(test_stiff_bed)
{
    gf_scene s = gf_scene_defaults();
    stiffen(&s, 100.0);
    s.drive = GF_SCENE_DRIVE_NONE;
    s.dt = tc_lightest(&s) / 50.0;
    solver v = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    const double e0 = mech_energy(v.d, s.g);
    const int cols = (int)floor(s.width / s.lattice_spacing), rows = (s.count + cols - 1) / cols;
    const double h = rows * (s.lattice_spacing - s.diameter_min), vimp = sqrt(2.0 * s.g * h);
    const double mmax = mass_of(&s, s.diameter_max);
    const double bound = vimp * sqrt(mmax / s.kn) + rows * mmax * s.g / s.kn;
    double emax = e0;
    const long chunk = 8000, total = (long)(9.0 / s.dt);
    for (long k = 0; k < total; k += chunk) {
        ck_assert_int_eq(gf_dem_step(v.d, chunk), GF_OK);
        double e = mech_energy(v.d, s.g);
        emax = fmax(emax, e);
        ck_assert_msg(e <= e0 + 1e-6 * fabs(e0), "energy %.9g above its start %.9g at step %ld", e, e0, k);
        assert_inside(v.d, &s, bound);
    }
    gf_dem_stats st = gf_dem_get_stats(v.d);
    double e1 = mech_energy(v.d, s.g);
    fprintf(stderr, "stiff bed: dt %.3g, %ld steps, energy %.6g -> %.6g (max %.6g), KE at end %.3g, "
            "max overlap %.3g (bound %.3g), contacts %d\n", s.dt, st.step, e0, e1, emax, st.ke, st.max_overlap,
            bound, st.contacts);
    ck_assert_msg(st.max_overlap < bound, "overlap %g above the impact bound %g", st.max_overlap, bound);
    ck_assert_msg(e1 < e0 - 1.0, "the bed did not fall: %g -> %g", e0, e1);
    ck_assert_int_gt(st.contacts, s.count);
    free(v.buf);
}
END_TEST

/* gf_dem_dt_limit is t_0 / 10 of the lightest pair (see dem.h for why not
 * 2 / omega_0). Checked against the formula, for the stiffest mode kn or
 * 3 kt; gf_dem_init refuses dt just above the limit with GF_ERR_UNSTABLE and
 * accepts it at the limit; a strong dashpot lowers the limit to 0.5 / gamma.
 * At dt = limit a head-on collision of the lightest pair (10 steps a contact)
 * keeps its restitution: measured 0.8357 against 0.8366 (-0.1 %; contact
 * time -1.3 %); asserted within 3 %. */
START_TEST(test_dt_limit)
{
    gf_scene s = gf_scene_defaults();
    double meff = 0.5 * mass_of(&s, s.diameter_min);
    double lim = gf_dem_dt_limit(&s);
    ck_assert_msg(fabs(lim / (0.1 * PI / sqrt(s.kn / meff)) - 1.0) < 1e-12, "limit %g", lim);
    ck_assert(s.dt < lim);
    s.kt = s.kn; /* 3 kt is now the stiffest mode */
    ck_assert(fabs(gf_dem_dt_limit(&s) / (0.1 * PI / sqrt(3.0 * s.kt / meff)) - 1.0) < 1e-12);
    s.mu = 0.0;  /* no tangential spring */
    ck_assert(fabs(gf_dem_dt_limit(&s) / lim - 1.0) < 1e-12);
    s = gf_scene_defaults();
    s.gamma_n = 5000.0; /* overdamped: the dashpot's bound */
    ck_assert(fabs(gf_dem_dt_limit(&s) - 0.5 / 5000.0) < 1e-15);

    gf_scene a = gf_scene_defaults();
    stiffen(&a, 100.0);
    a.dt = 1.001 * gf_dem_dt_limit(&a);
    size_t n = gf_dem_bytes(&a);
    ck_assert_uint_gt(n, 0);
    void *buf = malloc(n);
    gf_dem *d = NULL;
    ck_assert_int_eq(gf_dem_init(&d, &a, buf, n), GF_ERR_UNSTABLE);
    ck_assert_ptr_null(d);
    a.dt = gf_dem_dt_limit(&a);
    ck_assert_int_eq(gf_dem_init(&d, &a, buf, n), GF_OK);
    free(buf);

    gf_scene c = free_scene(2, 10.0, 0.8, 1.2);
    c.dt = gf_dem_dt_limit(&c);
    double m = mass_of(&c, 0.8);
    collision r = collide(c, 0.8, 0.8);
    double e_th = gf_dem_contact_restitution(c.kn, c.gamma_n, m, m);
    fprintf(stderr, "at the limit dt %.4g = t_c / %.1f: e %.4f (th %.4f), t_c %.4g (th %.4g)\n", c.dt,
            gf_dem_contact_time(c.kn, c.gamma_n, m, m) / c.dt, r.e, e_th, r.tc, gf_dem_contact_time(c.kn, c.gamma_n, m, m));
    ck_assert_msg(fabs(r.e / e_th - 1.0) < 0.03, "restitution at the limit %g vs %g", r.e, e_th);
}
END_TEST

/* Fastest a disk can leave a wall that moves at up to V: a ball bouncing on
 * it returns (gravity, dissipation) at most as fast as it left, and leaves
 * again at e u + (1 + e) V, so u <= (1 + e) V / (1 - e) with e the largest
 * restitution of the scene (the lightest pair's). The bed as a whole stays
 * far below; the bound is what a run out of control breaks. */
static double bounce_bound(const gf_scene *s)
{
    double m = mass_of(s, s->diameter_min);
    double e = gf_dem_contact_restitution(s->kn, s->gamma_n, m, m);
    double V = s->gamma * s->g * s->period / (2.0 * PI);
    return (1.0 + e) / (1.0 - e) * V;
}

typedef struct run_figures { double ke_max, ov_max, ke_bound, ov_bound; long steps; } run_figures;

/* Steps a driven scene in chunks, checking after each: every disk finite and
 * in the box, KE below 1/2 M u^2 (u = bounce_bound), overlap below the impact
 * bound 2 u sqrt(m_max / kn) (a disk at u onto a wall at -u, the wall's m_eff
 * = m the largest). */
static run_figures run_checked(solver v, const gf_scene *s, long steps, long chunk)
{
    run_figures f = { 0, 0, 0, 0, 0 };
    gf_dem_view w = gf_dem_get_view(v.d);
    double M = 0.0;
    for (int i = 0; i < w.n; ++i) M += w.m[i];
    double u = bounce_bound(s), mmax = mass_of(s, s->diameter_max);
    f.ke_bound = 0.5 * M * u * u;
    f.ov_bound = 2.0 * u * sqrt(mmax / s->kn);
    for (long k = 0; k < steps; k += chunk) {
        ck_assert_int_eq(gf_dem_step(v.d, chunk), GF_OK);
        gf_dem_stats st = gf_dem_get_stats(v.d);
        assert_inside(v.d, s, f.ov_bound);
        ck_assert_msg(isfinite(st.ke) && st.ke < f.ke_bound, "KE %g above %g at step %ld", st.ke, f.ke_bound,
                      st.step);
        ck_assert_msg(st.max_overlap < f.ov_bound, "overlap %g above %g at step %ld", st.max_overlap,
                      f.ov_bound, st.step);
        f.ke_max = fmax(f.ke_max, st.ke);
        f.ov_max = st.max_overlap;
        f.steps = st.step;
    }
    return f;
}

/* Gamma = 20 (period 1: A = 0.51, peak wall speed V = 3.2), the smoke
 * scene's 200 disks settled for 4 time units, then 3 periods, vertical and
 * horizontal. Stability first, with the loose bounds of run_checked (u =
 * 11 V = 36, KE < 1/2 M u^2, overlap < 2 u sqrt(m_max / kn) = 0.27), what a
 * run out of control breaks (a bed stepped at 0.9 x 2 / omega_0 reached KE
 * 1e5 and overlaps of 0.6). Then the physics of a bed driven by walls at
 * speed V: a disk leaves a wall at most at about (1 + e) V and loses energy
 * in every collision after, so the bed's KE stays below 1/2 M (2 V)^2 and
 * an impact at a relative speed of 2 V overlaps at most 2 V sqrt(m_max /
 * kn) = 0.049; and the drive reaches the bed: its mean KE while driven is
 * at least a tenth of 1/2 M V^2, V from the scene's Gamma and T (a drive at
 * Gamma 4 gives 1/25 of that V^2). Measured: vertical, KE up to 1378
 * (1.35 x 1/2 M V^2, bound 4), 589 on average (0.58, bound 0.1), overlap
 * 0.015; horizontal, KE up to 622, 270 on average (0.26), overlap 0.020. */
START_TEST(test_gamma20)
{
    for (int mode = 0; mode < 2; ++mode) {
        gf_scene s = gf_scene_defaults();
        s.drive = mode ? GF_SCENE_DRIVE_HORIZONTAL : GF_SCENE_DRIVE_VERTICAL;
        s.gamma = 20.0; s.period = 1.0; s.settle_time = 4.0;
        solver v = make(&s);
        ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
        long steps = gf_scene_settle_steps(&s) + 3 * gf_scene_cycle_steps(&s);
        run_figures f = run_checked(v, &s, steps, 500);
        gf_dem_stats st = gf_dem_get_stats(v.d);
        gf_dem_view w = gf_dem_get_view(v.d);
        double M = 0.0;
        for (int i = 0; i < w.n; ++i) M += gf_dem_view_m(&w, i);
        const double V = 20.0 * s.g * 1.0 / (2.0 * PI), ke_wall = 0.5 * M * V * V;
        const double ov_phys = 2.0 * (2.0 * V) * sqrt(mass_of(&s, s.diameter_max) / s.kn);
        fprintf(stderr, "Gamma 20 %s: %ld steps, KE max %.4g (%.3g x 1/2 M V^2), mean driven KE %.4g (%.3g x), "
                "max overlap %.4g (bound %.4g), contacts %d\n", mode ? "horizontal" : "vertical", f.steps, f.ke_max,
                f.ke_max / ke_wall, st.mean_ke_driven, st.mean_ke_driven / ke_wall, f.ov_max, ov_phys, st.contacts);
        ck_assert_int_eq(st.driven_steps, 3 * gf_scene_cycle_steps(&s));
        ck_assert_msg(f.ke_max < 4.0 * ke_wall, "KE %g above 1/2 M (2 V)^2 = %g", f.ke_max, 4.0 * ke_wall);
        ck_assert_msg(f.ov_max < ov_phys, "overlap %g above 2 (2 V) sqrt(m / kn) = %g", f.ov_max, ov_phys);
        /* the drive does reach the bed, at the strength of Gamma 20 */
        ck_assert_msg(st.mean_ke_driven > 0.1 * ke_wall, "driven KE %g, below a tenth of 1/2 M V^2 = %g",
                      st.mean_ke_driven, ke_wall);
        free(v.buf);
    }
}
END_TEST

/* Hexagonal packing of 195 disks of diameter 1 (10 rows, 20 and 19 a row)
 * filling a width-20 box whose lid presses the top row by 1e-4, shaken
 * vertically at Gamma = 20 (floor and lid move together). The bed is held:
 * it cannot leave the container's motion, so its KE stays near
 * 1/2 M V^2 (asserted below), and its contacts carry at most
 * the bed's weight at the peak acceleration, rows m (Gamma + 1) g a column,
 * a compression of rows m (Gamma + 1) g / kn = 2.1e-3 on a floor contact.
 * That is exceeded for three reasons: the drive starts at its full
 * acceleration (a load applied at once overshoots to twice its static
 * compression), the bed's own compression under gravity opens a gap under
 * the lid that the bed crosses and lands across at each turn, and force
 * chains load some contacts above the mean. Asserted: below 6 times the
 * static figure, 1.3e-2 (1.3 % of a diameter). Measured over 10 periods
 * (3 in the test): 9.3e-3 in the first period (the start), 1.3e-3 .. 7.2e-3
 * later, peaks at the turns where the lid pushes the bed down; KE peaks at
 * 1.05e3 against 1/2 M V^2 = 0.99e3 (the bed moves with the box), no growth
 * from period to period. */
START_TEST(test_lid_full)
{
    gf_scene s = gf_scene_defaults();
    enum { ROWS = 10, N = 10 * 20 - 5 };
    s.count = N;
    s.diameter_min = s.diameter_max = 1.0;
    s.placement = GF_SCENE_PLACE_FILE;
    s.width = 20.0;
    s.height = 0.5 + (ROWS - 1) * 0.5 * sqrt(3.0) + 0.5 - 1e-4;
    s.gamma = 20.0; s.period = 1.0; s.settle_time = 0.0;
    float x[N], y[N], z[N], d[N];
    int n = 0;
    for (int j = 0; j < ROWS; ++j)
        for (int i = 0; i < (j % 2 ? 19 : 20); ++i) {
            x[n] = (float)((j % 2 ? 1.0 : 0.5) + i);
            y[n] = (float)(0.5 + j * 0.5 * sqrt(3.0));
            z[n] = 0.0f; d[n] = 1.0f;
            ++n;
        }
    ck_assert_int_eq(n, N);
    solver v = make(&s);
    gf_fault bad;
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = z, .vy = z,
            .d = d, .max_overlap = 0.01f }), &bad), GF_OK);
    const double M = N * mass_of(&s, 1.0), V = s.gamma * s.g * s.period / (2.0 * PI);
    const double ov_bound = 6.0 * ROWS * mass_of(&s, 1.0) * (s.gamma + 1.0) * s.g / s.kn;
    double ke_max = 0.0, ov = 0.0, dv_max = 0.0, dv_rms = 0.0;
    int samples = 0;
    for (long k = 0; k < 3 * gf_scene_cycle_steps(&s); k += 250) {
        ck_assert_int_eq(gf_dem_step(v.d, 250), GF_OK);
        gf_dem_stats st = gf_dem_get_stats(v.d);
        assert_inside(v.d, &s, ov_bound);
        ke_max = fmax(ke_max, st.ke);
        /* the bed's mean velocity against the container's, V sin(w t) at the
         * half step the view's velocities belong to */
        gf_dem_view w = gf_dem_get_view(v.d);
        double py = 0.0;
        for (int i = 0; i < w.n; ++i) py += w.vy[i] / (double)w.n;
        const double t = ((double)st.step + 0.5) * s.dt, dv = py - V * sin(2.0 * PI * t / s.period);
        dv_max = fmax(dv_max, fabs(dv));
        dv_rms += dv * dv;
        ++samples;
        ov = st.max_overlap;
            ck_assert_msg(ov < ov_bound, "overlap %g above %g", ov, ov_bound);
    }
    gf_dem_stats st = gf_dem_get_stats(v.d);
    dv_rms = sqrt(dv_rms / samples);
    fprintf(stderr, "full lid, Gamma 20: KE max %.4g (1/2 M V^2 = %.4g), max overlap %.4g (bound %.4g), "
            "contacts %d; bed velocity - container velocity: rms %.3g, largest %.3g (V = %.3g)\n", ke_max,
            0.5 * M * V * V, ov, ov_bound, st.contacts, dv_rms, dv_max, V);
    /* The bed moves with the container: its mean velocity follows the
     * container's V sin(w t) within 5 % of V rms (measured 1.8 %; the
     * largest departures, 9 %, at the turns where the bed crosses the gap
     * under the lid), and its KE peaks at 1/2 M V^2 within [0.9, 1.25]
     * (sampled 28 times a period: the sampled peak of sin^2 is above 0.98;
     * measured 1.05). A drive 10 % fast or slow fails the first. */
    ck_assert_msg(dv_rms < 0.05 * V, "the bed does not follow the container: rms velocity difference %g, V %g",
                  dv_rms, V);
    ck_assert_msg(ke_max > 0.9 * 0.5 * M * V * V && ke_max < 1.25 * 0.5 * M * V * V,
                  "KE peaks at %g, 1/2 M V^2 = %g", ke_max, 0.5 * M * V * V);
    free(v.buf);
}
END_TEST

/* 10 000 disks of diameter 1 in 10 columns of 1000 in a width-10 box
 * (touching the side walls and each other sideways with zero overlap),
 * each column compressed to its static state: the contact under disk k
 * (k = 0 at the top) carries (k + 1) m g, so its overlap is (k + 1) m g / kn
 * and the floor's 1000 m g / kn = 0.01. Undriven, 2000 steps. The column
 * stands: largest overlap within 1 % of 0.01, no disk moves sideways, KE
 * stays at the level of the float rounding of positions near y = 1000
 * (ulp 6.1e-5, elastic energy kn ulp^2 / 2 = 1.9e-4 a contact: asserted
 * KE < 10 000 x that). Measured: largest overlap 0.0100 (the static value
 * to the printed digits), KE up to 0.015, no sideways motion at all, 9960
 * contacts. */
START_TEST(test_column_10000)
{
    enum { COLS = 10, ROWS = 1000, N = COLS * ROWS };
    gf_scene s = gf_scene_defaults();
    s.count = N;
    s.diameter_min = s.diameter_max = 1.0;
    s.placement = GF_SCENE_PLACE_FILE;
    s.width = COLS;
    s.drive = GF_SCENE_DRIVE_NONE; s.settle_time = 0.0;
    float *x = malloc(sizeof(float) * N), *y = malloc(sizeof(float) * N), *z = calloc(N, sizeof(float));
    float *d = malloc(sizeof(float) * N);
    const double m = mass_of(&s, 1.0), f = m * s.g / s.kn;
    for (int i = 0; i < COLS; ++i) {
        double yc = 0.5 - ROWS * f;    /* the floor carries all ROWS */
        for (int j = 0; j < ROWS; ++j) {
            int p = j * COLS + i;
            x[p] = (float)(0.5 + i); y[p] = (float)yc; d[p] = 1.0f;
            yc += 1.0 - (ROWS - 1 - j) * f; /* the contact above row j carries ROWS - 1 - j */
        }
    }
    solver v = make(&s);
    ck_assert_int_eq(gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = z, .vy = z,
            .d = d, .max_overlap = 0.02f }), NULL), GF_OK);
    double ke_max = 0.0;
    for (int c = 0; c < 4; ++c) {
        gf_status st = gf_dem_step(v.d, 500);
        ck_assert_msg(st == GF_OK, "step: %s", gf_status_str(st));
        ke_max = fmax(ke_max, gf_dem_get_stats(v.d).ke);
        assert_inside(v.d, &s, 0.011);
    }
    gf_dem_stats st = gf_dem_get_stats(v.d);
    gf_dem_view w = gf_dem_get_view(v.d);
    double dx = 0.0;
    for (int p = 0; p < N; ++p) dx = fmax(dx, fabs(w.x[w.slot[p]] - x[p]));
    const double ulp = ldexp(1.0, -14), ke_lim = 1e4 * 0.5 * s.kn * ulp * ulp;
    fprintf(stderr, "column 10000: max overlap %.5g (static %.5g), KE max %.3g (limit %.3g), sideways %.3g, "
            "contacts %d, pairs %d\n", st.max_overlap, ROWS * f, ke_max, ke_lim, dx, st.contacts, st.pairs);
    ck_assert_msg(fabs(st.max_overlap / (ROWS * f) - 1.0) < 0.01, "overlap %g vs static %g", st.max_overlap,
                  ROWS * f);
    ck_assert_msg(ke_max < ke_lim, "KE %g", ke_max);
    ck_assert_msg(dx < 1e-5, "a column bends: %g sideways", dx);
    free(x); free(y); free(z); free(d); free(v.buf);
}
END_TEST

/* Diameters 0.4 .. 2.0 (1:5; masses 1:25).
 * (a) A disk of diameter 2 ringed by 18 of diameter 0.4 touching it (the
 * ring holds 2 pi 1.2 / 0.4 = 18.8): 18 neighbours are more than
 * solver.neighbors = 12 allows, so gf_dem_set_particles says GF_ERR_CAPACITY
 * and keeps the disks it had; with 24 it takes them, and the cluster dropped
 * on the floor from rest (the small disks roll off and fall) stays within
 * the box with overlaps below the impact bound v sqrt(m_max / kn),
 * v = sqrt(2 g h), h = 3.8 the top of the ring.
 * (b) 200 disks on a lattice of spacing 2.05 in a width-40 box, settling 14
 * time units with solver.neighbors = 12: the run completes or stops with
 * GF_ERR_CAPACITY and the state of the call's start (step count,
 * positions); if it completes, it keeps its energy below its start, its
 * overlaps below the impact bound v sqrt(m_max / kn), v = sqrt(2 g rows
 * (s - d_min)), every disk in the box, and comes to rest. Measured: (a)
 * overlap 3.6e-3 (bound 1.7e-2); (b) within the default capacity (407
 * listed pairs), overlap 1.3e-2 (bound 3.8e-2), KE 0.71 at the end. */
START_TEST(test_ratio_1_5)
{
    {
        enum { RING = 18, N = RING + 1 };
        float x[N], y[N], z[N], d[N];
        x[0] = 10.0f; y[0] = 2.4f; d[0] = 2.0f;
        for (int k = 0; k < RING; ++k) {
            double a = 2.0 * PI * k / RING;
            x[k + 1] = (float)(10.0 + 1.1995 * cos(a)); y[k + 1] = (float)(2.4 + 1.1995 * sin(a));
            d[k + 1] = 0.4f;
        }
        for (int k = 0; k < N; ++k) { y[k] += 0.001f; z[k] = 0.0f; }
        for (int pass = 0; pass < 2; ++pass) {
            gf_scene s = gf_scene_defaults();
            s.count = N;
            s.diameter_min = 0.4; s.diameter_max = 2.0;
            s.placement = GF_SCENE_PLACE_FILE; s.drive = GF_SCENE_DRIVE_NONE; s.settle_time = 0.0;
            s.neighbors = pass ? 24 : 12;
            solver v = make(&s);
            gf_status st = gf_dem_set_particles(v.d, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = z,
                    .vy = z, .d = d, .max_overlap = 0.01f }), NULL);
            if (!pass) {
                ck_assert_int_eq(st, GF_ERR_CAPACITY);
                gf_dem_view w = gf_dem_get_view(v.d);
                for (int i = 0; i < N; ++i) ck_assert(w.r[i] == 0.0f); /* the empty start is kept */
            } else {
                ck_assert_int_eq(st, GF_OK);
                const double bound = sqrt(2.0 * s.g * 3.8) * sqrt(mass_of(&s, 2.0) / s.kn);
                ck_assert_int_eq(gf_dem_step(v.d, 1), GF_OK);
                ck_assert_int_ge(gf_dem_get_stats(v.d).contacts, RING); /* the ring touches the disk */
                for (int c = 0; c < 10; ++c) {
                    ck_assert_int_eq(gf_dem_step(v.d, 1000), GF_OK);
                    assert_inside(v.d, &s, bound);
                }
                gf_dem_stats a = gf_dem_get_stats(v.d);
                fprintf(stderr, "ring of 18 on a d = 2 disk: neighbors 12 -> GF_ERR_CAPACITY; 24: max overlap %.3g "
                        "(bound %.3g), contacts %d\n", a.max_overlap, bound, a.contacts);
                ck_assert_msg(a.max_overlap < bound, "overlap %g above %g", a.max_overlap, bound);
            }
            free(v.buf);
        }
    }
    {
        gf_scene s = gf_scene_defaults();
        s.diameter_min = 0.4; s.diameter_max = 2.0;
        s.lattice_spacing = 2.05; s.width = 40.0;
        s.drive = GF_SCENE_DRIVE_NONE; s.settle_time = 14.0;
        solver v = make(&s);
        ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
        const double e0 = mech_energy(v.d, s.g);
        const int cols = (int)floor(s.width / s.lattice_spacing), rows = (s.count + cols - 1) / cols;
        const double vimp = sqrt(2.0 * s.g * rows * (s.lattice_spacing - s.diameter_min));
        const double bound = vimp * sqrt(mass_of(&s, s.diameter_max) / s.kn);
        const long total = gf_scene_settle_steps(&s);
        gf_status st = GF_OK;
        for (long k = 0; k < total && st == GF_OK; k += 2000) {
            long chunk = total - k < 2000 ? total - k : 2000;
            gf_dem_stats b = gf_dem_get_stats(v.d);
            float y0 = gf_dem_get_view(v.d).y[0];
            st = gf_dem_step(v.d, chunk);
            if (st == GF_ERR_CAPACITY) {
                ck_assert_int_eq(gf_dem_get_stats(v.d).step, b.step);
                ck_assert(gf_dem_get_view(v.d).y[0] == y0);
                break;
            }
            ck_assert_msg(st == GF_OK, "step: %s", gf_status_str(st));
            double e = mech_energy(v.d, s.g);
            ck_assert_msg(e <= e0 + 1e-6 * fabs(e0), "energy %g above its start %g", e, e0);
            assert_inside(v.d, &s, bound);
        }
        gf_dem_stats a = gf_dem_get_stats(v.d);
        fprintf(stderr, "ratio 1:5, neighbors %d: %s at step %ld of %ld, max overlap %.4g (bound %.4g), KE %.3g, "
                "contacts %d, pairs %d\n", s.neighbors, gf_status_str(st), a.step, total, a.max_overlap, bound,
                a.ke, a.contacts, a.pairs);
        if (st == GF_OK) {
            ck_assert_int_eq(a.step, total);
            ck_assert_msg(a.max_overlap < bound, "overlap %g above %g", a.max_overlap, bound);
            ck_assert_msg(a.ke < 1e-3 * (e0 - mech_energy(v.d, s.g)), "not settled: KE %g", a.ke);
        }
        free(v.buf);
    }
}
END_TEST

/* Insisting: run.allow_unstable_dt. The smoke bed settled for 8 time units
 * at its own dt, then taken over by a solver with dt = 0.9 x 2 / omega_0
 * (the single-spring bound, 5.7 times gf_dem_dt_limit) and the flag set:
 * init accepts it, and the step finds the blow-up (an overlap past
 * diameter_min / 4) and returns GF_ERR_UNSTABLE with the state of the
 * call's start, bit for bit. Without the flag the same bed at that dt
 * is refused at init. At 0.5 x 2 / omega_0 (3.2 x the limit) the flagged
 * run stays in control: GF_OK, overlaps below the settled bed's 6e-3 x 2.
 * Measured: at 0.9 the call from step 40 to 50 failed (at step 40, kept,
 * KE was already 5.8e3 against 1.6e-3 at the start, overlap 0.11; without
 * the watch KE reached 1e5 and overlaps 0.6 within 1000 steps); at 0.5,
 * GF_OK after 4000 steps, overlap 7.7e-4, KE 1.6e-3. The blow-up at 0.9 also
 * inside the one-worker part of a threaded call: a team of two told to
 * leave at once (leave score below zero) hands steps 3 onwards of a call of
 * 100 to one worker, which meets the blow-up there; the state is that of
 * the call's start all the same. */
START_TEST(test_allow_unstable_dt)
{
    gf_scene s = gf_scene_defaults();
    s.drive = GF_SCENE_DRIVE_NONE; s.settle_time = 0.0;
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    ck_assert_int_eq(gf_dem_step(a.d, (long)(8.0 / s.dt)), GF_OK);
    const double ov_settled = gf_dem_get_stats(a.d).max_overlap;
    enum { N = 200 };
    float x[N], y[N], vx[N], vy[N], w[N], d[N];
    gf_dem_view v = gf_dem_get_view(a.d);
    for (int p = 0; p < N; ++p) {
        int k = v.slot[p];
        x[p] = v.x[k]; y[p] = v.y[k]; vx[p] = v.vx[k]; vy[p] = v.vy[k]; w[p] = gf_dem_view_w(&v, k); d[p] = 2.0f * gf_dem_view_r(&v, k);
    }
    free(a.buf);
    const double m = mass_of(&s, s.diameter_min), w0 = sqrt(s.kn / (0.5 * m));
    const double fracs[2] = { 0.9, 0.5 };
    for (int q = 0; q < 2; ++q) {
        gf_scene u = s;
        u.dt = fracs[q] * 2.0 / w0;
        ck_assert(u.dt > 3.0 * gf_dem_dt_limit(&u));
        size_t n = gf_dem_bytes(&u);
        void *buf = malloc(n);
        gf_dem *dm = NULL;
        ck_assert_int_eq(gf_dem_init(&dm, &u, buf, n), GF_ERR_UNSTABLE);
        u.allow_unstable_dt = 1;
        ck_assert_int_eq(gf_dem_init(&dm, &u, buf, n), GF_OK);
        ck_assert_int_eq(gf_dem_set_particles(dm, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = vx, .vy = vy,
                .w = w, .d = d, .max_overlap = 0.05f }), NULL), GF_OK);
        gf_status st = GF_OK;
        long k;
        for (k = 0; k < 4000 && st == GF_OK; k += 10) {
            gf_dem_view b = gf_dem_get_view(dm);
            float y0 = b.y[0], vy0 = b.vy[0];
            long s0 = gf_dem_get_stats(dm).step;
            st = gf_dem_step(dm, 10);
            if (st != GF_OK) {
                gf_dem_view c = gf_dem_get_view(dm);
                ck_assert_int_eq(gf_dem_get_stats(dm).step, s0);
                ck_assert(c.y[0] == y0 && c.vy[0] == vy0);
            }
        }
        gf_dem_stats t = gf_dem_get_stats(dm);
        fprintf(stderr, "allow_unstable_dt at %.1f x 2 / omega_0 (%.2f x the limit): %s after %ld steps, max overlap "
                "%.3g, KE %.3g\n", fracs[q], u.dt / gf_dem_dt_limit(&u), gf_status_str(st), k, t.max_overlap, t.ke);
        if (q == 0) {
            ck_assert_int_eq(st, GF_ERR_UNSTABLE);
            ck_assert_int_eq(gf_dem_init(&dm, &u, buf, n), GF_OK);
            ck_assert_int_eq(gf_dem_set_particles(dm, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = vx,
                    .vy = vy, .w = w, .d = d, .max_overlap = 0.05f }), NULL), GF_OK);
            dm->leave_at = -1;
            gf_dem_view b = gf_dem_get_view(dm);
            const float y0 = b.y[0], vy0 = b.vy[0];
            ck_assert_int_eq(gf_dem_step_threads(dm, 100, 2), GF_ERR_UNSTABLE);
            gf_dem_view c = gf_dem_get_view(dm);
            ck_assert_int_eq(gf_dem_get_stats(dm).step, 0);
            ck_assert(c.y[0] == y0 && c.vy[0] == vy0);
            ck_assert_int_eq(gf_dem_get_stats(dm).solo_steps, 98);
        } else {
            ck_assert_int_eq(st, GF_OK);
            ck_assert_msg(t.max_overlap < 2.0 * ov_settled, "overlap %g", t.max_overlap);
        }
        free(buf);
    }
}
END_TEST

static Suite *extreme_suite(void)
{
    Suite *su = suite_create("dem.extreme");
    TCase *tc = tcase_create("extreme");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_stiff_collisions);
    tcase_add_test(tc, test_stiff_bed);
    tcase_add_test(tc, test_dt_limit);
    tcase_add_test(tc, test_allow_unstable_dt);
    tcase_add_test(tc, test_gamma20);
    tcase_add_test(tc, test_lid_full);
    tcase_add_test(tc, test_column_10000);
    tcase_add_test(tc, test_ratio_1_5);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(extreme_suite)
