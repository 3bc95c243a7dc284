/*
 * The library's calibration (gf_calib_fit, include/granflow/calib.h, which
 * granflow calibrate and envelope run) against synthetic accumulators. The
 * scenes are read by the tools' parser; the accumulators, the fit and the
 * hydro configuration go through the public API alone.
 *
 * test_recovers_laws: fields that follow the model's laws exactly in the
 * calibrator's own discrete terms (shear stress eta(rho) times the central
 * difference it measures, side-wall forces eta(rho) times its wall
 * gradient) on unit cells: the fit must return the laws' parameters (the
 * fixed point of the sums rounds at 2^-24). Being built from the
 * calibrator's formulas on cell = 1, it cannot see a cell size missing.
 *
 * test_analytic_flow: an analytic flow with exact derivatives on non-unit,
 * non-square cells, against the truncation error the calibrator's
 * differences must show (see there).
 */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "scene_io.h"

static const char SCENE[] =
    "[scene]\nname = synth\ndimension = 2\nseed = 1\n"
    "[particles]\ncount = 200\ndiameter_min = 0.8\ndiameter_max = 1.2\nareal_density = 1.2732395447351628\n"
    "placement = lattice\nlattice_spacing = 1.25\nlattice_jitter = 0.02\n"
    "[contact]\nmodel = hooke_history\nkn = 1e5\ngamma_n = 63.4\nkt = 28571\ngamma_t = 31.7\nmu = 0.5\n"
    "[container]\nwidth = 24\nheight = 20\n[drive]\nmode = vertical\ngamma = 2\nperiod = 7\n[gravity]\ng = 1\n"
    "[run]\ndt = 1.4e-4\nsettle_time = 1\ncycles = 1\nframes_per_cycle = 4\n[grid]\ncell = 1\n";

static const double P0 = 1.2, RHO_C = 0.85, C = 0.15, ETA0 = 2.5, PI = 3.14159265358979323846;

static double phi_at(int ix, int iy) { return 0.80 - 0.28 * iy / 19.0 + 0.004 * ((ix * 7 + iy * 3) % 5); }
static double vz_at(int ix) { return 0.2 * sin(2.0 * PI * (ix + 0.5) / 24.0); }
static double shape(double phi) { return exp(C / (1.0 - phi / RHO_C)); }
static int64_t fx(double v) { return (int64_t)llround(v * 16777216.0); }

/* an empty accumulator of the scene text's grid, in a buffer of its own */
typedef struct synth { scene_file sf; gf_fields *f; void *fbuf; } synth;

static void synth_new(synth *y, const char *name, const char *text)
{
    char err[2048];
    ck_assert_msg(scene_parse(&y->sf, name, text, NULL, 0, err, sizeof err) == 0, "%s", err);
    size_t nb = gf_fields_bytes(&y->sf.s);
    ck_assert_uint_gt(nb, 0);
    y->fbuf = malloc(nb);
    ck_assert_ptr_nonnull(y->fbuf);
    ck_assert_int_eq(gf_fields_init(&y->f, &y->sf.s, y->fbuf, nb), GF_OK);
}

static void synth_free(synth *y)
{
    free(y->fbuf);
    scene_free(&y->sf);
}

/* gf_calib_fit of the cycle average in a buffer of the size it asks for;
 * the buffer (which r->tau_wall, r->eta_grad point into) is the caller's to free */
static void *calib(const synth *y, gf_calib_result *r)
{
    size_t nb = gf_calib_bytes(y->f, -1, -1);
    ck_assert_uint_gt(nb, 0);
    void *buf = malloc(nb);
    ck_assert_ptr_nonnull(buf);
    ck_assert_int_eq(gf_calib_fit(y->f, &y->sf.s, -1, -1, buf, nb, r), GF_OK);
    return buf;
}

/* the accumulator of test_recovers_laws: the laws exactly, in the
 * calibrator's own discrete terms, one sample in frame 0 */
static void fill_laws(synth *y)
{
    gf_fields_dims k = gf_fields_get_dims(y->f);
    ck_assert_int_eq(k.nx, 24);
    ck_assert_int_eq(k.ny, 20);
    int64_t *s = gf_fields_sums_mut(y->f);
    s[0] = 1;   /* one sample, in frame 0 */
    int64_t *cells = s + 1, *walls = cells + (size_t)k.nx * k.ny * GF_FIELDS_SUM_COUNT;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            int64_t *c = cells + ((size_t)iy * k.nx + ix) * GF_FIELDS_SUM_COUNT;
            double phi = phi_at(ix, iy), M = 1.2732395447351628 * phi, v = vz_at(ix);
            double rate = ix > 0 && ix + 1 < k.nx ? (vz_at(ix + 1) - vz_at(ix - 1)) / 2.0 : 0.0;
            double p = P0 / (1.0 - phi / RHO_C), eta = ETA0 * shape(phi);
            c[GF_FIELDS_SUM_AREA] = fx(phi);
            c[GF_FIELDS_SUM_MASS] = fx(M);
            c[GF_FIELDS_SUM_PY] = fx(M * v);
            c[GF_FIELDS_SUM_KYY] = fx(M * v * v);
            c[GF_FIELDS_SUM_CXX] = fx(p);
            c[GF_FIELDS_SUM_CYY] = fx(p);
            c[GF_FIELDS_SUM_CXY] = fx(-eta * rate);   /* sigma_xz = eta rate, s = -sigma */
        }
    for (int side = 0; side < 2; ++side)
        for (int iy = 0; iy < k.ny; ++iy) {
            int i0 = side ? k.nx - 1 : 0, i1 = side ? k.nx - 2 : 1;
            double tau = ETA0 * shape(phi_at(i0, iy)) * fabs(vz_at(i1) - vz_at(i0));
            walls[2 * (2 * k.nx + side * k.ny + iy) + 1] = fx(side ? -tau : tau);
        }
}

START_TEST(test_recovers_laws)
{
    synth y;
    synth_new(&y, "synth.ini", SCENE);
    fill_laws(&y);
    gf_fields_dims k = gf_fields_get_dims(y.f);
    gf_calib_result r;
    void *buf = calib(&y, &r);
    ck_assert_int_eq(r.st_pressure, GF_OK);
    ck_assert_int_eq(r.st_visc, GF_OK);
    ck_assert_msg(fabs(r.p0 / P0 - 1) < 1e-5 && fabs(r.rho_c / RHO_C - 1) < 1e-6, "p0 %.9g rho_c %.9g", r.p0, r.rho_c);
    ck_assert_msg(fabs(r.c / C - 1) < 1e-4 && fabs(r.eta0 / ETA0 - 1) < 1e-4, "c %.9g eta0 %.9g", r.c, r.eta0);
    ck_assert_msg(fabs(r.eta0_wall / ETA0 - 1) < 1e-4, "eta0 at the walls %.9g", r.eta0_wall);
    ck_assert_int_gt(r.n_pressure, 100);
    ck_assert_int_gt(r.n_visc, 50);
    ck_assert_int_eq(r.n_wall, 2 * k.ny);
    free(buf);
    synth_free(&y);
}
END_TEST

/*
 * An analytic flow, independent of the calibrator's discrete formulas, on
 * cells that are neither unit nor square (cx = width / nx differs from
 * cy = [grid] cell), so a cell size dropped, doubled or swapped in
 * src/calib/calib.c changes what it measures.
 *
 * The flow (container frame, x from the left wall, z above the floor, W the
 * width, values taken at the cell centres; a sampled one, not a solution of
 * the momentum equation: the calibrator tests the laws locally):
 *   phi(z) = 0.80 - 0.014 z                      (0.52 .. 0.80 < rho_c)
 *   v_z(x) = v_w + U (sin(k x) + k b),   k = pi / W
 *   v_x(x, z) = V sin(k x) sin(q z),     q = theta / cy,  theta = k cx
 * v_w the side walls' velocity in the floor's frame (they stay in the lab
 * while the floor moves: -A omega sin(omega t)); v_z meets the Navier
 * condition v - v_w = b |dv_z/dx| at both side walls (slip length b), v_x
 * vanishes on them. Laws: p = p0 / (1 - phi/rho_c) as the mean stress;
 * sigma_xz = eta(phi) (dv_x/dz + dv_z/dx) with the EXACT derivatives;
 * the side walls' tangential force per wall cell = the exact wall stress
 * eta(phi) U k times the cell's height cy, directed against the slip.
 *
 * What the calibrator must see, from its central differences: for a sine,
 * [sin(k(x + h)) - sin(k(x - h))] / 2h = k cos(kx) sin(kh) / (kh), so with
 * the wavenumbers chosen so that k cx = q cy = theta both terms of the shear
 * rate come out as the exact rate times sin(theta)/theta in every cell:
 * c is unchanged and eta0 is ETA0 theta / sin(theta), an O(h^2) truncation
 * of theta^2/6 (7e-4 for cell 0.5, 6e-3 for cell 1.5). At the wall it
 * takes |v_1 - v_0| / cx = U k cos(theta) sin(theta/2) / (theta/2) (the
 * gradient at x = cx instead of the wall; the sine has no curvature at the
 * wall, so this too is O(h^2)): eta0_wall = ETA0 / (cos(theta) sinc(theta/2)).
 * The slip fit takes the first cell's velocity, at x = cx/2, for the
 * wall's: it returns b + sin(theta/2)/k (about b + cx/2), times the bulk
 * eta0's factor theta/sin(theta) and eta(mean phi) / mean(eta) over the wall
 * cells (it forms eta at the mean wall density; eta is convex in phi, so
 * that ratio is below 1). The remaining error is the sums' rounding at
 * 2^-24: a velocity difference of 0.03 between cells of mass 0.25 (cell
 * 0.5) is rounded to about 1e-5 of itself, so the tolerance is 1e-4.
 */
typedef struct analytic { double width, cell; } analytic;

static const analytic FLOWS[] = { { 24.2, 0.5 }, { 24.72, 1.5 } };   /* cx 0.5042 (nx 48), 1.545 (nx 16) */
static const double U_Z = 0.2, V_X = 0.1, SLIP_B = 1.0, GAMMA = 2.0, PERIOD = 7.0;
enum { FRAMES = 10, FRAME = 1 };   /* one sample in frame 1: omega t = 0.3 pi, where sin and cos differ */

static double eta_of(double phi) { return ETA0 * shape(phi); }
static double phi_of(double z) { return 0.80 - 0.014 * z; }

START_TEST(test_analytic_flow)
{
    const analytic *a = &FLOWS[_i];
    char text[2048];
    snprintf(text, sizeof text,
             "[scene]\nname = analytic\ndimension = 2\nseed = 1\n"
             "[particles]\ncount = 200\ndiameter_min = 0.8\ndiameter_max = 1.2\nareal_density = 1.2732395447351628\n"
             "placement = lattice\nlattice_spacing = 1.25\nlattice_jitter = 0.02\n"
             "[contact]\nmodel = hooke_history\nkn = 1e5\ngamma_n = 63.4\nkt = 28571\ngamma_t = 31.7\nmu = 0.5\n"
             "[container]\nwidth = %.17g\nheight = 20\n[drive]\nmode = vertical\ngamma = %.17g\nperiod = %.17g\n"
             "[gravity]\ng = 1\n[run]\ndt = 1.4e-4\nsettle_time = 1\ncycles = 1\nframes_per_cycle = %d\n"
             "[grid]\ncell = %.17g\n", a->width, GAMMA, PERIOD, FRAMES, a->cell);
    synth y;
    synth_new(&y, "analytic.ini", text);
    const gf_fields_dims k = gf_fields_get_dims(y.f);
    const int nx = k.nx, ny = k.ny;
    const double cx = a->width / nx, cy = a->cell, A = cx * cy, W = a->width;
    ck_assert_int_eq(nx, (int)floor(a->width / a->cell + 0.5));
    ck_assert_int_eq(ny, (int)ceil(20.0 / a->cell));
    ck_assert(fabs(k.cx - cx) < 1e-12 && fabs(k.cy - cy) < 1e-12);
    ck_assert(fabs(cx / cy - 1.0) > 0.008);   /* not square */
    const double kx = PI / W, theta = kx * cx, kz = theta / cy;
    /* the side walls in the floor's frame at the frame's centre: the floor
     * moves as A (1 - cos(omega t)), A = Gamma g / omega^2 */
    const double om = 2.0 * PI / PERIOD, tmid = (FRAME + 0.5) * PERIOD / FRAMES;
    const double vw = -(GAMMA * 1.0 / om) * sin(om * tmid);
    int64_t *base = gf_fields_sums_mut(y.f) + (size_t)FRAME * (1 + (size_t)nx * ny * GF_FIELDS_SUM_COUNT + 2 * (size_t)k.wall_cells);
    base[0] = 1;
    int64_t *cells = base + 1, *walls = cells + (size_t)nx * ny * GF_FIELDS_SUM_COUNT;
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            const double x = (ix + 0.5) * cx, z = (iy + 0.5) * cy, phi = phi_of(z), M = 1.2732395447351628 * phi * A;
            const double vz = vw + U_Z * (sin(kx * x) + kx * SLIP_B), vx = V_X * sin(kx * x) * sin(kz * z);
            const double rate = V_X * kz * sin(kx * x) * cos(kz * z) + U_Z * kx * cos(kx * x);   /* exact */
            const double p = P0 / (1.0 - phi / RHO_C);
            int64_t *c = cells + ((size_t)iy * nx + ix) * GF_FIELDS_SUM_COUNT;
            c[GF_FIELDS_SUM_AREA] = fx(phi * A);
            c[GF_FIELDS_SUM_MASS] = fx(M);
            c[GF_FIELDS_SUM_PX] = fx(M * vx);
            c[GF_FIELDS_SUM_PY] = fx(M * vz);
            c[GF_FIELDS_SUM_KXX] = fx(M * vx * vx);   /* no fluctuations: T = 0, no kinetic stress */
            c[GF_FIELDS_SUM_KXY] = fx(M * vx * vz);
            c[GF_FIELDS_SUM_KYY] = fx(M * vz * vz);
            c[GF_FIELDS_SUM_CXX] = fx(p * A);
            c[GF_FIELDS_SUM_CYY] = fx(p * A);
            c[GF_FIELDS_SUM_CXY] = fx(-eta_of(phi) * rate * A);   /* s = -sigma */
        }
    /* side walls: the upward force on the medium is -eta U k cy on both
     * (the wall holds back the faster medium); stored along +z on the left
     * wall, along -z on the right (src/calib/calib.c, src/fields) */
    double mean_eta = 0.0, mean_phi = 0.0;
    for (int iy = 0; iy < ny; ++iy) {
        const double phi = phi_of((iy + 0.5) * cy), up = -eta_of(phi) * U_Z * kx * cy;
        walls[2 * (2 * nx + iy) + 1] = fx(up);
        walls[2 * (2 * nx + ny + iy) + 1] = fx(-up);
        mean_eta += eta_of(phi) / ny;
        mean_phi += phi / ny;
    }
    gf_calib_result r;
    void *buf = calib(&y, &r);
    ck_assert_int_eq(r.st_pressure, GF_OK);
    ck_assert_int_eq(r.st_visc, GF_OK);
    const double sinc = sin(theta) / theta, sinc2 = sin(0.5 * theta) / (0.5 * theta);
    ck_assert_msg(fabs(r.p0 / P0 - 1) < 1e-5 && fabs(r.rho_c / RHO_C - 1) < 1e-6, "p0 %.9g rho_c %.9g", r.p0, r.rho_c);
    ck_assert_msg(fabs(r.c / C - 1) < 1e-4, "c %.9g", r.c);
    ck_assert_msg(fabs(r.eta0 * sinc / ETA0 - 1) < 1e-4, "eta0 %.9g, expected %.9g (truncation sinc %.6f)", r.eta0,
                  ETA0 / sinc, sinc);
    ck_assert_msg(fabs(r.eta0 / ETA0 - 1) < 1.05 * theta * theta / 6, "eta0 %.9g off by more than theta^2/6", r.eta0);
    ck_assert_msg(fabs(r.eta0_wall * cos(theta) * sinc2 / ETA0 - 1) < 1e-4, "eta0 at the walls %.9g, expected %.9g",
                  r.eta0_wall, ETA0 / (cos(theta) * sinc2));
    ck_assert_int_eq(r.n_wall, 2 * ny);
    ck_assert_int_eq(r.n_slip, 2 * ny);
    const double b_est = (1.0 / sinc) * (eta_of(mean_phi) / mean_eta) * (SLIP_B + sin(0.5 * theta) / kx);
    ck_assert_msg(fabs(r.slip_length / b_est - 1) < 1e-4, "slip length %.9g, expected %.9g", r.slip_length, b_est);
    ck_assert_msg(fabs(r.beta / (kx * mean_eta / (sin(0.5 * theta) + kx * SLIP_B)) - 1) < 1e-4, "beta %.9g", r.beta);
    ck_assert_int_gt(r.n_pressure, 100);
    ck_assert_int_gt(r.n_visc, 50);
    free(buf);
    synth_free(&y);
}
END_TEST

/* An empty accumulator: no bed, so no fit, a clear status, NaN for every
 * fitted number, no crash. */
START_TEST(test_empty)
{
    synth y;
    synth_new(&y, "synth.ini", SCENE);
    gf_calib_result r;
    void *buf = calib(&y, &r);
    ck_assert_int_eq(r.st_pressure, GF_ERR_ARG);
    ck_assert_int_ne(r.st_visc, GF_OK);
    /* no fit, so no numbers: NaN, not whatever the unfilled results held */
    ck_assert_msg(isnan(r.p0) && isnan(r.se_p0) && isnan(r.rms_pressure), "p0 %g se %g rms %g", r.p0, r.se_p0,
                  r.rms_pressure);
    ck_assert_msg(isnan(r.eta0) && isnan(r.c) && isnan(r.se_c) && isnan(r.rms_visc), "eta0 %g c %g", r.eta0, r.c);
    ck_assert(isnan(r.eta0_wall) && isnan(r.slip_length));
    /* and no hydro configuration from it: refused, nothing changed */
    gf_hydro_config hc = gf_hydro_config_defaults(), h0 = hc;
    ck_assert_int_eq(gf_calib_to_hydro(&r, &hc), GF_ERR_ARG);
    ck_assert(memcmp(&hc, &h0, sizeof hc) == 0);
    free(buf);
    synth_free(&y);
}
END_TEST

/*
 * The size query is the contract: one byte short is GF_ERR_CAPACITY with
 * nothing written (not the buffer, not the result), whatever the buffer's
 * alignment; the exact size works at any alignment and gives the same bits.
 * Bad ranges and a scene of another grid are refused the same way. A range
 * of the one sampled frame fits what the cycle average fits.
 */
START_TEST(test_size_query)
{
    synth y;
    synth_new(&y, "synth.ini", SCENE);
    fill_laws(&y);
    const gf_scene *s = &y.sf.s;
    gf_calib_result ref;
    void *refbuf = calib(&y, &ref);
    const int ranges[][2] = { { -1, -1 }, { 0, 0 }, { 1, 3 }, { 0, 3 } };
    size_t prev = 0;
    for (int t = 0; t < 4; ++t) {
        const int lo = ranges[t][0], hi = ranges[t][1];
        const size_t nb = gf_calib_bytes(y.f, lo, hi);
        ck_assert_uint_gt(nb, 0);
        if (t > 0) ck_assert_uint_ge(nb, prev);   /* more frames, more room */
        prev = nb;
        unsigned char *mem = malloc(nb + 64), *copy = malloc(nb + 64);
        ck_assert(mem && copy);
        for (int off = 0; off < 64; off += 9) {
            memset(mem, 0xA5, nb + 64);
            memcpy(copy, mem, nb + 64);
            gf_calib_result r, r0;
            memset(&r, 0x5A, sizeof r);
            r0 = r;
            ck_assert_int_eq(gf_calib_fit(y.f, s, lo, hi, mem + off, nb - 1, &r), GF_ERR_CAPACITY);
            ck_assert_msg(memcmp(mem, copy, nb + 64) == 0, "range %d..%d offset %d: the short buffer was written", lo, hi,
                          off);
            ck_assert(memcmp(&r, &r0, sizeof r) == 0);
            ck_assert_int_eq(gf_calib_fit(y.f, s, lo, hi, NULL, nb, &r), GF_ERR_CAPACITY);
            ck_assert_int_eq(gf_calib_fit(y.f, s, lo, hi, mem + off, nb, &r), GF_OK);
            ck_assert_int_eq(r.frame_lo, lo);
            ck_assert_int_eq(r.frame_hi, hi);
            ck_assert(r.tau_wall >= (const double *)(mem + off) && r.tau_wall + r.n_wall <= (const double *)(mem + off + nb));
            if (lo <= 0) {   /* frame 0 holds the one sample: the cycle average's bits */
                ck_assert_int_eq(r.st_pressure, GF_OK);
                ck_assert(memcmp(&r.p0, &ref.p0, sizeof r.p0) == 0 && memcmp(&r.eta0, &ref.eta0, sizeof r.eta0) == 0);
                ck_assert(memcmp(&r.slip_length, &ref.slip_length, sizeof r.slip_length) == 0);
                for (long i = 0; i < r.n_wall; ++i) ck_assert(r.tau_wall[i] == ref.tau_wall[i]);
            } else {         /* no samples in frames 1..3: nothing to fit */
                ck_assert_int_eq(r.st_pressure, GF_ERR_ARG);
                ck_assert_int_eq(r.n_wall, 0);
            }
        }
        free(mem);
        free(copy);
    }
    /* refused: ranges outside the 4 frames, NULL, another grid */
    ck_assert_uint_eq(gf_calib_bytes(y.f, 0, 4), 0);
    ck_assert_uint_eq(gf_calib_bytes(y.f, 2, 1), 0);
    ck_assert_uint_eq(gf_calib_bytes(y.f, -1, 0), 0);
    ck_assert_uint_eq(gf_calib_bytes(NULL, -1, -1), 0);
    const size_t nb = gf_calib_bytes(y.f, -1, -1);
    void *buf = malloc(nb);
    gf_calib_result r;
    ck_assert_int_eq(gf_calib_fit(y.f, s, 0, 4, buf, nb, &r), GF_ERR_ARG);
    ck_assert_int_eq(gf_calib_fit(NULL, s, -1, -1, buf, nb, &r), GF_ERR_ARG);
    ck_assert_int_eq(gf_calib_fit(y.f, NULL, -1, -1, buf, nb, &r), GF_ERR_ARG);
    ck_assert_int_eq(gf_calib_fit(y.f, s, -1, -1, buf, nb, NULL), GF_ERR_ARG);
    gf_scene other = *s;
    other.cell = 2.0;
    ck_assert_int_eq(gf_calib_fit(y.f, &other, -1, -1, buf, nb, &r), GF_ERR_ARG);
    other = *s;
    other.frames_per_cycle = 5;
    ck_assert_int_eq(gf_calib_fit(y.f, &other, -1, -1, buf, nb, &r), GF_ERR_ARG);
    free(buf);
    free(refbuf);
    synth_free(&y);
}
END_TEST

/* The fitted laws into a hydro configuration: the figures as fitted, the
 * grid and drive untouched; without a slip fit (the laws' accumulator has
 * none) no-slip walls, with one Navier walls of its slip length. (The slip
 * fit itself: test_analytic_flow.) */
START_TEST(test_to_hydro)
{
    synth y;
    synth_new(&y, "synth.ini", SCENE);
    fill_laws(&y);
    gf_calib_result r;
    void *buf = calib(&y, &r);
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 24; c.nz = 20; c.width = 24.0; c.height = 20.0; c.drive = GF_SCENE_DRIVE_VERTICAL;
    const gf_hydro_config c0 = c;
    ck_assert_int_eq(gf_calib_to_hydro(&r, &c), GF_OK);
    ck_assert(c.p0 == r.p0 && c.rho_c == r.rho_c && c.c == r.c && c.eta0 == r.eta0 && c.zeta0 == r.eta0);
    ck_assert(c.rho_s == 1.2732395447351628 && c.eta_max == r.eta_max);
    ck_assert_msg(fabs(c.eta_max / (20.0 * ETA0 * shape(r.rho_max)) - 1) < 1e-3, "eta_max %g", c.eta_max);
    ck_assert(c.nx == c0.nx && c.nz == c0.nz && c.width == c0.width && c.height == c0.height && c.drive == c0.drive);
    ck_assert(c.gamma == c0.gamma && c.period == c0.period && c.g == c0.g && c.lid == c0.lid);
    /* walls that do not slide past the bed: no slip fit, no-slip walls */
    ck_assert_msg(isnan(r.slip_length), "slip %g", r.slip_length);
    for (int w = 0; w < 4; ++w) ck_assert(c.wall[w] == GF_HYDRO_NOSLIP && c.slip[w] == 0.0);
    ck_assert_int_eq(gf_hydro_check(&c, NULL), GF_OK);
    /* the bed of the laws' accumulator: rho from 0.52 to 0.80 over the grid */
    ck_assert_msg(r.fill_phi > 0.6 && r.fill_phi < 0.75, "fill_phi %g", r.fill_phi);
    ck_assert_msg(fabs(r.domain_height - 20.0) < 1e-12 && r.fill_height > 15 && r.fill_height < 20, "fill %g of %g",
                  r.fill_height, r.domain_height);
    gf_calib_result slip = r;
    slip.slip_length = 1.5;
    ck_assert_int_eq(gf_calib_to_hydro(&slip, &c), GF_OK);
    for (int w = 0; w < 4; ++w) ck_assert(c.wall[w] == GF_HYDRO_NAVIER && c.slip[w] == 1.5);
    ck_assert_int_eq(gf_hydro_check(&c, NULL), GF_OK);
    gf_calib_result bad = r;
    bad.eta0 = INFINITY;
    gf_hydro_config c1 = c;
    ck_assert_int_eq(gf_calib_to_hydro(&bad, &c), GF_ERR_NANINF);
    ck_assert(memcmp(&c, &c1, sizeof c) == 0);
    ck_assert_int_eq(gf_calib_to_hydro(NULL, &c), GF_ERR_ARG);
    ck_assert_int_eq(gf_calib_to_hydro(&r, NULL), GF_ERR_ARG);
    free(buf);
    synth_free(&y);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("calibrate");
    TCase *tc = tcase_create("calibrate");
    tcase_add_test(tc, test_recovers_laws);
    tcase_add_loop_test(tc, test_analytic_flow, 0, (int)(sizeof FLOWS / sizeof FLOWS[0]));
    tcase_add_test(tc, test_empty);
    tcase_add_test(tc, test_size_query);
    tcase_add_test(tc, test_to_hydro);
    tcase_set_timeout(tc, 60);
    suite_add_tcase(su, tc);
    SRunner *sr = srunner_create(su);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
