/**
 * @file hydro.h
 * @brief Fixed-grid hydrodynamic stepper of the dense granular continuum.
 *
 * Two-dimensional (x across, z up), in the frame of the container, for the
 * solid (area) fraction rho and the velocity v:
 *   d(rho)/dt + div(rho v) = 0
 *   rho_s rho dv/dt = div sigma + f            (+ optional rho_s rho v.grad v)
 *   sigma = -p I + eta (grad v + grad v^T - (2/3) I div v) + zeta I div v + xi
 *   p = p0 / (1 - rho/rho_c) (less its value at rho_onset, and 0 below it,
 *   when rho_onset > 0),  eta = eta0 e^(c / (1 - rho/rho_c)),
 *   zeta = zeta0 e^(c / (1 - rho/rho_c))
 *   f = rho_s rho (-g z + g_x x - a_wall(t)),  a_wall = -A w^2 sin(w t + phase)
 *     along z (vertical drive) or x (horizontal), A = Gamma g / w^2, w = 2 pi / period
 * xi is an optional white-noise stress. Units are those of the scene
 * (diameter 1, g = 1, time sqrt(d / g)); rho_s = 4/pi gives a diameter-1
 * disk mass 1, so the "mass" of the stats counts diameter-1 disks.
 *
 * The grid is staggered (MAC): rho, p, eta, zeta at the centres of nx x nz
 * cells, vx on the (nx + 1) x nz vertical faces, vz on the nx x (nz + 1)
 * horizontal faces. Every array the stepper uses lives in the caller's buffer
 * (gf_hydro_bytes, gf_hydro_init); nothing is allocated, printed or timed.
 * The math block on top of src/hydro/hydro_internal.h gives the
 * discretisation and the derivation of the stability limits.
 *
 * Regularisation, all set by the caller and never silent:
 *  - rho / rho_c is bounded by rho_max_frac in p, eta and zeta (not in the
 *    mass: mass is conserved exactly); the cells clamped are counted;
 *  - eta and zeta are capped at eta_max; the cells capped are counted;
 *  - where a face's density is below rho_floor the face's mass is taken as
 *    rho_s rho_floor (forces are divided by it); a cell with rho < rho_floor
 *    is "empty". Forces, gravity included, are formed as densities first, so a
 *    hydrostatic balance holds in empty cells too.
 *
 * Cost (one core, RKL2, the vshake-2000-hydro material): a driven period
 * takes 6.5 s on 50 x 80 cells, 0.31 s on 20 x 32 and 0.044 s on 10 x 16
 * (bench/results/hydro_cost_by_grid.md); the cost goes with the cells and
 * with the viscous limit, that is with the viscosity cap eta_max.
 */
#ifndef GRANFLOW_HYDRO_H
#define GRANFLOW_HYDRO_H

#include "core.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gf_hydro gf_hydro;

/** Condition for the velocity tangential to a wall (the normal one is 0).
 *  With the ghost value u_g mirrored across the wall from the first interior
 *  value u_1 (distance h/2 each side, h the cell edge across the wall):
 *    NOSLIP:   u_g = -u_1                      (u = 0 at the wall)
 *    FREESLIP: u_g =  u_1                      (du/dn = 0: no shear stress)
 *    NAVIER:   u_g = (2 L - h) / (2 L + h) u_1 (u_wall = L du/dn, slip length
 *              L = slip[]; a friction coefficient beta, tau = beta u_wall,
 *              is L = eta / beta)
 *  A wall that slides at U (walls_in_lab) applies the same to u - U:
 *  u_g = U + alpha (u_1 - U). */
typedef enum gf_hydro_wall { GF_HYDRO_NOSLIP = 0, GF_HYDRO_FREESLIP, GF_HYDRO_NAVIER } gf_hydro_wall;

/** Index of a wall in gf_hydro_config::wall and ::slip. */
enum { GF_HYDRO_FLOOR = 0, GF_HYDRO_LEFT, GF_HYDRO_RIGHT, GF_HYDRO_LID };

/** Integration of the viscous stress. */
typedef enum gf_hydro_scheme {
    GF_HYDRO_PLAIN = 0, /**< one explicit step for everything (symplectic Euler) */
    GF_HYDRO_RKL2       /**< viscous stress by Runge-Kutta-Legendre super-steps
                             (s stages cover (s^2+s-2)/4 plain viscous limits;
                             a stiff viscous mode is damped by only about 1/2 per
                             super-step, so an approach to a steady state takes
                             about log2(1/tolerance) super-steps) */
} gf_hydro_scheme;

/** Most stages of an RKL2 super-step (covers (s^2 + s - 2) / 4 = 16448
 *  plain viscous steps). */
#define GF_HYDRO_RKL_MAX_STAGES 256

/** Fewest sub-steps a driven model takes per period: the drive's force and
 *  the walls' motion are held over a sub-step, first order in time. */
#define GF_HYDRO_DRIVE_STEPS 200

/** Largest fraction of a cell's gap to the density bound,
 *  rho_max_frac rho_c - rho, that one sub-step may close (times cfl): an
 *  accuracy limit where eta(rho) is steep, so that a long super-step cannot
 *  jump to rho_c (cells at the bound, where p and eta stay, are exempt). */
#define GF_HYDRO_PACK_STEP 1.0

/** Largest magnitude accepted for any real parameter (state is float). */
#define GF_HYDRO_BIG 1e30

/** The isotropic part of the viscous stress, tau = eta (grad v + grad v^T)
 *  + (zeta - k eta) I div v. GF_HYDRO_STRESS_PAPER: k = 2/3, the paper's
 *  (three-dimensional) form, the reference; in two dimensions it leaves a
 *  bulk viscosity of zeta + eta / 3 (the trace-free part of the strain is
 *  e - I div v / 2 in 2D). GF_HYDRO_STRESS_2D: k = 1, the two-dimensional
 *  deviator, bulk viscosity zeta. A longitudinal mode decays at
 *  (zeta + (2 - k) eta) k_x^2 / (rho_s rho). */
typedef enum gf_hydro_stress { GF_HYDRO_STRESS_PAPER = 0, GF_HYDRO_STRESS_2D = 1 } gf_hydro_stress;

/** Everything the stepper needs; start from gf_hydro_config_defaults(). */
typedef struct gf_hydro_config {
    int nx, nz;            /**< cells across and up, 2 .. 16384 each, nx nz <= 2^24 */
    double width, height;  /**< domain [0, width] x [0, height] (lid or not), > 0 */
    double p0;             /**< pressure scale, >= 0 */
    double rho_c;          /**< random close packing, (0, 1] */
    double c;              /**< viscosity divergence exponent, >= 0 */
    double eta0, zeta0;    /**< shear and bulk viscosity scales, >= 0 */
    double rho_s;          /**< material density, > 0 (default 4/pi) */
    double g;              /**< gravity along -z, any sign */
    double g_x;            /**< constant body acceleration along +x (a tilt or a
                                channel's driving), any sign; default 0 */
    gf_scene_drive drive;   /**< GF_SCENE_DRIVE_NONE, _VERTICAL or _HORIZONTAL */
    double gamma;          /**< peak drive acceleration over g, >= 0 */
    double period;         /**< drive period, > 0 */
    double phase;          /**< drive phase [rad], default 0 (the form above);
                                -pi/2 gives a_wall = A w^2 cos(w t), the wall
                                A (1 - cos w t) of the particle simulation */
    gf_hydro_wall wall[4]; /**< indexed by GF_HYDRO_FLOOR .. GF_HYDRO_LID */
    double slip[4];        /**< Navier slip length of each wall, >= 0 */
    double friction[4];    /**< Coulomb friction coefficient of each wall, >= 0: 0
                                (default, the paper's model) leaves the wall's
                                condition as it is; above 0 the wall's shear
                                stress is bounded by friction times the
                                compressive normal stress on it (-sigma_nn of the
                                cells beside it, 0 when they pull or are empty),
                                so the wall holds a loaded bed and lets a bed in
                                flight, which presses on nothing, slide freely */
    int lid;               /**< 1: the top is a wall (wall[GF_HYDRO_LID]); 0: open
                                top: no material crosses the top edge and there is
                                no shear stress there; size height so the bed stays
                                below it (stats.top_rho tells) */
    int periodic_x;        /**< 1: x is periodic (left and right walls unused) */
    int walls_in_lab;      /**< 1: the walls the drive does not move stay at rest in
                                the lab, as in the particle scenes (vertical drive:
                                the floor and lid move, the side walls stay; so in
                                the container's frame the side walls slide along z
                                at -v_drive(t); horizontal drive: the floor and lid
                                slide along x at -v_drive(t)), with
                                v_drive(t) = A w (cos(w t + phase) - cos(phase)) the
                                moving walls' velocity; 0 (default): every wall is
                                at rest in the container's frame */
    int advection;         /**< 1: include rho_s rho v.grad v (upwind); default 0 */
    int empty_inviscid;    /**< 1: an empty cell (rho < rho_floor) carries no viscous
                                stress, so the bed's surface is stress-free; 0
                                (default, the paper's model): it keeps eta0 e^c, and
                                a bed under a thin dilute layer and a wall (the lid,
                                or the closed top of an open domain) is held by the
                                layer's viscosity: a compacting 1D column of c = 0.05
                                then settles 6 times slower than its reduced equation */
    double internal_friction; /**< Coulomb friction inside the medium, >= 0: 0
                                (default, the paper's model) leaves the viscous
                                shear stress as it is; above 0 the shear stress
                                tau_xz at every corner off the walls is bounded by
                                internal_friction times the pressure there (the
                                mean of the four cells' p), so shear localises
                                where the load is small, as in a grain pile */
    double rho_onset;      /**< density where the pressure sets in, [0, rho_c):
                                0 (default): the paper's p = p0 / (1 - rho/rho_c);
                                above 0: p = p0 (1 / (1 - rho/rho_c) - 1 / (1 -
                                rho_onset/rho_c)) where rho > rho_onset and 0 below,
                                the paper's law less a constant (which moves nothing)
                                but with no pressure in a bed looser than the onset:
                                a bed in flight, whose grains carry no load, does
                                not expand as a gas */
    int no_tension;        /**< 1: the normal stresses never pull (grains have no
                                cohesion): each viscous normal stress is capped at
                                the cell's pressure, so sigma_xx, sigma_zz <= 0 and a
                                bed can leave the floor and open gaps; 0 (default,
                                the paper's model): the viscous stress resists a
                                dilation as much as a compression */
    gf_hydro_scheme viscous_scheme;
    gf_hydro_stress stress; /**< the isotropic part of tau (below); default the paper's */
    double cfl;            /**< fraction of the stability limit taken, (0, 1]
                                (up to GF_HYDRO_CFL_UNSTABLE_MAX with allow_unstable) */
    double rho_max_frac;   /**< bound of rho/rho_c in p, eta, zeta, (0, 0.999999] */
    double eta_max;        /**< cap of eta and zeta, > 0 */
    double rho_floor;      /**< least density dividing a force, (0, rho_c / 2] */
    double noise;          /**< noise stress amplitude, >= 0 (0: off): every
                                component of xi is noise N(0,1) / sqrt(dt dx dz),
                                fresh every sub-step (white in space and time) */
    uint64_t seed;         /**< seed of the noise */
    int allow_unstable;    /**< 1: cfl may exceed 1 (up to GF_HYDRO_CFL_UNSTABLE_MAX), so a
                                caller can measure where the scheme really loses
                                stability (granflow report's stability map); nothing
                                then guards the step, watch the state; 0 (default) */
} gf_hydro_config;

/** Largest cfl gf_hydro_check accepts with allow_unstable set. */
#define GF_HYDRO_CFL_UNSTABLE_MAX 64.0

/** Defaults: a 50 x 40 grid on 50 x 80 with an open top, no-slip walls,
 *  vshake-like material (p0 1, rho_c 0.85, c 0.15, eta0 = zeta0 = 0.1,
 *  rho_s 4/pi, g 1), drive off (gamma 2, period 7 preset), plain scheme,
 *  cfl 0.8, rho_max_frac 0.999, eta_max 1e6, rho_floor 1e-3, no noise. */
gf_hydro_config gf_hydro_config_defaults(void);

/**
 * Checks every field of a configuration.
 * @param c      the configuration
 * @param fault  on failure: the first offending field in key ("nx", "rho_c",
 *               "wall[2]", ...) and what it accepts ("an integer in 2 ..
 *               16384"); may be NULL
 * @return GF_OK or GF_ERR_ARG.
 */
gf_status gf_hydro_check(const gf_hydro_config *c, gf_fault *fault);

/** Bytes of caller memory a stepper for @p c needs (0 if @p c is invalid):
 *  about 4 (nx + 3)(nz + 3) bytes times 19 arrays, 25 with RKL2. */
size_t gf_hydro_bytes(const gf_hydro_config *c);

/**
 * Places a stepper in @p buf (no alignment needed). The state starts empty:
 * rho = 0, v = 0, t = 0.
 * @return GF_OK, GF_ERR_ARG (bad config or NULL), GF_ERR_CAPACITY (size < gf_hydro_bytes).
 */
gf_status gf_hydro_init(gf_hydro **h, const gf_hydro_config *c, void *buf, size_t size);

/** Sets the density of every cell: nx nz values, row by row from the floor
 *  (rho[k nx + i] is cell i across, k up), each finite and >= 0. Velocities
 *  are kept. Resets stats.mass_rounding.
 *  @return GF_OK, GF_ERR_NANINF (a value not finite) or GF_ERR_ARG (negative);
 *  on failure nothing changes. */
gf_status gf_hydro_set_density(gf_hydro *h, const float *rho);

/** Sets the face velocities: @p vx (nx + 1) nz values, vx[k (nx + 1) + i] on
 *  the face x = i dx; @p vz nx (nz + 1) values, vz[k nx + i] on z = k dz.
 *  Either may be NULL (kept). Values on walls are replaced by 0; with
 *  periodic x, vx on i = nx is replaced by the value on i = 0.
 *  @return GF_OK or GF_ERR_NANINF (nothing changes) for a value that is not
 *  finite or so large (near FLT_MAX) that the stability bounds overflow. */
gf_status gf_hydro_set_velocity(gf_hydro *h, const float *vx, const float *vz);

/**
 * Advances the state by @p tick (> 0) in as many sub-steps as stability
 * needs, each at most the current gf_hydro_dt_limit (the last two sub-steps
 * share what is left of the tick, so the tick is met exactly).
 * @param max_substeps  work budget, >= 1
 * @return GF_OK; GF_ERR_BUDGET when the tick needs more than max_substeps
 *   sub-steps (refused at once when the present limit already says so);
 *   GF_ERR_NANINF when a value stopped being finite (or was not finite at
 *   the start: refused before anything changes); GF_ERR_ARG for a bad
 *   tick or budget. On every failure the state (rho, v, t, step count) is
 *   the one at the start of the call.
 */
gf_status gf_hydro_advance(gf_hydro *h, double tick, long max_substeps);

/** Work of the pieces of gf_hydro_advance_within, in passes over the cells
 *  (a pass: about the work of one evaluation of the right-hand side). A
 *  sub-step of the plain scheme costs PLAIN_BEGIN + END passes; an RKL2
 *  super-step of s stages RKL_BEGIN + (s - 1) + END (its first stage is in
 *  the beginning). The beginning includes the copy of the state that comes
 *  back on failure; the end, the mass update and the new bounds. */
#define GF_HYDRO_PASSES_PLAIN_BEGIN 3
#define GF_HYDRO_PASSES_RKL_BEGIN 4
#define GF_HYDRO_PASSES_END 4

/**
 * Advances the state towards the time @p t_end in pieces of bounded work,
 * at most @p max_passes passes over the cells in this call: a control tick
 * of fixed cost however stiff the model. The sub-steps are those of
 * gf_hydro_advance over the same interval, and the result the same bits,
 * whatever the budgets of the calls; an RKL2 super-step is cut between its
 * stages, and the next call with the same @p t_end goes on with it.
 * Between calls the state (view, rho, v, t) is that of the last completed
 * sub-step; a super-step in progress is dropped by a call with another
 * t_end, by gf_hydro_advance and by gf_hydro_set_density / _velocity.
 * @param passes  passes made (may be NULL)
 * @return GF_OK when t reached t_end; GF_ERR_BUDGET when the budget ran out
 *   first (nothing lost: call again; gf_hydro_next_passes says how much the
 *   next piece needs, a budget of GF_HYDRO_PASSES_RKL_BEGIN or more always
 *   makes progress); GF_ERR_NANINF when a sub-step made a value that is not
 *   finite: the state is the one at the start of that sub-step;
 *   GF_ERR_ARG for t_end not after the present time, not finite or more
 *   than GF_HYDRO_BIG ahead, or a negative budget.
 */
gf_status gf_hydro_advance_within(gf_hydro *h, double t_end, long max_passes, long *passes);

/** Passes the next piece of gf_hydro_advance_within(h, t_end, ...) takes:
 *  the smallest budget with which that call makes progress; 0 for t_end
 *  not after the present time. */
long gf_hydro_next_passes(const gf_hydro *h, double t_end);

/**
 * The sub-step the stepper takes from the present state: cfl times the
 * combined limit of the scheme (see src/hydro/hydro_internal.h), with RKL2
 * the super-step.
 * The raw limits, without cfl, go to the pointers that are not NULL:
 * @param adv       1 / (largest outflow rate of a cell): donor-cell positivity
 * @param acoustic  2 / sqrt(largest acoustic eigenvalue bound)
 * @param viscous   2 / (largest viscous eigenvalue bound): a plain step's limit
 * Limits that do not bind are HUGE_VAL.
 */
double gf_hydro_dt_limit(const gf_hydro *h, double *adv, double *acoustic, double *viscous);

/** Viscous stages (stress evaluations per cell) a single sub-step of @p dt
 *  (at most gf_hydro_dt_limit) from the present state takes: 1 for the
 *  plain scheme or a step within the plain limit, s for an RKL2 super-step
 *  of s stages. 0 for NULL or a bad dt. A caller's bound on a sub-step's
 *  work before taking it. */
int gf_hydro_stages(const gf_hydro *h, double dt);

/** Read access to the live arrays (valid until the next call that changes
 *  the state). Element (i, k) of every array is at [k * stride + i]:
 *  rho, p, eta for cells i < nx, k < nz; vx_face for i <= nx, k < nz;
 *  vz_face for i < nx, k <= nz. */
typedef struct gf_hydro_view {
    int nx, nz, stride;
    double dx, dz, t;
    const float *rho, *vx_face, *vz_face, *p, *eta;
} gf_hydro_view;

gf_hydro_view gf_hydro_get_view(const gf_hydro *h);

/** Velocity at the centre of cell (ix, iz): the mean of its two faces
 *  (0 outside 0 <= ix < nx, 0 <= iz < nz). */
void gf_hydro_cell_velocity(const gf_hydro *h, int ix, int iz, double *vx, double *vz);

/** Density (packed nx nz, as gf_hydro_set_density takes it) into @p out. */
void gf_hydro_copy_density(const gf_hydro *h, float *out);

/** Counters and diagnostics. "Last call" is the last gf_hydro_advance. */
typedef struct gf_hydro_stats {
    long steps;          /**< sub-steps since init (part of the state) */
    long substeps_last;  /**< sub-steps of the last call (tried, if it failed) */
    double dt_last;      /**< last sub-step */
    double t;            /**< time of the state */
    long clamped_rho;    /**< most cells with rho > rho_max_frac rho_c in one sub-step of the last call */
    long clamped_eta;    /**< most cells with eta or zeta at eta_max in one sub-step of the last call */
    long empty;          /**< cells with rho < rho_floor now */
    double mass;         /**< rho_s sum of rho dx dz now (double sum, with the
                              float low parts the compensated update keeps) */
    double mass_rounding;/**< change of mass since gf_hydro_set_density that the
                              float rounding of the cell updates explains (the
                              flux differences themselves cancel exactly) */
    double top_rho;      /**< largest rho in the top row (open top: keep it small) */
    int rkl_stages;      /**< stages of the last sub-step (1: a plain viscous step) */
    long rhs_evals;      /**< viscous-stress evaluations since init, failed calls included */
    long rhs_evals_last; /**< the same, in the last call */
} gf_hydro_stats;

gf_hydro_stats gf_hydro_get_stats(const gf_hydro *h);

#ifdef __cplusplus
}
#endif
#endif
