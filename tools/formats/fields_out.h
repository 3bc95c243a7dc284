/* Field outputs of a run: CSV tables, VTK files and PNG pictures. */
#ifndef GF_TOOLS_FIELDS_OUT_H
#define GF_TOOLS_FIELDS_OUT_H
#include <stddef.h>
#include "granflow/granflow.h"
#include "args.h"
#include "fields_io.h"
/* What fields_write_all writes besides the pictures and pictures.json */
enum { FIELDS_CSV = 1, FIELDS_VTK = 2 };
/* Writes montage_{vx,vy,T,phi}.png, velocity.png and pictures.json under
 * dir, and with FIELDS_CSV in formats fields.csv and cycle_avg.csv, with
 * FIELDS_VTK fields_FRAME.vtk and cycle_avg.vtk. 0, or -1 with err. */
int fields_write_all(const char *dir, const gf_fields *f, int formats, char *err, size_t errlen);
/* --csv and --vtk of run, ensemble, merge and hydro: one table they share;
 * their keys are FIELDS_OPT_CSV and FIELDS_OPT_VTK. */
enum { FIELDS_OPT_CSV = 900, FIELDS_OPT_VTK };
extern const gf_opt FIELD_FORMAT_OPTS[];
/* scene.ini, fields.gff, the pictures (and formats), summary.json with the
 * run's JSON and the fields' diagnostics, under dir. 0, or -1 with err. */
int write_run_outputs(const char *dir, const fields_file *ff, const char *run_json, int formats, char *err,
                      size_t errlen);
/* Rows the pictures show: up to two above the highest row any frame fills
 * to a mean solid fraction of 0.02 (an open top leaves the upper grid empty). */
int fields_rows_shown(const gf_fields *f);
#endif
