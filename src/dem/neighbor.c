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
 * Every rebuild renumbers the particles in cell order (see gf_dem_rebuild).
 * History of the tangential spring is carried from the old list to the new
 * one through the permutation: the new pair (a, b) was the old pair
 * (perm[a], perm[b]), found among the old pairs of the lower old index.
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

/* Gathers a per-particle array into the new order through the free buffer
 * *spare and swaps the two: slot k receives old slot perm[k], ghosts stay. */
static void permute_f(const gf_dem *d, float **arr, float **spare, const int32_t *perm)
{
    float *a = *arr, *t = *spare;
    for (int k = 0; k < d->n; ++k) t[k] = a[perm[k]];
    for (int k = d->n; k < d->np; ++k) t[k] = a[k];
    *arr = t;
    *spare = a;
}

/* Tangential spring of the old pair of old particles (oa, ob), seen from oa:
 * the old list keeps it under the lower index, so it flips sign when oa is
 * the higher one (xi is the displacement of the first disk against the
 * second). Zero when the pair is new. */
static inline void old_spring(const gf_pairs *old, int oa, int ob, float *hx, float *hy)
{
    int lo = oa < ob ? oa : ob, hi = oa < ob ? ob : oa;
    for (int q = old->start[lo]; q < old->start[lo + 1]; ++q) {
        if (old->j[q] == hi) {
            float sg = oa < ob ? 1.0f : -1.0f;
            *hx = sg * old->hx[q];
            *hy = sg * old->hy[q];
            return;
        }
    }
    *hx = 0.0f;
    *hy = 0.0f;
}

/*
 * Rebuild with reordering: particles are renumbered in cell order (rows of
 * cells bottom to top, stable within a cell), so that a block of GF_W slots
 * is a patch of the container, the gathers of the pair kernel stay in a few
 * cache lines, and each worker's particles and pairs are a band of the
 * container that the other worker touches only along its edge. The new list
 * is built on positions gathered into cell order; only when it fits are the
 * particle arrays permuted, so a capacity failure leaves the state intact.
 * id[] follows the particles: slot k holds particle id[k].
 */
gf_status gf_dem_rebuild(gf_dem *d)
{
    build_cells(d);
    const int32_t *perm = d->cell_idx;   /* new slot k <- old slot perm[k] */
    const gf_pairs *old = &d->pairs[d->cur];
    gf_pairs *nw = &d->pairs[1 - d->cur];
    const float skin = (float)d->scene.skin;
    float *sx = d->sort_x, *sy = d->sort_y, *sr = d->sort_r;
    for (int k = 0; k < d->n; ++k) {
        int o = perm[k];
        sx[k] = d->x[o]; sy[k] = d->y[o]; sr[k] = d->r[o];
    }
    int np = 0;

    for (int c = 0; c < d->ncx * d->ncy; ++c) {
        const int cx = c % d->ncx, cy = c / d->ncx;
        for (int i = d->cell_start[c]; i < d->cell_start[c + 1]; ++i) {
            nw->start[i] = np;
            const int oi = perm[i];
            const float xi = sx[i], yi = sy[i], ri = sr[i], mi = d->m[oi];
            for (int oy = -1; oy <= 1; ++oy) {
                int yy = cy + oy;
                if (yy < 0 || yy >= d->ncy) continue;
                for (int ox = -1; ox <= 1; ++ox) {
                    int xx = cx + ox;
                    if (xx < 0 || xx >= d->ncx) continue;
                    int cc = yy * d->ncx + xx;
                    int j0 = d->cell_start[cc], j1 = d->cell_start[cc + 1];
                    if (j0 <= i) j0 = i + 1;   /* half list: j > i */
                    for (int j = j0; j < j1; ++j) {
                        float dx = xi - sx[j], dy = yi - sy[j];
                        float cut = ri + sr[j] + skin;
                        if (dx * dx + dy * dy >= cut * cut) continue;
                        if (np >= d->cap_pairs) return GF_ERR_CAPACITY; /* state untouched */
                        const int oj = perm[j];
                        const float mj = d->m[oj];
                        nw->i[np] = i;
                        nw->j[np] = j;
                        nw->meff[np] = mi * mj / (mi + mj);
                        nw->ri[np] = ri;
                        nw->rj[np] = sr[j];
                        old_spring(old, oi, oj, &nw->hx[np], &nw->hy[np]);
                        np++;
                    }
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

    /* the list fits: move the particles to their new slots (x, y, r are
     * already gathered; their old buffers become the spares) */
    for (int k = d->n; k < d->np; ++k) { sx[k] = d->x[k]; sy[k] = d->y[k]; sr[k] = d->r[k]; }
    float *t;
    t = d->x; d->x = sx; d->sort_x = t;
    t = d->y; d->y = sy; d->sort_y = t;
    t = d->r; d->r = sr; d->sort_r = t;
    float **pf[] = { &d->vx, &d->vy, &d->w, &d->m, &d->hdtm, &d->hdti, &d->fx, &d->fy, &d->tq,
                     &d->xlo, &d->ylo, &d->wall_h[0], &d->wall_h[1], &d->wall_h[2], &d->wall_h[3] };
    for (size_t q = 0; q < sizeof pf / sizeof pf[0]; ++q) permute_f(d, pf[q], &d->sort_x, perm);
    for (int k = 0; k < d->n; ++k) d->slot[k] = d->id[perm[k]];   /* slot[] as the spare of id[] */
    int32_t *ti = d->id; d->id = d->slot; d->slot = ti;
    for (int k = 0; k < d->n; ++k) d->slot[d->id[k]] = k;

    d->cur = 1 - d->cur;
    d->npairs = np;
    d->npairs_pad = pad;
    for (int i = 0; i < d->n; ++i) { d->x0[i] = d->x[i]; d->y0[i] = d->y[i]; }
    d->rebuilds++;
    d->need_rebuild = 0;
    return GF_OK;
}
