/**
 * @file calib.h
 * @brief The continuum model's constitutive laws fitted to a particle run's
 *        phase-resolved fields: accumulator in, hydro configuration out.
 *
 * Laws (hydro.h): p = p0 / (1 - rho/rho_c), eta = eta0 e^(c / (1 - rho/rho_c)),
 * rho the solid fraction; the stresses are the fields' (compression positive,
 * sigma = -s). The fit takes the cycle average (frames -1, -1) or the
 * phase frames lo .. hi of the accumulator and uses:
 *
 *  1. p0, rho_c: the mean pressure P = (s_xx + s_yy) / 2 (contact plus
 *     kinetic) of the bed's interior (frame, cell)s against rho, fitted as
 *     ln P = ln p0 - ln(1 - rho/rho_c) (relative errors: P spans decades);
 *     the start point scans rho_c / rho_max over 1.0005 .. 1.5 (201 values,
 *     ln p0 in closed form for each), gf_fit_lm polishes it with
 *     rho_c in (rho_max, 1].
 *  2. c, eta0: local viscosities eta_i = -s_xz / (dv_x/dz + dv_z/dx), the
 *     derivatives by central differences over the neighbouring cells, over
 *     the interior cells whose |shear rate| is at least the median (smaller
 *     rates leave eta_i to noise) and whose eta_i > 0, fitted as
 *     ln eta_i = ln eta0 + c / (1 - rho/rho_c) with rho_c from 1 (linear in
 *     ln eta0 and c).
 *  3. eta0 at the side walls: |tau_w| = |f_t| / cell height against
 *     e^(c / (1 - rho/rho_c)) |dv_z/dx| between the first two cells; the
 *     ratio per sample, its median and 10 / 90 % quantiles (the particle
 *     data scatter).
 *  4. Slip: frame by frame, the upward force density of a side wall on the
 *     medium against the first cell's velocity relative to the wall, v_rel
 *     (vertical drive: the side walls stay in the lab, so in the floor's
 *     frame they move at -A omega sin(omega t), t the frame's centre):
 *     tau = -beta v_rel by least squares through the origin, and the Navier
 *     slip length b = eta(mean rho of the wall samples) / beta.
 *
 * Only (frame, cell)s whose cycle-averaged rho >= 0.3 count (the bed);
 * "interior" leaves out two mean diameters along every wall (the lid only
 * when the scene has one). Standard errors are gf_fit_lm's, carried to p0
 * and eta0 by the delta method (se_p0 = p0 se(ln p0)).
 *
 * Memory: gf_calib_bytes; every array lives in the caller's buffer, nothing
 * is allocated. For N = frames x (nx - 2) x (ny - 2) interior and
 * M = frames x 2 ny side-wall samples of the range it is 8 (7 N + 7 M)
 * bytes, plus 32 F ny for the slip pass (F all the frames) and two grids of
 * cells (144 nx ny): 1.05 MB for vshake-2000's cycle average (50 x 80
 * cells, 100 frames), 22.7 MB for all its frames.
 *
 * Cost (one core, vshake-2000 fields, the call alone, no file reading): the cycle
 * average takes about 20 ms, all 100 frames about 0.9 s (the cells' fields
 * formed frame by frame, the sorts for the medians and the two fits); the
 * slip pass reads every frame whatever the range.
 */
#ifndef GRANFLOW_CALIB_H
#define GRANFLOW_CALIB_H

#include "core.h"
#include "scene.h"
#include "fields.h"
#include "hydro.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Outcome of gf_calib_fit(). A fit that could not run (too few points)
 *  has its status GF_ERR_ARG and NaN for its figures. */
typedef struct gf_calib_result {
    int frame_lo, frame_hi;    /**< the frames fitted; -1, -1: the cycle average */
    double rho_max;            /**< largest rho of the bed's interior */

    gf_status st_pressure;     /**< the pressure fit's gf_fit_lm status (GF_ERR_ARG: under 3 points) */
    long n_pressure;           /**< (frame, cell)s of the fit */
    double p0, se_p0;          /**< pressure scale */
    double rho_c, se_rho_c;    /**< close packing (1.01 rho_max when the fit failed) */
    double rms_pressure;       /**< rms residual of ln P */

    gf_status st_visc;         /**< the viscosity fit's status (GF_ERR_ARG: under 3 points) */
    long n_visc;               /**< (frame, cell)s of the fit */
    double rate_floor;         /**< the median |shear rate|, the least one used */
    double c, se_c;            /**< viscosity divergence exponent */
    double eta0, se_eta0;      /**< viscosity scale */
    double rms_visc;           /**< rms residual of ln eta */

    long n_wall;               /**< side-wall samples of step 3 */
    double eta0_wall, eta0_wall_p10, eta0_wall_p90; /**< their median eta0 and 10 / 90 % quantiles */
    const double *tau_wall;    /**< n_wall values |tau_w|, in the caller's buffer (valid while it is) */
    const double *eta_grad;    /**< n_wall values e^(c / (1 - rho/rho_c)) |dv_z/dx|, the same */

    long n_slip;               /**< samples of the slip fit */
    double beta;               /**< wall friction, tau = -beta v_rel */
    double slip_corr;          /**< correlation of -tau and v_rel */
    double eta_at_wall;        /**< eta at the mean density of the wall samples */
    double slip_length;        /**< eta_at_wall / beta (NaN unless beta > 0) */

    double rho_s;              /**< the scene's mass per area of solid (areal_density) */
    double fill_phi;           /**< the bed's mean solid fraction (rho-weighted over the
                                    cycle-averaged cells with rho >= 0.3; 0 for none) */
    double fill_height;        /**< solid area / (width fill_phi): the bed's height at fill_phi */
    double domain_height;      /**< the fields' grid height, ny x cell */
    double eta_max;            /**< 20 eta(rho_max): a viscosity cap for the model */
} gf_calib_result;

/** Bytes gf_calib_fit needs for frames @p frame_lo .. @p frame_hi of @p f
 *  (-1, -1: the cycle average); 0 for NULL or a range outside the frames. */
size_t gf_calib_bytes(const gf_fields *f, int frame_lo, int frame_hi);

/**
 * Fits the laws above to the accumulator @p f of scene @p s (the scene it
 * was made for: the grid, the diameters, the lid and the drive are read
 * from it), frames @p frame_lo .. @p frame_hi or the cycle average (-1, -1).
 * @p buf holds every array (at least gf_calib_bytes; any alignment);
 * out->tau_wall and out->eta_grad point into it.
 * @return GF_OK, with the fits' own statuses in out (a bed too small to fit
 *         is GF_OK with st_pressure / st_visc GF_ERR_ARG);
 *         GF_ERR_ARG for NULL pointers, a range outside the frames, or a
 *         scene whose grid is not the accumulator's; GF_ERR_CAPACITY when
 *         @p size is below gf_calib_bytes. On an error nothing is written,
 *         neither to out nor to buf.
 */
gf_status gf_calib_fit(const gf_fields *f, const gf_scene *s, int frame_lo, int frame_hi, void *buf, size_t size,
                       gf_calib_result *out);

/**
 * Puts the fitted laws into the hydro configuration @p c (start from
 * gf_hydro_config_defaults() with the grid and drive set; those are left
 * alone): p0, rho_c, c, eta0, zeta0 = eta0 (not measured), rho_s, eta_max,
 * and every wall GF_HYDRO_NAVIER with slip[] = slip_length when that is
 * finite and >= 0, else GF_HYDRO_NOSLIP with slip 0.
 * @return GF_OK; GF_ERR_ARG for NULL; the failed fit's status when the
 *         pressure or viscosity fit is neither GF_OK nor GF_ERR_NOCONV;
 *         GF_ERR_NANINF for a non-finite p0, rho_c, c or eta0. Nothing is
 *         changed on an error.
 */
gf_status gf_calib_to_hydro(const gf_calib_result *r, gf_hydro_config *c);

#ifdef __cplusplus
}
#endif
#endif
