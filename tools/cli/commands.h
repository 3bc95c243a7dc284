/* The commands of the granflow program (cli/cmd_*.c), dispatched by cli/granflow.c. */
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
/* granflow fit column (cmd_fit_column.c), reached through cmd_fit */
int cmd_fit_column(int argc, char **argv);
extern const struct gf_cmd FIT_COLUMN_CMD;
int cmd_mix(int argc, char **argv);
int cmd_compare_mixers(int argc, char **argv);
int cmd_plan(int argc, char **argv);
/* granflow plan as the program granflow-plan (its name in the help and messages) */
int cmd_plan_alone(int argc, char **argv);
int cmd_envelope(int argc, char **argv);
int cmd_envelope_query(int argc, char **argv);
int cmd_report(int argc, char **argv);
int cmd_regress(int argc, char **argv);

#endif
