/* Field outputs of a run: CSV tables, VTK files and PNG pictures. */
#ifndef GF_TOOLS_FIELDS_OUT_H
#define GF_TOOLS_FIELDS_OUT_H
#include <stddef.h>
#include "granflow/granflow.h"
/* Writes fields.csv, cycle_avg.csv, fields_FRAME.vtk / cycle_avg.vtk and
 * montage_{vx,vy,T,phi}.png, velocity.png under dir. 0, or -1 with err. */
int fields_write_all(const char *dir, const gf_fields *f, char *err, size_t errlen);
/* Rows the pictures show: up to two above the highest row any frame fills
 * to a mean solid fraction of 0.02 (an open top leaves the upper grid empty). */
int fields_rows_shown(const gf_fields *f);
#endif
