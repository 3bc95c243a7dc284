/*
 * The time loop, runnable by a team of workers.
 *
 * A step is one phase and one barrier: every worker computes the pair
 * entries it holds (the pairs touching its band of particles, see
 * neighbor.c), then sums, applies walls and gravity, kicks and drifts its own
 * particles. Positions and velocities are double-buffered: a step reads one
 * buffer and writes the other, so no worker ever writes what another may
 * still read, and the barrier at the end of the step is the only one (plus
 * one around a rebuild, which worker 0 does alone). Per-step figures are
 * double-buffered by step parity for the same reason.
 * Every pair and particle result is the same whoever computes it, and sums
 * across particles are formed in index order, so any team size gives the
 * same bits.
 */
#include "dem_internal.h"

#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__)
static inline void spin_pause(void) { __builtin_ia32_pause(); }
#elif defined(__aarch64__) || defined(__arm__)
static inline void spin_pause(void) { __asm__ __volatile__("yield"); }
#else
static inline void spin_pause(void) {}
#endif

/* Spins at a barrier before the worker hands its core back. */
#define GF_SPINS_BEFORE_YIELD 4096u

/* When the team gives up (team_may_leave: POSIX threads, which hand their
 * cores back). Every step, each worker's hand-backs at the step barrier
 * before are known to all workers alike (wout, read after a barrier); a
 * step in which any worker handed its core back adds GF_LEAVE_MARK to a
 * score that loses a sixteenth a step. Past GF_LEAVE_AT (about eight such
 * steps in a row, or half the steps for a while) another process holds the
 * cores: the team ends the call at the next step and one worker does the
 * rest (the bits do not depend on the team). On an idle machine a step
 * barrier waits a few microseconds, far below a hand-back. */
#define GF_LEAVE_MARK 64

/* Spins; after a while hands the core back through the team's yield hook
 * (sched_yield under POSIX threads), so a machine with fewer free cores than
 * workers degrades gracefully instead of burning whole time slices.
 * Returns the spins it waited; *yields (when given) counts the hand-backs. */
static long barrier_wait(gf_barrier *b, int tid, long *mine, int *yields)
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
            if (++spins >= GF_SPINS_BEFORE_YIELD && b->yield) {
                b->yield();
                spins = 0;
                if (yields) ++*yields;
            }
        }
    }
    return total;
}

static void set_fail(gf_dem *d, gf_status st)
{
    int expected = GF_OK;
    atomic_compare_exchange_strong(&d->fail, &expected, (int)st);
}

/* Worker 0 after a step's barrier: figures of the step, in a fixed order.
 * figs 0: a settling step before the last of its call, whose energy and
 * centre of mass nobody reads (the next step's replace them, and only
 * driven steps are summed): the pass did not form them, and they stay as
 * they were; contacts and the largest overlap are taken at every step. */
static void take_figures(gf_dem *d, int nt, int par, int out, int figs)
{
    int contacts = 0;
    float ov = d->max_overlap;
    for (int t = 0; t < nt; ++t) {
        contacts += d->wout[out][t].contacts;
        if (d->wout[out][t].max_overlap > ov) ov = d->wout[out][t].max_overlap;
    }
    d->contacts = contacts;
    d->max_overlap = ov;
    if (!figs) return;
    /* worker 0's pass has summed its own chunks (gf_pass_out): the rest */
    const gf_worker_out *w0 = &d->wout[out][0];
    gf_ff ke = w0->ke, kr = w0->kr, my = w0->my;
    const int chunks = d->np / GF_W;
    const float *cs = d->chunk_sums[par];
    for (int c = w0->chained; c < chunks; ++c) {
        ke = gf_ff_add(ke, (gf_ff){ cs[3 * c], 0.0f });
        kr = gf_ff_add(kr, (gf_ff){ cs[3 * c + 1], 0.0f });
        my = gf_ff_add(my, (gf_ff){ cs[3 * c + 2], 0.0f });
    }
    d->ke = ke;
    d->ke_rot = kr;
    d->com_y = (my.hi + my.lo) * d->inv_mass;
    if (d->step > d->settle_steps) {
        d->sum_ke = gf_ff_add(d->sum_ke, d->ke);
        d->sum_com_y = gf_ff_add(d->sum_com_y, (gf_ff){ d->com_y, 0.0f });
        d->driven_steps++;
    }
}

static int any_moved_far(const gf_dem *d, int nt, int out)
{
    for (int t = 0; t < nt; ++t)
        if (d->wout[out][t].max_disp_sq > d->half_skin_sq) return 1;
    return 0;
}

static int all_finite(const gf_dem *d, int nt, int out)
{
    for (int t = 0; t < nt; ++t)
        if (!d->wout[out][t].finite) return 0;
    return 1;
}

/* A run let past the time-step limit (run.allow_unstable_dt) is watched:
 * an overlap beyond a quarter of the smallest diameter is far outside the
 * linear contact law and means the run has lost control; it stops with
 * GF_ERR_UNSTABLE and the state of the call's start. */
static int blown_up(const gf_dem *d, int nt, int out)
{
    if (!d->scene.allow_unstable_dt) return 0;
    const float lim = d->blowup_overlap;
    for (int t = 0; t < nt; ++t)
        if (d->wout[out][t].max_overlap > lim) return 1;
    return 0;
}

/* What one worker carries from step to step. */
typedef struct worker {
    gf_dem *d;
    int tid, nt;
    long sense;            /* barriers reached */
    long waited;           /* spins waited at step barriers, in all calls */
    int yields;            /* hand-backs at the last step barrier */
    int score;             /* hand-back score of the team (the same in every worker) */
    gf_pstate cur, nxt;    /* the buffers this step reads and writes */
} worker;

static void wait_all(worker *k) { barrier_wait(&k->d->barrier, k->tid, &k->sense, NULL); }

/* Worker 0, while no other worker runs: the instance takes the worker's
 * buffers as its current and spare state. */
static void publish_state(const worker *k)
{
    gf_dem *d = k->d;
    d->x = k->cur.x; d->y = k->cur.y; d->vx = k->cur.vx; d->vy = k->cur.vy; d->w = k->cur.w;
    d->x_alt = k->nxt.x; d->y_alt = k->nxt.y; d->vx_alt = k->nxt.vx; d->vy_alt = k->nxt.vy; d->w_alt = k->nxt.w;
    d->xv = k->cur.xv; d->xv_alt = k->nxt.xv;
}

/* Worker 0 rebuilds while the others wait; then all take the new pointers. */
static int rebuild_phase(worker *k)
{
    gf_dem *d = k->d;
    if (k->tid == 0) {
        publish_state(k);
        gf_dem_undo_layout(d);
        gf_status st = gf_dem_rebuild(d, k->nt);
        if (st != GF_OK) set_fail(d, st);
    }
    wait_all(k);
    if (atomic_load(&d->fail) != GF_OK) return 0;
    k->cur = gf_dem_cur(d);
    k->nxt = gf_dem_alt(d);
    return 1;
}

/* Pair forces and the particle pass of one step; out is the wout buffer;
 * figs 0: without the step's figures (take_figures) */
static void force_phase(worker *k, long step, int kick, int drift, int par, int out, int figs)
{
    gf_dem *d = k->d;
    const int t = k->tid;
    int dummy = 0, contacts = 0;
    /* entries of pairs whose first particle another worker owns: computed
     * here too, counted there */
    gf_wall_state ws = gf_dem_walls_at(d, step);
    float ov = gf_dem_pair_forces(d, &k->cur, d->seg_lo[t], d->seg_own[t], ws.mu, &dummy);
    float ov2 = gf_dem_pair_forces(d, &k->cur, d->seg_own[t], d->seg_hi[t], ws.mu, &contacts);
    if (ov2 > ov) ov = ov2;
    gf_pass_out po = gf_dem_particle_pass(d, &k->cur, &k->nxt, d->part_lo[t], d->part_hi[t], &ws, kick, drift,
                                          figs ? par : -1);
    gf_worker_out *o = &d->wout[out][t];
    o->max_overlap = po.max_overlap > ov ? po.max_overlap : ov;
    o->max_disp_sq = po.max_disp_sq;
    o->contacts = contacts;
    o->finite = po.finite;
    o->chained = po.chained;
    o->ke = po.ke; o->kr = po.kr; o->my = po.my;
    o->yields = k->yields;
    d->waited[t].spins = k->waited;      /* read by worker 0 at a rebuild */
    k->yields = 0;
    k->waited += barrier_wait(&d->barrier, t, &k->sense, &k->yields);
    if (kick || drift) { gf_pstate s = k->cur; k->cur = k->nxt; k->nxt = s; }
}

/* The team of a call: barrier, size and the flags the workers decide from;
 * the undo copy is the caller's (gf_dem_team_begin takes one, the carry-on
 * of a call keeps the call's). */
static void team_setup(gf_dem *d, int nthreads)
{
    for (int t = 0; t < nthreads; ++t) atomic_store(&d->barrier.epoch[t].v, 0);
    d->barrier.n = nthreads;
    d->barrier.yield = NULL;
    d->team = nthreads;
    /* the workers decide from this snapshot: worker 0 changes the live flags */
    d->team_forces_valid = d->forces_valid;
    d->team_need_rebuild = d->need_rebuild;
    d->team_relayout = d->seg_team != nthreads;
    d->team_may_leave = 0;
    d->team_left = 0;
    atomic_store(&d->fail, GF_OK);
    gf_dem_pack(d);   /* whatever changed the state since the last call */
}

gf_status gf_dem_team_begin(gf_dem *d, int nthreads)
{
    if (!d || nthreads < 1 || nthreads > GF_MAX_THREADS) return GF_ERR_ARG;
    team_setup(d, nthreads);
    /* the state as the call begins, put back if the call fails; a state
     * that is not finite is refused before anything changes */
    d->undo.refused = gf_dem_undo_save(d);
    return d->undo.refused;
}

gf_status gf_dem_step_worker(gf_dem *d, long nsteps, int tid, int nt)
{
    if (!d || nsteps < 0 || nt != d->team || tid < 0 || tid >= nt) return GF_ERR_ARG;
    if (d->undo.refused != GF_OK) return d->undo.refused;   /* nothing was changed */
    worker k = { d, tid, nt, 0, d->waited[tid].spins, 0, 0, gf_dem_cur(d), gf_dem_alt(d) };
    long step = d->step;
    /* a list laid out for another team is laid out again: same pairs, same
     * order, no change of bits */
    if (d->team_relayout) {
        if (tid == 0) {
            gf_dem_undo_layout(d);
            gf_status st = gf_dem_relayout(d, nt);
            if (st != GF_OK) set_fail(d, st);
        }
        wait_all(&k);
        if (atomic_load(&d->fail) != GF_OK) goto done;
    }
    int rebuild = d->team_need_rebuild;
    if (!d->team_forces_valid) {
        if (rebuild && !rebuild_phase(&k)) goto done;
        rebuild = 0;
        force_phase(&k, step, 0, 0, (int)(step & 1), 2, 1);
        if (!all_finite(d, nt, 2)) {
            if (tid == 0) set_fail(d, GF_ERR_NANINF);
            goto done;
        }
        if (tid == 0) take_figures(d, nt, (int)(step & 1), 2, 1);
        if (tid == 0) d->forces_valid = 1;
    }
    if (nsteps == 0) goto done;   /* worker 0 has taken the figures by the barrier there */
    {
        /* the opening kick and drift of the first step, from stored forces */
        int out = (int)(step & 1);
        d->wout[out][tid].max_disp_sq = gf_dem_open_drift(d, &k.cur, &k.nxt, d->part_lo[tid], d->part_hi[tid]);
        wait_all(&k);
        gf_pstate s = k.cur; k.cur = k.nxt; k.nxt = s;
        rebuild = rebuild || any_moved_far(d, nt, out);
    }
    int leave = 0;
    for (long s = 0; s < nsteps; ++s) {
        /* the last step of the call does not drift: the next call opens with it */
        int more = s + 1 < nsteps && !leave;
        ++step;
        int par = (int)(step & 1);
        if (rebuild && !rebuild_phase(&k)) break;
        /* the figures of a settling step are read only when it ends the call */
        const int figs = step > d->settle_steps || s + 1 == nsteps;
        force_phase(&k, step, 1, more, par, par, figs);
        int finite = all_finite(d, nt, par);
        rebuild = any_moved_far(d, nt, par);
        if (tid == 0) {
            d->step = step;
            if (finite) take_figures(d, nt, par, par, figs);
        }
        if (!finite) { if (tid == 0) set_fail(d, GF_ERR_NANINF); break; }
        if (blown_up(d, nt, par)) { if (tid == 0) set_fail(d, GF_ERR_UNSTABLE); break; }
        if (leave) {
            if (tid == 0) d->team_left = nsteps - 1 - s;
            break;
        }
        if (d->team_may_leave && nt > 1) {
            int y = 0;
            for (int q = 0; q < nt; ++q) y += d->wout[par][q].yields;
            k.score += (y > 0 ? GF_LEAVE_MARK : 0) - k.score / 16;
            leave = k.score > d->leave_at && s + 2 < nsteps;
        }
        /* what was read here from wout[par] and chunk_sums[par] is written
         * again two steps on, after the next barrier */
    }
done:
    /* every status was set before this barrier, so all workers read the same */
    wait_all(&k);
    gf_status st = (gf_status)atomic_load(&d->fail);
    if (tid == 0) {
        publish_state(&k);
        /* a failed call leaves the state of its start: particles, springs,
         * forces, figures, time and (rebuilt) neighbour list */
        if (st != GF_OK) gf_dem_undo_restore(d);
    }
    return st;
}

gf_status gf_dem_team_carry_on(gf_dem *d, long nsteps)
{
    if (!d || nsteps < 0) return GF_ERR_ARG;
    team_setup(d, 1);
    return gf_dem_step_worker(d, nsteps, 0, 1);
}

gf_status gf_dem_step(gf_dem *d, long nsteps)
{
    if (!d) return GF_ERR_ARG;
    gf_status st = gf_dem_team_begin(d, 1);
    if (st != GF_OK) return st;
    return gf_dem_step_worker(d, nsteps, 0, 1);
}
