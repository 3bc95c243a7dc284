/*
 * Checkpoint and restore of the complete DEM state, and the bounded step.
 *
 * A checkpoint is a flat block in the byte order of the machine that wrote
 * it: a header (magic, version, byte-order mark, block size, fingerprint of
 * the scene's physics), the scalar state, the arrays that carry state from
 * one step to the next (particles by slot, the live neighbour list with its
 * springs and pair forces, its layout for the team and the incidence table),
 * and a 64-bit FNV-1a checksum of everything before it. Scratch arrays (the
 * cell list, the gather buffers, the spare halves of the double buffers and
 * the copy kept for a failed call) are not part of it: every step writes them
 * before it reads them. Restoring it into an instance of the same scene
 * continues the run bit for bit, as if it had never stopped.
 */
#include <string.h>
#include "dem_internal.h"

#define CK_MAGIC "GFDEMCK"   /* 7 characters and the NUL */
#define CK_VERSION 1u
#define CK_ENDIAN 0x01020304u

typedef struct ck_header {
    char magic[8];
    uint32_t version, endian;
    uint64_t bytes;        /* the whole block, checksum included */
    uint64_t fingerprint;  /* of the scene's physics and the solver's dimensions */
} ck_header;

/* The scalar state, fixed-width, zeroed before it is filled (padding too). */
typedef struct ck_scalars {
    int64_t step, rebuilds, driven_steps;
    int32_t need_rebuild, forces_valid, contacts, npairs, seg_team, entries, cut_step, pad0;
    double ke, ke_rot, com_y, total_mass, sum_ke, sum_com_y;
    float max_overlap, pad1;
    int32_t seg_lo[GF_MAX_THREADS], seg_own[GF_MAX_THREADS], seg_hi[GF_MAX_THREADS];
    int32_t part_lo[GF_MAX_THREADS], part_hi[GF_MAX_THREADS];
    int32_t cut_frac[GF_MAX_THREADS + 1], cut_sign[GF_MAX_THREADS + 1];
    int64_t wait_mark[GF_MAX_THREADS], waited[GF_MAX_THREADS];
} ck_scalars;

/* One array of the state: where it is and how many bytes. */
typedef struct ck_section { void *p; size_t bytes; } ck_section;
#define CK_MAX_SECTIONS 48

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    return h;
}
static const uint64_t FNV0 = 1469598103934665603ull;

static uint64_t fingerprint(const gf_dem *d)
{
    const gf_scene *s = &d->scene;
    const double v[] = { s->diameter_min, s->diameter_max, s->areal_density, s->kn, s->gamma_n, s->kt,
                         s->gamma_t, s->mu, s->width, s->height, s->gamma, s->period, s->tap_rest, s->g,
                         s->dt, s->settle_time, s->skin };
    const int64_t k[] = { s->count, s->neighbors, (int64_t)s->drive, d->n, d->np, d->cap_pairs, d->inc_k,
                          d->ncx, d->ncy, (int64_t)sizeof(ck_scalars), d->pairs[0].hx != NULL, d->spin, d->mono };
    return fnv(fnv(FNV0, v, sizeof v), k, sizeof k);
}

/* The arrays of the state of d, with e live list entries. */
static int sections(const gf_dem *d, int e, ck_section *o)
{
    const size_t np = (size_t)d->np, fe = sizeof(float) * (size_t)e, fn = sizeof(float) * np;
    const gf_pairs *P = &d->pairs[d->cur];
    int q = 0;
    float *pf[] = { d->x, d->y, d->vx, d->vy, d->w, d->r, d->m, d->hdtm, d->hdti, d->fx, d->fy, d->tq,
                    d->x0, d->y0, d->xlo, d->ylo, d->wall_h[0], d->wall_h[1], d->wall_h[2], d->wall_h[3],
                    d->inc_cnt };
    /* what the instance does not keep (spins, radii, wall springs) is NULL */
    for (size_t a = 0; a < sizeof pf / sizeof pf[0]; ++a)
        if (pf[a]) o[q++] = (ck_section){ pf[a], fn };
    o[q++] = (ck_section){ d->id, sizeof(int32_t) * np };
    o[q++] = (ck_section){ P->i, sizeof(int32_t) * (size_t)e };
    o[q++] = (ck_section){ P->j, sizeof(int32_t) * (size_t)e };
    /* a scene whose pairs keep no tangential springs has no hx, hy; one
     * without spin no ptq; a monodisperse one no meff, ri, rj */
    float *pe[] = { P->meff, P->ri, P->rj, d->pfx, d->pfy, d->ptq, P->hx, P->hy };
    for (size_t a = 0; a < sizeof pe / sizeof pe[0]; ++a)
        if (pe[a]) o[q++] = (ck_section){ pe[a], fe };
    o[q++] = (ck_section){ P->start, sizeof(int32_t) * np };
    o[q++] = (ck_section){ P->stop, sizeof(int32_t) * np };
    o[q++] = (ck_section){ d->inc_t, sizeof(int32_t) * np * (size_t)d->inc_k };
    o[q++] = (ck_section){ d->inc_sign_t, sizeof(float) * np * (size_t)d->inc_k };
    o[q++] = (ck_section){ d->chunk_kmax, sizeof(int32_t) * (np / GF_W) };
    o[q++] = (ck_section){ d->chunk_cost, sizeof(int32_t) * (np / GF_W + 1) };
    return q;
}

static size_t bytes_for(const gf_dem *d, int e)
{
    ck_section sec[CK_MAX_SECTIONS];
    int ns = sections(d, e, sec);
    size_t b = sizeof(ck_header) + sizeof(ck_scalars) + sizeof(uint64_t);
    for (int q = 0; q < ns; ++q) b += sec[q].bytes;
    return b;
}

static int live_entries(const gf_dem *d) { return d->seg_hi[d->seg_team - 1]; }

size_t gf_dem_checkpoint_bytes(const gf_dem *d) { return d ? bytes_for(d, live_entries(d)) : 0; }

gf_status gf_dem_checkpoint(const gf_dem *d, void *buf, size_t size)
{
    if (!d || !buf) return GF_ERR_ARG;
    const int e = live_entries(d);
    const size_t total = bytes_for(d, e);
    if (size < total) return GF_ERR_CAPACITY;
    unsigned char *o = buf;
    ck_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, CK_MAGIC, sizeof h.magic);
    h.version = CK_VERSION;
    h.endian = CK_ENDIAN;
    h.bytes = total;
    h.fingerprint = fingerprint(d);
    memcpy(o, &h, sizeof h);
    o += sizeof h;
    ck_scalars c;
    memset(&c, 0, sizeof c);
    c.step = d->step; c.rebuilds = d->rebuilds; c.driven_steps = d->driven_steps;
    c.need_rebuild = d->need_rebuild; c.forces_valid = d->forces_valid; c.contacts = d->contacts;
    c.npairs = d->npairs; c.seg_team = d->seg_team; c.entries = e; c.cut_step = d->cut_step;
    c.ke = d->ke; c.ke_rot = d->ke_rot; c.com_y = d->com_y; c.total_mass = d->total_mass;
    c.sum_ke = d->sum_ke; c.sum_com_y = d->sum_com_y; c.max_overlap = d->max_overlap;
    for (int t = 0; t < GF_MAX_THREADS; ++t) {
        c.seg_lo[t] = d->seg_lo[t]; c.seg_own[t] = d->seg_own[t]; c.seg_hi[t] = d->seg_hi[t];
        c.part_lo[t] = d->part_lo[t]; c.part_hi[t] = d->part_hi[t];
        c.wait_mark[t] = d->wait_mark[t]; c.waited[t] = d->waited[t].spins;
    }
    for (int t = 0; t <= GF_MAX_THREADS; ++t) { c.cut_frac[t] = d->cut_frac[t]; c.cut_sign[t] = d->cut_sign[t]; }
    memcpy(o, &c, sizeof c);
    o += sizeof c;
    ck_section sec[CK_MAX_SECTIONS];
    const int ns = sections(d, e, sec);
    for (int q = 0; q < ns; ++q) { memcpy(o, sec[q].p, sec[q].bytes); o += sec[q].bytes; }
    uint64_t sum = fnv(FNV0, buf, (size_t)(o - (unsigned char *)buf));
    memcpy(o, &sum, sizeof sum);
    return GF_OK;
}

/* The scalars are those a run of this instance can reach: counts within the
 * capacities, the bands in order. */
static int scalars_valid(const gf_dem *d, const ck_scalars *c)
{
    if (c->seg_team < 1 || c->seg_team > GF_MAX_THREADS) return 0;
    if (c->entries < 0 || c->entries > d->cap_pairs || c->entries % GF_W) return 0;
    if (c->npairs < 0 || c->npairs > c->entries) return 0;
    if (c->step < 0 || c->driven_steps < 0 || c->driven_steps > c->step || c->rebuilds < 0) return 0;
    if ((c->need_rebuild | 1) != 1 || (c->forces_valid | 1) != 1) return 0;
    /* the kernels take entries and particles in blocks of GF_W */
    int prev = 0, pprev = 0;
    for (int t = 0; t < c->seg_team; ++t) {
        if (c->seg_lo[t] != prev || c->seg_own[t] < c->seg_lo[t] || c->seg_hi[t] < c->seg_own[t]) return 0;
        if ((c->seg_own[t] | c->seg_hi[t]) % GF_W) return 0;
        if (c->part_lo[t] != pprev || c->part_hi[t] < c->part_lo[t] || c->part_hi[t] > d->np) return 0;
        if (c->part_hi[t] % GF_W) return 0;
        prev = c->seg_hi[t];
        pprev = c->part_hi[t];
    }
    return prev == c->entries && pprev == d->np;
}

/* Index arrays of the block point inside the instance: slots form a
 * permutation, pair ends are slots, incidence entries are list entries. */
static int indices_valid(gf_dem *d, const ck_section *sec, const unsigned char *in, int e)
{
    const unsigned char *p = in;
    const int32_t *ids = NULL, *pi = NULL, *pj = NULL, *st = NULL, *sp = NULL, *inc = NULL, *kmax = NULL,
                  *cost = NULL;
    const float *cnt = NULL;
    const gf_pairs *P = &d->pairs[d->cur];
    for (int q = 0; q < CK_MAX_SECTIONS && sec[q].p; ++q) {
        if (sec[q].p == d->id) ids = (const int32_t *)p;
        else if (sec[q].p == P->i) pi = (const int32_t *)p;
        else if (sec[q].p == P->j) pj = (const int32_t *)p;
        else if (sec[q].p == P->start) st = (const int32_t *)p;
        else if (sec[q].p == P->stop) sp = (const int32_t *)p;
        else if (sec[q].p == d->inc_t) inc = (const int32_t *)p;
        else if (sec[q].p == d->chunk_kmax) kmax = (const int32_t *)p;
        else if (sec[q].p == d->chunk_cost) cost = (const int32_t *)p;
        else if (sec[q].p == d->inc_cnt) cnt = (const float *)p;
        p += sec[q].bytes;
    }
    /* pcell is scratch (written before every read): it marks the slots seen */
    int32_t *seen = d->pcell;
    memset(seen, 0, sizeof(int32_t) * (size_t)d->np);
    for (int k = 0; k < d->np; ++k) {
        int32_t v;
        memcpy(&v, &ids[k], sizeof v);
        if (v < 0 || v >= d->np || seen[v]) return 0;
        seen[v] = 1;
    }
    for (int q = 0; q < e; ++q) {
        int32_t a, b;
        memcpy(&a, &pi[q], sizeof a);
        memcpy(&b, &pj[q], sizeof b);
        if (a < 0 || a >= d->np || b < 0 || b >= d->np) return 0;
    }
    for (int k = 0; k < d->np; ++k) {
        int32_t a, b;
        memcpy(&a, &st[k], sizeof a);
        memcpy(&b, &sp[k], sizeof b);
        if (a < 0 || b < a || b > e) return 0;
    }
    const size_t ni = (size_t)d->np * (size_t)d->inc_k;
    for (size_t k = 0; k < ni; ++k) {
        int32_t a;
        memcpy(&a, &inc[k], sizeof a);
        if (a < 0 || a >= d->cap_pairs) return 0;   /* slots beyond a count may be stale */
    }
    /* incidence counts and their chunk maxima within the K slots a particle
     * has; chunk costs ascending from 0 */
    for (int k = 0; k < d->np; ++k) {
        float v;
        memcpy(&v, &cnt[k], sizeof v);
        if (!(v >= 0.0f && v <= (float)d->inc_k) || v != (float)(int)v) return 0;
    }
    int32_t c0 = 0;
    memcpy(&c0, cost, sizeof c0);
    if (c0 != 0) return 0;
    for (int c = 0; c < d->np / GF_W; ++c) {
        int32_t m, a, b;
        memcpy(&m, &kmax[c], sizeof m);
        memcpy(&a, &cost[c], sizeof a);
        memcpy(&b, &cost[c + 1], sizeof b);
        if (m < 0 || m > d->inc_k || b < a) return 0;
    }
    return 1;
}

gf_status gf_dem_checkpoint_check(const gf_dem *d, const void *buf, size_t size)
{
    if (!d || !buf) return GF_ERR_ARG;
    const unsigned char *in = buf;
    ck_header h;
    if (size < sizeof h + sizeof(ck_scalars) + sizeof(uint64_t)) return GF_ERR_FORMAT;
    memcpy(&h, in, sizeof h);
    if (memcmp(h.magic, CK_MAGIC, sizeof h.magic) || h.version != CK_VERSION || h.endian != CK_ENDIAN ||
        h.bytes != size)
        return GF_ERR_FORMAT;
    uint64_t sum;
    memcpy(&sum, in + size - sizeof sum, sizeof sum);
    if (fnv(FNV0, in, size - sizeof sum) != sum) return GF_ERR_FORMAT;
    if (h.fingerprint != fingerprint(d)) return GF_ERR_ARG;
    ck_scalars c;
    memcpy(&c, in + sizeof h, sizeof c);
    if (!scalars_valid(d, &c) || bytes_for(d, c.entries) != size) return GF_ERR_FORMAT;
    return GF_OK;
}

gf_status gf_dem_restore(gf_dem *d, const void *buf, size_t size)
{
    gf_status st = gf_dem_checkpoint_check(d, buf, size);
    if (st != GF_OK) return st;
    const unsigned char *in = (const unsigned char *)buf + sizeof(ck_header);
    ck_scalars c;
    memcpy(&c, in, sizeof c);
    in += sizeof c;
    ck_section sec[CK_MAX_SECTIONS + 1];
    memset(sec, 0, sizeof sec);
    const int ns = sections(d, c.entries, sec);
    if (!indices_valid(d, sec, in, c.entries)) return GF_ERR_FORMAT;
    /* everything is checked: from here on nothing fails */
    for (int q = 0; q < ns; ++q) { memcpy(sec[q].p, in, sec[q].bytes); in += sec[q].bytes; }
    for (int k = 0; k < d->np; ++k) d->slot[d->id[k]] = k;
    d->step = c.step; d->rebuilds = c.rebuilds; d->driven_steps = c.driven_steps;
    d->need_rebuild = c.need_rebuild; d->forces_valid = c.forces_valid; d->contacts = c.contacts;
    d->npairs = c.npairs; d->seg_team = c.seg_team; d->cut_step = c.cut_step;
    d->ke = c.ke; d->ke_rot = c.ke_rot; d->com_y = c.com_y; d->total_mass = c.total_mass;
    d->sum_ke = c.sum_ke; d->sum_com_y = c.sum_com_y; d->max_overlap = c.max_overlap;
    for (int t = 0; t < GF_MAX_THREADS; ++t) {
        d->seg_lo[t] = c.seg_lo[t]; d->seg_own[t] = c.seg_own[t]; d->seg_hi[t] = c.seg_hi[t];
        d->part_lo[t] = c.part_lo[t]; d->part_hi[t] = c.part_hi[t];
        d->wait_mark[t] = c.wait_mark[t]; d->waited[t].spins = c.waited[t];
    }
    for (int t = 0; t <= GF_MAX_THREADS; ++t) { d->cut_frac[t] = c.cut_frac[t]; d->cut_sign[t] = c.cut_sign[t]; }
    /* the spare halves of the double buffers hold the ghosts as every
     * buffer does (a step writes only the real particles' slots) */
    float *alt[] = { d->x_alt, d->y_alt, d->vx_alt, d->vy_alt, d->w_alt };
    const float *cur[] = { d->x, d->y, d->vx, d->vy, d->w };
    for (int a = 0; a < 5; ++a)
        if (alt[a])
            for (int k = d->n; k < d->np; ++k) alt[a][k] = cur[a][k];
    d->undo.layout_saved = 0;
    d->undo.refused = GF_OK;
    return GF_OK;
}

/* Work of one step: the live list entries and the particles. */
static long step_cost(const gf_dem *d) { return (long)live_entries(d) + d->n; }

gf_status gf_dem_advance(gf_dem *d, long steps_wanted, long budget, long *steps_done)
{
    if (steps_done) *steps_done = 0;
    if (!d || steps_wanted < 0 || budget < 0) return GF_ERR_ARG;
    long done = 0, spent = 0;
    while (done < steps_wanted) {
        const long cost = step_cost(d);
        if (spent + cost > budget) break;
        gf_status st = gf_dem_step(d, 1);
        if (st != GF_OK) { if (steps_done) *steps_done = done; return st; }
        spent += cost;
        done++;
    }
    if (steps_done) *steps_done = done;
    return done < steps_wanted ? GF_ERR_BUDGET : GF_OK;
}
