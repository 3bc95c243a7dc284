/*
 * Coarse-grained fields against exact and independent results.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "builders.h"

typedef struct rig { gf_dem *d; gf_fields *f; void *b1, *b2; } rig;

static rig make(const gf_scene *s)
{
    rig g;
    size_t n1 = gf_dem_bytes(s), n2 = gf_fields_bytes(s);
    ck_assert_uint_gt(n1, 0);
    ck_assert_uint_gt(n2, 0);
    g.b1 = malloc(n1);
    g.b2 = malloc(n2);
    ck_assert_int_eq(gf_dem_init(&g.d, s, g.b1, n1), GF_OK);
    ck_assert_int_eq(gf_fields_init(&g.f, s, g.b2, n2), GF_OK);
    return g;
}

static void drop(rig *g) { free(g->b1); free(g->b2); }

/* a closed, undriven box without gravity: a sample is the state as placed */
static gf_scene box(int count, double w, double h, double cell, double dmin, double dmax)
{
    gf_scene s = gf_scene_defaults();
    s.count = count;
    s.placement = GF_SCENE_PLACE_FILE;
    s.diameter_min = dmin; s.diameter_max = dmax;
    s.width = w; s.height = h;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.g = 0.0;
    s.settle_time = 0.0;
    s.cell = cell;
    return s;
}

static unsigned lcg(unsigned *s) { *s = *s * 1664525u + 1013904223u; return *s >> 8; }
static double unif(unsigned *s) { return (lcg(s) + 0.5) / 16777216.0; }
static double gauss(unsigned *s) { return sqrt(-2.0 * log(unif(s))) * cos(2.0 * PI * unif(s)); }

/* area by the midpoint rule over 200000 strips: an independent quadrature */
static double strip_area(double x0, double y0, double r, double xa, double xb, double ya, double yb)
{
    const int N = 200000;
    double lo_x = fmax(xa, x0 - r), hi_x = fmin(xb, x0 + r);
    if (hi_x <= lo_x) return 0.0;
    double a = 0.0, h = (hi_x - lo_x) / N;
    for (int k = 0; k < N; ++k) {
        double X = lo_x + (k + 0.5) * h;
        double s = sqrt(r * r - (X - x0) * (X - x0));
        double lo = fmax(y0 - s, ya), hi = fmin(y0 + s, yb);
        if (hi > lo) a += (hi - lo) * h;
    }
    return a;
}

START_TEST(test_disk_rect_area)
{
    const double r = 0.6;
    ck_assert(fabs(gf_fields_disk_rect_area(1, 1, r, -5, 5, -5, 5) - PI * r * r) < 1e-12);
    ck_assert(fabs(gf_fields_disk_rect_area(1, 1, r, 1, 5, -5, 5) - 0.5 * PI * r * r) < 1e-12);
    ck_assert(fabs(gf_fields_disk_rect_area(1, 1, r, 1, 5, 1, 5) - 0.25 * PI * r * r) < 1e-12);
    ck_assert(gf_fields_disk_rect_area(1, 1, r, 2, 5, -5, 5) == 0.0);
    unsigned seed = 7;
    for (int k = 0; k < 200; ++k) {
        double xa = 2.0 * unif(&seed) - 0.3, ya = 2.0 * unif(&seed) - 0.3;
        double xb = xa + 1.5 * unif(&seed), yb = ya + 1.5 * unif(&seed);
        double exact = gf_fields_disk_rect_area(1, 1, r, xa, xb, ya, yb);
        double quad = strip_area(1, 1, r, xa, xb, ya, yb);
        ck_assert_msg(fabs(exact - quad) < 2e-6, "rect [%g %g]x[%g %g]: %g vs quadrature %g", xa, xb, ya, yb, exact,
                      quad);
    }
}
END_TEST

/* A touching square lattice of equal disks, offset from the cells: every
 * interior cell of one lattice spacing holds pi/4 of solid. */
START_TEST(test_lattice_solid_fraction)
{
    enum { NX = 20, NY = 10 };
    gf_scene s = box(NX * NY, 20.0, 12.0, 1.0, 1.0, 1.0);
    rig g = make(&s);
    float x[NX * NY], y[NX * NY], z[NX * NY], d[NX * NY];
    for (int k = 0; k < NX * NY; ++k) {
        x[k] = (float)(0.5 + k % NX);
        y[k] = (float)(0.8 + k / NX);   /* rows straddle the cell rows */
        z[k] = 0.0f; d[k] = 1.0f;
    }
    ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = NX * NY, .x = x, .y = y, .vx = z,
            .vy = z, .d = d, .max_overlap = 1e-4f }), NULL), GF_OK);
    ck_assert_int_eq(gf_dem_step(g.d, 0), GF_OK);
    int added = 0;
    ck_assert_int_eq(gf_fields_sample(g.f, g.d, &added), GF_OK);
    ck_assert_int_eq(added, 1);
    gf_fields_dims k = gf_fields_get_dims(g.f);
    ck_assert_int_eq(k.nx, 20);
    int checked = 0;
    for (int iy = 1; iy < NY - 1; ++iy)
        for (int ix = 0; ix < NX; ++ix) {
            gf_fields_cell_values c;
            ck_assert_int_eq(gf_fields_cell(g.f, 0, ix, iy, &c), GF_OK);
            ck_assert_msg(fabs(c.phi / (PI / 4.0) - 1.0) < 0.01, "cell %d %d: phi %g", ix, iy, c.phi);
            checked++;
        }
    ck_assert_int_eq(checked, NX * (NY - 2));
    drop(&g);
}
END_TEST

/* random disks in a closed box with random velocities */
static rig random_box(unsigned seed, float vx0, float vy0, double spread, float *xs, float *ys)
{
    gf_scene s = box(300, 30.0, 30.0, 1.0, 0.8, 1.2);
    rig g = make(&s);
    float x[300], y[300], vx[300], vy[300], d[300];
    for (int k = 0; k < 300; ++k) {        /* a jittered 20 x 15 lattice: no overlaps */
        d[k] = (float)(0.8 + 0.4 * unif(&seed));
        x[k] = (float)(1.5 * (k % 20) + 0.8 + 0.1 * unif(&seed));
        y[k] = (float)(1.5 * (k / 20) + 0.8 + 0.1 * unif(&seed));
        vx[k] = vx0 + (float)(spread * gauss(&seed));
        vy[k] = vy0 + (float)(spread * gauss(&seed));
        if (xs) { xs[k] = vx[k]; ys[k] = vy[k]; }
    }
    ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = 300, .x = x, .y = y, .vx = vx, .vy = vy,
            .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
    ck_assert_int_eq(gf_dem_step(g.d, 0), GF_OK);
    return g;
}

START_TEST(test_momentum_sum)
{
    float vx[300], vy[300];
    rig g = random_box(11, 0.1f, -0.05f, 0.5, vx, vy);
    ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
    gf_dem_view v = gf_dem_get_view(g.d);
    double px = 0.0, py = 0.0, M = 0.0;
    for (int k = 0; k < v.n; ++k) { px += v.m[k] * v.vx[k]; py += v.m[k] * v.vy[k]; M += v.m[k]; }
    gf_fields_dims k = gf_fields_get_dims(g.f);
    double cpx = 0.0, cpy = 0.0, cm = 0.0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            gf_fields_cell(g.f, 0, ix, iy, &c);
            cpx += c.mass * c.vx; cpy += c.mass * c.vy; cm += c.mass;
        }
    ck_assert_msg(fabs(cm - M) < 1e-6 * M, "mass %g vs %g", cm, M);
    ck_assert_msg(fabs(cpx - px) < 1e-5 && fabs(cpy - py) < 1e-5, "momentum (%g %g) vs (%g %g)", cpx, cpy, px, py);
    drop(&g);
}
END_TEST

START_TEST(test_uniform_translation)
{
    rig g = random_box(12, 0.3f, -0.2f, 0.0, NULL, NULL);
    ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
    gf_fields_dims k = gf_fields_get_dims(g.f);
    int occupied = 0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            gf_fields_cell(g.f, 0, ix, iy, &c);
            if (c.mass < 1e-3) continue;
            occupied++;
            ck_assert_msg(fabs(c.vx - 0.3) < 1e-5 && fabs(c.vy + 0.2) < 1e-5, "cell %d %d: u = (%g, %g)", ix, iy,
                          c.vx, c.vy);
            ck_assert_msg(c.T < 1e-6, "cell %d %d: T = %g", ix, iy, c.T);
        }
    ck_assert_int_gt(occupied, 300);
    drop(&g);
}
END_TEST

/* Velocities drawn from a Maxwellian of variance sigma^2 per component: one
 * cell over the whole box (mean removed, so the within-cell estimate is
 * biased by (N - 1) / N only), twenty realisations. */
START_TEST(test_maxwellian_temperature)
{
    const double sigma = 0.2;
    double T = 0.0;
    const int R = 20;
    for (int rr = 0; rr < R; ++rr) {
        gf_scene s = box(300, 30.0, 30.0, 30.0, 0.8, 1.2);
        rig g = make(&s);
        unsigned seed = 100u + (unsigned)rr;
        float x[300], y[300], vx[300], vy[300], d[300];
        for (int k = 0; k < 300; ++k) {
            d[k] = 1.0f;   /* equal masses: the mass-weighted mean is the plain mean */
            x[k] = (float)(1.5 * (k % 20) + 0.8);
            y[k] = (float)(1.5 * (k / 20) + 0.8);
            vx[k] = (float)(sigma * gauss(&seed));
            vy[k] = (float)(sigma * gauss(&seed));
        }
        ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = 300, .x = x, .y = y, .vx = vx,
                .vy = vy, .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
        ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
        gf_fields_cell_values c;
        gf_fields_cell(g.f, 0, 0, 0, &c);
        T += c.T / R;
        drop(&g);
    }
    double expect = sigma * sigma * (1.0 - 1.0 / 300.0);
    /* standard error of the mean of 6000 squared normals: sqrt(2 / 6000) = 1.8 % */
    ck_assert_msg(fabs(T / expect - 1.0) < 0.055, "T %g, expected %g", T, expect);
}
END_TEST

/* Two accumulators merged equal one that saw every sample, bit for bit. */
START_TEST(test_merge_exact)
{
    rig a = random_box(21, 0.0f, 0.0f, 0.5, NULL, NULL), b = random_box(22, 0.1f, 0.0f, 0.3, NULL, NULL);
    gf_scene s = box(300, 30.0, 30.0, 1.0, 0.8, 1.2);
    size_t n = gf_fields_bytes(&s);
    void *bw = malloc(n), *bh = malloc(n);
    gf_fields *whole, *half;
    ck_assert_int_eq(gf_fields_init(&whole, &s, bw, n), GF_OK);
    ck_assert_int_eq(gf_fields_init(&half, &s, bh, n), GF_OK);
    for (int k = 0; k < 3; ++k) {
        ck_assert_int_eq(gf_fields_sample(whole, a.d, NULL), GF_OK);
        ck_assert_int_eq(gf_fields_sample(a.f, a.d, NULL), GF_OK);
        ck_assert_int_eq(gf_dem_step(a.d, 50), GF_OK);
    }
    for (int k = 0; k < 2; ++k) {
        ck_assert_int_eq(gf_fields_sample(whole, b.d, NULL), GF_OK);
        ck_assert_int_eq(gf_fields_sample(b.f, b.d, NULL), GF_OK);
        ck_assert_int_eq(gf_dem_step(b.d, 50), GF_OK);
    }
    ck_assert_int_eq(gf_fields_merge(half, b.f), GF_OK);   /* in the other order */
    ck_assert_int_eq(gf_fields_merge(half, a.f), GF_OK);
    gf_fields_dims k = gf_fields_get_dims(whole);
    ck_assert(memcmp(gf_fields_sums(whole), gf_fields_sums(half), sizeof(int64_t) * k.nsums) == 0);
    ck_assert_int_eq(gf_fields_samples(half, -1), 5);
    /* grids that differ do not merge */
    gf_scene s2 = s;
    s2.cell = 1.5;
    size_t n2 = gf_fields_bytes(&s2);
    void *b2 = malloc(n2);
    gf_fields *other;
    ck_assert_int_eq(gf_fields_init(&other, &s2, b2, n2), GF_OK);
    ck_assert_int_eq(gf_fields_merge(half, other), GF_ERR_ARG);
    free(b2); free(bw); free(bh); drop(&a); drop(&b);
}
END_TEST

/* A bed at rest: the floor and the friction of the side walls carry its
 * weight (the side walls can hold part of it, or press it down, depending on
 * how the bed came to rest), and the side walls push equally hard. */
START_TEST(test_floor_carries_weight)
{
    gf_scene s = gf_scene_defaults();
    s.count = 200; s.width = 20.0;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.settle_time = 0.0;
    rig g = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(g.d), GF_OK);
    ck_assert_int_eq(gf_dem_step(g.d, 120000), GF_OK);   /* falls and comes to rest */
    for (int k = 0; k < 10; ++k) {
        ck_assert_int_eq(gf_dem_step(g.d, 100), GF_OK);
        ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
    }
    gf_fields_dims k = gf_fields_get_dims(g.f);
    double F = 0.0, side = 0.0, lift = 0.0;
    for (int q = 0; q < k.nx; ++q) {
        double fn, ft;
        gf_fields_wall(g.f, 0, GF_FIELDS_WALL_FLOOR, q, &fn, &ft);
        F += fn;
    }
    for (int q = 0; q < k.ny; ++q) {
        double fl, fr, tl, tr;
        gf_fields_wall(g.f, 0, GF_FIELDS_WALL_LEFT, q, &fl, &tl);
        gf_fields_wall(g.f, 0, GF_FIELDS_WALL_RIGHT, q, &fr, &tr);
        side += fl - fr;
        lift += tl - tr;   /* tangents: +y on the left wall, -y on the right */
    }
    gf_dem_view v = gf_dem_get_view(g.d);
    double M = 0.0;
    for (int q = 0; q < v.n; ++q) M += v.m[q];
    gf_dem_stats st = gf_dem_get_stats(g.d);
    ck_assert_msg(fabs((F + lift) / (M * s.g) - 1.0) < 0.01, "floor %g + side-wall friction %g, weight %g (ke %g)", F,
                  lift, M * s.g, st.ke);
    ck_assert_msg(fabs(side) < 0.01 * M * s.g, "side walls push unevenly: %g", side);
    drop(&g);
}
END_TEST

/* One disk over several cells: the area of every cell is the exact overlap
 * (to the 2^-24 of the fixed point), on a coarse and a fine grid. */
START_TEST(test_sample_cell_areas)
{
    const double cells[2] = { 1.0, 0.25 };
    for (int g2 = 0; g2 < 2; ++g2) {
        gf_scene s = box(1, 10.0, 10.0, cells[g2], 0.8, 1.2);
        rig g = make(&s);
        float x = 4.3f, y = 5.7f, vx = 0.0f, vy = 0.0f, d = 1.17f;
        ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = 1, .x = &x, .y = &y, .vx = &vx,
                .vy = &vy, .d = &d, .max_overlap = 0.0f }), NULL), GF_OK);
        ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
        gf_fields_dims k = gf_fields_get_dims(g.f);
        double total = 0.0;
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_fields_cell_values c;
                gf_fields_cell(g.f, 0, ix, iy, &c);
                double a = c.phi * k.cx * k.cy;
                double e = gf_fields_disk_rect_area(x, y, 0.5 * d, ix * k.cx, (ix + 1) * k.cx, iy * k.cy, (iy + 1) * k.cy);
                ck_assert_msg(fabs(a - e) < 1e-7, "cell %g: (%d, %d) area %.9g, exact %.9g", k.cx, ix, iy, a, e);
                total += a;
            }
        ck_assert_msg(fabs(total - 0.25 * PI * (double)d * d) < 1e-6, "disk area %g", total);
        drop(&g);
    }
}
END_TEST

/* Dissipation: summed over a whole binary collision (sampled every step), the
 * power the accumulator records equals the kinetic energy the pair lost,
 * head-on without friction (where it is the normal dashpot alone) and
 * oblique with friction (rotation counted; the spring's energy left when the
 * contact opens is lost too, and is small). */
START_TEST(test_collision_dissipation)
{
    for (int oblique = 0; oblique < 2; ++oblique) {
        gf_scene s = box(2, 20.0, 20.0, 1.0, 0.8, 1.2);
        if (!oblique) s.mu = 0.0;
        rig g = make(&s);
        float x[2] = { 9.0f, 10.05f }, y[2] = { 10.0f, oblique ? 10.4f : 10.0f };
        float vx[2] = { 0.5f, -0.5f }, vy[2] = { 0.0f, 0.0f }, d[2] = { 1.0f, 1.0f };
        ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = 2, .x = x, .y = y, .vx = vx,
                .vy = vy, .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
        ck_assert_int_eq(gf_dem_step(g.d, 0), GF_OK);
        gf_dem_stats a = gf_dem_get_stats(g.d);
        const int steps = 4000;
        for (int k = 0; k < steps; ++k) {
            ck_assert_int_eq(gf_dem_step(g.d, 1), GF_OK);
            ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
        }
        gf_dem_stats b = gf_dem_get_stats(g.d);
        gf_fields_dims k = gf_fields_get_dims(g.f);
        double P = 0.0;   /* mean dissipated power over the samples */
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_fields_cell_values c;
                gf_fields_cell(g.f, 0, ix, iy, &c);
                P += c.diss * k.cx * k.cy;
            }
        double lost = (a.ke + a.ke_rot) - (b.ke + b.ke_rot), recorded = P * steps * s.dt;
        ck_assert_msg(lost > 0.05 * a.ke, "no collision happened (lost %g of %g)", lost, a.ke);
        ck_assert_msg(fabs(recorded / lost - 1.0) < (oblique ? 0.03 : 0.01), "%s: dissipation %g, energy lost %g",
                      oblique ? "oblique" : "head-on", recorded, lost);
        drop(&g);
    }
}
END_TEST

/* Cell fields added as a continuum model's sample come back as given
 * (mass-weighted: velocity and stress exact to the fixed point, T = 0). */
START_TEST(test_add_cells)
{
    gf_scene s = box(1, 8.0, 6.0, 1.0, 0.8, 1.2);
    size_t nb = gf_fields_bytes(&s);
    void *b = malloc(nb);
    gf_fields *f;
    ck_assert_int_eq(gf_fields_init(&f, &s, b, nb), GF_OK);
    gf_fields_dims k = gf_fields_get_dims(f);
    float phi[48], vx[48], vz[48], sxx[48], sxy[48], syy[48];
    ck_assert_int_eq(k.nx * k.ny, 48);
    for (int c = 0; c < 48; ++c) {
        phi[c] = 0.1f + 0.015f * c; vx[c] = 0.01f * c - 0.2f; vz[c] = 0.3f - 0.02f * c;
        sxx[c] = 2.0f + c; sxy[c] = -0.5f * c; syy[c] = 3.0f - c;
    }
    ck_assert_int_eq(gf_fields_add_cells(f, 0, (&(gf_fields_cells_desc){ .rho_s = 1.5, .phi = phi, .vx = vx, .vz = vz,
            .sxx = sxx, .sxy = sxy, .syy = syy })), GF_OK);
    ck_assert_int_eq(gf_fields_add_cells(f, 0, (&(gf_fields_cells_desc){ .rho_s = 1.5, .phi = phi, .vx = vx, .vz = vz,
            .sxx = sxx, .sxy = sxy, .syy = syy })), GF_OK);
    for (int c = 0; c < 48; ++c) {
        gf_fields_cell_values q;
        gf_fields_cell(f, 0, c % k.nx, c / k.nx, &q);
        ck_assert(fabs(q.phi - phi[c]) < 1e-6 && fabs(q.vx - vx[c]) < 1e-6 && fabs(q.vy - vz[c]) < 1e-6);
        ck_assert(fabs(q.sxx - sxx[c]) < 1e-5 && fabs(q.sxy - sxy[c]) < 1e-5 && fabs(q.syy - syy[c]) < 1e-5);
        ck_assert(q.T < 1e-6);
    }
    ck_assert_int_eq(gf_fields_samples(f, 0), 2);
    phi[7] = NAN;
    ck_assert_int_eq(gf_fields_add_cells(f, 0, (&(gf_fields_cells_desc){ .rho_s = 1.5, .phi = phi, .vx = vx,
            .vz = vz })), GF_ERR_NANINF);
    ck_assert_int_eq(gf_fields_samples(f, 0), 2);   /* nothing added */
    ck_assert_int_eq(gf_fields_add_cells(f, 1, (&(gf_fields_cells_desc){ .rho_s = 1.5, .phi = phi, .vx = vx,
            .vz = vz })), GF_ERR_ARG);  /* one frame only */
    free(b);
}
END_TEST

/* Non-square cells: width 5 with cell 2 gives nx = round(2.5) = 3 cells of
 * cx = 5/3 across and cy = 2 up (cx / cy = 0.83). Disks wholly inside a cell
 * give it pi r^2 / (cx cy) each; one disk straddling a vertical cell edge
 * is split as the independent strip quadrature gives. Tolerance 1e-6 on
 * phi: the fixed point rounds each share to 2^-24 (6e-8), the quadrature is
 * good to 2e-6 in area (/ 3.3 cell area); a cx^2 normalisation would be off
 * by cy / cx - 1 = 20 %. The total solid area is the sum of the disk areas. */
START_TEST(test_nonsquare_cells_phi)
{
    enum { N = 6 };
    gf_scene s = box(N, 5.0, 8.0, 2.0, 0.8, 1.2);
    rig g = make(&s);
    gf_fields_dims k = gf_fields_get_dims(g.f);
    ck_assert_int_eq(k.nx, 3);
    ck_assert_int_eq(k.ny, 4);
    ck_assert(fabs(k.cx - 5.0 / 3.0) < 1e-12 && fabs(k.cy - 2.0) < 1e-12);
    /* cells (0,0), (1,0) twice, (2,1), (1,2) inside; the last straddles x = cx at row 3 */
    const int cix[N - 1] = { 0, 1, 1, 2, 1 }, ciy[N - 1] = { 0, 0, 0, 1, 2 };
    float x[N] = { 0.8f, 2.2f, 2.8f, 4.2f, 2.5f, 1.9f }, y[N] = { 1.1f, 0.8f, 1.45f, 2.9f, 5.0f, 7.0f };
    float v[N] = { 0 }, d[N] = { 1.2f, 0.8f, 0.9f, 1.1f, 1.0f, 1.2f };
    ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = N, .x = x, .y = y, .vx = v, .vy = v,
            .d = d, .max_overlap = 0.0f }), NULL), GF_OK);
    ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
    const double A = k.cx * k.cy;
    double expect[3 * 4] = { 0 }, disks = 0.0;
    for (int p = 0; p < N - 1; ++p) {
        double r = 0.5 * (double)d[p];
        /* wholly inside its cell */
        ck_assert(x[p] - r > cix[p] * k.cx && x[p] + r < (cix[p] + 1) * k.cx);
        ck_assert(y[p] - r > ciy[p] * k.cy && y[p] + r < (ciy[p] + 1) * k.cy);
        expect[ciy[p] * 3 + cix[p]] += PI * r * r / A;
    }
    const double rs = 0.5 * (double)d[N - 1];
    for (int ix = 0; ix < 3; ++ix)
        expect[3 * 3 + ix] += strip_area(x[N - 1], y[N - 1], rs, ix * k.cx, (ix + 1) * k.cx, 3 * k.cy, 4 * k.cy) / A;
    ck_assert(expect[9] > 0.05 && expect[10] > 0.05);   /* it does straddle */
    for (int p = 0; p < N; ++p) disks += 0.25 * PI * (double)d[p] * d[p];
    double total = 0.0;
    for (int iy = 0; iy < 4; ++iy)
        for (int ix = 0; ix < 3; ++ix) {
            gf_fields_cell_values c;
            ck_assert_int_eq(gf_fields_cell(g.f, 0, ix, iy, &c), GF_OK);
            ck_assert_msg(fabs(c.phi - expect[iy * 3 + ix]) < 1e-6, "cell %d %d: phi %.9g, expected %.9g", ix, iy, c.phi,
                          expect[iy * 3 + ix]);
            total += c.phi * A;
        }
    ck_assert_msg(fabs(total - disks) < 1e-6, "solid area %.9g, disks %.9g", total, disks);
    drop(&g);
}
END_TEST

/* Two unequal disks (r 0.6 and 0.4) pressed together at rest, no gravity,
 * branch at 37 degrees: the contact belongs to the cell of the contact point,
 * r_j / (r_i + r_j) of the branch from j (cell (4, 5)); the point r_i / (r_i + r_j)
 * of the way lies in cell (5, 6). That cell alone gets the contact stress
 * F l (x) l / (|l| A), F = kn (r_i + r_j - |l|) the linear spring (velocities
 * 0: no dashpot, no kinetic stress); it matches the solver's force on the
 * disk too. Tolerance 1e-4 relative: float positions and force (the overlap
 * 0.02 is a difference of floats near 1); every other cell is 0 to 1e-9. */
START_TEST(test_contact_point_unequal)
{
    gf_scene s = box(2, 10.0, 10.0, 1.0, 0.8, 1.2);
    rig g = make(&s);
    const double l0 = 0.98, ux = 0.8, uy = 0.6;
    float x[2] = { 4.6f, (float)(4.6 + l0 * ux) }, y[2] = { 5.7f, (float)(5.7 + l0 * uy) };
    float v[2] = { 0.0f, 0.0f }, d[2] = { 0.8f, 1.2f };
    ck_assert_int_eq(gf_dem_set_particles(g.d, (&(gf_dem_particles_desc){ .n = 2, .x = x, .y = y, .vx = v, .vy = v,
            .d = d, .max_overlap = 0.05f }), NULL), GF_OK);
    ck_assert_int_eq(gf_dem_step(g.d, 0), GF_OK);
    ck_assert_int_eq(gf_dem_get_stats(g.d).contacts, 1);
    ck_assert_int_eq(gf_fields_sample(g.f, g.d, NULL), GF_OK);
    gf_dem_view vw = gf_dem_get_view(g.d);
    const int j = vw.slot[0], i = vw.slot[1];   /* j the small disk */
    double lx = (double)vw.x[i] - vw.x[j], ly = (double)vw.y[i] - vw.y[j], l = sqrt(lx * lx + ly * ly);
    double ri = gf_dem_view_r(&vw, i), rj = gf_dem_view_r(&vw, j);
    ck_assert(fabs(ri - 0.6) < 1e-6 && fabs(rj - 0.4) < 1e-6);
    double F = s.kn * (ri + rj - l);
    ck_assert_msg(fabs(vw.fx[i] - F * lx / l) < 1e-4 * F && fabs(vw.fy[i] - F * ly / l) < 1e-4 * F,
                  "force on the disk (%g %g), spring %g", vw.fx[i], vw.fy[i], F);
    /* the right and the wrong contact point, in cells */
    double s0 = rj / (ri + rj), s1 = ri / (ri + rj);
    ck_assert_int_eq((int)floor(vw.x[j] + s0 * lx), 4);
    ck_assert_int_eq((int)floor(vw.y[j] + s0 * ly), 5);
    ck_assert_int_eq((int)floor(vw.x[j] + s1 * lx), 5);
    ck_assert_int_eq((int)floor(vw.y[j] + s1 * ly), 6);
    gf_fields_dims k = gf_fields_get_dims(g.f);
    const double A = k.cx * k.cy;
    const double exx = F * lx * lx / l / A, exy = F * lx * ly / l / A, eyy = F * ly * ly / l / A;
    double txx = 0.0, txy = 0.0, tyy = 0.0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            ck_assert_int_eq(gf_fields_cell(g.f, 0, ix, iy, &c), GF_OK);
            txx += c.sxx; txy += c.sxy; tyy += c.syy;
            if (ix == 4 && iy == 5) {
                ck_assert_msg(fabs(c.sxx - exx) < 1e-4 * exx && fabs(c.sxy - exy) < 1e-4 * exx &&
                                  fabs(c.syy - eyy) < 1e-4 * exx,
                              "contact cell: s = (%g %g %g), expected (%g %g %g)", c.sxx, c.sxy, c.syy, exx, exy, eyy);
            } else {
                ck_assert_msg(fabs(c.sxx) < 1e-9 && fabs(c.sxy) < 1e-9 && fabs(c.syy) < 1e-9,
                              "cell %d %d has stress (%g %g %g)", ix, iy, c.sxx, c.sxy, c.syy);
            }
        }
    /* the total: the virial sum over the one contact over the cell area */
    ck_assert(fabs(txx - exx) < 1e-4 * exx && fabs(txy - exy) < 1e-4 * exx && fabs(tyy - eyy) < 1e-4 * exx);
    drop(&g);
}
END_TEST

START_TEST(test_bad_grid)
{
    gf_scene s = gf_scene_defaults();
    s.cell = 0.1 * s.diameter_min;          /* finer than a quarter of the smallest disk */
    gf_fault is;
    ck_assert_int_eq(gf_scene_check(&s, &is), GF_ERR_ARG);
    ck_assert_str_eq(is.key, "grid.cell");
    ck_assert_uint_eq(gf_fields_bytes(&s), 0);
    char buf[256];
    gf_fields *f;
    ck_assert_int_eq(gf_fields_init(&f, &s, buf, sizeof buf), GF_ERR_ARG);
    s = gf_scene_defaults();
    s.frames_per_cycle = 0;
    ck_assert_int_eq(gf_scene_check(&s, &is), GF_ERR_ARG);
    ck_assert_str_eq(is.key, "run.frames_per_cycle");
    ck_assert_uint_eq(gf_fields_bytes(&s), 0);
    s = gf_scene_defaults();
    ck_assert_int_eq(gf_fields_init(&f, &s, buf, sizeof buf), GF_ERR_CAPACITY);  /* buffer too small */
}
END_TEST

static Suite *fields_suite(void)
{
    Suite *su = suite_create("fields");
    TCase *tc = tcase_create("fields");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_disk_rect_area);
    tcase_add_test(tc, test_lattice_solid_fraction);
    tcase_add_test(tc, test_momentum_sum);
    tcase_add_test(tc, test_uniform_translation);
    tcase_add_test(tc, test_maxwellian_temperature);
    tcase_add_test(tc, test_merge_exact);
    tcase_add_test(tc, test_floor_carries_weight);
    tcase_add_test(tc, test_sample_cell_areas);
    tcase_add_test(tc, test_collision_dissipation);
    tcase_add_test(tc, test_add_cells);
    tcase_add_test(tc, test_bad_grid);
    tcase_add_test(tc, test_nonsquare_cells_phi);
    tcase_add_test(tc, test_contact_point_unequal);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(fields_suite)
