/*
 * granflow hydro SCENE.ini: the continuum model of [hydro] on the scene's
 * grid, settled (drive off) for run.settle_time, then driven for run.cycles
 * periods. Every tick of the driven phase adds the model's state to a field
 * accumulator on the particle run's grid, so the outputs (fields.csv, VTK,
 * PNG, summary.json) are formed as a particle run's and --compare DIR reads
 * a particle run's fields.gff side by side.
 *
 * Stress written to the fields (compression positive, s = -sigma):
 *   s_xx = p - eta (2 dvx/dx - (2/3) div v) - zeta div v, likewise s_zz,
 *   s_xz = -eta (dvx/dz + dvz/dx), gradients by central differences of the
 *   cell-centred velocity (one-sided at the edges); T = 0.
 * Frame of a tick: the phase of its end time since driving began.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "commands.h"
#include "fields_compare.h"
#include "fields_io.h"
#include "fileutil.h"
#include "solver_run.h"

int write_run_outputs(const char *dir, const fields_file *ff, const char *run_json, char *err, size_t errlen);


/* the state as cell fields for the accumulator */
static void cell_fields(const gf_hydro *m, const gf_hydro_config *c, float *phi, float *vx, float *vz, float *sxx,
                        float *sxy, float *syy)
{
    gf_hydro_view v = gf_hydro_get_view(m);
    const int nx = v.nx, nz = v.nz;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            double a, b;
            gf_hydro_cell_velocity(m, i, k, &a, &b);
            phi[k * nx + i] = v.rho[k * v.stride + i];
            vx[k * nx + i] = (float)a;
            vz[k * nx + i] = (float)b;
        }
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            const size_t q = (size_t)k * nx + i;
            double dvxdx = (v.vx_face[k * v.stride + i + 1] - v.vx_face[k * v.stride + i]) / v.dx;
            double dvzdz = (v.vz_face[(k + 1) * v.stride + i] - v.vz_face[k * v.stride + i]) / v.dz;
            int il = i > 0 ? i - 1 : i, ir = i + 1 < nx ? i + 1 : i, kd = k > 0 ? k - 1 : k, ku = k + 1 < nz ? k + 1 : k;
            double dvzdx = (vz[k * nx + ir] - vz[k * nx + il]) / ((ir - il) * v.dx);
            double dvxdz = (vx[ku * nx + i] - vx[kd * nx + i]) / ((ku - kd) * v.dz);
            double eta = v.eta[k * v.stride + i], div = dvxdx + dvzdz;
            double zeta = c->eta0 > 0.0 ? eta * c->zeta0 / c->eta0 : 0.0;
            double p = v.p[k * v.stride + i];
            sxx[q] = (float)(p - eta * (2.0 * dvxdx - 2.0 / 3.0 * div) - zeta * div);
            syy[q] = (float)(p - eta * (2.0 * dvzdz - 2.0 / 3.0 * div) - zeta * div);
            sxy[q] = (float)(-eta * (dvxdz + dvzdx));
        }
}

typedef struct hydro_args {
    const char *scene, *out, *compare;
    char *sets[64];
    int nsets, quiet;
} hydro_args;

static int parse(hydro_args *a, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    for (int i = 0; i < argc; ++i) {
        const char *s = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(s, "--set") && more) {
            if (a->nsets == 64) { fprintf(stderr, "granflow hydro: more than 64 --set options\n"); return -1; }
            a->sets[a->nsets++] = argv[++i];
        } else if (!strcmp(s, "--out") && more) a->out = argv[++i];
        else if (!strcmp(s, "--compare") && more) a->compare = argv[++i];
        else if (!strcmp(s, "--quiet")) a->quiet = 1;
        else if (s[0] == '-') {
            fprintf(stderr, "granflow hydro: unknown option '%s' (or it lacks its value); accepted: --set section.key=value, "
                    "--out DIR, --compare DIR, --quiet\n", s);
            return -1;
        } else if (!a->scene) a->scene = s;
        else { fprintf(stderr, "granflow hydro: a second scene '%s'; accepted: one SCENE.ini\n", s); return -1; }
    }
    if (!a->scene) { fprintf(stderr, "granflow hydro: no scene given; usage: granflow hydro SCENE.ini [options]\n"); return -1; }
    return 0;
}

int cmd_hydro(int argc, char **argv)
{
    hydro_args a;
    char err[2048];
    if (parse(&a, argc, argv)) return 2;
    scene_file sf;
    if (scene_load_hydro(&sf, a.scene, a.sets, a.nsets, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        scene_free(&sf);
        return 2;
    }
    if (!sf.hydro.present) {
        fprintf(stderr, "%s: no [hydro] section; accepted: a scene with the model's keys (granflow calibrate writes one)\n",
                a.scene);
        scene_free(&sf);
        return 2;
    }
    const gf_scene *s = &sf.s;
    gf_hydro_config cs = hydro_config(&sf, 0), cd = hydro_config(&sf, 1);
    const char *bad = NULL;
    if (gf_hydro_check(&cd, &bad) != GF_OK) {
        fprintf(stderr, "%s: the model's configuration is out of range at '%s' (from [hydro], [grid] cell, [container] "
                "and [drive]); see SCENES.md for the accepted values\n", a.scene, bad ? bad : "?");
        scene_free(&sf);
        return 2;
    }
    size_t hb = gf_hydro_bytes(&cd);
    void *b1 = malloc(hb), *b2 = malloc(hb);
    gf_hydro *hs = NULL, *hd = NULL;
    if (!b1 || !b2 || gf_hydro_init(&hs, &cs, b1, hb) != GF_OK || gf_hydro_init(&hd, &cd, b2, hb) != GF_OK) {
        fprintf(stderr, "%s: cannot set up the model (%zu bytes)\n", a.scene, hb);
        free(b1); free(b2); scene_free(&sf);
        return 2;
    }
    const int nx = cd.nx, nz = cd.nz;
    const size_t nc = (size_t)nx * nz;
    float *arr = malloc(sizeof(float) * nc * 6);
    if (!arr) { fprintf(stderr, "out of memory\n"); free(b1); free(b2); scene_free(&sf); return 2; }
    float *phi = arr, *vx = arr + nc, *vz = arr + 2 * nc, *sxx = arr + 3 * nc, *sxy = arr + 4 * nc, *syy = arr + 5 * nc;
    const hydro_keys *h = &sf.hydro;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i)
            phi[k * nx + i] = (k + 0.5) * (cd.height / nz) < h->fill_height ? (float)h->fill_phi : (float)h->rho_floor;
    gf_hydro_set_density(hs, phi);

    /* the accumulator on the model's grid: the scene with its domain as the
     * container's height (so the scene.ini of the outputs shows a height
     * where the particle run has an open top) */
    scene_file gsf = sf;
    gsf.s.height = s->height > 0.0 ? s->height : cd.height;
    fields_file ff;
    memset(&ff, 0, sizeof ff);
    int rc = 0;
    if (fields_file_new(&ff, &gsf, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 2; goto done; }
    gf_fields_dims fk = gf_fields_get_dims(ff.f);
    if (fk.nx != nx || fk.ny != nz) {
        fprintf(stderr, "%s: the model's grid (%d x %d from [grid] cell and hydro.domain_height = %g) differs from the "
                "fields grid (%d x %d); accepted: a cell that divides the container's width\n", a.scene, nx, nz,
                h->domain_height, fk.nx, fk.ny);
        rc = 2;
        goto done;
    }
    const double tick = h->tick > 0.0 ? h->tick : s->period / (5.0 * s->frames_per_cycle);
    const long settle_ticks = (long)ceil(s->settle_time / tick - 1e-9);
    const long per_cycle = (long)floor(s->period / tick + 0.5), total = per_cycle * s->cycles;
    double t0 = now_seconds(), last = t0, t_settle = 0.0;
    gf_status st = GF_OK;
    long done_ticks = 0, max_sub = 0, clamped_rho = 0, clamped_eta = 0, samples = 0;
    for (long q = 0; q < settle_ticks && st == GF_OK; ++q) st = gf_hydro_advance(hs, tick, h->max_substeps);
    gf_hydro_stats ss = gf_hydro_get_stats(hs);
    if (st == GF_OK) {
        gf_hydro_view v = gf_hydro_get_view(hs);
        float *fx = malloc(sizeof(float) * (size_t)(nx + 1) * nz), *fz = malloc(sizeof(float) * (size_t)nx * (nz + 1));
        if (!fx || !fz) { free(fx); free(fz); rc = 2; goto done; }
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i <= nx; ++i) fx[k * (nx + 1) + i] = v.vx_face[k * v.stride + i];
        for (int k = 0; k <= nz; ++k)
            for (int i = 0; i < nx; ++i) fz[k * nx + i] = v.vz_face[k * v.stride + i];
        gf_hydro_copy_density(hs, phi);
        gf_hydro_set_density(hd, phi);
        gf_hydro_set_velocity(hd, fx, fz);
        free(fx); free(fz);
    }
    t_settle = now_seconds() - t0;
    const double mass0 = gf_hydro_get_stats(hd).mass;
    double t_model = 0.0;
    while (st == GF_OK && done_ticks < total) {
        double ta = now_seconds();
        st = gf_hydro_advance(hd, tick, h->max_substeps);
        t_model += now_seconds() - ta;
        if (st != GF_OK) break;
        done_ticks++;
        gf_hydro_stats hs2 = gf_hydro_get_stats(hd);
        if (hs2.substeps_last > max_sub) max_sub = hs2.substeps_last;
        if (hs2.clamped_rho > clamped_rho) clamped_rho = hs2.clamped_rho;
        if (hs2.clamped_eta > clamped_eta) clamped_eta = hs2.clamped_eta;
        double ph = fmod(done_ticks * tick / s->period, 1.0);
        int frame = (int)floor(ph * s->frames_per_cycle);
        if (frame >= s->frames_per_cycle) frame = s->frames_per_cycle - 1;
        cell_fields(hd, &cd, phi, vx, vz, sxx, sxy, syy);
        if (gf_fields_add_cells(ff.f, frame, cd.rho_s, phi, vx, vz, sxx, sxy, syy) == GF_OK) samples++;
        double t = now_seconds();
        if (!a.quiet && t - last > 1.0) {
            fprintf(stderr, "\r%s (hydro): cycle %ld/%d, %.0f s left   ", s->name, done_ticks / per_cycle, s->cycles,
                    (t - t0) / done_ticks * (total - done_ticks));
            last = t;
        }
    }
    double wall = now_seconds() - t0;
    if (!a.quiet && wall > 1.0) fprintf(stderr, "\n");
    gf_hydro_stats hst = gf_hydro_get_stats(hd);
    if (st != GF_OK)
        fprintf(stderr, "%s: the model stopped at t = %g (%s: %s)%s\n", a.scene, hst.t, gf_status_str(st),
                gf_status_describe(st), st == GF_ERR_BUDGET ? "; accepted: a larger hydro.max_substeps, a smaller "
                "hydro.tick, or hydro.scheme = rkl2" : "");
    static char json[1 << 17];
    int n = snprintf(json, sizeof json,
             "\"scene\":\"%s\",\"model\":\"hydro\",\"nx\":%d,\"nz\":%d,\"bytes\":%zu,\"tick\":%.6g,\"ticks\":%ld,"
             "\"wall_s\":%.4f,\"settle_s\":%.4f,\"model_s_per_cycle\":%.5g,\"max_substeps_per_tick\":%ld,"
             "\"substeps\":%ld,\"rhs_evals\":%ld,\"scheme\":\"%s\",\"clamped_rho_max\":%ld,\"clamped_eta_max\":%ld,"
             "\"mass_drift\":%.3g,\"settle_substeps\":%ld,\"samples\":%ld,\"status\":\"%s\"",
             s->name, nx, nz, hb, tick, done_ticks, wall, t_settle, s->cycles ? t_model / s->cycles : 0.0, max_sub,
             hst.steps, hst.rhs_evals, cd.viscous_scheme == GF_HYDRO_RKL2 ? "rkl2" : "plain", clamped_rho, clamped_eta,
             mass0 > 0 ? hst.mass / mass0 - 1.0 : 0.0, ss.steps, samples, st == GF_OK ? "ok" : gf_status_str(st));
    if (st != GF_OK) rc = 1;
    if (a.compare && samples > 0) {
        char path[1100];
        fields_gff_path(a.compare, path, sizeof path);
        fields_file ref;
        if (fields_file_read(path, &ref, err, sizeof err)) { fprintf(stderr, "granflow hydro: --compare: %s\n", err); rc = 1; }
        else {
            char *buf = NULL;
            size_t blen = 0;
            FILE *mf = open_memstream(&buf, &blen);
            if (a.out && file_mkdirs(a.out, err, sizeof err)) fprintf(stderr, "%s\n", err);
            if (mf && fields_compare(ff.f, ref.f, mf, a.out, err, sizeof err) == 0) {
                fclose(mf);
                if (n < (int)sizeof json) n += snprintf(json + n, sizeof json - (size_t)n, ",\"compare\":%s", buf);
            } else {
                if (mf) fclose(mf);
                fprintf(stderr, "granflow hydro: --compare %s: %s\n", path, err);
                rc = 1;
            }
            free(buf);
            fields_file_free(&ref);
        }
    }
    if (a.out) {
        if (file_mkdirs(a.out, err, sizeof err) || write_run_outputs(a.out, &ff, json, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            rc = 1;
        }
    }
    printf("{%s}\n", json);
done:
    fields_file_free(&ff);
    free(arr);
    free(b1);
    free(b2);
    scene_free(&sf);
    return rc;
}
