/*
 * Hydrodynamic stepper: the state set by the caller, and the copy of the
 * state at the start of a call that a failed call puts back.
 */
#include "hydro_internal.h"

/* Keeps the state for gf__hydro_restore(); 0 when a density or velocity (ghosts
 * included) is not finite. */
int gf__hydro_save(gf_hydro *h)
{
    const size_t b = sizeof(float) * h->N;
    int ok = gf_copy_finite(h->b_rho, h->rho, h->N);
    ok &= gf_copy_finite(h->b_vx, h->vx, h->N);
    ok &= gf_copy_finite(h->b_vz, h->vz, h->N);
    memcpy(h->b_lo, h->lo, b);
    h->b_t = h->t; h->b_steps = h->steps; h->b_rounding = h->rounding; h->b_dt_ramp = h->dt_ramp;
    return ok;
}

void gf__hydro_restore(gf_hydro *h)
{
    const size_t b = sizeof(float) * h->N;
    h->ss_s = 0;
    memcpy(h->rho, h->b_rho, b);
    memcpy(h->vx, h->b_vx, b);
    memcpy(h->vz, h->b_vz, b);
    memcpy(h->lo, h->b_lo, b);
    h->t = h->b_t; h->steps = h->b_steps; h->rounding = h->b_rounding; h->dt_ramp = h->b_dt_ramp;
    (void)gf__hydro_prepare(h);
}

gf_status gf_hydro_set_density(gf_hydro *h, const float *rho)
{
    if (!h || !rho) return GF_ERR_ARG;
    const size_t n = (size_t)h->nx * (size_t)h->nz;
    for (size_t j = 0; j < n; ++j) {
        if (!(fabsf(rho[j]) <= FLT_MAX)) return GF_ERR_NANINF;
        if (rho[j] < 0.0f) return GF_ERR_ARG;
    }
    (void)gf__hydro_save(h);
    h->ss_s = 0;
    for (int k = 0; k < h->nz; ++k) memcpy(h->rho + AT(h, 0, k), rho + (size_t)k * h->nx, sizeof(float) * h->nx);
    memset(h->lo, 0, sizeof(float) * h->N);
    h->rounding = 0.0;
    h->dt_ramp = 0.0;
    gf_status st = gf__hydro_prepare(h);
    if (st != GF_OK) gf__hydro_restore(h);
    return st;
}

gf_status gf_hydro_set_velocity(gf_hydro *h, const float *vx, const float *vz)
{
    if (!h) return GF_ERR_ARG;
    const int nx = h->nx, nz = h->nz;
    const size_t nvx = (size_t)(nx + 1) * nz, nvz = (size_t)nx * (nz + 1);
    for (size_t j = 0; vx && j < nvx; ++j)
        if (!(fabsf(vx[j]) <= FLT_MAX)) return GF_ERR_NANINF;
    for (size_t j = 0; vz && j < nvz; ++j)
        if (!(fabsf(vz[j]) <= FLT_MAX)) return GF_ERR_NANINF;
    /* finite values can still overflow the stability bounds (|v| near
     * FLT_MAX): then the old state comes back */
    (void)gf__hydro_save(h);
    h->ss_s = 0;
    if (vx)
        for (int k = 0; k < nz; ++k) memcpy(h->vx + AT(h, 0, k), vx + (size_t)k * (nx + 1), sizeof(float) * (nx + 1));
    if (vz)
        for (int k = 0; k <= nz; ++k) memcpy(h->vz + AT(h, 0, k), vz + (size_t)k * nx, sizeof(float) * nx);
    gf__hydro_ghost_vel(h, h->vx, h->vz);
    h->dt_ramp = 0.0;
    gf_status st = gf__hydro_prepare(h);
    if (st != GF_OK) gf__hydro_restore(h);
    return st;
}
