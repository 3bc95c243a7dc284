/* A model's fields against a reference's (a particle run's) on one grid. */
#ifndef GF_TOOLS_FIELDS_COMPARE_H
#define GF_TOOLS_FIELDS_COMPARE_H
#include <stdio.h>
#include "granflow/granflow.h"

/* Writes to json one object: the relative L2 error of vx, vy and phi,
 * frame by frame, averaged over the frames, and of the cycle averages; and
 * to dir (when not NULL) compare_{vx,vy,phi}.png: ten frames of the cycle
 * and the cycle average (last), the model above the reference, on one
 * scale (frames: the reference's 99th percentile of |value|; the cycle
 * average: its 95th percentile in the bed).
 * 0, or -1 with err (grids differ, no samples, files). */
int fields_compare(const gf_fields *model, const gf_fields *ref, FILE *json, const char *dir, char *err, size_t errlen);
#endif
