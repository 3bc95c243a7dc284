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
 *
 * A block is restored only when it holds a state a run of the instance can
 * reach (state_valid): a sound checksum says the bytes are those written,
 * not that a writer wrote them. Beyond the counts and indices, every value
 * the next steps read is checked, so that no block makes them leave the
 * container or divide by what placement never gives (tests/fuzz/
 * fuzz_checkpoint.c tries): see state_valid, and incidence_valid for the
 * table through which the particle pass sums the pair forces.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "dem_internal.h"

static const double CK_PI = 3.14159265358979323846;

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
    float max_overlap;
    int32_t pad1;
    int32_t seg_lo[GF_MAX_THREADS], seg_own[GF_MAX_THREADS], seg_hi[GF_MAX_THREADS];
    int32_t part_lo[GF_MAX_THREADS], part_hi[GF_MAX_THREADS];
    int32_t cut_frac[GF_MAX_THREADS + 1], cut_sign[GF_MAX_THREADS + 1];
    int64_t wait_mark[GF_MAX_THREADS], waited[GF_MAX_THREADS];
} ck_scalars;
/* no padding but pad0 and pad1, which the writer zeroes and restore checks:
 * a restored block's scalars are the ones its own checkpoint writes */
_Static_assert(sizeof(ck_scalars) == 3 * 8 + 8 * 4 + 6 * 8 + 2 * 4 + (5 * GF_MAX_THREADS + 2 * (GF_MAX_THREADS + 1)) * 4 +
                                         2 * GF_MAX_THREADS * 8,
               "ck_scalars has padding of its own");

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
    uint64_t h = fnv(fnv(FNV0, v, sizeof v), k, sizeof k);
    /* a settling friction of its own (most scenes settle at mu: their
     * fingerprints stay as they were) */
    const double smu = gf_scene_settle_mu(s);
    return smu != s->mu ? fnv(h, &smu, sizeof smu) : h;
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
    c.ke = gf_ff_double(d->ke); c.ke_rot = gf_ff_double(d->ke_rot); c.com_y = d->com_y; c.total_mass = d->total_mass;
    c.sum_ke = gf_ff_double(d->sum_ke); c.sum_com_y = gf_ff_double(d->sum_com_y); c.max_overlap = d->max_overlap;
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

static int same_bits(double a, double b)
{
    uint64_t ua, ub;
    memcpy(&ua, &a, sizeof a);
    memcpy(&ub, &b, sizeof b);
    return ua == ub;
}

/* The scalars are those a run of this instance can reach: counts within the
 * capacities, the bands in order. */
static int scalars_valid(const gf_dem *d, const ck_scalars *c)
{
    if (c->seg_team < 1 || c->seg_team > GF_MAX_THREADS) return 0;
    if (c->entries < 0 || c->entries > d->cap_pairs || c->entries % GF_W) return 0;
    if (c->npairs < 0 || c->npairs > c->entries) return 0;
    if (c->step < 0 || c->driven_steps < 0 || c->driven_steps > c->step || c->rebuilds < 0) return 0;
    if ((c->need_rebuild | 1) != 1 || (c->forces_valid | 1) != 1 || c->pad0 || c->pad1) return 0;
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
    if (prev != c->entries || pprev != d->np) return 0;
    /* counters far from overflowing as steps go on (2^62 steps, or spins,
     * are beyond any run), the figures finite */
    const int64_t far = (int64_t)1 << 62;
    if (c->step >= far || c->rebuilds >= far || c->contacts < 0) return 0;
    if (!isfinite(c->total_mass)) return 0;
    /* the others the step holds in float pairs (ke, ke_rot, the sums) or
     * floats (com_y): within float's range, and each one a value it can
     * hold, so that the state's own checkpoint gives the same bytes (a
     * double below float's range, or of more bits than a pair carries, is
     * refused; a checkpoint of this build always round-trips) */
    const double pairs[] = { c->ke, c->ke_rot, c->sum_ke, c->sum_com_y };
    for (size_t k = 0; k < sizeof pairs / sizeof pairs[0]; ++k)
        if (!(fabs(pairs[k]) <= (double)FLT_MAX) || !same_bits(gf_ff_double(gf_ff_of(pairs[k])), pairs[k])) return 0;
    if (!(fabs(c->com_y) <= (double)FLT_MAX) || !same_bits((double)(float)c->com_y, c->com_y)) return 0;
    if (!(fabs(c->max_overlap) <= (double)FLT_MAX)) return 0;
    /* the team's load balance (neighbor.c, rebalance and cut_bands): shares
     * ascending from 0 to GF_CUT_ONE over the layout's team, directions of
     * -1, 0, 1, a step within the range rebalance keeps, waits counted up */
    if (c->cut_frac[0] != 0 || c->cut_frac[c->seg_team] != GF_CUT_ONE) return 0;
    for (int t = 1; t <= c->seg_team; ++t)
        if (c->cut_frac[t] <= c->cut_frac[t - 1]) return 0;
    for (int t = 0; t <= GF_MAX_THREADS; ++t)
        if (c->cut_sign[t] < -1 || c->cut_sign[t] > 1) return 0;
    if (c->cut_step < GF_CUT_ONE / 4096 || c->cut_step > GF_CUT_ONE / 32) return 0;
    for (int t = 0; t < GF_MAX_THREADS; ++t)
        if (c->waited[t] < 0 || c->waited[t] >= far || c->wait_mark[t] < 0 || c->wait_mark[t] > c->waited[t]) return 0;
    return 1;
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

/* The block's copy of the instance's array p (NULL for an array the
 * instance does not keep), among the ns sections that start at in. */
static const unsigned char *in_block(const ck_section *sec, int ns, const unsigned char *in, const void *p)
{
    if (!p) return NULL;
    for (int q = 0; q < ns; ++q) {
        if (sec[q].p == p) return in;
        in += sec[q].bytes;
    }
    return NULL;
}
static float fl_at(const unsigned char *a, int k) { float v; memcpy(&v, a + 4u * (size_t)k, 4); return v; }
static int32_t i32_at(const unsigned char *a, int k) { int32_t v; memcpy(&v, a + 4u * (size_t)k, 4); return v; }
static int all_finite_at(const unsigned char *a, int n)
{
    for (int k = 0; k < n; ++k)
        if (!isfinite(fl_at(a, k))) return 0;
    return 1;
}

/*
 * The state is one a run of this instance can hold (what the next steps
 * read, from the block, before anything is copied):
 *  - every per-particle and live-pair float finite;
 *  - each ghost slot as init left it (no step changes one): its own id (so
 *    the first n slots hold the n particles, the ids being a permutation),
 *    far outside at rest, with radius, mass, dt/(2m) and dt/(2I) 0, no
 *    drift residual;
 *  - radii within the scene's diameters, and mass, dt/(2m), dt/(2I) those
 *    placement gives the radius, bit for bit;
 *  - every centre within the walls at the block's step (an overlap of at
 *    most the radius, as gf_dem_set_particles places within max_overlap);
 *  - no disk fast enough to pass a wall head on: speed, and the spin's
 *    surface speed, at most V = r_min sqrt(kn / m_max), and the stored
 *    forces (when the next step kicks with them) change no speed by more;
 *  - drift residuals (xlo, ylo) of a rounding, at most FLT_EPSILON (|x| + 1);
 *  - every live entry a pair of real particles i < j, or the padding pair
 *    (n, n + 1), with the radii and pair mass of its two disks.
 */
static int state_valid(const gf_dem *d, const ck_scalars *c, const unsigned char *in)
{
    ck_section sec[CK_MAX_SECTIONS];
    const int ns = sections(d, c->entries, sec), n = d->n, np = d->np, e = c->entries;
    const gf_pairs *P = &d->pairs[d->cur];
#define AT(arr) in_block(sec, ns, in, (arr))
    const unsigned char *x = AT(d->x), *y = AT(d->y), *vx = AT(d->vx), *vy = AT(d->vy), *w = AT(d->w),
                        *r = AT(d->r), *m = AT(d->m), *hdtm = AT(d->hdtm), *hdti = AT(d->hdti), *fx = AT(d->fx),
                        *fy = AT(d->fy), *tq = AT(d->tq), *x0 = AT(d->x0), *y0 = AT(d->y0), *xlo = AT(d->xlo),
                        *ylo = AT(d->ylo), *id = AT(d->id), *pi = AT(P->i), *pj = AT(P->j), *meff = AT(P->meff),
                        *ri = AT(P->ri), *rj = AT(P->rj);
    const float *part[] = { d->x, d->y, d->vx, d->vy, d->w, d->r, d->m, d->hdtm, d->hdti, d->fx, d->fy, d->tq,
                            d->x0, d->y0, d->xlo, d->ylo, d->wall_h[0], d->wall_h[1], d->wall_h[2], d->wall_h[3] };
    for (size_t a = 0; a < sizeof part / sizeof part[0]; ++a)
        if (part[a] && !all_finite_at(AT(part[a]), np)) return 0;
    const float *pair[] = { P->meff, P->ri, P->rj, d->pfx, d->pfy, d->ptq, P->hx, P->hy };
    for (size_t a = 0; a < sizeof pair / sizeof pair[0]; ++a)
        if (pair[a] && !all_finite_at(AT(pair[a]), e)) return 0;
    if (!x || !y || !vx || !vy || !fx || !fy || !x0 || !y0 || !xlo || !ylo || !id || !pi || !pj) return 0;
#undef AT
    const gf_scene *s = &d->scene;
    for (int k = n; k < np; ++k) {
        const float gx = -1.0e6f * (float)(1 + k - n);
        if (i32_at(id, k) != k || fl_at(x, k) != gx || fl_at(y, k) != gx || fl_at(x0, k) != gx ||
            fl_at(y0, k) != gx || fl_at(vx, k) != 0.0f || fl_at(vy, k) != 0.0f || fl_at(xlo, k) != 0.0f ||
            fl_at(ylo, k) != 0.0f || (w && fl_at(w, k) != 0.0f) || (r && fl_at(r, k) != 0.0f) ||
            (m && fl_at(m, k) != 0.0f) || (hdtm && fl_at(hdtm, k) != 0.0f) || (hdti && fl_at(hdti, k) != 0.0f))
            return 0;
    }
    const double rmin = 0.5 * s->diameter_min, rmax = 0.5 * s->diameter_max;
    const double vmax = rmin * sqrt(s->kn / (s->areal_density * CK_PI * rmax * rmax));
    const gf_wall_state ws = gf_dem_walls_at(d, (long)c->step);
    for (int k = 0; k < n; ++k) {
        const float rk = r ? fl_at(r, k) : d->mono_r;
        float mk = d->mono_m, hm = d->mono_hdtm, hi = d->mono_hdti;
        if (r) {
            if (!(rk >= (float)rmin * (1.0f - 1e-6f) && rk <= (float)rmax * (1.0f + 1e-6f))) return 0;
            /* disk_of (dem.c) of the diameter 2 r */
            const double rd = 0.5 * (double)(2.0f * rk), md = s->areal_density * CK_PI * rd * rd;
            mk = (float)md;
            hm = (float)(0.5 * s->dt / md);
            hi = (float)(0.5 * s->dt / (0.5 * md * rd * rd));
            if (!m || !hdtm || fl_at(m, k) != mk || fl_at(hdtm, k) != hm || (hdti && fl_at(hdti, k) != hi)) return 0;
        }
        const float xk = fl_at(x, k), yk = fl_at(y, k);
        if (!(xk >= ws.left_x && xk <= ws.right_x && yk >= ws.floor_y && (d->lid_y <= 0.0f || yk <= ws.lid_y))) return 0;
        const double u = fl_at(vx, k), v = fl_at(vy, k), wk = w ? (double)fl_at(w, k) * rk : 0.0;
        if (!(u * u + v * v <= vmax * vmax && fabs(wk) <= vmax)) return 0;
        if (c->forces_valid) {
            const double ku = (double)fl_at(fx, k) * hm, kv = (double)fl_at(fy, k) * hm;
            const double kw = tq && w ? (double)fl_at(tq, k) * hi * rk : 0.0;
            if (!(ku * ku + kv * kv <= vmax * vmax && fabs(kw) <= vmax)) return 0;
        }
        if (!(fabsf(fl_at(xlo, k)) <= FLT_EPSILON * (fabsf(xk) + 1.0f) &&
              fabsf(fl_at(ylo, k)) <= FLT_EPSILON * (fabsf(yk) + 1.0f)))
            return 0;
    }
    for (int q = 0; q < e; ++q) {
        const int32_t a = i32_at(pi, q), b = i32_at(pj, q);
        if (a == n && b == n + 1) {
            if (meff && (fl_at(meff, q) != 0.5f || fl_at(ri, q) != 0.0f || fl_at(rj, q) != 0.0f)) return 0;
            continue;
        }
        if (!(a >= 0 && a < b && b < n)) return 0;
        if (meff && r) {
            const float ma = fl_at(m, a), mb = fl_at(m, b);
            if (fl_at(ri, q) != fl_at(r, a) || fl_at(rj, q) != fl_at(r, b) || fl_at(meff, q) != ma * mb / (ma + mb))
                return 0;
        }
    }
    return 1;
}

/*
 * The incidence table is the one the layout of the block's list gives
 * (neighbor.c, lay_out), unless the next step rebuilds the list, and the
 * table with it, before it reads it (need_rebuild; a failed rebuild leaves
 * the counts of a list that was never laid out). The particle pass sums
 * slot s of particle k as sign * (pair force of entry inc_t), so a slot of
 * another entry, or a sign other than +1 where k is the entry's first disk
 * and -1 where it is the second, gives a disk a force no contact exerts
 * (a sign of -1e33 throws it out of the box in one step). Exactly:
 *  - the count of a real particle an integer of 0 .. K, of a ghost 0, and
 *    each chunk's largest count its chunk_kmax;
 *  - the slots of particle k of band t name, in strictly ascending order,
 *    entries of worker t's segment [seg_lo, seg_hi) that have k as an end,
 *    with its sign;
 *  - as many slots in all as the segments hold ends of real pairs within
 *    their own band.
 * Slots name distinct (entry, end) couples (ascending within a particle,
 * and an end names its particle), so the last count makes them all the
 * couples: the table lay_out writes, slot for slot.
 */
static int incidence_valid(const gf_dem *d, const ck_scalars *c, const unsigned char *in)
{
    if (c->need_rebuild) return 1;
    ck_section sec[CK_MAX_SECTIONS];
    const int ns = sections(d, c->entries, sec), n = d->n, K = d->inc_k;
    const gf_pairs *P = &d->pairs[d->cur];
    const unsigned char *pi = in_block(sec, ns, in, P->i), *pj = in_block(sec, ns, in, P->j),
                        *it = in_block(sec, ns, in, d->inc_t), *sg = in_block(sec, ns, in, d->inc_sign_t),
                        *cnt = in_block(sec, ns, in, d->inc_cnt), *kmax = in_block(sec, ns, in, d->chunk_kmax);
    if (!pi || !pj || !it || !sg || !cnt || !kmax) return 0;
    long slots = 0, ends = 0;
    for (int t = 0; t < c->seg_team; ++t) {
        const int lo = c->part_lo[t], hi = c->part_hi[t];
        for (int k = lo; k < hi; ++k) {
            const float cf = fl_at(cnt, k);
            if (!(cf >= 0.0f && cf <= (float)(k < n ? K : 0)) || cf != (float)(int)cf) return 0;
            int prev = c->seg_lo[t] - 1;
            for (int s = 0; s < (int)cf; ++s) {
                const int si = ((k / GF_W) * K + s) * GF_W + k % GF_W, p = i32_at(it, si);
                const float sign = fl_at(sg, si);
                if (!(p > prev && p < c->seg_hi[t])) return 0;
                if (!((i32_at(pi, p) == k && sign == 1.0f) || (i32_at(pj, p) == k && sign == -1.0f))) return 0;
                prev = p;
            }
            slots += (long)cf;
        }
        for (int p = c->seg_lo[t]; p < c->seg_hi[t]; ++p) {
            const int32_t a = i32_at(pi, p), b = i32_at(pj, p);
            if (a >= n) continue;   /* padding */
            ends += (a >= lo && a < hi) + (b >= lo && b < hi);
        }
    }
    if (slots != ends) return 0;
    for (int q = 0; q < d->np / GF_W; ++q) {
        int m = 0;
        for (int l = 0; l < GF_W; ++l) {
            const int v = (int)fl_at(cnt, q * GF_W + l);
            m = v > m ? v : m;
        }
        if (i32_at(kmax, q) != m) return 0;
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
    if (!state_valid(d, &c, in + sizeof h + sizeof c) || !incidence_valid(d, &c, in + sizeof h + sizeof c))
        return GF_ERR_FORMAT;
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
    gf_dem_pass_plan(d);   /* derived from the table, not kept in the block */
    d->step = c.step; d->rebuilds = c.rebuilds; d->driven_steps = c.driven_steps;
    d->need_rebuild = c.need_rebuild; d->forces_valid = c.forces_valid; d->contacts = c.contacts;
    d->npairs = c.npairs; d->seg_team = c.seg_team; d->cut_step = c.cut_step;
    d->ke = gf_ff_of(c.ke); d->ke_rot = gf_ff_of(c.ke_rot); d->com_y = (float)c.com_y; d->total_mass = c.total_mass;
    d->inv_mass = c.total_mass > 0.0 ? (float)(1.0 / c.total_mass) : 0.0f;
    d->sum_ke = gf_ff_of(c.sum_ke); d->sum_com_y = gf_ff_of(c.sum_com_y); d->max_overlap = c.max_overlap;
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
