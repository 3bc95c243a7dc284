/*
 * Hydrodynamic stepper: the ghost factor of each wall type and the ghost
 * values around the cells and the velocities (see the Walls paragraph of
 * hydro_internal.h).
 */
#include "hydro_internal.h"

/* ---------------------------------------------------------------- ghosts */

float gf__hydro_ghost_factor(gf_hydro_wall w, double slip, double h)
{
    if (w == GF_HYDRO_NOSLIP) return -1.0f;
    if (w == GF_HYDRO_FREESLIP) return 1.0f;
    return (float)((2.0 * slip - h) / (2.0 * slip + h));
}

/* cell ghosts: copy of the interior neighbour, or of the far side (periodic x) */
void gf__hydro_ghost_cells(const gf_hydro *h, float *a)
{
    const int nx = h->nx, nz = h->nz;
    for (int k = 0; k < nz; ++k) {
        float *r = a + AT(h, 0, k);
        if (h->c.periodic_x) { r[-1] = r[nx - 1]; r[nx] = r[0]; }
        else { r[-1] = r[0]; r[nx] = r[nx - 1]; }
    }
    memcpy(a + AT(h, -1, -1), a + AT(h, -1, 0), sizeof(float) * (size_t)(nx + 2));
    memcpy(a + AT(h, -1, nz), a + AT(h, -1, nz - 1), sizeof(float) * (size_t)(nx + 2));
}

void gf__hydro_ghost_vel(const gf_hydro *h, float *vx, float *vz)
{
    const int nx = h->nx, nz = h->nz;
    const float af = h->alpha[GF_HYDRO_FLOOR], at = h->alpha[GF_HYDRO_LID];
    const float al = h->alpha[GF_HYDRO_LEFT], ar = h->alpha[GF_HYDRO_RIGHT];
    for (int k = 0; k < nz; ++k) {
        float *r = vx + AT(h, 0, k);
        if (h->c.periodic_x) { r[nx] = r[0]; r[-1] = r[nx - 1]; r[nx + 1] = r[1]; }
        else { r[0] = 0.0f; r[nx] = 0.0f; r[-1] = 0.0f; r[nx + 1] = 0.0f; }
    }
    float *lo = vx + AT(h, -1, -1), *b0 = vx + AT(h, -1, 0);
    float *hi = vx + AT(h, -1, nz), *b1 = vx + AT(h, -1, nz - 1);
    const float uf = (1.0f - af) * h->wall_u[GF_HYDRO_FLOOR], ut = (1.0f - at) * h->wall_u[GF_HYDRO_LID];
    for (int i = 0; i < nx + 3; ++i) { lo[i] = af * b0[i] + uf; hi[i] = at * b1[i] + ut; }
    float *f0 = vz + AT(h, 0, 0), *f1 = vz + AT(h, 0, nz);
    for (int i = 0; i < nx; ++i) { f0[i] = 0.0f; f1[i] = 0.0f; }
    for (int k = 0; k <= nz; ++k) {
        float *r = vz + AT(h, 0, k);
        if (h->c.periodic_x) { r[-1] = r[nx - 1]; r[nx] = r[0]; }
        else {
            r[-1] = al * r[0] + (1.0f - al) * h->wall_u[GF_HYDRO_LEFT];
            r[nx] = ar * r[nx - 1] + (1.0f - ar) * h->wall_u[GF_HYDRO_RIGHT];
        }
    }
}
