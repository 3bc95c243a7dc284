#ifndef GF_TOOLS_COMMANDS_H
#define GF_TOOLS_COMMANDS_H
#include "granflow/granflow.h"

int cmd_run(int argc, char **argv);
int cmd_ensemble(int argc, char **argv);
int cmd_merge(int argc, char **argv);
int cmd_calibrate(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_hydro(int argc, char **argv);
int cmd_fit(int argc, char **argv);
int cmd_mix(int argc, char **argv);
int cmd_compare_mixers(int argc, char **argv);
int cmd_plan(int argc, char **argv);
/* granflow plan as the program granflow-plan (its name in the help and messages) */
int cmd_plan_alone(int argc, char **argv);
int cmd_envelope(int argc, char **argv);
int cmd_envelope_query(int argc, char **argv);
int cmd_report(int argc, char **argv);
int cmd_regress(int argc, char **argv);

/* The hydrodynamic model's configuration from a scene's keys (hydro_config.c);
 * driven = 0: the settling phase's (no drive). */
#include "scene_io.h"
#if GF_HAVE_HYDRO
gf_hydro_config hydro_config(const scene_file *sf, int driven);
#endif

/* Seconds from a monotonic clock. */
double now_seconds(void);

#endif
