/**
 * @file envelope.h
 * @brief The online mixer estimate: a table of calibrations over the drive
 * settings (Gamma, period) read from the caller's memory, interpolated for
 * the setting a controller runs now, and refined by stepping the
 * hydrodynamic model and tracers within a work budget per control tick.
 *
 * Table block (all numbers in the byte order of the machine that wrote it;
 * a block of the other order is refused; read with memcpy, so any
 * alignment):
 *
 *   offset  size        field
 *   0       8           magic "GFENV1\0\0"
 *   8       4           version (GF_ENV_VERSION)
 *   12      4           byte-order mark 0x01020304
 *   16      8           total bytes, checksum included
 *   24      4           ng: Gamma nodes, 2 .. 256
 *   28      4           np: period nodes, 2 .. 256
 *   32      4           nq: quantities per node (GF_ENV_NQ)
 *   36      4           log mask: bit q set, quantity q is interpolated in log
 *   40      8           scene id (what the table was computed for; the writer's choice)
 *   48      4 ng        Gamma nodes, strictly ascending
 *   ..      4 np        period nodes, strictly ascending, > 0
 *   ..      ng np node  nodes, Gamma fastest (node g + ng p): nq values,
 *                       nq uncertainties (one standard error, >= 0), a
 *                       uint32 censor mask (bit q: value q is a lower bound,
 *                       e.g. cycles to Lacey 0.9 not reached within the run)
 *   end-8   8           FNV-1a 64 of every byte before it
 *
 * Accepted ranges (gf_env_table_write refuses, and gf_env_table_open
 * refuses, anything else; every float must be finite):
 *  - log mask and censor masks: bits 0 .. GF_ENV_NQ - 1 only;
 *  - Gamma nodes: |x| <= GF_ENV_MAX and either 0 or |x| >= GF_ENV_TINY;
 *    period nodes: GF_ENV_TINY <= x <= GF_ENV_MAX (no subnormal setting, so
 *    a cell's width is a normal float whatever the FPU's flush-to-zero mode);
 *  - values: |v| <= GF_ENV_MAX; a quantity of the log mask
 *    GF_ENV_TINY <= v <= GF_ENV_MAX at every node;
 *  - uncertainties: 0 <= s <= GF_ENV_MAX (-0 is 0).
 * Within them every query of an accepted table is finite: a value within
 * its corners' range, interp_err <= 3 GF_ENV_MAX for a linear quantity, and
 * for a log quantity (whose relative error estimate exp(e) - 1 can pass
 * any float when neighbouring nodes differ by many orders of magnitude) at
 * most GF_ENV_ERR_MAX, an estimate that says the table cannot place the
 * value; sigma <= sqrt(GF_ENV_MAX^2 + interp_err^2).
 *
 * Cost (bench_online, one core): gf_env_query 3.7 us on average, 4.3 us at
 * the slowest of 4096 settings of a 16 x 16 table (19.6 kB); the refinement
 * (gf_refine_tick) keeps 99.9 % of its ticks within 1.0-1.3 ms at a budget
 * of 40 000 units, in 2.4 MB for the 50 x 80 model (0.7 MB on 25 x 40).
 */
#ifndef GRANFLOW_ENVELOPE_H
#define GRANFLOW_ENVELOPE_H

#include "core.h"
#include "granflow/config.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GF_ENV_VERSION 1u

/** Largest magnitude of a setting node, a value or an uncertainty of a table. */
#define GF_ENV_MAX 1e30f
/** Smallest magnitude of a nonzero setting node and of a log-interpolated value. */
#define GF_ENV_TINY 1e-30f
/** Ceiling of gf_env_estimate.interp_err (reached only by log quantities). */
#define GF_ENV_ERR_MAX 1e36f

/** What a node holds, in this order. */
typedef enum gf_env_qty {
    GF_ENV_P0 = 0,      /**< pressure scale p0 */
    GF_ENV_RHO_C,       /**< close packing rho_c */
    GF_ENV_C,           /**< viscosity exponent c */
    GF_ENV_ETA0,        /**< viscosity scale eta0 */
    GF_ENV_SLIP,        /**< side-wall slip length */
    GF_ENV_DIFF,        /**< mean tracer diffusivity over the bed */
    GF_ENV_CYCLES_LR,   /**< drive cycles to Lacey 0.9, left/right start */
    GF_ENV_CYCLES_TB,   /**< drive cycles to Lacey 0.9, top/bottom start */
    GF_ENV_UNMIXED,     /**< unmixed (regular) fraction of the bed */
    GF_ENV_NQ
} gf_env_qty;

/** Name of a quantity ("p0", "rho_c", ..., "unmixed"); "?" out of range. */
const char *gf_env_qty_name(int q);

/** One node of a table (for writing; a read table is not copied). */
typedef struct gf_env_node {
    float value[GF_ENV_NQ];
    float sigma[GF_ENV_NQ];
    uint32_t censored;
} gf_env_node;

/** Bytes of a table of ng x np nodes (0 when out of range). */
size_t gf_env_table_bytes(int ng, int np);

/** What gf_env_table_write() writes: the grid, its nodes, how they are read. */
typedef struct gf_env_table_desc {
    int ng;                     /**< Gamma nodes, 2 .. */
    const float *gamma;         /**< ng ascending Gamma nodes */
    int np;                     /**< period nodes, 2 .. */
    const float *period;        /**< np ascending period nodes */
    const gf_env_node *nodes;   /**< ng np nodes, nodes[g + ng p] at gamma[g], period[p] */
    uint32_t log_mask;          /**< bit q: quantity q is interpolated in log */
    uint64_t scene_id;          /**< the scene's identity, kept in the header */
} gf_env_table_desc;

/**
 * Writes a table block into @p buf: t->nodes[g + ng p] at t->gamma[g], t->period[p].
 * @return GF_OK; GF_ERR_CAPACITY when size < gf_env_table_bytes(ng, np);
 *         GF_ERR_ARG for sizes out of range, nodes not strictly ascending,
 *         anything else out of the accepted ranges above (censor bits beyond
 *         GF_ENV_NQ included; those of t->log_mask are dropped);
 *         GF_ERR_NANINF for a value or uncertainty that is not finite (a
 *         lower bound is a finite value with its censor bit).
 */
gf_status gf_env_table_write(void *buf, size_t size, const gf_env_table_desc *t);

/** A table read in place: it points into the caller's block, which must
 *  outlive it and not change. */
typedef struct gf_env_table {
    const unsigned char *block;
    size_t bytes;
    int ng, np;
    uint32_t version, log_mask;
    uint64_t scene_id, checksum;
    float gamma_lo, gamma_hi, period_lo, period_hi;
    /** Where the fault gf_env_table_open() refused is: the Gamma node or
     *  node column fault_g, the period node or node row fault_p and the
     *  quantity fault_q (gf_env_qty); -1 where the fault is not of one
     *  (e.g. fault_p = fault_q = -1 for Gamma node fault_g). All -1 when the
     *  table is accepted or the fault is in the header or the checksum. */
    int fault_g, fault_p, fault_q;
} gf_env_table;

/**
 * Validates a block and describes it in @p t. Checks, in order: size at
 * least a header, magic, byte order, version, the header's total against
 * @p size (a truncated or extended block), node counts, the checksum, the
 * log mask, then the Gamma and the period nodes (ascending, within range),
 * then every node in the order of the block, every quantity in order: value,
 * uncertainty, then its censor mask (the ranges above).
 * @return GF_OK; GF_ERR_ARG for NULL; GF_ERR_FORMAT for anything else (the
 *         first fault found is in @p fault when not NULL: problem a short
 *         text, which for a node's value or uncertainty starts with the
 *         quantity's name, e.g. "eta0: a node value not finite or beyond
 *         +-1e30"; key "gamma" or "period" with the node's index, or the
 *         quantity's name (gf_env_qty_name, "censored" for the mask) with
 *         the node's flat index g + ng p, NULL for the header, size or
 *         checksum; the node is also in t->fault_g, fault_p, the quantity
 *         in fault_q). On a
 *         refusal @p t is cleared but for the fault_* fields, so
 *         gf_env_query() on it is GF_ERR_ARG.
 */
gf_status gf_env_table_open(gf_env_table *t, const void *block, size_t size, gf_fault *fault);

/** The estimate at one setting. */
typedef struct gf_env_estimate {
    float gamma, period;        /**< the setting the values are for (clamped into the envelope when outside) */
    int inside;                 /**< 1: inside the envelope; 0: outside, values are those of the nearest edge */
    float value[GF_ENV_NQ];     /**< interpolated (bilinear; in log for the quantities of the log mask) */
    float sigma[GF_ENV_NQ];     /**< uncertainty: the corners' standard errors interpolated, combined in
                                     quadrature with the interpolation error */
    float interp_err[GF_ENV_NQ];/**< the interpolation error estimate: t (1 - t) |second difference| / 2
                                     along each axis, the largest of the cell's corners (0 with two nodes);
                                     in log, |value| (exp(that) - 1), at most GF_ENV_ERR_MAX */
    uint32_t censored;          /**< bit q: a corner used was a lower bound, so is the value */
} gf_env_estimate;

/**
 * Interpolates the table at (@p gamma, @p period). At a node the values are
 * the node's, bit for bit. Cost: a few hundred flops, no loop over the
 * table beyond two binary searches.
 * @return GF_OK inside; GF_ERR_RANGE outside the envelope (then @p e holds
 *         the values at the nearest point of its edge, with inside = 0: a
 *         clamped value, never an extrapolation); GF_ERR_NANINF for a
 *         setting that is not finite; GF_ERR_ARG for NULL.
 */
gf_status gf_env_query(const gf_env_table *t, float gamma, float period, gf_env_estimate *e);

#if GF_HAVE_HYDRO && GF_HAVE_MIX
#include "hydro.h"
#include "mix.h"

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
#endif

#ifdef __cplusplus
}
#endif
#endif
