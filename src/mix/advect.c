/*
 * Mixer: tracers moved, a chunk at a time: RK4 steps through the blended
 * flow and, with a diffusivity, the noise step (Euler-Maruyama); the
 * Enskog diffusivity of hard disks.
 */
#include "mix_internal.h"

/* ---- stepping ----------------------------------------------------------- */

/* One RK4 step of n <= CHUNK points from t over h. */
static void rk4_step(gf_mixer *m, float *restrict x, float *restrict y, int n, double t, float h)
{
    float *restrict sx = m->work, *restrict sy = sx + CHUNK;
    float *restrict kx = sy + CHUNK, *restrict ky = kx + CHUNK;
    float *restrict ax = ky + CHUNK, *restrict ay = ax + CHUNK;
    static const float cstage[4] = { 0.0f, 0.5f, 0.5f, 1.0f };
    static const float wstage[4] = { 1.0f, 2.0f, 2.0f, 1.0f };
    const float w = m->width, hh = m->height;
    const grid_geom qu = geom_of(m, 1), qv = geom_of(m, 2);
    for (int s = 0; s < 4; ++s) {
        const float *gu, *gv;
        gf__mix_flow_at(m, t + (double)cstage[s] * h, &gu, &gv);
        const float c = cstage[s] * h, ws = wstage[s];
        if (s == 0) {
            for (int i = 0; i < n; ++i) { sx[i] = x[i]; sy[i] = y[i]; }
        } else {
            for (int i = 0; i < n; ++i) {
                sx[i] = x[i] + c * kx[i];
                sy[i] = y[i] + c * ky[i];
            }
        }
        gf__mix_interp_block(qu, gu, sx, sy, kx, n);
        gf__mix_interp_block(qv, gv, sx, sy, ky, n);
        if (s == 0) {
            for (int i = 0; i < n; ++i) { ax[i] = kx[i]; ay[i] = ky[i]; }
        } else {
            for (int i = 0; i < n; ++i) { ax[i] += ws * kx[i]; ay[i] += ws * ky[i]; }
        }
    }
    const float h6 = h / 6.0f;
    for (int i = 0; i < n; ++i) {
        x[i] = keep_in(x[i] + h6 * ax[i], w);
        y[i] = keep_in(y[i] + h6 * ay[i], hh);
    }
}

#if GF_HAVE_NOISE
static void noise_step(gf_mixer *m, float *restrict x, float *restrict y, int n, float h)
{
    float *restrict gx = m->work, *restrict gy = gx + CHUNK;
    float *restrict s = gy + CHUNK, *restrict dx = s + CHUNK, *restrict dy = dx + CHUNK;
    const float sh = sqrtf(h), w = m->width, hh = m->height;
    const grid_geom q = geom_of(m, 0);
    for (int i = 0; i < n; ++i) normal_pair(&m->rng, &gx[i], &gy[i]);
    gf__mix_interp_block(q, m->sig, x, y, s, n);
    gf__mix_interp_block(q, m->drx, x, y, dx, n);
    gf__mix_interp_block(q, m->dry, x, y, dy, n);
    for (int i = 0; i < n; ++i) {
        x[i] = keep_in(x[i] + dx[i] * h + s[i] * sh * gx[i], w);
        y[i] = keep_in(y[i] + dy[i] * h + s[i] * sh * gy[i], hh);
    }
}
#endif

/* Advances n <= CHUNK points from t0 over periods of steps each; with
 * periods = 1, steps s0 <= s < s1 of the period only. */
void gf__mix_advect_chunk(gf_mixer *m, float *x, float *y, int n, double t0, int periods, int steps, int s0, int s1,
                          int noise)
{
    const double h = (double)m->period / steps;
    for (int p = 0; p < periods; ++p)
        for (int s = s0; s < s1; ++s) {
            const double t = t0 + (double)p * m->period + s * h;
            rk4_step(m, x, y, n, t, (float)h);
#if GF_HAVE_NOISE
            if (noise) noise_step(m, x, y, n, (float)h);
#else
            (void)noise;
#endif
        }
}

gf_status gf_mix_advect(gf_mixer *m, float *x, float *y, int n, const gf_mix_advect_desc *a)
{
    if (!a) return GF_ERR_ARG;
    const double t0 = a->t0;
    const int periods = a->periods, steps = a->steps;
    int noise = a->noise;
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (steps < 1 || periods < 0 || !isfinite(t0)) return GF_ERR_ARG;
    noise = noise && m->noise;
    /* keep_in first, so a start on or outside a wall is taken in */
    for (int i = 0; i < n; ++i) { x[i] = keep_in(x[i], m->width); y[i] = keep_in(y[i], m->height); }
    for (int c = 0; c < n; c += CHUNK) {
        int k = n - c < CHUNK ? n - c : CHUNK;
        gf__mix_advect_chunk(m, x + c, y + c, k, t0, periods, steps, 0, steps, noise);
    }
    return GF_OK;
}

gf_status gf_mix_advect_steps(gf_mixer *m, float *x, float *y, int n, const gf_mix_steps_desc *s)
{
    if (!s) return GF_ERR_ARG;
    const double t0 = s->t0;
    const int steps = s->steps, first = s->first, last = s->last;
    int noise = s->noise;
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (steps < 1 || first < 0 || last < first || last > steps || !isfinite(t0)) return GF_ERR_ARG;
    noise = noise && m->noise;
    if (first == 0)
        for (int i = 0; i < n; ++i) { x[i] = keep_in(x[i], m->width); y[i] = keep_in(y[i], m->height); }
    for (int c = 0; c < n; c += CHUNK) {
        int k = n - c < CHUNK ? n - c : CHUNK;
        gf__mix_advect_chunk(m, x + c, y + c, k, t0, 1, steps, first, last, noise);
    }
    return GF_OK;
}

/* ---- diffusivity of the noise ------------------------------------------- */

float gf_mix_enskog_diffusivity(float phi, float T, float diameter)
{
    if (!(phi > 0.0f) || !(T > 0.0f) || !(diameter > 0.0f) || phi >= 1.0f) return 0.0f;
    /* Enskog self-diffusion of hard disks, D = sigma sqrt(pi T) / (8 phi chi),
     * with the contact value chi = (1 - 7 phi / 16) / (1 - phi)^2 */
    float chi = (1.0f - 7.0f * phi / 16.0f) / ((1.0f - phi) * (1.0f - phi));
    return diameter * sqrtf(3.14159265f * T) / (8.0f * phi * chi);
}
