/**
 * @file mix.h
 * @brief Mixing: tracers through a gridded, time-periodic velocity field.
 *
 * A flow is given on a grid of nx x ny cells of cx x cy covering the
 * container [0, nx cx] x [0, ny cy] (x across from the left wall, y up from
 * the floor), either steady (frames = 1: a cycle average) or as frames
 * phase-resolved frames of one period, frame k standing for phase
 * (k + 1/2) / frames. Between frames the velocity is linear in phase
 * (periodically wrapped). In space the mixer keeps each component on the
 * faces normal to it (a staggered grid: the mass-weighted mean of the two
 * cells), read bilinearly or conservatively (gf_mix_interp).
 *
 * Walls: the four sides of the grid. The faces on a wall carry no normal
 * velocity and the tangential one keeps its last value (free slip); so the
 * interpolated flow never points out of the container, and a position that
 * a finite step or a noise kick takes past a wall is reflected back in.
 *
 * Empty cells (density below rho_min in a frame: above a free surface, or
 * under a bed in flight) carry no velocity of their own; they take the mean
 * of their filled neighbours, layer by layer outwards, so that tracers near
 * a free surface move with the surface.
 *
 * Advection is the classical fourth-order Runge-Kutta scheme (error
 * O(h^4) per unit time for a smooth field). Noise is an Euler-Maruyama step
 * after each deterministic step h (Lie splitting, weak order 1):
 *     x += (grad(rho D) / rho) h + sqrt(2 D h) xi,    xi ~ N(0, 1) per axis,
 * with D a uniform diffusivity or one per cell. The drift term keeps a
 * distribution of tracers proportional to rho at rest under diffusion alone
 * (it is the Ito form of Fick's law for the tracer fraction in a medium of
 * density rho); it is evaluated by central differences between cell centres
 * and, where rho changes steeply (a free surface), limited to 2 D / cell.
 *
 * Mixing indices of a two-colour set of tracers are counted over square
 * sample cells of side sample_cell (the last column and row cut by the wall):
 * with p the overall fraction of colour 1, c_i the fraction in cell i and n_i
 * its tracers,
 *     s^2   = sum n_i (c_i - p)^2 / sum n_i          (count-weighted)
 *     s0^2  = p (1 - p)                              (fully segregated)
 *     sr^2  = p (1 - p) K / N                        (random: K cells hold tracers, N tracers)
 *     Lacey M = (s0^2 - s^2) / (s0^2 - sr^2),  intensity of segregation I = s^2 / s0^2.
 * M is 0 for a segregated start and reaches 1 (within binomial noise) when
 * the colours are randomly mixed at the scale of the sample cell.
 *
 * Unmixed regions are found by the finite-time Lyapunov exponent of the
 * deterministic period map: for a seed, the Jacobian of the map is formed
 * each period by central differences of four neighbours at distance delta
 * (re-placed around the seed every period), and the product over K periods
 * gives lambda = ln(largest singular value) / K per period. Regular motion
 * (a closed orbit, sheared or not) separates neighbours at most linearly in
 * time, chaotic motion exponentially; gf_mix_ftle_threshold() gives the
 * dividing value used by the tools.
 *
 * Everything lives in the caller's buffer (gf_mix_bytes first); no call
 * allocates, prints or reads a clock.
 *
 * Cost: a tracer step is one RK4 step (four bilinear reads of the faces
 * of two frames) and, with noise, one Euler-Maruyama kick; the steps a
 * period follow from the largest speed (gf_mix_steps_per_period). In the
 * online refinement (bench_online) a unit of tracer work costs 11 to 17 ns.
 */
#ifndef GRANFLOW_MIX_H
#define GRANFLOW_MIX_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gf_mixer gf_mixer;

/** How the face velocities are read between faces. */
typedef enum gf_mix_interp {
    /** bilinear: each component linear across and along its faces;
     *  second order for a smooth flow, divergence-free only to O(cell^2) */
    GF_MIX_BILINEAR = 0,
    /** conservative: each component linear across the cell between its two
     *  faces and constant along them (the lowest-order Raviart-Thomas
     *  field); inside every cell the divergence is exactly the cell's
     *  discrete one, so after the projection a steady flow keeps areas
     *  exactly and tracers keep the bed's density; first order along faces */
    GF_MIX_CONSERVATIVE = 1
} gf_mix_interp;

/** A gridded flow and the mixer's settings. Arrays are row by row from the
 *  floor, frame after frame: frames * ny * nx values. */
typedef struct gf_mix_flow_desc {
    int nx, ny;             /**< cells across and up, each at least 2 */
    int frames;             /**< 1 (steady) or the phase frames of one period */
    float cx, cy;           /**< cell edges, > 0 */
    float period;           /**< duration of one period, > 0 */
    const float *vx, *vy;   /**< velocity per frame and cell */
    const float *rho;       /**< density per frame and cell (solid fraction), or NULL: uniform 1 */
    float rho_min;          /**< a cell with rho below is empty (its velocity is filled in), >= 0 */
    const float *diff;      /**< diffusivity per cell (ny * nx, one for all frames), or NULL */
    float diffusivity;      /**< uniform diffusivity when diff is NULL; 0: no noise (the only value
                                 a build without noise, -Dnoise=false, accepts) */
    float sample_cell;      /**< side of the mixing index's sample cells, > 0 */
    uint64_t seed;          /**< noise and seeding draws */
    int project;            /**< nonzero: make the period-mean mass flux divergence-free (see below) */
    gf_mix_interp interp;   /**< how velocities are read between faces */
} gf_mix_flow_desc;

/** Checks a description: sizes and settings in range (GF_ERR_ARG), every
 *  array value finite (GF_ERR_NANINF), rho and diff not negative
 *  (GF_ERR_ARG). On a fault fills @p where (may be NULL): key names the
 *  array ("vx", "rho", ...) or the setting ("nx", "period", ...), index the
 *  flat index of the value in the array (-1 for a setting), accepted what
 *  it accepts. */
gf_status gf_mix_check(const gf_mix_flow_desc *d, gf_fault *where);

/** Bytes a mixer for @p d needs; 0 when gf_mix_check fails. */
size_t gf_mix_bytes(const gf_mix_flow_desc *d);

/** The same for a description whose arrays are not filled yet (they are
 *  not read; the layout depends on the sizes and settings only): what
 *  gf_mix_bytes gives once they are. 0 when a size or setting is refused. */
size_t gf_mix_bytes_plan(const gf_mix_flow_desc *d);

/** Places a mixer in @p buf (GF_ALIGN-aligned or not): copies the flow,
 *  fills empty cells and forms the noise fields. The description's arrays
 *  are not used afterwards. The same as gf_mix_build_start, a
 *  gf_mix_build_frame for every frame and gf_mix_build_finish, after
 *  gf_mix_check of every array (nothing is placed for a refused one). */
gf_status gf_mix_init(gf_mixer **out, const gf_mix_flow_desc *d, void *buf, size_t size, gf_fault *where);

/**
 * The build of gf_mix_init in pieces of bounded work, for a control loop
 * (the same bits as gf_mix_init). gf_mix_build_start checks the sizes and
 * settings (and @p d->diff), places the mixer and reads no frame:
 * O(cells). gf_mix_build_frame takes the next frame (0, 1, ... in order),
 * checking its arrays: a few passes over the cells. gf_mix_build_finish the
 * period-mean parts (flux divergence, seeding weights, noise grids): a few
 * passes, plus the projection's iterations when @p d->project is set (not
 * bounded: the refinement sets project = 0). Every piece takes the same
 * @p d. Until the finish the mixer is refused by seed, advect, indices and
 * ftle (GF_ERR_ARG). A frame whose arrays are refused (GF_ERR_NANINF or
 * GF_ERR_ARG with @p where) is not taken: a corrected one may be given.
 */
gf_status gf_mix_build_start(gf_mixer **out, const gf_mix_flow_desc *d, void *buf, size_t size, gf_fault *where);
gf_status gf_mix_build_frame(gf_mixer *m, const gf_mix_flow_desc *d, gf_fault *where);
gf_status gf_mix_build_finish(gf_mixer *m, const gf_mix_flow_desc *d, gf_fault *where);


/** The projection (gf_mix_flow_desc.project): a velocity sampled from particles
 *  carries noise whose period mean has a divergence, and over hundreds of
 *  periods tracers pile up in its sinks (a real bed keeps its density). So
 *  a potential phi with div(rho_f grad phi) = div <rho u> (the period-mean
 *  mass flux over the faces, rho_f the faces' mean density, floored at 1e-3
 *  of its largest value; no flux through the walls) is solved by conjugate
 *  gradients, and grad phi is taken off every frame's face velocities. Reports the iterations and the rms divergence of the mean
 *  flux, relative to |flux| / cell, before and after. */
void gf_mix_projection(const gf_mixer *m, int *iterations, float *div_before, float *div_after);

/**
 * The tracers' density over periods (gf_mix_restore_density). The
 * projection makes the period-mean mass flux divergence-free, but tracers
 * follow the frames, and the map of one period (a Lagrangian mean, drift
 * included) need not keep a density: under a shaken bed tracers thin out
 * along the channel between two rolls where the grains' density is
 * uniform. The restore measures that and takes it off: probes on a
 * lattice x lattice lattice in every cell of r->rho > 0, each weighing its
 * share of the cell's rho, are carried r->periods periods without noise
 * and deposited cloud-in-cell onto the cell centres; their gain a period
 * g (the deposit after against the same deposit at the start) gives a
 * steady potential psi with div(rho_f grad psi) = g / period (rho_f the
 * faces' period-mean density, floored as the projection's), and grad psi
 * is added to every frame's faces, so the added mass flux carries the
 * gain off. That is one round; r->rounds of them, each measured anew, and
 * a round that leaves the gain no smaller is taken back and ends the
 * restore. Cost: (rounds + 1) periods of lattice^2 probes a filled cell,
 * and a conjugate-gradient solve a round. The noise is not touched.
 */
typedef struct gf_mix_restore_desc {
    const float *rho;   /**< the density the tracers should keep, per cell (ny * nx), >= 0, not all 0
                             (the one they are seeded with, gf_mix_seed_density) */
    int lattice;        /**< probes per cell along each axis, 1 .. 16 */
    int periods;        /**< periods a round carries the probes, 1 .. 1000 */
    int rounds;         /**< corrections, 0 .. 100 (0: the gain is measured only) */
    int steps;          /**< steps a period, 1 .. 1e6 (gf_mix_steps_per_period) */
} gf_mix_restore_desc;

/** What gf_mix_restore_density did. */
typedef struct gf_mix_restore_report {
    float gain_before;  /**< rms gain a period over the cells of rho > 0, relative to their mean rho, at the start */
    float gain_after;   /**< the same after the rounds kept */
    int rounds;         /**< rounds kept */
    int iterations;     /**< conjugate-gradient iterations, summed over the rounds */
} gf_mix_restore_report;

/** Bytes of work gf_mix_restore_density needs: 3 lattice^2 + 6 floats a
 *  cell and the faces' 2; 0 for a mixer not built or a lattice out of range. */
size_t gf_mix_restore_bytes(const gf_mixer *m, const gf_mix_restore_desc *r);

/** Restores the tracers' density as above. GF_ERR_ARG (with @p where: the
 *  setting, or "rho" and the cell) for a mixer not built or a setting out
 *  of range, a negative or all-zero rho; GF_ERR_NANINF for a non-finite
 *  rho; GF_ERR_CAPACITY for a work buffer below gf_mix_restore_bytes. The
 *  mixer is not touched on a fault. @p rep may be NULL. */
gf_status gf_mix_restore_density(gf_mixer *m, const gf_mix_restore_desc *r, void *work, size_t size,
                                 gf_mix_restore_report *rep, gf_fault *where);

/** Bytes of work gf_mix_confine needs (two ints a cell); 0 for a mixer not built. */
size_t gf_mix_confine_bytes(const gf_mixer *m);

/** Keeps tracers inside a density: a tracer in a cell of @p rho == 0 (above
 *  the bed, say, at the phase the tracers are counted at, where no grain
 *  is) is moved to the nearest point of the nearest cell of rho > 0 (the
 *  nearest by steps to the four neighbours, found breadth first); the flow
 *  filled into empty cells and the noise can carry tracers out of the bed
 *  where nothing brings them back. @p moved (may be NULL) counts them.
 *  Cost: a pass over the cells and one over the tracers. GF_ERR_ARG (with
 *  @p where) for a mixer not built, a NULL or all-zero rho, a negative rho,
 *  n < 0; GF_ERR_NANINF for a non-finite rho or position (nothing moved);
 *  GF_ERR_CAPACITY for work below gf_mix_confine_bytes. */
gf_status gf_mix_confine(const gf_mixer *m, const float *rho, float *x, float *y, int n, void *work, size_t size,
                         long *moved, gf_fault *where);

/** Container size nx cx by ny cy. */
void gf_mix_extent(const gf_mixer *m, float *width, float *height);

/** Largest speed over the frames and cells (after filling). */
float gf_mix_max_speed(const gf_mixer *m);

/** Suggested steps per period: the largest speed moves at most a quarter of
 *  a cell per step, and at least 4 steps. */
int gf_mix_steps_per_period(const gf_mixer *m);

/** Sums per cell of gf_mix_dispersion_add: samples, displacement and its
 *  square per axis. */
enum { GF_MIX_DISP_N, GF_MIX_DISP_X, GF_MIX_DISP_Y, GF_MIX_DISP_XX, GF_MIX_DISP_YY, GF_MIX_DISP_SUMS };

/** The moves of n particles over one period on a grid of nx x ny cells
 *  of cx x cy (gf_mix_dispersion_add): positions at the same phase of
 *  consecutive periods, in the container's frame. */
typedef struct gf_mix_moves_desc {
    int nx, ny;                 /**< cells, 1 .. */
    float cx, cy;               /**< cell sides, > 0 */
    const float *x0, *y0;       /**< n starts */
    const float *x1, *y1;       /**< n ends, a period later */
    int n;                      /**< particles, >= 0 */
} gf_mix_moves_desc;

/** The particles' own dispersion, measured: adds the displacements
 *  (x1 - x0, y1 - y0) of the moves @p mv, each to the cell of its start
 *  (x0, y0) (a start outside the grid counts in the nearest edge cell), to
 *  sums[cell GF_MIX_DISP_SUMS + k] (nx ny GF_MIX_DISP_SUMS doubles, the caller's).
 *  GF_ERR_NANINF, nothing added, for a non-finite position. */
gf_status gf_mix_dispersion_add(const gf_mix_moves_desc *mv, double *sums);

/** What gf_mix_dispersion_field saw over the whole grid. */
typedef struct gf_mix_dispersion_stats {
    double samples;      /**< displacements summed */
    double dof;          /**< their degrees of freedom (samples less one per cell used) */
    double dx, dy;       /**< the grid's pooled diffusivity per axis */
    double bias_share;   /**< share of the raw variance taken off as the mean flow's (its spread in a cell, or its pairs') */
    double flow_dx, flow_dy; /**< with flow sums: the mean flow's own pairs' variance over 2 period, per axis */
    double raw_dx, raw_dy;   /**< the grains' variance over 2 period, per axis, nothing taken off */
} gf_mix_dispersion_stats;

/** The dispersion sums gf_mix_dispersion_field() reads and how it pools them. */
typedef struct gf_mix_dispersion_desc {
    int nx, ny;                 /**< cells, as the sums were added */
    float cx, cy;               /**< cell sides */
    float period;               /**< the lag of the displacements, > 0 */
    const double *sums;         /**< nx ny GF_MIX_DISP_SUMS sums of gf_mix_dispersion_add */
    const double *flow_sums;    /**< the same of the mean flow alone, or NULL (see gf_mix_dispersion_field) */
    int pool;                   /**< pooling half width in cells, 0 .. 64 */
    double min_dof;             /**< fewest degrees of freedom a block's own value needs, >= 0 */
} gf_mix_dispersion_desc;

/**
 * The self-diffusivity of the particles per cell from dispersion sums: in a
 * cell, the variance of the displacements over a lag of d->period per axis
 * about the cell's mean, less what the mean flow does alone, pooled over
 * the (2 d->pool + 1)^2 block of cells around it weighted by degrees of
 * freedom (samples - 1 per cell), over 2 period: D_x and D_y.
 *
 * What the mean flow does alone: with d->flow_sums (may be NULL; sums of
 * the same kind and grid: the same displacements made by the mean flow's
 * period map, e.g. of tracer pairs as far apart as the grains' neighbours),
 * the block's mean variance of those is taken off the grains'. Without, the
 * spread of the cells' mean displacement across a cell (the central-
 * difference gradients g of the cell means, per cell width: g^2 / 12 per
 * direction, what a period map that varies linearly across the cell gives)
 * is taken off each cell's. Never below 0.
 *
 * @p diff gets (D_x + D_y) / 2, the isotropic diffusivity gf_mix_flow_desc.diff
 * takes; @p dx_out, @p dy_out (may be NULL) each axis. A block of fewer than
 * d->min_dof degrees of freedom (a cell the particles hardly visit) takes
 * the whole grid's pooled value. The relative standard error of a pooled
 * value is about sqrt(2 / dof). GF_ERR_ARG for a size out of range, pool
 * outside [0, 64], a negative count or square; GF_ERR_NANINF for a
 * non-finite sum.
 */
gf_status gf_mix_dispersion_field(const gf_mix_dispersion_desc *d, float *diff, float *dx_out, float *dy_out,
                                  gf_mix_dispersion_stats *st);

/** Self-diffusivity of a dense gas of disks of @p diameter at solid
 *  fraction phi and granular temperature T (velocity variance per axis), in
 *  the first Enskog approximation: D = diameter sqrt(pi T) / (8 phi chi),
 *  chi = (1 - 7 phi / 16) / (1 - phi)^2 the pair correlation at contact
 *  (Henderson). Inelasticity is left out (it changes D by a factor of order
 *  (1 + e) / 2). 0 where phi or T is not positive or phi >= 1. */
float gf_mix_enskog_diffusivity(float phi, float T, float diameter);

/** Velocity at (x, y) and time t (phase t / period). */
void gf_mix_velocity(const gf_mixer *m, float x, float y, double t, float *vx, float *vy);

/** Places n tracers with probability proportional to the frame-averaged rho
 *  of the filled cells (stratified: cell k of the cumulative weight gets its
 *  share to within one tracer), uniformly inside each cell. */
gf_status gf_mix_seed(gf_mixer *m, float *x, float *y, int n);

/** The same with the density @p rho per cell (ny * nx, row by row, >= 0,
 *  not all 0) instead of the frames' average: tracers that start at one
 *  phase of a period take that phase's density (a bed in flight at the
 *  start has none on its floor). GF_ERR_ARG for a mixer not built, n < 0,
 *  a NULL array, a negative or all-zero rho; GF_ERR_NANINF for a
 *  non-finite rho (nothing seeded). */
gf_status gf_mix_seed_density(gf_mixer *m, const float *rho, float *x, float *y, int n);

/** How gf_mix_advect() moves tracers. */
typedef struct gf_mix_advect_desc {
    double t0;        /**< start time (its phase is t0 / period) */
    int periods;      /**< periods to advance, >= 0 */
    int steps;        /**< steps a period, >= 1 */
    int noise;        /**< nonzero: an Euler-Maruyama kick per step (where the mixer has noise) */
} gf_mix_advect_desc;

/** Advances n tracers from time a->t0 by a->periods periods of a->steps
 *  steps each: RK4, then with a->noise an Euler-Maruyama kick per step.
 *  Positions stay in the container. GF_ERR_NANINF (nothing moved) for a
 *  non-finite position, GF_ERR_ARG for n < 0, steps < 1, periods < 0. */
gf_status gf_mix_advect(gf_mixer *m, float *x, float *y, int n, const gf_mix_advect_desc *a);

/** The bed's collective motion (gf_mix_eddies): a grain run's residual
 *  displacements about its mean cycle map are large-scale (half correlated
 *  8 to 10 grain diameters apart at vshake-2000) and, apart from the bounded
 *  sloshing, grow like a random walk; the phase-averaged flow and the
 *  neighbours' relative dispersion both leave them out. A period's
 *  collective motion is modelled as a random divergence-free displacement
 *  d = (dpsi/dy, -dpsi/dx) with psi a sum of modes
 *  b_mn sin(m pi x / W) sin(n pi y / H) on the container's width W and the
 *  bed's height H (no displacement through the walls, the floor or the
 *  height H), b_mn Gaussian with variance proportional to
 *  exp(-k^2 length^2 / 2) / k^2 (a Gaussian spectrum of the displacement),
 *  m, n = 1 .. GF_MIX_EDDY_MODES at most (modes to k length = 4), scaled so
 *  that the mean square displacement per component over the box is msd. */
typedef struct gf_mix_eddy_desc {
    float msd;        /**< mean square displacement per component a period, >= 0 (0: none; the only value a
                           build without noise accepts) */
    float length;     /**< correlation length of the displacement, > 0 */
    float height;     /**< H: the bed's top, > 0 (tracers above it are not moved) */
    uint64_t seed;    /**< with the period, the draw: the same (seed, period) gives the same displacement */
    float ratio;      /**< the y part's mean square over the x part's, 0 .. 1e4 (0: the spectrum's own, about 1):
                           the spectrum then takes a length along each axis, length / s and length s, the
                           stretch s set so that the ratio holds (a grain run's collective motion under
                           horizontal shaking is far from isotropic) */
} gf_mix_eddy_desc;

/** Most modes along each axis. */
#define GF_MIX_EDDY_MODES 16

/** One period's collective displacement of n tracers: the draw of period
 *  @p period of e->seed, whatever the tracers are split into. Positions
 *  stay in the container (reflected as gf_mix_advect does). GF_ERR_ARG for
 *  a setting out of range (e->msd > 0 in a build without noise), GF_ERR_NANINF for
 *  a non-finite setting or position (nothing moved). */
gf_status gf_mix_eddies(const gf_mixer *m, float *x, float *y, int n, const gf_mix_eddy_desc *e, uint64_t period);

/** Which steps of one period gf_mix_advect_steps() takes. */
typedef struct gf_mix_steps_desc {
    double t0;        /**< start of the period */
    int steps;        /**< steps of the whole period, >= 1 */
    int first, last;  /**< the part: steps first <= s < last */
    int noise;        /**< as gf_mix_advect_desc.noise */
} gf_mix_steps_desc;

/** Part of one period of gf_mix_advect: steps s->first <= k < s->last of
 *  the s->steps of the period that starts at s->t0 (the same times, so
 *  without noise the steps of a period taken in any parts give the same
 *  bits as gf_mix_advect over it). A call costs its tracers' steps and,
 *  per step, about three blends of two frames' faces (cheap beside the
 *  steps of a few hundred tracers). GF_ERR_ARG for first < 0, last <
 *  first or last > steps. */
gf_status gf_mix_advect_steps(gf_mixer *m, float *x, float *y, int n, const gf_mix_steps_desc *s);

/** Colour 0 / 1 of a two-colour start: axis 0 splits left from right at the
 *  container's middle, axis 1 bottom from top at the tracers' median height. */
gf_status gf_mix_colour_halves(const gf_mixer *m, const float *x, const float *y, int n, int axis, uint8_t *colour);

/** Colour 0 .. bands-1 by bands: axis 0 vertical stripes of equal width,
 *  axis 1 horizontal layers holding equal numbers of tracers. */
gf_status gf_mix_colour_bands(const gf_mixer *m, const float *x, const float *y, int n, int axis, int bands,
                              uint8_t *colour);

/** Mixing indices of tracers of colours 0 / 1 (see the file comment).
 *  GF_ERR_ARG when a colour is absent or n < 2. */
gf_status gf_mix_indices(gf_mixer *m, const float *x, const float *y, const uint8_t *colour, int n,
                         double *lacey, double *segregation);

/** Sample cells of side @p sample over width x height (the last column and
 *  row cut by the wall); 0 for a size out of range. */
long gf_mix_sample_cells(float width, float height, float sample);

/** A two-colour set of points in [0, width] x [0, height] and its sample
 *  cells (gf_mix_indices_counted). */
typedef struct gf_mix_sample_desc {
    const float *x, *y;         /**< n points */
    const uint8_t *colour;      /**< n colours, 0 or 1 */
    int n;                      /**< points, >= 2 */
    float width, height;        /**< the region */
    float sample;               /**< side of the sample cells, > 0 */
} gf_mix_sample_desc;

/** The indices of any two-colour set of points (particles, say), without a
 *  mixer: @p counts holds 2 gf_mix_sample_cells(width, height, sample)
 *  ints of scratch. */
gf_status gf_mix_indices_counted(const gf_mix_sample_desc *pts, int *counts, double *lacey, double *segregation);

/** The map gf_mix_ftle() measures. */
typedef struct gf_mix_ftle_desc {
    double t0;        /**< start time */
    int periods;      /**< periods of the map, >= 1 */
    int steps;        /**< steps a period, >= 1 */
    float delta;      /**< distance of the neighbours, > 0, below half the container's smaller side */
} gf_mix_ftle_desc;

/** Finite-time Lyapunov exponent per period of the deterministic map over
 *  f->periods periods (f->steps each) from f->t0 for n seeds, neighbours at
 *  distance f->delta (> 0, below a cell). Seeds are not moved. The map is that
 *  of the bilinear read of the mixer's faces whatever its gf_mix_interp (the
 *  conservative read jumps along faces, which a small stencil would take
 *  for stretching). */
gf_status gf_mix_ftle(gf_mixer *m, const float *x, const float *y, int n, const gf_mix_ftle_desc *f, float *lambda);

/** The dividing exponent after K periods: 2 ln(K) / K. A seed below it
 *  separated from its neighbours no faster than K^2 (a sheared regular
 *  orbit); one above it, faster (chaotic). */
double gf_mix_ftle_threshold(int periods);

#ifdef __cplusplus
}
#endif
#endif
