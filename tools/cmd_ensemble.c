/*
 * granflow ensemble: N realizations (seeds) of a scene, T at a time, each on
 * one core; every realization's accumulator is kept under
 * DIR/realizations/seed_S.gff and all are merged into DIR/fields.gff with the
 * outputs of granflow run. granflow merge: the same merge over files made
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

int write_run_outputs(const char *dir, const fields_file *ff, const char *run_json, char *err, size_t errlen);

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
    snprintf(path, sizeof path, "%s/realizations/seed_%" PRIu64 ".gff", e->dir, seed);
    fields_file ff;
    double t0 = now_seconds();
    realization_cost cost;
    if (realization_fields(&e->sf, seed, path, 0, e->resume, e->samples_per_frame, &ff, &cost)) {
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

int cmd_ensemble(int argc, char **argv)
{
    const char *scene = NULL, *dir = NULL;
    char *sets[64];
    int nsets = 0, have_seed = 0;
    long n = 0, threads = 2, spf = 0, seed = 0;
    ensemble e;
    memset(&e, 0, sizeof e);
    for (int i = 0; i < argc; ++i) {
        const char *s = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(s, "--realizations") && more) { if (int_arg("ensemble", s, argv[++i], 1, 100000, &n)) return 2; }
        else if (!strcmp(s, "--threads") && more) { if (int_arg("ensemble", s, argv[++i], 1, 64, &threads)) return 2; }
        else if (!strcmp(s, "--samples-per-frame") && more) { if (int_arg("ensemble", s, argv[++i], 1, 1000, &spf)) return 2; }
        else if (!strcmp(s, "--seed") && more) {
            if (int_arg("ensemble", s, argv[++i], 0, 0x7fffffffffffffffL, &seed)) return 2;
            have_seed = 1;
        }
        else if (!strcmp(s, "--out") && more) dir = argv[++i];
        else if (!strcmp(s, "--resume")) e.resume = 1;
        else if (!strcmp(s, "--quiet")) e.quiet = 1;
        else if (!strcmp(s, "--set") && more) {
            if (nsets == 64) { fprintf(stderr, "granflow ensemble: more than 64 --set options\n"); return 2; }
            sets[nsets++] = argv[++i];
        } else if (s[0] == '-') {
            fprintf(stderr, "granflow ensemble: unknown option '%s' (or it lacks its value); accepted: --realizations N, "
                    "--threads T, --seed S, --out DIR, --resume, --samples-per-frame N, --set section.key=value, --quiet\n", s);
            return 2;
        } else if (!scene) scene = s;
        else { fprintf(stderr, "granflow ensemble: a second scene '%s'; accepted: one SCENE.ini\n", s); return 2; }
    }
    if (!scene || n == 0) {
        fprintf(stderr, "granflow ensemble: %s; usage: granflow ensemble SCENE.ini --realizations N [--threads T] "
                "[--out DIR]\n", !scene ? "no scene given" : "--realizations N is required");
        return 2;
    }
    char err[2048], path[1100];
    if (scene_load(&e.sf, scene, sets, nsets, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&e.sf); return 2; }
    if (e.sf.s.drive == GF_DRIVE_NONE || e.sf.s.cycles < 1) {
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
    if (e.done > 0 && write_run_outputs(dir, &e.total, json, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 1; }
    printf("{%s}\n", json);
    pthread_mutex_destroy(&e.lock);
    fields_file_free(&e.total);
    scene_free(&e.sf);
    return rc;
}

int cmd_merge(int argc, char **argv)
{
    const char *outfile = NULL, *dir = NULL;
    const char *in[4096];
    int nin = 0, dupes = 0;
    for (int i = 0; i < argc; ++i) {
        const char *s = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(s, "-o") && more) outfile = argv[++i];
        else if (!strcmp(s, "--out") && more) dir = argv[++i];
        else if (!strcmp(s, "--allow-duplicates")) dupes = 1;
        else if (s[0] == '-') {
            fprintf(stderr, "granflow merge: unknown option '%s' (or it lacks its value); accepted: -o FILE.gff, --out DIR, "
                    "--allow-duplicates\n", s);
            return 2;
        } else if (nin == 4096) { fprintf(stderr, "granflow merge: more than 4096 inputs\n"); return 2; }
        else in[nin++] = s;
    }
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
        if (file_mkdirs(dir, err, sizeof err) || write_run_outputs(dir, &total, json, err, sizeof err)) {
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
int cmd_compare(int argc, char **argv)
{
    const char *in[2] = { NULL, NULL }, *dir = NULL;
    int nin = 0;
    for (int i = 0; i < argc; ++i) {
        if (!strcmp(argv[i], "--out") && i + 1 < argc) dir = argv[++i];
        else if (argv[i][0] == '-') {
            fprintf(stderr, "granflow compare: unknown option '%s' (or it lacks its value); accepted: --out DIR\n", argv[i]);
            return 2;
        } else if (nin < 2) in[nin++] = argv[i];
        else { fprintf(stderr, "granflow compare: a third input '%s'; accepted: MODEL REFERENCE\n", argv[i]); return 2; }
    }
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
