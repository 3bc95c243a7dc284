/*
 * Non-finite input and failed calls: every stepping call that fails returns
 * a status and leaves the state it began with, bit for bit.
 *
 * DEM: a NaN or an infinity put into a position, velocity, spin, radius or
 * stored force is refused by gf_dem_step (one and two workers) before
 * anything changes. A state that is finite but runs out of range within the
 * call (a spin near FLT_MAX, NaN in the next friction force), after the call
 * has rebuilt the neighbour list, and a call whose list overflows, are undone:
 * particles, springs, pair forces, figures, time and the neighbour list
 * itself (same pairs, same order) are those of the call's start, and a run
 * that went through the failure ends with the same bits as one that never
 * tried. The snapshot compares every array of the instance and its figures
 * bitwise (NaN payloads included), which is the independent result here.
 * Fields: a non-finite particle value adds nothing. Hydrodynamics: a
 * non-finite (or overflowing) density or velocity changes nothing.
 */
#include <check.h>
#include "check_main.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "dem/dem_internal.h"
#include "builders.h"

static void *dup(const void *p, size_t n)
{
    void *q = malloc(n ? n : 1);
    ck_assert_ptr_nonnull(q);
    if (n) memcpy(q, p, n);
    return q;
}

static int same(const void *a, const void *b, size_t n) { return n == 0 || memcmp(a, b, n) == 0; }

/* ---- DEM snapshots ----------------------------------------------------- */

enum { SN_X, SN_Y, SN_VX, SN_VY, SN_W, SN_R, SN_M, SN_HDTM, SN_HDTI, SN_FX, SN_FY, SN_TQ, SN_XLO, SN_YLO,
       SN_X0, SN_Y0, SN_WALL, SN_PART = SN_WALL + GF_WALLS };
static const char *sn_names[SN_PART] = { "x", "y", "vx", "vy", "w", "r", "m", "hdtm", "hdti", "fx", "fy", "tq",
                                         "xlo", "ylo", "x0", "y0", "wall_h[floor]", "wall_h[left]",
                                         "wall_h[right]", "wall_h[lid]" };

typedef struct dem_snap {
    int np, n, entries, npairs, seg_team, need_rebuild, forces_valid, inc_k;
    float *part[SN_PART];
    int32_t *id, *slot;
    /* the live list: entries, first particles' ranges, incidence in use */
    int32_t *pi, *pj, *start, *stop;
    float *meff, *ri, *rj, *hx, *hy, *pfx, *pfy, *ptq, *inc_cnt;
    int32_t *inc_t;
    float *inc_sign;
    int seg_lo[GF_MAX_THREADS], seg_own[GF_MAX_THREADS], seg_hi[GF_MAX_THREADS];
    int part_lo[GF_MAX_THREADS], part_hi[GF_MAX_THREADS];
    gf_dem_stats st;
} dem_snap;

static dem_snap snap(const gf_dem *d)
{
    dem_snap s;
    memset(&s, 0, sizeof s);
    s.np = d->np; s.n = d->n; s.npairs = d->npairs; s.seg_team = d->seg_team; s.inc_k = d->inc_k;
    s.entries = d->seg_hi[d->seg_team - 1];
    s.need_rebuild = d->need_rebuild; s.forces_valid = d->forces_valid;
    const float *p[SN_PART] = { d->x, d->y, d->vx, d->vy, d->w, d->r, d->m, d->hdtm, d->hdti, d->fx, d->fy, d->tq,
                                d->xlo, d->ylo, d->x0, d->y0, d->wall_h[0], d->wall_h[1], d->wall_h[2], d->wall_h[3] };
    const size_t fb = sizeof(float) * (size_t)d->np, ib = sizeof(int32_t) * (size_t)d->np;
    for (int q = 0; q < SN_PART; ++q) s.part[q] = dup(p[q], fb);
    s.id = dup(d->id, ib);
    s.slot = dup(d->slot, ib);
    const gf_pairs *P = &d->pairs[d->cur];
    const size_t e = (size_t)s.entries, ef = sizeof(float) * e, ei = sizeof(int32_t) * e;
    s.pi = dup(P->i, ei); s.pj = dup(P->j, ei);
    s.meff = dup(P->meff, ef); s.ri = dup(P->ri, ef); s.rj = dup(P->rj, ef);
    s.hx = dup(P->hx, ef); s.hy = dup(P->hy, ef);
    s.pfx = dup(d->pfx, ef); s.pfy = dup(d->pfy, ef); s.ptq = dup(d->ptq, ef);
    s.start = dup(P->start, sizeof(int32_t) * (size_t)d->n);
    s.stop = dup(P->stop, sizeof(int32_t) * (size_t)d->n);
    s.inc_cnt = dup(d->inc_cnt, fb);
    /* incidence slots in use only (the others are stale by design) */
    const size_t K = (size_t)d->inc_k;
    s.inc_t = calloc((size_t)d->np * K, sizeof(int32_t));
    s.inc_sign = calloc((size_t)d->np * K, sizeof(float));
    ck_assert(s.inc_t && s.inc_sign);
    if (!d->need_rebuild)
        for (int i = 0; i < d->n; ++i)
            for (int k = 0; k < (int)d->inc_cnt[i]; ++k) {
                size_t at = ((size_t)(i / GF_W) * K + k) * GF_W + i % GF_W;
                s.inc_t[at] = d->inc_t[at];
                s.inc_sign[at] = d->inc_sign_t[at];
            }
    memcpy(s.seg_lo, d->seg_lo, sizeof s.seg_lo);
    memcpy(s.seg_own, d->seg_own, sizeof s.seg_own);
    memcpy(s.seg_hi, d->seg_hi, sizeof s.seg_hi);
    memcpy(s.part_lo, d->part_lo, sizeof s.part_lo);
    memcpy(s.part_hi, d->part_hi, sizeof s.part_hi);
    s.st = gf_dem_get_stats(d);
    return s;
}

static void snap_free(dem_snap *s)
{
    for (int q = 0; q < SN_PART; ++q) free(s->part[q]);
    void *p[] = { s->id, s->slot, s->pi, s->pj, s->start, s->stop, s->meff, s->ri, s->rj, s->hx, s->hy, s->pfx,
                  s->pfy, s->ptq, s->inc_cnt, s->inc_t, s->inc_sign };
    for (size_t q = 0; q < sizeof p / sizeof p[0]; ++q) free(p[q]);
}

/* NULL when equal, else the name of the first difference */
static const char *snap_diff(const dem_snap *a, const dem_snap *b)
{
    if (a->np != b->np || a->n != b->n) return "particle count";
    if (a->npairs != b->npairs) return "npairs";
    if (a->entries != b->entries) return "live list entries";
    if (a->seg_team != b->seg_team) return "seg_team";
    if (a->need_rebuild != b->need_rebuild) return "need_rebuild";
    if (a->forces_valid != b->forces_valid) return "forces_valid";
    const size_t fb = sizeof(float) * (size_t)a->np, ib = sizeof(int32_t) * (size_t)a->np;
    for (int q = 0; q < SN_PART; ++q)
        if (!same(a->part[q], b->part[q], fb)) return sn_names[q];
    if (!same(a->id, b->id, ib)) return "id";
    if (!same(a->slot, b->slot, ib)) return "slot";
    const size_t e = (size_t)a->entries, ef = sizeof(float) * e, ei = sizeof(int32_t) * e;
    if (!same(a->pi, b->pi, ei) || !same(a->pj, b->pj, ei)) return "pair indices";
    if (!same(a->meff, b->meff, ef) || !same(a->ri, b->ri, ef) || !same(a->rj, b->rj, ef)) return "pair constants";
    if (!same(a->hx, b->hx, ef) || !same(a->hy, b->hy, ef)) return "tangential springs";
    if (!same(a->pfx, b->pfx, ef) || !same(a->pfy, b->pfy, ef) || !same(a->ptq, b->ptq, ef)) return "pair forces";
    if (!a->need_rebuild) {
        if (!same(a->start, b->start, sizeof(int32_t) * (size_t)a->n) ||
            !same(a->stop, b->stop, sizeof(int32_t) * (size_t)a->n))
            return "pair ranges";
        if (!same(a->inc_cnt, b->inc_cnt, fb)) return "incidence counts";
        const size_t K = (size_t)a->inc_k * (size_t)a->np;
        if (!same(a->inc_t, b->inc_t, sizeof(int32_t) * K) || !same(a->inc_sign, b->inc_sign, sizeof(float) * K))
            return "incidence";
    }
    const size_t sb = sizeof(int) * (size_t)a->seg_team;
    if (!same(a->seg_lo, b->seg_lo, sb) || !same(a->seg_own, b->seg_own, sb) || !same(a->seg_hi, b->seg_hi, sb) ||
        !same(a->part_lo, b->part_lo, sb) || !same(a->part_hi, b->part_hi, sb))
        return "worker layout";
    const gf_dem_stats *s = &a->st, *t = &b->st;
#define SAME_FIELD(f) if (!same(&s->f, &t->f, sizeof s->f)) return "stats." #f
    SAME_FIELD(step); SAME_FIELD(time); SAME_FIELD(drive_time); SAME_FIELD(ke); SAME_FIELD(ke_rot);
    SAME_FIELD(com_y); SAME_FIELD(max_overlap); SAME_FIELD(wall_y); SAME_FIELD(wall_x); SAME_FIELD(rebuilds);
    SAME_FIELD(pairs); SAME_FIELD(contacts); SAME_FIELD(driven_steps); SAME_FIELD(mean_ke_driven);
    SAME_FIELD(mean_com_y_driven);
#undef SAME_FIELD
    return NULL;
}

#define ASSERT_INTACT(d, before, what) do { \
        dem_snap after_ = snap(d); \
        const char *diff_ = snap_diff(&(before), &after_); \
        ck_assert_msg(diff_ == NULL, "%s: the state changed (%s)", (what), diff_); \
        snap_free(&after_); \
    } while (0)

#include "test_solver.h"

/* 300 disks falling onto the floor and settling, without drive: contacts
 * with friction, springs on the floor and between disks */
static gf_scene bed_scene(void)
{
    gf_scene s = gf_scene_defaults();
    s.count = 300;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.settle_time = 0.0;
    s.lattice_spacing = 1.21;   /* rows close together: a bed within 30000 steps */
    s.lattice_jitter = 0.002;
    return s;
}

static solver settled_bed(const gf_scene *s, long steps)
{
    solver v = make(s);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    ck_assert_int_eq(gf_dem_step(v.d, steps), GF_OK);
    return v;
}

/* the slot of a particle touching the floor and another particle */
static int floor_slot(const gf_dem *d)
{
    gf_dem_view v = gf_dem_get_view(d);
    const gf_pairs *P = &d->pairs[d->cur];
    for (int p = 0; p < d->seg_hi[0]; ++p) {
        int i = P->i[p], j = P->j[p];
        if (i >= d->n || d->pfx[p] == 0.0f) continue;
        if (v.y[i] < v.r[i]) return i;
        if (v.y[j] < v.r[j]) return j;
    }
    ck_abort_msg("no particle touches the floor and a neighbour");
    return -1;
}

/* ---- DEM: non-finite values in the state ------------------------------- */

START_TEST(test_dem_refuses_nonfinite)
{
    gf_scene s = bed_scene();
    const long settle = 30000;
    solver a = settled_bed(&s, settle), twin = settled_bed(&s, settle);
    gf_dem *d = a.d;
    const int k = floor_slot(d);
    const float bad[3] = { NAN, INFINITY, -INFINITY };
    const char *bad_name[3] = { "NaN", "+inf", "-inf" };
    const char *target[] = { "x", "y", "vx", "vy", "w (spin)", "r (radius)", "fx (stored force)",
                             "tq (stored torque)" };
    int cases = 0;
    for (size_t t = 0; t < sizeof target / sizeof target[0]; ++t)
        for (int b = 0; b < 3; ++b)
            for (int workers = 1; workers <= TEAM; ++workers) {
                char what[96];
                snprintf(what, sizeof what, "%s = %s at slot %d, %d worker(s)", target[t], bad_name[b], k, workers);
                /* the arrays move at a rebuild: take them afresh */
                float *arrs[] = { d->x, d->y, d->vx, d->vy, d->w, d->r, d->fx, d->tq };
                float *arr = arrs[t];
                const float keep = arr[k];
                arr[k] = bad[b];
                dem_snap before = snap(d);
                gf_status st = gf_dem_step_threads(d, 40, workers);
                ck_assert_msg(st == GF_ERR_NANINF, "%s: status %s", what, gf_status_str(st));
                ASSERT_INTACT(d, before, what);
                snap_free(&before);
                arr[k] = keep;
                cases++;
            }
    ck_assert_int_eq(cases, 8 * 3 * TEAM);
    /* put back, the instance runs on as if nothing had happened */
    ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
    ck_assert_int_eq(gf_dem_step_threads(a.d, 300, TEAM), GF_OK);
    ck_assert_int_eq(gf_dem_step(twin.d, 300), GF_OK);
    ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
    free(a.buf); free(twin.buf);
}
END_TEST

/* A state not yet stepped (forces to be formed, list to be built): refused
 * the same way; nsteps = 0 is refused too. */
START_TEST(test_dem_refuses_nonfinite_fresh)
{
    gf_scene s = bed_scene();
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    a.d->vy[17] = NAN;
    dem_snap before = snap(a.d);
    ck_assert_int_eq(gf_dem_step(a.d, 10), GF_ERR_NANINF);
    ASSERT_INTACT(a.d, before, "vy = NaN before the first step");
    ck_assert_int_eq(gf_dem_step(a.d, 0), GF_ERR_NANINF);
    ASSERT_INTACT(a.d, before, "vy = NaN, nsteps = 0");
    ck_assert_int_eq(gf_dem_step_threads(a.d, 10, TEAM), GF_ERR_NANINF);
    ASSERT_INTACT(a.d, before, "vy = NaN, two workers");
    snap_free(&before);
    a.d->vy[17] = 0.0f;   /* through the instance: a failed call may leave the arrays elsewhere */
    ck_assert_int_eq(gf_dem_step(a.d, 10), GF_OK);
    free(a.buf);
}
END_TEST

/* Finite at the start, not finite within the call: a spin of 3e38 on a disk
 * that rubs the floor and a neighbour overflows the friction law (an
 * infinite spring force times a slip ratio of 0 is NaN) in the first force
 * evaluation. Another disk moving 0.14 a step (more than half the skin)
 * makes the call rebuild the list first, so the undo must also bring back
 * the neighbour list. */
START_TEST(test_dem_undoes_blowup_after_rebuild)
{
    gf_scene s = bed_scene();
    const long settle = 30000;
    for (int workers = 1; workers <= TEAM; ++workers) {
        solver a = settled_bed(&s, settle), probe = settled_bed(&s, settle), twin = settled_bed(&s, settle);
        /* the list as this team lays it out (bands balanced by the waits
         * of the workers, so different in each instance) */
        ck_assert_int_eq(gf_dem_step_threads(a.d, 300, workers), GF_OK);
        ck_assert_int_eq(gf_dem_step_threads(probe.d, 300, workers), GF_OK);
        ck_assert_int_eq(gf_dem_step(twin.d, 300), GF_OK);
        const int k = floor_slot(a.d), q = (k + 50) % s.count;
        /* the probe shows the fast disk alone makes the call rebuild */
        const long rebuilds = gf_dem_get_stats(probe.d).rebuilds;
        probe.d->vx[q] = 1000.0f;
        ck_assert_int_eq(gf_dem_step_threads(probe.d, 2, workers), GF_OK);
        ck_assert_int_gt(gf_dem_get_stats(probe.d).rebuilds, rebuilds);
        const float keep_v = a.d->vx[q];
        a.d->vx[q] = 1000.0f;
        float *w = a.d->w;
        const float keep = w[k];
        w[k] = 3.0e38f;
        dem_snap before = snap(a.d);
        gf_status st = gf_dem_step_threads(a.d, 5, workers);
        ck_assert_msg(st == GF_ERR_NANINF, "%d worker(s): status %s", workers, gf_status_str(st));
        ASSERT_INTACT(a.d, before, workers == 1 ? "blow-up after a rebuild, 1 worker" : "blow-up after a rebuild, 2 workers");
        /* the same failure again: the undo left nothing behind */
        ck_assert_int_eq(gf_dem_step_threads(a.d, 5, workers), GF_ERR_NANINF);
        ASSERT_INTACT(a.d, before, "the same failure again");
        snap_free(&before);
        a.d->w[k] = keep;
        a.d->vx[q] = keep_v;
        ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
        ck_assert_int_eq(gf_dem_step_threads(a.d, 400, workers), GF_OK);
        ck_assert_int_eq(gf_dem_step(twin.d, 400), GF_OK);
        ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
        free(a.buf); free(probe.buf); free(twin.buf);
    }
}
END_TEST

/* A call whose neighbour list overflows (4 neighbours a disk, a bed that
 * packs as it falls) is undone as a whole, after the rebuilds it made: the
 * run stepped by the same calls without the failing one has the same bits. */
START_TEST(test_dem_undoes_capacity)
{
    const int workers = 1 + _i;
    gf_scene s = gf_scene_defaults();
    s.count = 300;
    s.neighbors = 4;
    s.lattice_spacing = 1.6;
    s.lattice_jitter = 0.1;
    s.settle_time = 10.0;
    solver a = make(&s), twin = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(twin.d), GF_OK);
    const long chunk = 700;
    int failed = 0;
    for (int c = 0; c < 40 && !failed; ++c) {
        dem_snap before = snap(a.d);
        long rebuilds = a.d->rebuilds;
        gf_status st = gf_dem_step_threads(a.d, chunk, workers);
        if (st == GF_OK) {
            ck_assert_int_eq(gf_dem_step(twin.d, chunk), GF_OK);
            snap_free(&before);
            continue;
        }
        ck_assert_msg(st == GF_ERR_CAPACITY, "chunk %d: status %s", c, gf_status_str(st));
        ck_assert_msg(c > 0 && !before.need_rebuild, "the overflow should come in a later chunk (came in %d)", c);
        ASSERT_INTACT(a.d, before, "a call whose list overflowed");
        snap_free(&before);
        ck_assert_int_eq(a.d->rebuilds, rebuilds);
        failed = 1;
    }
    ck_assert_msg(failed, "the list never overflowed");
    ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
    /* in short calls the run gets as far as the list allows, then stops on
     * the same step both times */
    long ga = 0, gb = 0;
    while (gf_dem_step_threads(a.d, 7, workers) == GF_OK) ga++;
    while (gf_dem_step(twin.d, 7) == GF_OK) gb++;
    ck_assert_int_eq(ga, gb);
    ck_assert_uint_eq(particle_hash(a.d, 1), particle_hash(twin.d, 1));
    free(a.buf); free(twin.buf);
}
END_TEST

/* gf_dem_set_particles refuses non-finite values and overlaps and keeps the
 * particles it had. */
START_TEST(test_dem_set_particles_keeps_state)
{
    gf_scene s = bed_scene();
    solver a = settled_bed(&s, 30000);
    gf_dem_view v = gf_dem_get_view(a.d);
    const int n = v.n;
    float *buf = malloc(sizeof(float) * 6 * (size_t)n);
    ck_assert_ptr_nonnull(buf);
    float *x = buf, *y = buf + n, *vx = buf + 2 * n, *vy = buf + 3 * n, *w = buf + 4 * n, *dia = buf + 5 * n;
    for (int p = 0; p < n; ++p) {
        int i = v.slot[p];
        x[p] = v.x[i]; y[p] = v.y[i]; vx[p] = v.vx[i]; vy[p] = v.vy[i]; w[p] = gf_dem_view_w(&v, i); dia[p] = 2.0f * gf_dem_view_r(&v, i);
    }
    float *cols[] = { x, y, vx, vy, w, dia };
    const char *names[] = { "x", "y", "vx", "vy", "w", "d" };
    dem_snap before = snap(a.d);
    for (int c = 0; c < 6; ++c) {
        float keep = cols[c][5];
        cols[c][5] = c % 2 ? INFINITY : NAN;
        gf_fault bad;
        ck_assert_int_eq(gf_dem_set_particles(a.d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx,
                .vy = vy, .w = w, .d = dia, .max_overlap = 0.5f }), &bad), GF_ERR_NANINF);
        ck_assert_int_eq(bad.index, 5);
        ck_assert_str_eq(bad.key, names[c]);
        ASSERT_INTACT(a.d, before, names[c]);
        cols[c][5] = keep;
    }
    /* an overlap is found after the list is built: the old state comes back */
    x[9] = x[10];
    y[9] = y[10] + 0.5f;   /* above it, inside the container, overlapping by 0.3 at least */
    gf_fault bad;
    gf_status st = gf_dem_set_particles(a.d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy,
            .w = w, .d = dia, .max_overlap = 0.01f }), &bad);
    ck_assert_msg(st == GF_ERR_OVERLAP, "status %s, particle %ld (x %g y %g d %g)", gf_status_str(st), bad.index, bad.index >= 0 ? x[bad.index] : 0.0, bad.index >= 0 ? y[bad.index] : 0.0, bad.index >= 0 ? dia[bad.index] : 0.0);
    ck_assert(bad.index == 9 || bad.other == 9);
    ck_assert(bad.index < bad.other);
    ASSERT_INTACT(a.d, before, "overlap");
    snap_free(&before);
    free(buf);
    free(a.buf);
}
END_TEST

/* ---- fields ------------------------------------------------------------ */

START_TEST(test_fields_refuse_nonfinite)
{
    gf_scene s = bed_scene();
    solver a = settled_bed(&s, 30000);
    size_t nb = gf_fields_bytes(&s);
    void *fb = malloc(nb);
    gf_fields *f;
    ck_assert_int_eq(gf_fields_init(&f, &s, fb, nb), GF_OK);
    int added = 0;
    ck_assert_int_eq(gf_fields_sample(f, a.d, &added), GF_OK);
    ck_assert_int_eq(added, 1);
    const size_t ns = gf_fields_get_dims(f).nsums;
    int64_t *before = dup(gf_fields_sums(f), sizeof(int64_t) * ns);
    gf_dem *d = a.d;
    const int k = floor_slot(d);
    struct { const char *name; float *arr; } target[] = {
        { "x", d->x }, { "y", d->y }, { "vx", d->vx }, { "vy", d->vy }, { "w", d->w }, { "r", d->r }, { "m", d->m },
        { "floor spring", d->wall_h[GF_WALL_FLOOR] },
    };
    const float bad[3] = { NAN, INFINITY, -INFINITY };
    for (size_t t = 0; t < sizeof target / sizeof target[0]; ++t)
        for (int b = 0; b < 3; ++b) {
            float keep = target[t].arr[k];
            target[t].arr[k] = bad[b];
            added = 7;
            gf_status st = gf_fields_sample(f, d, &added);
            ck_assert_msg(st == GF_ERR_NANINF, "%s = %g: status %s", target[t].name, (double)bad[b], gf_status_str(st));
            ck_assert_int_eq(added, 0);
            ck_assert_msg(same(before, gf_fields_sums(f), sizeof(int64_t) * ns), "%s = %g: the sums changed",
                          target[t].name, (double)bad[b]);
            target[t].arr[k] = keep;
        }
    /* a contact force */
    float *pfx = d->pfx;
    int p = 0;
    while (pfx[p] == 0.0f) ++p;
    float keep = pfx[p];
    pfx[p] = NAN;
    ck_assert_int_eq(gf_fields_sample(f, d, NULL), GF_ERR_NANINF);
    ck_assert(same(before, gf_fields_sums(f), sizeof(int64_t) * ns));
    pfx[p] = keep;
    /* cell fields from a continuum model */
    gf_fields_dims k2 = gf_fields_get_dims(f);
    const size_t nc = (size_t)k2.nx * k2.ny;
    float *c = calloc(6 * nc, sizeof(float));
    ck_assert_ptr_nonnull(c);
    for (size_t q = 0; q < nc; ++q) c[q] = 0.5f;
    for (int arr = 0; arr < 6; ++arr)
        for (int b = 0; b < 3; ++b) {
            c[arr * nc + nc / 2] = bad[b];
            gf_status st = gf_fields_add_cells(f, 0, (&(gf_fields_cells_desc){ .rho_s = 1.27, .phi = c, .vx = c + nc,
                    .vz = c + 2 * nc, .sxx = c + 3 * nc, .sxy = c + 4 * nc, .syy = c + 5 * nc }));
            ck_assert_msg(st == GF_ERR_NANINF, "cell array %d = %g: status %s", arr, (double)bad[b], gf_status_str(st));
            ck_assert_msg(same(before, gf_fields_sums(f), sizeof(int64_t) * ns), "cell array %d: the sums changed", arr);
            c[arr * nc + nc / 2] = arr == 0 ? 0.5f : 0.0f;
        }
    /* a wild but finite speed saturates instead of overflowing */
    float *vx = d->vx;
    vx[k] = 1.0e30f;
    ck_assert_int_eq(gf_fields_sample(f, d, NULL), GF_OK);
    free(c);
    free(before);
    free(fb);
    free(a.buf);
}
END_TEST

/* ---- hydrodynamics ----------------------------------------------------- */

typedef struct hsnap { float *rho, *vx, *vz, *p, *eta; gf_hydro_stats st; size_t n; } hsnap;

static hsnap hsnap_of(const gf_hydro *h)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    hsnap s;
    /* rows of the view: the arrays run from cell (0, 0) to past (nx, nz) */
    s.n = (size_t)(v.nz + 1) * v.stride;
    s.rho = dup(v.rho, sizeof(float) * s.n);
    s.vx = dup(v.vx_face, sizeof(float) * s.n);
    s.vz = dup(v.vz_face, sizeof(float) * s.n);
    s.p = dup(v.p, sizeof(float) * s.n);
    s.eta = dup(v.eta, sizeof(float) * s.n);
    s.st = gf_hydro_get_stats(h);
    return s;
}

static const char *hsnap_diff(const hsnap *a, const hsnap *b)
{
    const size_t fb = sizeof(float) * a->n;
    if (!same(a->rho, b->rho, fb)) return "rho";
    if (!same(a->vx, b->vx, fb)) return "vx";
    if (!same(a->vz, b->vz, fb)) return "vz";
    if (!same(a->p, b->p, fb)) return "p";
    if (!same(a->eta, b->eta, fb)) return "eta";
    const gf_hydro_stats *s = &a->st, *t = &b->st;
    if (!same(&s->steps, &t->steps, sizeof s->steps)) return "steps";
    if (!same(&s->t, &t->t, sizeof s->t)) return "t";
    if (!same(&s->mass, &t->mass, sizeof s->mass)) return "mass";
    if (!same(&s->mass_rounding, &t->mass_rounding, sizeof s->mass_rounding)) return "mass_rounding";
    if (!same(&s->empty, &t->empty, sizeof s->empty)) return "empty";
    if (!same(&s->top_rho, &t->top_rho, sizeof s->top_rho)) return "top_rho";
    return NULL;
}

static void hsnap_free(hsnap *s) { free(s->rho); free(s->vx); free(s->vz); free(s->p); free(s->eta); }

#define ASSERT_HYDRO_INTACT(h, before, ...) do { \
        hsnap after_ = hsnap_of(h); \
        const char *diff_ = hsnap_diff(&(before), &after_); \
        char what_[128]; snprintf(what_, sizeof what_, __VA_ARGS__); \
        ck_assert_msg(diff_ == NULL, "%s: the state changed (%s)", what_, diff_); \
        hsnap_free(&after_); \
    } while (0)

START_TEST(test_hydro_refuses_nonfinite)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 16; c.nz = 20; c.width = 16.0; c.height = 40.0;
    c.drive = GF_SCENE_DRIVE_VERTICAL;
    size_t nb = gf_hydro_bytes(&c);
    void *buf = malloc(nb), *buf2 = malloc(nb);
    gf_hydro *h, *twin;
    ck_assert_int_eq(gf_hydro_init(&h, &c, buf, nb), GF_OK);
    ck_assert_int_eq(gf_hydro_init(&twin, &c, buf2, nb), GF_OK);
    const size_t nr = (size_t)c.nx * c.nz, nvx = (size_t)(c.nx + 1) * c.nz, nvz = (size_t)c.nx * (c.nz + 1);
    float *rho = malloc(sizeof(float) * nr), *vx = calloc(nvx, sizeof(float)), *vz = calloc(nvz, sizeof(float));
    ck_assert(rho && vx && vz);
    for (size_t j = 0; j < nr; ++j) rho[j] = j < nr / 2 ? 0.75f : 0.0f;
    for (size_t j = 0; j < nvx; ++j) vx[j] = 0.01f * (float)(j % 7);
    ck_assert_int_eq(gf_hydro_set_density(h, rho), GF_OK);
    ck_assert_int_eq(gf_hydro_set_density(twin, rho), GF_OK);
    ck_assert_int_eq(gf_hydro_set_velocity(h, vx, NULL), GF_OK);
    ck_assert_int_eq(gf_hydro_set_velocity(twin, vx, NULL), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(h, 0.5, 1000000), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(twin, 0.5, 1000000), GF_OK);
    const float bad[3] = { NAN, INFINITY, -INFINITY };
    hsnap before = hsnap_of(h);
    for (int b = 0; b < 3; ++b) {
        float keep = rho[nr / 3];
        rho[nr / 3] = bad[b];
        ck_assert_int_eq(gf_hydro_set_density(h, rho), GF_ERR_NANINF);
        ASSERT_HYDRO_INTACT(h, before, "set_density, rho = %g", (double)bad[b]);
        rho[nr / 3] = keep;
        for (int which = 0; which < 2; ++which) {
            float *a = which ? vz : vx;
            size_t at = which ? nvz / 2 : nvx / 2;
            float kv = a[at];
            a[at] = bad[b];
            ck_assert_int_eq(gf_hydro_set_velocity(h, which ? NULL : vx, which ? vz : NULL), GF_ERR_NANINF);
            ASSERT_HYDRO_INTACT(h, before, "set_velocity, %s = %g", which ? "vz" : "vx", (double)bad[b]);
            a[at] = kv;
        }
    }
    /* finite, but beyond what the stability bounds hold: refused as well,
     * and the velocities it would have replaced are kept */
    const size_t face = (size_t)(c.nz / 2) * (c.nx + 1) + c.nx / 2;   /* an inner face */
    const float kv0 = vx[face], kv1 = vx[face + 1];
    vx[face] = FLT_MAX;
    vx[face + 1] = -FLT_MAX;
    ck_assert_int_eq(gf_hydro_set_velocity(h, vx, NULL), GF_ERR_NANINF);
    ASSERT_HYDRO_INTACT(h, before, "set_velocity, vx = +-FLT_MAX");
    vx[face] = kv0;
    vx[face + 1] = kv1;
    /* a value injected into the live state: the advance fails at the first
     * sub-step and gives back the state it began with */
    gf_hydro_view v = gf_hydro_get_view(h);
    float *live[3] = { (float *)v.rho, (float *)v.vx_face, (float *)v.vz_face };
    const char *lname[3] = { "rho", "vx", "vz" };
    const size_t at = (size_t)(c.nz / 4) * v.stride + c.nx / 2;
    for (int q = 0; q < 3; ++q)
        for (int b = 0; b < 3; ++b) {
            float keep = live[q][at];
            live[q][at] = bad[b];
            hsnap inj = hsnap_of(h);
            gf_status st = gf_hydro_advance(h, 0.2, 1000000);
            ck_assert_msg(st == GF_ERR_NANINF, "advance with %s = %g: status %s", lname[q], (double)bad[b],
                          gf_status_str(st));
            ASSERT_HYDRO_INTACT(h, inj, "advance with %s = %g", lname[q], (double)bad[b]);
            hsnap_free(&inj);
            live[q][at] = keep;
        }
    /* over budget: refused, nothing changes */
    ck_assert_int_eq(gf_hydro_advance(h, 100.0, 2), GF_ERR_BUDGET);
    ASSERT_HYDRO_INTACT(h, before, "advance over budget");
    hsnap_free(&before);
    /* none of it shows: the same bits as a stepper that saw no bad input */
    ck_assert_int_eq(gf_hydro_advance(h, 0.5, 1000000), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(twin, 0.5, 1000000), GF_OK);
    hsnap x = hsnap_of(h), y = hsnap_of(twin);
    ck_assert_msg(hsnap_diff(&x, &y) == NULL, "differs from the twin in %s", hsnap_diff(&x, &y));
    hsnap_free(&x); hsnap_free(&y);
    free(rho); free(vx); free(vz); free(buf); free(buf2);
}
END_TEST

static Suite *naninf_suite(void)
{
    Suite *su = suite_create("safety.naninf");
    TCase *tc = tcase_create("dem");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_dem_refuses_nonfinite);
    tcase_add_test(tc, test_dem_refuses_nonfinite_fresh);
    tcase_add_test(tc, test_dem_undoes_blowup_after_rebuild);
    tcase_add_loop_test(tc, test_dem_undoes_capacity, 0, TEAM);
    tcase_add_test(tc, test_dem_set_particles_keeps_state);
    suite_add_tcase(su, tc);
    TCase *tf = tcase_create("fields_hydro");
    tcase_set_timeout(tf, 300);
    tcase_add_test(tf, test_fields_refuse_nonfinite);
    tcase_add_test(tf, test_hydro_refuses_nonfinite);
    suite_add_tcase(su, tf);
    return su;
}

CHECK_MAIN(naninf_suite)
