/*
 * Mixer: reads of the gridded flow, in space (bilinear, or conservative:
 * a face value constant along its face) and in time (between frames).
 */
#include "mix_internal.h"

/* ---- interpolation ------------------------------------------------------ */

/* out[k] = padded grid g at (x[k], y[k]), bilinear between its nodes and
 * clamped into the container; written so that the compiler gathers (nothing
 * it stores can alias what it reads). */
void gf__mix_interp_block(grid_geom q, const float *restrict g, const float *restrict x, const float *restrict y,
                          float *restrict out, int n)
{
    for (int k = 0; k < n; ++k) {
        float gx = x[k] * q.icx + q.ox, gy = y[k] * q.icy + q.oy;
        gx = gx < q.lox ? q.lox : (gx > q.hix ? q.hix : gx);
        gy = gy < q.loy ? q.loy : (gy > q.hiy ? q.hiy : gy);
        int i = (int)gx, j = (int)gy;
        i = i > q.imax ? q.imax : i;
        j = j > q.jmax ? q.jmax : j;
        const float fx = (gx - (float)i) * q.tx, fy = (gy - (float)j) * q.ty;
        const int c = j * q.px + i;
        const float lo = g[c] + fx * (g[c + 1] - g[c]);
        const float hi = g[c + q.px] + fx * (g[c + q.px + 1] - g[c + q.px]);
        out[k] = lo + fy * (hi - lo);
    }
}

/* Frames around time t and the weight of the later one. */
static void phase_of(const gf_mixer *m, double t, int *k0, int *k1, float *a)
{
    if (m->frames == 1) { *k0 = *k1 = 0; *a = 0.0f; return; }
    double s = t / m->period * m->frames - 0.5;
    double fl = floor(s);
    long k = (long)fmod(fl, (double)m->frames);
    if (k < 0) k += m->frames;
    *k0 = (int)k;
    *k1 = (int)((k + 1) % m->frames);
    *a = (float)(s - fl);
}

void gf_mix_velocity(const gf_mixer *m, float x, float y, double t, float *vx, float *vy)
{
    int k0, k1;
    float a;
    phase_of(m, t, &k0, &k1, &a);
    const float *u0 = m->u + k0 * m->nu, *u1 = m->u + k1 * m->nu, *v0 = m->v + k0 * m->nv, *v1 = m->v + k1 * m->nv;
    const grid_geom qu = geom_of(m, 1), qv = geom_of(m, 2);
    float ua, ub, va, vb;
    gf__mix_interp_block(qu, u0, &x, &y, &ua, 1);
    gf__mix_interp_block(qu, u1, &x, &y, &ub, 1);
    gf__mix_interp_block(qv, v0, &x, &y, &va, 1);
    gf__mix_interp_block(qv, v1, &x, &y, &vb, 1);
    *vx = ua + a * (ub - ua);
    *vy = va + a * (vb - va);
}

/* Grids of the flow at time t: a frame itself, or the blend of two into
 * bu, bv (kept while t keeps its phase). */
void gf__mix_flow_at(gf_mixer *m, double t, const float **gu, const float **gv)
{
    int k0, k1;
    float a;
    phase_of(m, t, &k0, &k1, &a);
    if (m->frames == 1 || a == 0.0f) { *gu = m->u + k0 * m->nu; *gv = m->v + k0 * m->nv; return; }
    double ph = fmod(t / m->period, 1.0);
    if (!(ph == m->blended)) {
        const float *u0 = m->u + k0 * m->nu, *u1 = m->u + k1 * m->nu, *v0 = m->v + k0 * m->nv, *v1 = m->v + k1 * m->nv;
        float *restrict bu = m->bu, *restrict bv = m->bv;
        for (size_t c = 0; c < m->nu; ++c) bu[c] = u0[c] + a * (u1[c] - u0[c]);
        for (size_t c = 0; c < m->nv; ++c) bv[c] = v0[c] + a * (v1[c] - v0[c]);
        m->blended = ph;
    }
    *gu = m->bu;
    *gv = m->bv;
}
