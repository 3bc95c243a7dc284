/* The continuum model of a scene's [hydro] section, settled and driven, its
 * state added to a field accumulator every tick: granflow hydro and report. */
#ifndef GF_TOOLS_HYDRO_RUN_H
#define GF_TOOLS_HYDRO_RUN_H
#include "fields_io.h"

typedef struct hydro_run_result {
    gf_status status;       /* GF_OK, or what stopped the driven phase */
    size_t bytes;           /* of one stepper */
    int nx, nz, rkl2;
    double tick;            /* control tick of the driven phase */
    long ticks, per_cycle;  /* ticks done, ticks per period */
    double wall_s, settle_s, model_s;   /* whole run, settling, the driven ticks' advance calls */
    long max_sub, clamped_rho, clamped_eta, samples, settle_steps;
    double mass_drift;      /* relative change of mass over the driven phase */
    gf_hydro_stats last;    /* of the driven stepper at the end */
} hydro_run_result;

/* Sets up *ff (an accumulator of sf's grid, domain_height high) and runs the
 * model: settle_time undriven, then skip_cycles driven periods that are not
 * sampled (the start-up), then cycles driven periods in ticks. Returns 0
 * when the model ran (r->status says how it ended: the run may have stopped
 * early), -1 with err when it could not be set up (bad configuration, grid
 * mismatch, memory); *ff is then freed. */
int hydro_run(const scene_file *sf, int quiet, int skip_cycles, fields_file *ff, hydro_run_result *r, char *err,
              size_t errlen);
#endif
