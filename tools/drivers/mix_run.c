/*
 * The mixing stage on a run's fields (granflow mix, compare-mixers):
 * the flow from fields.gff, tracers through it, the indices per cycle, the
 * finite-time Lyapunov exponents, and the pictures.
 */
#include "mix_run.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "args.h"
#include "solver_run.h"
#include "fields_io.h"
#include "fields_out.h"
#include "fileutil.h"
#include "raster.h"
#include "dispersion_io.h"
#include "particle_mix.h"
#include "realization.h"

/* A progress line on stderr for the long parts of a mix: rewritten in place
 * on a terminal, a line every 10 s in a log; nothing with --quiet or in the
 * first 2 s. done of total; *last holds the time of the last line (0: none). */
static void mix_progress(const mix_opts *o, const char *name, const char *what, long done, long total, double t0,
                         double *last)
{
    if (o->quiet) return;
    const double t = now_seconds();
    const int tty = isatty(2);
    if (done < total && (t - t0 < 2.0 || t - *last < (tty ? 0.5 : 10.0))) return;
    if (done >= total && *last == 0.0) return;   /* quick: said nothing, says nothing */
    const double left = done > 0 ? (t - t0) * (double)(total - done) / (double)done : 0.0;
    fprintf(stderr, tty ? "\rgranflow mix %s: %s %ld/%ld, %.0f s left   " : "granflow mix %s: %s %ld/%ld, %.0f s left\n",
            name, what, done, total, left);
    if (done >= total && tty) fprintf(stderr, "\n");
    *last = t;
}

const gf_opt MIX_OPTS[] = {
    { .name = "--cycles", .type = GF_INT, .metavar = "N", .key = MIX_CYCLES, .lo = 1, .hi = 1000000,
      .help = "drive periods the tracers are followed", .def = "500" },
    { .name = "--tracers", .type = GF_INT, .metavar = "N", .key = MIX_TRACERS, .lo = 100, .hi = 100000000,
      .help = "tracers seeded over the bed", .def = "20000" },
    { .name = "--diffusivity", .type = GF_STR, .metavar = "D|enskog[:F]|measured[:F]", .key = MIX_DIFFUSIVITY,
      .help = "the tracers' noise", .def = "measured when the run wrote dispersion.csv, else 0",
      .accepted = "a number >= 0 (0: no noise), measured or measured:F (F times the grains' own dispersion, "
                  "dispersion.csv of the run), enskog or enskog:F (F times the Enskog diffusivity of each cell's phi "
                  "and T)" },
    { .name = "--dispersion", .type = GF_STR, .metavar = "PATH", .key = MIX_DISPERSION,
      .help = "the grains' dispersion to read (a model's fields on coarser cells of the same container take a "
              "particle run's, its sums shared out by the cells' overlaps)", .def = "the run's own, beside its fields.gff",
      .accepted = "a dispersion.csv, or the run directory holding one" },
    { .name = "--dispersion-pool", .type = GF_INT, .metavar = "K", .key = MIX_DPOOL, .lo = 0, .hi = 64,
      .help = "cells each side pooled into a cell's measured dispersion", .def = "2" },
    { .name = "--dispersion-lag", .type = GF_STR, .metavar = "L", .key = MIX_DLAG,
      .help = "periods the measured dispersion's displacements span", .def = "4",
      .accepted = "auto, 1, 2, 4 or 8 (the lags granflow run measures)" },
    { .name = "--dispersion-flow-pairs", .type = GF_INT, .metavar = "N", .key = MIX_FLOW_PAIRS, .lo = 0, .hi = 1000000,
      .help = "tracer pairs that measure the mean flow's own part of the grains' dispersion (0: none taken off)",
      .def = "4000" },
    { .name = "--flow", .type = GF_STR, .metavar = "frames|average", .key = MIX_FLOW,
      .help = "the flow the tracers follow", .def = "frames",
      .accepted = "frames (the phase-resolved period) or average (the cycle-averaged flow)" },
    { .name = "--steps", .type = GF_INT, .metavar = "N", .key = MIX_STEPS, .lo = 1, .hi = 100000,
      .help = "RK4 steps per period", .def = "from the flow's speed" },
    { .name = "--sample-cell", .type = GF_NUM, .metavar = "S", .key = MIX_SAMPLE_CELL, .lo = 1e-3, .hi = 1e6,
      .help = "side of the mixing index's sample cells, in grid cells", .def = "2.5 mean diameters" },
    { .name = "--rho-min", .type = GF_NUM, .metavar = "R", .key = MIX_RHO_MIN, .lo = 0.0, .hi = 1.0,
      .help = "solid fraction below which a cell is empty", .def = "0.05" },
    { .name = "--bands", .type = GF_INT, .metavar = "N", .key = MIX_BANDS, .lo = 2, .hi = 64,
      .help = "bands of the band pictures", .def = "8" },
    { .name = "--ftle-periods", .type = GF_INT, .metavar = "K", .key = MIX_FTLE, .lo = 2, .hi = 1000000,
      .help = "periods of the finite-time Lyapunov exponents", .def = "--cycles" },
    { .name = "--poincare-periods", .type = GF_INT, .metavar = "K", .key = MIX_POINCARE, .lo = 1, .hi = 100000,
      .help = "periods of the Poincare section", .def = "300" },
    { .name = "--seed", .type = GF_INT, .metavar = "S", .key = MIX_SEED, .lo = 0, .hi = 0x1p63,
      .help = "seed of the tracers' noise", .def = "1" },
    { .name = "--interp", .type = GF_STR, .metavar = "conservative|bilinear", .key = MIX_INTERP,
      .help = "how the flow is read between cell centres", .def = "conservative",
      .accepted = "conservative (divergence-free in every cell) or bilinear (smoother, second order)" },
    { .name = "--no-project", .type = GF_FLAG, .key = MIX_NO_PROJECT,
      .help = "keeps the flow's mean divergence (no projection onto a divergence-free flow)" },
    { .name = "--collective", .type = GF_NUM, .metavar = "F", .key = MIX_COLLECTIVE, .lo = 0.0, .hi = 100.0,
      .help = "the bed's collective motion, a random divergence-free displacement each period (gf_mix_eddies) whose "
              "mean square is F times the grains' spread about their start cells' mean beyond the tracers' own "
              "(its growth from 2 to 8 periods; the single grains' sums of dispersion.csv); 0: none",
      .def = "0.25 when the dispersion has the single grains' sums (fitted at vshake Gamma 2 and 2.5; held out at "
             "vshake Gamma 1.5 and 3 and hshake Gamma 9 and 12: bench/results/mixing_validation), else 0" },
    { .name = "--collective-isotropic", .type = GF_FLAG, .key = MIX_COLLECTIVE_ISO,
      .help = "the collective motion with equal parts along x and y (by default its y part's mean square over its x "
              "part's is the grains' excess over the tracers' along y over that along x, 0.01 .. 100)" },
    { .name = "--collective-length", .type = GF_NUM, .metavar = "L", .key = MIX_COLLECTIVE_LEN, .lo = 0.1, .hi = 1e4,
      .help = "the collective motion's correlation length, in mean grain diameters", .def = "7 (measured at vshake "
              "Gamma 2.5)" },
    { .name = "--restore-density", .type = GF_INT, .metavar = "N", .key = MIX_RESTORE, .lo = 0, .hi = 100,
      .help = "rounds of the density restore (gf_mix_restore_density): probes weighted by phase 0's density are "
              "carried without noise, and their gain a period is taken off by a steady potential flow; 0: none",
      .def = "0" },
    { .name = "--restore-periods", .type = GF_INT, .metavar = "P", .key = MIX_RESTORE_PERIODS, .lo = 1, .hi = 1000,
      .help = "periods the restore's probes are carried a round", .def = "1" },
    { .name = "--restore-lattice", .type = GF_INT, .metavar = "L", .key = MIX_RESTORE_LATTICE, .lo = 1, .hi = 16,
      .help = "the restore's probes per cell along each axis", .def = "4" },
    { .name = "--confine", .type = GF_STR, .metavar = "bed|phase0|none", .key = MIX_CONFINE,
      .help = "at each period's end, puts the tracers found outside the bed back at its nearest point "
              "(gf_mix_confine): the flow filled into empty cells and the noise carry some out, where no grain is "
              "(under horizontal shaking 2 to 10 % a period)", .def = "bed",
      .accepted = "bed (the cells of the cycle-averaged bed), phase0 (the cells filled at phase 0, where the "
                  "tracers are counted) or none" },
    { .name = NULL }
};

void mix_opts_default(mix_opts *o)
{
    memset(o, 0, sizeof *o);
    o->cycles = 500;
    o->tracers = 20000;
    o->bands = 8;
    o->poincare_periods = 300;
    o->seed = 1;
    o->rho_min = 0.05;
    o->measured = -1;   /* measured when the run has it, else the uniform diffusivity (0) */
    o->dpool = 2;
    o->dlag = 4;   /* auto (0) fits the first cycles and fails beyond them: see bench/results/mixing_validation */
    o->flow_pairs = 4000;
    o->collective = -1.0;
    o->collective_len = 7.0;
    o->restore_periods = 1;
    o->restore_lattice = 4;
    o->confine = 2;   /* the cycle-averaged bed: bench/results/mixing_validation, eleventh results */
}

int mix_set_option(mix_opts *o, const gf_arg *a)
{
    const char *v = a->val;
    switch (a->key) {
    case MIX_CYCLES: o->cycles = a->l; return 0;
    case MIX_TRACERS: o->tracers = a->l; return 0;
    case MIX_STEPS: o->steps = a->l; return 0;
    case MIX_BANDS: o->bands = a->l; return 0;
    case MIX_FTLE: o->ftle_periods = a->l; return 0;
    case MIX_POINCARE: o->poincare_periods = a->l; return 0;
    case MIX_SEED: o->seed = a->l; return 0;
    case MIX_SAMPLE_CELL: o->sample_cell = a->d; return 0;
    case MIX_RHO_MIN: o->rho_min = a->d; return 0;
    case MIX_DISPERSION: o->dispersion = v; return 0;
    case MIX_DPOOL: o->dpool = a->l; return 0;
    case MIX_FLOW_PAIRS: o->flow_pairs = a->l; return 0;
    case MIX_NO_PROJECT: o->no_project = 1; return 0;
    case MIX_COLLECTIVE: o->collective = a->d; return 0;
    case MIX_COLLECTIVE_LEN: o->collective_len = a->d; return 0;
    case MIX_COLLECTIVE_ISO: o->collective_iso = 1; return 0;
    case MIX_RESTORE: o->restore = a->l; return 0;
    case MIX_CONFINE:
        if (!strcmp(v, "none")) o->confine = 0;
        else if (!strcmp(v, "phase0")) o->confine = 1;
        else if (!strcmp(v, "bed")) o->confine = 2;
        else return gf_arg_bad(a);
        return 0;
    case MIX_RESTORE_PERIODS: o->restore_periods = a->l; return 0;
    case MIX_RESTORE_LATTICE: o->restore_lattice = a->l; return 0;
    case MIX_DLAG: {
        if (!strcmp(v, "auto")) { o->dlag = 0; return 0; }
        char *end;
        long l = strtol(v, &end, 10);
        if (*end || (l != 1 && l != 2 && l != 4 && l != 8)) {
            char label[128];
            fprintf(stderr, "%s: --dispersion-lag %s; accepted: %s\n", gf_label(a->cmd, label, sizeof label), v,
                    a->opt->accepted);
            return -1;
        }
        o->dlag = l;
        return 0;
    }
    case MIX_INTERP:
        if (!strcmp(v, "conservative")) o->bilinear = 0;
        else if (!strcmp(v, "bilinear")) o->bilinear = 1;
        else return gf_arg_bad(a);
        return 0;
    case MIX_FLOW:
        if (!strcmp(v, "frames")) o->average = 0;
        else if (!strcmp(v, "average")) o->average = 1;
        else return gf_arg_bad(a);
        return 0;
    case MIX_DIFFUSIVITY: {
        const char *cmd = a->cmd->name;
        if (!strncmp(v, "enskog", 6) && (v[6] == '\0' || v[6] == ':')) {
            o->enskog = 1;
            o->measured = 0;
            o->diffusivity = 1.0;
            if (v[6] == ':' && num_arg(cmd, "--diffusivity enskog:F", v + 7, 0.0, 1e6, &o->diffusivity)) return -1;
        } else if (!strncmp(v, "measured", 8) && (v[8] == '\0' || v[8] == ':')) {
            o->enskog = 0;
            o->measured = 1;
            o->diffusivity = 1.0;
            if (v[8] == ':' && num_arg(cmd, "--diffusivity measured:F", v + 9, 0.0, 1e6, &o->diffusivity)) return -1;
        } else {
            char *end;
            double d = strtod(v, &end);
            if (*v == '\0' || *end || !isfinite(d) || d < 0.0) return gf_arg_bad(a);
            o->enskog = 0;
            o->measured = 0;
            o->diffusivity = d;
        }
        return 0;
    }
    }
    return -1;
}

/* ---- the flow ----------------------------------------------------------- */

typedef struct flow_data {
    gf_mix_flow_desc d;
    float *vx, *vy, *rho, *diff;
    double *phi_avg;        /* cycle-averaged solid fraction per cell */
    float *rho0;            /* the solid fraction at phase 0, where the tracers start (the grains are coloured
                               at a cycle's start): the frames' blend there, 0 below rho_min; the average for
                               a steady flow */
    int nshow;              /* rows the pictures show */
    int restore;            /* rounds of the density restore against rho0 (0: none) */
    int restore_periods, restore_lattice;
    int confine;            /* tracers put back at each period's end: 1 outside rho0, 2 outside the bed */
    void *cwork;            /* gf_mix_confine's work (cbytes) */
    float *bed_avg;         /* 1 in the cells of the cycle-averaged bed (confine 2) */
    size_t cbytes;
    int steps;              /* steps a period asked (0: from the flow's speed) */
    double dmean;
    double *fsums[4];       /* the mean flow's own pairs' dispersion sums at lags 1, 2, 4, 8 (NULL: not made) */
} flow_data;

static void flow_free(flow_data *fd)
{
    free(fd->vx); free(fd->vy); free(fd->rho); free(fd->diff); free(fd->phi_avg); free(fd->rho0);
    free(fd->cwork); free(fd->bed_avg);
    fd->cwork = NULL;
    fd->bed_avg = NULL;
    for (int l = 0; l < 4; ++l) { free(fd->fsums[l]); fd->fsums[l] = NULL; }
}

static gf_mixer *mixer_new(const flow_data *fd, const char *path, void **buf, gf_mix_restore_report *rep, char *err,
                           size_t errlen);

/* n tracers at phase 0 by the density there (gf_mix_seed_density), as the
 * grains are when they are coloured; by the frames' average when the
 * phase-0 blend is empty (a flow of frames not read from fields). */
static void seed_start(gf_mixer *m, const flow_data *fd, float *x, float *y, int n)
{
    if (!fd->rho0 || gf_mix_seed_density(m, fd->rho0, x, y, n) != GF_OK) gf_mix_seed(m, x, y, n);
}

/* With fd->confine, the tracers outside phase 0's density (1) or outside
 * the cycle-averaged bed (2) put back (gf_mix_confine); returns how many
 * (0 without, or when the work cannot be had: then nothing is moved). */
static long confine_period(const gf_mixer *m, flow_data *fd, float *x, float *y, int n)
{
    if (fd->confine == 2 && !fd->bed_avg) {   /* the bed of the cycle average: its cells, weight 1 */
        const size_t cells = (size_t)fd->d.nx * fd->d.ny;
        if ((fd->bed_avg = malloc(sizeof(float) * cells)))
            for (size_t i = 0; i < cells; ++i) fd->bed_avg[i] = fd->phi_avg[i] >= fd->d.rho_min ? 1.0f : 0.0f;
    }
    const float *target = fd->confine == 2 ? fd->bed_avg : fd->confine == 1 ? fd->rho0 : NULL;
    if (!target) return 0;
    if (!fd->cwork) {
        fd->cbytes = gf_mix_confine_bytes(m);
        if (!fd->cbytes || !(fd->cwork = malloc(fd->cbytes))) return 0;
    }
    long moved = 0;
    return gf_mix_confine(m, target, x, y, n, fd->cwork, fd->cbytes, &moved, NULL) == GF_OK ? moved : 0;
}

/* The file `name` of the run SRC names: in SRC (a run directory); beside
 * SRC when it is a .gff file: DIR/name for DIR/fields.gff (granflow run's),
 * DIR/X_name for any other DIR/X.gff (a realization of granflow envelope). */
static void beside_source(const char *src, const char *name, char *out, size_t n)
{
    const size_t L = strlen(src);
    if (L > 4 && !strcmp(src + L - 4, ".gff")) {
        const char *slash = strrchr(src, '/');
        const char *base = slash ? slash + 1 : src;
        const int dl = slash ? (int)(slash - src) + 1 : 0, bl = (int)(src + L - 4 - base);
        if (bl == 6 && !strncmp(base, "fields", 6)) snprintf(out, n, "%.*s%s", dl, src, name);
        else snprintf(out, n, "%.*s%.*s_%s", dl, src, bl, base, name);
    } else snprintf(out, n, "%s/%s", src, name);
}

/* The grains' collective spread (kind DISP_SINGLE of dispersion.csv): the
 * mean square spread per component of each grain's displacement about the
 * mean of its start block (blocks of about two mean diameters), its growth
 * a period from lag 2 to 8 (dispersion_single_growth). */
typedef struct collective_src {
    int have;                 /* the single grains' sums are there */
    double growth;            /* (spread(8) - spread(2)) / 6 */
    double growth_half[2];    /* the same for each half of the run (-1: none, a dispersion of version 4) */
    double growth_xy[2];      /* the whole run's per component (x, y) */
    int nx, ny, pool;
    double cx, cy;
} collective_src;

/* Cells each side of a block of about two mean diameters dmean, at least one. */
static int collective_pool(double dmean, double cx)
{
    const int p = (int)lround(2.0 * dmean / cx);
    return p < 1 ? 1 : p;
}

static void collective_of(const dispersion *d, const fields_file *ff, collective_src *c)
{
    memset(c, 0, sizeof *c);
    const double dmean = 0.5 * (ff->sf.s.diameter_min + ff->sf.s.diameter_max);
    c->nx = d->nx; c->ny = d->ny; c->cx = d->cx; c->cy = d->cy;
    c->pool = collective_pool(dmean, d->cx);
    c->have = dispersion_single_growth(d, c->pool, &c->growth);
    dispersion_single_growth_xy(d, c->pool, c->growth_xy);
    for (int h = 0; h < 2; ++h)
        if (dispersion_single_growth_half(d, c->pool, h, &c->growth_half[h]) != 1) c->growth_half[h] = -1.0;
}

/* The tracers' own collective spread growth, measured as the grains' is:
 * NT tracers seeded over the bed, moved through m (with the noise) for
 * CYC periods, their displacements over 2 and 8 periods summed on the
 * grains' cells. -1 out of memory. */
enum { COLL_TRACERS = 4000, COLL_CYCLES = 40 };
static double collective_tracers(gf_mixer *m, flow_data *fd, const collective_src *c, int steps, int noise,
                                 double txy[2])
{
    dispersion t;
    if (dispersion_new(&t, c->nx, c->ny, c->cx, c->cy, fd->d.period)) return -1.0;
    float *h = malloc(sizeof(float) * 2 * COLL_TRACERS * 9);
    if (!h) { dispersion_free(&t); return -1.0; }
    float *x = h, *y = h + COLL_TRACERS;   /* row r (2 NT floats) holds period r mod 9 */
    seed_start(m, fd, x, y, COLL_TRACERS);
    for (int p = 1; p <= COLL_CYCLES; ++p) {
        float *px = h + (size_t)2 * COLL_TRACERS * ((p - 1) % 9), *qx = h + (size_t)2 * COLL_TRACERS * (p % 9);
        memcpy(qx, px, sizeof(float) * 2 * COLL_TRACERS);
        gf_mix_advect(m, qx, qx + COLL_TRACERS, COLL_TRACERS, &(gf_mix_advect_desc){ .t0 = (double)(p - 1) *
                fd->d.period, .periods = 1, .steps = steps, .noise = noise });
        confine_period(m, fd, qx, qx + COLL_TRACERS, COLL_TRACERS);
        const int lags[2] = { 2, 8 }, li[2] = { 1, 3 };
        for (int q = 0; q < 2; ++q) {
            if (p < lags[q]) continue;
            const float *ox = h + (size_t)2 * COLL_TRACERS * ((p - lags[q]) % 9);
            gf_mix_dispersion_add(&(gf_mix_moves_desc){ .nx = c->nx, .ny = c->ny, .cx = (float)c->cx,
                    .cy = (float)c->cy, .x0 = ox, .y0 = ox + COLL_TRACERS, .x1 = qx, .y1 = qx + COLL_TRACERS,
                    .n = COLL_TRACERS }, t.sums[li[q]][DISP_SINGLE]);
        }
    }
    double g;
    dispersion_single_growth(&t, c->pool, &g);
    if (txy) dispersion_single_growth_xy(&t, c->pool, txy);
    free(h);
    dispersion_free(&t);
    return g;
}

/* The dispersion sums for SRC (*d->sums[0] NULL: none): o->dispersion (a
 * dispersion.csv or the run directory holding one) when given, else SRC's
 * own (beside its fields.gff), read when the diffusivity is measured or
 * left to the default; their grid must be that of the fields. 0, or -1
 * with err (--diffusivity measured without a file, a bad file, another
 * grid). With coll, the grains' collective spread as read (collective_of). */
static int dispersion_for(const char *src, const mix_opts *o, const fields_file *ff, dispersion *d,
                          collective_src *coll, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    if (coll) memset(coll, 0, sizeof *coll);
    if (o->measured == 0 && !o->dispersion) return 0;
    char path[1200];
    const char *a = o->dispersion ? o->dispersion : src;
    const size_t L = a ? strlen(a) : 0;
    if (!a) return 0;
    if (L > 4 && !strcmp(a + L - 4, ".csv")) snprintf(path, sizeof path, "%s", a);
    else beside_source(a, "dispersion.csv", path, sizeof path);
    char e2[1400];
    int rc = dispersion_read(path, d, e2, sizeof e2);
    if (rc == 1 && o->measured < 0 && !o->dispersion) return 0;   /* the default, and nothing measured */
    if (rc == 1) {
        snprintf(err, errlen, "%s: no such file; --diffusivity measured and --dispersion need the grains' "
                 "dispersion, which granflow run --out writes (dispersion.csv, a run that drives); accepted: "
                 "--dispersion RUN_DIR of such a run, or --diffusivity D with a number", path);
        return -1;
    }
    if (rc) { snprintf(err, errlen, "%s", e2); return -1; }
    if (coll) collective_of(d, ff, coll);   /* on the grains' own cells, before any regrid */
    const gf_fields_dims k = gf_fields_get_dims(ff->f);
    const double per = gf_scene_cycle_time(&ff->sf.s);
    /* fields on other cells of the same container (a continuum model's
     * coarser grid): the grains' sums shared out by the cells' overlaps */
    if ((d->nx != k.nx || d->ny != k.ny) && k.cx >= d->cx * (1.0 - 1e-6) && k.cy >= d->cy * (1.0 - 1e-6) &&
        fabs(d->period - per) <= 1e-6 * per) {
        dispersion c;
        const int g = dispersion_regrid(d, k.nx, k.ny, k.cx, k.cy, &c);   /* 1: another container (refused below) */
        if (g < 0) {
            snprintf(err, errlen, "%s: out of memory putting the dispersion on the fields' cells", path);
            dispersion_free(d);
            return -1;
        }
        if (g == 0) { dispersion_free(d); *d = c; }
    }
    if (d->nx != k.nx || d->ny != k.ny || fabs(d->cx - k.cx) > 1e-6 * k.cx || fabs(d->cy - k.cy) > 1e-6 * k.cy ||
        fabs(d->period - per) > 1e-6 * per) {
        snprintf(err, errlen, "%s: a dispersion on %d x %d cells of %g x %g over a period %g, but the fields are on "
                 "%d x %d cells of %g x %g with a period %g; accepted: the dispersion of a run of the same scene "
                 "grid and drive period, or of one on finer cells of the same container (a model's coarser grid)", path, d->nx, d->ny, d->cx, d->cy, d->period, k.nx, k.ny, k.cx, k.cy, per);
        dispersion_free(d);
        return -1;
    }
    return 0;
}

/* The mean flow's own dispersion of neighbour pairs, the part of the
 * grains' that the tracers get from the flow already: npairs pairs of
 * tracers sqrt(r2) apart (directions turned by the golden angle), their
 * midpoints placed as gf_mix_seed places tracers, at phase 0 (where the
 * grains' pairs start: cycle ends), advected without noise; after 1, 2, 4
 * and 8 periods (up to maxlag) their relative displacement over sqrt 2,
 * from the midpoint, summed like the grains' (gf_mix_dispersion_add) into
 * out[l] (allocated here, zeroed; the caller frees them). 0, or -1 with
 * err. */
static int flow_pair_sums(const flow_data *fd, const char *path, double r2, int npairs, long steps_opt, int maxlag,
                          double *out[4], char *err, size_t errlen)
{
    const gf_mix_flow_desc *d = &fd->d;
    const size_t cells = (size_t)d->nx * d->ny, np = (size_t)npairs;
    void *buf = NULL;
    float *x = malloc(sizeof(float) * 2 * np), *y = malloc(sizeof(float) * 2 * np);
    float *mx = malloc(sizeof(float) * np), *my = malloc(sizeof(float) * np);   /* the midpoints at the start */
    float *sx = malloc(sizeof(float) * np), *sy = malloc(sizeof(float) * np);   /* the separations then */
    float *ex = malloc(sizeof(float) * np), *ey = malloc(sizeof(float) * np);   /* midpoint + relative move / sqrt 2 */
    int rc = -1;
    gf_mixer *m = NULL;
    if (!x || !y || !mx || !my || !sx || !sy || !ex || !ey) { snprintf(err, errlen, "out of memory"); goto done; }
    if (!(m = mixer_new(fd, path, &buf, NULL, err, errlen))) goto done;
    seed_start(m, fd, mx, my, npairs);
    /* partners inside the container (one at a wall moves its midpoint a little) */
    const double h = 0.5 * sqrt(r2), turn = 2.399963229728653;   /* pi (3 - sqrt 5) */
    const float W = (float)d->nx * d->cx, H = (float)d->ny * d->cy;
    for (size_t k = 0; k < np; ++k) {
        const double c = cos(turn * (double)k) * h, sn = sin(turn * (double)k) * h;
        x[2 * k] = fminf(fmaxf((float)(mx[k] + c), 0.0f), W);
        y[2 * k] = fminf(fmaxf((float)(my[k] + sn), 0.0f), H);
        x[2 * k + 1] = fminf(fmaxf((float)(mx[k] - c), 0.0f), W);
        y[2 * k + 1] = fminf(fmaxf((float)(my[k] - sn), 0.0f), H);
        mx[k] = 0.5f * (x[2 * k] + x[2 * k + 1]);
        my[k] = 0.5f * (y[2 * k] + y[2 * k + 1]);
        sx[k] = x[2 * k] - x[2 * k + 1];
        sy[k] = y[2 * k] - y[2 * k + 1];
    }
    const int steps = steps_opt ? (int)steps_opt : gf_mix_steps_per_period(m);
    int done_p = 0;
    for (int l = 0; l < 4 && (1 << l) <= maxlag; ++l) {
        const int L = 1 << l;   /* 1, 2, 4, 8 */
        if (!(out[l] = calloc(cells * GF_MIX_DISP_SUMS, sizeof(double)))) { snprintf(err, errlen, "out of memory"); goto done; }
        gf_mix_advect(m, x, y, 2 * npairs, &(gf_mix_advect_desc){ .t0 = (double)done_p * d->period,
                .periods = L - done_p, .steps = steps, .noise = 0 });
        done_p = L;
        for (size_t k = 0; k < np; ++k) {
            ex[k] = (float)(mx[k] + 0.70710678 * ((double)(x[2 * k] - x[2 * k + 1]) - sx[k]));
            ey[k] = (float)(my[k] + 0.70710678 * ((double)(y[2 * k] - y[2 * k + 1]) - sy[k]));
        }
        gf_mix_dispersion_add(&(gf_mix_moves_desc){ .nx = d->nx, .ny = d->ny, .cx = d->cx, .cy = d->cy, .x0 = mx,
                .y0 = my, .x1 = ex, .y1 = ey, .n = npairs }, out[l]);
    }
    rc = 0;
done:
    free(buf); free(x); free(y); free(mx); free(my); free(sx); free(sy); free(ex); free(ey);
    return rc;
}

/* The flow of ff; with dsums (the grains' dispersion sums on its grid), D
 * per cell from them (o->diffusivity times it), less the mean flow's own
 * part (flow_pair_sums, o->flow_pairs of them, all four lags with
 * all_lags, else up to o->dlag). */
static int flow_from_fields(const fields_file *ff, const char *path, const mix_opts *o, const double *dsums,
                            int all_lags, flow_data *fd, char *err, size_t errlen)
{
    memset(fd, 0, sizeof *fd);
    const gf_fields_dims k = gf_fields_get_dims(ff->f);
    const int F = o->average ? 1 : k.frames;
    const size_t cells = (size_t)k.nx * k.ny, n = cells * F;
    for (int fr = 0; fr < k.frames; ++fr)
        if (gf_fields_samples(ff->f, fr) == 0) {
            snprintf(err, errlen, "%s: frame %d of %d has no samples; accepted: fields of a run that sampled every "
                     "frame (run.cycles >= 1)", path, fr, k.frames);
            return -1;
        }
    fd->vx = malloc(n * sizeof(float));
    fd->vy = malloc(n * sizeof(float));
    fd->rho = malloc(n * sizeof(float));
    fd->diff = calloc(cells, sizeof(float));
    fd->phi_avg = malloc(cells * sizeof(double));
    fd->rho0 = malloc(cells * sizeof(float));
    if (!fd->vx || !fd->vy || !fd->rho || !fd->diff || !fd->phi_avg || !fd->rho0) {
        flow_free(fd);
        snprintf(err, errlen, "out of memory for a flow of %zu values", n);
        return -1;
    }
    double tmax = 0.0, dsum = 0.0, wsum = 0.0;
    const gf_scene *sc = &ff->sf.s;
    fd->dmean = 0.5 * (sc->diameter_min + sc->diameter_max);
    for (int fr = 0; fr < F; ++fr)
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_fields_cell_values c;
                gf_fields_cell(ff->f, o->average ? -1 : fr, ix, iy, &c);
                const size_t i = (size_t)fr * cells + (size_t)iy * k.nx + ix;
                fd->vx[i] = (float)c.vx;
                fd->vy[i] = (float)c.vy;
                fd->rho[i] = (float)c.phi;
            }
    /* phase 0 lies halfway between the last frame's centre and the first's */
    for (size_t i = 0; i < cells; ++i) {
        const float r = 0.5f * (fd->rho[i] + fd->rho[(size_t)(F - 1) * cells + i]);
        fd->rho0[i] = r >= (float)o->rho_min ? r : 0.0f;
    }
    gf_mix_flow_desc *d = &fd->d;
    d->nx = k.nx; d->ny = k.ny; d->frames = F;
    d->cx = (float)k.cx; d->cy = (float)k.cy;
    d->period = (float)gf_scene_cycle_time(sc);
    d->vx = fd->vx; d->vy = fd->vy; d->rho = fd->rho;
    d->rho_min = (float)o->rho_min;
    d->diff = fd->diff;   /* zero until the dispersion is known */
    d->sample_cell = (float)(o->sample_cell > 0.0 ? o->sample_cell : 2.5 * fd->dmean);
    d->seed = (uint64_t)o->seed;
    d->project = !o->no_project;
    d->interp = o->bilinear ? GF_MIX_BILINEAR : GF_MIX_CONSERVATIVE;
    fd->restore = (int)o->restore;
    fd->confine = o->confine;
    fd->restore_periods = (int)o->restore_periods;
    fd->restore_lattice = (int)o->restore_lattice;
    fd->steps = (int)o->steps;
    int li = 0;
    while (li < 3 && (1 << li) < o->dlag) ++li;
    const float lag_t = (float)((1 << li) * gf_scene_cycle_time(sc));
    if (dsums && o->flow_pairs > 0) {
        /* the grains' pairs' distance; a dispersion of a run before it was
         * recorded: the mean diameter, about the contact distance */
        const double r2 = o->pair_r2 > 0.0 ? o->pair_r2 : fd->dmean * fd->dmean;
        if (flow_pair_sums(fd, path, r2, (int)o->flow_pairs, o->steps, all_lags ? 8 : 1 << li, fd->fsums, err, errlen)) {
            flow_free(fd);
            return -1;
        }
    }
    if (dsums && gf_mix_dispersion_field(&(gf_mix_dispersion_desc){ .nx = k.nx, .ny = k.ny, .cx = (float)k.cx,
            .cy = (float)k.cy, .period = lag_t, .sums = dsums, .flow_sums = fd->fsums[li], .pool = (int)o->dpool,
            .min_dof = 30.0 }, fd->diff, NULL, NULL, NULL) != GF_OK) {
        flow_free(fd);
        snprintf(err, errlen, "%s: the dispersion sums are refused (a negative count or square, or a non-finite "
                 "sum); accepted: dispersion.csv as granflow run writes it", path);
        return -1;
    }
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_fields_cell_values c;
            gf_fields_cell(ff->f, -1, ix, iy, &c);
            const size_t i = (size_t)iy * k.nx + ix;
            fd->phi_avg[i] = c.phi;
            if (c.T > tmax) tmax = c.T;
            float D = dsums ? (float)(o->measured == 1 ? o->diffusivity * fd->diff[i] : fd->diff[i])
                      : o->enskog ? (float)(o->diffusivity * gf_mix_enskog_diffusivity((float)c.phi, (float)c.T,
                                                                                       (float)fd->dmean))
                      : (float)o->diffusivity;
            fd->diff[i] = c.phi >= o->rho_min ? D : 0.0f;
            dsum += c.phi * fd->diff[i];
            wsum += c.phi;
        }
    /* a continuum model's fields carry no realization records (granflow
     * hydro writes none) and their T is only the spread between samples */
    if (o->enskog && (ff->nreal == 0 || !(tmax > 0.0))) {
        flow_free(fd);
        snprintf(err, errlen, "%s: --diffusivity enskog needs a granular temperature, and these fields have none "
                 "(a continuum model's run); accepted there: --diffusivity D with a number", path);
        return -1;
    }
    d->diffusivity = (float)(wsum > 0.0 ? dsum / wsum : 0.0);   /* reported; diff is used */
    fd->nshow = fields_rows_shown(ff->f);
    return 0;
}

/* ---- the tracers --------------------------------------------------------- */

/* A mixer for the flow in a fresh buffer (*buf, to free), its density
 * restored when fd->restore asks (rep: what the restore did, may be NULL);
 * NULL with err. */
static gf_mixer *mixer_new(const flow_data *fd, const char *path, void **buf, gf_mix_restore_report *rep, char *err,
                           size_t errlen)
{
    gf_fault where;
    gf_mixer *m = NULL;
    *buf = NULL;
    if (rep) memset(rep, 0, sizeof *rep);
    const size_t bytes = gf_mix_bytes(&fd->d);
    gf_status st = bytes ? GF_OK : gf_mix_check(&fd->d, &where);
    if (st == GF_OK && !(*buf = malloc(bytes))) { snprintf(err, errlen, "out of memory (%zu bytes)", bytes); return NULL; }
    if (st == GF_OK) st = gf_mix_init(&m, &fd->d, *buf, bytes, &where);
    if (st != GF_OK) {
        snprintf(err, errlen, "%s: the flow is refused (%s: %s, index %ld; accepted: %s)", path, gf_status_str(st),
                 where.key ? where.key : "", where.index, where.accepted ? where.accepted : "?");
        return NULL;
    }
    if (fd->restore > 0 && fd->rho0) {
        const gf_mix_restore_desc rd = { .rho = fd->rho0, .lattice = fd->restore_lattice,
                                         .periods = fd->restore_periods, .rounds = fd->restore, .steps = fd->steps > 0 ? fd->steps : gf_mix_steps_per_period(m) };
        const size_t wb = gf_mix_restore_bytes(m, &rd);
        void *work = wb ? malloc(wb) : NULL;
        if (!work) { snprintf(err, errlen, "out of memory (%zu bytes) for the density restore", wb); return NULL; }
        st = gf_mix_restore_density(m, &rd, work, wb, rep, &where);
        free(work);
        if (st != GF_OK) {
            snprintf(err, errlen, "%s: the density restore is refused (%s: %s, index %ld; accepted: %s)", path,
                     gf_status_str(st), where.key ? where.key : "", where.index, where.accepted ? where.accepted : "?");
            return NULL;
        }
    }
    return m;
}

/* Cycle c of the tracers: c = 0 measures the start, c > 0 first advances
 * one period; Lacey and segregation of the left/right and top/bottom halves. */
static void tracer_cycle(gf_mixer *m, flow_data *fd, const mix_opts *o, float *x, float *y, int n, long c,
                         int steps, int noise, const uint8_t *clr, const uint8_t *ctb, double *l1, double *s1,
                         double *l2, double *s2, long *moved)
{
    if (c > 0) gf_mix_advect(m, x, y, n, &(gf_mix_advect_desc){ .t0 = (double)(c - 1) * fd->d.period, .periods = 1,
            .steps = steps, .noise = noise });
    if (c > 0 && o->eddy.msd > 0.0f) gf_mix_eddies(m, x, y, n, &o->eddy, (uint64_t)(c - 1));
    if (c > 0) {
        const long k = confine_period(m, fd, x, y, n);
        if (moved) *moved += k;
    }
    gf_mix_indices(m, x, y, clr, n, l1, s1);
    gf_mix_indices(m, x, y, ctb, n, l2, s2);
}

/* The Lacey curves of the tracers through ff's flow, D from dsums when
 * given (see mix_curve). */
static int curve_with(const fields_file *ff, const mix_opts *o0, const double *dsums, double *curve, int *steps_used,
                      double coll_out[2], char *err, size_t errlen)
{
    flow_data fd;
    mix_opts oc = *o0;
    const mix_opts *o = &oc;
    if (flow_from_fields(ff, ff->sf.s.name, o, dsums, 0, &fd, err, errlen)) return -1;
    void *buf = NULL;
    float *x = NULL, *y = NULL;
    uint8_t *clr = NULL, *ctb = NULL;
    int rc = -1;
    gf_mixer *m = mixer_new(&fd, ff->sf.s.name, &buf, NULL, err, errlen);
    if (!m) goto done;
    const int n = (int)o->tracers;
    const int steps = o->steps ? (int)o->steps : gf_mix_steps_per_period(m);
    if (o->coll_use > 0.0 && o->coll_grains >= 0.0) {
        /* a half's collective motion: its grains' growth beyond its own flow's tracers' */
        const collective_src cs = { .have = 1, .growth = o->coll_grains, .nx = fd.d.nx, .ny = fd.d.ny, .cx = fd.d.cx,
                                    .cy = fd.d.cy, .pool = collective_pool(fd.dmean, fd.d.cx) };
        const double tg = collective_tracers(m, &fd, &cs, steps, fd.d.diffusivity > 0.0f, NULL);
        if (tg < -0.5) { snprintf(err, errlen, "out of memory"); goto done; }
        const double ex = o->coll_grains - tg;
        oc.eddy.msd = (float)(o->coll_use * (ex > 0.0 ? ex : 0.0));
        if (coll_out) { coll_out[0] = tg; coll_out[1] = oc.eddy.msd; }
    }
    x = malloc(sizeof(float) * n); y = malloc(sizeof(float) * n);
    clr = malloc(n); ctb = malloc(n);
    if (!x || !y || !clr || !ctb) { snprintf(err, errlen, "out of memory"); goto done; }
    seed_start(m, &fd, x, y, n);
    gf_mix_colour_halves(m, x, y, n, 0, clr);
    gf_mix_colour_halves(m, x, y, n, 1, ctb);
    for (long c = 0; c <= o->cycles; ++c) {
        double s1, s2;
        tracer_cycle(m, &fd, o, x, y, n, c, steps, fd.d.diffusivity > 0.0f, clr, ctb, &curve[2 * c], &s1,
                     &curve[2 * c + 1], &s2, NULL);
    }
    if (steps_used) *steps_used = steps;
    rc = 0;
done:
    free(buf); free(x); free(y); free(clr); free(ctb);
    flow_free(&fd);
    return rc;
}

int mix_curve(const fields_file *ff, const mix_opts *o, double *curve, int *steps_used, char *err, size_t errlen)
{
    if (o->measured == 1) {
        snprintf(err, errlen, "%s: the tracer curve alone takes no dispersion; accepted: --diffusivity D or enskog",
                 ff->sf.s.name);
        return -1;
    }
    return curve_with(ff, o, NULL, curve, steps_used, NULL, err, errlen);
}

/* The estimate's own spread: the curves of the two halves in time of the
 * particle run, its first half's fields (fields-first.gff beside gff) and
 * the rest (the whole less the first), each with its half of the
 * dispersion (lag index l, when dsp holds one). 1 when the run kept no
 * halves, 0 with ca, cb (2 (cycles + 1) each), -1 with err. */
static int half_curves(const char *gff, const dispersion *dsp, int l, const mix_opts *o, const collective_src *cs,
                       double *ca, double *cb, mix_result *r, char *err, size_t errlen)
{
    char fp[1200];
    const size_t L = strlen(gff);
    if (L >= 10 && !strcmp(gff + L - 10, "fields.gff")) snprintf(fp, sizeof fp, "%.*sfields-first.gff", (int)(L - 10), gff);
    else return 1;
    FILE *probe = fopen(fp, "rb");
    if (!probe) return 1;
    fclose(probe);
    fields_file fa, fb;
    memset(&fa, 0, sizeof fa);
    memset(&fb, 0, sizeof fb);
    double *ds = NULL;
    int rc = -1;
    if (fields_file_read(fp, &fa, err, errlen) || fields_file_read(gff, &fb, err, errlen)) goto out;
    const gf_fields_dims ka = gf_fields_get_dims(fa.f), kb = gf_fields_get_dims(fb.f);
    if (ka.nsums != kb.nsums || ka.nx != kb.nx || ka.ny != kb.ny || ka.frames != kb.frames) {
        snprintf(err, errlen, "%s: another grid than %s's; accepted: the first half granflow run wrote beside it", fp,
                 gff);
        goto out;
    }
    /* halves that are two sets of an ensemble's realizations (fields-first.gff holds some of them) */
    r->halves_real = fa.nreal >= 1 && fb.nreal > fa.nreal ? fa.nreal : 0;
    int64_t *sb = gf_fields_sums_mut(fb.f);
    const int64_t *sa = gf_fields_sums(fa.f);
    for (size_t k = 0; k < kb.nsums; ++k) sb[k] -= sa[k];
    for (int fr = 0; fr < ka.frames; ++fr)
        if (gf_fields_samples(fa.f, fr) <= 0 || gf_fields_samples(fb.f, fr) <= 0) { rc = 1; goto out; }
    if (dsp && dsp->sums[0][0]) {
        ds = malloc(sizeof(double) * (size_t)dsp->nx * dsp->ny * GF_MIX_DISP_SUMS);
        if (!ds) { snprintf(err, errlen, "out of memory"); goto out; }
    }
    for (int h = 0; h < 2; ++h) {
        if (ds) dispersion_get(dsp, l, h, ds);
        /* each half's collective motion from its own grains (a dispersion of version 4: the run's) */
        mix_opts oh = *o;
        oh.coll_use = r->coll_factor;
        oh.coll_grains = cs && r->coll_factor > 0.0 ? cs->growth_half[h] : -1.0;
        double co[2] = { -1.0, -1.0 };
        if (curve_with(h ? &fb : &fa, &oh, ds, h ? cb : ca, NULL, co, err, errlen)) goto out;
        r->coll_half_grains[h] = oh.coll_grains;
        r->coll_half_tracers[h] = co[0];
        r->coll_half_msd[h] = oh.coll_grains >= 0.0 ? co[1] : (double)o->eddy.msd;
    }
    rc = 0;
out:
    free(ds);
    fields_file_free(&fa);
    fields_file_free(&fb);
    return rc;
}

/* The sums of lag index l (both halves) into out; 1 when they hold any sample */
static int lag_sums(const dispersion *d, int l, double *out)
{
    dispersion_get(d, l, -1, out);
    double cnt = 0.0;
    for (size_t c = 0; c < (size_t)d->nx * d->ny; ++c) cnt += out[c * GF_MIX_DISP_SUMS + GF_MIX_DISP_N];
    return cnt > 0.0;
}

/* first cycle of a curve (stride 2, offset w) at or above 0.9; -1: never */
static int first_09(const double *c, long cycles, int w)
{
    for (long q = 0; q <= cycles; ++q)
        if (c[2 * q + w] >= 0.9) return (int)q;
    return -1;
}

/* The estimate's spread over the realizations of an ensemble (three or
 * more, their files DIR/realizations/seed_S.gff beside gff): G groups (each
 * realization alone, or dealt round into GF_MIX_GROUPS when there are
 * more), each mixed alone with its own grains' dispersion (lag index l) and
 * collective growth, or with dsp whole when the dispersion was given from
 * elsewhere (given). 1 when gff is no such ensemble (or a realization's
 * files are missing), 0 with G curves of 2 (cycles + 1) in cg and
 * r->ngroups, -1 with err. */
static int group_curves(const char *gff, const fields_file *ff, const dispersion *dsp, int given, int l,
                        const mix_opts *o, const collective_src *cs, double *cg, mix_result *r, char *err,
                        size_t errlen)
{
    const size_t L = strlen(gff);
    if (ff->nreal < 3 || L < 10 || strcmp(gff + L - 10, "fields.gff")) return 1;
    const int G = ff->nreal < GF_MIX_GROUPS ? ff->nreal : GF_MIX_GROUPS;
    char dir[1100], (*paths)[1300] = malloc(sizeof *paths * (size_t)ff->nreal);
    const char **member = malloc(sizeof *member * (size_t)ff->nreal);
    const gf_fields_dims k = gf_fields_get_dims(ff->f);
    double *ds = dsp ? malloc(sizeof(double) * (size_t)k.nx * k.ny * GF_MIX_DISP_SUMS) : NULL;
    int rc = 0;
    if (!paths || !member || (dsp && !ds)) { snprintf(err, errlen, "out of memory"); rc = -1; }
    snprintf(dir, sizeof dir, "%.*s", L > 10 ? (int)(L - 11) : 1, L > 10 ? gff : ".");
    for (int q = 0; q < ff->nreal && !rc; ++q) {
        char dp[1400];
        realization_path(dir, ff->real[q].seed, paths[q], sizeof paths[q]);
        realization_beside(paths[q], "dispersion.csv", dp, sizeof dp);
        if (access(paths[q], R_OK) != 0 || (dsp && !given && access(dp, R_OK) != 0)) rc = 1;
    }
    if (!rc && dsp && given) dispersion_get(dsp, l, -1, ds);
    for (int g = 0; g < G && !rc; ++g) {
        int nm = 0;
        for (int q = g; q < ff->nreal; q += G) member[nm++] = paths[q];
        fields_file fg;
        dispersion dg;
        const int own = dsp && !given;   /* the group's own grains */
        if (realizations_merge(member, nm, &fg, own ? &dg : NULL, err, errlen)) { rc = -1; break; }
        mix_opts og = *o;
        og.coll_use = r->coll_factor;
        og.coll_grains = cs && r->coll_factor > 0.0 ? cs->growth : -1.0;
        if (own && (dg.nx != k.nx || dg.ny != k.ny)) {
            snprintf(err, errlen, "%s: another grid than %s's", member[0], gff);
            rc = -1;
        } else if (own) {
            collective_src c1;
            collective_of(&dg, &fg, &c1);
            if (cs && r->coll_factor > 0.0) og.coll_grains = c1.have ? c1.growth : -1.0;
            dispersion_get(&dg, l, -1, ds);
        }
        if (!rc) rc = curve_with(&fg, &og, ds, cg + (size_t)g * 2 * (o->cycles + 1), NULL, NULL, err, errlen);
        fields_file_free(&fg);
        if (own) dispersion_free(&dg);
    }
    free(paths);
    free((void *)member);
    free(ds);
    if (rc) return rc;
    r->ngroups = G;
    return 0;
}

/* ---- pictures ----------------------------------------------------------- */

/* bed cells light grey, the rest white, in a panel at (ox, oy) of S pixels a cell */
static const uint8_t BED_RGB[3] = { 225, 225, 225 }, AIR_RGB[3] = { 255, 255, 255 };

static void bed_background(rs_canvas *c, const flow_data *fd, int ox, int oy, int S)
{
    for (int iy = 0; iy < fd->nshow; ++iy)
        for (int ix = 0; ix < fd->d.nx; ++ix)
            rs_fill(c, ox + ix * S, oy + (fd->nshow - 1 - iy) * S, S, S,
                    fd->phi_avg[(size_t)iy * fd->d.nx + ix] >= fd->d.rho_min ? BED_RGB : AIR_RGB);
}

/* the panel's axes: the container's x and y in mean grain diameters */
static void panel_axes(rs_canvas *c, const flow_data *fd, int ox, int oy, int S, int flags)
{
    rs_axes(c, ox, oy, fd->d.nx * S, fd->nshow * S, 0.0, fd->d.nx * fd->d.cx / fd->dmean, 0.0,
            fd->nshow * fd->d.cy / fd->dmean, flags, "x [d]", "y [d]");
}

static void disk(rs_canvas *c, double x, double y, double r, const uint8_t rgb[3])
{
    int r0 = (int)ceil(r);
    for (int dy = -r0; dy <= r0; ++dy)
        for (int dx = -r0; dx <= r0; ++dx)
            if (dx * dx + dy * dy <= r * r + 0.25) rs_px(c, (int)lround(x) + dx, (int)lround(y) + dy, rgb);
}

static void hue(double h, uint8_t rgb[3])
{
    h = 6.0 * (h - floor(h));
    int i = (int)h;
    double f = h - i, q = 1.0 - f;
    double r = 0, g = 0, b = 0;
    switch (i) {
    case 0: r = 1; g = f; break;
    case 1: r = q; g = 1; break;
    case 2: g = 1; b = f; break;
    case 3: g = q; b = 1; break;
    default: r = 1; b = q; break;
    case 4: r = f; b = 1; break;
    }
    rgb[0] = (uint8_t)(20 + 170 * r); rgb[1] = (uint8_t)(20 + 150 * g); rgb[2] = (uint8_t)(20 + 170 * b);
}

static int write_picture(const rs_canvas *c, const char *out, const char *name, char *err, size_t errlen)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", out, name);
    return rs_write_png(c, path, err, errlen);
}

/* 2 x 3 panels: vertical bands (top row) and horizontal layers (bottom), at
 * cycles 0, 1 and N; a tracer is a disk that covers its share of the bed */
static int write_bands(const char *out, const flow_data *fd, const char *scene, const float *const pos[3][2], int n,
                       const uint8_t *cv, const uint8_t *ch, long bands, long cycles, char *err, size_t errlen)
{
    const int S = 8, pw = fd->d.nx * S, ph = fd->nshow * S, gx = 22, gy = 30;
    char title[200], sub[300];
    snprintf(title, sizeof title, "bands: %s, tracers by their band at the start", scene);
    snprintf(sub, sizeof sub, "%d tracers in %ld vertical bands (top row) and %ld horizontal layers (bottom row), "
             "at cycles 0, 1 and %ld\nof the flow; x, y in grain diameters d", n, bands, bands, cycles);
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 14, mb = RS_AX_MARGIN_BOTTOM + 74;
    int W = ml + 3 * pw + 2 * gx + 16, H = mt + 2 * ph + gy + mb;
    if (W < ml + 330) W = ml + 330;
    rs_canvas c;
    if (rs_init_titled(&c, W, H, title, sub, err, errlen)) return -1;
    double bed = 0.0;
    for (size_t i = 0; i < (size_t)fd->d.nx * fd->d.ny; ++i) bed += fd->phi_avg[i] >= fd->d.rho_min;
    const double r = fmax(1.0, 1.1 * sqrt(bed * S * S / (3.14159 * n)));
    static const uint8_t col[2][3] = { { 25, 55, 140 }, { 245, 175, 40 } };
    const long cyc[3] = { 0, cycles < 1 ? 0 : 1, cycles };
    for (int row = 0; row < 2; ++row)
        for (int k = 0; k < 3; ++k) {
            const int ox = ml + k * (pw + gx), oy = mt + row * (ph + gy);
            bed_background(&c, fd, ox, oy, S);
            const float *x = pos[k][0], *y = pos[k][1];
            const uint8_t *cc = row ? ch : cv;
            for (int i = 0; i < n; ++i) {
                double px = ox + x[i] / fd->d.cx * S, py = oy + ph - y[i] / fd->d.cy * S;
                if (py < oy) continue;
                disk(&c, px, py, r, col[cc[i] & 1]);
            }
            rs_fill(&c, ox + pw, oy - 12, gx, ph + 12, RS_PAPER);   /* disks past the right wall */
            panel_axes(&c, fd, ox, oy, S, (k == 0 ? RS_AX_LEFT : 0) | (row == 1 ? RS_AX_BOTTOM : 0) |
                                          (row == 1 && k == 0 ? RS_AX_NAMES : 0));
            char lab[60];
            snprintf(lab, sizeof lab, "%s, cycle %ld", row ? "layers" : "bands", cyc[k]);
            rs_text(&c, ox, oy - 13, lab, 1, RS_INK);
        }
    const uint8_t sw[4][3] = { { col[0][0], col[0][1], col[0][2] }, { col[1][0], col[1][1], col[1][2] },
                               { BED_RGB[0], BED_RGB[1], BED_RGB[2] }, { AIR_RGB[0], AIR_RGB[1], AIR_RGB[2] } };
    const char *const nm[4] = { "bands 1, 3, 5, ... at cycle 0 (left to right; layers: bottom to top)",
                                "bands 2, 4, 6, ... at cycle 0", "the bed (cycle-averaged phi >= rho_min)",
                                "outside the bed" };
    rs_legend(&c, ml, mt + 2 * ph + gy + RS_AX_MARGIN_BOTTOM + 6, 4, sw, nm);
    rs_meta(&c, "granflow:area", "%d %d %d %d", ml, mt, pw, ph);
    rs_meta(&c, "granflow:panels", "3 2 %d %d", pw + gx, ph + gy);
    int rc = write_picture(&c, out, "bands.png", err, errlen);
    rs_free(&c);
    return rc;
}

/* The FTLE's two classes: regular (below the threshold thr) in blues, dark
 * at 0 to light at thr; chaotic (at or above it) in reds, light at thr to
 * dark at 3 thr and beyond. t: lambda / (3 thr). */
static void ftle_map(double t, const void *ctx, uint8_t rgb[3])
{
    (void)ctx;
    const double q = 3.0 * (t < 0.0 ? 0.0 : t);   /* lambda / thr */
    if (q < 1.0) {
        rgb[0] = (uint8_t)lround(25 + 125 * q); rgb[1] = (uint8_t)lround(55 + 140 * q); rgb[2] = (uint8_t)lround(160 + 85 * q);
    } else {
        const double a = fmin(1.0, (q - 1.0) / 2.0);
        rgb[0] = (uint8_t)lround(245 - 85 * a); rgb[1] = (uint8_t)lround(150 - 135 * a); rgb[2] = (uint8_t)lround(130 - 115 * a);
    }
}

/* lambda per seed cell by ftle_map; cells without a seed (outside the bed) grey */
static int write_ftle(const char *out, const flow_data *fd, const char *scene, const float *lam,
                      const int *cell_of_seed, int ns, double thr, int K, double unmixed, char *err, size_t errlen)
{
    static const uint8_t none[3] = { 150, 150, 150 };
    const int S = 10, pw = fd->d.nx * S, ph = fd->nshow * S;
    int nchaos = 0;
    for (int s = 0; s < ns; ++s) nchaos += !(lam[s] < thr);
    char title[200], sub[400];
    snprintf(title, sizeof title, "ftle: %s, finite-time Lyapunov exponent", scene);
    snprintf(sub, sizeof sub, "of the noise-free period map over K = %d periods, one seed a bed cell; x, y in grain "
             "diameters d\nregular (blue): FTLE below 2 ln(K) / K = %.3g per period (below 0 as 0), chaotic (red): at or "
             "above it",
             K, thr);
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 8, mb = RS_AX_MARGIN_BOTTOM + 56;
    int W = ml + pw + 170, H = mt + ph + mb;
    if (H < mt + 220) H = mt + 220;
    rs_canvas c;
    if (rs_init_titled(&c, W, H, title, sub, err, errlen)) return -1;
    rs_fill(&c, ml, mt, pw, ph, none);
    for (int s = 0; s < ns; ++s) {
        const int ix = cell_of_seed[s] % fd->d.nx, iy = cell_of_seed[s] / fd->d.nx;
        if (iy >= fd->nshow) continue;
        uint8_t rgb[3];
        ftle_map(lam[s] / (3.0 * thr), NULL, rgb);
        rs_fill(&c, ml + ix * S, mt + (fd->nshow - 1 - iy) * S, S, S, rgb);
    }
    panel_axes(&c, fd, ml, mt, S, RS_AX_LEFT | RS_AX_BOTTOM | RS_AX_NAMES);
    const int bx = ml + pw + 24, by = mt + 14, bh = ph - 20 < 150 ? 150 : (ph - 20 > 240 ? 240 : ph - 20);
    rs_colorbar(&c, bx, by, 14, bh, 0.0, 3.0 * thr, ftle_map, NULL, "FTLE [1/period]");
    /* the threshold on the bar */
    const int ty = by + (int)lround((1.0 - 1.0 / 3.0) * (bh - 1));
    rs_fill(&c, bx - 4, ty, 22, 1, RS_INK);
    rs_text(&c, bx + 56, ty - 3, "< threshold", 1, RS_INK);
    const uint8_t sw[3][3] = { { 90, 125, 205 }, { 220, 100, 85 }, { none[0], none[1], none[2] } };
    char l0[120], l1[120];
    snprintf(l0, sizeof l0, "regular: %.1f %% of the bed's mass (%d of %d seeds)", 100.0 * unmixed, ns - nchaos, ns);
    snprintf(l1, sizeof l1, "chaotic: %.1f %% (%d seed%s)%s", 100.0 * (1.0 - unmixed), nchaos, nchaos == 1 ? "" : "s",
             nchaos ? "" : ": none in this flow over K periods");
    const char *const nm[3] = { l0, l1, "no seed (outside the bed)" };
    rs_legend(&c, ml, mt + ph + RS_AX_MARGIN_BOTTOM + 6, 3, sw, nm);
    rs_meta(&c, "granflow:area", "%d %d %d %d", ml, mt, pw, ph);
    rs_meta(&c, "granflow:colorbar", "%d %d %d %d %.6g %.6g", bx, by, 14, bh, 0.0, 3.0 * thr);
    rs_meta(&c, "granflow:ftle", "threshold %.6g seeds %d chaotic %d", thr, ns, nchaos);
    int rc = write_picture(&c, out, "ftle.png", err, errlen);
    rs_free(&c);
    return rc;
}

/* Poincare section: seeds on the bed's mid-height line and on the verticals
 * at a quarter and three quarters of the width, without noise, a dot where
 * each is after every period */
static int write_poincare(const char *out, const flow_data *fd, const char *scene, gf_mixer *m, long periods,
                          int steps, char *err, size_t errlen)
{
    enum { NH = 32, NV = 12, NP = NH + 2 * NV };
    float px[NP], py[NP];
    const size_t cells = (size_t)fd->d.nx * fd->d.ny;
    double ymid = 0.0, wy = 0.0, ytop = 0.0;
    for (size_t i = 0; i < cells; ++i) {
        double yc = ((double)(i / fd->d.nx) + 0.5) * fd->d.cy;
        ymid += fd->phi_avg[i] * yc;
        wy += fd->phi_avg[i];
        if (fd->phi_avg[i] >= 0.3 && yc > ytop) ytop = yc;
    }
    ymid = wy > 0.0 ? ymid / wy : 0.5 * fd->d.ny * fd->d.cy;
    if (!(ytop > 0.0)) ytop = 2.0 * ymid;
    float wdt, hgt;
    gf_mix_extent(m, &wdt, &hgt);
    for (int k = 0; k < NH; ++k) { px[k] = (float)(wdt * (k + 0.5) / NH); py[k] = (float)ymid; }
    for (int k = 0; k < NV; ++k) {
        px[NH + k] = 0.25f * wdt; py[NH + k] = (float)(ytop * (k + 0.5) / NV);
        px[NH + NV + k] = 0.75f * wdt; py[NH + NV + k] = (float)(ytop * (k + 0.5) / NV);
    }
    const int S = 10, pw = fd->d.nx * S, ph = fd->nshow * S;
    char title[200], sub[400];
    snprintf(title, sizeof title, "poincare: %s, Poincare section of the flow", scene);
    snprintf(sub, sizeof sub, "%d seeds (one colour each: %d on the bed's mid-height, %d on each of the verticals at "
             "1/4 and 3/4\nof the width), a dot after each of %ld periods, no noise: closed curves are islands "
             "(unmixed), scatter is chaos\nx, y in grain diameters d", NP, NH, NV, periods);
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 8, mb = RS_AX_MARGIN_BOTTOM + 40;
    int W = ml + pw + 24, H = mt + ph + mb;
    rs_canvas c;
    if (rs_init_titled(&c, W, H, title, sub, err, errlen)) return -1;
    bed_background(&c, fd, ml, mt, S);
    for (long p = 0; p < periods; ++p) {
        gf_mix_advect(m, px, py, NP, &(gf_mix_advect_desc){ .t0 = (double)p * fd->d.period, .periods = 1,
                .steps = steps, .noise = 0 });
        for (int k = 0; k < NP; ++k) {
            uint8_t rgb[3];
            hue(k * 0.618034, rgb);
            const int qx = (int)(px[k] / fd->d.cx * S), qy = (int)(ph - py[k] / fd->d.cy * S);
            if (qx >= 0 && qx < pw - 1 && qy >= 0 && qy < ph - 1) rs_fill(&c, ml + qx, mt + qy, 2, 2, rgb);
        }
    }
    panel_axes(&c, fd, ml, mt, S, RS_AX_LEFT | RS_AX_BOTTOM | RS_AX_NAMES);
    const uint8_t sw[2][3] = { { BED_RGB[0], BED_RGB[1], BED_RGB[2] }, { AIR_RGB[0], AIR_RGB[1], AIR_RGB[2] } };
    const char *const nm[2] = { "the bed (cycle-averaged phi >= rho_min)", "outside the bed" };
    rs_legend(&c, ml, mt + ph + RS_AX_MARGIN_BOTTOM + 6, 2, sw, nm);
    rs_meta(&c, "granflow:area", "%d %d %d %d", ml, mt, pw, ph);
    int rc = write_picture(&c, out, "poincare.png", err, errlen);
    rs_free(&c);
    return rc;
}

/* ---- the particles' own indices, when the run recorded them ------------- */

typedef struct truth { long n; double *l; } truth;   /* 2 per cycle: left/right, top/bottom */

/* SRC/particle_mixing.csv (or beside SRC.gff); n = 0 when there is none */
static void truth_read(const char *src, truth *t)
{
    char path[1200];
    beside_source(src, "particle_mixing.csv", path, sizeof path);
    t->n = particle_mix_read_curve(path, &t->l);
}

/* Lacey against cycles: tracers solid, particles dashed, 0.9 dotted */
static int write_curves(const char *out, const double *lac, long ncyc, const truth *t, const char *title, char *err,
                        size_t errlen)
{
    char path[1200], tmp[1300];
    snprintf(path, sizeof path, "%s/mixing.svg", out);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    const double X0 = 70, X1 = 610, Y0 = 40, Y1 = 360;
    const double cmax = ncyc > 1 ? (double)(ncyc - 1) : 1.0;
#define PX(c) (X0 + (c) / cmax * (X1 - X0))
#define PY(v) (Y1 - ((v) < -0.05 ? -0.05 : ((v) > 1.05 ? 1.05 : (v))) / 1.1 * (Y1 - Y0) - 0.05 / 1.1 * (Y1 - Y0))
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"660\" height=\"420\" font-family=\"sans-serif\" "
                "font-size=\"12\">\n<rect width=\"660\" height=\"420\" fill=\"white\"/>\n");
    fprintf(fp, "<text x=\"%g\" y=\"24\" font-size=\"14\">", X0);
    for (const char *c = title; *c; ++c) {
        if (*c == '<') fputs("&lt;", fp); else if (*c == '&') fputs("&amp;", fp); else fputc(*c, fp);
    }
    fprintf(fp, "</text>\n<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" stroke=\"black\"/>\n",
            X0, Y0, X1 - X0, Y1 - Y0);
    for (int k = 0; k <= 5; ++k) {
        double v = 0.2 * k;
        fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"end\">%.1f</text>\n", X0 - 6, PY(v) + 4, v);
    }
    double step = pow(10.0, floor(log10(cmax / 5.0)));
    if (step < 1.0) step = 1.0;
    if (cmax / step > 25.0) step *= 5.0; else if (cmax / step > 10.0) step *= 2.0;
    for (double c = 0.0; c <= cmax + 1e-9; c += step)
        fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%g</text>\n", PX(c), Y1 + 18, c);
    fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">cycles</text>\n", 0.5 * (X0 + X1), Y1 + 38);
    fprintf(fp, "<text x=\"18\" y=\"%g\" transform=\"rotate(-90 18 %g)\" text-anchor=\"middle\">Lacey index</text>\n",
            0.5 * (Y0 + Y1), 0.5 * (Y0 + Y1));
    fprintf(fp, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"grey\" stroke-dasharray=\"2,3\"/>\n", X0, PY(0.9),
            X1, PY(0.9));
    static const char *const colour[2] = { "#1f3c8c", "#e0901a" };
    static const char *const name[2] = { "left/right", "top/bottom" };
    for (int w = 0; w < 2; ++w) {
        fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\" points=\"", colour[w]);
        for (long c = 0; c < ncyc; ++c) fprintf(fp, "%.1f,%.1f ", PX((double)c), PY(lac[2 * c + w]));
        fprintf(fp, "\"/>\n");
        if (t->n > 0) {
            fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.2\" stroke-dasharray=\"6,4\" points=\"",
                    colour[w]);
            for (long c = 0; c < t->n && c < ncyc; ++c) fprintf(fp, "%.1f,%.1f ", PX((double)c), PY(t->l[2 * c + w]));
            fprintf(fp, "\"/>\n");
        }
        fprintf(fp, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-width=\"1.6\"/>"
                    "<text x=\"%g\" y=\"%g\">tracers, %s</text>\n", X0 + 10, Y0 + 16 + 16 * w, X0 + 34, Y0 + 16 + 16 * w,
                colour[w], X0 + 40, Y0 + 20 + 16 * w, name[w]);
        if (t->n > 0)
            fprintf(fp, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-dasharray=\"6,4\"/>"
                        "<text x=\"%g\" y=\"%g\">particles, %s</text>\n", X0 + 210, Y0 + 16 + 16 * w, X0 + 234,
                    Y0 + 16 + 16 * w, colour[w], X0 + 240, Y0 + 20 + 16 * w, name[w]);
    }
#undef PX
#undef PY
    fprintf(fp, "</svg>\n");
    return file_commit(fp, tmp, path, err, errlen);
}

/* Half the summed |tracer share - mass share| over the sample cells, the
 * mass at phase 0 (rho0: the tracers are counted at cycle ends): 0 when the
 * tracers are spread as the bed's mass is then, 1 when they sit where it has
 * none. */
static double density_deviation(const flow_data *fd, const float *x, const float *y, int n)
{
    const float s = fd->d.sample_cell;
    const long nc = gf_mix_sample_cells(fd->d.nx * fd->d.cx, fd->d.ny * fd->d.cy, s);
    const int scx = (int)ceil(fd->d.nx * (double)fd->d.cx / s - 1e-6);
    double *mass = calloc((size_t)nc, sizeof(double)), *cnt = calloc((size_t)nc, sizeof(double));
    if (!mass || !cnt) { free(mass); free(cnt); return NAN; }
    double mt = 0.0;
    const int scy = (int)(nc / scx);
    for (int iy = 0; iy < fd->d.ny; ++iy)
        for (int ix = 0; ix < fd->d.nx; ++ix) {
            const double ph = fd->rho0[(size_t)iy * fd->d.nx + ix];   /* the tracers are counted at phase 0 */
            if (!(ph > 0.0)) continue;
            /* the cell's mass shared by overlap area among the sample cells */
            const double x0 = ix * fd->d.cx, x1 = x0 + fd->d.cx, y0 = iy * fd->d.cy, y1 = y0 + fd->d.cy;
            for (int b = (int)(y0 / s); b <= (int)(y1 / s) && b < scy; ++b)
                for (int a = (int)(x0 / s); a <= (int)(x1 / s) && a < scx; ++a) {
                    const double ox = fmin(x1, (a + 1.0) * s) - fmax(x0, a * (double)s);
                    const double oy = fmin(y1, (b + 1.0) * s) - fmax(y0, b * (double)s);
                    if (ox <= 0.0 || oy <= 0.0) continue;
                    mass[(long)b * scx + a] += ph * ox * oy;
                    mt += ph * ox * oy;
                }
        }
    for (int i = 0; i < n; ++i) {
        int a = (int)(x[i] / s), b = (int)(y[i] / s);
        long c = (long)b * scx + (a < scx ? a : scx - 1);
        if (c >= nc) c = nc - 1;
        if (c < 0) c = 0;
        cnt[c] += 1.0;
    }
    double dev = 0.0;
    for (long c = 0; c < nc; ++c) dev += fabs(cnt[c] / n - (mt > 0.0 ? mass[c] / mt : 0.0));
    free(mass); free(cnt);
    return 0.5 * dev;
}

/* ---- the run ------------------------------------------------------------ */

static void json_cycles(FILE *fp, const char *key, int c)
{
    if (c < 0) fprintf(fp, "  \"%s\": null,\n", key);
    else fprintf(fp, "  \"%s\": %d,\n", key, c);
}

/* The lag of the grains' dispersion the mixer uses: the lag asked for, or
 * the longest shorter one with samples (a run of fewer cycles than the lag
 * has none at it); auto (o->dlag 0): the lag whose tracers follow the run's
 * own grains best over the run's cycles (both starts, rms; each lag's in
 * rms[l]), lag 4 when the run recorded no grains' indices. *dtot_out gets
 * the lag's sums (malloc'd, also on failure). 0, or -1 with err. */
static int choose_lag(const fields_file *ff, const mix_opts *o, dispersion *dsp, const truth *tr, double **dtot_out,
                      int *dlag_used, int *dlag_idx, int *lag_chosen, double r_lag_rms[][2], char *err, size_t errlen)
{
    double *dtot = *dtot_out = malloc(sizeof(double) * (size_t)dsp->nx * dsp->ny * GF_MIX_DISP_SUMS);
    if (!dtot) { snprintf(err, errlen, "out of memory"); return -1; }
    int l = 0;
    while (l + 1 < DISP_LAGS && dispersion_lags[l] < (o->dlag ? o->dlag : 4)) ++l;
    while (!lag_sums(dsp, l, dtot) && l > 0) --l;
    if (o->dlag == 0 && tr->n >= 5) {
        double best = INFINITY;
        int lbest = l;
        mix_opts oc = *o;
        oc.cycles = tr->n - 1;
        oc.pair_r2 = dsp->pair_r2;
        double *cv = malloc(sizeof(double) * 2 * (size_t)tr->n);
        for (int q = 0; cv && q < DISP_LAGS; ++q) {
            r_lag_rms[q][0] = r_lag_rms[q][1] = -1.0;
            if (!lag_sums(dsp, q, dtot)) continue;
            oc.dlag = dispersion_lags[q];
            if (curve_with(ff, &oc, dtot, cv, NULL, NULL, err, errlen)) { free(cv); cv = NULL; break; }
            double e[2] = { 0.0, 0.0 };
            for (long c = 0; c < tr->n; ++c)
                for (int w = 0; w < 2; ++w) e[w] += (cv[2 * c + w] - tr->l[2 * c + w]) * (cv[2 * c + w] - tr->l[2 * c + w]);
            r_lag_rms[q][0] = sqrt(e[0] / tr->n);
            r_lag_rms[q][1] = sqrt(e[1] / tr->n);
            if (r_lag_rms[q][0] + r_lag_rms[q][1] < best) { best = r_lag_rms[q][0] + r_lag_rms[q][1]; lbest = q; }
        }
        if (!cv) return -1;
        free(cv);
        l = lbest;
        *lag_chosen = (int)tr->n - 1;
        dispersion_get(dsp, l, -1, dtot);
    }
    *dlag_used = dispersion_lags[l];
    *dlag_idx = l;
    return 0;
}

/* The spread of the estimate from G curves of 2 (cycles + 1) values each
 * (cg: two halves in time of the run, or groups of an ensemble's
 * realizations), per start: the rms over the cycles of the standard error
 * of their mean (|A - B| / 2 for two, sd / sqrt G; G - 1 degrees of
 * freedom), their cycles to 0.9 and the standard error of those. Then the
 * verdict: noisy where the spread exceeds 0.05 in Lacey or 20 % of the
 * cycles to 0.9, or where a part reaches 0.9 and another (or the whole)
 * not, and the particle cycles that would bring it within (the spread falls
 * as one over their square root; at least twice these). */
static void curves_spread(mix_result *r, const double *cg, int G, long cycles)
{
    const size_t stride = 2 * (size_t)(cycles + 1);
    double need = 0.0;
    r->nparts = G;
    for (int w = 0; w < 2; ++w) {
        double e2 = 0.0;
        for (long c = 0; c <= cycles; ++c) {
            double m = 0.0, v = 0.0;
            for (int g = 0; g < G; ++g) m += cg[g * stride + 2 * c + w];
            m /= G;
            for (int g = 0; g < G; ++g) v += (cg[g * stride + 2 * c + w] - m) * (cg[g * stride + 2 * c + w] - m);
            e2 += v / (G - 1) / G;
        }
        r->sigma_rms[w] = sqrt(e2 / (double)(cycles + 1));
        const int cw = w ? r->cyc_tb : r->cyc_lr;
        int all = 1, part = 0;
        double m = 0.0, v = 0.0;
        for (int g = 0; g < G; ++g) {
            const int c = r->cyc_part[g][w] = first_09(cg + g * stride, cycles, w);
            all &= c >= 0;
            part |= c >= 0;
            m += c;
        }
        m /= G;
        for (int g = 0; g < G; ++g) v += (r->cyc_part[g][w] - m) * (r->cyc_part[g][w] - m);
        r->sigma_cyc[w] = all ? sqrt(v / (G - 1) / G) : -1.0;
        r->cyc_open[w] = cw >= 0 ? !all : part;   /* the whole gets there and a part not, or the other way */
        if (r->sigma_rms[w] > 0.05) need = fmax(need, r->field_cycles * pow(r->sigma_rms[w] / 0.05, 2.0));
        if (cw > 0 && r->sigma_cyc[w] > 0.2 * cw)
            need = fmax(need, r->field_cycles * pow(r->sigma_cyc[w] / (0.2 * cw), 2.0));
        if (r->cyc_open[w] && !all) r->noisy = 1;
    }
    if (need > 0.0) r->noisy = 1;
    r->need_cycles = r->noisy ? ceil(fmax(need, 2.0 * r->field_cycles)) : 0.0;
}

/* The FTLE over K periods of a seed at every bed cell's centre (phi_avg at
 * least rho_min; arrays of the grid's cells): the seeds' count, the
 * phi-weighted share below the threshold of regular orbits in *unmixed and
 * the weighted mean exponent in *lmean. */
static int ftle_of_bed(gf_mixer *m, const flow_data *fd, int K, int steps, float *sx, float *sy, float *lam,
                       int *seed_cell, double *unmixed, double *lmean)
{
    const size_t cells = (size_t)fd->d.nx * fd->d.ny;
    int ns = 0;
    for (size_t i = 0; i < cells; ++i)
        if (fd->phi_avg[i] >= fd->d.rho_min) {
            sx[ns] = (float)(((double)(i % fd->d.nx) + 0.5) * fd->d.cx);
            sy[ns] = (float)(((double)(i / fd->d.nx) + 0.5) * fd->d.cy);
            seed_cell[ns++] = (int)i;
        }
    gf_mix_ftle(m, sx, sy, ns, &(gf_mix_ftle_desc){ .t0 = 0.0, .periods = K, .steps = steps,
            .delta = 0.05f * fd->d.cx }, lam);
    const double thr = gf_mix_ftle_threshold(K);
    double wreg = 0.0, wall = 0.0, lm = 0.0;
    for (int s = 0; s < ns; ++s) {
        const double w = fd->phi_avg[seed_cell[s]];
        wall += w;
        lm += w * lam[s];
        if (lam[s] < thr) wreg += w;
    }
    *unmixed = wall > 0.0 ? wreg / wall : 0.0;
    *lmean = wall > 0.0 ? lm / wall : 0.0;
    return ns;
}

/* The estimate's curve (2 (cycles + 1) values) against the particles' own
 * indices over the cycles both have: their rms per start into r, whether
 * the model departs from its own grains, the grains' cycles to 0.9 in pc
 * (-1: not reached). Returns the cycles compared plus one (0: none). */
static long against_truth(mix_result *r, const double *curve, long cycles, const truth *tr, int pc[2])
{
    double rms[2] = { 0.0, 0.0 };
    const long common = tr->n < cycles + 1 ? tr->n : cycles + 1;
    pc[0] = pc[1] = -1;
    for (long c = 0; c < common; ++c)
        for (int w = 0; w < 2; ++w) {
            double e = curve[2 * c + w] - tr->l[2 * c + w];
            rms[w] += e * e;
            if (pc[w] < 0 && tr->l[2 * c + w] >= 0.9) pc[w] = (int)c;
        }
    if (common > 0) { rms[0] = sqrt(rms[0] / common); rms[1] = sqrt(rms[1] / common); }
    r->truth_cycles = common > 0 ? common - 1 : 0;
    r->truth_rms[0] = rms[0];
    r->truth_rms[1] = rms[1];
    /* the model's own error where it can be seen: against the run's grains
     * over the run's cycles (beyond them it is larger, not smaller) */
    r->departs = r->truth_cycles >= 4 && fmax(rms[0], rms[1]) > 0.05;
    return common;
}

/* summary.json: the measured dispersion, each lag's pooled figures and the
 * automatic lag's choice. */
static void json_dispersion(FILE *js, const dispersion *dsp, const mix_opts *o, const flow_data *fd,
                            int dlag_used, int lag_chosen, double r_lag_rms[DISP_LAGS][2])
{
    fprintf(js, "  \"dispersion_cycles\": %ld,\n  \"dispersion_pool\": %ld,\n  \"dispersion_lag\": %ld,\n"
            "  \"dispersion_flow_pairs\": %ld,\n  \"dispersion_pair_r2\": %.5g,\n"
            "  \"dispersion_by_lag\": [", dsp->cycles, o->dpool, (long)dlag_used, o->flow_pairs, dsp->pair_r2);
    double *tmp_s = malloc(sizeof(double) * (size_t)dsp->nx * dsp->ny * GF_MIX_DISP_SUMS);
    float *tmp_d = malloc(sizeof(float) * (size_t)dsp->nx * dsp->ny);
    for (int l = 0; tmp_s && tmp_d && l < DISP_LAGS; ++l) {
        gf_mix_dispersion_stats st;
        dispersion_get(dsp, l, -1, tmp_s);
        if (gf_mix_dispersion_field(&(gf_mix_dispersion_desc){ .nx = dsp->nx, .ny = dsp->ny, .cx = (float)dsp->cx,
                .cy = (float)dsp->cy, .period = (float)(dispersion_lags[l] * dsp->period), .sums = tmp_s,
                .flow_sums = fd->fsums[l], .pool = 0, .min_dof = 30.0 }, tmp_d, NULL, NULL, &st) != GF_OK)
            continue;
        fprintf(js, "%s\n    { \"lag\": %d, \"samples\": %.0f, \"dx\": %.5g, \"dy\": %.5g, \"flow_dx\": %.5g, "
                "\"flow_dy\": %.5g, \"bias_share\": %.3f }", l ? "," : "", dispersion_lags[l], st.samples, st.dx,
                st.dy, st.flow_dx, st.flow_dy, st.bias_share);
    }
    fprintf(js, " ],\n");
    free(tmp_s); free(tmp_d);
    if (lag_chosen) {
        fprintf(js, "  \"dispersion_lag_choice\": { \"method\": \"auto: the lag whose tracers follow the run's own "
                "grains best over its %d cycles (sum of both starts' rms; the own-grains figures below are then "
                "fitted ones, held-out checks are other seeds and longer horizons)\", \"rms\": [", lag_chosen);
        int first = 1;
        for (int q = 0; q < DISP_LAGS; ++q) {
            if (r_lag_rms[q][0] < 0.0) continue;
            fprintf(js, "%s{ \"lag\": %d, \"left_right\": %.4f, \"top_bottom\": %.4f }", first ? "" : ", ",
                    dispersion_lags[q], r_lag_rms[q][0], r_lag_rms[q][1]);
            first = 0;
        }
        fprintf(js, "] },\n");
    }
}

/* summary.json: the estimate's uncertainty (halves or groups of realizations). */
static void json_uncertainty(FILE *js, const mix_result *r)
{
    if (r->halves) {
        if (r->ngroups)
            fprintf(js, "  \"uncertainty\": { \"method\": \"%d groups of the ensemble's %d realizations, each mixed "
                    "alone; sigma = sd / sqrt %d (%d degrees of freedom)\",\n", r->ngroups, r->nreal, r->ngroups,
                    r->ngroups - 1);
        else
            fprintf(js, "  \"uncertainty\": { \"method\": \"%s, each mixed alone; sigma = |A - B| / 2 (1 degree of "
                    "freedom)\",\n", r->halves_real ? "two halves of the ensemble's realizations"
                                                     : "the two halves in time of the particle run");
        fprintf(js, "    \"degrees_of_freedom\": %d, \"sigma_lacey_rms_left_right\": %.4f, "
                "\"sigma_lacey_rms_top_bottom\": %.4f,\n", r->ngroups ? r->ngroups - 1 : 1, r->sigma_rms[0],
                r->sigma_rms[1]);
        for (int w = 0; w < 2; ++w) {
            fprintf(js, "    \"cycles_to_lacey_0.9_%s_%s\": [", r->ngroups ? "groups" : "halves",
                    w ? "top_bottom" : "left_right");
            for (int h = 0; h < r->nparts; ++h)
                if (r->cyc_part[h][w] < 0) fprintf(js, "%snull", h ? ", " : "");
                else fprintf(js, "%s%d", h ? ", " : "", r->cyc_part[h][w]);
            fprintf(js, "], \"sigma_cycles_%s\": ", w ? "top_bottom" : "left_right");
            if (r->sigma_cyc[w] < 0.0) fprintf(js, "null,\n"); else fprintf(js, "%.1f,\n", r->sigma_cyc[w]);
        }
        /* the error stated: the halves' spread and the model's departure
         * from the run's own grains, in quadrature */
        if (r->truth_cycles > 0)
            fprintf(js, "    \"model_rms_own_grains_left_right\": %.4f, \"model_rms_own_grains_top_bottom\": %.4f, "
                    "\"own_grains_cycles\": %ld,\n    \"sigma_lacey_total_left_right\": %.4f, "
                    "\"sigma_lacey_total_top_bottom\": %.4f,\n", r->truth_rms[0], r->truth_rms[1], r->truth_cycles,
                    hypot(r->sigma_rms[0], r->truth_rms[0]), hypot(r->sigma_rms[1], r->truth_rms[1]));
        fprintf(js, "    \"verdict\": \"%s\", \"particle_cycles_needed\": %.0f },\n",
                r->departs ? "departs from its own grains" : r->noisy ? "too noisy"
                           : "within 0.05 in Lacey and 20 % in cycles", r->need_cycles);
    } else
        fprintf(js, "  \"uncertainty\": null,\n");
}

/* summary.json: the particles' own indices against the estimate. */
static void json_particles(FILE *js, const mix_result *r, long common, const truth *tr, const int pc[2])
{
    fprintf(js, "  \"particles\": { \"cycles_compared\": %ld, \"rms_lacey_left_right\": %.4f, "
            "\"rms_lacey_top_bottom\": %.4f, \"lacey_end_left_right\": %.4f, \"lacey_end_top_bottom\": %.4f,\n",
            common - 1, r->truth_rms[0], r->truth_rms[1], tr->l[2 * (common - 1)], tr->l[2 * (common - 1) + 1]);
    fprintf(js, "    \"cycles_to_lacey_0.9_left_right\": ");
    if (pc[0] < 0) fprintf(js, "null"); else fprintf(js, "%d", pc[0]);
    fprintf(js, ", \"cycles_to_lacey_0.9_top_bottom\": ");
    if (pc[1] < 0) fprintf(js, "null"); else fprintf(js, "%d", pc[1]);
    fprintf(js, " },\n");
}

int mix_fields(const char *src, const mix_opts *o, const char *out, mix_result *r, char *err, size_t errlen)
{
    char path[1100];
    fields_gff_path(src, path, sizeof path);
    fields_file ff;
    memset(&ff, 0, sizeof ff);
    if (fields_file_read(path, &ff, err, errlen)) return -1;
    /* the particles' own indices, when the run recorded them: the lag's
     * choice (auto) and the estimate's check against them */
    truth tr;
    truth_read(src, &tr);
    dispersion dsp;
    collective_src csrc;
    if (dispersion_for(src, o, &ff, &dsp, &csrc, err, errlen)) { free(tr.l); fields_file_free(&ff); return -1; }
    double *dtot = NULL;
    int dlag_used = 0, dlag_idx = 0, lag_chosen = 0;   /* lag_chosen: the cycles auto chose the lag over */
    double r_lag_rms[DISP_LAGS][2];
    if (dsp.sums[0][0] && choose_lag(&ff, o, &dsp, &tr, &dtot, &dlag_used, &dlag_idx, &lag_chosen, r_lag_rms, err, errlen)) {
        free(tr.l); free(dtot); dispersion_free(&dsp); fields_file_free(&ff);
        return -1;
    }
    flow_data fd;
    mix_opts ou = *o;
    if (dlag_used) ou.dlag = dlag_used;
    ou.pair_r2 = dsp.sums[0][0] ? dsp.pair_r2 : 0.0;
    if (flow_from_fields(&ff, path, &ou, dtot, 1, &fd, err, errlen)) {
        free(tr.l); free(dtot); dispersion_free(&dsp); fields_file_free(&ff);
        return -1;
    }
    memset(r, 0, sizeof *r);
    snprintf(r->dsource, sizeof r->dsource, "%s", dtot ? "measured" : o->enskog ? "enskog"
                                                   : o->diffusivity == 0.0 ? "none" : "uniform");
    const double dfactor = dtot && o->measured < 0 ? 1.0 : o->diffusivity;
    snprintf(r->name, sizeof r->name, "%s", ff.sf.s.name);
    r->cycles = (int)o->cycles;
    r->diffusivity = fd.d.diffusivity;
    r->period = fd.d.period;
    const double t_start = now_seconds();

    int rc = -1;
    void *buf = NULL;
    float *x = NULL, *y = NULL, *snap = NULL, *sx = NULL, *sy = NULL, *lam = NULL;
    uint8_t *clr = NULL, *ctb = NULL, *cbv = NULL, *cbh = NULL;
    int *seed_cell = NULL;
    double *curve = NULL, *ca = NULL, *cb = NULL, *cg = NULL;
    FILE *csv = NULL, *js = NULL;
    char tmp[1200];
    gf_mixer *m = mixer_new(&fd, path, &buf, &r->restore, err, errlen);
    if (!m) goto done;
    const int n = (int)o->tracers;
    const int steps = o->steps ? (int)o->steps : gf_mix_steps_per_period(m);
    const int noise = fd.d.diffusivity > 0.0f;
    x = malloc(sizeof(float) * n); y = malloc(sizeof(float) * n);
    snap = malloc(sizeof(float) * 4 * (size_t)n);
    clr = malloc(n); ctb = malloc(n); cbv = malloc(n); cbh = malloc(n);
    if (!x || !y || !snap || !clr || !ctb || !cbv || !cbh) { snprintf(err, errlen, "out of memory"); goto done; }
    seed_start(m, &fd, x, y, n);
    gf_mix_colour_halves(m, x, y, n, 0, clr);
    gf_mix_colour_halves(m, x, y, n, 1, ctb);
    gf_mix_colour_bands(m, x, y, n, 0, (int)o->bands, cbv);
    gf_mix_colour_bands(m, x, y, n, 1, (int)o->bands, cbh);
    memcpy(snap, x, sizeof(float) * n);
    memcpy(snap + n, y, sizeof(float) * n);
    r->density_dev[0] = density_deviation(&fd, x, y, n);
    /* the bed's collective motion: F times the grains' spread growth beyond
     * the tracers' own (measured first, the same way), as eddies each period.
     * The default F: 0.25, fitted at vshake Gamma 2 and 2.5, for every drive:
     * with the measured shape (below) it holds under horizontal shaking too,
     * where the isotropic term had made bottom/top worse */
    for (int h = 0; h < 2; ++h) r->coll_half_grains[h] = r->coll_half_tracers[h] = -1.0;
    r->coll_factor = o->collective >= 0.0 ? o->collective
                   : csrc.have ? 0.25 : 0.0;
    if (r->coll_factor > 0.0 && !csrc.have) {
        snprintf(err, errlen, "%s: --collective needs the single grains' sums of dispersion.csv (granflow run of "
                 "this version writes them: a first line '# granflow dispersion 4' or later); accepted: --collective 0, or "
                 "--dispersion RUN of such a run", path);
        goto done;
    }
    if (r->coll_factor > 0.0) {
        double txy[2];
        const double tg = collective_tracers(m, &fd, &csrc, steps, noise, txy);
        if (tg < -0.5) { snprintf(err, errlen, "out of memory"); goto done; }
        r->coll_grains = csrc.growth;
        r->coll_cycles = dsp.cycles;
        r->coll_tracers = tg;
        const double ex = csrc.growth - tg;
        float top = 0.0f;
        for (int i = 0; i < fd.d.nx * fd.d.ny; ++i)
            if (fd.phi_avg[i] >= 0.3 && (float)((i / fd.d.nx) + 1) * fd.d.cy > top) top = (float)((i / fd.d.nx) + 1) * fd.d.cy;
        /* its shape: the y part's excess over the x part's (under horizontal shaking far from 1),
         * unless --collective-isotropic */
        const double ex_x = csrc.growth_xy[0] - txy[0], ex_y = csrc.growth_xy[1] - txy[1];
        double ratio = 0.0;
        if (!o->collective_iso)
            ratio = ex_x > 0.0 && ex_y > 0.0 ? fmin(100.0, fmax(0.01, ex_y / ex_x)) : ex_y > 0.0 ? 100.0
                  : ex_x > 0.0 ? 0.01 : 0.0;
        for (int q = 0; q < 2; ++q) { r->coll_grains_xy[q] = csrc.growth_xy[q]; r->coll_tracers_xy[q] = txy[q]; }
        ou.eddy = (gf_mix_eddy_desc){ .msd = (float)(r->coll_factor * (ex > 0.0 ? ex : 0.0)),
                                      .length = (float)(o->collective_len * fd.dmean), .height = top > 0.0f ? top : 1.0f,
                                      .seed = (uint64_t)o->seed ^ 0x5851F42D4C957F2Dull, .ratio = (float)ratio };
        r->coll = ou.eddy;
        if (ou.eddy.msd > 0.0f && gf_mix_eddies(m, x, y, 0, &ou.eddy, 0) != GF_OK) {
            snprintf(err, errlen, "%s: --collective %g: this build's mixer has no noise (-Dnoise=false), and the "
                     "collective motion is noise; accepted: --collective 0", path, r->coll_factor);
            goto done;
        }
    }

    if (file_mkdirs(out, err, errlen)) goto done;
    snprintf(path, sizeof path, "%s/mixing.csv", out);
    if (!(csv = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    fprintf(csv, "cycle,lacey,segregation,lacey_lr,segregation_lr,lacey_tb,segregation_tb\n");
    if (!(curve = malloc(sizeof(double) * 2 * (size_t)(o->cycles + 1)))) { snprintf(err, errlen, "out of memory"); goto done; }
    r->cyc_lr = r->cyc_tb = -1;
    double shown = 0.0;
    long confined = 0;
    for (long c = 0; c <= o->cycles; ++c) {
        double l1, s1, l2, s2;
        if (c < o->cycles) mix_progress(o, ff.sf.s.name, "tracers, cycle", c, o->cycles, t_start, &shown);
        tracer_cycle(m, &fd, &ou, x, y, n, c, steps, noise, clr, ctb, &l1, &s1, &l2, &s2, &confined);
        if (c == 1) { memcpy(snap + 2 * (size_t)n, x, sizeof(float) * n); memcpy(snap + 3 * (size_t)n, y, sizeof(float) * n); }
        if (r->cyc_lr < 0 && l1 >= 0.9) r->cyc_lr = (int)c;
        if (r->cyc_tb < 0 && l2 >= 0.9) r->cyc_tb = (int)c;
        const int worse = l1 < l2;
        fprintf(csv, "%ld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", c, worse ? l1 : l2, worse ? s1 : s2, l1, s1, l2, s2);
        r->lacey_lr = l1;
        r->lacey_tb = l2;
        curve[2 * c] = l1;
        curve[2 * c + 1] = l2;
    }
    mix_progress(o, ff.sf.s.name, "tracers, cycle", o->cycles, o->cycles, t_start, &shown);
    if (file_commit(csv, tmp, path, err, errlen)) { csv = NULL; goto done; }
    csv = NULL;
    r->density_dev[1] = density_deviation(&fd, x, y, n);
    r->confined = o->cycles > 0 && n > 0 ? (double)confined / ((double)o->cycles * n) : 0.0;
    if (!o->quiet && now_seconds() - t_start > 2.0)
        fprintf(stderr, "granflow mix %s: the estimate again on each half of the run's cycles (its spread), then "
                "the FTLE over %ld periods\n", ff.sf.s.name, o->ftle_periods ? o->ftle_periods : o->cycles);
    /* the estimate's own spread: the two halves in time of the particle run */
    for (int q = 0; q < ff.nreal; ++q) r->field_cycles += ff.real[q].cycles;
    r->nreal = ff.nreal;
    if (!(ca = malloc(sizeof(double) * 4 * (size_t)(o->cycles + 1)))) { snprintf(err, errlen, "out of memory"); goto done; }
    cb = ca + 2 * (o->cycles + 1);
    {
        char gff[1100];
        fields_gff_path(src, gff, sizeof gff);
        /* an ensemble of three or more: groups of its realizations */
        const size_t gsize = sizeof(double) * 2 * GF_MIX_GROUPS * (size_t)(o->cycles + 1);
        if (ff.nreal >= 3 && !o->no_groups && !(cg = malloc(gsize))) {
            snprintf(err, errlen, "out of memory");
            goto done;
        }
        const int gr = cg ? group_curves(gff, &ff, dtot ? &dsp : NULL, o->dispersion != NULL, dlag_idx, &ou, &csrc, cg,
                                         r, err, errlen) : 1;
        if (gr < 0) goto done;
        const int hr = gr == 0 ? 1 : half_curves(gff, dtot ? &dsp : NULL, dlag_idx, &ou, &csrc, ca, cb, r, err, errlen);
        if (hr < 0) goto done;
        r->halves = hr == 0 || gr == 0;
    }
    if (r->ngroups) {
        snprintf(path, sizeof path, "%s/mixing_groups.csv", out);
        if (!(csv = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
        fprintf(csv, "cycle");
        for (int g = 0; g < r->ngroups; ++g) fprintf(csv, ",lacey_lr_%d,lacey_tb_%d", g, g);
        fprintf(csv, "\n");
        const size_t stride = 2 * (size_t)(o->cycles + 1);
        for (long c = 0; c <= o->cycles; ++c) {
            fprintf(csv, "%ld", c);
            for (int g = 0; g < r->ngroups; ++g)
                fprintf(csv, ",%.6f,%.6f", cg[g * stride + 2 * c], cg[g * stride + 2 * c + 1]);
            fprintf(csv, "\n");
        }
        if (file_commit(csv, tmp, path, err, errlen)) { csv = NULL; goto done; }
        csv = NULL;
        curves_spread(r, cg, r->ngroups, o->cycles);
    } else if (r->halves) {
        snprintf(path, sizeof path, "%s/mixing_halves.csv", out);
        if (!(csv = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
        fprintf(csv, "cycle,lacey_lr_first,lacey_tb_first,lacey_lr_second,lacey_tb_second\n");
        for (long c = 0; c <= o->cycles; ++c)
            fprintf(csv, "%ld,%.6f,%.6f,%.6f,%.6f\n", c, ca[2 * c], ca[2 * c + 1], cb[2 * c], cb[2 * c + 1]);
        if (file_commit(csv, tmp, path, err, errlen)) { csv = NULL; goto done; }
        csv = NULL;
    }
    if (r->halves && !r->ngroups) curves_spread(r, ca, 2, o->cycles);
    const double t_tracers = now_seconds() - t_start;

    /* FTLE: a seed at every cell centre of the bed, weighted by its phi */
    const int K = (int)(o->ftle_periods ? o->ftle_periods : (o->cycles > 1 ? o->cycles : 2));
    const size_t cells = (size_t)fd.d.nx * fd.d.ny;
    sx = malloc(sizeof(float) * cells); sy = malloc(sizeof(float) * cells);
    lam = malloc(sizeof(float) * cells); seed_cell = malloc(sizeof(int) * cells);
    if (!sx || !sy || !lam || !seed_cell) { snprintf(err, errlen, "out of memory"); goto done; }
    double lmean = 0.0;
    const int ns = ftle_of_bed(m, &fd, K, steps, sx, sy, lam, seed_cell, &r->unmixed, &lmean);
    const double thr = gf_mix_ftle_threshold(K);
    const double t_ftle = now_seconds() - t_start - t_tracers;

    /* pictures */
    const float *pos[3][2] = { { snap, snap + n }, { snap + 2 * (size_t)n, snap + 3 * (size_t)n }, { x, y } };
    if (o->cycles < 1) { pos[1][0] = x; pos[1][1] = y; }
    if (write_bands(out, &fd, r->name, pos, n, cbv, cbh, o->bands, o->cycles, err, errlen)) goto done;
    if (write_ftle(out, &fd, r->name, lam, seed_cell, ns, thr, K, r->unmixed, err, errlen)) goto done;
    if (write_poincare(out, &fd, r->name, m, o->poincare_periods, steps, err, errlen)) goto done;
    r->seconds = now_seconds() - t_start;

    /* against the particles' own indices, when the run recorded them */
    int pc[2];
    const long common = against_truth(r, curve, o->cycles, &tr, pc);
    {
        char title[200];
        if (dtot)
            snprintf(title, sizeof title, "%s: %s flow, D %.3g x the grains' dispersion (mean %.3g), %d tracers",
                     r->name, o->average ? "cycle-averaged" : "phase-resolved", dfactor, fd.d.diffusivity, n);
        else
            snprintf(title, sizeof title, "%s: %s flow, D %s %.3g, %d tracers", r->name,
                     o->average ? "cycle-averaged" : "phase-resolved", o->enskog ? "Enskog x" : "=",
                     o->diffusivity, n);
        if (write_curves(out, curve, o->cycles + 1, &tr, title, err, errlen)) goto done;
    }

    snprintf(path, sizeof path, "%s/summary.json", out);
    if (!(js = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    fprintf(js, "{\n  \"source\": \"%s\",\n  \"scene\": \"%s\",\n", src, r->name);
    fprintf(js, "  \"flow\": \"%s\",\n  \"frames\": %d,\n  \"period\": %.6g,\n", o->average ? "average" : "frames",
            fd.d.frames, fd.d.period);
    fprintf(js, "  \"cycles\": %ld,\n  \"tracers\": %d,\n  \"steps_per_period\": %d,\n  \"max_speed\": %.6g,\n",
            o->cycles, n, steps, gf_mix_max_speed(m));
    fprintf(js, "  \"diffusivity\": \"%s\",\n  \"diffusivity_factor\": %.6g,\n  \"diffusivity_mean\": %.6g,\n",
            r->dsource, dfactor, fd.d.diffusivity);
    if (dtot) json_dispersion(js, &dsp, o, &fd, dlag_used, lag_chosen, r_lag_rms);
    {
        int pit;
        float d0, d1;
        gf_mix_projection(m, &pit, &d0, &d1);
        fprintf(js, "  \"interp\": \"%s\",\n", o->bilinear ? "bilinear" : "conservative");
        fprintf(js, "  \"projection\": { \"on\": %s, \"iterations\": %d, \"mean_flux_divergence_before\": %.4g, "
                "\"after\": %.4g },\n", fd.d.project ? "true" : "false", pit, d0, d1);
        fprintf(js, "  \"tracer_density_deviation\": { \"start\": %.4f, \"end\": %.4f },\n", r->density_dev[0],
                r->density_dev[1]);
    }
    fprintf(js, "  \"sample_cell\": %.6g,\n  \"rho_min\": %.6g,\n  \"seed\": %ld,\n", fd.d.sample_cell, fd.d.rho_min,
            o->seed);
    json_cycles(js, "cycles_to_lacey_0.9_left_right", r->cyc_lr);
    json_cycles(js, "cycles_to_lacey_0.9_top_bottom", r->cyc_tb);
    json_cycles(js, "cycles_to_lacey_0.9", r->cyc_lr < 0 || r->cyc_tb < 0 ? -1
                                           : (r->cyc_lr > r->cyc_tb ? r->cyc_lr : r->cyc_tb));
    fprintf(js, "  \"lacey_end_left_right\": %.6f,\n  \"lacey_end_top_bottom\": %.6f,\n", r->lacey_lr, r->lacey_tb);
    fprintf(js, "  \"field_cycles\": %ld,\n", r->field_cycles);
    json_uncertainty(js, r);
    fprintf(js, "  \"collective\": { \"factor\": %.4g, \"grains_growth\": %.5g, \"tracers_growth\": %.5g, "
            "\"msd\": %.5g, \"length\": %.4g, \"height\": %.4g, \"particle_cycles\": %ld, \"settled\": %s, "
            "\"grains_growth_xy\": [%.5g, %.5g], \"tracers_growth_xy\": [%.5g, %.5g], \"ratio\": %.5g",
            r->coll_factor, r->coll_grains, r->coll_tracers, r->coll.msd, r->coll.length, r->coll.height,
            r->coll_cycles, r->coll_cycles >= GF_COLL_SETTLED ? "true" : "false", r->coll_grains_xy[0],
            r->coll_grains_xy[1], r->coll_tracers_xy[0], r->coll_tracers_xy[1], r->coll.ratio);
    /* each half's own, which the estimate's halves were given (null: the run's dispersion has no halves,
     * and they were given the whole run's msd) */
    if (r->halves && r->coll_factor > 0.0) {
        const char *nm[3] = { "grains_growth_halves", "tracers_growth_halves", "msd_halves" };
        const double *v[3] = { r->coll_half_grains, r->coll_half_tracers, r->coll_half_msd };
        for (int q = 0; q < 3; ++q) {
            fprintf(js, ", \"%s\": [", nm[q]);
            for (int h = 0; h < 2; ++h)
                if (q < 2 && r->coll_half_grains[h] < 0.0) fprintf(js, "%snull", h ? ", " : "");
                else fprintf(js, "%s%.5g", h ? ", " : "", v[q][h]);
            fprintf(js, "]");
        }
    }
    fprintf(js, " },\n");
    fprintf(js, "  \"confine\": { \"against\": \"%s\", \"fraction_a_period\": %.6g },\n",
            o->confine == 2 ? "bed" : o->confine == 1 ? "phase0" : "none", r->confined);
    fprintf(js, "  \"restore_density\": { \"rounds_asked\": %ld, \"rounds\": %d, \"gain_before\": %.5g, "
            "\"gain_after\": %.5g, \"iterations\": %d },\n", o->restore, r->restore.rounds,
            (double)r->restore.gain_before, (double)r->restore.gain_after, r->restore.iterations);
    fprintf(js, "  \"unmixed_fraction\": %.6f,\n  \"unmixed_method\": \"mass fraction of bed cells whose FTLE over "
            "ftle_periods is below 2 ln(K) / K per period\",\n", r->unmixed);
    fprintf(js, "  \"ftle_periods\": %d,\n  \"ftle_threshold\": %.6g,\n  \"ftle_mean\": %.6g,\n  \"ftle_seeds\": %d,\n",
            K, thr, lmean, ns);
    if (common > 0) json_particles(js, r, common, &tr, pc);
    fprintf(js, "  \"seconds_tracers\": %.3f,\n  \"seconds_ftle\": %.3f,\n  \"seconds\": %.3f\n}\n", t_tracers, t_ftle,
            r->seconds);
    if (file_commit(js, tmp, path, err, errlen)) { js = NULL; goto done; }
    js = NULL;
    rc = 0;
done:
    if (csv) { fclose(csv); remove(tmp); }
    if (js) { fclose(js); remove(tmp); }
    free(buf); free(x); free(y); free(snap); free(sx); free(sy); free(lam); free(seed_cell);
    free(clr); free(ctb); free(cbv); free(cbh); free(curve); free(ca); free(cg); free(tr.l);
    flow_free(&fd);
    free(dtot);
    dispersion_free(&dsp);
    fields_file_free(&ff);
    return rc;
}
