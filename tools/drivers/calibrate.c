/*
 * The calibration of the hydrodynamic model for the commands (calibrate,
 * envelope): the library's gf_calib_fit (include/granflow/calib.h gives the
 * method) on a fields file, in a buffer of the size it asks for.
 */
#include <stdlib.h>
#include "calibrate.h"

gf_status calibrate_fields(const fields_file *ff, int fa, int fb, gf_calib_result *r, void **buf)
{
    if (buf) *buf = NULL;
    const size_t nb = gf_calib_bytes(ff->f, fa, fb);
    if (nb == 0) return GF_ERR_ARG;
    void *b = malloc(nb);
    if (!b) return GF_ERR_CAPACITY;
    gf_status st = gf_calib_fit(ff->f, &ff->sf.s, fa, fb, b, nb, r);
    if (st != GF_OK || !buf) {
        free(b);
        if (st == GF_OK) r->tau_wall = r->eta_grad = NULL;
        return st;
    }
    *buf = b;
    return GF_OK;
}
