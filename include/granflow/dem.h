/**
 * @file dem.h
 * @brief Soft-disk molecular dynamics of a shaken container (DEM).
 *
 * Contact law: linear spring-dashpot with a history-carrying tangential spring
 * and Coulomb cap, term by term LAMMPS gran/hooke/history and
 * fix wall/gran hooke/history (include/README.md, "Physics").
 * Integrator: velocity Verlet (kick, drift, force, kick), the same splitting as
 * LAMMPS fix nve/sphere, second order and symplectic for the conservative part.
 *
 * Memory: gf_dem_bytes() says how much; gf_dem_init() places everything in the
 * caller's buffer; nothing grows afterwards. Two instances never interfere.
 *
 * Cost (this project's x86-64 machine, AVX-512, one worker; bench_dem,
 * bench/README.md): 5.1 ns a pair in the contact kernel (about 2.3 pairs a
 * particle in a dense bed), 8.2 ns a particle in the particle pass, 81 ns a
 * particle per neighbour-list rebuild (every few hundred steps), 2.9 us of
 * set-up per call; vshake-2000 (2000 disks, 50 000 steps a cycle) about 1.5
 * to 3 s a driven cycle. Memory: 1.35 to 1.76 MB for 2000 disks.
 */
#ifndef GRANFLOW_DEM_H
#define GRANFLOW_DEM_H

#include "core.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque solver instance, placed in the caller's buffer by gf_dem_init(). */
typedef struct gf_dem gf_dem;

/** Read-only view of the particle state (structure of arrays, length n).
 *  The arrays are indexed by storage slot, not by particle: every neighbour
 *  list rebuild renumbers the slots in cell order (for memory locality), so
 *  particle p (the p-th of gf_dem_set_particles or of the lattice) is at slot
 *  slot[p]. The pointers are valid until the next step. */
typedef struct gf_dem_view {
    int n;                 /**< particles */
    const float *x, *y;    /**< positions, lab frame */
    const float *vx, *vy;  /**< velocities */
    const float *w;        /**< spins (z component); NULL for an instance without spin (gf_dem_view_w) */
    const float *r;        /**< radii; NULL for a monodisperse instance, whose radius is @c radius */
    const float *m;        /**< masses; NULL for a monodisperse instance, whose mass is @c mass */
    float radius, mass;    /**< the one radius and mass of a monodisperse instance, else 0 */
    const float *fx, *fy;  /**< total force at the current step */
    const int32_t *id;     /**< id[k]: the particle held by slot k */
    const int32_t *slot;   /**< slot[p]: the slot of particle p; particle p is x[slot[p]], ... */
} gf_dem_view;

/* What an instance keeps follows from its scene (gf_dem_init): a scene
 * without friction (mu = 0) has no spins, since no torque ever acts, nor
 * does any scene of a build without rotation; a scene with
 * diameter_min = diameter_max keeps one radius and mass, not one a
 * particle or a pair. solver.general_kernel = 1 keeps everything (the same
 * results, more memory). These read a view whatever it keeps. */
/** Radius of slot @p k. */
static inline float gf_dem_view_r(const gf_dem_view *v, int k) { return v->r ? v->r[k] : v->radius; }
/** Mass of slot @p k. */
static inline float gf_dem_view_m(const gf_dem_view *v, int k) { return v->m ? v->m[k] : v->mass; }
/** Spin of slot @p k (0 for an instance without spin). */
static inline float gf_dem_view_w(const gf_dem_view *v, int k) { return v->w ? v->w[k] : 0.0f; }

/** Figures of the current step. */
typedef struct gf_dem_stats {
    long step;             /**< steps taken since init */
    double time;           /**< step * dt */
    double drive_time;     /**< time since driving started (0 while settling) */
    double ke;             /**< translational kinetic energy, total */
    double ke_rot;         /**< rotational kinetic energy, total */
    double com_y;          /**< centre-of-mass height, lab frame */
    double max_overlap;    /**< largest overlap since the last gf_dem_reset_max_overlap() */
    double wall_y;         /**< floor offset (vertical drive) */
    double wall_x;         /**< side-wall offset (horizontal drive) */
    long rebuilds;         /**< neighbour-list rebuilds so far */
    int pairs;             /**< pairs in the neighbour list */
    int contacts;          /**< pairs in contact at the current step */
    long driven_steps;     /**< steps taken with the drive on */
    double mean_ke_driven; /**< total translational KE averaged over the driven steps */
    double mean_com_y_driven; /**< centre-of-mass height averaged over the driven steps */
    long solo_steps;       /**< steps gf_dem_step_threads ran on one worker because the cores were busy
                                (another process held them); the bits are the same either way */
} gf_dem_stats;

/**
 * Bytes gf_dem_init() needs for this scene, including 64-byte alignment slack
 * and the copy of the state that lets a failed call leave the state it
 * began with. Returns 0 when the scene is rejected by gf_scene_check().
 */
size_t gf_dem_bytes(const gf_scene *s);

/**
 * Places a solver in @p buf (any alignment; @p size bytes). Particles are not
 * placed yet: call gf_dem_place_lattice() or gf_dem_set_particles().
 * @return GF_OK; GF_ERR_ARG for a rejected scene; GF_ERR_CAPACITY when
 *         @p size < gf_dem_bytes(s); GF_ERR_UNSTABLE when dt exceeds
 *         gf_dem_dt_limit(s) (unless the scene sets allow_unstable_dt).
 */
gf_status gf_dem_init(gf_dem **dem, const gf_scene *s, void *buf, size_t size);

/**
 * Places the scene's particles on its square lattice with jitter, diameters
 * drawn uniformly, all from the scene's seed (draw order: for every site in
 * fill order, diameter, then x jitter, then y jitter). Velocities and spins 0.
 * @return GF_OK; GF_ERR_ARG when the lattice does not fit the container.
 */
gf_status gf_dem_place_lattice(gf_dem *dem);

/**
 * Places the scene's particles for a loose start (placement = rain): at
 * random and at rest in a column above the floor, filled band by band (a
 * band diameter_max tall) to the packing fraction rain_fraction without
 * overlaps; diameters uniform in [diameter_min, diameter_max]; the same
 * seed, the same column. The disks fall while the scene settles; a settling
 * friction settle_mu above mu then leaves a loose packing.
 * @return GF_OK; GF_ERR_ARG when the placement is not rain or the column
 *         does not fit under the lid.
 */
gf_status gf_dem_place_rain(gf_dem *dem);

/** Particles a caller gives gf_dem_set_particles(): arrays of n, in the
 *  caller's order (particle p is the p-th of every array). */
typedef struct gf_dem_particles_desc {
    int n;                  /**< particle count, the scene's count */
    const float *x, *y;     /**< centres */
    const float *vx, *vy;   /**< velocities */
    const float *w;         /**< spins, or NULL for 0 */
    const float *d;         /**< diameters */
    float max_overlap;      /**< the largest overlap accepted between two disks or a disk and a wall */
} gf_dem_particles_desc;

/**
 * Sets the particles from the caller's arrays of length p->n (= scene count).
 * Diameters p->d, each within [diameter_min, diameter_max] of the scene; spins p->w (may be NULL for 0). Masses follow from the
 * scene's areal density. @return GF_OK; GF_ERR_ARG for a wrong n, a diameter
 * outside the scene's range, a particle outside the container, or a spin
 * other than 0 for an instance without spin; GF_ERR_NANINF for a non-finite
 * value (@p fault, may be NULL: the array in key, "x", "y", "vx", "vy", "w"
 * or "d", the particle in index, what is accepted); GF_ERR_OVERLAP when two
 * particles overlap by more than p->max_overlap (key "max_overlap", the
 * particles in index and other, the smaller first);
 * GF_ERR_CAPACITY when a particle has more neighbours than the scene allows.
 * On every failure the particles the solver had are kept.
 */
gf_status gf_dem_set_particles(gf_dem *dem, const gf_dem_particles_desc *p, gf_fault *fault);

/**
 * Advances @p nsteps time steps. The phase (settling, then driven) follows
 * from the step count and the scene. On return the state is at a full step.
 * @return GF_OK; GF_ERR_NANINF when a position, velocity, spin, radius or
 *         stored force is not finite as the call begins (refused before
 *         anything changes) or a value stops being finite on the way (a run
 *         out of control); GF_ERR_CAPACITY when the neighbour list overflows;
 *         GF_ERR_UNSTABLE, only for a scene with allow_unstable_dt, when an
 *         overlap passes diameter_min / 4 (a blow-up).
 *         On every failure the state is the one the call began with, bit for
 *         bit: particles, contact springs, forces, figures, step count and
 *         the neighbour list (same pairs, same order), so the run can go on
 *         from there as if the call had not been made. The price is a copy of
 *         the state at every call (about 14 floats a particle and 5 a listed
 *         pair; see bench/ for its time).
 */
gf_status gf_dem_step(gf_dem *dem, long nsteps);

/**
 * Prepares a team of @p nthreads workers (1 .. 64) for gf_dem_step_worker().
 * Call once before launching the workers of each stepping call; it keeps the
 * state for a failed call to return to. @return GF_OK; GF_ERR_ARG;
 * GF_ERR_NANINF when the state is not finite (see gf_dem_step): the workers
 * then return that at once and nothing changes.
 */
gf_status gf_dem_team_begin(gf_dem *dem, int nthreads);

/**
 * One worker's part of gf_dem_step(): every worker tid = 0 .. nthreads-1 of
 * the team must call it concurrently with the same @p nsteps. Workers meet at
 * spin barriers (C11 atomics; no system call), so the caller may run them on
 * any threads it owns (pthreads, an RTOS's tasks). Any team size gives the
 * same bits as one worker. Every worker returns the same status. On failure
 * worker 0 puts back the state of the call's start before it returns; use
 * the state once every worker has returned.
 */
gf_status gf_dem_step_worker(gf_dem *dem, long nsteps, int tid, int nthreads);

/**
 * gf_dem_step() on @p nthreads POSIX threads (the calling thread is worker 0).
 * Only in builds with the `threads` option; elsewhere it returns GF_ERR_ARG
 * for nthreads > 1. Thread stacks are mapped by the C library's
 * pthread_create, the only memory not taken from the caller's buffer.
 * A worker that waits long at a barrier hands its core back (sched_yield).
 * When the workers keep doing so (about eight steps in a row: another
 * process holds a core, and a team would step at the pace of its slowest
 * time slice), the team ends at the next step, the calling thread does the
 * rest of the call alone, and so do the next 16 calls before a team is
 * tried again (32, 64, ... up to 1024 while teams keep leaving; 16 again
 * after a team keeps its call). gf_dem_stats.solo_steps counts those
 * steps. The bits do not
 * depend on any of it.
 */
gf_status gf_dem_step_threads(gf_dem *dem, long nsteps, int nthreads);

/**
 * Bytes gf_dem_checkpoint() writes for the present state (it changes with the
 * neighbour list; query it right before each checkpoint). 0 for NULL.
 */
size_t gf_dem_checkpoint_bytes(const gf_dem *dem);

/**
 * Writes the complete state into @p buf: particles by slot, spins, forces,
 * wall springs, the live neighbour list with its tangential springs, pair
 * forces and team layout, step and rebuild counters, and the running figures
 * (max overlap, the sums behind mean_ke_driven and mean_com_y_driven). The
 * drive phase follows from the step count; the DEM draws no random numbers
 * once placed, so there is no generator state. The block starts with a
 * header (magic "GFDEMCK", format version, byte-order mark, size, a
 * fingerprint of the scene's physics and the solver's dimensions) and ends
 * with a 64-bit FNV-1a checksum of all before it. It is meant for the same
 * build on the same kind of machine; a block of another byte order or
 * version is refused. Call it between stepping calls, never while workers run.
 * @return GF_OK; GF_ERR_ARG for NULL; GF_ERR_CAPACITY when @p size is less
 *         than gf_dem_checkpoint_bytes(). The state is not changed.
 */
gf_status gf_dem_checkpoint(const gf_dem *dem, void *buf, size_t size);

/**
 * Checks, without changing anything, that @p buf holds a checkpoint that
 * gf_dem_restore() would accept for @p dem.
 * @return GF_OK; GF_ERR_FORMAT for a block that is damaged, truncated,
 *         extended, of another format version or byte order, or whose
 *         counts this instance cannot hold; GF_ERR_ARG for NULL or for a sound
 *         checkpoint of another scene (particle count, diameters, density,
 *         contact law, container, drive, gravity, dt, settling or solver keys
 *         differ; the seed and the run length may differ).
 */
gf_status gf_dem_checkpoint_check(const gf_dem *dem, const void *buf, size_t size);

/**
 * Puts back the state a checkpoint holds into @p dem, an instance of the same
 * scene (placed or not). Stepping on from there gives the same bits as the
 * run that wrote the checkpoint stepping on, for any team size.
 * @return what gf_dem_checkpoint_check() returns, plus GF_ERR_FORMAT when an
 *         index in the block points outside the instance; on every failure
 *         the state is the one the call found, bit for bit.
 */
gf_status gf_dem_restore(gf_dem *dem, const void *buf, size_t size);

/**
 * A bounded step for a control loop: advances up to @p steps_wanted steps
 * (one control tick) while the work stays within @p budget, counted in pair
 * evaluations plus particle updates (a step costs the entries of the live
 * neighbour list plus the particle count, known before the step is taken, so
 * a step is never begun that would pass the budget; the neighbour-list
 * rebuild a step may need is not counted). Steps are taken one
 * at a time, so each pays the copy of the state gf_dem_step() keeps for a
 * failed call (see there); any split of a tick into calls gives the same bits
 * as one call of gf_dem_step() with the same total.
 * @param steps_done steps taken by this call (may be NULL).
 * @return GF_OK when all steps were taken; GF_ERR_BUDGET when the budget ran
 *         out first: the state is that after *steps_done whole steps,
 *         consistent, and the next call continues from there exactly;
 *         GF_ERR_ARG for a negative count or budget; any status of
 *         gf_dem_step(), with the state after the steps that succeeded.
 */
gf_status gf_dem_advance(gf_dem *dem, long steps_wanted, long budget, long *steps_done);

/** The particle state, by slot (see gf_dem_view); valid until the next step. */
gf_dem_view gf_dem_get_view(const gf_dem *dem);

/** Figures of the current step. */
gf_dem_stats gf_dem_get_stats(const gf_dem *dem);

/** Restarts the running maximum of the overlap. */
void gf_dem_reset_max_overlap(gf_dem *dem);

/**
 * Largest time step gf_dem_init() accepts for this scene: t_0 / 10, with
 * t_0 = pi / omega_0 the undamped contact time of the lightest pair,
 * omega_0 = sqrt(k / m_eff_min), k = max(kn, 3 kt when mu > 0) (3 kt: the
 * tangential spring of two disks that also roll), and at most 0.5 / gamma,
 * gamma = max(gamma_n, 3 gamma_t when mu > 0), for the explicit dashpot.
 * The bound of a single spring under velocity Verlet, 2 / omega_0 = 6.4 t_0/10,
 * is not enough: a disk held by several contacts has faster modes, and a
 * settled bed already explodes at 0.9 x 2 / omega_0 (tests/test_extreme.c).
 * t_0 / 10 keeps every mode of a packing stable (Gershgorin: six contacts
 * of stiffness kn + 3 kt <= 2 k each on a lightest disk give
 * omega_max^2 <= 12 omega_0^2, so dt < 2 / omega_max holds up to about
 * 1.8 t_0 / 10) and the restitution within about 3 % (the reference
 * scenes use t_c / 50).
 */
double gf_dem_dt_limit(const gf_scene *s);

/** Contact time t_c = pi / sqrt(kn/m_eff - gamma_n^2/4) of a pair of masses m1, m2. */
double gf_dem_contact_time(double kn, double gamma_n, double m1, double m2);

/** Restitution e = exp(-gamma_n t_c / 2) of a pair (linear spring-dashpot). */
double gf_dem_contact_restitution(double kn, double gamma_n, double m1, double m2);

#ifdef __cplusplus
}
#endif
#endif
