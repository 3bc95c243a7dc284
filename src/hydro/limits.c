/*
 * Hydrodynamic stepper: the sub-step and the RKL2 stages from the bounds
 * of the present state (the Stability limits paragraph of
 * hydro_internal.h).
 */
#include "hydro_internal.h"

/* cfl times the root of (dt/dt_ac)^2 + dt/dt_adv [+ dt/dt_visc] = 1 */
static double root_step(const gf_hydro *h, int with_visc)
{
    double a = 0.25 * h->lam_ac, b = h->r_adv + (with_visc ? 0.5 * h->lam_v : 0.0);
    if (!(a > 0.0) && !(b > 0.0)) return HUGE_VAL;
    return h->c.cfl * 2.0 / (b + sqrt(b * b + 4.0 * a));
}

/* Stages of an RKL2 super-step of dt (1: dt is within the plain limit). */
int gf__hydro_stages_for(const gf_hydro *h, double dt)
{
    if (dt <= root_step(h, 1)) return 1;
    double q = dt * h->lam_v / (2.0 * h->c.cfl);   /* dt over cfl dt_visc */
    int s = (int)ceil(0.5 * (-1.0 + sqrt(9.0 + 16.0 * q)));
    if (s < 2) s = 2;
    while (s < GF_HYDRO_RKL_MAX_STAGES && 0.25 * ((double)s * s + s - 2.0) < q) s++;
    return s > GF_HYDRO_RKL_MAX_STAGES ? GF_HYDRO_RKL_MAX_STAGES : s;
}

int gf_hydro_stages(const gf_hydro *h, double dt)
{
    if (!h || !(dt > 0.0) || !isfinite(dt)) return 0;
    return h->c.viscous_scheme == GF_HYDRO_RKL2 ? gf__hydro_stages_for(h, dt) : 1;
}

/* The largest sub-step of the scheme from the present bounds. */
double gf__hydro_step_size(const gf_hydro *h)
{
    const int rkl = h->c.viscous_scheme == GF_HYDRO_RKL2;
    double dt = root_step(h, !rkl);
    if (rkl && h->lam_v > 0.0) {
        const double S = GF_HYDRO_RKL_MAX_STAGES;
        double most = h->c.cfl * (2.0 / h->lam_v) * 0.25 * (S * S + S - 2.0);
        if (dt > most) dt = most;
    }
    /* super-steps at most double from one sub-step to the next, and a state
     * at rest starts at the plain limit: with no velocity yet, nothing else
     * would keep a long first super-step from compacting in one jump */
    if (rkl && (h->dt_ramp > 0.0 || h->r_adv == 0.0)) {
        double plain = root_step(h, 1), most = h->dt_ramp > 0.0 ? 2.0 * h->dt_ramp : plain;
        if (most < plain) most = plain;
        if (dt > most) dt = most;
    }
    /* a step closes at most GF_HYDRO_PACK_STEP of the gap to close packing,
     * so a long (super-)step cannot jump to rho_c where eta diverges */
    if (h->r_pack > 0.0) {
        double most = h->c.cfl * GF_HYDRO_PACK_STEP / h->r_pack;
        if (dt > most) dt = most;
    }
    /* a driven model samples its forcing (and the walls' motion, which is
     * held for a sub-step) at least GF_HYDRO_DRIVE_STEPS times a period */
    if (h->c.drive != GF_SCENE_DRIVE_NONE && h->amp_w2 > 0.0) {
        double most = h->c.period / GF_HYDRO_DRIVE_STEPS;
        if (dt > most) dt = most;
    }
    return dt;
}

double gf_hydro_dt_limit(const gf_hydro *h, double *adv, double *acoustic, double *viscous)
{
    if (adv) *adv = h->r_adv > 0.0 ? 1.0 / h->r_adv : HUGE_VAL;
    if (acoustic) *acoustic = h->lam_ac > 0.0 ? 2.0 / sqrt(h->lam_ac) : HUGE_VAL;
    if (viscous) *viscous = h->lam_v > 0.0 ? 2.0 / h->lam_v : HUGE_VAL;
    return gf__hydro_step_size(h);
}
