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

/* Seconds from a monotonic clock. */
double now_seconds(void);

#endif
