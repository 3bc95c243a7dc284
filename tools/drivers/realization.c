/* One realization of a scene's fields (see realization.h). */
#include "realization.h"
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "solver_run.h"
#include "particle_mix.h"

int realization_fields(const scene_file *sf0, uint64_t seed, const char *path, int grains, int resume,
                       int samples_per_frame, fields_file *ff, realization_cost *cost)
{
    /* the grains' own mixing beside path: X.gff -> X_dispersion.csv, X_particle_mixing.csv */
    char disp_buf[1200], curve_path[1200];
    const char *disp_path = NULL;
    const size_t L = strlen(path);
    if (grains && L > 4 && !strcmp(path + L - 4, ".gff")) {
        snprintf(disp_buf, sizeof disp_buf, "%.*s_dispersion.csv", (int)(L - 4), path);
        snprintf(curve_path, sizeof curve_path, "%.*s_particle_mixing.csv", (int)(L - 4), path);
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
