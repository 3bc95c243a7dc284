/* One realization of a scene's fields (see realization.h). */
#include "realization.h"
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "solver_run.h"
#include "particle_mix.h"
#include "dispersion_io.h"
#include "fileutil.h"

int realization_fields(const scene_file *sf0, uint64_t seed, const char *path, int grains, int resume,
                       int samples_per_frame, fields_file *ff, realization_cost *cost)
{
    /* the grains' own mixing beside path: X.gff -> X_dispersion.csv, X_particle_mixing.csv */
    char disp_buf[1200], curve_path[1200];
    const char *disp_path = NULL;
    const size_t L = strlen(path);
    if (grains && L > 4 && !strcmp(path + L - 4, ".gff")) {
        realization_beside(path, "dispersion.csv", disp_buf, sizeof disp_buf);
        realization_beside(path, "particle_mixing.csv", curve_path, sizeof curve_path);
        disp_path = disp_buf;
    }
    char err[2048];
    memset(cost, 0, sizeof *cost);
    scene_file sf = *sf0;
    sf.s.seed = seed;
    memset(&sf.ini, 0, sizeof sf.ini);   /* messages without line numbers; the caller's ini stays */
    const int drives = sf0->s.drive != GF_SCENE_DRIVE_TAPS && sf0->s.drive != GF_SCENE_DRIVE_NONE;
    if (!drives) disp_path = NULL;
    /* a run kept from before its dispersion was recorded is made again */
    if (resume && access(path, F_OK) == 0 &&
        (!disp_path || (access(disp_path, F_OK) == 0 && access(curve_path, F_OK) == 0))) {
        if (fields_file_read(path, ff, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            return -1;
        }
        cost->reused = 1;
        return 0;
    }
    void *buf = NULL;
    gf_dem *dem = make_solver(&sf, &buf);
    if (!dem) return -1;
    if (fields_file_new(ff, &sf, err, sizeof err)) { fprintf(stderr, "%s\n", err); free(buf); return -1; }
    drive_opts o;
    memset(&o, 0, sizeof o);
    o.threads = 1; o.quiet = 1; o.samples_per_frame = samples_per_frame;
    particle_mix pm;
    memset(&pm, 0, sizeof pm);
    if (disp_path) {
        if (particle_mix_init(&pm, &sf.s)) { fprintf(stderr, "out of memory\n"); fields_file_free(ff); free(buf); return -1; }
        o.on_cycle = particle_mix_on_cycle;
        o.ctx = &pm;
    }
    drive_result r;
    gf_status st = drive_solver(dem, &sf.s, ff->f, &o, &r);
    free(buf);
    if (st == GF_OK && disp_path) {
        pm.disp.pair_r2 = particle_mix_pair_r2(&pm);
        int bad = pm.failed;
        if (bad) fprintf(stderr, "%s: out of memory for the grains' dispersion\n", sf.s.name);
        else if ((bad = dispersion_write(disp_path, &pm.disp, err, sizeof err) ||
                        particle_mix_write_curve(&pm, curve_path, err, sizeof err)))
            fprintf(stderr, "%s\n", err);
        if (bad) { particle_mix_free(&pm); fields_file_free(ff); return -1; }
    }
    particle_mix_free(&pm);
    if (st != GF_OK) {
        fprintf(stderr, "%s: seed %" PRIu64 " stopped: %s (%s)\n", sf.s.name, seed, gf_status_str(st),
                gf_status_describe(st));
        fields_file_free(ff);
        return -1;
    }
    realization rec = { seed, sf.s.cycles, r.samples, fields_phi_max(ff->f) };
    ff->real = malloc(sizeof rec);
    if (!ff->real) { fields_file_free(ff); fprintf(stderr, "out of memory\n"); return -1; }
    ff->real[0] = rec;
    ff->nreal = 1;
    if (fields_file_write(path, ff, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        fields_file_free(ff);
        return -1;
    }
    cost->step_s = r.wall_s - r.fields_s;
    cost->fields_s = r.fields_s;
    return 0;
}

void realization_path(const char *dir, uint64_t seed, char *out, size_t n)
{
    snprintf(out, n, "%s/realizations/seed_%" PRIu64 ".gff", dir, seed);
}

void realization_beside(const char *gff, const char *suffix, char *out, size_t n)
{
    const size_t L = strlen(gff);
    snprintf(out, n, "%.*s_%s", (int)(L > 4 ? L - 4 : L), gff, suffix);
}

int realizations_merge(const char *const *gff, int n, fields_file *ff, dispersion *d, char *err, size_t errlen)
{
    memset(ff, 0, sizeof *ff);
    if (d) memset(d, 0, sizeof *d);
    int rc = 0;
    for (int r = 0; r < n && !rc; ++r) {
        fields_file f1;
        if (r == 0) rc = fields_file_read(gff[0], ff, err, errlen);
        else if (!(rc = fields_file_read(gff[r], &f1, err, errlen))) {
            rc = fields_file_merge(ff, gff[0], &f1, gff[r], 0, err, errlen);
            fields_file_free(&f1);
        }
        if (rc || !d) continue;
        char path[1300];
        realization_beside(gff[r], "dispersion.csv", path, sizeof path);
        dispersion d1;
        if ((rc = dispersion_read(path, &d1, err, errlen))) continue;
        if (!d->sums[0][0] && dispersion_new(d, d1.nx, d1.ny, d1.cx, d1.cy, d1.period)) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        } else if (dispersion_add(d, &d1)) {
            snprintf(err, errlen, "%s: another grid or period than %s's", path, gff[0]);
            rc = -1;
        }
        dispersion_free(&d1);
    }
    if (!rc) return 0;
    fields_file_free(ff);
    if (d) dispersion_free(d);
    return -1;
}

/* dir/particle_mixing.csv: the mean of the realizations' grains' curves.
 * 1 when one has none (nothing written), 0, -1 with err. */
static int mean_curves(const char *const *gff, int n, const char *dir, char *err, size_t errlen)
{
    double *sum = NULL;
    long m = -1;
    for (int r = 0; r < n; ++r) {
        char path[1300];
        realization_beside(gff[r], "particle_mixing.csv", path, sizeof path);
        if (access(path, F_OK) != 0) { free(sum); return 1; }
        double *l = NULL;
        const long c = particle_mix_read_curve(path, &l);
        if (c <= 0) {
            free(l); free(sum);
            snprintf(err, errlen, "%s: no Lacey indices; accepted: cycle,lacey_lr,lacey_tb lines", path);
            return -1;
        }
        if (m < 0 || c < m) m = c;   /* the cycles every realization has */
        if (!sum && !(sum = calloc(2 * (size_t)m, sizeof(double)))) {
            free(l);
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        for (long q = 0; q < 2 * m; ++q) sum[q] += l[q];
        free(l);
    }
    char path[1200], tmp[1300];
    snprintf(path, sizeof path, "%s/particle_mixing.csv", dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) { free(sum); return -1; }
    fprintf(fp, "cycle,lacey_lr,lacey_tb\n");
    for (long c = 0; c < m; ++c) fprintf(fp, "%ld,%.6f,%.6f\n", c, sum[2 * c] / n, sum[2 * c + 1] / n);
    const int rc = file_commit(fp, tmp, path, err, errlen);
    free(sum);
    return rc;
}

/* dir/dispersion.csv: the realizations' dispersions summed (by groups when
 * nfirst splits them). 1 when one has none, 0, -1 with err. */
static int sum_dispersions(const char *const *gff, int n, int nfirst, const char *dir, char *err, size_t errlen)
{
    dispersion tot;
    memset(&tot, 0, sizeof tot);
    const int groups = nfirst >= 1 && nfirst < n;
    int rc = 0;
    for (int r = 0; r < n && !rc; ++r) {
        char path[1300];
        realization_beside(gff[r], "dispersion.csv", path, sizeof path);
        if (access(path, F_OK) != 0) { rc = 1; break; }
        dispersion d1;
        if (dispersion_read(path, &d1, err, errlen)) { rc = -1; break; }
        if (!tot.sums[0][0] && dispersion_new(&tot, d1.nx, d1.ny, d1.cx, d1.cy, d1.period)) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        } else if (groups ? dispersion_add_half(&tot, &d1, r >= nfirst) : dispersion_add(&tot, &d1)) {
            snprintf(err, errlen, "%s: another grid or period than %s's", path, gff[0]);
            rc = -1;
        }
        dispersion_free(&d1);
    }
    char path[1200];
    snprintf(path, sizeof path, "%s/dispersion.csv", dir);
    if (!rc && dispersion_write(path, &tot, err, errlen)) rc = -1;
    dispersion_free(&tot);
    return rc;
}

int realizations_beside(const char *const *gff, int n, int nfirst, int dispersion, const char *dir, char *err,
                        size_t errlen)
{
    if (n < 1) { snprintf(err, errlen, "no realizations"); return -1; }
    char path[1200];
    snprintf(path, sizeof path, "%s/fields-first.gff", dir);
    if (nfirst >= 1 && nfirst < n) {
        fields_file first;
        if (realizations_merge(gff, nfirst, &first, NULL, err, errlen)) return -1;
        const int bad = fields_file_write(path, &first, err, errlen);
        fields_file_free(&first);
        if (bad) return -1;
    } else if (remove(path) != 0 && access(path, F_OK) == 0) {   /* a stale one of an earlier ensemble */
        snprintf(err, errlen, "%s: cannot remove the first half of an earlier set of realizations", path);
        return -1;
    }
    const int rc = dispersion ? sum_dispersions(gff, n, nfirst, dir, err, errlen) : 0;
    if (rc) return rc;
    return mean_curves(gff, n, dir, err, errlen);
}
