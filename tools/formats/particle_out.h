/* Particle output of granflow run: trajectories that viewers open (extended
 * XYZ for OVITO, legacy VTK polydata for ParaView) and PNG snapshots of the
 * disks at chosen phases of the drive cycle. */
#ifndef GF_TOOLS_PARTICLE_OUT_H
#define GF_TOOLS_PARTICLE_OUT_H
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include "granflow/granflow.h"

enum { PO_MAX_PHASES = 64 };

typedef struct particle_out_opts {
    const char *traj;          /* --trajectory FILE (.xyz / .extxyz, or .vtk: a numbered series) */
    long every;                /* --every N: a frame at every step count that is a multiple of N */
    double from, to;           /* --from T --to T: the window, in run time (step x dt, settling included) */
    double max_mb;             /* --max-trajectory-mb M (default 1024) */
    const char *png_dir;       /* --snapshot-png DIR */
    double phases[PO_MAX_PHASES];
    int nphases;               /* --snapshot-phases P,P,... in [0, 1] (default 0,0.25,0.5,0.75) */
    long cyc_lo, cyc_hi;       /* --snapshot-cycles A[-B] (1-based driven cycles; default the last) */
    int tag;                   /* --snapshot-colour speed (0) | tag (1) */
    int width_px;              /* --snapshot-width PX (default 800) */
    int have_from, have_to, have_cycles, png_opts;   /* png_opts: a --snapshot-* option given */
} particle_out_opts;

/* Defaults. */
void particle_out_defaults(particle_out_opts *o);

/* Takes argv[*i] (and its value) when it is one of the options above: 1 when
 * taken (*i advanced past the value), 0 when not ours, -1 after a message. */
int particle_out_arg(particle_out_opts *o, int argc, char **argv, int *i);

/* 1 when any of the options was given (particle_out_begin then checks them). */
int particle_out_wanted(const particle_out_opts *o);

/* The usage text of the options. */
extern const char particle_out_usage[];

typedef struct particle_out particle_out;

/* Checks the options against the scene (window, sizes, cycles) and plans
 * the frames and pictures (no file is touched); start is the step count the run begins at (a resumed run's).
 * NULL with a message in err (what, and what is accepted). */
particle_out *particle_out_begin(const particle_out_opts *o, const gf_scene *s, long start, char *err,
                                 size_t errlen);

/* Opens the XYZ file (under a temporary name) and makes the snapshot
 * directory: nothing is written before this. 0, or -1 with err. */
int particle_out_open(particle_out *po, char *err, size_t errlen);

/* The hooks of drive_opts (watch_next, on_watch); ctx is the particle_out. */
long particle_out_next(void *ctx, long done);
void particle_out_watch(void *ctx, const gf_dem *dem, long done);

/* Closes the outputs (renames the trajectory into place) and frees po.
 * Frames and pictures written go to *frames, *pictures (may be NULL).
 * 0, or -1 with the first error met on the way in err. */
int particle_out_end(particle_out *po, long *frames, long *pictures, char *err, size_t errlen);

#endif
