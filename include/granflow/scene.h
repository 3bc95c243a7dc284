/**
 * @file scene.h
 * @brief The scene: a plain description of one run, filled by the caller.
 *
 * A scene mirrors the scene file format (tools/README.md, "Scene files"). The
 * library never reads files: the tools parse the file into this struct, and an
 * embedded caller may fill it directly, starting from gf_scene_defaults().
 * All quantities are dimensionless (mean diameter 1, mass of a diameter-1 disk
 * 1, g = 1, time unit sqrt(d/g)).
 */
#ifndef GRANFLOW_SCENE_H
#define GRANFLOW_SCENE_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/** How particles are placed at the start. */
typedef enum gf_scene_placement {
    GF_SCENE_PLACE_LATTICE = 0, /**< square lattice from the floor, with jitter */
    GF_SCENE_PLACE_FILE,        /**< caller supplies the particles (tools read a CSV) */
    GF_SCENE_PLACE_RAIN         /**< a loose start: disks at random, at rest, in a column
                                     above the floor filled to rain_fraction; they fall
                                     while settling (gf_dem_place_rain) */
} gf_scene_placement;

/** How the container is driven. */
typedef enum gf_scene_drive {
    GF_SCENE_DRIVE_NONE = 0,    /**< walls at rest */
    GF_SCENE_DRIVE_VERTICAL,    /**< floor and lid move: A (1 - cos(2 pi t / T)) */
    GF_SCENE_DRIVE_HORIZONTAL,  /**< both side walls move together */
    GF_SCENE_DRIVE_TAPS         /**< taps: the floor (and lid) makes one period of the
                               vertical motion, then rests for tap_rest; a cycle
                               is one tap and its rest */
} gf_scene_drive;

/** Longest scene name kept, including the terminating NUL. */
#define GF_SCENE_NAME_MAX 64

/** One run, exactly as the scene file describes it. */
typedef struct gf_scene {
    /* [scene] */
    char name[GF_SCENE_NAME_MAX];   /**< identifier used in output names */
    int dimension;            /**< 2 (disks); 3 is reserved */
    uint64_t seed;            /**< seed for every random draw of the run */

    /* [particles] */
    int count;                /**< number of particles, 1 .. GF_SCENE_MAX_PARTICLES */
    double diameter_min;      /**< diameters drawn uniformly from [min, max] */
    double diameter_max;
    double areal_density;     /**< mass per unit area, mass = rho_a pi r^2 */
    gf_scene_placement placement;
    double lattice_spacing;   /**< s > diameter_max */
    double lattice_jitter;    /**< j >= 0 with 2 j + diameter_max < s */
    double rain_fraction;     /**< rain: packing fraction of the column the disks start in,
                                   in [0.01, 0.5] (default 0.2) */

    /* [contact] model = hooke_history */
    double kn, gamma_n, kt, gamma_t, mu;
    double settle_mu;         /**< friction coefficient while settling (the steps up to
                                   settle_time); -1 (default): mu. A frictional settling
                                   followed by a lower mu makes a loose packing; with
                                   settle_mu > 0 and mu = 0 the pairs keep springs */
    int general_kernel;       /**< 1: the full particle kernel (tangential springs and their history,
                                   spins and torques, per-particle and per-pair radii and masses) whatever
                                   the scene; 0 (default): the kernel specialised to the scene, which keeps
                                   no springs or spins for mu = 0 and one radius for equal diameters
                                   (the same results, less memory, faster without friction) */

    /* [container] */
    double width;             /**< side walls at x = 0 and x = width */
    double height;            /**< lid at y = height; 0 for an open top */

    /* [drive] */
    gf_scene_drive drive;
    double gamma;             /**< peak wall acceleration over g */
    double period;            /**< T */
    double tap_rest;          /**< taps: time at rest after each tap (>= 0) */

    /* [gravity] */
    double g;                 /**< pointing to -y */

    /* [run] */
    double dt;
    double settle_time;       /**< undriven time before driving starts */
    int cycles;               /**< driven periods */
    int frames_per_cycle;     /**< phase bins per period */
    int allow_unstable_dt;    /**< 1: gf_dem_init accepts a dt above gf_dem_dt_limit, and
                                   gf_dem_step then watches for a blow-up instead (an
                                   overlap beyond diameter_min / 4: GF_ERR_UNSTABLE);
                                   0 (default): such a dt is refused */

    /* [grid] */
    double cell;              /**< coarse-graining cell edge */

    /* [solver] (granflow's own keys) */
    double skin;              /**< neighbour-list skin, in diameters (default 0.2) */
    int neighbors;            /**< neighbour-list capacity per particle (default 12) */
} gf_scene;

/** Largest particle count a scene may ask for. */
#define GF_SCENE_MAX_PARTICLES 10000000

/** A scene with every key at its documented default (the smoke-200 values). */
gf_scene gf_scene_defaults(void);

/**
 * Checks every value and every relation between values of a scene.
 * @param s      the scene
 * @param fault  filled with the first offending key ("section.key", e.g.
 *               "particles.lattice_spacing") and what it accepts (e.g. "a
 *               number > diameter_max") when the scene is rejected; may be NULL
 * @return GF_OK, or GF_ERR_ARG with @p fault set.
 */
gf_status gf_scene_check(const gf_scene *s, gf_fault *fault);

/** 1 when the drive moves the floor and lid (vertical shaking or taps). */
int gf_scene_drive_moves_floor(gf_scene_drive m);

/** Length of a driven cycle: period, plus tap_rest for taps. */
double gf_scene_cycle_time(const gf_scene *s);

/** Friction coefficient of the settling steps: settle_mu, or mu when it is -1. */
double gf_scene_settle_mu(const gf_scene *s);

/** Drive amplitude A = Gamma g (T / 2 pi)^2 (0 when the drive is off). */
double gf_scene_amplitude(const gf_scene *s);

/** Steps of settling: settle_time / dt, rounded. */
long gf_scene_settle_steps(const gf_scene *s);

/** Steps per cycle: period / dt, rounded (with drive none a cycle is still
 *  period long; with taps a cycle is (period + tap_rest) / dt). */
long gf_scene_cycle_steps(const gf_scene *s);

#ifdef __cplusplus
}
#endif
#endif
