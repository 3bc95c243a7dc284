/* Diagnostics of a field accumulator, for summary.json. */
#ifndef GF_TOOLS_FIELDS_DIAG_H
#define GF_TOOLS_FIELDS_DIAG_H
#include <stdio.h>
#include "fields_io.h"

/* Mean cycle-averaged vertical velocity of the bed (cells with cycle-averaged
 * phi >= BED_PHI) in the central third of the width and within two mean
 * diameters of the side walls: the direction of the convection rolls. */
typedef struct convection_check { double vz_center, vz_walls; int cells_center, cells_walls; } convection_check;
convection_check fields_convection(const gf_fields *f, const gf_scene *s);

/* Writes one JSON object with every diagnostic (tools/README.md, "Outputs of granflow run ... --out DIR"). */
void fields_summary_json(FILE *fp, const fields_file *ff);
#endif
