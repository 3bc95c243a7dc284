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
 *
 * The whole list (grouped by first particle, ascending) is then laid out for
 * the team of workers: worker t holds, in the order of the whole list, every
 * pair that touches its band of particles. A pair across a band boundary is
 * held by both workers, so each sums forces only from entries it computed
 * itself, and every particle sees its pairs in the order of the whole list:
 * the sums, and the bits, do not depend on the team.
 */
#include <string.h>
#include "dem_internal.h"

static inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* Cells of the positions xs, ys (the n real particles). */
static void build_cells(gf_dem *d, const float *xs, const float *ys)
{
    const int ncell = d->ncx * d->ncy;
    int32_t *cs = d->cell_start;
    memset(cs, 0, sizeof(int32_t) * (size_t)(ncell + 1));
    for (int i = 0; i < d->n; ++i) {
        /* float -> int conversion of a huge value (or a NaN) is undefined:
         * clamp in float, NaN to cell 0 */
        float fx = (xs[i] - d->grid_x0) * d->cell_inv;
        float fy = (ys[i] - d->grid_y0) * d->cell_inv;
        fx = !(fx >= 0.0f) ? 0.0f : (fx > (float)(d->ncx - 1) ? (float)(d->ncx - 1) : fx);
        fy = !(fy >= 0.0f) ? 0.0f : (fy > (float)(d->ncy - 1) ? (float)(d->ncy - 1) : fy);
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
    if (!a) return;   /* an array the instance does not keep */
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
    for (int q = old->start[lo]; q < old->stop[lo]; ++q) {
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

static inline int round_w(int v) { return (v + GF_W - 1) / GF_W * GF_W; }

static void copy_pair(gf_pairs *to, int q, const gf_pairs *from, int p)
{
    to->i[q] = from->i[p]; to->j[q] = from->j[p];
    if (GF_HAVE_POLYDISPERSE && to->meff) { to->meff[q] = from->meff[p]; to->ri[q] = from->ri[p]; to->rj[q] = from->rj[p]; }
    if (GF_HAVE_FRICTION && to->hx) { to->hx[q] = from->hx[p]; to->hy[q] = from->hy[p]; }
}

/* ghost pairs (ghosts n and n + 1 are far apart and never touch) */
static void pad_pairs(const gf_dem *d, gf_pairs *P, int from, int to)
{
    for (int p = from; p < to; ++p) {
        P->i[p] = d->n;
        P->j[p] = d->n + 1;
        if (GF_HAVE_POLYDISPERSE && P->meff) { P->meff[p] = 0.5f; P->ri[p] = P->rj[p] = 0.0f; }
        if (GF_HAVE_FRICTION && P->hx) P->hx[p] = P->hy[p] = 0.0f;
    }
}

/* Per-particle pair counts of the whole list G into d->pcell (the cells are
 * no longer needed); GF_ERR_CAPACITY when one exceeds the incidence table. */
static gf_status count_incidence(gf_dem *d, const gf_pairs *G)
{
    int32_t *cnt = d->pcell;
    memset(cnt, 0, sizeof(int32_t) * (size_t)d->n);
    for (int i = 0; i < d->n; ++i)
        for (int p = G->start[i]; p < G->stop[i]; ++p)
            if (++cnt[i] > d->inc_k || ++cnt[G->j[p]] > d->inc_k) return GF_ERR_CAPACITY;
    return GF_OK;
}

/* Pass cost of every chunk (its incidence slots, about four slots of walls
 * and integration) plus its share of the pair kernel, as a prefix sum. */
static void chunk_costs(gf_dem *d, const gf_pairs *G)
{
    const int32_t *cnt = d->pcell;
    d->chunk_cost[0] = 0;
    for (int c = 0; c < d->np / GF_W; ++c) {
        int kmax = 0, own = 0;
        for (int l = 0; l < GF_W; ++l) {
            int i = c * GF_W + l;
            int ci = i < d->n ? cnt[i] : 0;
            d->inc_cnt[i] = (float)ci;
            if (ci > kmax) kmax = ci;
            if (i < d->n) own += G->stop[i] - G->start[i];
        }
        d->chunk_kmax[c] = kmax;
        d->chunk_cost[c + 1] = d->chunk_cost[c] + 2 * (kmax + 4) + (9 * own + GF_W - 1) / GF_W;
    }
}

/* Particle bands from the shares cut_frac of the chunk costs. */
static void cut_bands(gf_dem *d, int nt)
{
    const int chunks = d->np / GF_W;
    const long total = d->chunk_cost[chunks];
    int prev = 0;
    for (int t = 0; t < nt; ++t) {
        int b;
        if (t == nt - 1) {
            b = chunks;
        } else {
            long target = total * d->cut_frac[t + 1] / GF_CUT_ONE;
            int lo = 0, hi = chunks;     /* first chunk boundary with cost >= target */
            while (lo < hi) {
                int m = (lo + hi) / 2;
                if (d->chunk_cost[m] < target) lo = m + 1; else hi = m;
            }
            b = lo < prev ? prev : lo;
        }
        d->part_lo[t] = prev * GF_W;
        d->part_hi[t] = b * GF_W;
        prev = b;
    }
}

/* Entries the layout of G for nt workers takes (with padding). */
static long layout_size(const gf_dem *d, int nt, const gf_pairs *G)
{
    if (nt == 1) return round_w(d->npairs);
    long total = 0;
    for (int t = 0; t < nt; ++t) {
        const int lo = d->part_lo[t], hi = d->part_hi[t] < d->n ? d->part_hi[t] : d->n;
        int cross = 0, own = 0;
        for (int i = 0; i < (lo < d->n ? lo : d->n); ++i)
            for (int p = G->start[i]; p < G->stop[i]; ++p) cross += G->j[p] >= lo && G->j[p] < hi;
        for (int i = lo; i < hi; ++i) own += G->stop[i] - G->start[i];
        total += round_w(cross) + round_w(own);
    }
    return total;
}

/* Lays G out for nt workers into the live buffer and fills the incidence
 * table; with one worker G itself becomes live. The capacity was checked. */
static void lay_out(gf_dem *d, int nt, int g)
{
    gf_pairs *G = &d->pairs[g];
    if (nt == 1) {
        int pad = round_w(d->npairs);
        pad_pairs(d, G, d->npairs, pad);
        d->cur = g;
        d->seg_lo[0] = d->seg_own[0] = 0;
        d->seg_hi[0] = pad;
        d->part_lo[0] = 0;
        d->part_hi[0] = d->np;
    } else {
        gf_pairs *L = &d->pairs[1 - g];
        int q = 0;
        for (int t = 0; t < nt; ++t) {
            const int lo = d->part_lo[t], hi = d->part_hi[t] < d->n ? d->part_hi[t] : d->n;
            d->seg_lo[t] = q;
            for (int i = 0; i < (lo < d->n ? lo : d->n); ++i)
                for (int p = G->start[i]; p < G->stop[i]; ++p)
                    if (G->j[p] >= lo && G->j[p] < hi) copy_pair(L, q++, G, p);
            pad_pairs(d, L, q, round_w(q));
            q = round_w(q);
            d->seg_own[t] = q;
            for (int i = lo; i < hi; ++i) {
                L->start[i] = q;
                for (int p = G->start[i]; p < G->stop[i]; ++p) copy_pair(L, q++, G, p);
                L->stop[i] = q;
            }
            pad_pairs(d, L, q, round_w(q));
            q = round_w(q);
            d->seg_hi[t] = q;
        }
        d->cur = 1 - g;
    }
    d->seg_team = nt;
    /* incidence: every particle's slots in its own worker's entries, in
     * ascending entry order, which is the order of the whole list */
    const gf_pairs *P = &d->pairs[d->cur];
    const int K = d->inc_k;
    int32_t *cnt = d->pcell;
    memset(cnt, 0, sizeof(int32_t) * (size_t)d->n);
    for (int t = 0; t < nt; ++t) {
        const int lo = d->part_lo[t], hi = d->part_hi[t];
        for (int p = d->seg_lo[t]; p < d->seg_hi[t]; ++p) {
            const int e[2] = { P->i[p], P->j[p] };
            if (e[0] >= d->n) continue;          /* padding */
            for (int k = 0; k < 2; ++k) {
                int i = e[k];
                if (i < lo || i >= hi) continue;
                size_t si = ((size_t)(i / GF_W) * K + cnt[i]++) * GF_W + i % GF_W;
                d->inc_t[si] = p;
                d->inc_sign_t[si] = k == 0 ? 1.0f : -1.0f;
            }
        }
        /* The slots past a particle's count: the pass loads them for all
         * GF_W lanes of a chunk and masks them off, so they name the first
         * entry of this worker's own segment. Left as they were (entries of
         * older layouts), they pointed into other workers' segments, whose
         * pair forces those workers write every step: each such load
         * pulled a line from the other core and made its next write miss
         * (bench/README.md, "Two workers: lines that crossed cores"). */
        const int fill = d->seg_lo[t];
        for (int i = lo; i < hi; ++i) {
            const int used = i < d->n ? cnt[i] : 0;
            for (int s = used; s < K; ++s) {
                size_t si = ((size_t)(i / GF_W) * K + s) * GF_W + i % GF_W;
                d->inc_t[si] = fill;
                d->inc_sign_t[si] = 0.0f;
            }
        }
    }
    gf_dem_pass_plan(d);
}

void gf_dem_pass_plan(gf_dem *d)
{
    if (!GF_NEAR || !d->chunk_split) return;   /* a build without window reads sums in one run */
    const int K = d->inc_k, chunks = d->np / GF_W;
    for (int c = 0; c < chunks; ++c) {
        int kj = 0, ki = 0, ok = GF_NEAR;
        long lo = -1, hi = -1;
        long first[GF_W];
        int n1[GF_W];
        for (int l = 0; l < GF_W; ++l) {
            const int k = c * GF_W + l;
            const float cf = d->inc_cnt[k];
            const int cnt = cf >= 0.0f && cf <= (float)K ? (int)cf : 0;
            if ((float)cnt != cf) ok = 0;
            /* slot s of particle k */
            const size_t s0 = (size_t)c * (size_t)K * GF_W + (size_t)l;
            int nj = 0;
            while (nj < cnt && d->inc_sign_t[s0 + (size_t)nj * GF_W] == -1.0f) nj++;
            n1[l] = cnt - nj;
            first[l] = n1[l] > 0 ? d->inc_t[s0 + (size_t)nj * GF_W] : 0;
            for (int s = nj; s < cnt; ++s)
                if (d->inc_sign_t[s0 + (size_t)s * GF_W] != 1.0f || d->inc_t[s0 + (size_t)s * GF_W] != first[l] + (s - nj))
                    ok = 0;
            if (n1[l] > 0) {
                if (lo < 0 || first[l] < lo) lo = first[l];
                if (first[l] + n1[l] > hi) hi = first[l] + n1[l];
            }
            d->inc_nj[k] = (float)nj;
            kj = nj > kj ? nj : kj;
            ki = n1[l] > ki ? n1[l] : ki;
        }
        /* the window: up to 4 GF_W entries from an aligned start, as many
         * vectors as the entries take (nothing is read past the last
         * vector that holds one: entries of another worker's segment are
         * never read) */
        const long wb = lo < 0 ? 0 : lo - lo % GF_W, nvec = (hi - wb + GF_W - 1) / GF_W;
        if (ki > 0 && (lo < 0 || hi - wb > 4 * GF_W)) ok = 0;
        for (int l = 0; l < GF_W; ++l) d->inc_irel[c * GF_W + l] = ok && n1[l] > 0 ? (int32_t)(first[l] - wb) : 0;
        d->chunk_split[4 * c] = kj;
        d->chunk_split[4 * c + 1] = ki;
        d->chunk_split[4 * c + 2] = ok ? (int32_t)wb : -1;
        d->chunk_split[4 * c + 3] = ok && ki > 0 ? (int32_t)nvec : 1;
    }
}

/* Moves the band boundaries towards balance from the waits of the workers
 * since the last rebuild: a worker that waited longer had less to do. The
 * step halves when a boundary turns back and grows while it keeps going, so
 * it settles near balance and still follows a bed that changes. */
static void rebalance(gf_dem *d, int nt)
{
    if (nt != d->seg_team || nt == 1) {
        for (int t = 0; t <= nt; ++t) { d->cut_frac[t] = (int)((long)GF_CUT_ONE * t / nt); d->cut_sign[t] = 0; }
        d->cut_step = GF_CUT_ONE / 64;
        for (int t = 0; t < nt; ++t) d->wait_mark[t] = d->waited[t].spins;
        return;
    }
    int turned = 0, kept = 0;
    long wait[GF_MAX_THREADS];
    for (int t = 0; t < nt; ++t) {
        wait[t] = d->waited[t].spins - d->wait_mark[t];
        d->wait_mark[t] = d->waited[t].spins;
    }
    for (int t = 1; t < nt; ++t) {
        int sg = wait[t - 1] > wait[t] ? 1 : (wait[t] > wait[t - 1] ? -1 : 0);
        if (sg && d->cut_sign[t] == -sg) turned++;
        if (sg && d->cut_sign[t] == sg) kept++;
        int c = d->cut_frac[t] + sg * d->cut_step;
        if (c <= d->cut_frac[t - 1]) c = d->cut_frac[t - 1] + 1;
        if (c >= d->cut_frac[t + 1]) c = d->cut_frac[t + 1] - 1;
        d->cut_frac[t] = c;
        d->cut_sign[t] = sg;
    }
    if (turned) d->cut_step = d->cut_step / 2 > GF_CUT_ONE / 4096 ? d->cut_step / 2 : GF_CUT_ONE / 4096;
    else if (kept) d->cut_step = d->cut_step * 3 / 2 < GF_CUT_ONE / 32 ? d->cut_step * 3 / 2 : GF_CUT_ONE / 32;
}

/* Counts, balances and cuts the bands for the whole list G; fails, before
 * anything is laid out, when the incidence or the layout would overflow. */
static gf_status plan_layout(gf_dem *d, int nt, const gf_pairs *G)
{
    gf_status st = count_incidence(d, G);
    if (st != GF_OK) return st;
    rebalance(d, nt);
    chunk_costs(d, G);
    cut_bands(d, nt);
    return layout_size(d, nt, G) > d->cap_pairs ? GF_ERR_CAPACITY : GF_OK;
}

/*
 * Rebuild with reordering: particles are renumbered in cell order (rows of
 * cells bottom to top, stable within a cell), so that a block of GF_W slots
 * is a patch of the container, the gathers of the pair kernel stay in a few
 * cache lines, and each worker's particles are a band of the container that
 * the other workers touch only along its edges. The new list is built on
 * positions gathered into cell order; only when it fits are the particle
 * arrays permuted, so a capacity failure leaves the state intact.
 * id[] follows the particles: slot k holds particle id[k].
 */
/* The pairs of the positions sx, sy and radii sr (NULL: the one radius of a
 * monodisperse instance), which are in cell order
 * (slot k of the new order is old slot perm[k]), into nw: per first particle
 * in ascending order, with the spring of the old list (or 0 when old is
 * NULL). The number of pairs, or -1 when they exceed the capacity. */
static int list_pairs(const gf_dem *d, const int32_t *perm, const float *sx, const float *sy, const float *sr,
                      const gf_pairs *old, gf_pairs *nw)
{
    const float skin = d->skin;
    /* one radius: no radii to read or pair masses to keep (folded in a
     * build without polydispersity) */
    const int mono = !GF_HAVE_POLYDISPERSE || !sr;
    int np = 0;
    for (int c = 0; c < d->ncx * d->ncy; ++c) {
        const int cx = c % d->ncx, cy = c / d->ncx;
        for (int i = d->cell_start[c]; i < d->cell_start[c + 1]; ++i) {
            nw->start[i] = np;
            const int oi = perm[i];
            const float xi = sx[i], yi = sy[i], ri = mono ? d->mono_r : sr[i], mi = mono ? 0.0f : d->m[oi];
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
                        const float rj = mono ? d->mono_r : sr[j];
                        float cut = ri + rj + skin;
                        if (dx * dx + dy * dy >= cut * cut) continue;
                        if (np >= d->cap_pairs) return -1;
                        const int oj = perm[j];
                        nw->i[np] = i;
                        nw->j[np] = j;
                        if (!mono) {
                            const float mj = d->m[oj];
                            nw->meff[np] = mi * mj / (mi + mj);
                            nw->ri[np] = ri;
                            nw->rj[np] = rj;
                        }
                        if (nw->hx && old) old_spring(old, oi, oj, &nw->hx[np], &nw->hy[np]);
                        else if (nw->hx) nw->hx[np] = nw->hy[np] = 0.0f;
                        np++;
                    }
                }
            }
            nw->stop[i] = np;
        }
    }
    return np;
}

gf_status gf_dem_rebuild(gf_dem *d, int nt)
{
    build_cells(d, d->x, d->y);
    const int32_t *perm = d->cell_idx;   /* new slot k <- old slot perm[k] */
    const gf_pairs *old = &d->pairs[d->cur];
    const int g = 1 - d->cur;
    gf_pairs *nw = &d->pairs[g];
    float *sx = d->sort_x, *sy = d->sort_y, *sr = d->sort_r;
    for (int k = 0; k < d->n; ++k) {
        int o = perm[k];
        sx[k] = d->x[o]; sy[k] = d->y[o];
        if (sr) sr[k] = d->r[o];
    }
    const int np = list_pairs(d, perm, sx, sy, sr, old, nw);
    if (np < 0) return GF_ERR_CAPACITY; /* state untouched */
    /* everything that can fail is checked before the state changes */
    const int npairs_old = d->npairs;
    d->npairs = np;
    gf_status st = plan_layout(d, nt, nw);
    if (st != GF_OK) {
        /* positions, velocities and springs are intact; the bands and
         * incidence counts are not, so the next step rebuilds */
        d->npairs = npairs_old;
        d->need_rebuild = 1;
        return st;
    }

    /* the list fits: move the particles to their new slots (x, y, r are
     * already gathered; their old buffers become the spares) */
    for (int k = d->n; k < d->np; ++k) {
        sx[k] = d->x[k]; sy[k] = d->y[k];
        if (sr) sr[k] = d->r[k];
    }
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

    lay_out(d, nt, g);
    for (int i = 0; i < d->n; ++i) { d->x0[i] = d->x[i]; d->y0[i] = d->y[i]; }
    gf_dem_pack(d);   /* the particles moved to new slots */
    d->rebuilds++;
    d->need_rebuild = 0;
    return GF_OK;
}

gf_status gf_dem_relayout(gf_dem *d, int nt)
{
    if (nt == d->seg_team) return GF_OK;
    const gf_pairs *L = &d->pairs[d->cur];
    const int g = 1 - d->cur;
    gf_pairs *G = &d->pairs[g];
    int q = 0;
    for (int i = 0; i < d->n; ++i) {         /* the whole list: first particles in order */
        int a = L->start[i], b = L->stop[i];
        G->start[i] = q;
        for (int p = a; p < b; ++p) copy_pair(G, q++, L, p);
        G->stop[i] = q;
    }
    gf_status st = plan_layout(d, nt, G);
    if (st != GF_OK) { d->need_rebuild = 1; return st; }
    lay_out(d, nt, g);
    return GF_OK;
}

/*
 * The live list built again from the positions of the last rebuild (x0, y0)
 * in the present order, with zero springs, and laid out for nt workers on
 * the present bands (cut_frac as it is, no rebalancing). x0, y0 are in cell
 * order after a rebuild, so the cells give back the present order and the
 * pair loop the very pairs, in the very order, of that rebuild, and the
 * layout the same entries: this undoes any rebuild or relayout since, once
 * the particle arrays of that time are back (gf_dem_undo_restore; the caller
 * puts the springs back too). GF_ERR_FORMAT when x0, y0 are not in cell order.
 */
gf_status gf_dem_relist(gf_dem *d, int nt)
{
    build_cells(d, d->x0, d->y0);
    for (int k = 0; k < d->n; ++k)
        if (d->cell_idx[k] != k) return GF_ERR_FORMAT;
    const int g = 1 - d->cur;
    gf_pairs *nw = &d->pairs[g];
    const int np = list_pairs(d, d->cell_idx, d->x0, d->y0, d->r, NULL, nw);
    if (np < 0) return GF_ERR_CAPACITY;
    d->npairs = np;
    gf_status st = count_incidence(d, nw);
    if (st != GF_OK) return st;
    chunk_costs(d, nw);
    cut_bands(d, nt);
    if (layout_size(d, nt, nw) > d->cap_pairs) return GF_ERR_CAPACITY;
    lay_out(d, nt, g);
    return GF_OK;
}
