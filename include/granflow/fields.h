/**
 * @file fields.h
 * @brief Phase-resolved coarse-grained fields from the particles.
 *
 * Every driving period is cut into frames_per_cycle phase frames and the
 * container into cells; each sample adds, to the cells of its frame, sums
 * from which the fields follow as mass-weighted averages:
 *   phi  = sum of disk-cell overlap areas / cell area (solid fraction)
 *   u    = sum w m v / sum w m                       (velocity)
 *   T    = (sum w m |v|^2 / sum w m - |u|^2) / 2     (granular temperature,
 *          the mean fluctuational velocity squared per degree of freedom)
 *   s    = kinetic stress (sum w m v v - M u u) / A + contact stress
 *          (sum over contacts of f_ij (x_i - x_j)) / A, compression positive
 * per sample, where a particle's weight w in a cell is the exact area of the
 * disk inside the cell over the disk's area (so a particle is shared between
 * the cells it overlaps, and sum of w = 1 inside the container). A contact
 * belongs to the cell of its contact point. Positions are taken in the
 * container's frame (relative to the floor and the left wall).
 *   D    = dissipated power per area: the normal dashpot m_eff gamma_n v_n^2
 *          of every contact plus, tangentially, m_eff gamma_t |v_t|^2 while it
 *          sticks or |F_t . v_t| while it slides; in the cell of the contact
 *          point (a wall contact: in the particle's cell)
 * Wall cells (floor, lid, left, right; one per cell along the wall) sum the
 * normal and tangential force the particles put on the wall.
 *
 * Sums are 64-bit integers in units of 2^-24, so accumulators of separate
 * runs (seeds, machines) merge exactly and in any order.
 *
 * Cost (bench_fields): a sample costs about 170 ns a particle against 14 ns
 * a particle for a step; at five samples a frame (vshake-2000: 500 samples a
 * cycle of 50 000 steps) that is 12 % on top of the stepping. Memory: frames
 * x cells x (GF_FIELDS_SUM_COUNT + the wall sums) 64-bit integers, 35.6 MB for
 * vshake-2000 (100 frames of 50 x 80 cells).
 */
#ifndef GRANFLOW_FIELDS_H
#define GRANFLOW_FIELDS_H

#include "core.h"
#include "scene.h"
#include "dem.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct gf_fields gf_fields;

/** Sums per (frame, cell). */
enum { GF_FIELDS_SUM_AREA, GF_FIELDS_SUM_MASS, GF_FIELDS_SUM_PX, GF_FIELDS_SUM_PY, GF_FIELDS_SUM_KXX, GF_FIELDS_SUM_KXY, GF_FIELDS_SUM_KYY,
       GF_FIELDS_SUM_CXX, GF_FIELDS_SUM_CXY, GF_FIELDS_SUM_CYY, GF_FIELDS_SUM_DISS, GF_FIELDS_SUM_COUNT };
/** Walls of the wall cells. */
enum { GF_FIELDS_WALL_FLOOR, GF_FIELDS_WALL_LID, GF_FIELDS_WALL_LEFT, GF_FIELDS_WALL_RIGHT, GF_FIELDS_WALL_COUNT };

/** Grid of an accumulator. */
typedef struct gf_fields_dims {
    int frames;            /**< phase frames per period */
    int nx, ny;            /**< cells across and up */
    double cx, cy;         /**< cell edges (cx = width / nx, cy = [grid] cell) */
    int wall_cells;        /**< 2 nx + 2 ny */
    size_t nsums;          /**< integers in the sums: frames (1 + nx ny GF_FIELDS_SUM_COUNT + 2 wall_cells) */
} gf_fields_dims;

/** One cell's fields. Cells no particle touched have mass 0 and zero fields. */
typedef struct gf_fields_cell_values {
    double phi, vx, vy, T;
    double sxx, sxy, syy;  /**< total stress (kinetic + contact), compression positive */
    double mass;           /**< mean mass in the cell */
    double diss;           /**< dissipated power per area */
} gf_fields_cell_values;

/** Grid of @p s: nx = round(width / cell), ny from the height of the
 *  container (or, with an open top, twice the height of the packed bed). */
gf_fields_dims gf_fields_dims_of(const gf_scene *s);

/** Bytes an accumulator for @p s needs; 0 if the scene is invalid. */
size_t gf_fields_bytes(const gf_scene *s);

/** Places an empty accumulator in @p buf. */
gf_status gf_fields_init(gf_fields **out, const gf_scene *s, void *buf, size_t size);

/** Empties the sums. */
void gf_fields_clear(gf_fields *f);

/** Adds the current state of @p dem to the frame of its phase. While the bed
 *  settles (before driving starts) nothing is added and *added is 0.
 *  @return GF_OK; GF_ERR_ARG for NULL; GF_ERR_NANINF, with nothing added,
 *  when a position, velocity, spin, radius, mass, wall spring or contact
 *  force of the particle state is not finite. Sums saturate at +-2^38 per
 *  term (a value that large means a run out of control). */
gf_status gf_fields_sample(gf_fields *f, const gf_dem *dem, int *added);

/** Cell-centred fields on an accumulator's own grid (gf_fields_add_cells):
 *  arrays of nx ny values, row by row from the floor. */
typedef struct gf_fields_cells_desc {
    double rho_s;                    /**< mass per area of solid (mass = rho_s phi per cell area), > 0 */
    const float *phi;                /**< solid fraction */
    const float *vx, *vz;            /**< velocity */
    const float *sxx, *sxy, *syy;    /**< stress, compression positive; NULL for none */
} gf_fields_cells_desc;

/** Adds one sample of cell-centred fields @p c to @p frame: a continuum
 *  model's state, so that its outputs and a particle run's are formed
 *  alike. The temperature of such a sample is 0.
 *  GF_ERR_ARG for a frame out of range, NULL phi/vx/vz or rho_s <= 0;
 *  GF_ERR_NANINF (nothing added) for a non-finite value. */
gf_status gf_fields_add_cells(gf_fields *f, int frame, const gf_fields_cells_desc *c);

/** Adds the sums of @p from to @p into (same scene grid), exactly. */
gf_status gf_fields_merge(gf_fields *into, const gf_fields *from);

gf_fields_dims gf_fields_get_dims(const gf_fields *f);

/** The raw sums (for writing to and reading from files). */
const int64_t *gf_fields_sums(const gf_fields *f);
int64_t *gf_fields_sums_mut(gf_fields *f);

/** Samples taken in @p frame, or over all frames with frame = -1. */
long gf_fields_samples(const gf_fields *f, int frame);

/** Fields of cell (ix, iy) in @p frame, or the cycle average with frame = -1
 *  (every frame weighted by its samples). */
gf_status gf_fields_cell(const gf_fields *f, int frame, int ix, int iy, gf_fields_cell_values *out);

/** Mean normal and tangential force on wall cell @p k of @p wall in @p frame
 *  (-1: cycle average). The normal force pushes the wall outwards when > 0. */
gf_status gf_fields_wall(const gf_fields *f, int frame, int wall, int k, double *fn, double *ft);

/** Area of the disk (x0, y0, r) inside the rectangle [xa, xb] x [ya, yb], exact. */
double gf_fields_disk_rect_area(double x0, double y0, double r, double xa, double xb, double ya, double yb);

#ifdef __cplusplus
}
#endif
#endif
