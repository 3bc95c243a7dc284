/* granflow run: the particle solver from a scene file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <time.h>
#include "args.h"
#include "commands.h"
#include "fields_out.h"
#include "fileutil.h"
#include <inttypes.h>
#include "fields_diag.h"
#include "fields_io.h"
#include "particles_io.h"
#include "scene_io.h"
#include "solver_run.h"
#include "checkpoint_io.h"
#include "particle_out.h"
#include "dispersion_io.h"
#include "particle_mix.h"


typedef struct run_args {
    const char *scene, *dump, *out, *checkpoint, *resume;
    char *sets[64];
    int nsets, quiet, threads, samples_per_frame, formats;
    long checkpoint_every, stop_after;
    particle_out_opts po;
} run_args;

enum { R_SET = 1, R_DUMP, R_OUT, R_QUIET, R_THREADS, R_SPF, R_CK_EVERY, R_CK, R_RESUME, R_STOP, R_PARTICLE_OUT };

static const gf_opt RUN_OPTS[] = {
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = R_SET,
      .help = "sets a key of the scene file for this run (up to 64, one --set each)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. run.cycles=4" },
    { .name = "--dump", .type = GF_STR, .metavar = "FILE", .key = R_DUMP, .writes = GF_WRITES_FILE,
      .help = "writes the particles at the end (CSV x,y,vx,vy,w,d, which placement = file reads)",
      .def = "none", .accepted = "a file path" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = R_OUT, .writes = GF_WRITES_DIR,
      .help = "phase-resolved fields into DIR: fields.gff, PNG pictures, summary.json (and taps.csv, "
              "particle_mixing.csv, dispersion.csv; tables and VTK with --csv, --vtk)", .def = "none (no fields)",
      .accepted = "a directory (made when missing)" },
    { .name = "--threads", .type = GF_INT, .metavar = "N", .key = R_THREADS, .lo = 1, .hi = 64,
      .help = "worker threads of the particle solver (the bits do not depend on it)", .def = "1" },
    { .name = "--samples-per-frame", .type = GF_INT, .metavar = "N", .key = R_SPF, .lo = 1, .hi = 1000,
      .help = "field samples taken in each phase frame of a cycle", .def = "5" },
    { .name = "--checkpoint-every", .type = GF_INT, .metavar = "N", .key = R_CK_EVERY, .lo = 1, .hi = 1e9,
      .help = "a checkpoint every N driven cycles (needs --out DIR or --checkpoint FILE)", .def = "none" },
    { .name = "--checkpoint", .type = GF_STR, .metavar = "FILE", .key = R_CK, .writes = GF_WRITES_FILE,
      .help = "where the checkpoints go (with --checkpoint-every)", .def = "DIR/checkpoint.gfc of --out",
      .accepted = "a file path" },
    { .name = "--resume", .type = GF_STR, .metavar = "FILE", .key = R_RESUME,
      .help = "goes on from a checkpoint of the same scene and options, to the same bits", .def = "none",
      .accepted = "a checkpoint written by granflow run --checkpoint-every" },
    { .name = "--stop-after", .type = GF_INT, .metavar = "N", .key = R_STOP, .lo = 1, .hi = 1e9,
      .help = "stops after driven cycle N, at a checkpoint (with --checkpoint-every)", .def = "run.cycles" },
    { .name = "--quiet", .type = GF_FLAG, .key = R_QUIET, .help = "no progress on stderr" },
    { .name = NULL }
};

/* the options of particle_out.c (particle_out_arg checks and takes them) */
static const gf_opt PARTICLE_OUT_OPTS[] = {
    { .name = "--trajectory", .type = GF_STR, .metavar = "FILE", .key = R_PARTICLE_OUT, .writes = GF_WRITES_FILE,
      .help = "particle frames (with --every): extended XYZ for OVITO, a VTK series for ParaView", .def = "none",
      .accepted = "a name ending in .xyz, .extxyz, .vtk or .vtp" },
    { .name = "--every", .type = GF_INT, .metavar = "N", .key = R_PARTICLE_OUT, .lo = 1, .hi = 1e9,
      .help = "a trajectory frame at every step count that is a multiple of N" },
    { .name = "--from", .type = GF_NUM, .metavar = "T", .key = R_PARTICLE_OUT, .lo = 0, .hi = 1e12,
      .help = "the trajectory's first time (step x dt, settling included)", .def = "0" },
    { .name = "--to", .type = GF_NUM, .metavar = "T", .key = R_PARTICLE_OUT, .lo = 0, .hi = 1e12,
      .help = "the trajectory's last time", .def = "the end of the run" },
    { .name = "--max-trajectory-mb", .type = GF_NUM, .metavar = "M", .key = R_PARTICLE_OUT, .lo = 1e-3, .hi = 1e7,
      .help = "refuses a trajectory larger than M megabytes", .def = "1024" },
    { .name = "--snapshot-png", .type = GF_STR, .metavar = "DIR", .key = R_PARTICLE_OUT, .writes = GF_WRITES_DIR,
      .help = "PNG pictures of the disks at phases of driven cycles", .def = "none",
      .accepted = "a directory (made when missing)" },
    { .name = "--snapshot-phases", .type = GF_STR, .metavar = "P,P,...", .key = R_PARTICLE_OUT,
      .help = "the phases of the drive cycle pictured", .def = "0,0.25,0.5,0.75",
      .accepted = "up to 64 comma-separated phases in [0, 1]" },
    { .name = "--snapshot-cycles", .type = GF_STR, .metavar = "A[-B]|all", .key = R_PARTICLE_OUT,
      .help = "the driven cycles pictured (1-based)", .def = "the last",
      .accepted = "a driven cycle N, a range A-B with 1 <= A <= B, or all" },
    { .name = "--snapshot-colour", .type = GF_STR, .metavar = "speed|tag", .key = R_PARTICLE_OUT,
      .alias = "--snapshot-color", .help = "the disks' colours", .def = "speed",
      .accepted = "speed (relative to the disks' mean velocity) or tag (left and right halves when driving starts)" },
    { .name = "--snapshot-width", .type = GF_INT, .metavar = "PX", .key = R_PARTICLE_OUT, .lo = 64, .hi = 8000,
      .help = "the pictures' width in pixels", .def = "800" },
    { .name = NULL }
};

static const gf_opt *const RUN_TABLES[] = { RUN_OPTS, FIELD_FORMAT_OPTS, PARTICLE_OUT_OPTS, NULL };

static const gf_cmd RUN_CMD = {
    .prog = "granflow", .name = "run", .synopsis = "SCENE.ini [options]", .tables = RUN_TABLES,
    .about = "the particle run of a scene: settling, then run.cycles driven periods; one JSON line on stdout\n"
             "with --out DIR the phase-resolved fields; checkpoints to stop and resume; particle trajectories\n"
             "and snapshots",
};

static int run_arg(void *ctx, const gf_arg *g)
{
    run_args *a = ctx;
    switch (g->key) {
    case 0:
        return gf_arg_one(g, &a->scene, "scene", "one SCENE.ini");
    case R_SET:
        return gf_arg_push(g, a->sets, &a->nsets, 64);
    case R_DUMP: a->dump = g->val; return 0;
    case R_OUT: a->out = g->val; return 0;
    case R_QUIET: a->quiet = 1; return 0;
    case FIELDS_OPT_CSV: a->formats |= FIELDS_CSV; return 0;
    case FIELDS_OPT_VTK: a->formats |= FIELDS_VTK; return 0;
    case R_THREADS: a->threads = (int)g->l; return 0;
    case R_SPF: a->samples_per_frame = (int)g->l; return 0;
    case R_CK_EVERY: a->checkpoint_every = g->l; return 0;
    case R_STOP: a->stop_after = g->l; return 0;
    case R_CK: a->checkpoint = g->val; return 0;
    case R_RESUME: a->resume = g->val; return 0;
    case R_PARTICLE_OUT: {
        char *av[2] = { (char *)g->opt->name, (char *)g->val };
        int i = 0;
        return particle_out_arg(&a->po, 2, av, &i) == 1 ? 0 : -1;
    }
    }
    return -1;
}

/* 0, 1 after the help, -1 after a message */
static int parse_args(run_args *a, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    a->threads = 1;
    particle_out_defaults(&a->po);
    int r = gf_parse(&RUN_CMD, argc, argv, run_arg, a);
    if (r) return r;
    if (!a->scene) { fprintf(stderr, "granflow run: no scene given; usage: granflow run SCENE.ini [options]\n"); return -1; }
    if (a->checkpoint_every && !a->checkpoint && !a->out) {
        fprintf(stderr, "granflow run: --checkpoint-every needs a place for the checkpoint; accepted: --out DIR "
                "(writes DIR/checkpoint.gfc) or --checkpoint FILE\n");
        return -1;
    }
    if ((a->stop_after || a->checkpoint) && !a->checkpoint_every) {
        fprintf(stderr, "granflow run: %s without --checkpoint-every; accepted: --checkpoint-every N with it\n",
                a->stop_after ? "--stop-after" : "--checkpoint");
        return -1;
    }
    return 0;
}

/* Taps: the packing fraction of the bulk after every tap and its rest, over
 * x in [2 d, width - 2 d] and y in [2 d, top - 3 d] above the floor, d the
 * largest diameter and top the mean height of the highest 2 % of the disks'
 * tops (away from the walls and from the loose surface); exact disk areas. */
typedef struct tap_log { long n, cap; double *phi; const gf_scene *s; double phi_settled; } tap_log;

static double bulk_packing(const gf_dem *dem, const gf_scene *s)
{
    gf_dem_view v = gf_dem_get_view(dem);
    const double d = s->diameter_max;
    int n = v.n, m = n / 50 > 0 ? n / 50 : 1;
    double *tops = malloc(sizeof(double) * (size_t)n);
    if (!tops) return NAN;
    for (int i = 0; i < n; ++i) tops[i] = (double)v.y[i] + gf_dem_view_r(&v, i);
    double top = 0.0;
    for (int q = 0; q < m; ++q) {   /* the m highest, by selection */
        int b = q;
        for (int i = q + 1; i < n; ++i) if (tops[i] > tops[b]) b = i;
        double t = tops[q]; tops[q] = tops[b]; tops[b] = t;
        top += tops[q];
    }
    free(tops);
    top /= m;
    double xa = 2 * d, xb = s->width - 2 * d, ya = 2 * d, yb = top - 3 * d;
    if (!(xb > xa && yb > ya)) return NAN;
    double a = 0.0;
    for (int i = 0; i < n; ++i) a += gf_fields_disk_rect_area(v.x[i], v.y[i], gf_dem_view_r(&v, i), xa, xb, ya, yb);
    return a / ((xb - xa) * (yb - ya));
}

static void on_tap(void *ctx, const gf_dem *dem, long cycle)
{
    tap_log *t = ctx;
    if (cycle == 0) { t->phi_settled = bulk_packing(dem, t->s); return; }   /* the start, before the first tap */
    if (t->n == t->cap) {
        long cap = t->cap ? 2 * t->cap : 256;
        double *p = realloc(t->phi, sizeof(double) * (size_t)cap);
        if (!p) return;
        t->phi = p;
        t->cap = cap;
    }
    t->phi[t->n++] = bulk_packing(dem, t->s);
}

typedef struct run_ckpt {
    const char *path;
    const char *scene_text;
    const fields_file *ff;      /* ff->f NULL without --out */
    const fields_file *ff_first;   /* the first half's samples (->f NULL: none) */
    const particle_mix *pm;     /* pm->s NULL when the run does not colour */
    const tap_log *taps;
    long stop_after, settle, per;
    int failed;
} run_ckpt;

static int on_checkpoint(void *ctx, const gf_dem *dem, long done, long samples)
{
    run_ckpt *c = ctx;
    char err[2048];
    const size_t db = gf_dem_checkpoint_bytes(dem);
    void *dbuf = malloc(db);
    const int64_t run[2] = { done, samples };
    unsigned char *mix = NULL, *dsp = NULL;
    ck_part parts[8];
    int np = 0, rc = -1;
    if (!dbuf || gf_dem_checkpoint(dem, dbuf, db) != GF_OK) {
        snprintf(err, sizeof err, "%s: cannot take the checkpoint (%zu bytes)", c->path, db);
        goto out;
    }
    parts[np++] = (ck_part){ "scene", c->scene_text, strlen(c->scene_text) };
    parts[np++] = (ck_part){ "run", run, sizeof run };
    parts[np++] = (ck_part){ "dem", dbuf, db };
    if (c->ff->f) {
        gf_fields_dims k = gf_fields_get_dims(c->ff->f);
        parts[np++] = (ck_part){ "fields", gf_fields_sums(c->ff->f), sizeof(int64_t) * k.nsums };
        if (c->ff_first->f)
            parts[np++] = (ck_part){ "fields_first", gf_fields_sums(c->ff_first->f), sizeof(int64_t) * k.nsums };
    }
    if (c->pm->s && c->pm->lr_id) {
        const size_t n = (size_t)gf_dem_get_view(dem).n, cnt = (size_t)c->pm->n;
        const size_t mb = sizeof(int64_t) + 2 * n + 2 * sizeof(double) * cnt;
        mix = malloc(mb);
        if (!mix) { snprintf(err, sizeof err, "%s: out of memory", c->path); goto out; }
        const int64_t m = (int64_t)cnt;
        memcpy(mix, &m, sizeof m);
        memcpy(mix + sizeof m, c->pm->lr_id, n);
        memcpy(mix + sizeof m + n, c->pm->tb_id, n);
        if (cnt) memcpy(mix + sizeof m + 2 * n, c->pm->lacey, 2 * sizeof(double) * cnt);
        parts[np++] = (ck_part){ "mix", mix, mb };
        const dispersion *d = &c->pm->disp;
        const size_t cells = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
        const size_t db2 = 2 * sizeof(int64_t) + 16 * sizeof(float) * n + 8 * sizeof(int) * n +
                           DISP_KINDS * DISP_LAGS * sizeof(double) * cells;
        dsp = malloc(db2);
        if (!dsp) { snprintf(err, sizeof err, "%s: out of memory", c->path); goto out; }
        const int64_t dc[2] = { d->cycles, c->pm->have };
        unsigned char *q = dsp;
        memcpy(q, dc, sizeof dc); q += sizeof dc;
        memcpy(q, c->pm->hx, 8 * sizeof(float) * n); q += 8 * sizeof(float) * n;
        memcpy(q, c->pm->hy, 8 * sizeof(float) * n); q += 8 * sizeof(float) * n;
        memcpy(q, c->pm->nnh, 8 * sizeof(int) * n); q += 8 * sizeof(int) * n;
        for (int l = 0; l < DISP_LAGS; ++l)
            for (int h = 0; h < DISP_KINDS; ++h) { memcpy(q, d->sums[l][h], sizeof(double) * cells); q += sizeof(double) * cells; }
        parts[np++] = (ck_part){ "dispersion", dsp, db2 };
    }
    if (c->taps->n) parts[np++] = (ck_part){ "taps", c->taps->phi, sizeof(double) * (size_t)c->taps->n };
    rc = ckfile_write(c->path, parts, np, err, sizeof err);
out:
    free(dbuf);
    free(mix);
    free(dsp);
    /* a checkpoint that cannot be written costs that checkpoint, not the run
     * (the previous one stays under its name); the exit status says so */
    if (rc) { fprintf(stderr, "%s (the run goes on)\n", err); c->failed = 1; }
    return c->stop_after && (done - c->settle) / c->per >= c->stop_after;
}

/* Puts the run where the checkpoint at path left it. 0, or -1 after saying
 * why on stderr (nothing is written anywhere then). */
static int resume_from(const char *path, const run_ckpt *c, gf_dem *dem, fields_file *ff, fields_file *ff_first,
                       particle_mix *pm, tap_log *taps, long *done, long *samples)
{
    char err[2048];
    ckfile f;
    if (ckfile_read(path, &f, err, sizeof err)) { fprintf(stderr, "%s\n", err); return -1; }
    int rc = -1;
    size_t b;
    const char *what = NULL;
    const unsigned char *p = ckfile_find(&f, "scene", &b);
    char *text = p ? malloc(b + 1) : NULL;
    if (!text) { what = "no scene part"; goto bad; }
    memcpy(text, p, b);
    text[b] = '\0';
    char key[128], la[300], lb[300];
    if (strlen(text) != b) { free(text); what = "a scene part with a NUL byte"; goto bad; }
    if (scene_text_diff(text, c->scene_text, key, sizeof key, la, lb, sizeof la)) {
        fprintf(stderr, "%s: the checkpoint is of another scene: %s differs (checkpoint: '%s'; this run: '%s'); "
                "accepted: the scene file and --set options of the run that wrote it\n", path, key, la, lb);
        free(text);
        goto out;
    }
    free(text);
    int64_t run[2];
    p = ckfile_find(&f, "run", &b);
    if (!p || b != sizeof run) { what = "no run part of 16 bytes"; goto bad; }
    memcpy(run, p, sizeof run);
    p = ckfile_find(&f, "dem", &b);
    if (!p) { what = "no dem part"; goto bad; }
    gf_status st = gf_dem_restore(dem, p, b);
    if (st == GF_ERR_ARG) {
        /* the scene texts are equal: the solver's dimensions differ, i.e. the build */
        fprintf(stderr, "%s: the scene is the same but the DEM state was written by another build (another SIMD "
                "width, granflow version or friction option); accepted: a checkpoint written by this build\n", path);
        goto out;
    }
    if (st != GF_OK) {
        fprintf(stderr, "%s: the DEM state is not one this build reads (%s: another granflow version, another "
                "machine's byte order, or a damaged part); accepted: a checkpoint written by this build\n", path,
                gf_status_str(st));
        goto out;
    }
    if (gf_dem_get_stats(dem).step != run[0] || run[0] <= c->settle || (run[0] - c->settle) % c->per ||
        run[1] < 0) {
        what = "a run position that does not match its DEM state";
        goto bad;
    }
    p = ckfile_find(&f, "fields", &b);
    if (ff->f) {
        gf_fields_dims k = gf_fields_get_dims(ff->f);
        if (!p) {
            fprintf(stderr, "%s: the checkpoint holds no field sums (written by a run without --out); accepted: "
                    "resume with the options of the run that wrote it\n", path);
            goto out;
        }
        if (b != sizeof(int64_t) * k.nsums) { what = "field sums of another grid"; goto bad; }
        memcpy(gf_fields_sums_mut(ff->f), p, b);
        /* the first half's sums; a checkpoint of a build before them has
         * none, and the run then writes no halves */
        p = ckfile_find(&f, "fields_first", &b);
        if (ff_first->f && p) {
            if (b != sizeof(int64_t) * k.nsums) { what = "first-half field sums of another grid"; goto bad; }
            memcpy(gf_fields_sums_mut(ff_first->f), p, b);
        } else if (ff_first->f) fields_file_free(ff_first);
    } else if (p) {
        fprintf(stderr, "%s: the checkpoint holds field sums (written by a run with --out); accepted: resume with "
                "--out DIR\n", path);
        goto out;
    }
    p = ckfile_find(&f, "mix", &b);
    if (pm->s) {
        const size_t n = (size_t)gf_dem_get_view(dem).n;
        int64_t cnt;
        if (!p || b < sizeof cnt) { what = "no mix part (the particles' colours)"; goto bad; }
        memcpy(&cnt, p, sizeof cnt);
        if (cnt < 1 || cnt > run[0] || b != sizeof cnt + 2 * n + 2 * sizeof(double) * (size_t)cnt) {
            what = "a mix part of the wrong size";
            goto bad;
        }
        if (pmix_alloc(pm, (int)n) || pmix_reserve(pm, cnt)) { fprintf(stderr, "%s: out of memory\n", path); goto out; }
        memcpy(pm->lr_id, p + sizeof cnt, n);
        memcpy(pm->tb_id, p + sizeof cnt + n, n);
        memcpy(pm->lacey, p + sizeof cnt + 2 * n, 2 * sizeof(double) * (size_t)cnt);
        pm->n = cnt;
        /* the dispersion so far; a checkpoint of a build before it has none:
         * the sums then start with the next cycle */
        dispersion *d = &pm->disp;
        const size_t cells = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
        p = ckfile_find(&f, "dispersion", &b);
        if (p) {
            int64_t dc[2];
            /* a checkpoint of a build before the single grains holds two kinds (they start at none), one
             * before their halves three (the first half's start at none, or as the whole when every
             * window so far lies in the first half) */
            const size_t head = sizeof dc + 16 * sizeof(float) * n + 8 * sizeof(int) * n;
            const int kinds = b == head + DISP_KINDS * DISP_LAGS * sizeof(double) * cells ? DISP_KINDS
                            : b == head + 3 * DISP_LAGS * sizeof(double) * cells ? 3
                            : b == head + 2 * DISP_LAGS * sizeof(double) * cells ? 2 : 0;
            if (!kinds) {
                what = "a dispersion part of the wrong size";
                goto bad;
            }
            memcpy(dc, p, sizeof dc); p += sizeof dc;
            if (dc[0] < 0 || dc[1] < 0 || dc[1] > 8) { what = "a dispersion part with bad counts"; goto bad; }
            memcpy(pm->hx, p, 8 * sizeof(float) * n); p += 8 * sizeof(float) * n;
            memcpy(pm->hy, p, 8 * sizeof(float) * n); p += 8 * sizeof(float) * n;
            memcpy(pm->nnh, p, 8 * sizeof(int) * n); p += 8 * sizeof(int) * n;
            for (size_t q = 0; q < 8 * n; ++q)
                if (pm->nnh[q] < 0 || pm->nnh[q] >= (int)n) { what = "a dispersion part with bad neighbours"; goto bad; }
            for (int l = 0; l < DISP_LAGS; ++l)
                for (int h = 0; h < kinds; ++h) { memcpy(d->sums[l][h], p, sizeof(double) * cells); p += sizeof(double) * cells; }
            if (kinds == 3 && 2 * dc[0] <= (int64_t)pm->s->cycles)
                for (int l = 0; l < DISP_LAGS; ++l) memcpy(d->sums[l][DISP_SINGLE_FIRST], d->sums[l][DISP_SINGLE], sizeof(double) * cells);
            d->cycles = (long)dc[0];
            pm->have = (long)dc[1];
        }
    } else if (p) {
        what = "a mix part this run does not use";
        goto bad;
    }
    p = ckfile_find(&f, "taps", &b);
    if (p) {
        if (b % sizeof(double)) { what = "a taps part of the wrong size"; goto bad; }
        taps->n = taps->cap = (long)(b / sizeof(double));
        taps->phi = malloc(b ? b : 1);
        if (!taps->phi) { fprintf(stderr, "%s: out of memory\n", path); goto out; }
        memcpy(taps->phi, p, b);
    }
    *done = run[0];
    *samples = run[1];
    rc = 0;
    goto out;
bad:
    fprintf(stderr, "%s: a sound file but not a checkpoint of granflow run: %s; accepted: a checkpoint written by "
            "granflow run --checkpoint-every\n", path, what);
out:
    ckfile_free(&f);
    return rc;
}

/* Why a run stopped early, with the key to change and what is accepted */
static void say_stopped(scene_file *sf, const char *scene, gf_status st, long step)
{
    if (st == GF_ERR_CAPACITY) {
        char where[600];
        fprintf(stderr, "%s: run stopped at step %ld: a particle has more than solver.neighbors = %d neighbours; "
                "accepted: a larger solver.neighbors (at most 1024; crowded or very polydisperse packings, "
                "e.g. diameters 1:5, need about 24)\n",
                scene_where(sf, "solver.neighbors", where, sizeof where), step, sf->s.neighbors);
    }
    else if (st == GF_ERR_UNSTABLE) {
        char where[600];
        fprintf(stderr, "%s: run stopped in the steps after step %ld (kept): an overlap passed diameter_min / 4 = %g, the run blew up "
                "at run.dt = %g (run.allow_unstable_dt = true lets dt exceed the contact law's stability limit "
                "%.4g); accepted: dt <= %.4g\n", scene_where(sf, "run.allow_unstable_dt", where, sizeof where),
                step, 0.25 * sf->s.diameter_min, sf->s.dt, gf_dem_dt_limit(&sf->s), gf_dem_dt_limit(&sf->s));
    } else if (st != GF_OK)
        fprintf(stderr, "%s: run stopped at step %ld: %s (%s)\n", scene, step, gf_status_str(st),
                gf_status_describe(st));
}

/* What a run writes once it has stepped: --dump, and under --out the
 * scene, the fields and their pictures, the first half's fields, taps.csv,
 * the grains' mixing and their dispersion. 0, or 1 when one of them could
 * not be written (said on stderr; the others are still written). */
static int write_after_run(const run_args *a, const gf_scene *s, gf_dem *dem, fields_file *ff, fields_file *ff_first,
                           const tap_log *taps, particle_mix *pmix, long samples, const char *json)
{
    char err[2048];
    int bad = 0;
    if (a->dump) {
        gf_dem_view v = gf_dem_get_view(dem);
        if (particles_write(a->dump, &v, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad = 1; }
    }
    if (a->out) {
        if (ff->nreal == 0 && samples > 0) {
            realization r = { s->seed, s->cycles, samples, fields_phi_max(ff->f) };
            ff->real = malloc(sizeof r);
            if (ff->real) { ff->real[0] = r; ff->nreal = 1; }
        }
        if (write_run_outputs(a->out, ff, json, a->formats, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad = 1; }
        if (ff_first->f && ff->real) {
            char path[1100];
            ff_first->real = malloc(sizeof *ff_first->real);
            if (ff_first->real) {
                ff_first->real[0] = ff->real[0];
                ff_first->real[0].cycles = s->cycles / 2;
                ff_first->real[0].samples = gf_fields_samples(ff_first->f, -1);
                ff_first->nreal = 1;
            }
            snprintf(path, sizeof path, "%s/fields-first.gff", a->out);
            if (fields_file_write(path, ff_first, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad = 1; }
        }
        if (s->drive == GF_SCENE_DRIVE_TAPS) {
            char path[1100], tmp[1200];
            snprintf(path, sizeof path, "%s/taps.csv", a->out);
            FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
            if (fp) {
                fprintf(fp, "tap,phi\n");
                for (long q = 0; q < taps->n; ++q) fprintf(fp, "%ld,%.8g\n", q + 1, taps->phi[q]);
                if (file_commit(fp, tmp, path, err, sizeof err)) fp = NULL;
            }
            if (!fp) { fprintf(stderr, "%s\n", err); bad = 1; }
        }
    }
    if (a->out && pmix->n > 0) {
        char path[1100];
        snprintf(path, sizeof path, "%s/particle_mixing.csv", a->out);
        if (particle_mix_write_curve(pmix, path, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad = 1; }
        snprintf(path, sizeof path, "%s/dispersion.csv", a->out);
        pmix->disp.pair_r2 = particle_mix_pair_r2(pmix);
        if (pmix->disp.cycles > 0 && dispersion_write(path, &pmix->disp, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            bad = 1;
        }
    }
    return bad;
}

/* SIGINT and SIGTERM: the first asks the loop to stop at the end of the
 * cycle in progress; a second one ends the process at once. */
static volatile sig_atomic_t run_stop;

static void on_stop_signal(int sig)
{
    if (run_stop) { signal(sig, SIG_DFL); raise(sig); return; }
    run_stop = sig;
}

static void catch_stop_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* The run's figures as the members of a JSON object, without braces (its
 * last stdout line and summary.json). */
static void run_json(char *json, size_t n, const run_args *a, const gf_scene *s, const gf_dem_stats *ds,
                     const drive_result *res, long start, gf_status st, const tap_log *taps, const particle_mix *pmix,
                     long pout_frames, long pout_pictures)
{
    double dmean = 0.5 * (s->diameter_min + s->diameter_max);
    const double cyc = s->cycles > 0 ? s->cycles : 1;
    snprintf(json, n,
             "\"scene\":\"%s\",\"seed\":%" PRIu64 ",\"particles\":%d,\"steps\":%ld,\"wall_s\":%.4f,"
             "\"particle_steps_per_s\":%.6g,\"mean_ke\":%.8g,\"mean_com_y\":%.8g,\"max_overlap\":%.6g,"
             "\"rebuilds\":%ld,\"simd\":\"%s\",\"threads\":%d,\"field_samples\":%ld,\"fields_s\":%.4f,"
             "\"fields_s_per_cycle\":%.5g,\"stepping_s_per_cycle\":%.5g,\"status\":\"%s\"",
             s->name, s->seed, s->count, ds->step, res->wall_s,
             res->wall_s > 0 ? (double)(ds->step - start) * s->count / res->wall_s : 0.0, ds->mean_ke_driven / s->count,
             ds->mean_com_y_driven, ds->max_overlap / dmean, ds->rebuilds, gf_simd_level(), a->threads, res->samples,
             res->fields_s, res->fields_s / cyc, (res->wall_s - res->fields_s) / cyc,
             res->interrupted ? "interrupted" : st == GF_OK ? "ok" : gf_status_str(st));
    if (a->threads > 1) {
        /* steps the workers left to one because other processes held the cores */
        size_t l = strlen(json);
        snprintf(json + l, n - l, ",\"solo_steps\":%ld", ds->solo_steps);
    }
    if (s->drive == GF_SCENE_DRIVE_TAPS) {
        size_t l = strlen(json);
        /* a packing fraction that could not be measured (the bed too thin
         * for a bulk, or a resumed run that never saw its start) is null */
        const double v[3] = { taps->phi_settled, taps->n ? taps->phi[0] : NAN, taps->n ? taps->phi[taps->n - 1] : NAN };
        char b[3][32];
        for (int q = 0; q < 3; ++q) snprintf(b[q], sizeof b[q], isfinite(v[q]) ? "%.6g" : "null", v[q]);
        snprintf(json + l, n - l, ",\"taps\":%ld,\"phi_settled\":%s,\"phi_first\":%s,\"phi_last\":%s", taps->n, b[0],
                 b[1], b[2]);
    }
    if (pmix->n > 0) {
        size_t l = strlen(json);
        int c1 = particle_mix_first(pmix, 0, 0.9), c2 = particle_mix_first(pmix, 1, 0.9);
        char b1[16], b2[16];
        snprintf(b1, sizeof b1, c1 < 0 ? "null" : "%d", c1);
        snprintf(b2, sizeof b2, c2 < 0 ? "null" : "%d", c2);
        snprintf(json + l, n - l, ",\"particle_cycles_to_lacey_0.9_left_right\":%s,"
                 "\"particle_cycles_to_lacey_0.9_top_bottom\":%s,\"particle_lacey_end\":[%.4f,%.4f]", b1, b2,
                 pmix->lacey[2 * (pmix->n - 1)], pmix->lacey[2 * (pmix->n - 1) + 1]);
    }
    if (a->po.traj || a->po.png_dir) {
        size_t l = strlen(json);
        snprintf(json + l, n - l, ",\"trajectory_frames\":%ld,\"snapshots\":%ld", pout_frames, pout_pictures);
    }
}

/* What an interrupted run tells: the signal, the cycles its outputs hold
 * and how it goes on. */
static void say_interrupted(const char *scene, const drive_result *res, long step, long settle, long per,
                            const char *ck_path)
{
    const long cycles_done = step > settle ? (step - settle) / per : 0;
    fprintf(stderr, "granflow run: %s: interrupted by %s %s; the outputs hold the %ld driven cycles done and "
            "say \"status\":\"interrupted\"; %s%s\n", scene, res->interrupted == SIGINT ? "SIGINT" : "SIGTERM",
            cycles_done ? "at the end of a driven cycle" : "while settling", cycles_done,
            res->interrupt_checkpoint ? "it goes on with --resume " : "no checkpoint was written (--checkpoint-every N "
            "makes one on interruption)", res->interrupt_checkpoint ? ck_path : "");
}

int cmd_run(int argc, char **argv)
{
    run_args a;
    char err[2048];
    int pr = parse_args(&a, argc, argv);
    if (pr) return GF_PARSE_EXIT(pr);
    scene_file sf;
    if (scene_load(&sf, a.scene, a.sets, a.nsets, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        scene_free(&sf);
        return 2;
    }
    void *buf = NULL;
    gf_dem *dem = make_solver(&sf, &buf);
    if (!dem) { scene_free(&sf); return 2; }
    const gf_scene *s = &sf.s;
    /* fields: with --out, sampled in the driven phase */
    fields_file ff;
    memset(&ff, 0, sizeof ff);
    if (a.out && fields_file_new(&ff, &sf, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        free(buf); scene_free(&sf);
        return 2;
    }
    /* the first half's samples, for the estimate's own spread (fields-first.gff) */
    fields_file ff_first;
    memset(&ff_first, 0, sizeof ff_first);
    if (a.out && s->drive != GF_SCENE_DRIVE_TAPS && s->drive != GF_SCENE_DRIVE_NONE && s->cycles >= 2 &&
        fields_file_new(&ff_first, &sf, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        fields_file_free(&ff); free(buf); scene_free(&sf);
        return 2;
    }
    tap_log taps = { 0, 0, NULL, s, NAN };
    drive_opts o;
    memset(&o, 0, sizeof o);
    o.threads = a.threads; o.quiet = a.quiet; o.samples_per_frame = a.samples_per_frame;
    if (s->drive == GF_SCENE_DRIVE_TAPS) { o.on_cycle = on_tap; o.ctx = &taps; }
    particle_mix pmix;
    memset(&pmix, 0, sizeof pmix);
    if (a.out && s->drive != GF_SCENE_DRIVE_TAPS && s->drive != GF_SCENE_DRIVE_NONE) {
        if (particle_mix_init(&pmix, s)) {
            fprintf(stderr, "%s: out of memory\n", a.scene);
            fields_file_free(&ff); free(buf); scene_free(&sf);
            return 2;
        }
        o.on_cycle = particle_mix_on_cycle;
        o.ctx = &pmix;
    }
    /* checkpoints: where they go, and the run they resume */
    char ck_path[1100];
    snprintf(ck_path, sizeof ck_path, "%s", a.checkpoint ? a.checkpoint : "");
    if (!a.checkpoint && a.out) snprintf(ck_path, sizeof ck_path, "%s/checkpoint.gfc", a.out);
    run_ckpt ck = { ck_path, NULL, &ff, &ff_first, &pmix, &taps, a.stop_after, gf_scene_settle_steps(s),
                    gf_scene_cycle_steps(s), 0 };
    char *scene_text = NULL;
    if (a.checkpoint_every || a.resume) {
        scene_text = scene_to_text(&sf);
        if (!scene_text) { fprintf(stderr, "%s: out of memory\n", a.scene); free(buf); scene_free(&sf); return 2; }
        ck.scene_text = scene_text;
    }
    if (a.resume && resume_from(a.resume, &ck, dem, &ff, &ff_first, &pmix, &taps, &o.start, &o.start_samples)) {
        particle_mix_free(&pmix); free(taps.phi); fields_file_free(&ff); fields_file_free(&ff_first);
        free(scene_text); free(buf); scene_free(&sf);
        return 2;
    }
    o.fld_first = ff_first.f;
    if (a.checkpoint_every) {
        o.checkpoint_every = a.checkpoint_every;
        o.on_checkpoint = on_checkpoint;
        o.ck_ctx = &ck;
    }
    particle_out *pout = NULL;
    if (particle_out_wanted(&a.po)) {
        pout = particle_out_begin(&a.po, s, o.start, err, sizeof err);
        if (!pout) {
            fprintf(stderr, "%s\n", err);
            particle_mix_free(&pmix); free(taps.phi); fields_file_free(&ff); free(scene_text); free(buf); scene_free(&sf);
            return 2;
        }
        o.watch_next = particle_out_next;
        o.on_watch = particle_out_watch;
        o.watch_ctx = pout;
    }
    /* what the run writes, only once every option has been checked */
    /* the output paths were checked as the options were read (gf_opt.writes) */
    int bad_path = 0;
    if (a.out && file_mkdirs(a.out, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad_path = 1; }
    if (!bad_path && pout && particle_out_open(pout, err, sizeof err)) { fprintf(stderr, "%s\n", err); bad_path = 1; }
    if (bad_path) {
        particle_out_end(pout, NULL, NULL, NULL, 0);
        particle_mix_free(&pmix); free(taps.phi); fields_file_free(&ff); free(scene_text); free(buf); scene_free(&sf);
        return 2;
    }
    drive_result res;
    run_stop = 0;
    o.stop = &run_stop;
    catch_stop_signals();
    gf_status st = drive_solver(dem, s, ff.f, &o, &res);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    long pout_frames = 0, pout_pictures = 0;
    int pout_failed = 0;
    if (pout && particle_out_end(pout, &pout_frames, &pout_pictures, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        pout_failed = 1;
    }
    if (res.stopped) {
        gf_dem_stats ds = gf_dem_get_stats(dem);
        fprintf(stderr, "%s: stopped after driven cycle %ld (step %ld) as --stop-after asks; the run goes on with "
                "--resume %s\n", a.scene, (ds.step - ck.settle) / ck.per, ds.step, ck_path);
        particle_mix_free(&pmix); free(taps.phi); fields_file_free(&ff); free(scene_text); free(buf); scene_free(&sf);
        return 0;
    }
    gf_dem_stats ds = gf_dem_get_stats(dem);
    say_stopped(&sf, a.scene, st, ds.step);
    char json[2048];
    run_json(json, sizeof json, &a, s, &ds, &res, o.start, st, &taps, &pmix, pout_frames, pout_pictures);
    int rc = st == GF_OK && !ck.failed && !pout_failed ? 0 : 1;
    if (res.interrupted) say_interrupted(a.scene, &res, ds.step, ck.settle, ck.per, ck_path);
    int outputs_failed = 0;
    free(scene_text);
    if (write_after_run(&a, s, dem, &ff, &ff_first, &taps, &pmix, res.samples, json)) { rc = 1; outputs_failed = 1; }
    if (pmix.failed) { fprintf(stderr, "%s: out of memory for the particles' mixing indices\n", a.scene); rc = 1; }
    particle_mix_free(&pmix);
    free(taps.phi);
    if (res.interrupted) rc = 128 + res.interrupted;   /* the signal's status wins over a failed output */
    printf("{%s,\"outputs\":\"%s\"}\n", json, outputs_failed || pout_failed || ck.failed ? "failed" : "ok");
    fields_file_free(&ff);
    fields_file_free(&ff_first);
    free(buf);
    scene_free(&sf);
    return rc;
}
