/*
 * gf_dem_step_threads(): the worker team on POSIX threads. Compiled only with
 * the `threads` build option; the portable library needs none of it.
 */
#include "dem_internal.h"

#ifdef GF_HAVE_PTHREADS
#include <pthread.h>
#include <sched.h>

static void yield_core(void) { sched_yield(); }

typedef struct worker_arg {
    gf_dem *d;
    long nsteps;
    int tid, nt;
    gf_status st;
    _Atomic int *gate;   /* 0: wait, 1: run, 2: the team could not be started */
} worker_arg;

static void *worker_main(void *p)
{
    worker_arg *a = p;
    int g;
    while ((g = atomic_load(a->gate)) == 0) {}
    a->st = g == 1 ? gf_dem_step_worker(a->d, a->nsteps, a->tid, a->nt) : GF_ERR_ARG;
    return NULL;
}

/* Calls run on one worker after a team has left one early, before a team is
 * tried again: a team that leaves costs its first dozen steps at the pace
 * of the busiest core. GF_SOLO_CALLS after the first leave, twice as many
 * after each further one in a row, up to GF_SOLO_CALLS_MAX; a team that
 * keeps its call starts the count again. */
#define GF_SOLO_CALLS 16
#define GF_SOLO_CALLS_MAX 1024

gf_status gf_dem_step_threads(gf_dem *d, long nsteps, int nthreads)
{
    if (!d || nthreads < 1 || nthreads > GF_MAX_THREADS) return GF_ERR_ARG;
    if (nthreads == 1) return gf_dem_step(d, nsteps);
    if (d->solo_calls > 0) {
        d->solo_calls--;
        d->solo_steps += nsteps;
        return gf_dem_step(d, nsteps);
    }
    gf_status st = gf_dem_team_begin(d, nthreads);
    if (st != GF_OK) return st;
    d->barrier.yield = yield_core;
    d->team_may_leave = 1;
    pthread_t th[GF_MAX_THREADS];
    worker_arg args[GF_MAX_THREADS];
    _Atomic int gate = 0;
    int started = 1;
    for (int t = 0; t < nthreads; ++t) {
        args[t].d = d; args[t].nsteps = nsteps; args[t].tid = t; args[t].nt = nthreads;
        args[t].st = GF_OK; args[t].gate = &gate;
    }
    for (int t = 1; t < nthreads; ++t) {
        if (pthread_create(&th[t], NULL, worker_main, &args[t]) != 0) break;
        started++;
    }
    /* the workers wait at the gate until the whole team exists; if it cannot
     * be started, they leave and the steps run on the calling thread alone */
    atomic_store(&gate, started == nthreads ? 1 : 2);
    if (started == nthreads) worker_main(&args[0]);
    for (int t = 1; t < started; ++t) pthread_join(th[t], NULL);
    if (started != nthreads) return gf_dem_step(d, nsteps);
    st = args[0].st;
    if (st == GF_OK && d->team_left == 0) d->solo_backoff = 0;
    if (st == GF_OK && d->team_left > 0) {
        /* the team met another process on its cores: one worker does the rest */
        d->solo_backoff = d->solo_backoff ? (d->solo_backoff < GF_SOLO_CALLS_MAX ? 2 * d->solo_backoff : d->solo_backoff)
                                          : GF_SOLO_CALLS;
        d->solo_calls = d->solo_backoff;
        d->solo_steps += d->team_left;
        st = gf_dem_team_carry_on(d, d->team_left);
    }
    return st;
}
#else
gf_status gf_dem_step_threads(gf_dem *d, long nsteps, int nthreads)
{
    if (nthreads == 1) return gf_dem_step(d, nsteps);
    return GF_ERR_ARG;
}
#endif
