/*
 * Hydrodynamic stepper: the velocity update of a sub-step, plain
 * (symplectic Euler) or an RKL2 super-step, and the sub-step in its parts.
 */
#include "hydro_internal.h"

/* --------------------------------------------------------------- kernels */

static inline float force_x(const gf_hydro *h, size_t c)
{
    return ((h->sxx[c] - h->sxx[c - 1]) * h->idx + (h->sxz[c + h->P] - h->sxz[c]) * h->idz) * h->mx[c];
}

static inline float force_z(const gf_hydro *h, size_t c)
{
    return ((h->szz[c] - h->szz[c - h->P]) * h->idz + (h->sxz[c + 1] - h->sxz[c]) * h->idx) * h->mz[c];
}

/* out = keep in + dt (stress force + body force - advection), on the faces
 * that move (keep = 0, dt = 1: the acceleration itself, no ghosts) */
static void explicit_update(gf_hydro *h, const float *vx, const float *vz, float *ox, float *oz, double dt,
                            float keep, float bx, float bz)
{
    const int nx = h->nx, nz = h->nz, P = h->P, adv = h->c.advection;
    const float fdt = (float)dt, idx = h->idx, idz = h->idz, inf = h->inv_floor;
    const float *rho = h->rho;
    for (int k = 0; k < nz; ++k)
        for (int i = h->ix0; i < h->ix1; ++i) {
            size_t c = AT(h, i, k);
            float fill = minf(0.5f * (rho[c - 1] + rho[c]) * inf, 1.0f);
            float a = force_x(h, c) + bx * fill;
            if (adv) {
                float u = vx[c], w = 0.25f * (vz[c - 1] + vz[c] + vz[c - 1 + P] + vz[c + P]);
                float ux = u > 0.0f ? (u - vx[c - 1]) * idx : (vx[c + 1] - u) * idx;
                float uz = w > 0.0f ? (u - vx[c - P]) * idz : (vx[c + P] - u) * idz;
                a -= u * ux + w * uz;
            }
            ox[c] = flush_tiny(keep * vx[c] + fdt * a);
        }
    for (int k = 1; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float fill = minf(0.5f * (rho[c - P] + rho[c]) * inf, 1.0f);
            float a = force_z(h, c) + bz * fill;
            if (adv) {
                float w = vz[c], u = 0.25f * (vx[c - P] + vx[c - P + 1] + vx[c] + vx[c + 1]);
                float wx = u > 0.0f ? (w - vz[c - 1]) * idx : (vz[c + 1] - w) * idx;
                float wz = w > 0.0f ? (w - vz[c - P]) * idz : (vz[c + P] - w) * idz;
                a -= u * wx + w * wz;
            }
            oz[c] = flush_tiny(keep * vz[c] + fdt * a);
        }
    if (keep != 0.0f) gf__hydro_ghost_vel(h, ox, oz);
}

/* RKL2 combination on the faces that move, with L = the force of the
 * present (viscous) stresses + the frozen non-viscous acceleration fh:
 * out = mu y1 + nu y2 + r0 y0 + mt L + gt l0. With y1 == NULL: out = L
 * (stores L(Y0)). out may be y2. */
static void combine(gf_hydro *h, float *ox, float *oz, const float *x1, const float *z1, const float *x2,
                    const float *z2, const float *x0, const float *z0, const float *lx, const float *lz,
                    float mu, float nu, float r0, float mt, float gt)
{
    const int nx = h->nx, nz = h->nz;
    for (int k = 0; k < nz; ++k)
        for (int i = h->ix0; i < h->ix1; ++i) {
            size_t c = AT(h, i, k);
            float L = force_x(h, c) + h->fhx[c];
            ox[c] = flush_tiny(x1 ? mu * x1[c] + nu * x2[c] + r0 * x0[c] + mt * L + gt * lx[c] : L);
        }
    for (int k = 1; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float L = force_z(h, c) + h->fhz[c];
            oz[c] = flush_tiny(z1 ? mu * z1[c] + nu * z2[c] + r0 * z0[c] + mt * L + gt * lz[c] : L);
        }
    if (x1) gf__hydro_ghost_vel(h, ox, oz);
}

static double rkl_b(int j) { return j < 2 ? 1.0 / 3.0 : ((double)j * j + j - 2.0) / (2.0 * j * (j + 1.0)); }

/* RKL2 super-steps of dv/dt = viscous(v) + fh from Y0 = h->vx, stage by
 * stage: rkl_first forms Y1, rkl_stage Y(j) from Y(j-1) and Y(j-2), and
 * rkl_finish makes Y(s) the state. Y0 is never written, so h->vx is the
 * state at the start until the last stage is in. s = 1 is one forward
 * Euler step. */
static void rkl_first(gf_hydro *h, double dt, int s)
{
    float *y0x = h->vx, *y0z = h->vz, *ax = h->vx2, *az = h->vz2;
    gf__hydro_stress(h, y0x, y0z, 1, 0, 0.0f);
    h->rhs_evals++;
    h->rhs_evals_last++;
    combine(h, h->l0x, h->l0z, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, 0, 0, 0, 0, 0);
    const double w1 = s > 1 ? 4.0 / ((double)s * s + s - 2.0) : 0.0;
    /* Y1 = Y0 + b1 w1 dt L(Y0) (s = 1: Y0 + dt L(Y0)); l0 is 0 off the moving faces */
    const float m1 = (float)(s > 1 ? rkl_b(1) * w1 * dt : dt);
    for (size_t j = 0; j < h->N; ++j) { ax[j] = flush_tiny(y0x[j] + m1 * h->l0x[j]); az[j] = flush_tiny(y0z[j] + m1 * h->l0z[j]); }
    gf__hydro_ghost_vel(h, ax, az);
    h->ss_w1 = w1;
    h->ss_p1x = ax; h->ss_p1z = az; h->ss_p2x = y0x; h->ss_p2z = y0z;
    h->ss_j = 2;
}

void gf__hydro_rkl_stage(gf_hydro *h)
{
    const int j = h->ss_j;
    const double dt = h->ss_dt, w1 = h->ss_w1;
    float *y0x = h->vx, *y0z = h->vz, *bx = h->v3x, *bz = h->v3z;
    float *p1x = h->ss_p1x, *p1z = h->ss_p1z, *p2x = h->ss_p2x, *p2z = h->ss_p2z;
    double bj = rkl_b(j), bj1 = rkl_b(j - 1), bj2 = rkl_b(j - 2);
    double mu = (2.0 * j - 1.0) / j * bj / bj1, nu = -(j - 1.0) / j * bj / bj2;
    double mt = mu * w1 * dt, gt = -(1.0 - bj1) * mu * w1 * dt;
    gf__hydro_stress(h, p1x, p1z, 1, 0, 0.0f);
    h->rhs_evals++;
    h->rhs_evals_last++;
    float *ox = j == 2 ? bx : p2x, *oz = j == 2 ? bz : p2z;
    combine(h, ox, oz, p1x, p1z, p2x, p2z, y0x, y0z, h->l0x, h->l0z, (float)mu, (float)nu,
            (float)(1.0 - mu - nu), (float)mt, (float)gt);
    h->ss_p2x = p1x; h->ss_p2z = p1z;
    h->ss_p1x = ox; h->ss_p1z = oz;
    h->ss_j = j + 1;
}

static void rkl_finish(gf_hydro *h)
{
    /* the sets {Y0, A, B} hold Y_s in p1; the other two become scratch */
    float *sets_x[3] = { h->vx, h->vx2, h->v3x }, *sets_z[3] = { h->vz, h->vz2, h->v3z };
    float *fx[2], *fz[2];
    int r = 0;
    for (int q = 0; q < 3; ++q)
        if (sets_x[q] != h->ss_p1x) { fx[r] = sets_x[q]; fz[r] = sets_z[q]; r++; }
    h->vx = h->ss_p1x; h->vz = h->ss_p1z;
    h->vx2 = fx[0]; h->vz2 = fz[0];
    h->v3x = fx[1]; h->v3z = fz[1];
}

/* A sub-step in three parts: sub_begin (the forcing, and the plain update
 * or the first RKL2 stage), the further stages (rkl_stage, while ss_j <=
 * ss_s) and sub_end (the new velocities become the state, the mass
 * update). */
void gf__hydro_sub_begin(gf_hydro *h, double dt, int s)
{
    double ph = h->omega * h->t + h->c.phase;
    double drive = h->amp_w2 * sin(ph);   /* -a_wall */
    if (h->c.walls_in_lab && h->omega > 0.0) {
        /* the walls at rest in the lab slide at -v_drive in the model's frame */
        float u = (float)(-(h->amp_w2 / h->omega) * (cos(ph) - cos(h->c.phase)));
        int vert = h->c.drive == GF_SCENE_DRIVE_VERTICAL, horiz = h->c.drive == GF_SCENE_DRIVE_HORIZONTAL;
        h->wall_u[GF_HYDRO_LEFT] = h->wall_u[GF_HYDRO_RIGHT] = vert ? u : 0.0f;
        h->wall_u[GF_HYDRO_FLOOR] = h->wall_u[GF_HYDRO_LID] = horiz ? u : 0.0f;
    }
    float bx = (float)(h->c.g_x + (h->c.drive == GF_SCENE_DRIVE_HORIZONTAL ? drive : 0.0));
    float bz = (float)(-h->c.g + (h->c.drive == GF_SCENE_DRIVE_VERTICAL ? drive : 0.0));
    float ns = h->c.noise > 0.0 ? (float)(h->c.noise / sqrt(dt * h->dx * h->dz)) : 0.0f;
    h->ss_dt = dt;
    if (h->c.viscous_scheme == GF_HYDRO_PLAIN) {
        gf__hydro_stress(h, h->vx, h->vz, 1, 1, ns);
        h->rhs_evals++;
        h->rhs_evals_last++;
        explicit_update(h, h->vx, h->vz, h->vx2, h->vz2, dt, 1.0f, bx, bz);
        h->ss_s = 1;
        h->ss_j = 2;
    } else {
        gf__hydro_stress(h, h->vx, h->vz, 0, 1, ns);
        explicit_update(h, h->vx, h->vz, h->fhx, h->fhz, 1.0, 0.0f, bx, bz);
        h->ss_s = s;
        rkl_first(h, dt, s);
    }
}

void gf__hydro_sub_end(gf_hydro *h)
{
    if (h->c.viscous_scheme == GF_HYDRO_PLAIN) {
        float *t = h->vx; h->vx = h->vx2; h->vx2 = t;
        t = h->vz; h->vz = h->vz2; h->vz2 = t;
    } else {
        rkl_finish(h);
    }
    gf__hydro_mass_update(h, h->ss_dt);
    h->steps++;
    h->dt_last = h->ss_dt;
    h->dt_ramp = h->ss_dt;
    h->stages_last = h->ss_s;
    h->ss_s = 0;
}

void gf__hydro_substep(gf_hydro *h, double dt, int s)
{
    gf__hydro_sub_begin(h, dt, s);
    while (h->ss_j <= h->ss_s) gf__hydro_rkl_stage(h);
    gf__hydro_sub_end(h);
}
