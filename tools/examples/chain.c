/*
 * chain.c: an embedder's whole chain through the installed headers alone,
 * particles -> fields -> calibration -> continuum model, each stage in a
 * buffer of the size it asks for. Built and run against the staged install
 * by tests/install_check.sh (test `install`), like embed.c:
 *
 *     cc -std=c11 -pedantic chain.c $(pkg-config --cflags --libs granflow) -o chain
 *
 * 1. particles: the default scene (smoke-200: 200 disks, open top, shaken
 *    vertically at Gamma 2), settled and driven for two periods; check: no
 *    disk left the container.
 * 2. fields: five samples a phase frame; check: the coarse-grained mass of
 *    the cycle average is the disks' mass (the cell weights share every
 *    disk out exactly, so to the sums' rounding).
 * 3. calibration: gf_calib_fit on the cycle average; check: both fits ran,
 *    rho_max < rho_c <= 1, p0 and eta0 positive, and the fill it reports
 *    (fill_phi over fill_height) holds the disks' mass within 1 %.
 * 4. model: gf_calib_to_hydro on the fields' grid, the bed filled as the
 *    calibration says, a tenth of a period of driving; check: the mass is
 *    the disks' mass within 1 % and conserved to its rounding, no cell
 *    above rho_c, a bed on the floor (the top row about empty).
 * 5. mixer (a build with the mixing stage): 4000 tracers through the
 *    particles' phase-resolved flow for 20 periods, a bottom/top start;
 *    check: the start is segregated (Lacey below 0.1) and mixing raised it.
 * 6. envelope (a build with the online stage): a 2 x 2 table of the
 *    calibration around this drive, written, opened in place and queried
 *    between its nodes; check: inside, and p0 is the fit's.
 * Exit 0 and the line "chain: ok" when all holds (or, in a build without
 * one of the stages, when the scene is accepted), 1 otherwise.
 */
#include <granflow/granflow.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define CHAIN (GF_HAVE_PARTICLES && GF_HAVE_FIELDS && GF_HAVE_FIT && GF_HAVE_HYDRO)

#if CHAIN
static int fails;

static int call(gf_status st, const char *what)
{
    if (st == GF_OK) return 1;
    fprintf(stderr, "chain: %s: %s (%s)\n", what, gf_status_str(st), gf_status_describe(st));
    fails++;
    return 0;
}

static void check(int ok, const char *what, double got, double want)
{
    if (ok) return;
    fprintf(stderr, "chain: %s: %g (expected %g)\n", what, got, want);
    fails++;
}

/* a buffer of the size a stage asked for (0: the stage refused) */
static void *room(size_t n, const char *what)
{
    void *p = n ? malloc(n) : NULL;
    if (!p) { fprintf(stderr, "chain: %s: no buffer of %zu bytes\n", what, n); fails++; }
    return p;
}

/* 1. particles: the scene settled and driven; 2. fields: five samples a
 * phase frame as the particles go. The buffers in bufs[0], bufs[1], the
 * disks' mass in *disk_mass. 0, or 1 when a call failed. */
static int particles_and_fields(const gf_scene *s, gf_fields **f, void **bufs, double *disk_mass)
{
    const size_t nd = gf_dem_bytes(s), nf = gf_fields_bytes(s);
    void *bd = room(nd, "gf_dem_bytes"), *bf = room(nf, "gf_fields_bytes");
    gf_dem *dem = NULL;
    *bufs = bd;
    bufs[1] = bf;
    if (!bd || !bf || !call(gf_dem_init(&dem, s, bd, nd), "gf_dem_init") ||
        !call(gf_dem_place_lattice(dem), "gf_dem_place_lattice") || !call(gf_fields_init(f, s, bf, nf), "gf_fields_init"))
        return 1;
    const int frames = gf_fields_get_dims(*f).frames, per_frame = 5;
    const long settle = gf_scene_settle_steps(s), every = gf_scene_cycle_steps(s) / (frames * per_frame);
    if (!call(gf_dem_step(dem, settle), "gf_dem_step (settling)")) return 1;
    for (int k = 0; k < s->cycles * frames * per_frame; ++k) {
        int added = 0;
        /* 2. fields, sampled as the particles go */
        if (!call(gf_dem_step(dem, every), "gf_dem_step") || !call(gf_fields_sample(*f, dem, &added), "gf_fields_sample"))
            return 1;
    }
    gf_dem_view v = gf_dem_get_view(dem);
    double mass = 0.0;
    int outside = 0;
    for (int k = 0; k < v.n; ++k) {
        mass += gf_dem_view_m(&v, k);
        if (!(v.x[k] >= 0.0f && v.x[k] <= (float)s->width)) outside++;
    }
    const gf_dem_stats ds = gf_dem_get_stats(dem);
    printf("chain: particles: %d disks of mass %.4f in %zu bytes, %ld steps, ke %.4g\n", v.n, mass, nd, ds.step, ds.ke);
    check(outside == 0, "disks outside the container", outside, 0);

    const gf_fields_dims k = gf_fields_get_dims(*f);
    double fmass = 0.0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            if (call(gf_fields_cell(*f, -1, ix, iy, &c), "gf_fields_cell")) fmass += c.mass;
        }
    printf("chain: fields: %d x %d cells, %d frames, %ld samples in %zu bytes; mass %.6f\n", k.nx, k.ny, k.frames,
           gf_fields_samples(*f, -1), nf, fmass);
    check(gf_fields_samples(*f, -1) == (long)s->cycles * frames * per_frame, "samples", (double)gf_fields_samples(*f, -1),
          (double)s->cycles * frames * per_frame);
    check(fabs(fmass / mass - 1.0) < 1e-5, "the fields' mass over the disks'", fmass / mass, 1.0);
    *disk_mass = mass;
    return 0;
}

/* 3. calibration: gf_calib_fit on the cycle average of f, in a buffer of
 * its own (*buf: r points into it). 0, or 1 when the fit failed. */
static int calibration(const gf_scene *s, const gf_fields *f, double mass, void **buf, gf_calib_result *r)
{
    const gf_fields_dims k = gf_fields_get_dims(f);
    const size_t nc = gf_calib_bytes(f, -1, -1);
    void *bc = room(nc, "gf_calib_bytes");
    *buf = bc;
    if (!bc || !call(gf_calib_fit(f, s, -1, -1, bc, nc, r), "gf_calib_fit")) return 1;
    printf("chain: calibration in %zu bytes: p0 %.4g, rho_c %.4f (rho_max %.4f), c %.4g, eta0 %.4g (%s, %s); "
           "slip length %.3g; fill %.3f up to %.2f\n", nc, r->p0, r->rho_c, r->rho_max, r->c, r->eta0,
           gf_status_str(r->st_pressure), gf_status_str(r->st_visc), r->slip_length, r->fill_phi, r->fill_height);
    check(r->st_pressure == GF_OK || r->st_pressure == GF_ERR_NOCONV, "the pressure fit's status", r->st_pressure, GF_OK);
    check(r->st_visc == GF_OK || r->st_visc == GF_ERR_NOCONV, "the viscosity fit's status", r->st_visc, GF_OK);
    check(r->rho_c > r->rho_max && r->rho_c <= 1.0, "rho_c", r->rho_c, r->rho_max);
    check(r->p0 > 0.0 && r->eta0 > 0.0, "p0 (and eta0 > 0)", r->p0, 1.0);
    const double fill_mass = r->rho_s * r->fill_phi * r->fill_height * k.nx * k.cx;
    check(fabs(fill_mass / mass - 1.0) < 0.01, "the fill's mass over the disks'", fill_mass / mass, 1.0);
    return 0;
}

/* 4. model: the continuum model on the fields' grid k with the fitted
 * laws, the bed filled as the calibration says, a tenth of a period of
 * driving. 0, or 1 when a call failed. */
static int model(const gf_scene *s, gf_fields_dims k, const gf_calib_result *r, double mass)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = k.nx;
    c.nz = k.ny;
    c.width = k.nx * k.cx;
    c.height = r->domain_height;
    c.g = s->g;
    c.drive = s->drive;
    c.gamma = s->gamma;
    c.period = s->period;
    c.phase = -0.5 * 3.14159265358979323846;   /* the particle floor's A (1 - cos w t) */
    c.lid = s->height > 0.0;
    c.viscous_scheme = GF_HYDRO_RKL2;
    gf_fault fault;
    if (!call(gf_calib_to_hydro(r, &c), "gf_calib_to_hydro")) return 1;
    if (gf_hydro_check(&c, &fault) != GF_OK) {
        fprintf(stderr, "chain: hydro configuration refused at %s (accepted: %s)\n", fault.key, fault.accepted);
        return 1;
    }
    const size_t nh = gf_hydro_bytes(&c);
    void *bh = room(nh, "gf_hydro_bytes");
    float *rho = room(sizeof(float) * (size_t)c.nx * c.nz, "density");
    gf_hydro *h = NULL;
    if (!bh || !rho || !call(gf_hydro_init(&h, &c, bh, nh), "gf_hydro_init")) return 1;
    const double dz = c.height / c.nz;
    for (int iz = 0; iz < c.nz; ++iz)   /* the bed at fill_phi up to fill_height, the part-filled cell pro rata */
        for (int ix = 0; ix < c.nx; ++ix) {
            double part = (r->fill_height - iz * dz) / dz;
            part = part < 0.0 ? 0.0 : (part > 1.0 ? 1.0 : part);
            rho[iz * c.nx + ix] = (float)(part * r->fill_phi + (1.0 - part) * c.rho_floor);
        }
    if (!call(gf_hydro_set_density(h, rho), "gf_hydro_set_density")) return 1;
    const gf_hydro_stats h0 = gf_hydro_get_stats(h);
    const int ticks = 10;
    for (int t = 0; t < ticks; ++t)
        if (!call(gf_hydro_advance(h, 0.01 * s->period, 1000000), "gf_hydro_advance")) return 1;
    const gf_hydro_stats h1 = gf_hydro_get_stats(h);
    gf_hydro_copy_density(h, rho);
    double rmax = 0.0;
    for (int q = 0; q < c.nx * c.nz; ++q) rmax = rho[q] > rmax ? rho[q] : rmax;
    printf("chain: model: %d x %d cells in %zu bytes, t %.3f in %ld sub-steps; mass %.4f -> %.4f (rounding %.2g), "
           "densest %.4f, top row %.2g\n", c.nx, c.nz, nh, h1.t, h1.steps, h0.mass, h1.mass, h1.mass_rounding, rmax,
           h1.top_rho);
    check(fabs(h0.mass / mass - 1.0) < 0.01, "the model's mass over the disks'", h0.mass / mass, 1.0);
    check(fabs(h1.mass - h0.mass) <= fabs(h1.mass_rounding) + 1e-9 * h0.mass, "the model's mass change", h1.mass - h0.mass,
          0.0);
    check(rmax <= c.rho_c, "the model's densest cell", rmax, c.rho_c);
    check(h1.top_rho < 0.01, "the model's top row", h1.top_rho, 0.0);
    free(rho); free(bh);
    return 0;
}

#if GF_HAVE_MIX
/* 5. mixer: 4000 tracers through the particles' phase-resolved flow f. 0,
 * or 1 when a call failed. */
static int mixer(const gf_scene *s, const gf_fields *f)
{
    const gf_fields_dims k = gf_fields_get_dims(f);
    /* tracers through the particles' phase-resolved flow, a
     * bottom/top start; mixing can only raise the Lacey index from the
     * segregated start */
    const int nfr = k.frames, ncell = k.nx * k.ny;
    float *fl = room(sizeof(float) * 3 * (size_t)nfr * ncell, "the flow's frames");
    if (!fl) return 1;
    for (int fr = 0; fr < nfr; ++fr)
        for (int q = 0; q < ncell; ++q) {
            gf_fields_cell_values cell;
            if (!call(gf_fields_cell(f, fr, q % k.nx, q / k.nx, &cell), "gf_fields_cell")) return 1;
            const size_t at = (size_t)fr * ncell + q;
            fl[at] = (float)cell.vx;
            fl[(size_t)nfr * ncell + at] = (float)cell.vy;
            fl[2 * (size_t)nfr * ncell + at] = (float)cell.phi;
        }
    gf_mix_flow_desc fd = { .nx = k.nx, .ny = k.ny, .frames = nfr, .cx = (float)k.cx, .cy = (float)k.cy,
                        .period = (float)s->period, .vx = fl, .vy = fl + (size_t)nfr * ncell,
                        .rho = fl + 2 * (size_t)nfr * ncell, .rho_min = 0.05f, .diffusivity = GF_HAVE_NOISE ? 0.01f : 0.0f,
                        .sample_cell = 2.0f, .seed = 1, .project = 1, .interp = GF_MIX_CONSERVATIVE };
    const size_t nm = gf_mix_bytes(&fd);
    void *bm = room(nm, "gf_mix_bytes");
    enum { NTR = 4000 };
    float *tx = room(sizeof(float) * 2 * NTR, "tracers"), *ty = tx ? tx + NTR : NULL;
    uint8_t *col = room(NTR, "colours");
    gf_mixer *m = NULL;
    if (!bm || !tx || !col || !call(gf_mix_init(&m, &fd, bm, nm, NULL), "gf_mix_init")) return 1;
    double lacey0 = 0.0, lacey1 = 0.0;
    const int steps = gf_mix_steps_per_period(m), periods = 20;
    if (!call(gf_mix_seed(m, tx, ty, NTR), "gf_mix_seed") ||
        !call(gf_mix_colour_halves(m, tx, ty, NTR, 1, col), "gf_mix_colour_halves") ||
        !call(gf_mix_indices(m, tx, ty, col, NTR, &lacey0, NULL), "gf_mix_indices") ||
        !call(gf_mix_advect(m, tx, ty, NTR, &(gf_mix_advect_desc){ .t0 = 0.0, .periods = periods, .steps = steps,
                .noise = 1 }), "gf_mix_advect") ||
        !call(gf_mix_indices(m, tx, ty, col, NTR, &lacey1, NULL), "gf_mix_indices"))
        return 1;
    printf("chain: mixer: %d tracers in %zu bytes, %d periods of %d steps: Lacey (bottom/top) %.3f -> %.3f\n", NTR, nm,
           periods, steps, lacey0, lacey1);
    check(lacey0 < 0.1, "the segregated start's Lacey index", lacey0, 0.0);
    check(lacey1 > lacey0, "the Lacey index after mixing, above the start's", lacey1, lacey0);
    free(col); free(tx); free(bm); free(fl);
    return 0;
}
#endif

#if GF_HAVE_ONLINE
/* 6. envelope: a 2 x 2 table of the calibration r around the drive. 0, or
 * 1 when a call failed. */
static int envelope(const gf_scene *s, const gf_calib_result *r)
{
    /* a 2 x 2 table of the calibration around this drive, read
     * back in place and queried between its nodes (all nodes alike: the
     * query gives the node's values) */
    const float gam[2] = { (float)(0.9 * s->gamma), (float)(1.1 * s->gamma) };
    const float per[2] = { (float)(0.9 * s->period), (float)(1.1 * s->period) };
    gf_env_node node = { .censored = 0 };
    const double slip = isfinite(r->slip_length) && r->slip_length > 0.0 ? r->slip_length : 0.0;
    const double nv[GF_ENV_NQ] = { r->p0, r->rho_c, r->c, r->eta0, slip, 0.01, 100.0, 50.0, 0.5 };
    for (int q = 0; q < GF_ENV_NQ; ++q) { node.value[q] = (float)nv[q]; node.sigma[q] = (float)(0.1 * nv[q]); }
    const gf_env_node nodes[4] = { node, node, node, node };
    const size_t ne = gf_env_table_bytes(2, 2);
    void *be = room(ne, "gf_env_table_bytes");
    gf_env_table tab;
    gf_env_estimate est;
    gf_fault why;
    if (!be || !call(gf_env_table_write(be, ne, &(gf_env_table_desc){ .ng = 2, .gamma = gam, .np = 2, .period = per,
            .nodes = nodes, .log_mask = 0u, .scene_id = 1u }), "gf_env_table_write")) return 1;
    if (gf_env_table_open(&tab, be, ne, &why) != GF_OK) { fprintf(stderr, "chain: table refused: %s\n", why.problem); return 1; }
    if (!call(gf_env_query(&tab, (float)s->gamma, (float)s->period, &est), "gf_env_query")) return 1;
    printf("chain: envelope: 2 x 2 table in %zu bytes; at Gamma %.2f, T %.2f (inside %d): p0 %.4f, eta0 %.4f\n", ne,
           est.gamma, est.period, est.inside, est.value[GF_ENV_P0], est.value[GF_ENV_ETA0]);
    check(est.inside == 1, "the query inside the table", est.inside, 1);
    check(fabs(est.value[GF_ENV_P0] / (float)r->p0 - 1.0) < 1e-6, "the table's p0 against the fit's", est.value[GF_ENV_P0],
          r->p0);
    free(be);
    return 0;
}
#endif
#endif

int main(void)
{
    printf("chain: granflow %s (SIMD %s)\n", gf_version(), gf_simd_level());
    gf_scene s = gf_scene_defaults();
    s.cycles = 2;
    s.settle_time = 3.0;
#if !GF_HAVE_POLYDISPERSE
    s.diameter_min = s.diameter_max = 1.0; /* a build of one diameter takes such scenes only */
#endif
#if !GF_HAVE_FRICTION
    s.mu = 0.0; /* a build without friction takes frictionless scenes only */
    s.kt = 0.0;
    s.gamma_t = 0.0;
#endif
    gf_fault issue;
    if (gf_scene_check(&s, &issue) != GF_OK) {
        fprintf(stderr, "chain: scene rejected at %s (%s)\n", issue.key, issue.accepted);
        return 1;
    }
#if CHAIN
    gf_fields *f = NULL;
    void *bufs[2] = { NULL, NULL }, *bc = NULL;
    double mass = 0.0;
    gf_calib_result r;
    if (particles_and_fields(&s, &f, bufs, &mass) || calibration(&s, f, mass, &bc, &r) ||
        model(&s, gf_fields_get_dims(f), &r, mass))
        return 1;
#if GF_HAVE_MIX
    if (mixer(&s, f)) return 1;
#endif
#if GF_HAVE_ONLINE
    if (envelope(&s, &r)) return 1;
#endif
    free(bc); free(bufs[1]); free(bufs[0]);
    if (fails) return 1;
#else
    printf("chain: this build lacks a stage of the chain (particles %d, fields %d, fit %d, hydro %d)\n", GF_HAVE_PARTICLES,
           GF_HAVE_FIELDS, GF_HAVE_FIT, GF_HAVE_HYDRO);
#endif
    printf("chain: ok\n");
    return 0;
}
