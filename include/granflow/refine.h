/**
 * @file refine.h
 * @brief The online estimate refined at the setting in force: the
 * calibrated continuum model of an envelope table's estimate (envelope.h)
 * driven, one period recorded, tracers followed through it until they mix,
 * all in control ticks of bounded work. Needs the hydrodynamic model and
 * the mixer in the build (GF_HAVE_HYDRO, GF_HAVE_MIX).
 *
 * Cost (bench_online, one core): gf_refine_tick keeps 99.9 % of its ticks
 * within 1.0-1.3 ms at a budget of 40 000 units, in 2.4 MB for the 50 x 80
 * model (0.7 MB on 25 x 40).
 */
#ifndef GRANFLOW_REFINE_H
#define GRANFLOW_REFINE_H

#include "core.h"
#include "granflow/config.h"
#include "envelope.h"

#if GF_HAVE_HYDRO && GF_HAVE_MIX
#include "hydro.h"
#include "mix.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Refinement: at the setting in force, the calibrated continuum model of
 * the table's estimate is driven for a few periods, one period of it is
 * recorded as phase frames, and tracers follow that flow period by period
 * until both Lacey indices (left/right and top/bottom starts) reach the
 * target, all in ticks of bounded work. Work is counted in units of one
 * pass of the model over one cell (gf_hydro_advance_within: an RKL2
 * super-step is cut between its stages, so no model piece costs more than
 * GF_HYDRO_PASSES_RKL_BEGIN units a cell however stiff the model), of the
 * mixer's build (gf_mix_build_*: 2 units a cell to start, 8 a frame, 10 to
 * finish, 8 a tracer for the tracers' start) and of the tracers: a piece
 * is one RK4 step of a chunk of them (5 units a tracer, 7 with the noise
 * kick, and a unit a cell for the step's blend of the frames), and after
 * every period their two indices (4 units a tracer). A tick
 * never begins a piece whose bound passes what is left of its budget;
 * gf_refine_status.next_work is the bound of the next piece, the smallest
 * budget with which a tick makes progress. The largest piece is a few
 * passes over the cells or the tracers' start, so a tick of a fixed budget
 * has a fixed cost (bench/bench_online.c measures it: bench/README.md).
 */
typedef struct gf_refiner gf_refiner;

typedef struct gf_refine_config {
    gf_hydro_config model;   /**< grid, walls, material and scheme of the model; its drive, gamma, period,
                                  p0, rho_c, c, eta0 = zeta0 and the slip of Navier walls are set from the
                                  setting and the estimate at init */
    float fill_height;       /**< the start: solid fraction fill_phi below this height, rho_floor above */
    float fill_phi;
    int settle_periods;      /**< driven periods before one is recorded, >= 1 */
    int frames;              /**< phase frames of the recorded period, 4 .. 1000 */
    int tracers;             /**< 100 .. 10^7 */
    int max_periods;         /**< periods the tracers are followed at most, >= 1 */
    int steps_per_period;    /**< RK4 steps a period; 0: from the flow's speed (gf_mix_steps_per_period) */
    float lacey_target;      /**< (0, 1); 0.9 as the table's cycles */
    float sample_cell;       /**< side of the mixing index's sample cells, > 0 */
    float rho_min;           /**< a cell below this solid fraction is empty for the mixer */
    int noise;               /**< 1: tracers diffuse with the estimate's mean diffusivity */
    uint64_t seed;
} gf_refine_config;

/** Defaults for @p model: 4 settle periods, 20 frames, 4000 tracers, 400
 *  periods at most, steps from the flow, target 0.9, sample cells of 2.5
 *  cells, rho_min 0.05, noise on; fill_height and fill_phi 0 (set them). */
gf_refine_config gf_refine_config_defaults(const gf_hydro_config *model);

/** Bytes of a refiner (0 when the configuration is refused). */
size_t gf_refine_bytes(const gf_refine_config *c);

/**
 * Places a refiner in @p buf for the setting and estimate @p e (from
 * gf_env_query; an estimate outside the envelope is accepted as the caller
 * asks, since e->inside says so). @return GF_OK; GF_ERR_ARG for a refused
 * configuration or estimate (the model's check included); GF_ERR_CAPACITY.
 */
gf_status gf_refine_init(gf_refiner **r, const gf_refine_config *c, const gf_env_estimate *e, void *buf,
                         size_t size);

/** Where a refinement is. */
typedef enum gf_refine_phase { GF_REFINE_SETTLE = 0, GF_REFINE_RECORD, GF_REFINE_BUILD, GF_REFINE_MIX,
                               GF_REFINE_DONE } gf_refine_phase;

typedef struct gf_refine_status {
    gf_refine_phase phase;
    double model_time;        /**< of the model */
    int periods_mixed;        /**< periods the tracers have completed */
    float lacey_lr, lacey_tb; /**< after the last completed period */
    float lacey0_lr, lacey0_tb;/**< at the start (a sample cell across the colours' boundary is partly mixed) */
    float cycles_lr, cycles_tb;/**< first period at which each reached the target; -1 not yet (or never, when done) */
    long work_tick;           /**< units spent by the last tick */
    long work_total;          /**< units spent since init */
    long next_work;           /**< bound of the next piece of work: a tick needs at least this budget to progress */
    long min_budget;          /**< the largest piece's bound: a budget of this or more never stalls a tick */
    float progress;           /**< rough fraction done, 0 .. 1 */
} gf_refine_status;

/**
 * One control tick: does pieces of work while their bounds fit in @p budget.
 * @return GF_OK when the refinement is done (or was already); GF_ERR_BUDGET
 *         when there is more to do (the next tick goes on; a tick with a
 *         budget below next_work makes no progress); GF_ERR_NANINF or
 *         GF_ERR_NOCONV when the model failed (its state is that before the
 *         failing sub-step); GF_ERR_ARG for NULL or a negative budget.
 */
gf_status gf_refine_tick(gf_refiner *r, long budget, gf_refine_status *out);

#ifdef __cplusplus
}
#endif
#endif
#endif
