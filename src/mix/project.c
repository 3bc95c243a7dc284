/*
 * Mixer: the period-mean mass flux of the frames, its divergence and the
 * projection that takes the divergence off (gf_mix_build_finish with
 * desc.project).
 */
#include "mix_internal.h"

/* ---- mass-consistent mean flow ------------------------------------------ */

/* Period-mean mass flux through every face (fu: x-faces as u, fv: y-faces
 * as v, plain (nx + 1) x ny and nx x (ny + 1) arrays) and the face
 * densities (ru, rv), from the face velocities and the cells' densities. */
/* Adds frame k's mass flux and face densities to fu, fv, ru, rv. */
void gf__mix_flux_frame(const gf_mixer *m, const gf_mix_flow_desc *d, int k, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    const size_t cells = (size_t)nx * ny;
    const float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    const long off = (long)(k * cells);
    for (int j = 0; j < ny; ++j)
        for (int i = 1; i < nx; ++i) {
            const float r = 0.5f * (flux_rho(d, off + j * nx + i - 1) + flux_rho(d, off + j * nx + i));
            ru[j * su + i] += r;
            fu[j * su + i] += r * u[(j + 1) * su + i];
        }
    for (int j = 1; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const float r = 0.5f * (flux_rho(d, off + (j - 1) * nx + i) + flux_rho(d, off + j * nx + i));
            rv[j * nx + i] += r;
            fv[j * nx + i] += r * v[j * sv + i + 1];
        }
}

void gf__mix_flux_zero(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny;
    for (int q = 0; q < (nx + 1) * ny; ++q) fu[q] = ru[q] = 0.0f;
    for (int q = 0; q < nx * (ny + 1); ++q) fv[q] = rv[q] = 0.0f;
}

void gf__mix_flux_scale(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny;
    const float f = 1.0f / (float)m->frames;
    for (int q = 0; q < (nx + 1) * ny; ++q) { fu[q] *= f; ru[q] *= f; }
    for (int q = 0; q < nx * (ny + 1); ++q) { fv[q] *= f; rv[q] *= f; }
}

static void mean_flux(const gf_mixer *m, const gf_mix_flow_desc *d, float *fu, float *fv, float *ru, float *rv)
{
    gf__mix_flux_zero(m, fu, fv, ru, rv);
    for (int k = 0; k < m->frames; ++k) gf__mix_flux_frame(m, d, k, fu, fv, ru, rv);
    gf__mix_flux_scale(m, fu, fv, ru, rv);
}

/* Divergence of face fluxes fu, fv per cell into out. */
static void divergence(const gf_mixer *m, const float *fu, const float *fv, float *out)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            out[j * nx + i] = (fu[j * su + i + 1] - fu[j * su + i]) / m->cx + (fv[(j + 1) * nx + i] - fv[j * nx + i]) / m->cy;
}

/* rms divergence of the period-mean mass flux, relative to the mean |flux|
 * over a cell: 0 for a flow that keeps the tracers' density. The noise
 * grids serve as scratch (called before they are set). */
float gf__mix_flux_divergence_norm(gf_mixer *m, const float *fu, const float *fv)
{
    const int nx = m->nx, ny = m->ny;
    float *dv = m->bv;
    divergence(m, fu, fv, dv);
    double s2 = 0.0, f = 0.0;
    for (int q = 0; q < nx * ny; ++q) s2 += (double)dv[q] * dv[q];
    for (int q = 0; q < (nx + 1) * ny; ++q) f += fabs((double)fu[q]);
    for (int q = 0; q < nx * (ny + 1); ++q) f += fabs((double)fv[q]);
    const double h = m->cx < m->cy ? m->cx : m->cy, faces = (double)(nx + 1) * ny + (double)nx * (ny + 1);
    return f > 0.0 ? (float)(sqrt(s2 / (nx * ny)) / (f / faces / h)) : 0.0f;
}

float gf__mix_mean_flux_divergence(gf_mixer *m, const gf_mix_flow_desc *d)
{
    float *fu = m->sig, *fv = m->drx, *ru = m->dry, *rv = m->bu;
    mean_flux(m, d, fu, fv, ru, rv);
    return gf__mix_flux_divergence_norm(m, fu, fv);
}

/* A potential phi per cell with div(rho_f grad phi) = t - mean(t) (rho_f
 * the faces' densities ru, rv, raised here to at least 1e-3 of their
 * largest value so that empty regions stay coupled; no flux through the
 * walls), by conjugate gradients with a diagonal preconditioner. t is
 * overwritten (the residual); p and aq are scratch of a cell each.
 * Returns the iterations. */
int gf__mix_solve_potential(const gf_mixer *m, float *ru, float *rv, float *t, float *phi, float *p, float *aq)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1;
    const size_t cells = (size_t)nx * ny;
    float *r = t;
    float rmax = 0.0f;
    for (int k = 0; k < (nx + 1) * ny; ++k) rmax = ru[k] > rmax ? ru[k] : rmax;
    for (int k = 0; k < nx * (ny + 1); ++k) rmax = rv[k] > rmax ? rv[k] : rmax;
    const float eps = rmax > 0.0f ? 1e-3f * rmax : 1.0f;
    for (int k = 0; k < (nx + 1) * ny; ++k) ru[k] = ru[k] > eps ? ru[k] : eps;
    for (int k = 0; k < nx * (ny + 1); ++k) rv[k] = rv[k] > eps ? rv[k] : eps;
    const float ix2 = 1.0f / (m->cx * m->cx), iy2 = 1.0f / (m->cy * m->cy);
    /* A phi = -div(rho_f grad phi) (the wall faces carry none), b = -(t - mean t) */
#define AW(i, j) ((i) > 0 ? ru[(j) * su + (i)] * ix2 : 0.0f)
#define AE(i, j) ((i) < nx - 1 ? ru[(j) * su + (i) + 1] * ix2 : 0.0f)
#define AS(i, j) ((j) > 0 ? rv[(j) * nx + (i)] * iy2 : 0.0f)
#define AN(i, j) ((j) < ny - 1 ? rv[((j) + 1) * nx + (i)] * iy2 : 0.0f)
    double mean = 0.0;
    for (size_t c = 0; c < cells; ++c) mean += r[c];
    mean /= (double)cells;
    double rr0 = 0.0;
    for (size_t c = 0; c < cells; ++c) {
        r[c] = -(r[c] - (float)mean);
        phi[c] = 0.0f;
        rr0 += (double)r[c] * r[c];
    }
    if (!(rr0 > 0.0)) return 0;
    double rz = 0.0;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const int c = j * nx + i;
            p[c] = r[c] / (AW(i, j) + AE(i, j) + AS(i, j) + AN(i, j));
            rz += (double)r[c] * p[c];
        }
    int it = 0;
    const int max_it = 4 * (int)cells;
    for (; it < max_it; ++it) {
        double pq = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int c = j * nx + i;
                float a = 0.0f;
                if (i > 0) a += AW(i, j) * (p[c] - p[c - 1]);
                if (i < nx - 1) a += AE(i, j) * (p[c] - p[c + 1]);
                if (j > 0) a += AS(i, j) * (p[c] - p[c - nx]);
                if (j < ny - 1) a += AN(i, j) * (p[c] - p[c + nx]);
                aq[c] = a;
                pq += (double)p[c] * a;
            }
        if (!(pq > 0.0)) break;
        const float alpha = (float)(rz / pq);
        double rr = 0.0;
        for (size_t c = 0; c < cells; ++c) {
            phi[c] += alpha * p[c];
            r[c] -= alpha * aq[c];
            rr += (double)r[c] * r[c];
        }
        if (rr <= 1e-12 * rr0) { ++it; break; }
        double rz1 = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int c = j * nx + i;
                aq[c] = r[c] / (AW(i, j) + AE(i, j) + AS(i, j) + AN(i, j));   /* z */
                rz1 += (double)r[c] * aq[c];
            }
        const float beta = (float)(rz1 / rz);
        rz = rz1;
        for (size_t c = 0; c < cells; ++c) p[c] = aq[c] + beta * p[c];
    }
#undef AW
#undef AE
#undef AS
#undef AN
    return it;
}

/* Adds s grad phi to every frame's face velocities (the wall faces keep 0,
 * the ghosts follow), and sets the largest speeds anew (max_u, max_v, umax). */
void gf__mix_add_gradient(gf_mixer *m, const float *phi, float s)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    for (int k = 0; k < m->frames; ++k) {
        float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
        for (int j = 0; j < ny; ++j)
            for (int i = 1; i < nx; ++i) u[(j + 1) * su + i] += s * (phi[j * nx + i] - phi[j * nx + i - 1]) / m->cx;
        for (int i = 0; i <= nx; ++i) { u[i] = u[su + i]; u[(ny + 1) * su + i] = u[ny * su + i]; }
        for (int j = 1; j < ny; ++j)
            for (int i = 0; i < nx; ++i) v[j * sv + i + 1] += s * (phi[j * nx + i] - phi[(j - 1) * nx + i]) / m->cy;
        for (int j = 0; j <= ny; ++j) { v[j * sv] = v[j * sv + 1]; v[j * sv + nx + 1] = v[j * sv + nx]; }
    }
    float umax = 0.0f, vmax = 0.0f;
    for (size_t c = 0; c < m->nu * m->frames; ++c) umax = fabsf(m->u[c]) > umax ? fabsf(m->u[c]) : umax;
    for (size_t c = 0; c < m->nv * m->frames; ++c) vmax = fabsf(m->v[c]) > vmax ? fabsf(m->v[c]) : vmax;
    m->max_u = umax;
    m->max_v = vmax;
    m->umax = sqrtf(umax * umax + vmax * vmax);
    m->blended = NAN;   /* the blend cache holds the old faces */
}

/* The projection: phi with div(rho_f grad phi) = div <rho u>, grad phi
 * taken off every frame (the period-mean flux then keeps a divergence only
 * next to faces below the 1e-3 floor). Scratch: the noise grids, bu, bv
 * and the build's mean flux (mfu; its divergence is taken before). */
int gf__mix_project_flow(gf_mixer *m, const gf_mix_flow_desc *d)
{
    float *ru = m->sig, *rv = m->drx, *fu = m->dry, *fv = m->bu, *r = m->bv;
    mean_flux(m, d, fu, fv, ru, rv);
    divergence(m, fu, fv, r);
    float *phi = fu, *p = fv;
    const int it = gf__mix_solve_potential(m, ru, rv, r, phi, p, m->mfu);
    gf__mix_add_gradient(m, phi, -1.0f);
    return it;
}

void gf_mix_projection(const gf_mixer *m, int *iterations, float *div_before, float *div_after)
{
    if (iterations) *iterations = m ? m->proj_iters : 0;
    if (div_before) *div_before = m ? m->div_before : 0.0f;
    if (div_after) *div_after = m ? m->div_after : 0.0f;
}
