/*
 * Mixer: tracers seeded by the frame-averaged density, and coloured in
 * halves or bands.
 */
#include "mix_internal.h"

/* ---- seeding and colours ------------------------------------------------ */

gf_status gf_mix_seed(gf_mixer *m, float *x, float *y, int n)
{
    if (!ready(m) || n < 0 || (n > 0 && (!x || !y))) return GF_ERR_ARG;
    const size_t cells = (size_t)m->nx * m->ny;
    const double tot = m->wcum[cells - 1];
    if (!(tot > 0.0)) return GF_ERR_ARG;
    size_t c = 0;
    for (int k = 0; k < n; ++k) {
        double q = (k + 0.5) / n * tot;
        while (c + 1 < cells && m->wcum[c] <= q) ++c;
        const int i = (int)(c % (size_t)m->nx), j = (int)(c / (size_t)m->nx);
        x[k] = ((float)i + (float)gf_rng_uniform(&m->rng)) * m->cx;
        y[k] = ((float)j + (float)gf_rng_uniform(&m->rng)) * m->cy;
    }
    return GF_OK;
}

gf_status gf_mix_seed_density(gf_mixer *m, const float *rho, float *x, float *y, int n)
{
    if (!ready(m) || !rho || n < 0 || (n > 0 && (!x || !y))) return GF_ERR_ARG;
    const size_t cells = (size_t)m->nx * m->ny;
    double tot = 0.0;
    for (size_t c = 0; c < cells; ++c) {
        if (!isfinite(rho[c])) return GF_ERR_NANINF;
        if (rho[c] < 0.0f) return GF_ERR_ARG;
        tot += rho[c];
    }
    if (!(tot > 0.0)) return GF_ERR_ARG;
    size_t c = 0;
    double below = rho[0];   /* the density of cells 0 .. c */
    for (int k = 0; k < n; ++k) {
        const double q = (k + 0.5) / n * tot;
        while (c + 1 < cells && below <= q) below += rho[++c];
        const int i = (int)(c % (size_t)m->nx), j = (int)(c / (size_t)m->nx);
        x[k] = ((float)i + (float)gf_rng_uniform(&m->rng)) * m->cx;
        y[k] = ((float)j + (float)gf_rng_uniform(&m->rng)) * m->cy;
    }
    return GF_OK;
}

/* Height below which a fraction q of the tracers lie (bisection on counts). */
static float quantile_y(const gf_mixer *m, const float *y, int n, double q)
{
    float lo = 0.0f, hi = m->height;
    const double want = q * n;
    for (int it = 0; it < 40; ++it) {
        float mid = 0.5f * (lo + hi);
        long below = 0;
        for (int i = 0; i < n; ++i) below += y[i] < mid;
        if ((double)below < want) lo = mid; else hi = mid;
    }
    return 0.5f * (lo + hi);
}

gf_status gf_mix_colour_halves(const gf_mixer *m, const float *x, const float *y, int n, int axis, uint8_t *colour)
{
    return gf_mix_colour_bands(m, x, y, n, axis, 2, colour);
}

gf_status gf_mix_colour_bands(const gf_mixer *m, const float *x, const float *y, int n, int axis, int bands,
                              uint8_t *colour)
{
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (!colour || (axis != 0 && axis != 1) || bands < 2 || bands > 255) return GF_ERR_ARG;
    if (axis == 0) {
        for (int i = 0; i < n; ++i) {
            int b = (int)(x[i] / m->width * bands);
            colour[i] = (uint8_t)(b < 0 ? 0 : (b >= bands ? bands - 1 : b));
        }
        return GF_OK;
    }
    for (int i = 0; i < n; ++i) colour[i] = 0;
    for (int b = 1; b < bands; ++b) {
        const float cut = quantile_y(m, y, n, (double)b / bands);
        for (int i = 0; i < n; ++i)
            if (y[i] >= cut) colour[i] = (uint8_t)b;
    }
    return GF_OK;
}
