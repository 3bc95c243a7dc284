/*
 * Hydrodynamic stepper: advancing the state, by ticks (gf_hydro_advance)
 * or by a budget of passes (gf_hydro_advance_within).
 */
#include "hydro_internal.h"

/* The size of the next sub-step towards t_end, as gf_hydro_advance sizes
 * it (the last two share what is left); *last: it ends at t_end. */
static double next_dt(const gf_hydro *h, double t_end, int *last)
{
    double rem = t_end - h->t, dt = gf__hydro_step_size(h);
    *last = 0;
    if (rem <= dt) { dt = rem; *last = 1; }
    else if (rem < 2.0 * dt) dt = 0.5 * rem;
    return dt;
}

/* After a sub-step: the time (t_end itself for the last), the count, the
 * bounds of the new state and the clamp counters of the call. */
static gf_status close_substep(gf_hydro *h, double dt, int last, double t_end)
{
    h->t = last ? t_end : h->t + dt;
    h->substeps_last++;
    gf_status st = gf__hydro_prepare(h);
    if (h->n_clamp_rho > h->clamp_rho_last) h->clamp_rho_last = h->n_clamp_rho;
    if (h->n_clamp_eta > h->clamp_eta_last) h->clamp_eta_last = h->n_clamp_eta;
    return st;
}

gf_status gf_hydro_advance(gf_hydro *h, double tick, long max_substeps)
{
    if (!h || !(tick > 0.0 && tick <= GF_HYDRO_BIG) || max_substeps < 1) return GF_ERR_ARG;
    h->ss_s = 0;   /* a sub-step of gf_hydro_advance_within in progress is dropped */
    h->substeps_last = 0;
    h->rhs_evals_last = 0;
    h->clamp_rho_last = h->n_clamp_rho;
    h->clamp_eta_last = h->n_clamp_eta;
    double dt0 = gf__hydro_step_size(h);
    if (!(dt0 > 0.0) || tick > dt0 * (double)max_substeps) return GF_ERR_BUDGET;
    /* a state made non-finite behind the stepper's back is refused before
     * anything, derived fields included, changes */
    if (!gf__hydro_save(h)) return GF_ERR_NANINF;
    const double t_end = h->t + tick;
    const int rkl = h->c.viscous_scheme == GF_HYDRO_RKL2;
    for (long n = 0;; ++n) {
        if (n == max_substeps) { gf__hydro_restore(h); return GF_ERR_BUDGET; }
        int last;
        const double dt = next_dt(h, t_end, &last);
        gf__hydro_substep(h, dt, rkl ? gf__hydro_stages_for(h, dt) : 1);
        gf_status st = close_substep(h, dt, last, t_end);
        if (st != GF_OK) { gf__hydro_restore(h); return st; }
        if (last) break;
    }
    return GF_OK;
}

static long begin_passes(const gf_hydro *h)
{
    return h->c.viscous_scheme == GF_HYDRO_PLAIN ? GF_HYDRO_PASSES_PLAIN_BEGIN : GF_HYDRO_PASSES_RKL_BEGIN;
}

long gf_hydro_next_passes(const gf_hydro *h, double t_end)
{
    if (!h || !(t_end > h->t) || !isfinite(t_end)) return 0;
    if (h->ss_s > 0 && h->ss_tend == t_end) return h->ss_j <= h->ss_s ? 1 : GF_HYDRO_PASSES_END;
    return begin_passes(h);
}

gf_status gf_hydro_advance_within(gf_hydro *h, double t_end, long max_passes, long *passes)
{
    if (passes) *passes = 0;
    if (!h || !isfinite(t_end) || !(t_end > h->t) || t_end - h->t > GF_HYDRO_BIG || max_passes < 0)
        return GF_ERR_ARG;
    if (h->ss_s > 0 && h->ss_tend != t_end) h->ss_s = 0;   /* sized for another end: dropped */
    long used = 0;
    gf_status st = GF_OK;
    h->substeps_last = 0;
    h->rhs_evals_last = 0;
    h->clamp_rho_last = h->n_clamp_rho;
    h->clamp_eta_last = h->n_clamp_eta;
    const int rkl = h->c.viscous_scheme == GF_HYDRO_RKL2;
    for (;;) {
        if (h->ss_s == 0) {
            if (h->t >= t_end) break;
            if (used + begin_passes(h) > max_passes) { st = GF_ERR_BUDGET; break; }
            int last;
            double dt = next_dt(h, t_end, &last);
            if (!(dt > 0.0)) { st = GF_ERR_NANINF; break; }
            /* the state this sub-step starts from comes back if it fails */
            if (!gf__hydro_save(h)) { st = GF_ERR_NANINF; break; }
            h->ss_tend = t_end;
            h->ss_last = last;
            gf__hydro_sub_begin(h, dt, rkl ? gf__hydro_stages_for(h, dt) : 1);
            used += begin_passes(h);
        } else if (h->ss_j <= h->ss_s) {
            if (used + 1 > max_passes) { st = GF_ERR_BUDGET; break; }
            gf__hydro_rkl_stage(h);
            used += 1;
        } else {
            if (used + GF_HYDRO_PASSES_END > max_passes) { st = GF_ERR_BUDGET; break; }
            const double dt = h->ss_dt;
            const int last = h->ss_last;
            gf__hydro_sub_end(h);
            used += GF_HYDRO_PASSES_END;
            st = close_substep(h, dt, last, t_end);
            if (st != GF_OK) { gf__hydro_restore(h); break; }
        }
    }
    if (passes) *passes = used;
    return st;
}
