/* The particles' own mixing in a driven run, measured at every cycle end
 * (granflow run, and each realization of granflow envelope and ensemble):
 * the Lacey index of the grains coloured by halves when driving starts
 * (particle_mixing.csv) and the relative dispersion of neighbours
 * (dispersion.csv, dispersion_io.h). */
#ifndef GF_TOOLS_PARTICLE_MIX_H
#define GF_TOOLS_PARTICLE_MIX_H
#include "granflow/granflow.h"
#include "dispersion_io.h"

/* The particles' own mixing: coloured by halves (left/right of the
 * container's middle, below/above the median height) when driving starts,
 * and the Lacey index of each colouring over sample cells of 2.5 mean
 * diameters (as granflow mix's default) at the end of every cycle, in the
 * container's frame. */
typedef struct particle_mix {
    const gf_scene *s;
    float width, height, sample;
    uint8_t *lr_id, *tb_id, *lr, *tb;   /* colours by particle id, and by slot */
    float *x, *y;
    int *counts;
    double *lacey;                      /* 2 per cycle: left/right, top/bottom */
    long n, cap;
    int failed;
    /* the grains' dispersion over lags of 1 to 8 cycles (dispersion.csv):
     * the positions at the last 8 cycle ends by id (cycle c in row c mod 8),
     * and the start positions by slot */
    float *hx, *hy, *x0, *y0, *x1, *y1, *cxi, *cyi;
    int *nnh;                           /* each particle's nearest neighbour at those cycle ends, by id */
    long have;                          /* consecutive cycle ends held (at most 8) */
    dispersion disp;
} particle_mix;

/* A zeroed measurement for scene s (kept by pointer) on its fields' grid. 0,
 * or -1 (out of memory). */
int particle_mix_init(particle_mix *pm, const gf_scene *s);
/* drive_opts.on_cycle with ctx a particle_mix: cycle 0 colours the grains. */
void particle_mix_on_cycle(void *ctx, const gf_dem *dem, long cycle);
/* Room for the Lacey indices of n cycles, and the arrays of n particles
 * (a checkpoint's read-back fills them). 0, or -1 (failed set). */
int pmix_alloc(particle_mix *pm, int n);
int pmix_reserve(particle_mix *pm, long cycles);
/* The mean square distance of a particle to its nearest neighbour at the
 * last cycle end (what the dispersion's pairs are apart). */
double particle_mix_pair_r2(const particle_mix *pm);
/* First cycle whose index (0: left/right, 1: top/bottom) reaches level; -1: none. */
int particle_mix_first(const particle_mix *pm, int which, double level);
/* particle_mixing.csv: cycle,lacey_lr,lacey_tb. 0, or -1 with err. */
int particle_mix_write_curve(const particle_mix *pm, const char *path, char *err, size_t errlen);
/* Reads such a file: *lacey (to free; 2 per cycle, left/right and
 * top/bottom) and the cycles read, from 0 on, up to the first line that is
 * not the next cycle's; 0 (and *lacey NULL) for a missing file or another
 * header. */
long particle_mix_read_curve(const char *path, double **lacey);
void particle_mix_free(particle_mix *pm);
#endif
