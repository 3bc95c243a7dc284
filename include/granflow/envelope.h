/**
 * @file envelope.h
 * @brief The online mixer estimate: a table of calibrations over the drive
 * settings (Gamma, period) read from the caller's memory, interpolated for
 * the setting a controller runs now (its refinement by the model, within a
 * work budget per control tick, is refine.h).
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
 * (refine.h) has its own.
 */
#ifndef GRANFLOW_ENVELOPE_H
#define GRANFLOW_ENVELOPE_H

#include "core.h"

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

#ifdef __cplusplus
}
#endif
#endif
