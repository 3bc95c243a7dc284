/*
 * granflow ensemble: N realizations (seeds) of a scene, T at a time, each on
 * one core; every realization's accumulator is kept under
 * DIR/realizations/seed_S.gff with its grains' mixing beside it, and all are
 * merged into DIR/fields.gff with the outputs of granflow run, the grains'
 * mean curve, their dispersions and the first half of the realizations
 * (realizations_beside). granflow merge: the same merge over files made
 * anywhere (for example by the tasks of a batch job array).
 */
#include <inttypes.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "args.h"
#include "commands.h"
#include "fields_diag.h"
#include "fields_io.h"
#include "fields_compare.h"
#include "fields_out.h"
#include "fileutil.h"
#include "realization.h"
#include "solver_run.h"


typedef struct ensemble {
    scene_file sf;
    const char *dir;
    int n, threads, samples_per_frame, resume, quiet;
    uint64_t seed0;
    pthread_mutex_t lock;
    int next, done, failed, reused;
    fields_file total;
    double t0, step_s, fields_s;
} ensemble;

/* one realization: the scene with seed s, run from scratch or read back */
static int one(ensemble *e, int k)
{
    char err[2048], path[1200];
    const uint64_t seed = e->seed0 + (uint64_t)k;
    realization_path(e->dir, seed, path, sizeof path);
    fields_file ff;
    double t0 = now_seconds();
    realization_cost cost;
    if (realization_fields(&e->sf, seed, path, 1, e->resume, e->samples_per_frame, &ff, &cost)) {
        fprintf(stderr, "ensemble: seed %" PRIu64 " failed\n", seed);
        return -1;
    }
    const int reused = cost.reused;
    if (!reused) {
        pthread_mutex_lock(&e->lock);
        e->step_s += cost.step_s;
        e->fields_s += cost.fields_s;
        pthread_mutex_unlock(&e->lock);
    }
    pthread_mutex_lock(&e->lock);
    int rc = fields_file_merge(&e->total, "the ensemble", &ff, path, 0, err, sizeof err);
    if (rc) fprintf(stderr, "ensemble: %s\n", err);
    else {
        e->done++;
        e->reused += reused;
        if (!e->quiet)
            fprintf(stderr, "ensemble %s: seed %" PRIu64 " %s (%d/%d), %.1f s, %.0f s since start\n", e->sf.s.name,
                    seed, reused ? "read back" : "done", e->done, e->n, now_seconds() - t0, now_seconds() - e->t0);
    }
    pthread_mutex_unlock(&e->lock);
    fields_file_free(&ff);
    return rc;
}

static void *worker(void *p)
{
    ensemble *e = p;
    for (;;) {
        pthread_mutex_lock(&e->lock);
        int k = e->next < e->n ? e->next++ : -1;
        pthread_mutex_unlock(&e->lock);
        if (k < 0) return NULL;
        if (one(e, k)) {
            pthread_mutex_lock(&e->lock);
            e->failed++;
            pthread_mutex_unlock(&e->lock);
        }
    }
}

/* Beside the merged fields: the realizations' grains (their mean Lacey
 * curve, their dispersions summed) and, from two realizations on, the first
 * half of them merged (fields-first.gff), so that granflow mix DIR states
 * its error from the realizations (from three on it mixes each alone): the
 * spread between realizations, which two halves in time of one run do not
 * see. */
static int beside_fields(const ensemble *e, char *err, size_t errlen)
{
    char (*paths)[1200] = malloc(sizeof *paths * (size_t)e->n);
    const char **gp = malloc(sizeof *gp * (size_t)e->n);
    int rc = -1;
    if (!paths || !gp) snprintf(err, errlen, "out of memory");
    else {
        for (int k = 0; k < e->n; ++k) {
            realization_path(e->dir, e->seed0 + (uint64_t)k, paths[k], sizeof paths[k]);
            gp[k] = paths[k];
        }
        rc = realizations_beside(gp, e->n, e->n / 2, 1, e->dir, err, errlen) < 0 ? -1 : 0;
    }
    free(paths);
    free((void *)gp);
    return rc;
}

enum { E_REAL = 1, E_THREADS, E_SPF, E_SEED, E_OUT, E_RESUME, E_QUIET, E_SET };

static const gf_opt ENSEMBLE_OPTS[] = {
    { .name = "--realizations", .type = GF_INT, .metavar = "N", .key = E_REAL, .lo = 1, .hi = 100000,
      .help = "the realizations (seeds S, S + 1, ...); required" },
    { .name = "--threads", .type = GF_INT, .metavar = "T", .key = E_THREADS, .lo = 1, .hi = 64,
      .help = "realizations run at a time, one core each", .def = "2" },
    { .name = "--seed", .type = GF_INT, .metavar = "S", .key = E_SEED, .lo = 0, .hi = 0x1p63,
      .help = "the first seed", .def = "the scene's scene.seed" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = E_OUT, .writes = GF_WRITES_DIR,
      .help = "DIR/fields.gff, the outputs of granflow run and DIR/realizations/seed_S.gff",
      .def = "out/NAME-ensemble", .accepted = "a directory (made when missing)" },
    { .name = "--resume", .type = GF_FLAG, .key = E_RESUME,
      .help = "reads back the realizations DIR/realizations holds instead of running them again" },
    { .name = "--samples-per-frame", .type = GF_INT, .metavar = "N", .key = E_SPF, .lo = 1, .hi = 1000,
      .help = "field samples taken in each phase frame of a cycle", .def = "5" },
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = E_SET,
      .help = "sets a key of the scene file (up to 64, one --set each)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. run.cycles=4" },
    { .name = "--quiet", .type = GF_FLAG, .key = E_QUIET, .help = "no progress on stderr" },
    { .name = NULL }
};
static const gf_opt *const ENSEMBLE_TABLES[] = { ENSEMBLE_OPTS, FIELD_FORMAT_OPTS, NULL };
static const gf_cmd ENSEMBLE_CMD = {
    .prog = "granflow", .name = "ensemble", .synopsis = "SCENE.ini --realizations N [options]",
    .tables = ENSEMBLE_TABLES,
    .about = "N seeds of a driven scene, T at a time, merged into DIR/fields.gff and its outputs; every\n"
             "realization's accumulator is kept under DIR/realizations/seed_S.gff with its grains' mixing beside\n"
             "it; DIR/particle_mixing.csv holds their mean, DIR/dispersion.csv their sum, and from N = 2 on\n"
             "DIR/fields-first.gff the first N/2 merged; granflow mix DIR states its error from the realizations\n"
             "(the two of N = 2, each mixed alone from N = 3)",
};

typedef struct ensemble_args {
    const char *scene, *dir;
    char *sets[64];
    int nsets, have_seed, resume, quiet, formats;
    long n, threads, spf, seed;
} ensemble_args;

static int ensemble_arg(void *ctx, const gf_arg *g)
{
    ensemble_args *a = ctx;
    switch (g->key) {
    case 0:
        return gf_arg_one(g, &a->scene, "scene", "one SCENE.ini");
    case E_REAL: a->n = g->l; return 0;
    case E_THREADS: a->threads = g->l; return 0;
    case E_SPF: a->spf = g->l; return 0;
    case E_SEED: a->seed = g->l; a->have_seed = 1; return 0;
    case E_OUT: a->dir = g->val; return 0;
    case E_RESUME: a->resume = 1; return 0;
    case E_QUIET: a->quiet = 1; return 0;
    case FIELDS_OPT_CSV: a->formats |= FIELDS_CSV; return 0;
    case FIELDS_OPT_VTK: a->formats |= FIELDS_VTK; return 0;
    case E_SET:
        return gf_arg_push(g, a->sets, &a->nsets, 64);
    }
    return -1;
}

int cmd_ensemble(int argc, char **argv)
{
    ensemble_args a = { .threads = 2 };
    int pr = gf_parse(&ENSEMBLE_CMD, argc, argv, ensemble_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *scene = a.scene, *dir = a.dir;
    char **sets = a.sets;
    const int nsets = a.nsets, have_seed = a.have_seed;
    const long n = a.n, threads = a.threads, spf = a.spf, seed = a.seed;
    ensemble e;
    memset(&e, 0, sizeof e);
    e.resume = a.resume;
    e.quiet = a.quiet;
    if (!scene || n == 0) {
        fprintf(stderr, "granflow ensemble: %s; usage: granflow ensemble SCENE.ini --realizations N [--threads T] "
                "[--out DIR]\n", !scene ? "no scene given" : "--realizations N is required");
        return 2;
    }
    char err[2048], path[1100];
    if (scene_load(&e.sf, scene, sets, nsets, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&e.sf); return 2; }
    if (e.sf.s.drive == GF_SCENE_DRIVE_NONE || e.sf.s.cycles < 1) {
        fprintf(stderr, "%s: an ensemble of phase-resolved fields needs a driven scene; accepted: drive.mode = vertical "
                "or horizontal and run.cycles >= 1\n", scene);
        scene_free(&e.sf);
        return 2;
    }
    char defdir[600];
    if (!dir) { snprintf(defdir, sizeof defdir, "out/%s-ensemble", e.sf.s.name); dir = defdir; }
    snprintf(path, sizeof path, "%s/realizations", dir);
    if (file_mkdirs(path, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&e.sf); return 2; }
    e.dir = dir;
    e.n = (int)n;
    e.threads = (int)(threads < n ? threads : n);
    e.samples_per_frame = (int)spf;
    e.seed0 = have_seed ? (uint64_t)seed : e.sf.s.seed;
    if (fields_file_new(&e.total, &e.sf, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&e.sf); return 2; }
    pthread_mutex_init(&e.lock, NULL);
    e.t0 = now_seconds();
    pthread_t th[64];
    int started = 0;
    for (int t = 1; t < e.threads; ++t)
        if (pthread_create(&th[started], NULL, worker, &e) == 0) started++;
    worker(&e);
    for (int t = 0; t < started; ++t) pthread_join(th[t], NULL);
    double wall = now_seconds() - e.t0;
    char json[1024];
    snprintf(json, sizeof json,
             "\"scene\":\"%s\",\"ensemble\":{\"realizations\":%d,\"done\":%d,\"read_back\":%d,\"failed\":%d,"
             "\"first_seed\":%" PRIu64 ",\"concurrent\":%d,\"wall_s\":%.3f,\"stepping_s\":%.3f,\"fields_s\":%.3f},"
             "\"status\":\"%s\"", e.sf.s.name, e.n, e.done, e.reused, e.failed, e.seed0, e.threads, wall, e.step_s,
             e.fields_s, e.failed ? "incomplete" : "ok");
    int rc = e.failed ? 1 : 0;
    if (e.done > 0 && write_run_outputs(dir, &e.total, json, a.formats, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 1; }
    if (!rc && beside_fields(&e, err, sizeof err)) { fprintf(stderr, "granflow ensemble: %s\n", err); rc = 1; }
    printf("{%s}\n", json);
    pthread_mutex_destroy(&e.lock);
    fields_file_free(&e.total);
    scene_free(&e.sf);
    return rc;
}

enum { M_OUTFILE = 1, M_OUT, M_DUPES };

static const gf_opt MERGE_OPTS[] = {
    { .name = "-o", .type = GF_STR, .metavar = "OUT.gff", .key = M_OUTFILE, .writes = GF_WRITES_FILE,
      .help = "writes the merged accumulator to OUT.gff", .def = "none",
      .accepted = "a file path (the file is replaced whole, or left as it was)" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = M_OUT, .writes = GF_WRITES_DIR,
      .help = "writes the merged fields and the outputs of granflow run into DIR", .def = "none",
      .accepted = "a directory (made when missing)" },
    { .name = "--allow-duplicates", .type = GF_FLAG, .key = M_DUPES,
      .help = "adds a realization (seed) that is in two inputs twice instead of refusing" },
    { .name = NULL }
};
static const gf_opt *const MERGE_TABLES[] = { MERGE_OPTS, FIELD_FORMAT_OPTS, NULL };
static const gf_cmd MERGE_CMD = {
    .prog = "granflow", .name = "merge", .synopsis = "IN.gff... [-o OUT.gff] [--out DIR] [--allow-duplicates]",
    .tables = MERGE_TABLES,
    .about = "adds accumulators of one scene exactly (e.g. from the tasks of a job array); -o, --out or both",
};

typedef struct merge_args {
    const char *outfile, *dir;
    const char *in[4096];
    int nin, dupes, formats;
} merge_args;

static int merge_arg(void *ctx, const gf_arg *g)
{
    merge_args *a = ctx;
    switch (g->key) {
    case 0:
        if (a->nin == 4096) { fprintf(stderr, "granflow merge: more than 4096 inputs\n"); return -1; }
        a->in[a->nin++] = g->val;
        return 0;
    case M_OUTFILE: a->outfile = g->val; return 0;
    case M_OUT: a->dir = g->val; return 0;
    case M_DUPES: a->dupes = 1; return 0;
    case FIELDS_OPT_CSV: a->formats |= FIELDS_CSV; return 0;
    case FIELDS_OPT_VTK: a->formats |= FIELDS_VTK; return 0;
    }
    return -1;
}

int cmd_merge(int argc, char **argv)
{
    static merge_args a;
    memset(&a, 0, sizeof a);
    int pr = gf_parse(&MERGE_CMD, argc, argv, merge_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *outfile = a.outfile, *dir = a.dir;
    const char **in = a.in;
    const int nin = a.nin, dupes = a.dupes;
    if (nin == 0 || (!outfile && !dir)) {
        fprintf(stderr, "granflow merge: %s; usage: granflow merge IN.gff... [-o OUT.gff] [--out DIR]\n",
                nin == 0 ? "no input files" : "nothing to write: give -o OUT.gff, --out DIR or both");
        return 2;
    }
    char err[2048];
    fields_file total;
    if (fields_file_read(in[0], &total, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 2; }
    for (int k = 1; k < nin; ++k) {
        fields_file ff;
        if (fields_file_read(in[k], &ff, err, sizeof err)) { fprintf(stderr, "%s\n", err); fields_file_free(&total); return 2; }
        int bad = fields_file_merge(&total, in[0], &ff, in[k], dupes, err, sizeof err);
        fields_file_free(&ff);
        if (bad) { fprintf(stderr, "granflow merge: %s\n", err); fields_file_free(&total); return 2; }
    }
    int rc = 0;
    if (outfile && fields_file_write(outfile, &total, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 1; }
    char json[512];
    snprintf(json, sizeof json, "\"scene\":\"%s\",\"merged_files\":%d,\"realizations\":%d,\"samples\":%ld",
             total.sf.s.name, nin, total.nreal, gf_fields_samples(total.f, -1));
    if (dir) {
        if (file_mkdirs(dir, err, sizeof err) || write_run_outputs(dir, &total, json, a.formats, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            rc = 1;
        }
    }
    printf("{%s}\n", json);
    fields_file_free(&total);
    return rc;
}

/* granflow compare MODEL REF [--out DIR]: relative L2 errors of one field
 * accumulator against another (directories holding fields.gff, or files) */
static const gf_opt COMPARE_OPTS[] = {
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = 1, .writes = GF_WRITES_DIR,
      .help = "side-by-side pictures of the two, field by field (compare_*.png, compare_*.svg)", .def = "none",
      .accepted = "a directory (made when missing)" },
    { .name = NULL }
};
static const gf_opt *const COMPARE_TABLES[] = { COMPARE_OPTS, NULL };
static const gf_cmd COMPARE_CMD = {
    .prog = "granflow", .name = "compare", .synopsis = "MODEL REFERENCE [--out DIR]", .tables = COMPARE_TABLES,
    .about = "relative L2 error of vx, vy and phi, frame by frame and by region, as JSON on stdout; MODEL and\n"
             "REFERENCE are directories holding fields.gff, or .gff files",
};

typedef struct compare_args { const char *in[2], *dir; int nin; } compare_args;

static int compare_arg(void *ctx, const gf_arg *g)
{
    compare_args *a = ctx;
    if (g->key) { a->dir = g->val; return 0; }
    if (a->nin == 2) { fprintf(stderr, "granflow compare: a third input '%s'; accepted: MODEL REFERENCE\n", g->val); return -1; }
    a->in[a->nin++] = g->val;
    return 0;
}

int cmd_compare(int argc, char **argv)
{
    compare_args ca = { { NULL, NULL }, NULL, 0 };
    int pr = gf_parse(&COMPARE_CMD, argc, argv, compare_arg, &ca);
    if (pr) return GF_PARSE_EXIT(pr);
    const char **in = ca.in, *dir = ca.dir;
    const int nin = ca.nin;
    if (nin < 2) {
        fprintf(stderr, "granflow compare: two inputs needed; usage: granflow compare MODEL REFERENCE [--out DIR] "
                "(each a directory with fields.gff, or a .gff file)\n");
        return 2;
    }
    char pa[1100], pb[1100], err[2048];
    fields_gff_path(in[0], pa, sizeof pa);
    fields_gff_path(in[1], pb, sizeof pb);
    fields_file a, b;
    if (fields_file_read(pa, &a, err, sizeof err)) { fprintf(stderr, "granflow compare: %s\n", err); return 2; }
    if (fields_file_read(pb, &b, err, sizeof err)) { fprintf(stderr, "granflow compare: %s\n", err); fields_file_free(&a); return 2; }
    int rc = 0;
    if (dir && file_mkdirs(dir, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 2; }
    if (!rc) {
        printf("{\"model\":\"%s\",\"reference\":\"%s\",\"l2\":", pa, pb);
        if (fields_compare(a.f, b.f, stdout, dir, err, sizeof err)) {
            printf("null}\n");
            fprintf(stderr, "granflow compare: %s and %s: %s\n", pa, pb, err);
            rc = 2;
        } else printf("}\n");
    }
    fields_file_free(&a);
    fields_file_free(&b);
    return rc;
}
