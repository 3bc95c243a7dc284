/*
 * The time loop, runnable by a team of workers.
 *
 * A step is three phases over shared arrays, separated by barriers:
 *   1. (worker 0, rarely) neighbour-list rebuild;
 *   2. pair forces, pairs split into contiguous blocks, one per worker;
 *   3. per-particle pass (force sums, walls, gravity, kicks, drift),
 *      particles split likewise.
 * Every per-pair and per-particle result is computed by exactly one worker
 * from inputs fixed by the previous phase, and sums across particles are
 * formed in index order, so any team size gives the same bits.
 */
#include "dem_internal.h"

#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
static inline void spin_pause(void) { __builtin_ia32_pause(); }
#elif defined(__aarch64__) || defined(__arm__)
static inline void spin_pause(void) { __asm__ __volatile__("yield"); }
#else
static inline void spin_pause(void) {}
#endif

/* Spins; after a while hands the core back through the team's yield hook
 * (sched_yield under POSIX threads), so a machine with fewer free cores than
 * workers degrades gracefully instead of burning whole time slices. */
static long barrier_wait(gf_barrier *b, int tid, long *mine)
{
    if (b->n <= 1) return 0;
    long e = ++*mine, total = 0;
    atomic_store_explicit(&b->epoch[tid].v, e, memory_order_release);
    for (int t = 0; t < b->n; ++t) {
        if (t == tid) continue;
        unsigned spins = 0;
        while (atomic_load_explicit(&b->epoch[t].v, memory_order_acquire) < e) {
            spin_pause();
            total++;
            if (++spins >= 4096u && b->yield) { b->yield(); spins = 0; }
        }
    }
    return total;
}

/* [lo, hi) particles of the worker whose share of the pass cost is
 * [c0, c1) (in 1/GF_CUT_ONE), in whole chunks of GF_W */
static void share_particles(const gf_dem *d, int c0, int c1, int *lo, int *hi)
{
    const int chunks = d->np / GF_W;
    const int32_t *cost = d->chunk_cost;
    long total = cost[chunks];
    int bounds[2];
    const int cut[2] = { c0, c1 };
    for (int e = 0; e < 2; ++e) {
        long target = total * cut[e] / GF_CUT_ONE;
        int a = 0, b = chunks;          /* first chunk c with cost[c] >= target */
        while (a < b) {
            int m = (a + b) / 2;
            if (cost[m] < target) a = m + 1; else b = m;
        }
        bounds[e] = cut[e] >= GF_CUT_ONE ? chunks : a;
    }
    *lo = bounds[0] * GF_W;
    *hi = bounds[1] * GF_W;
}

/* [lo, hi) pairs of the worker whose share of the pairs is [c0, c1) */
static void share_pairs(const gf_dem *d, int c0, int c1, int *lo, int *hi)
{
    const long blocks = d->npairs_pad / GF_W;
    *lo = (int)(blocks * c0 / GF_CUT_ONE) * GF_W;
    *hi = c1 >= GF_CUT_ONE ? d->npairs_pad : (int)(blocks * c1 / GF_CUT_ONE) * GF_W;
}

/* Load balance without a clock: a worker that waits at a barrier had too
 * little work before it. Each boundary moves by 1/4096 of the work a step
 * towards the worker that waited longer. Every worker applies the same rule
 * to the same published waits, so all hold the same cuts. The shares decide
 * only who computes which pair or particle, never the result. */
enum { GF_CUT_STEP = GF_CUT_ONE / 4096 };

static void rebalance(int *cut, int nt, const gf_worker_out *wo, int pass)
{
    int old[GF_MAX_THREADS + 1];
    for (int t = 0; t <= nt; ++t) old[t] = cut[t];
    for (int t = 1; t < nt; ++t) {
        long below = pass ? wo[t - 1].wait_pass : wo[t - 1].wait_pairs;
        long above = pass ? wo[t].wait_pass : wo[t].wait_pairs;
        int c = old[t] + (below > above ? GF_CUT_STEP : (above > below ? -GF_CUT_STEP : 0));
        if (c <= old[t - 1]) c = old[t - 1] + 1;
        if (c >= old[t + 1]) c = old[t + 1] - 1;
        cut[t] = c;
    }
}

static void set_fail(gf_dem *d, gf_status st)
{
    int expected = GF_OK;
    atomic_compare_exchange_strong(&d->fail, &expected, (int)st);
}

/* Worker 0 after phase 3: figures of the step, in a fixed order. */
static void take_figures(gf_dem *d, int nt)
{
    double ke = 0.0, kr = 0.0, my = 0.0;
    const int chunks = d->np / GF_W;
    for (int c = 0; c < chunks; ++c) {
        ke += d->chunk_sums[3 * c];
        kr += d->chunk_sums[3 * c + 1];
        my += d->chunk_sums[3 * c + 2];
    }
    int contacts = 0;
    float ov = d->max_overlap;
    for (int t = 0; t < nt; ++t) {
        contacts += d->wout[t].contacts;
        if (d->wout[t].max_overlap > ov) ov = d->wout[t].max_overlap;
    }
    d->ke = ke;
    d->ke_rot = kr;
    d->com_y = d->total_mass > 0.0 ? my / d->total_mass : 0.0;
    d->contacts = contacts;
    d->max_overlap = ov;
    if (d->step > d->settle_steps) {
        d->sum_ke += d->ke;
        d->sum_com_y += d->com_y;
        d->driven_steps++;
    }
}

static int any_moved_far(const gf_dem *d, int nt)
{
    for (int t = 0; t < nt; ++t)
        if (d->wout[t].max_disp_sq > d->half_skin_sq) return 1;
    return 0;
}

static int all_finite(const gf_dem *d, int nt)
{
    for (int t = 0; t < nt; ++t)
        if (!d->wout[t].finite) return 0;
    return 1;
}

/* The cuts a worker steps with: its own copy, kept equal in all workers. */
typedef struct worker_cuts { int pairs[GF_MAX_THREADS + 1], pass[GF_MAX_THREADS + 1]; } worker_cuts;

/* Phases 1-3 for the current d->step; kick/drift as in gf_dem_particle_pass.
 * The waits of the previous step are read where no worker can be writing
 * them: wait_pairs after the last barrier of that step, wait_pass after the
 * pair barrier of this one. */
static void force_phases(gf_dem *d, int tid, int nt, long step, int kick, int drift, int rebuild,
                         worker_cuts *wc, int adapt, long *sense)
{
    if (rebuild) {
        if (tid == 0) {
            gf_status st = gf_dem_rebuild(d);
            if (st != GF_OK) set_fail(d, st);
        }
        barrier_wait(&d->barrier, tid, sense);
        if (atomic_load(&d->fail) != GF_OK) return;
    }
    gf_worker_out *o = &d->wout[tid];
    if (adapt) rebalance(wc->pairs, nt, d->wout, 0);
    int plo, phi, contacts = 0;
    share_pairs(d, wc->pairs[tid], wc->pairs[tid + 1], &plo, &phi);
    float ov = gf_dem_pair_forces(d, plo, phi, &contacts);
    long wpairs = barrier_wait(&d->barrier, tid, sense);
    if (adapt) rebalance(wc->pass, nt, d->wout, 1);
    o->wait_pairs = wpairs;
    int lo, hi;
    share_particles(d, wc->pass[tid], wc->pass[tid + 1], &lo, &hi);
    gf_wall_state ws = gf_dem_walls_at(d, step);
    gf_pass_out po = gf_dem_particle_pass(d, lo, hi, &ws, kick, drift);
    o->max_overlap = po.max_overlap > ov ? po.max_overlap : ov;
    o->max_disp_sq = po.max_disp_sq;
    o->contacts = contacts;
    o->finite = po.finite;
    o->wait_pass = barrier_wait(&d->barrier, tid, sense);
}

gf_status gf_dem_team_begin(gf_dem *d, int nthreads)
{
    if (!d || nthreads < 1 || nthreads > GF_MAX_THREADS) return GF_ERR_ARG;
    for (int t = 0; t < nthreads; ++t) atomic_store(&d->barrier.epoch[t].v, 0);
    d->barrier.n = nthreads;
    d->barrier.yield = NULL;
    d->team = nthreads;
    /* the workers decide from this snapshot: worker 0 changes the live flags */
    d->team_forces_valid = d->forces_valid;
    d->team_need_rebuild = d->need_rebuild;
    if (d->cut_team != nthreads) {       /* even shares to begin with */
        for (int t = 0; t <= nthreads; ++t)
            d->cut_pairs[t] = d->cut_pass[t] = (int)((long)GF_CUT_ONE * t / nthreads);
        d->cut_team = nthreads;
    }
    for (int t = 0; t < nthreads; ++t) d->wout[t].wait_pairs = d->wout[t].wait_pass = 0;
    atomic_store(&d->fail, GF_OK);
    return GF_OK;
}

gf_status gf_dem_step_worker(gf_dem *d, long nsteps, int tid, int nt)
{
    if (!d || nsteps < 0 || nt != d->team || tid < 0 || tid >= nt) return GF_ERR_ARG;
    long sense = 0;   /* barriers this worker has reached */
    long step = d->step;
    worker_cuts wc;
    for (int t = 0; t <= nt; ++t) { wc.pairs[t] = d->cut_pairs[t]; wc.pass[t] = d->cut_pass[t]; }
    const int adapt = nt > 1;
    if (!d->team_forces_valid) {
        force_phases(d, tid, nt, step, 0, 0, d->team_need_rebuild, &wc, 0, &sense);
        if (atomic_load(&d->fail) != GF_OK) return (gf_status)atomic_load(&d->fail);
        if (!all_finite(d, nt)) return GF_ERR_NANINF;
        if (tid == 0) take_figures(d, nt);
        barrier_wait(&d->barrier, tid, &sense);
        if (tid == 0) d->forces_valid = 1;
    }
    if (nsteps == 0) return GF_OK;
    int lo, hi;
    share_particles(d, wc.pass[tid], wc.pass[tid + 1], &lo, &hi);
    d->wout[tid].max_disp_sq = gf_dem_open_drift(d, lo, hi);
    barrier_wait(&d->barrier, tid, &sense);
    int rebuild = (d->team_forces_valid && d->team_need_rebuild) || any_moved_far(d, nt);
    for (long s = 0; s < nsteps; ++s) {
        int more = s + 1 < nsteps;
        ++step;
        force_phases(d, tid, nt, step, 1, more, rebuild, &wc, adapt && s > 0, &sense);
        if (atomic_load(&d->fail) != GF_OK) break;
        int finite = all_finite(d, nt);
        rebuild = any_moved_far(d, nt);
        if (tid == 0) {
            d->step = step;
            if (finite) take_figures(d, nt);
        }
        if (!finite) { if (tid == 0) set_fail(d, GF_ERR_NANINF); break; }
        /* worker 0 has read wout and the chunk sums before anyone writes them
         * again: those writes come after the next pair-force barrier */
    }
    gf_status st = (gf_status)atomic_load(&d->fail);
    barrier_wait(&d->barrier, tid, &sense);
    if (tid == 0) {
        if (st != GF_OK) d->forces_valid = 0;
        for (int t = 0; t <= nt; ++t) { d->cut_pairs[t] = wc.pairs[t]; d->cut_pass[t] = wc.pass[t]; }
    }
    return st;
}

gf_status gf_dem_step(gf_dem *d, long nsteps)
{
    if (!d) return GF_ERR_ARG;
    gf_dem_team_begin(d, 1);
    return gf_dem_step_worker(d, nsteps, 0, 1);
}
