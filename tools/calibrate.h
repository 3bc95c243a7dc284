/* Constitutive laws of the hydrodynamic model from particle fields (see
 * tools/calibrate.c for the method). */
#ifndef GF_TOOLS_CALIBRATE_H
#define GF_TOOLS_CALIBRATE_H
#include "fields_io.h"

typedef struct calib_result {
    int frame_lo, frame_hi;    /* -1, -1: the cycle average */
    double rho_max;            /* largest rho of the bed's interior */
    gf_status st_pressure;     /* p = p0 / (1 - rho/rho_c) */
    long n_pressure;
    double p0, se_p0, rho_c, se_rho_c, rms_pressure;   /* rms of ln P */
    gf_status st_visc;         /* eta = eta0 exp(c / (1 - rho/rho_c)) from the bulk shear */
    long n_visc;
    double rate_floor, c, se_c, eta0, se_eta0, rms_visc; /* rms of ln eta */
    long n_wall;               /* side-wall samples */
    double eta0_wall, eta0_wall_p10, eta0_wall_p90;
    double *tau_wall, *eta_grad; /* n_wall each: |tau_w| and exp(c/(1-rho/rho_c)) |dv_z/dx| */
    long n_slip;
    double beta, slip_corr, eta_at_wall, slip_length;
} calib_result;

/* Fits frames [fa, fb] (-1, -1: the cycle average). 0, or -1 out of memory. */
int calibrate_fields(const fields_file *ff, int fa, int fb, calib_result *r);
void calib_result_free(calib_result *r);
#endif
