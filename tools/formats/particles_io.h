/* Particle CSV files: header x,y,vx,vy,w,d, one particle a line. */
#ifndef GF_TOOLS_PARTICLES_IO_H
#define GF_TOOLS_PARTICLES_IO_H

#include <stddef.h>
#include "granflow/dem.h"

typedef struct particle_set {
    int n;
    float *x, *y, *vx, *vy, *w, *d;
    int *line;   /* line of each particle in its file */
} particle_set;

/* Reads a CSV; -1 with "file:line: what; accepted: ..." in err. */
int particles_read(particle_set *ps, const char *path, char *err, size_t errlen);
int particles_parse(particle_set *ps, const char *path, const char *text, char *err, size_t errlen);

/* Writes the solver's particles; -1 with a message on failure (written to a
 * temporary name, then renamed). */
int particles_write(const char *path, const gf_dem_view *v, char *err, size_t errlen);

void particles_free(particle_set *ps);

#endif
