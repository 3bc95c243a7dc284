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
static void barrier_wait(gf_barrier *b, int tid, long *mine)
{
    if (b->n <= 1) return;
    long e = ++*mine;
    atomic_store_explicit(&b->epoch[tid].v, e, memory_order_release);
    for (int t = 0; t < b->n; ++t) {
        if (t == tid) continue;
        unsigned spins = 0;
        while (atomic_load_explicit(&b->epoch[t].v, memory_order_acquire) < e) {
            spin_pause();
            if (++spins >= 4096u && b->yield) { b->yield(); spins = 0; }
        }
    }
}

/* [lo, hi) particles for worker t of nt, balanced by the chunks' pass cost */
static void share_particles(const gf_dem *d, int t, int nt, int *lo, int *hi)
{
    const int chunks = d->np / GF_W;
    const int32_t *cost = d->chunk_cost;
    long total = cost[chunks];
    int bounds[2];
    for (int e = 0; e < 2; ++e) {
        long target = total * (t + e) / nt;
        int a = 0, b = chunks;          /* first chunk c with cost[c] >= target */
        while (a < b) {
            int m = (a + b) / 2;
            if (cost[m] < target) a = m + 1; else b = m;
        }
        bounds[e] = a;
    }
    if (t == nt - 1) bounds[1] = chunks;
    *lo = bounds[0] * GF_W;
    *hi = bounds[1] * GF_W;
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

/* Phases 1-3 for the current d->step; kick/drift as in gf_dem_particle_pass. */
static void force_phases(gf_dem *d, int tid, int nt, long step, int kick, int drift, int rebuild,
                         long *sense)
{
    if (rebuild) {
        if (tid == 0) {
            gf_status st = gf_dem_rebuild(d);
            if (st != GF_OK) set_fail(d, st);
        }
        barrier_wait(&d->barrier, tid, sense);
        if (atomic_load(&d->fail) != GF_OK) return;
    }
    int lo, hi, contacts = 0;
    share_particles(d, tid, nt, &lo, &hi);
    /* the pairs whose i this worker owns (the list is grouped by i), so the
     * forces it sums next were mostly computed on its own core */
    const int32_t *start = d->pairs[d->cur].start;
    int plo = tid == 0 ? 0 : start[lo < d->n ? lo : d->n] / GF_W * GF_W;
    int phi = tid == nt - 1 ? d->npairs_pad : start[hi < d->n ? hi : d->n] / GF_W * GF_W;
    float ov = gf_dem_pair_forces(d, plo, phi, &contacts);
    barrier_wait(&d->barrier, tid, sense);
    gf_wall_state ws = gf_dem_walls_at(d, step);
    gf_pass_out po = gf_dem_particle_pass(d, lo, hi, &ws, kick, drift);
    gf_worker_out *o = &d->wout[tid];
    o->max_overlap = po.max_overlap > ov ? po.max_overlap : ov;
    o->max_disp_sq = po.max_disp_sq;
    o->contacts = contacts;
    o->finite = po.finite;
    barrier_wait(&d->barrier, tid, sense);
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
    atomic_store(&d->fail, GF_OK);
    return GF_OK;
}

gf_status gf_dem_step_worker(gf_dem *d, long nsteps, int tid, int nt)
{
    if (!d || nsteps < 0 || nt != d->team || tid < 0 || tid >= nt) return GF_ERR_ARG;
    long sense = 0;   /* barriers this worker has reached */
    long step = d->step;
    if (!d->team_forces_valid) {
        force_phases(d, tid, nt, step, 0, 0, d->team_need_rebuild, &sense);
        if (atomic_load(&d->fail) != GF_OK) return (gf_status)atomic_load(&d->fail);
        if (!all_finite(d, nt)) return GF_ERR_NANINF;
        if (tid == 0) take_figures(d, nt);
        barrier_wait(&d->barrier, tid, &sense);
        if (tid == 0) d->forces_valid = 1;
    }
    if (nsteps == 0) return GF_OK;
    int lo, hi;
    share_particles(d, tid, nt, &lo, &hi);
    d->wout[tid].max_disp_sq = gf_dem_open_drift(d, lo, hi);
    barrier_wait(&d->barrier, tid, &sense);
    int rebuild = (d->team_forces_valid && d->team_need_rebuild) || any_moved_far(d, nt);
    for (long s = 0; s < nsteps; ++s) {
        int more = s + 1 < nsteps;
        ++step;
        force_phases(d, tid, nt, step, 1, more, rebuild, &sense);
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
    if (tid == 0 && st != GF_OK) d->forces_valid = 0;
    return st;
}

gf_status gf_dem_step(gf_dem *d, long nsteps)
{
    if (!d) return GF_ERR_ARG;
    gf_dem_team_begin(d, 1);
    return gf_dem_step_worker(d, nsteps, 0, 1);
}
