/* One realization (one seed) of a scene's phase-resolved fields, shared by
 * granflow ensemble and granflow envelope. */
#ifndef GF_TOOLS_REALIZATION_H
#define GF_TOOLS_REALIZATION_H
#include <stdint.h>
#include "dispersion_io.h"
#include "fields_io.h"
#include "scene_io.h"

typedef struct realization_cost {
    double step_s, fields_s;   /* stepping and field sampling of a run made now (0 when read back) */
    int reused;                /* 1: the file was there and was read back */
} realization_cost;

/* The fields of scene sf with seed `seed` in *ff (to free): read back from
 * path when resume is set and the file exists, else run from scratch on one
 * worker and written to path (through a temporary name, so a killed run
 * leaves no half file). With grains set, a path X.gff and a scene that
 * drives, the grains' own mixing goes beside it too: X_dispersion.csv and
 * X_particle_mixing.csv (the formats of granflow run's dispersion.csv and
 * particle_mixing.csv, which granflow mix X.gff finds), and a kept run
 * without them is made again. samples_per_frame 0: the default. 0, or -1
 * after printing why on stderr. */
int realization_fields(const scene_file *sf, uint64_t seed, const char *path, int grains, int resume,
                       int samples_per_frame, fields_file *ff, realization_cost *cost);
/* dir/realizations/seed_S.gff: where granflow ensemble and granflow
 * envelope keep realization S, and granflow mix finds it. */
void realization_path(const char *dir, uint64_t seed, char *out, size_t n);
/* X.gff -> X_suffix: the files kept beside a realization (X_dispersion.csv,
 * X_particle_mixing.csv, X_mix). */
void realization_beside(const char *gff, const char *suffix, char *out, size_t n);
/* The fields of gff[0 .. n-1] (n >= 1) merged into *ff and, with d, their
 * grains' dispersions (X_dispersion.csv) summed into *d; both to free,
 * nothing to free after an error. 0, or -1 with err. */
int realizations_merge(const char *const *gff, int n, fields_file *ff, dispersion *d, char *err, size_t errlen);
/* What a set of realizations shares beside its merged fields in dir
 * (granflow ensemble, granflow envelope): gff[0 .. n-1] are X.gff files of
 * realization_fields with grains, whose X_dispersion.csv and
 * X_particle_mixing.csv lie beside them.
 *   dir/particle_mixing.csv: the mean of their grains' Lacey indices over
 *     the cycles every one has, the truth their merged fields are held to;
 *   dir/dispersion.csv (with dispersion set): their dispersions summed.
 *     With nfirst in 1 .. n-1 the first nfirst realizations are its first
 *     half and the rest its second (dispersion_add_half); else each run's
 *     halves in time are kept (dispersion_add);
 *   dir/fields-first.gff (nfirst in 1 .. n-1): the fields of the first
 *     nfirst merged, so that granflow mix dir states its error from two
 *     groups of independent realizations instead of two halves in time.
 * A realization without its grains' files: nothing written but
 * fields-first.gff, and 1. 0, 1, or -1 with err. */
int realizations_beside(const char *const *gff, int n, int nfirst, int dispersion, const char *dir, char *err,
                        size_t errlen);
#endif
