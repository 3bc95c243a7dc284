/* The particles' dispersion sums of a run (dispersion.csv): the
 * displacements of the grains over a lag of L periods (L = 1, 2, 4, 8), by
 * the cell of their start (gf_mix_dispersion_add). Kinds 0 and 1 are the
 * relative displacements of neighbours in two halves: those whose window's
 * middle lies in the first half of the driven cycles and in the second, so
 * that an estimate can be made of each half and its spread be seen. Kind 2
 * (DISP_SINGLE) is each grain's own displacement, the whole run: its spread
 * about the mean of its start cell is the collective motion the neighbours'
 * relative displacement leaves out (granflow mix --collective). Kind 3
 * (DISP_SINGLE_FIRST) is the same for the windows whose middle lies in the
 * first half (the second half: kind 2 less kind 3), so that the collective
 * term's own sampling error reaches the estimate's halves. */
#ifndef GF_TOOLS_DISPERSION_IO_H
#define GF_TOOLS_DISPERSION_IO_H
#include <stddef.h>

enum { DISP_LAGS = 4, DISP_KINDS = 4, DISP_SINGLE = 2, DISP_SINGLE_FIRST = 3 };
extern const int dispersion_lags[DISP_LAGS];   /* 1, 2, 4, 8 periods */

typedef struct dispersion {
    int nx, ny;
    double cx, cy, period;
    long cycles;                   /* driven cycles the sums have seen */
    double pair_r2;                /* mean square distance of the pairs' neighbours (0: not recorded) */
    double *sums[DISP_LAGS][DISP_KINDS];   /* nx ny GF_MIX_DISP_SUMS each: per lag, half 0, half 1, single grains,
                                              single grains of the first half */
} dispersion;

/* Zeroed sums for a grid. 0, or -1 (out of memory). */
int dispersion_new(dispersion *d, int nx, int ny, double cx, double cy, double period);
void dispersion_free(dispersion *d);
/* Adds a's sums and cycles to d's (pair_r2 their mean by cycles). 0, or -1
 * for another grid or period. */
int dispersion_add(dispersion *d, const dispersion *a);
/* Adds run a's sums to d's as half h (0, 1) of a set of realizations: a's
 * two halves in time both into d's half h, its single grains into d's
 * (and, for h = 0, into the first half's single grains too), so that d's
 * halves are two groups of independent realizations. 0, or -1 for another
 * grid or period or h not 0 or 1. */
int dispersion_add_half(dispersion *d, const dispersion *a, int h);
/* The sums of d on another grid of the same container, nx x ny cells of
 * cx x cy (a continuum model's coarser cells): each of d's cells shares its
 * sums among the cells it overlaps by the overlap's share of its area (the
 * samples taken as spread evenly over it); where the new cells tile d's
 * (cx, cy whole multiples of d's) this is the exact sum of the cells each
 * covers, the sums adding over samples. 0; 1, out untouched, when the grid
 * is not of the same container (to 1e-6); -1 out of memory. */
int dispersion_regrid(const dispersion *d, int nx, int ny, double cx, double cy, dispersion *out);
/* The sums of lag index l, half h (0, 1; -1: both added), into out (nx ny
 * GF_MIX_DISP_SUMS doubles). */
void dispersion_get(const dispersion *d, int l, int h, double *out);
int dispersion_write(const char *path, const dispersion *d, char *err, size_t errlen);
/* Reads path; every line checked (what, which line, what is accepted).
 * 0, -1 with err; 1 when the file does not exist (err says so too). */
int dispersion_read(const char *path, dispersion *d, char *err, size_t errlen);
/* The mean square spread per component of the displacements of kind k at
 * lag index l about the mean of their start's block of pool x pool cells
 * (blocks of fewer than two displacements left out), and the displacements
 * counted (*n, may be NULL). 0 when none. */
double dispersion_spread(const dispersion *d, int l, int k, int pool, double *n);
/* The growth a period of the single grains' spread (kind DISP_SINGLE) from
 * lag 2 to lag 8: (spread(8) - spread(2)) / 6, which leaves out the bounded
 * part (the bed's sloshing, the flight's height from cycle to cycle). 1
 * when both lags hold displacements, else 0 (and *growth 0). */
int dispersion_single_growth(const dispersion *d, int pool, double *growth);
/* The same for half h of the run (0: kind DISP_SINGLE_FIRST, 1: DISP_SINGLE
 * less it). 1 when both lags of that half hold displacements (a file of
 * version 4 has no halves: 0), -1 out of memory. */
int dispersion_single_growth_half(const dispersion *d, int pool, int h, double *growth);
/* The same growth per component (x, y), the whole run: the mean of the two
 * is dispersion_single_growth's. 1 when both lags hold displacements. */
int dispersion_single_growth_xy(const dispersion *d, int pool, double growth[2]);
#endif
