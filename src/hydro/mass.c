/*
 * Hydrodynamic stepper: the mass update (see the Mass paragraph of
 * hydro_internal.h).
 */
#include "hydro_internal.h"

/* Donor-cell mass update with the present velocities. */
void gf__hydro_mass_update(gf_hydro *h, double dt)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float ax = (float)(dt / h->dx), az = (float)(dt / h->dz);
    float *rho = h->rho, *fx = h->sxx, *fz = h->szz;
    const float *vx = h->vx, *vz = h->vz;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            float u = vx[c];
            fx[c] = ax * u * (u > 0.0f ? rho[c - 1] : rho[c]);
        }
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float w = vz[c];
            fz[c] = az * w * (w > 0.0f ? rho[c - P] : rho[c]);
        }
    /* compensated: lo carries what the float addition lost (Fast2Sum, exact
     * while |y| <= rho), so increments below half an ulp of rho still add up
     * over many small steps instead of being rounded away for ever */
    float *lo = h->lo;
    double rnd = 0.0;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float old = rho[c], olo = lo[c];
            float y = ((fx[c] - fx[c + 1]) + (fz[c] - fz[c + P])) + olo;
            float nw = old + y;
            float nlo = y - (nw - old);
            rho[c] = nw;
            lo[c] = nlo;
            rnd += (((double)nw - (double)old) + ((double)nlo - (double)olo)) -
                   (((double)fx[c] - (double)fx[c + 1]) + ((double)fz[c] - (double)fz[c + P]));
        }
    h->rounding += rnd;
}
