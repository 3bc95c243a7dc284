/**
 * @file core.h
 * @brief Status codes, memory alignment and version of the granflow library.
 *
 * Every fallible call returns a ::gf_status. The library never allocates,
 * prints, opens files or reads a clock; memory always comes from the caller.
 */
#ifndef GRANFLOW_CORE_H
#define GRANFLOW_CORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Alignment, in bytes, of every array the library places in a caller's buffer. */
#define GF_ALIGN 64

/** Result of every fallible library call. */
typedef enum gf_status {
    GF_OK = 0,          /**< success */
    GF_ERR_ARG,         /**< an argument or configuration value is out of range */
    GF_ERR_CAPACITY,    /**< the caller's buffer or a fixed capacity is too small */
    GF_ERR_NANINF,      /**< a non-finite value was found; the previous state is kept */
    GF_ERR_UNSTABLE,    /**< the requested step exceeds a stability limit */
    GF_ERR_BUDGET,      /**< a caller-given work budget was exhausted */
    GF_ERR_NOCONV,      /**< an iteration did not converge */
    GF_ERR_OVERLAP,     /**< particles overlap in a placement */
    GF_ERR_FORMAT,      /**< a memory block or table is malformed */
    GF_ERR_RANGE        /**< a query lies outside what a table covers */
} gf_status;

/**
 * Where a call found a fault in its input: the one shape every check of the
 * library fills (gf_scene_check, gf_hydro_check, gf_mix_check and the mixer's
 * build, gf_env_table_open, gf_dem_set_particles). A caller passes a
 * gf_fault or NULL; on a refusal it is filled, on success it is cleared
 * (key, accepted and problem NULL, index and other -1). Every text is a
 * string constant of the library.
 */
typedef struct gf_fault {
    const char *key;       /**< what is at fault: a scene key ("particles.lattice_spacing"), a configuration
                                or description field ("nx", "wall[2]", "period"), an array ("vx", "d"), a
                                table's quantity ("eta0"); NULL when the fault is not of one (a block's header) */
    long index;            /**< the element of that array (its flat index, a particle, a table node), or -1 */
    long other;            /**< the second element of a fault between two (the other particle of an
                                overlap, always the larger index), or -1 */
    const char *accepted;  /**< what would be accepted, e.g. "a number > diameter_max"; NULL when unsaid */
    const char *problem;   /**< what is wrong where the key alone does not say it, e.g. "checksum does not
                                match"; NULL otherwise */
} gf_fault;

/** Name of a status code, e.g. "GF_ERR_CAPACITY". Never NULL. */
const char *gf_status_str(gf_status s);

/** Human description of a status code. Never NULL. */
const char *gf_status_describe(gf_status s);

/** SIMD level the library was compiled for: "none", "avx2" or "avx512". */
const char *gf_simd_level(void);

/** Library version string, "MAJOR.MINOR.PATCH". */
const char *gf_version(void);

#ifdef __cplusplus
}
#endif
#endif
