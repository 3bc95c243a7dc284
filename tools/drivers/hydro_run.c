/*
 * The continuum model's run (granflow hydro, granflow report): settle the
 * [hydro] model with the drive off, hand its state to a driven stepper and
 * add every tick's state to an accumulator on the particle run's grid.
 *
 * Stress written to the fields (compression positive, s = -sigma):
 *   s_xx = p - eta (2 dvx/dx - (2/3) div v) - zeta div v, likewise s_zz,
 *   s_xz = -eta (dvx/dz + dvz/dx), gradients by central differences of the
 *   cell-centred velocity (one-sided at the edges); T = 0.
 * Frame of a tick: the phase of its end time since driving began.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hydro_config.h"
#include "solver_run.h"
#include "hydro_run.h"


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

int hydro_run(const scene_file *sf, int quiet, int skip_cycles, fields_file *ff, hydro_run_result *r, char *err,
              size_t errlen)
{
    memset(r, 0, sizeof *r);
    memset(ff, 0, sizeof *ff);
    const gf_scene *s = &sf->s;
    const hydro_keys *h = &sf->hydro;
    gf_hydro_config cs = hydro_config(sf, 0), cd = hydro_config(sf, 1);
    gf_fault bad;
    if (gf_hydro_check(&cd, &bad) != GF_OK) {
        snprintf(err, errlen, "%s: the model's configuration is out of range at '%s' (from [hydro], [grid] cell, "
                 "[container] and [drive]); accepted: %s", s->name, bad.key ? bad.key : "?",
                 bad.accepted ? bad.accepted : "see tools/README.md, \"Scene files\"");
        return -1;
    }
    const size_t hb = gf_hydro_bytes(&cd);
    const int nx = cd.nx, nz = cd.nz;
    const size_t nc = (size_t)nx * nz;
    void *b1 = malloc(hb), *b2 = malloc(hb);
    float *arr = malloc(sizeof(float) * nc * 6);
    float *fx = malloc(sizeof(float) * (size_t)(nx + 1) * nz), *fz = malloc(sizeof(float) * (size_t)nx * (nz + 1));
    gf_hydro *hs = NULL, *hd = NULL;
    int rc = -1;
    if (!b1 || !b2 || !arr || !fx || !fz || gf_hydro_init(&hs, &cs, b1, hb) != GF_OK ||
        gf_hydro_init(&hd, &cd, b2, hb) != GF_OK) {
        snprintf(err, errlen, "%s: cannot set up the model (%zu bytes)", s->name, hb);
        goto done;
    }
    float *phi = arr, *vx = arr + nc, *vz = arr + 2 * nc, *sxx = arr + 3 * nc, *sxy = arr + 4 * nc, *syy = arr + 5 * nc;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i)
            phi[k * nx + i] = (k + 0.5) * (cd.height / nz) < h->fill_height ? (float)h->fill_phi : (float)h->rho_floor;
    gf_hydro_set_density(hs, phi);

    /* the accumulator on the model's grid: the scene with its domain as the
     * container's height (so the scene.ini of the outputs shows a height
     * where the particle run has an open top) */
    scene_file gsf = *sf;
    gsf.s.height = s->height > 0.0 ? s->height : cd.height;
    if (fields_file_new(ff, &gsf, err, errlen)) goto done;
    gf_fields_dims fk = gf_fields_get_dims(ff->f);
    if (fk.nx != nx || fk.ny != nz) {
        snprintf(err, errlen, "%s: the model's grid (%d x %d from [grid] cell and hydro.domain_height = %g) differs "
                 "from the fields grid (%d x %d); accepted: a cell that divides the container's width", s->name, nx, nz,
                 h->domain_height, fk.nx, fk.ny);
        goto done;
    }
    r->bytes = hb; r->nx = nx; r->nz = nz; r->rkl2 = cd.viscous_scheme == GF_HYDRO_RKL2;
    const double tick = h->tick > 0.0 ? h->tick : s->period / (5.0 * s->frames_per_cycle);
    const long settle_ticks = (long)ceil(s->settle_time / tick - 1e-9);
    const long per_cycle = (long)floor(s->period / tick + 0.5), total = per_cycle * (s->cycles + skip_cycles);
    r->tick = tick;
    r->per_cycle = per_cycle;
    double t0 = now_seconds(), last = t0;
    gf_status st = GF_OK;
    for (long q = 0; q < settle_ticks && st == GF_OK; ++q) st = gf_hydro_advance(hs, tick, h->max_substeps);
    r->settle_steps = gf_hydro_get_stats(hs).steps;
    if (st == GF_OK) {
        gf_hydro_view v = gf_hydro_get_view(hs);
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i <= nx; ++i) fx[k * (nx + 1) + i] = v.vx_face[k * v.stride + i];
        for (int k = 0; k <= nz; ++k)
            for (int i = 0; i < nx; ++i) fz[k * nx + i] = v.vz_face[k * v.stride + i];
        gf_hydro_copy_density(hs, phi);
        gf_hydro_set_density(hd, phi);
        gf_hydro_set_velocity(hd, fx, fz);
    }
    r->settle_s = now_seconds() - t0;
    const double mass0 = gf_hydro_get_stats(hd).mass;
    while (st == GF_OK && r->ticks < total) {
        double ta = now_seconds();
        st = gf_hydro_advance(hd, tick, h->max_substeps);
        r->model_s += now_seconds() - ta;
        if (st != GF_OK) break;
        r->ticks++;
        gf_hydro_stats hs2 = gf_hydro_get_stats(hd);
        if (hs2.substeps_last > r->max_sub) r->max_sub = hs2.substeps_last;
        if (hs2.clamped_rho > r->clamped_rho) r->clamped_rho = hs2.clamped_rho;
        if (hs2.clamped_eta > r->clamped_eta) r->clamped_eta = hs2.clamped_eta;
        double ph = fmod(r->ticks * tick / s->period, 1.0);
        int frame = (int)floor(ph * s->frames_per_cycle);
        if (frame >= s->frames_per_cycle) frame = s->frames_per_cycle - 1;
        if (r->ticks <= (long)skip_cycles * per_cycle) continue;
        cell_fields(hd, &cd, phi, vx, vz, sxx, sxy, syy);
        if (gf_fields_add_cells(ff->f, frame, &(gf_fields_cells_desc){ .rho_s = cd.rho_s, .phi = phi, .vx = vx,
                .vz = vz, .sxx = sxx, .sxy = sxy, .syy = syy }) == GF_OK) r->samples++;
        double t = now_seconds();
        if (!quiet && t - last > 1.0) {
            fprintf(stderr, "\r%s (hydro): cycle %ld/%d, %.0f s left   ", s->name, r->ticks / per_cycle, s->cycles,
                    (t - t0) / r->ticks * (total - r->ticks));
            last = t;
        }
    }
    r->wall_s = now_seconds() - t0;
    if (!quiet && r->wall_s > 1.0) fprintf(stderr, "\n");
    r->last = gf_hydro_get_stats(hd);
    r->status = st;
    r->mass_drift = mass0 > 0 ? r->last.mass / mass0 - 1.0 : 0.0;
    rc = 0;
done:
    if (rc) fields_file_free(ff);
    free(arr); free(fx); free(fz); free(b1); free(b2);
    return rc;
}
