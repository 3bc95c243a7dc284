/*
 * Cell list and half neighbour list with skin.
 *
 * Cells have an edge of at least 2 r_max + skin, so every pair closer than
 * r_i + r_j + skin lies in the same or an adjacent cell. Positions outside the
 * grid are clamped into the border cells: clamping is monotone, so the
 * adjacency argument still holds and no pair is ever missed, only the border
 * cells get fuller.
 *
 * A pair (i, j), i < j, is listed when |x_i - x_j| < r_i + r_j + skin. The list
 * stays valid until some particle has moved more than skin / 2.
 * History of the tangential spring is carried from the old list to the new
 * one by looking up j among the old pairs of i (both lists are grouped by i).
 */
#include <string.h>
#include "dem_internal.h"

static inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

static void build_cells(gf_dem *d)
{
    const int ncell = d->ncx * d->ncy;
    int32_t *cs = d->cell_start;
    memset(cs, 0, sizeof(int32_t) * (size_t)(ncell + 1));
    for (int i = 0; i < d->n; ++i) {
        /* float -> int conversion of a huge value is undefined: clamp in float */
        float fx = (d->x[i] - d->grid_x0) * d->cell_inv;
        float fy = (d->y[i] - d->grid_y0) * d->cell_inv;
        fx = fx < 0.0f ? 0.0f : (fx > (float)(d->ncx - 1) ? (float)(d->ncx - 1) : fx);
        fy = fy < 0.0f ? 0.0f : (fy > (float)(d->ncy - 1) ? (float)(d->ncy - 1) : fy);
        int c = clampi((int)fy, 0, d->ncy - 1) * d->ncx + clampi((int)fx, 0, d->ncx - 1);
        d->pcell[i] = c;
        cs[c + 1]++;
    }
    for (int c = 0; c < ncell; ++c) cs[c + 1] += cs[c];
    /* fill in particle order: within a cell, indices ascend (stable) */
    for (int i = 0; i < d->n; ++i) {
        int c = d->pcell[i];
        d->cell_idx[cs[c]++] = i;
    }
    for (int c = ncell; c > 0; --c) cs[c] = cs[c - 1];
    cs[0] = 0;
}

gf_status gf_dem_rebuild(gf_dem *d)
{
    build_cells(d);
    const gf_pairs *old = &d->pairs[d->cur];
    gf_pairs *nw = &d->pairs[1 - d->cur];
    const float skin = (float)d->scene.skin;
    int np = 0;

    for (int i = 0; i < d->n; ++i) {
        const int32_t old_lo = old->start[i], old_hi = old->start[i + 1];
        nw->start[i] = np;
        const int ci = d->pcell[i];
        const int cx = ci % d->ncx, cy = ci / d->ncx;
        const float xi = d->x[i], yi = d->y[i], ri = d->r[i], mi = d->m[i];
        for (int oy = -1; oy <= 1; ++oy) {
            int yy = cy + oy;
            if (yy < 0 || yy >= d->ncy) continue;
            for (int ox = -1; ox <= 1; ++ox) {
                int xx = cx + ox;
                if (xx < 0 || xx >= d->ncx) continue;
                int c = yy * d->ncx + xx;
                for (int k = d->cell_start[c]; k < d->cell_start[c + 1]; ++k) {
                    int j = d->cell_idx[k];
                    if (j <= i) continue;
                    float dx = xi - d->x[j], dy = yi - d->y[j];
                    float cut = ri + d->r[j] + skin;
                    if (dx * dx + dy * dy >= cut * cut) continue;
                    if (np >= d->cap_pairs) return GF_ERR_CAPACITY; /* old list untouched */
                    nw->i[np] = i;
                    nw->j[np] = j;
                    float mj = d->m[j];
                    nw->meff[np] = mi * mj / (mi + mj);
                    nw->ri[np] = ri;
                    nw->rj[np] = d->r[j];
                    float hx = 0.0f, hy = 0.0f;
                    for (int q = old_lo; q < old_hi; ++q) {
                        if (old->j[q] == j) { hx = old->hx[q]; hy = old->hy[q]; break; }
                    }
                    nw->hx[np] = hx;
                    nw->hy[np] = hy;
                    np++;
                }
            }
        }
    }
    nw->start[d->n] = np;
    /* pad with ghost pairs (ghosts n and n + 1 are far apart and never touch) */
    int pad = (np + GF_W - 1) / GF_W * GF_W;
    if (pad > d->cap_pairs) return GF_ERR_CAPACITY;
    for (int p = np; p < pad; ++p) {
        nw->i[p] = d->n;
        nw->j[p] = d->n + 1;
        nw->meff[p] = 0.5f;
        nw->ri[p] = nw->rj[p] = 0.0f;
        nw->hx[p] = 0.0f;
        nw->hy[p] = 0.0f;
    }
    /* incidence: count first, so an overflow leaves the old tables intact */
    int32_t *cnt = d->pcell;             /* per-particle counters (cells are no longer needed) */
    memset(cnt, 0, sizeof(int32_t) * (size_t)d->n);
    for (int p = 0; p < np; ++p) {
        if (++cnt[nw->i[p]] > d->inc_k || ++cnt[nw->j[p]] > d->inc_k) return GF_ERR_CAPACITY;
    }
    const int K = d->inc_k;
    d->chunk_cost[0] = 0;
    for (int c = 0; c < d->np / GF_W; ++c) {
        int kmax = 0;
        for (int l = 0; l < GF_W; ++l) {
            int i = c * GF_W + l;
            int ci = i < d->n ? cnt[i] : 0;
            d->inc_cnt[i] = (float)ci;
            if (ci > kmax) kmax = ci;
        }
        d->chunk_kmax[c] = kmax;
        /* cost of the chunk in the particle pass: its incidence slots plus
         * about four slots' worth of walls and integration */
        d->chunk_cost[c + 1] = d->chunk_cost[c] + kmax + 4;
    }
    memset(cnt, 0, sizeof(int32_t) * (size_t)d->n);
    for (int p = 0; p < np; ++p) {           /* ascending pair order in every particle's slots */
        int i = nw->i[p], j = nw->j[p];
        size_t si = ((size_t)(i / GF_W) * K + cnt[i]++) * GF_W + i % GF_W;
        size_t sj = ((size_t)(j / GF_W) * K + cnt[j]++) * GF_W + j % GF_W;
        d->inc_t[si] = p; d->inc_sign_t[si] = 1.0f;
        d->inc_t[sj] = p; d->inc_sign_t[sj] = -1.0f;
    }

    d->cur = 1 - d->cur;
    d->npairs = np;
    d->npairs_pad = pad;
    for (int i = 0; i < d->n; ++i) { d->x0[i] = d->x[i]; d->y0[i] = d->y[i]; }
    d->rebuilds++;
    d->need_rebuild = 0;
    return GF_OK;
}
