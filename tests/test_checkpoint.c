/*
 * Checkpoint and restore, the bounded step, and two instances of every
 * stepping stage side by side (reentrancy).
 *
 * The reference every time is the same model run through in one piece: a
 * stopped and restored run, a run in budgeted pieces and a run interleaved
 * with another instance must end with the very same bits (tolerance 0).
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "granflow/config.h"

#include "builders.h"
#include "test_solver.h"
#include "test_bed.h"

static solver placed(const gf_scene *s)
{
    solver v = make(s);
    ck_assert_int_eq(gf_dem_place_lattice(v.d), GF_OK);
    return v;
}

/* Positions, velocities, spins and forces in particle order, and the
 * figures: independent of the slot numbering. */
static uint64_t state_hash(const gf_dem *d)
{
    gf_dem_view v = gf_dem_get_view(d);
    gf_dem_stats s = gf_dem_get_stats(d);
    uint64_t h = FNV1A_BASIS;
    const float *arr[] = { v.x, v.y, v.vx, v.vy, v.w, v.fx, v.fy };
    for (int a = 0; a < 7; ++a)
        for (int p = 0; p < v.n; ++p) {
            const float val = arr[a] ? arr[a][v.slot[p]] : 0.0f;   /* no spins kept: 0 */
            h = fnv1a(h, &val, 4);
        }
    const double fig[] = { s.ke, s.ke_rot, s.com_y, s.max_overlap, s.mean_ke_driven, s.mean_com_y_driven };
    const long cnt[] = { s.step, s.rebuilds, s.driven_steps, s.pairs, s.contacts };
    return fnv1a(fnv1a(h, fig, sizeof fig), cnt, sizeof cnt);
}

/* The checkpoint of an instance, in a fresh block (caller frees). */
static unsigned char *snapshot(const gf_dem *d, size_t *size)
{
    *size = gf_dem_checkpoint_bytes(d);
    ck_assert_uint_gt(*size, 0);
    unsigned char *b = malloc(*size);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(gf_dem_checkpoint(d, b, *size), GF_OK);
    return b;
}

/* A short driven run of the reference scene: 2100 steps settling, then
 * vertical shaking, friction on (springs carried across rebuilds). */
static gf_scene short_scene(void)
{
    gf_scene s = gf_scene_defaults();
    s.settle_time = 0.3;
    return s;
}

/* An instance restored from checkpoint @p c (what a placed and settled
 * instance would be, without running the settling again). */
static solver restored(const gf_scene *s, const unsigned char *c, size_t n)
{
    solver v = make(s);
    ck_assert_int_eq(gf_dem_restore(v.d, c, n), GF_OK);
    return v;
}

/* The dense bed (tests/test_bed.h) 2000 steps before the end of its
 * settling, where most disks touch and springs are loaded: the start of
 * the runs below, as a checkpoint (caller frees). */
static unsigned char *dense_start(const gf_scene *s, long *t0, size_t *n)
{
    *t0 = gf_scene_settle_steps(s) - 2000;
    solver v = placed(s);
    ck_assert_int_eq(gf_dem_step(v.d, *t0), GF_OK);
    ck_assert_int_gt(gf_dem_get_stats(v.d).contacts, s->count);   /* over 2 contacts a disk */
    unsigned char *c = snapshot(v.d, n);
    free(v.buf);
    return c;
}

/* Stopped at several points (settling, at the start of driving, driven),
 * restored into a fresh instance and run on: the same bits as straight
 * through, and the checkpoints at the end are equal byte for byte. On the
 * dense bed: settling in contact, then shaken sideways, so that a spring or
 * wall spring the checkpoint lost would change the bits. */
START_TEST(test_restore_same_bits)
{
    const gf_scene s = dense_bed_scene();
    long t0;
    size_t n0;
    unsigned char *c0 = dense_start(&s, &t0, &n0);
    const long total = t0 + 4000;
    const long stops[] = { t0, t0 + 1, t0 + 1000, gf_scene_settle_steps(&s), t0 + 3333 };
    solver ref = restored(&s, c0, n0);
    ck_assert_int_eq(gf_dem_step(ref.d, total - t0), GF_OK);
    const uint64_t want = state_hash(ref.d);
    size_t nref;
    unsigned char *cref = snapshot(ref.d, &nref);
    ck_assert_int_gt(gf_dem_get_stats(ref.d).driven_steps, 0);
    ck_assert_int_gt(gf_dem_get_stats(ref.d).rebuilds, 1);
    ck_assert_int_gt(gf_dem_get_stats(ref.d).contacts, s.count / 2);
    for (size_t k = 0; k < sizeof stops / sizeof stops[0]; ++k) {
        solver a = restored(&s, c0, n0);
        ck_assert_int_eq(gf_dem_step(a.d, stops[k] - t0), GF_OK);
        size_t n;
        unsigned char *c = snapshot(a.d, &n);
        ck_assert_int_eq(gf_dem_checkpoint_check(a.d, c, n), GF_OK);
        solver b = make(&s);     /* never placed: the checkpoint brings everything */
        ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_OK);
        ck_assert_uint_eq(state_hash(a.d), state_hash(b.d));
        ck_assert_int_eq(gf_dem_step(b.d, total - stops[k]), GF_OK);
        ck_assert_msg(state_hash(b.d) == want, "restored at step %ld: the state differs from the run through",
                      stops[k]);
        size_t n2;
        unsigned char *c2 = snapshot(b.d, &n2);
        ck_assert_uint_eq(n2, nref);
        ck_assert(!memcmp(c2, cref, nref));
        free(c); free(c2); free(a.buf); free(b.buf);
    }
    /* restored into an instance that ran elsewhere meanwhile, of a scene
     * with another seed (the seed only places the particles) */
    gf_scene s2 = s;
    s2.seed = 5;
    solver a = restored(&s, c0, n0), b = placed(&s2);
    ck_assert_int_eq(gf_dem_step(a.d, 1500), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 2700), GF_OK);
    size_t n;
    unsigned char *c = snapshot(a.d, &n);
    ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, total - t0 - 1500), GF_OK);
    ck_assert_uint_eq(state_hash(b.d), want);
    free(c); free(c0); free(a.buf); free(b.buf); free(cref); free(ref.buf);
}
END_TEST

/* A frictionless scene (the pairs may keep no springs): the same. */
START_TEST(test_restore_frictionless)
{
    gf_scene s = short_scene();
    s.mu = 0.0;
    s.kt = 0.0;
    s.gamma_t = 0.0;
    solver ref = placed(&s), a = placed(&s), b = make(&s);
    ck_assert_int_eq(gf_dem_step(ref.d, 3000), GF_OK);
    ck_assert_int_eq(gf_dem_step(a.d, 2345), GF_OK);
    size_t n;
    unsigned char *c = snapshot(a.d, &n);
    ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 655), GF_OK);
    ck_assert_uint_eq(state_hash(b.d), state_hash(ref.d));
    /* and a checkpoint of the frictional scene is of another scene here */
    gf_scene sf = short_scene();
    solver f = placed(&sf);
    size_t nf;
    unsigned char *cf = snapshot(f.d, &nf);
    ck_assert_int_eq(gf_dem_restore(b.d, cf, nf), GF_ERR_ARG);
    ck_assert_uint_eq(state_hash(b.d), state_hash(ref.d));
    free(c); free(cf); free(ref.buf); free(a.buf); free(b.buf); free(f.buf);
}
END_TEST

#ifdef GF_TEST_THREADS
/* A checkpoint of a run on two workers, restored and run on one: the same
 * bits (the team only changes the layout of the list). */
START_TEST(test_restore_across_teams)
{
    const gf_scene s = dense_bed_scene();   /* in contact: settling, then shaken */
    long t0;
    size_t n0;
    unsigned char *c0 = dense_start(&s, &t0, &n0);
    solver ref = restored(&s, c0, n0), a = restored(&s, c0, n0), b = make(&s);
    ck_assert_int_eq(gf_dem_step(ref.d, 3000), GF_OK);
    ck_assert_int_eq(gf_dem_step_threads(a.d, 1700, 2), GF_OK);
    size_t n;
    unsigned char *c = snapshot(a.d, &n);
    ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 1300), GF_OK);
    ck_assert_uint_eq(state_hash(b.d), state_hash(ref.d));
    free(c); free(c0); free(ref.buf); free(a.buf); free(b.buf);
}
END_TEST
#endif

/* Damaged, truncated, extended, foreign or crafted blocks are refused with
 * the state untouched (its own checkpoint the same bytes before and after). */
START_TEST(test_restore_refuses)
{
    const gf_scene s = short_scene();
    solver a = placed(&s), b = placed(&s);
    ck_assert_int_eq(gf_dem_step(a.d, 2500), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 700), GF_OK);
    size_t n, nb;
    unsigned char *c = snapshot(a.d, &n), *before = snapshot(b.d, &nb);
    const uint64_t hb = state_hash(b.d);
    unsigned char *bad = malloc(n + 64);
    /* a flipped bit anywhere: in the header, the scalars, the arrays, the checksum */
    const size_t at[] = { 0, 9, 20, 40, 100, n / 3, n / 2, n - 9, n - 1 };
    for (size_t k = 0; k < sizeof at / sizeof at[0]; ++k) {
        memcpy(bad, c, n);
        bad[at[k]] ^= 0x10;
        ck_assert_int_eq(gf_dem_restore(b.d, bad, n), GF_ERR_FORMAT);
    }
    /* truncated, extended, empty */
    ck_assert_int_eq(gf_dem_restore(b.d, c, n - 1), GF_ERR_FORMAT);
    ck_assert_int_eq(gf_dem_restore(b.d, c, n / 2), GF_ERR_FORMAT);
    ck_assert_int_eq(gf_dem_restore(b.d, c, 10), GF_ERR_FORMAT);
    memcpy(bad, c, n);
    memset(bad + n, 0, 64);
    ck_assert_int_eq(gf_dem_restore(b.d, bad, n + 64), GF_ERR_FORMAT);
    /* a block that is not a checkpoint at all, of the right size */
    memset(bad, 0, n);
    ck_assert_int_eq(gf_dem_restore(b.d, bad, n), GF_ERR_FORMAT);
    ck_assert_int_eq(gf_dem_restore(b.d, NULL, n), GF_ERR_ARG);
    ck_assert_int_eq(gf_dem_checkpoint(a.d, bad, n - 1), GF_ERR_CAPACITY);
    /* a sound checkpoint of another scene: stiffer contacts, or more particles */
    gf_scene s2 = s;
    s2.kn *= 2.0;
    gf_scene s3 = s;
    s3.count += 1;
    solver o2 = placed(&s2), o3 = placed(&s3);
    ck_assert_int_eq(gf_dem_restore(o2.d, c, n), GF_ERR_ARG);
    ck_assert_int_eq(gf_dem_restore(o3.d, c, n), GF_ERR_ARG);
    /* nothing changed in b */
    ck_assert_uint_eq(state_hash(b.d), hb);
    size_t na;
    unsigned char *after = snapshot(b.d, &na);
    ck_assert_uint_eq(na, nb);
    ck_assert(!memcmp(after, before, nb));
    /* and it still steps as it would have */
    solver r = placed(&s);
    ck_assert_int_eq(gf_dem_step(r.d, 1200), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 500), GF_OK);
    ck_assert_uint_eq(state_hash(b.d), state_hash(r.d));
    free(c); free(before); free(after); free(bad);
    free(a.buf); free(b.buf); free(o2.buf); free(o3.buf); free(r.buf);
}
END_TEST

/* A checkpoint whose checksum matches but whose slot numbers point outside
 * the instance (written by a buggy or hostile writer): refused, not used.
 * The slot table is found as the one run of np int32 values 0 .. np-1 in
 * the block of a freshly placed instance (slots numbered in order). */
START_TEST(test_restore_refuses_crafted)
{
    gf_scene s = short_scene();
    s.count = 37;   /* np = 40 slots with ghosts (GF_W <= 8) or 48 */
    solver a = make(&s);
    ck_assert_int_eq(gf_dem_place_lattice(a.d), GF_OK);
    size_t n;
    unsigned char *c = snapshot(a.d, &n);
    size_t at = 0;
    for (size_t o = 0; o + 4 * 37 <= n && !at; o += 4) {
        int ok = 1;
        for (int32_t k = 0; k < 37 && ok; ++k) { int32_t v; memcpy(&v, c + o + 4 * (size_t)k, 4); ok = v == k; }
        if (ok) at = o;
    }
    ck_assert_uint_gt(at, 0);
    int32_t big = 1 << 30;
    memcpy(c + at + 8, &big, 4);
    uint64_t sum = fnv1a(FNV1A_BASIS, c, n - 8);
    memcpy(c + n - 8, &sum, 8);
    solver b = make(&s);
    ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_ERR_FORMAT);
    free(c); free(a.buf); free(b.buf);
}
END_TEST

/* Blocks mutated by a writer that keeps the checksum right (one word set to
 * a random value, or to a small or huge integer, then the checksum made to
 * match), 600 of them: each is refused with the state untouched, or accepted
 * and then stepped; nothing reads or writes outside the instance (the
 * sanitizer build, tools/sanitize.sh, checks that part). */
START_TEST(test_restore_mutated)
{
    gf_scene s = short_scene();
    s.count = 37;
    solver a = placed(&s), b = placed(&s);
    ck_assert_int_eq(gf_dem_step(a.d, 2500), GF_OK);
    ck_assert_int_eq(gf_dem_step(b.d, 300), GF_OK);
    size_t n;
    unsigned char *c = snapshot(a.d, &n), *m = malloc(n);
    uint64_t r = 12345;
    int refused = 0, taken = 0;
    for (int k = 0; k < 600; ++k) {
        memcpy(m, c, n);
        r = r * 6364136223846793005ull + 1442695040888963407ull;
        const size_t at = (size_t)(r >> 33) % ((n - 8) / 4) * 4;
        const uint32_t pick[4] = { (uint32_t)(r >> 7), 1u << 30, (uint32_t)-1, (uint32_t)(r >> 60) };
        uint32_t v = pick[k % 4];
        memcpy(m + at, &v, 4);
        const uint64_t sum = fnv1a(FNV1A_BASIS, m, n - 8);
        memcpy(m + n - 8, &sum, 8);
        const uint64_t hb = state_hash(b.d);
        gf_status st = gf_dem_restore(b.d, m, n);
        if (st != GF_OK) {
            ck_assert(st == GF_ERR_FORMAT || st == GF_ERR_ARG);
            ck_assert_uint_eq(state_hash(b.d), hb);
            refused++;
            continue;
        }
        taken++;
        st = gf_dem_step(b.d, 20);
        ck_assert(st == GF_OK || st == GF_ERR_NANINF || st == GF_ERR_CAPACITY);
        ck_assert_int_eq(gf_dem_restore(b.d, c, n), GF_OK);   /* a sound state for the next round */
    }
    ck_assert_int_gt(refused, 0);
    ck_assert_int_gt(taken, 0);
    free(c); free(m); free(a.buf); free(b.buf);
}
END_TEST

/* The bounded step: a tick cut into pieces by the budget ends with the same
 * bits as one gf_dem_step() call; a budget below one step takes none. */
START_TEST(test_advance_budget)
{
    const gf_scene s = short_scene();
    const long tick = 2600;
    solver ref = placed(&s), a = placed(&s);
    ck_assert_int_eq(gf_dem_step(ref.d, tick), GF_OK);
    const uint64_t h0 = state_hash(a.d);
    long done = -1;
    ck_assert_int_eq(gf_dem_advance(a.d, tick, 10, &done), GF_ERR_BUDGET);
    ck_assert_int_eq(done, 0);
    ck_assert_uint_eq(state_hash(a.d), h0);
    ck_assert_int_eq(gf_dem_advance(a.d, -1, 10, &done), GF_ERR_ARG);
    ck_assert_int_eq(gf_dem_advance(a.d, tick, -1, &done), GF_ERR_ARG);
    /* a budget of about 37 steps of the settled bed: many pieces, uneven */
    const long budget = 37L * (s.count * 3 + s.count);
    long left = tick, calls = 0;
    gf_status st;
    do {
        st = gf_dem_advance(a.d, left, budget, &done);
        ck_assert(st == GF_OK || st == GF_ERR_BUDGET);
        ck_assert_int_gt(done, 0);
        ck_assert_int_le(done, left);
        ck_assert_int_eq(gf_dem_get_stats(a.d).step, tick - left + done);
        left -= done;
        calls++;
    } while (st == GF_ERR_BUDGET);
    ck_assert_int_eq(left, 0);
    ck_assert_int_gt(calls, 10);
    ck_assert_uint_eq(state_hash(a.d), state_hash(ref.d));
    /* a budget that holds the whole tick: one call, GF_OK */
    ck_assert_int_eq(gf_dem_step(ref.d, 100), GF_OK);
    ck_assert_int_eq(gf_dem_advance(a.d, 100, 1L << 40, &done), GF_OK);
    ck_assert_int_eq(done, 100);
    ck_assert_uint_eq(state_hash(a.d), state_hash(ref.d));
    free(ref.buf); free(a.buf);
}
END_TEST

/* Reentrancy: two instances of different scenes (vertical shaking of 200
 * disks, horizontal shaking of 120 with other contacts) stepped alternately
 * in uneven chunks give the same bits as each run alone. */
START_TEST(test_two_dem_instances)
{
    gf_scene s1 = short_scene();
    gf_scene s2 = short_scene();
    s2.count = 120;
    s2.drive = GF_SCENE_DRIVE_HORIZONTAL;
    s2.mu = 0.3;
    s2.seed = 11;
    solver a1 = placed(&s1), a2 = placed(&s2), b1 = placed(&s1), b2 = placed(&s2);
    ck_assert_int_eq(gf_dem_step(a1.d, 3000), GF_OK);
    ck_assert_int_eq(gf_dem_step(a2.d, 3000), GF_OK);
    for (int k = 0; k < 12; ++k) {
        ck_assert_int_eq(gf_dem_step(b1.d, 250), GF_OK);
        ck_assert_int_eq(gf_dem_step(b2.d, k % 2 ? 300 : 200), GF_OK);
    }
    ck_assert_uint_eq(state_hash(a1.d), state_hash(b1.d));
    ck_assert_uint_eq(state_hash(a2.d), state_hash(b2.d));
    ck_assert_uint_ne(state_hash(a1.d), state_hash(a2.d));
    free(a1.buf); free(a2.buf); free(b1.buf); free(b2.buf);
}
END_TEST

#if GF_HAVE_HYDRO
static uint64_t hydro_hash(const gf_hydro *h, const gf_hydro_config *c)
{
    gf_hydro_view v = gf_hydro_get_view(h);
    uint64_t x = FNV1A_BASIS;
    for (int k = 0; k < c->nz; ++k) x = fnv1a(x, v.rho + (size_t)k * v.stride, sizeof(float) * (size_t)c->nx);
    for (int k = 0; k < c->nz; ++k) x = fnv1a(x, v.vx_face + (size_t)k * v.stride, sizeof(float) * (size_t)c->nx);
    for (int k = 0; k < c->nz; ++k) x = fnv1a(x, v.vz_face + (size_t)k * v.stride, sizeof(float) * (size_t)c->nx);
    const double t = gf_hydro_get_stats(h).t;
    return fnv1a(x, &t, sizeof t);
}

/* Two hydrodynamic steppers, a vertically and a horizontally shaken bed on
 * other grids, advanced tick by tick alternately: the same bits as alone. */
START_TEST(test_two_hydro_instances)
{
    gf_hydro_config c1 = gf_hydro_config_defaults(), c2 = gf_hydro_config_defaults();
    c2.nx = c1.nx / 2 + 3;
    c2.drive = GF_SCENE_DRIVE_HORIZONTAL;
    c2.gamma = 0.7;
    hydro_rig a1 = make_hydro(&c1), a2 = make_hydro(&c2), b1 = make_hydro(&c1), b2 = make_hydro(&c2);
    const uint64_t h1 = hydro_hash(a1.h, &c1), h2 = hydro_hash(a2.h, &c2);
    for (int k = 0; k < 20; ++k) {
        ck_assert_int_eq(gf_hydro_advance(a1.h, 0.01, 100000), GF_OK);
    }
    for (int k = 0; k < 20; ++k) {
        ck_assert_int_eq(gf_hydro_advance(a2.h, 0.01, 100000), GF_OK);
    }
    for (int k = 0; k < 20; ++k) {
        ck_assert_int_eq(gf_hydro_advance(b1.h, 0.01, 100000), GF_OK);
        ck_assert_int_eq(gf_hydro_advance(b2.h, 0.01, 100000), GF_OK);
    }
    ck_assert_uint_eq(hydro_hash(a1.h, &c1), hydro_hash(b1.h, &c1));
    ck_assert_uint_eq(hydro_hash(a2.h, &c2), hydro_hash(b2.h, &c2));
    ck_assert_uint_ne(hydro_hash(a1.h, &c1), hydro_hash(a2.h, &c2));
    /* the beds moved: the comparison is of states that evolved */
    ck_assert_uint_ne(hydro_hash(a1.h, &c1), h1);
    ck_assert_uint_ne(hydro_hash(a2.h, &c2), h2);
    drop_hydro(&a1); drop_hydro(&a2); drop_hydro(&b1); drop_hydro(&b2);
}
END_TEST

/* gf_hydro_advance's budget (max sub-steps a tick may take): a tick over
 * budget returns GF_ERR_BUDGET with the state of the call's start (refused
 * at once, or put back after an overrun inside the loop), and the same tick
 * asked again with room continues exactly: the bits of an instance that was
 * never refused. */
START_TEST(test_hydro_budget_resumes)
{
    gf_hydro_config c = gf_hydro_config_defaults();
    hydro_rig a = make_hydro(&c), ref = make_hydro(&c);
    for (int k = 0; k < 5; ++k) {   /* a moving bed first */
        ck_assert_int_eq(gf_hydro_advance(a.h, 0.01, 100000), GF_OK);
        ck_assert_int_eq(gf_hydro_advance(ref.h, 0.01, 100000), GF_OK);
    }
    const double dt = gf_hydro_dt_limit(a.h, NULL, NULL, NULL);
    const double tick = 40.0 * dt;
    const uint64_t h0 = hydro_hash(a.h, &c);
    const long steps0 = gf_hydro_get_stats(a.h).steps;
    for (long budget = 1; budget <= 41; budget += 4) {
        gf_status st = gf_hydro_advance(a.h, tick, budget);
        if (st == GF_OK) break;
        ck_assert_int_eq(st, GF_ERR_BUDGET);
        ck_assert_uint_eq(hydro_hash(a.h, &c), h0);
        ck_assert_int_eq(gf_hydro_get_stats(a.h).steps, steps0);
        if (budget == 41) ck_assert_msg(0, "a tick of 40 limits is refused with a budget of 41");
    }
    if (hydro_hash(a.h, &c) == h0) ck_assert_int_eq(gf_hydro_advance(a.h, tick, 100000), GF_OK);
    ck_assert_int_eq(gf_hydro_advance(ref.h, tick, 100000), GF_OK);
    ck_assert_uint_eq(hydro_hash(a.h, &c), hydro_hash(ref.h, &c));
    ck_assert_uint_ne(hydro_hash(a.h, &c), h0);
    drop_hydro(&a); drop_hydro(&ref);
}
END_TEST
#endif

#if GF_HAVE_MIX
/* A cellular flow on a grid for the mixer: u = A sin(k x) cos(k y), shifted
 * in x through the period; sampled per frame (make_flow, builders.h). */
typedef struct cell_ctx { double amp, w, h; } cell_ctx;

static void cellular(double x, double y, double t, const void *ctx, double *u, double *v)
{
    const cell_ctx *c = ctx;
    const double kx = 2.0 * 3.14159265358979 / c->w, ky = 3.14159265358979 / c->h;
    const double ph = 0.4 * sin(2.0 * 3.14159265358979 * t);
    *u = c->amp * sin(kx * x + ph) * cos(ky * y);
    *v = -c->amp * kx / ky * cos(kx * x + ph) * sin(ky * y);
}

static flow cell_flow(int nx, int ny, int frames, float w, float h, float amp, uint64_t seed, float diff)
{
    const cell_ctx c = { amp, w, h };
    flow f = make_flow(nx, ny, frames, w, h, 1.0, cellular, &c);
    f.d.sample_cell = w / 10;
    f.d.seed = seed;
    f.d.diffusivity = diff;
    init_flow(&f);
    return f;
}

enum { NTR = 2000 };

/* Two mixers (other grids, seeds and noise) advecting their tracers period
 * by period alternately: the same positions, bit for bit, as each alone,
 * the noise draws included (each mixer carries its own generator). */
START_TEST(test_two_mixers)
{
    const float diff = GF_HAVE_NOISE ? 1e-3f : 0.0f;
    const int noise = GF_HAVE_NOISE;
    flow a1 = cell_flow(24, 12, 4, 2.0f, 1.0f, 0.5f, 7, diff), a2 = cell_flow(16, 16, 1, 1.0f, 1.0f, 0.3f, 8, diff);
    flow b1 = cell_flow(24, 12, 4, 2.0f, 1.0f, 0.5f, 7, diff), b2 = cell_flow(16, 16, 1, 1.0f, 1.0f, 0.3f, 8, diff);
    static float x[4][NTR], y[4][NTR];
    ck_assert_int_eq(gf_mix_seed(a1.m, x[0], y[0], NTR), GF_OK);
    ck_assert_int_eq(gf_mix_seed(a2.m, x[1], y[1], NTR), GF_OK);
    ck_assert_int_eq(gf_mix_seed(b1.m, x[2], y[2], NTR), GF_OK);
    ck_assert_int_eq(gf_mix_seed(b2.m, x[3], y[3], NTR), GF_OK);
    for (int p = 0; p < 6; ++p) ck_assert_int_eq(gf_mix_advect(a1.m, x[0], y[0], NTR, (&(gf_mix_advect_desc){ .t0 = p,
            .periods = 1, .steps = 20, .noise = noise })), GF_OK);
    for (int p = 0; p < 6; ++p) ck_assert_int_eq(gf_mix_advect(a2.m, x[1], y[1], NTR, (&(gf_mix_advect_desc){ .t0 = p,
            .periods = 1, .steps = 20, .noise = noise })), GF_OK);
    for (int p = 0; p < 6; ++p) {
        ck_assert_int_eq(gf_mix_advect(b1.m, x[2], y[2], NTR, (&(gf_mix_advect_desc){ .t0 = p, .periods = 1,
                .steps = 20, .noise = noise })), GF_OK);
        ck_assert_int_eq(gf_mix_advect(b2.m, x[3], y[3], NTR, (&(gf_mix_advect_desc){ .t0 = p, .periods = 1,
                .steps = 20, .noise = noise })), GF_OK);
    }
    ck_assert(!memcmp(x[0], x[2], sizeof x[0]) && !memcmp(y[0], y[2], sizeof y[0]));
    ck_assert(!memcmp(x[1], x[3], sizeof x[1]) && !memcmp(y[1], y[3], sizeof y[1]));
    ck_assert(memcmp(x[0], x[1], sizeof x[0]));
    drop_flow(&a1); drop_flow(&a2); drop_flow(&b1); drop_flow(&b2);
}
END_TEST
#endif

static Suite *checkpoint_suite(void)
{
    Suite *su = suite_create("checkpoint");
    TCase *tc = tcase_create("core");
    tcase_set_timeout(tc, 600);
    tcase_add_test(tc, test_restore_same_bits);
    tcase_add_test(tc, test_restore_frictionless);
#ifdef GF_TEST_THREADS
    tcase_add_test(tc, test_restore_across_teams);
#endif
    tcase_add_test(tc, test_restore_refuses);
    tcase_add_test(tc, test_restore_refuses_crafted);
    tcase_add_test(tc, test_restore_mutated);
    tcase_add_test(tc, test_advance_budget);
    tcase_add_test(tc, test_two_dem_instances);
#if GF_HAVE_HYDRO
    tcase_add_test(tc, test_two_hydro_instances);
    tcase_add_test(tc, test_hydro_budget_resumes);
#endif
#if GF_HAVE_MIX
    tcase_add_test(tc, test_two_mixers);
#endif
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(checkpoint_suite)
