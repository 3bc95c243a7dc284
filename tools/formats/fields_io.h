/* Accumulator files (.gff): the exact sums of a run or of an ensemble, with
 * the scene they came from and one record per realization, so runs on
 * different machines (a batch system's job array) merge into one ensemble. */
#ifndef GF_TOOLS_FIELDS_IO_H
#define GF_TOOLS_FIELDS_IO_H
#include <stddef.h>
#include <stdint.h>
#include "granflow/granflow.h"
#include "scene_io.h"

/* One realization (one seed) inside an accumulator. */
typedef struct realization {
    uint64_t seed;
    int cycles;
    long samples;
    double phi_max;   /* largest solid fraction of its own phase-resolved field (3 x 3-cell blocks) */
} realization;

typedef struct fields_file {
    scene_file sf;         /* the scene (seed and cycles of the first realization) */
    char *scene_text;      /* the scene as written, for the next file */
    gf_fields *f;
    void *fbuf;
    realization *real;
    int nreal;
} fields_file;

/* The accumulator a command names: ARG itself when it ends in .gff,
 * else ARG/fields.gff (a directory of granflow run, ensemble or merge). */
void fields_gff_path(const char *arg, char *out, size_t n);

/* Largest solid fraction over the frames and 3 x 3-cell blocks of f. */
double fields_phi_max(const gf_fields *f);

/* Sets up an empty accumulator for scene sf (copies the scene's text). */
int fields_file_new(fields_file *ff, const scene_file *sf, char *err, size_t errlen);

/* Writes path (through a temporary name). 0, or -1 with err. */
int fields_file_write(const char *path, const fields_file *ff, char *err, size_t errlen);

/* Reads path, checking its format, grid and checksum. 0, or -1 with err. */
int fields_file_read(const char *path, fields_file *ff, char *err, size_t errlen);

/* Adds from to into: same scene (up to seed and cycles) and grid, no seed in
 * both unless allow_dupes. 0, or -1 with err naming the two files. */
int fields_file_merge(fields_file *into, const char *into_name, const fields_file *from, const char *from_name,
                      int allow_dupes, char *err, size_t errlen);

void fields_file_free(fields_file *ff);
#endif
