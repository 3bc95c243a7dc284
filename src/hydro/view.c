/*
 * Hydrodynamic stepper: views and read-outs of the state, and its
 * statistics.
 */
#include "hydro_internal.h"

gf_hydro_view gf_hydro_get_view(const gf_hydro *h)
{
    gf_hydro_view v;
    size_t o = AT(h, 0, 0);
    v.nx = h->nx; v.nz = h->nz; v.stride = h->P;
    v.dx = h->dx; v.dz = h->dz; v.t = h->t;
    v.rho = h->rho + o; v.vx_face = h->vx + o; v.vz_face = h->vz + o;
    v.p = h->p + o; v.eta = h->eta + o;
    return v;
}

void gf_hydro_cell_velocity(const gf_hydro *h, int ix, int iz, double *vx, double *vz)
{
    if (ix < 0 || ix >= h->nx || iz < 0 || iz >= h->nz) {
        if (vx) *vx = 0.0;
        if (vz) *vz = 0.0;
        return;
    }
    size_t c = AT(h, ix, iz);
    if (vx) *vx = 0.5 * ((double)h->vx[c] + (double)h->vx[c + 1]);
    if (vz) *vz = 0.5 * ((double)h->vz[c] + (double)h->vz[c + h->P]);
}

void gf_hydro_copy_density(const gf_hydro *h, float *out)
{
    for (int k = 0; k < h->nz; ++k) memcpy(out + (size_t)k * h->nx, h->rho + AT(h, 0, k), sizeof(float) * h->nx);
}

gf_hydro_stats gf_hydro_get_stats(const gf_hydro *h)
{
    gf_hydro_stats s;
    double m = 0.0;
    for (int k = 0; k < h->nz; ++k)
        for (int i = 0; i < h->nx; ++i) m += (double)h->rho[AT(h, i, k)] + (double)h->lo[AT(h, i, k)];
    const double cell = h->c.rho_s * h->dx * h->dz;
    s.steps = h->steps;
    s.substeps_last = h->substeps_last;
    s.dt_last = h->dt_last;
    s.t = h->t;
    s.clamped_rho = h->clamp_rho_last;
    s.clamped_eta = h->clamp_eta_last;
    s.empty = h->n_empty;
    s.mass = m * cell;
    s.mass_rounding = h->rounding * cell;
    s.top_rho = h->top_rho;
    s.rkl_stages = h->stages_last;
    s.rhs_evals = h->rhs_evals;
    s.rhs_evals_last = h->rhs_evals_last;
    return s;
}
