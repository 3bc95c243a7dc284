/*
 * Mixer: tracers kept inside a density (gf_mix_confine). A tracer that the
 * flow of the empty cells (filled in from the bed's edge) or the noise
 * carries out of the bed may stay out for good, where no grain is at the
 * phase the tracers are counted at; it is put back at the nearest point of
 * the nearest filled cell.
 */
#include "mix_internal.h"

size_t gf_mix_confine_bytes(const gf_mixer *m)
{
    if (!ready(m)) return 0;
    gf_arena a = gf_arena_plan();
    (void)GF_TAKE(&a, int32_t, (size_t)m->nx * m->ny);
    (void)GF_TAKE(&a, int32_t, (size_t)m->nx * m->ny);
    return gf_arena_bytes(&a);
}

gf_status gf_mix_confine(const gf_mixer *m, const float *rho, float *x, float *y, int n, void *work, size_t size,
                         long *moved, gf_fault *where)
{
    if (moved) *moved = 0;
    if (!ready(m)) return fault(where, GF_ERR_ARG, "mixer", -1, "a built mixer (gf_mix_init or gf_mix_build_finish)");
    if (!rho) return fault(where, GF_ERR_ARG, "rho", -1, "an array of nx ny floats (NULL given)");
    if (n < 0 || (n > 0 && (!x || !y))) return fault(where, GF_ERR_ARG, "n", -1, "n >= 0 positions");
    const int nx = m->nx, ny = m->ny, cells = nx * ny;
    gf_status s = check_array(rho, cells, 1, "rho", where);
    if (s != GF_OK) return s;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(y[i])) return fault(where, GF_ERR_NANINF, "x", i, "finite positions");
    if (!work) return fault(where, GF_ERR_ARG, "work", -1, "a buffer of gf_mix_confine_bytes() bytes (NULL given)");
    gf_arena a = gf_arena_make(work, size);
    int32_t *near = GF_TAKE(&a, int32_t, cells), *queue = GF_TAKE(&a, int32_t, cells);
    if (a.overflow || !queue) return fault(where, GF_ERR_CAPACITY, "size", -1, "a buffer of gf_mix_confine_bytes() bytes");
    /* the nearest filled cell of every cell, breadth first from the filled
     * ones (steps to the four neighbours) */
    int head = 0, tail = 0;
    for (int c = 0; c < cells; ++c) {
        near[c] = rho[c] > 0.0f ? c : -1;
        if (near[c] >= 0) queue[tail++] = c;
    }
    if (tail == 0) return fault(where, GF_ERR_ARG, "rho", -1, "a density > 0 in some cell");
    while (head < tail) {
        const int c = queue[head++], i = c % nx, j = c / nx;
        const int nb[4] = { i > 0 ? c - 1 : -1, i < nx - 1 ? c + 1 : -1, j > 0 ? c - nx : -1, j < ny - 1 ? c + nx : -1 };
        for (int k = 0; k < 4; ++k)
            if (nb[k] >= 0 && near[nb[k]] < 0) { near[nb[k]] = near[c]; queue[tail++] = nb[k]; }
    }
    long mv = 0;
    const float inset = 1e-3f;   /* of a cell: strictly inside the target */
    for (int k = 0; k < n; ++k) {
        int i = (int)(x[k] * m->icx), j = (int)(y[k] * m->icy);
        i = i < 0 ? 0 : (i > nx - 1 ? nx - 1 : i);
        j = j < 0 ? 0 : (j > ny - 1 ? ny - 1 : j);
        const int c = j * nx + i;
        if (near[c] == c) continue;
        const int t = near[c], ti = t % nx, tj = t / nx;
        const float x0 = ((float)ti + inset) * m->cx, x1 = ((float)ti + 1.0f - inset) * m->cx;
        const float y0 = ((float)tj + inset) * m->cy, y1 = ((float)tj + 1.0f - inset) * m->cy;
        x[k] = x[k] < x0 ? x0 : (x[k] > x1 ? x1 : x[k]);
        y[k] = y[k] < y0 ? y0 : (y[k] > y1 ? y1 : y[k]);
        ++mv;
    }
    if (moved) *moved = mv;
    return fault(where, GF_OK, NULL, -1, NULL);
}
