/* The hydrodynamic model's configuration from a scene's keys (hydro_config.c):
 * apart from the commands, since granflow plan needs it in every profile
 * that holds the hydrodynamic stage. */
#ifndef GF_TOOLS_HYDRO_CONFIG_H
#define GF_TOOLS_HYDRO_CONFIG_H
#include "granflow/granflow.h"
#include "scene_io.h"
#if GF_HAVE_HYDRO
/* driven = 0: the settling phase's configuration (no drive). */
gf_hydro_config hydro_config(const scene_file *sf, int driven);
#endif
#endif
