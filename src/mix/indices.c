/*
 * Mixer: the Lacey and segregation indices of coloured tracers over sample
 * cells.
 */
#include "mix_internal.h"

/* ---- indices ------------------------------------------------------------ */

long gf_mix_sample_cells(float width, float height, float sample)
{
    if (!(width > 0.0f) || !(height > 0.0f) || !(sample > 0.0f) || !isfinite(width) || !isfinite(height)) return 0;
    double a = ceil((double)width / sample - 1e-6), b = ceil((double)height / sample - 1e-6);
    if (a < 1) a = 1;
    if (b < 1) b = 1;
    return a * b > 1e8 ? 0 : (long)(a * b);
}

gf_status gf_mix_indices_counted(const gf_mix_sample_desc *pts, int *counts, double *lacey, double *segregation)
{
    if (!pts) return GF_ERR_ARG;
    const float *x = pts->x, *y = pts->y;
    const uint8_t *colour = pts->colour;
    const int n = pts->n;
    const float width = pts->width, height = pts->height, sample = pts->sample;
    const long ncell = gf_mix_sample_cells(width, height, sample);
    if (!x || !y || !colour || !counts || n < 2 || ncell < 1) return GF_ERR_ARG;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(y[i])) return GF_ERR_NANINF;
    const int scx = (int)ceil((double)width / sample - 1e-6) > 0 ? (int)ceil((double)width / sample - 1e-6) : 1;
    const int scy = (int)(ncell / scx);
    memset(counts, 0, (size_t)2 * ncell * sizeof(int));
    long ones = 0;
    const float is = 1.0f / sample;
    for (int i = 0; i < n; ++i) {
        int a = (int)(x[i] * is), b = (int)(y[i] * is);
        a = x[i] < 0.0f ? 0 : (a >= scx ? scx - 1 : a);
        b = y[i] < 0.0f ? 0 : (b >= scy ? scy - 1 : b);
        const long c = (long)b * scx + a;
        counts[2 * c] += 1;
        counts[2 * c + 1] += colour[i] != 0;
        ones += colour[i] != 0;
    }
    if (ones == 0 || ones == n) return GF_ERR_ARG;
    const double p = (double)ones / n;
    double s2 = 0.0;
    long occupied = 0;
    for (long c = 0; c < ncell; ++c) {
        const int k = counts[2 * c];
        if (!k) continue;
        ++occupied;
        const double ci = (double)counts[2 * c + 1] / k;
        s2 += k * (ci - p) * (ci - p);
    }
    s2 /= n;
    const double s0 = p * (1.0 - p), sr = s0 * (double)occupied / n;
    if (lacey) *lacey = s0 > sr ? (s0 - s2) / (s0 - sr) : 0.0;
    if (segregation) *segregation = s2 / s0;
    return GF_OK;
}

gf_status gf_mix_indices(gf_mixer *m, const float *x, const float *y, const uint8_t *colour, int n,
                         double *lacey, double *segregation)
{
    if (!ready(m)) return GF_ERR_ARG;
    return gf_mix_indices_counted(&(gf_mix_sample_desc){ .x = x, .y = y, .colour = colour, .n = n, .width = m->width,
            .height = m->height, .sample = m->sample }, m->counts, lacey, segregation);
}
