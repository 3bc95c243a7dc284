/*
 * Hydrodynamic stepper: the default configuration, its checks, the one
 * layout of the caller's buffer and gf_hydro_init (see hydro_internal.h).
 */
#include "hydro_internal.h"
#include "../core/fault.h"

gf_hydro_config gf_hydro_config_defaults(void)
{
    gf_hydro_config c;
    memset(&c, 0, sizeof c);
    c.nx = 50; c.nz = 40;
    c.width = 50.0; c.height = 80.0;
    c.p0 = 1.0; c.rho_c = 0.85; c.c = 0.15; c.eta0 = 0.1; c.zeta0 = 0.1;
    c.rho_s = 4.0 / 3.14159265358979323846;
    c.g = 1.0; c.g_x = 0.0;
    c.drive = GF_SCENE_DRIVE_NONE; c.gamma = 2.0; c.period = 7.0; c.phase = 0.0;
    for (int k = 0; k < 4; ++k) { c.wall[k] = GF_HYDRO_NOSLIP; c.slip[k] = 0.0; c.friction[k] = 0.0; }
    c.lid = 0; c.periodic_x = 0; c.walls_in_lab = 0; c.advection = 0;
    c.viscous_scheme = GF_HYDRO_PLAIN;
    c.cfl = 0.8;
    c.rho_max_frac = 0.999;
    c.eta_max = 1e6;
    c.rho_floor = 1e-3;
    c.noise = 0.0; c.seed = 0;
    return c;
}

static int real_in(double v, double lo, double hi) { return v >= lo && v <= hi; }

gf_status gf_hydro_check(const gf_hydro_config *c, gf_fault *fault)
{
    static const char *wall_key[4] = { "wall[0]", "wall[1]", "wall[2]", "wall[3]" };
    static const char *slip_key[4] = { "slip[0]", "slip[1]", "slip[2]", "slip[3]" };
    static const char *friction_key[4] = { "friction[0]", "friction[1]", "friction[2]", "friction[3]" };
    const char *bad = NULL, *acc = NULL;
    const double B = GF_HYDRO_BIG;
    if (!c) bad = "config", acc = "a configuration (NULL given)";
    else if (c->nx < 2 || c->nx > 16384) bad = "nx", acc = "an integer in 2 .. 16384";
    else if (c->nz < 2 || c->nz > 16384) bad = "nz", acc = "an integer in 2 .. 16384, with nx * nz <= 16777216";
    else if ((double)c->nx * (double)c->nz > 16777216.0) bad = "nz", acc = "an integer in 2 .. 16384, with nx * nz <= 16777216";
    else if (!real_in(c->width, 1e-30, B)) bad = "width", acc = "a number in [1e-30, 1e30]";
    else if (!real_in(c->height, 1e-30, B)) bad = "height", acc = "a number in [1e-30, 1e30]";
    else if (!real_in(c->p0, 0.0, B)) bad = "p0", acc = "a number in [0, 1e30]";
    else if (!(c->rho_c > 0.0 && c->rho_c <= 1.0)) bad = "rho_c", acc = "a number in (0, 1]";
    else if (!real_in(c->c, 0.0, B)) bad = "c", acc = "a number in [0, 1e30]";
    else if (!real_in(c->eta0, 0.0, B)) bad = "eta0", acc = "a number in [0, 1e30]";
    else if (!real_in(c->zeta0, 0.0, B)) bad = "zeta0", acc = "a number in [0, 1e30]";
    else if (!real_in(c->rho_s, 1e-30, B)) bad = "rho_s", acc = "a number in [1e-30, 1e30]";
    else if (!real_in(c->g, -B, B)) bad = "g", acc = "a number in [-1e30, 1e30]";
    else if (!real_in(c->g_x, -B, B)) bad = "g_x", acc = "a number in [-1e30, 1e30]";
    else if (c->drive != GF_SCENE_DRIVE_NONE && c->drive != GF_SCENE_DRIVE_VERTICAL && c->drive != GF_SCENE_DRIVE_HORIZONTAL)
        bad = "drive", acc = "GF_SCENE_DRIVE_NONE, GF_SCENE_DRIVE_VERTICAL or GF_SCENE_DRIVE_HORIZONTAL";
    else if (!real_in(c->gamma, 0.0, B)) bad = "gamma", acc = "a number in [0, 1e30]";
    else if (!real_in(c->period, 1e-30, B)) bad = "period", acc = "a number in [1e-30, 1e30]";
    else if (!real_in(c->phase, -B, B)) bad = "phase", acc = "a number in [-1e30, 1e30]";
    else if (c->lid != 0 && c->lid != 1) bad = "lid", acc = "0 or 1";
    else if (!GF_HAVE_LID && c->lid) bad = "lid", acc = "0 (this build leaves the lid out, -Dlid=false)";
    else if (c->periodic_x != 0 && c->periodic_x != 1) bad = "periodic_x", acc = "0 or 1";
    else if (c->walls_in_lab != 0 && c->walls_in_lab != 1) bad = "walls_in_lab", acc = "0 or 1";
    else if (c->advection != 0 && c->advection != 1) bad = "advection", acc = "0 or 1";
    else if (c->empty_inviscid != 0 && c->empty_inviscid != 1) bad = "empty_inviscid", acc = "0 or 1";
    else if (!real_in(c->internal_friction, 0.0, B)) bad = "internal_friction", acc = "a number in [0, 1e30]";
    else if (!(c->rho_onset >= 0.0 && c->rho_onset < c->rho_c)) bad = "rho_onset", acc = "a number in [0, rho_c)";
    else if (c->no_tension != 0 && c->no_tension != 1) bad = "no_tension", acc = "0 or 1";
    else if (c->viscous_scheme != GF_HYDRO_PLAIN && c->viscous_scheme != GF_HYDRO_RKL2) bad = "viscous_scheme", acc = "GF_HYDRO_PLAIN or GF_HYDRO_RKL2";
    else if (c->stress != GF_HYDRO_STRESS_PAPER && c->stress != GF_HYDRO_STRESS_2D) bad = "stress", acc = "GF_HYDRO_STRESS_PAPER or GF_HYDRO_STRESS_2D";
    else if (c->allow_unstable != 0 && c->allow_unstable != 1) bad = "allow_unstable", acc = "0 or 1";
    else if (!(c->cfl > 0.0 && c->cfl <= (c->allow_unstable ? GF_HYDRO_CFL_UNSTABLE_MAX : 1.0))) bad = "cfl",
        acc = c->allow_unstable ? "a number in (0, 64] (allow_unstable = 1)" : "a number in (0, 1] (up to 64 with allow_unstable = 1)";
    else if (!(c->rho_max_frac > 0.0 && c->rho_max_frac <= 0.999999)) bad = "rho_max_frac", acc = "a number in (0, 0.999999]";
    else if (!real_in(c->eta_max, 1e-30, B)) bad = "eta_max", acc = "a number in [1e-30, 1e30]";
    else if (!(c->rho_floor > 0.0 && c->rho_floor <= 0.5 * c->rho_c)) bad = "rho_floor", acc = "a number in (0, rho_c / 2]";
    else if (!real_in(c->noise, 0.0, B)) bad = "noise", acc = "a number in [0, 1e30]";
    else if (!GF_HAVE_NOISE && c->noise != 0.0) bad = "noise", acc = "0 (this build leaves the noise out, -Dnoise=false)";
    if (!bad && c) {
        for (int k = 0; k < 4 && !bad; ++k) {
            if (c->wall[k] != GF_HYDRO_NOSLIP && c->wall[k] != GF_HYDRO_FREESLIP && c->wall[k] != GF_HYDRO_NAVIER)
                bad = wall_key[k], acc = "GF_HYDRO_NOSLIP, GF_HYDRO_FREESLIP or GF_HYDRO_NAVIER";
            else if (!real_in(c->slip[k], 0.0, B)) bad = slip_key[k], acc = "a number in [0, 1e30]";
            else if (!real_in(c->friction[k], 0.0, B)) bad = friction_key[k], acc = "a number in [0, 1e30]";
        }
    }
    if (!bad) return gf__fault(fault, GF_OK, NULL, -1, -1, NULL, NULL);
    return gf__fault(fault, GF_ERR_ARG, bad, -1, -1, acc, NULL);
}

/* The one layout, planned (a->base NULL) or placed. */
static gf_hydro *layout(const gf_hydro_config *c, gf_arena *a)
{
    size_t n = (size_t)(c->nx + 3) * (size_t)(c->nz + 3);
    int narr = c->viscous_scheme == GF_HYDRO_RKL2 ? NARR_RKL : NARR_PLAIN;
    gf_hydro *h = GF_TAKE(a, gf_hydro, 1);
    float *arr[NARR_RKL];
    for (int k = 0; k < narr; ++k) arr[k] = GF_TAKE(a, float, n);
    if (!a->base || a->overflow) return NULL;
    memset(h, 0, sizeof *h);
    float **dst[NARR_RKL] = { &h->rho, &h->vx, &h->vz, &h->b_rho, &h->b_vx, &h->b_vz, &h->p, &h->eta,
                              &h->zeta, &h->etac, &h->mx, &h->mz, &h->vx2, &h->vz2, &h->sxx, &h->szz,
                              &h->sxz, &h->lo, &h->b_lo, &h->l0x, &h->l0z, &h->v3x, &h->v3z, &h->fhx, &h->fhz };
    for (int k = 0; k < narr; ++k) {
        *dst[k] = arr[k];
        memset(arr[k], 0, sizeof(float) * n);
    }
    h->N = n;
    return h;
}

size_t gf_hydro_bytes(const gf_hydro_config *c)
{
    if (gf_hydro_check(c, NULL) != GF_OK) return 0;
    gf_arena a = gf_arena_plan();
    (void)layout(c, &a);
    return gf_arena_bytes(&a);
}

/* ------------------------------------------------------------------- API */

gf_status gf_hydro_init(gf_hydro **out, const gf_hydro_config *c, void *buf, size_t size)
{
    if (!out || !buf) return GF_ERR_ARG;
    if (gf_hydro_check(c, NULL) != GF_OK) return GF_ERR_ARG;
    if (size < gf_hydro_bytes(c)) return GF_ERR_CAPACITY;
    gf_arena a = gf_arena_make(buf, size);
    gf_hydro *h = layout(c, &a);
    if (!h) return GF_ERR_CAPACITY;
    h->c = *c;
    h->nx = c->nx; h->nz = c->nz; h->P = c->nx + 3;
    h->dx = c->width / c->nx; h->dz = c->height / c->nz;
    h->idx = (float)(1.0 / h->dx); h->idz = (float)(1.0 / h->dz);
    h->idx2 = h->idx * h->idx; h->idz2 = h->idz * h->idz;
    h->ix0 = c->periodic_x ? 0 : 1;
    h->ix1 = c->nx;
    h->alpha[GF_HYDRO_FLOOR] = gf__hydro_ghost_factor(c->wall[GF_HYDRO_FLOOR], c->slip[GF_HYDRO_FLOOR], h->dz);
    h->alpha[GF_HYDRO_LEFT] = gf__hydro_ghost_factor(c->wall[GF_HYDRO_LEFT], c->slip[GF_HYDRO_LEFT], h->dx);
    h->alpha[GF_HYDRO_RIGHT] = gf__hydro_ghost_factor(c->wall[GF_HYDRO_RIGHT], c->slip[GF_HYDRO_RIGHT], h->dx);
    h->alpha[GF_HYDRO_LID] = c->lid ? gf__hydro_ghost_factor(c->wall[GF_HYDRO_LID], c->slip[GF_HYDRO_LID], h->dz) : 1.0f;
    for (int w = 0; w < 4; ++w) h->wall_u[w] = 0.0f;
    h->p0 = (float)c->p0;
    h->inv_rc = (float)(1.0 / c->rho_c);
    h->any_friction = 0;
    for (int w = 0; w < 4; ++w) { h->fric[w] = (float)c->friction[w]; h->any_friction |= c->friction[w] > 0.0; }
    h->mu_in = (float)c->internal_friction;
    h->iv_onset = c->rho_onset > 0.0 ? (float)(1.0 / (1.0 - c->rho_onset / c->rho_c)) : 0.0f;
    h->umax = (float)c->rho_max_frac;
    h->rho_s = (float)c->rho_s;
    h->rho_floor = (float)c->rho_floor;
    h->inv_floor = (float)(1.0 / c->rho_floor);
    h->cexp = (float)c->c;
    h->log_eta0 = c->eta0 > 0.0 ? (float)log(c->eta0) : -INFINITY;
    h->log_zeta0 = c->zeta0 > 0.0 ? (float)log(c->zeta0) : -INFINITY;
    h->log_cap = (float)log(c->eta_max);
    {   /* caps as thresholds on x = c / (1 - u); one expf serves eta and zeta
         * while e^x stays finite up to the larger threshold that applies */
        double te = c->eta0 > 0.0 ? log(c->eta_max / c->eta0) : HUGE_VAL;
        double tz = c->zeta0 > 0.0 ? log(c->eta_max / c->zeta0) : HUGE_VAL;
        double top = 0.0;
        if (c->eta0 > 0.0) top = te;
        if (c->zeta0 > 0.0 && (c->eta0 == 0.0 || tz > top)) top = tz;
        h->one_exp = top <= 80.0;
        h->th_eta = (float)te;
        h->th_zeta = (float)tz;
        h->x_top = (float)top;
        h->eta0f = (float)c->eta0;
        h->zeta0f = (float)c->zeta0;
    }
    h->omega = 2.0 * 3.14159265358979323846 / c->period;
    h->amp_w2 = c->drive == GF_SCENE_DRIVE_NONE ? 0.0 : c->gamma * c->g;   /* A w^2 = Gamma g */
    h->stages_last = 1;
    (void)gf__hydro_prepare(h);
    *out = h;
    return GF_OK;
}
