/* The mixing stage on a run's fields: granflow mix and compare-mixers. */
#ifndef GF_TOOLS_MIX_RUN_H
#define GF_TOOLS_MIX_RUN_H
#include <stddef.h>
#include "args.h"
#include "granflow/granflow.h"

enum { GF_MIX_GROUPS = 8 };   /* the most groups of realizations an ensemble's error is taken from */

typedef struct mix_opts {
    long cycles;          /* periods the tracers are followed */
    long tracers;
    long steps;           /* RK4 steps per period (0: from the flow's speed) */
    long bands;           /* bands of the band pictures */
    long ftle_periods;    /* 0: cycles */
    long poincare_periods;
    long seed;
    double diffusivity;   /* uniform D; with enskog, a factor on the Enskog D */
    int enskog;           /* D per cell from phi and T */
    int measured;         /* D per cell from the grains' own dispersion, times diffusivity (-1: when the run
                             measured it, else none) */
    const char *dispersion;  /* --dispersion PATH: the dispersion.csv (or its run directory) to read (NULL: SRC's) */
    long dpool;           /* cells each side pooled into a cell's dispersion (--dispersion-pool) */
    long dlag;            /* periods of the displacements D is measured over (--dispersion-lag: 1, 2, 4, 8) */
    long flow_pairs;      /* tracer pairs that measure the mean flow's own part of the grains' dispersion
                             (--dispersion-flow-pairs; 0: none taken off) */
    double pair_r2;       /* not an option: the grains' pairs' mean square distance, from the dispersion */
    double collective;    /* --collective F: the factor on the grains' collective spread (-1: the default) */
    double collective_len;   /* --collective-length: its correlation length in mean diameters */
    int collective_iso;   /* --collective-isotropic: equal parts along x and y (eddy.ratio 0) */
    long restore;         /* --restore-density N: rounds of gf_mix_restore_density against phase 0's density (0: none) */
    long restore_periods, restore_lattice;   /* --restore-periods, --restore-lattice */
    int confine;          /* --confine: tracers put back each period (gf_mix_confine) from outside 2: the
                             cycle-averaged bed (the default), 1: phase 0's density; 0: none */
    int no_groups;        /* not an option: an ensemble's error not from its realizations mixed alone (the
                             envelope mixes each realization itself) */
    gf_mix_eddy_desc eddy;   /* not an option: the collective motion the tracers are given (msd 0: none) */
    double coll_use;      /* not an option: with coll_grains >= 0, the factor on (coll_grains less the flow's own
                             tracers' growth) that sets eddy.msd for a half's flow (0: eddy as given) */
    double coll_grains;   /* not an option: a half's grains' collective growth a period (< 0: none) */
    double sample_cell;   /* side of the index's sample cells, in grid cells' x edge (0: 2.5 mean diameters) */
    double rho_min;       /* solid fraction below which a cell is empty */
    int average;          /* the cycle-averaged flow instead of the phase frames */
    int bilinear;         /* GF_MIX_BILINEAR instead of GF_MIX_CONSERVATIVE */
    int no_project;       /* keep the flow's mean divergence (gf_mix_flow_desc.project off) */
    int quiet;
} mix_opts;

typedef struct mix_result {
    char name[64];
    int cycles;
    double period;        /* of one cycle */
    int cyc_lr, cyc_tb;   /* first cycle with Lacey >= 0.9, -1: never within cycles */
    double lacey_lr, lacey_tb;  /* at the end */
    double unmixed;       /* mass fraction of regular seeds */
    double diffusivity;   /* mean D over the bed */
    char dsource[32];     /* where D came from: none, uniform, enskog, measured */
    double seconds;
    double density_dev[2];  /* tracers against the bed's mass over the sample cells, start and end */
    long truth_cycles;    /* cycles compared with the particles' own indices (0: none recorded) */
    double truth_rms[2];  /* rms difference of Lacey, left/right and top/bottom */
    /* the estimate's own spread: from the two halves in time of the particle run, two halves of an
     * ensemble's realizations, or G groups of the realizations of a larger one (each realization alone up to
     * GF_MIX_GROUPS) */
    int halves;           /* 1: the run kept them (or the ensemble its realizations) and all were mixed */
    int halves_real;      /* > 0: the halves are sets of an ensemble's realizations, this many in the first */
    int ngroups;          /* G >= 3: groups of realizations (sigma = sd / sqrt G); 0: two halves */
    int nreal;            /* the realizations behind the fields */
    int nparts;           /* the halves or groups mixed (2 for halves) */
    int cyc_part[GF_MIX_GROUPS][2];   /* each half's or group's cycles to 0.9, left/right and top/bottom (-1:
                                         never) */
    double sigma_rms[2];  /* rms over the cycles of |A - B| / 2 (or sd / sqrt G), the standard error of the
                             whole's Lacey */
    double sigma_cyc[2];  /* |cA - cB| / 2, or sd / sqrt G (-1: a half or group never reaches 0.9 where the
                             whole does, or none does) */
    int cyc_open[2];      /* 1: the whole reaches 0.9 and a half or group not, or a part does and the whole not */
    long field_cycles;    /* particle cycles behind the fields */
    int noisy;            /* 1: the spread exceeds 0.05 in Lacey or 20 % in cycles */
    int departs;          /* 1: the tracers depart from the run's own grains by more than 0.05 rms (4+ cycles) */
    double need_cycles;   /* particle cycles that would bring it within (0: enough) */
    /* the collective motion (--collective): the grains' and the tracers' spread about their start blocks'
     * mean, its growth a period from lag 2 to 8 (per component), the factor and what the tracers got */
    double coll_grains, coll_tracers, coll_factor;
    long coll_cycles;     /* the particle cycles the grains' spread is from */
    double coll_grains_xy[2], coll_tracers_xy[2];   /* the growths per component (x, y) */
    double coll_half_grains[2], coll_half_tracers[2], coll_half_msd[2];   /* the same per half (grains < 0: the
                                                                           run's dispersion has no halves) */
    gf_mix_eddy_desc coll;
    gf_mix_restore_report restore;   /* the main flow's density restore (rounds 0 and gains 0: none asked) */
    double confined;      /* the tracers put back a period (--confine), a fraction of them (mean over the cycles) */
} mix_result;

/* Particle cycles from which the grains' collective spread growth settles:
 * from 12, two seeds of vshake Gamma 2.5 gave 1.9 and 7.9 where 120 give
 * 7.2, and Gamma 2 0.63 to 0.98 where 120 give 1.74 (bench/results/mixing_validation). */
#define GF_COLL_SETTLED 24
void mix_opts_default(mix_opts *o);
/* The mixing options: one table (tools/cli/args.h) that mix, compare-mixers and
 * envelope append to their own; its keys are MIX_KEY_FIRST and above. */
enum {
    MIX_KEY_FIRST = 1000, MIX_CYCLES = MIX_KEY_FIRST, MIX_TRACERS, MIX_DIFFUSIVITY, MIX_DISPERSION, MIX_DPOOL,
    MIX_DLAG, MIX_FLOW_PAIRS, MIX_FLOW, MIX_STEPS, MIX_SAMPLE_CELL, MIX_RHO_MIN, MIX_BANDS, MIX_FTLE, MIX_POINCARE,
    MIX_SEED, MIX_INTERP, MIX_NO_PROJECT, MIX_COLLECTIVE, MIX_COLLECTIVE_LEN, MIX_COLLECTIVE_ISO,
    MIX_RESTORE, MIX_RESTORE_PERIODS, MIX_RESTORE_LATTICE, MIX_CONFINE
};
extern const gf_opt MIX_OPTS[];
/* Sets the mixing option a (a->key >= MIX_KEY_FIRST, its number checked by
 * the parser): 0, or -1 after printing what is wrong. */
int mix_set_option(mix_opts *o, const gf_arg *a);
/* Runs the mixing stage on SRC (a directory of granflow run / ensemble /
 * hydro, or its .gff) into OUT. 0, or -1 with err. */
int mix_fields(const char *src, const mix_opts *o, const char *out, mix_result *r, char *err, size_t errlen);
/* The Lacey curves alone, no files: tracers through the flow of ff for
 * o->cycles periods, curve[2 c] left/right and curve[2 c + 1] top/bottom for
 * c = 0 .. cycles (2 (cycles + 1) values); *steps_used the RK4 steps per
 * period taken (may be NULL). 0, or -1 with err. */
struct fields_file;
int mix_curve(const struct fields_file *ff, const mix_opts *o, double *curve, int *steps_used, char *err, size_t errlen);
#endif
