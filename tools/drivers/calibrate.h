/* The library's calibration (granflow/calib.h, src/calib/calib.c) on a
 * fields file, in a buffer of its own. */
#ifndef GF_TOOLS_CALIBRATE_H
#define GF_TOOLS_CALIBRATE_H
#include "fields_io.h"

/* gf_calib_fit on frames [fa, fb] of ff (-1, -1: the cycle average) with its
 * scene. With buf, *buf is the buffer r->tau_wall and r->eta_grad point into
 * (free() it after their last use); with NULL the buffer goes at once and
 * the two are NULL. GF_ERR_CAPACITY when out of memory, else the library's
 * status. */
gf_status calibrate_fields(const fields_file *ff, int fa, int fb, gf_calib_result *r, void **buf);
#endif
