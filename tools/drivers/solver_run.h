/* Solver set-up and the stepping loop shared by granflow run and ensemble. */
#ifndef GF_TOOLS_SOLVER_RUN_H
#define GF_TOOLS_SOLVER_RUN_H
#include "granflow/granflow.h"
#include <signal.h>
#include "scene_io.h"

/* Builds a solver for the scene in a fresh buffer (*buf_out, to free) and
 * places the particles; prints why on failure and returns NULL. */
gf_dem *make_solver(scene_file *sf, void **buf_out);

/* Seconds from a monotonic clock. */
double now_seconds(void);

typedef struct drive_opts {
    int threads;            /* workers of the solver */
    int quiet;              /* no progress line */
    int samples_per_frame;  /* field samples per frame and cycle (0: 5) */
    /* called when driving starts (cycle 0) and at the end of every driven
     * cycle (with taps: every tap and its rest) */
    void (*on_cycle)(void *ctx, const gf_dem *dem, long cycle);
    void *ctx;
    /* a run resumed from a checkpoint: the steps it had done and the field
     * samples it had taken (0, 0 for a fresh run) */
    long start, start_samples;
    /* called every checkpoint_every driven cycles (after that cycle's sample
     * and on_cycle) with the steps done and samples taken; a nonzero return
     * stops the loop there (drive_result.stopped) */
    long checkpoint_every;
    int (*on_checkpoint)(void *ctx, const gf_dem *dem, long done, long samples);
    void *ck_ctx;
    /* watch points (particle output): watch_next(ctx, done) names the next
     * step count > done at which on_watch wants the state (-1: none); the
     * loop stops there and calls on_watch. A watch at the run's first step
     * count is asked with done = start - 1. Chunking never changes the bits. */
    long (*watch_next)(void *ctx, long done);
    void (*on_watch)(void *ctx, const gf_dem *dem, long done);
    void *watch_ctx;
    /* a second accumulator that also takes the samples of the first half of
     * the driven cycles (2 (t - settling) <= the run's driven time), so that
     * an estimate can be made of each half (NULL: none) */
    gf_fields *fld_first;
    /* set (to the signal's number) by a signal handler: the loop runs on to
     * the end of the driven cycle in progress (at once while settling),
     * takes that cycle's sample, on_cycle and, with on_checkpoint, a
     * checkpoint there, and stops (drive_result.interrupted). NULL: none */
    volatile sig_atomic_t *stop;
} drive_opts;

typedef struct drive_result {
    gf_status status;
    double wall_s;          /* whole loop */
    double fields_s;        /* of which field sampling */
    long samples;
    int stopped;            /* on_checkpoint asked to stop (its return value) */
    int interrupted;        /* the signal that stopped the loop (drive_opts.stop), or 0 */
    int interrupt_checkpoint; /* 1: a checkpoint was written where it stopped */
} drive_result;

/* Settles and drives the scene's cycles; with fld, samples the driven phase
 * evenly, samples_per_frame times a frame and cycle. */
gf_status drive_solver(gf_dem *dem, const gf_scene *s, gf_fields *fld, const drive_opts *o, drive_result *r);
#endif
