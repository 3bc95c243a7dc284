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
 *   48      4 ng        Gamma nodes, strictly ascending, finite
 *   ..      4 np        period nodes, strictly ascending, finite, > 0
 *   ..      ng np node  nodes, Gamma fastest (node g + ng p): nq values,
 *                       nq uncertainties (one standard error, >= 0), a
 *                       uint32 censor mask (bit q: value q is a lower bound,
 *                       e.g. cycles to Lacey 0.9 not reached within the run)
 *   end-8   8           FNV-1a 64 of every byte before it
 */
#ifndef GRANFLOW_ENVELOPE_H
#define GRANFLOW_ENVELOPE_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GF_ENV_VERSION 1u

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

/**
 * Writes a table block into @p buf: nodes[g + ng p] at gamma[g], period[p].
 * @return GF_OK; GF_ERR_CAPACITY when size < gf_env_table_bytes(ng, np);
 *         GF_ERR_ARG for sizes out of range or nodes not strictly ascending
 *         (period > 0); GF_ERR_NANINF for a value or uncertainty that is not
 *         finite (a lower bound is a finite value with its censor bit).
 */
gf_status gf_env_table_write(void *buf, size_t size, int ng, const float *gamma, int np, const float *period,
                             const gf_env_node *nodes, uint32_t log_mask, uint64_t scene_id);

/** A table read in place: it points into the caller's block, which must
 *  outlive it and not change. */
typedef struct gf_env_table {
    const unsigned char *block;
    size_t bytes;
    int ng, np;
    uint32_t version, log_mask;
    uint64_t scene_id, checksum;
    float gamma_lo, gamma_hi, period_lo, period_hi;
} gf_env_table;

/**
 * Validates a block and describes it in @p t. Checks, in order: size at
 * least a header, magic, byte order, version, the header's total against
 * @p size (a truncated or extended block), node counts, the checksum, then
 * every node: ascending finite settings, finite values and uncertainties.
 * @return GF_OK; GF_ERR_ARG for NULL; GF_ERR_FORMAT for anything else (the
 *         first fault found is in @p why when not NULL: a short text). On a
 *         refusal @p t is cleared, so gf_env_query() on it is GF_ERR_ARG.
 */
gf_status gf_env_table_open(gf_env_table *t, const void *block, size_t size, const char **why);

/** The estimate at one setting. */
typedef struct gf_env_estimate {
    float gamma, period;        /**< the setting the values are for (clamped into the envelope when outside) */
    int inside;                 /**< 1: inside the envelope; 0: outside, values are those of the nearest edge */
    float value[GF_ENV_NQ];     /**< interpolated (bilinear; in log for the quantities of the log mask) */
    float sigma[GF_ENV_NQ];     /**< uncertainty: the corners' standard errors interpolated, combined in
                                     quadrature with the interpolation error */
    float interp_err[GF_ENV_NQ];/**< the interpolation error estimate: t (1 - t) |second difference| / 2
                                     along each axis, from the nodes around the cell (0 with two nodes) */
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
