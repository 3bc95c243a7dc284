/*
 * Hydrodynamic stepper: compressible Stokes flow of the granular continuum.
 *
 * Equations (x across, z up, container frame; rho the solid fraction):
 *   d(rho)/dt = -div(rho v)
 *   rho_s rho dv/dt = div sigma + f   [- rho_s rho v.grad v with advection on]
 *   sigma = -p I + tau + xi,  tau = eta (grad v + grad v^T) + (zeta - k eta) I div v,
 *   k = 2/3 (the paper's form, default) or 1 (the 2D deviator, gf_hydro_stress)
 *   p = p0 / (1 - u), eta = eta0 e^(c / (1 - u)), zeta = zeta0 e^(c / (1 - u)),
 *   u = min(max(rho, 0) / rho_c, rho_max_frac); eta, zeta capped at eta_max
 *   f = rho_s rho b,  b = (g_x + A w^2 sin(w t + phase) [horizontal drive],
 *                         -g + A w^2 sin(w t + phase) [vertical drive])
 *
 * Grid: staggered (MAC). rho, p, eta, zeta at cell centres, vx on vertical
 * faces, vz on horizontal faces, the shear stress tau_xz at the corners; the
 * normal stresses sxx, szz at the centres. Chosen over a collocated grid
 * because the pressure gradient and the divergence are compact two-point
 * differences (no checkerboard mode), the normal velocity sits on the walls
 * (impermeability is exact: the wall face is never updated) and the wall
 * shear stress is one ghost value away. Every array carries one ring of ghost
 * values (two columns on the right for vx), so each stencil is one loop with
 * neighbour offsets +-1 (x) and +-P (z):
 *   cells      exx = (vx[c+1] - vx[c]) / dx,  ezz = (vz[c+P] - vz[c]) / dz
 *              sxx = 2 eta exx + (zeta - k eta)(exx + ezz) - p   (szz alike)
 *   corners    sxz = eta_c ((vx[c] - vx[c-P]) / dz + (vz[c] - vz[c-1]) / dx),
 *              eta_c the harmonic mean of the four cells around the corner
 *              (continuity of the shear stress across a layer of viscosity)
 *   vx faces   F = (sxx[c] - sxx[c-1]) / dx + (sxz[c+P] - sxz[c]) / dz
 *   vz faces   F = (szz[c] - szz[c-P]) / dz + (sxz[c+1] - sxz[c]) / dx
 *   dv/dt = F m + b fill - v.grad v,  m = 1 / (rho_s max(rho_f, rho_floor)),
 *   rho_f the mean of the two cells, fill = min(rho_f / rho_floor, 1) (the
 *   body force is a force density too, so balances survive the floor).
 * Walls: the normal velocity is 0; the tangential one has the ghost
 *   u_g = alpha u_1, alpha = -1 (no-slip), +1 (free-slip), (2L - h)/(2L + h)
 *   (Navier, slip length L: the mean (u_1 + u_g)/2 on the wall equals L times
 *   the difference (u_1 - u_g)/h); a wall sliding at U (walls_in_lab: the
 *   walls at rest in the lab move at -v_drive(t) in the container's frame,
 *   set at the start of each sub-step) gets u_g = U + alpha (u_1 - U).
 *   Ghost cells copy their interior neighbour
 *   (zero gradient: only eta_c reads them). An open top is impermeable and
 *   free of shear. Periodic x: ghosts copy the opposite side.
 *
 * Mass: finite volumes, donor-cell (upwind) fluxes F = v rho_upwind on every
 *   face, rho[c] += dt ((Fx[c] - Fx[c+1]) / dx + (Fz[c] - Fz[c+P]) / dz).
 *   Upwind keeps rho >= 0 where the bed ends and the density falls to zero
 *   (centred fluxes would undershoot there). Each face flux is one float
 *   used with + in one cell and - in the other, so the flux differences sum
 *   to zero exactly with closed walls; the sum of rho changes only by the
 *   rounding of the cell updates, which is accumulated (in double) for the
 *   stats: mass(t) - mass(0) = mass_rounding. The update is compensated
 *   (rho keeps a float low part, Fast2Sum): near equilibrium the increments
 *   of a small step fall below half an ulp of rho and plain float addition
 *   would drop them at every step, freezing the density while a creeping
 *   flow goes on (seen in the hydrostatic test before this).
 *
 * Time: the plain explicit reference is symplectic (forward-backward) Euler:
 *   v^{n+1} = v^n + dt a(rho^n, v^n, t^n),  rho^{n+1} from the fluxes of
 *   rho^n with v^{n+1}. First order. With forward Euler in both, the
 *   undamped acoustic mode would grow at every step size (eigenvalues +-i w);
 *   the forward-backward pair is stable up to w dt = 2.
 *   RKL2 (option): operator splitting by freezing. The non-viscous
 *   acceleration a_h (pressure, noise, body force, advection) is evaluated
 *   once from (rho^n, v^n, t^n); the velocity then takes one s-stage
 *   Runge-Kutta-Legendre super-step (Meyer, Balsara & Aslam 2014) of
 *   dv/dt = L(v) = viscous(v) + a_h with eta, zeta, the face masses and a_h
 *   frozen; then the mass update with the result, as in the plain step.
 *   (Keeping a_h inside the stages, not before them, makes a steady state
 *   with viscous(v) + a_h = 0 a fixed point: Lie splitting of the source
 *   would shift it by O(dt lambda).)
 *     w1 = 4/(s^2+s-2), b_j = (j^2+j-2)/(2j(j+1)) (b_0 = b_1 = 1/3), a_j = 1-b_j
 *     Y1 = Y0 + b_1 w1 dt L(Y0)
 *     Yj = mu_j Y(j-1) + nu_j Y(j-2) + (1-mu_j-nu_j) Y0 + mu_j w1 dt L(Y(j-1))
 *          - a_(j-1) mu_j w1 dt L(Y0),  mu_j = (2j-1)/j b_j/b_(j-1),
 *          nu_j = -(j-1)/j b_j/b_(j-2)
 *   whose amplification is R_s(z) = a_s + b_s P_s(1 + w1 z) (P_s Legendre),
 *   within [1 - 2 b_s, 1] (positive) for z in [-(s^2+s-2)/2, 0]. When dt is
 *   within the plain limit, s = 1: one forward Euler step, the plain scheme.
 *
 * Stability limits (computed from the state before every sub-step):
 *   Viscous: the viscous force is -M^-1 K v with M = diag(rho_s max(rho_f,
 *   rho_floor)) and K the Hessian of the dissipation
 *     Phi = sum_cells [2 eta (exx^2 + ezz^2) + (zeta - k eta)(exx + ezz)^2]
 *           + sum_corners eta_c (gz + gx)^2     (times dx dz),
 *   so lambda_max(M^-1 K) <= max over faces of B_f m_f (Rayleigh quotient)
 *   with, from 2 eta (x^2+y^2) + (zeta - k eta)(x+y)^2 <= l (x^2+y^2),
 *   l = max(2 eta, 2 zeta + (2 - 2k) eta), (a+b)^2 <= 2(a^2+b^2) and
 *   (u_1 - u_2)^2 <= 2(u_1^2 + u_2^2):
 *     vx face: B = 2 (l_left + l_right) / dx^2 + 4 (eta_c,below + eta_c,above) / dz^2
 *     vz face: B = 2 (l_below + l_above) / dz^2 + 4 (eta_c,left + eta_c,right) / dx^2
 *   (a wall corner, with its ghost, contributes at most (1 - alpha) eta_c <=
 *   2 eta_c per dz^2: covered). Forward Euler needs dt lambda <= 2:
 *     dt_visc = 2 / max_f (B_f m_f);
 *   uniform, zeta = 0, dx = dz: rho_s rho dx^2 / (8 eta), against the exact
 *   rho_s rho dx^2 / (16/3 eta) of the uniform periodic grid (1.5x margin;
 *   the exact one is not a bound once eta varies).
 *   Acoustic: linearised, rho'' = -S rho with S similar to
 *   P'^1/2 G^T W G P'^1/2, W_f = rho_up m_f, P' = diag(dp/drho); from
 *   (a - b)^2 <= 2(a^2 + b^2): lambda_max(S) <= max_c 2 p'_c sum_{faces of c}
 *   W_f / h_f^2, with rho_up bounded by the larger of the two cells. Exact
 *   for a uniform state (4 c_s^2 (1/dx^2 + 1/dz^2), c_s^2 = p'/rho_s). The
 *   forward-backward step needs w dt <= 2: dt_ac = 2 / sqrt(max lambda_c).
 *   Advective: the donor-cell update keeps rho >= 0 while dt times the
 *   outflow rate of every cell is <= 1; bounded by
 *     r_c = (|vx_l| + |vx_r|) / dx + (|vz_b| + |vz_t|) / dz,  dt_adv = 1 / max r_c.
 *   Combined: for a mode with both, symplectic Euler with forward-Euler
 *   damping is stable iff (w dt/2)^2 + gamma dt/2 <= 1 (the Jury conditions
 *   of its 2x2 amplification matrix), and the upwind damping adds like the
 *   viscous one:
 *     plain: (dt/dt_ac)^2 + dt/dt_adv + dt/dt_visc <= 1
 *     RKL2:  (dt/dt_ac)^2 + dt/dt_adv <= 1, then s the least with
 *            dt <= cfl dt_visc (s^2+s-2)/4 (s = 1 within the plain limit)
 *   (a mode of the frozen super-step goes v -> r v + q dt a_h with
 *   r = R_s(z) in (0, 1], q = (1 - r)/(-z); the Jury conditions of the
 *   forward-backward pair then ask q (w dt)^2 <= 2 (1 + r), which w dt <= 2
 *   meets since q <= (1 + r)/2 for these polynomials (checked on a fine grid
 *   of z for s = 2 .. 256), as for e^z).
 *   With dt capped at cfl dt_visc (S^2+S-2)/4, S = GF_HYDRO_RKL_MAX_STAGES.
 *   The sub-step is cfl times the root of the quadratic.
 *
 * Noise: each of xi_xx, xi_zz (cells) and xi_xz (corners off the walls) is
 *   noise N(0,1) / sqrt(dt dx dz), N from a hash of (seed, step, place,
 *   component): the same numbers whatever the order of evaluation.
 */
#include <float.h>
#include <math.h>
#include <string.h>
#include "granflow/hydro.h"
#include "granflow/config.h"
#include "../core/arena.h"
#include "../core/finite.h"

#define NARR_PLAIN 19
#define NARR_RKL 25

struct gf_hydro {
    gf_hydro_config c;
    int nx, nz, P;       /* cells; pitch of the padded arrays (nx + 3) */
    size_t N;            /* floats per padded array: (nx + 3)(nz + 3) */
    int ix0, ix1;        /* vx faces updated: ix0 <= i < ix1 */
    double dx, dz;
    float idx, idz, idx2, idz2;
    float alpha[4];      /* ghost factor of each wall (floor, left, right, top) */
    float wall_u[4];     /* tangential velocity of each wall in the model's frame (walls_in_lab) */
    float p0, inv_rc, umax, rho_s, rho_floor, inv_floor, cexp;
    float log_eta0, log_zeta0, log_cap;
    float th_eta, th_zeta, x_top, eta0f, zeta0f;   /* one-exp path, see prepare */
    int one_exp;
    double amp_w2, omega;
    /* state (lo: the low part of rho, see mass_update) */
    float *rho, *vx, *vz, *lo;
    double t, rounding;
    long steps;
    /* the state at the start of a call */
    float *b_rho, *b_vx, *b_vz, *b_lo;
    double b_t, b_rounding;
    long b_steps;
    /* derived from the state by prepare() */
    float *p, *eta, *zeta, *etac, *mx, *mz;
    double lam_v, lam_ac, r_adv, r_pack, top_rho;
    long n_clamp_rho, n_clamp_eta, n_empty;
    /* scratch: second velocity set, stresses (also fluxes), RKL2 sets */
    float *vx2, *vz2, *sxx, *szz, *sxz;
    float *l0x, *l0z, *v3x, *v3z, *fhx, *fhz;
    /* counters of the last call */
    long substeps_last, clamp_rho_last, clamp_eta_last, rhs_evals, rhs_evals_last;
    double dt_last;
    double dt_ramp, b_dt_ramp; /* last sub-step, from which super-steps may at most double; 0: start afresh */
    int stages_last;
    /* a sub-step in progress (gf_hydro_advance_within): its size, stages,
     * the next stage, the end it was sized for and the RKL2 sets Y(j-1),
     * Y(j-2); 0 stages: none */
    double ss_dt, ss_tend, ss_w1;
    int ss_s, ss_j, ss_last;
    float *ss_p1x, *ss_p1z, *ss_p2x, *ss_p2z;
};

#define AT(h, i, k) ((size_t)((k) + 1) * (size_t)(h)->P + (size_t)((i) + 1))

/* plain selects: libm's fmaxf is a call here (no fast-math) and blocks
 * vectorisation; the operands are finite or the state check catches them */
static inline float maxf(float a, float b) { return a > b ? a : b; }

/* Velocities and forces below GF_HYDRO_TINY are 0: a bed starting from
 * rest otherwise carries values that decay into the subnormal range, which
 * x86 cores compute many times slower (measured: early refinement ticks
 * 3-4 times their budget's cost, bench/bench_online.c); far below any
 * physical speed. Branch-free, so the loops stay vectorised. */
#define GF_HYDRO_TINY 1e-20f
static inline float flush_tiny(float v) { return fabsf(v) < GF_HYDRO_TINY ? 0.0f : v; }
static inline float minf(float a, float b) { return a < b ? a : b; }

gf_hydro_config gf_hydro_default_config(void)
{
    gf_hydro_config c;
    memset(&c, 0, sizeof c);
    c.nx = 50; c.nz = 40;
    c.width = 50.0; c.height = 80.0;
    c.p0 = 1.0; c.rho_c = 0.85; c.c = 0.15; c.eta0 = 0.1; c.zeta0 = 0.1;
    c.rho_s = 4.0 / 3.14159265358979323846;
    c.g = 1.0; c.g_x = 0.0;
    c.drive = GF_DRIVE_NONE; c.gamma = 2.0; c.period = 7.0; c.phase = 0.0;
    for (int k = 0; k < 4; ++k) { c.wall[k] = GF_HYDRO_NOSLIP; c.slip[k] = 0.0; }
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

gf_status gf_hydro_check(const gf_hydro_config *c, const char **bad_key)
{
    static const char *wall_key[4] = { "wall[0]", "wall[1]", "wall[2]", "wall[3]" };
    static const char *slip_key[4] = { "slip[0]", "slip[1]", "slip[2]", "slip[3]" };
    const char *bad = NULL;
    const double B = GF_HYDRO_BIG;
    if (!c) bad = "config";
    else if (c->nx < 2 || c->nx > 16384) bad = "nx";
    else if (c->nz < 2 || c->nz > 16384) bad = "nz";
    else if ((double)c->nx * (double)c->nz > 16777216.0) bad = "nz";
    else if (!real_in(c->width, 1e-30, B)) bad = "width";
    else if (!real_in(c->height, 1e-30, B)) bad = "height";
    else if (!real_in(c->p0, 0.0, B)) bad = "p0";
    else if (!(c->rho_c > 0.0 && c->rho_c <= 1.0)) bad = "rho_c";
    else if (!real_in(c->c, 0.0, B)) bad = "c";
    else if (!real_in(c->eta0, 0.0, B)) bad = "eta0";
    else if (!real_in(c->zeta0, 0.0, B)) bad = "zeta0";
    else if (!real_in(c->rho_s, 1e-30, B)) bad = "rho_s";
    else if (!real_in(c->g, -B, B)) bad = "g";
    else if (!real_in(c->g_x, -B, B)) bad = "g_x";
    else if (c->drive != GF_DRIVE_NONE && c->drive != GF_DRIVE_VERTICAL && c->drive != GF_DRIVE_HORIZONTAL)
        bad = "drive";
    else if (!real_in(c->gamma, 0.0, B)) bad = "gamma";
    else if (!real_in(c->period, 1e-30, B)) bad = "period";
    else if (!real_in(c->phase, -B, B)) bad = "phase";
    else if (c->lid != 0 && c->lid != 1) bad = "lid";
    else if (!GF_HAVE_LID && c->lid) bad = "lid";   /* compiled out (-Dlid=false) */
    else if (c->periodic_x != 0 && c->periodic_x != 1) bad = "periodic_x";
    else if (c->walls_in_lab != 0 && c->walls_in_lab != 1) bad = "walls_in_lab";
    else if (c->advection != 0 && c->advection != 1) bad = "advection";
    else if (c->viscous_scheme != GF_HYDRO_PLAIN && c->viscous_scheme != GF_HYDRO_RKL2) bad = "viscous_scheme";
    else if (c->stress != GF_HYDRO_STRESS_PAPER && c->stress != GF_HYDRO_STRESS_2D) bad = "stress";
    else if (c->allow_unstable != 0 && c->allow_unstable != 1) bad = "allow_unstable";
    else if (!(c->cfl > 0.0 && c->cfl <= (c->allow_unstable ? GF_HYDRO_CFL_UNSTABLE_MAX : 1.0))) bad = "cfl";
    else if (!(c->rho_max_frac > 0.0 && c->rho_max_frac <= 0.999999)) bad = "rho_max_frac";
    else if (!real_in(c->eta_max, 1e-30, B)) bad = "eta_max";
    else if (!(c->rho_floor > 0.0 && c->rho_floor <= 0.5 * c->rho_c)) bad = "rho_floor";
    else if (!real_in(c->noise, 0.0, B)) bad = "noise";
    else if (!GF_HAVE_NOISE && c->noise != 0.0) bad = "noise";   /* compiled out (-Dnoise=false) */
    if (!bad && c) {
        for (int k = 0; k < 4 && !bad; ++k) {
            if (c->wall[k] != GF_HYDRO_NOSLIP && c->wall[k] != GF_HYDRO_FREESLIP && c->wall[k] != GF_HYDRO_NAVIER)
                bad = wall_key[k];
            else if (!real_in(c->slip[k], 0.0, B)) bad = slip_key[k];
        }
    }
    if (bad_key) *bad_key = bad;
    return bad ? GF_ERR_ARG : GF_OK;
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

/* ---------------------------------------------------------------- ghosts */

static float ghost_factor(gf_hydro_wall w, double slip, double h)
{
    if (w == GF_HYDRO_NOSLIP) return -1.0f;
    if (w == GF_HYDRO_FREESLIP) return 1.0f;
    return (float)((2.0 * slip - h) / (2.0 * slip + h));
}

/* cell ghosts: copy of the interior neighbour, or of the far side (periodic x) */
static void ghost_cells(const gf_hydro *h, float *a)
{
    const int nx = h->nx, nz = h->nz;
    for (int k = 0; k < nz; ++k) {
        float *r = a + AT(h, 0, k);
        if (h->c.periodic_x) { r[-1] = r[nx - 1]; r[nx] = r[0]; }
        else { r[-1] = r[0]; r[nx] = r[nx - 1]; }
    }
    memcpy(a + AT(h, -1, -1), a + AT(h, -1, 0), sizeof(float) * (size_t)(nx + 2));
    memcpy(a + AT(h, -1, nz), a + AT(h, -1, nz - 1), sizeof(float) * (size_t)(nx + 2));
}

static void ghost_vel(const gf_hydro *h, float *vx, float *vz)
{
    const int nx = h->nx, nz = h->nz;
    const float af = h->alpha[GF_HYDRO_FLOOR], at = h->alpha[GF_HYDRO_LID];
    const float al = h->alpha[GF_HYDRO_LEFT], ar = h->alpha[GF_HYDRO_RIGHT];
    for (int k = 0; k < nz; ++k) {
        float *r = vx + AT(h, 0, k);
        if (h->c.periodic_x) { r[nx] = r[0]; r[-1] = r[nx - 1]; r[nx + 1] = r[1]; }
        else { r[0] = 0.0f; r[nx] = 0.0f; r[-1] = 0.0f; r[nx + 1] = 0.0f; }
    }
    float *lo = vx + AT(h, -1, -1), *b0 = vx + AT(h, -1, 0);
    float *hi = vx + AT(h, -1, nz), *b1 = vx + AT(h, -1, nz - 1);
    const float uf = (1.0f - af) * h->wall_u[GF_HYDRO_FLOOR], ut = (1.0f - at) * h->wall_u[GF_HYDRO_LID];
    for (int i = 0; i < nx + 3; ++i) { lo[i] = af * b0[i] + uf; hi[i] = at * b1[i] + ut; }
    float *f0 = vz + AT(h, 0, 0), *f1 = vz + AT(h, 0, nz);
    for (int i = 0; i < nx; ++i) { f0[i] = 0.0f; f1[i] = 0.0f; }
    for (int k = 0; k <= nz; ++k) {
        float *r = vz + AT(h, 0, k);
        if (h->c.periodic_x) { r[-1] = r[nx - 1]; r[nx] = r[0]; }
        else {
            r[-1] = al * r[0] + (1.0f - al) * h->wall_u[GF_HYDRO_LEFT];
            r[nx] = ar * r[nx - 1] + (1.0f - ar) * h->wall_u[GF_HYDRO_RIGHT];
        }
    }
}

/* ------------------------------------------------------- derived fields */

/* k of the stress's isotropic part (gf_hydro_stress) */
static float stress_k(const gf_hydro *h) { return h->c.stress == GF_HYDRO_STRESS_2D ? 1.0f : 2.0f / 3.0f; }

/* From rho and v: p, eta, zeta (with ghosts), corner viscosities, face
 * inverse masses, the stability bounds and the counters. NANINF if any state
 * value is not finite. */
static gf_status prepare(gf_hydro *h)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float p0 = h->p0, inv_rc = h->inv_rc, umax = h->umax, cexp = h->cexp;
    const float le = h->log_eta0, lz = h->log_zeta0, cap = h->log_cap, emax = (float)h->c.eta_max;
    const int one_exp = h->one_exp;
    float *rho = h->rho, *p = h->p, *eta = h->eta, *zeta = h->zeta, *dp = h->sxz, *ie = h->sxx;
    int bad = 0;
    long ncr = 0, nce = 0, nem = 0;
    float top = 0.0f;
    ghost_cells(h, rho);
    for (int k = 0; k < nz; ++k) {
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float r = rho[c];
            bad |= !(fabsf(r) <= FLT_MAX);
            nem += r < h->rho_floor;
            float u = r * inv_rc;
            u = u > 0.0f ? u : 0.0f;
            if (u > umax) { u = umax; ncr++; }
            float iv = 1.0f / (1.0f - u);
            p[c] = p0 * iv;
            dp[c] = p0 * inv_rc * iv * iv;
            float x = cexp * iv;
            int ce, cz;
            if (one_exp) {   /* eta0 e^x <= eta_max iff x <= th_eta; e^x_top is finite */
                float e = expf(minf(x, h->x_top));
                ce = x > h->th_eta;
                cz = x > h->th_zeta;
                eta[c] = ce ? emax : h->eta0f * e;
                zeta[c] = cz ? emax : h->zeta0f * e;
            } else {         /* in the log domain, so e^x alone cannot overflow */
                float ye = x + le, yz = x + lz;
                ce = ye > cap;
                cz = yz > cap;
                eta[c] = ce ? emax : expf(ye);
                zeta[c] = cz ? emax : expf(yz);
            }
            nce += ce | cz;
        }
        if (k == nz - 1)
            for (int i = 0; i < nx; ++i) top = maxf(top, rho[AT(h, i, k)]);
    }
    ghost_cells(h, p);
    ghost_cells(h, eta);
    ghost_cells(h, zeta);
    for (size_t j = 0; j < h->N; ++j) ie[j] = 1.0f / eta[j];   /* inf where eta = 0: eta_c = 0 */
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            h->etac[c] = 4.0f / (ie[c - P - 1] + ie[c - P] + ie[c - 1] + ie[c]);
        }
    /* l = max(2 eta, 2 zeta + (2 - 2 k) eta): the largest eigenvalue of the
     * dissipation 2 eta (x^2 + y^2) + (zeta - k eta)(x + y)^2 */
    const float rs = h->rho_s, fl = h->rho_floor, idx2 = h->idx2, idz2 = h->idz2,
                lk = 2.0f - 2.0f * stress_k(h);
    float lamv = 0.0f;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            if (i < h->ix0 || i >= h->ix1) { h->mx[c] = 0.0f; continue; }
            float rf = 0.5f * (rho[c - 1] + rho[c]);
            float m = 1.0f / (rs * maxf(rf, fl));
            float ll = maxf(2.0f * eta[c - 1], 2.0f * zeta[c - 1] + lk * eta[c - 1]);
            float lr = maxf(2.0f * eta[c], 2.0f * zeta[c] + lk * eta[c]);
            float b = (2.0f * (ll + lr) * idx2 + 4.0f * (h->etac[c] + h->etac[c + P]) * idz2) * m;
            lamv = maxf(lamv, b);
            h->mx[c] = m;
        }
    if (h->c.periodic_x)
        for (int k = 0; k < nz; ++k) h->mx[AT(h, nx, k)] = h->mx[AT(h, 0, k)];
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            if (k == 0 || k == nz) { h->mz[c] = 0.0f; continue; }
            float rf = 0.5f * (rho[c - P] + rho[c]);
            float m = 1.0f / (rs * maxf(rf, fl));
            float lb = maxf(2.0f * eta[c - P], 2.0f * zeta[c - P] + lk * eta[c - P]);
            float lt = maxf(2.0f * eta[c], 2.0f * zeta[c] + lk * eta[c]);
            float b = (2.0f * (lb + lt) * idz2 + 4.0f * (h->etac[c] + h->etac[c + 1]) * idx2) * m;
            lamv = maxf(lamv, b);
            h->mz[c] = m;
        }
    float lamac = 0.0f, radv = 0.0f, rpack = 0.0f;
    const float rcf = (float)h->c.rho_c, mxf = (float)h->c.rho_max_frac;
    const float *vx = h->vx, *vz = h->vz, *mx = h->mx, *mz = h->mz;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float w = (maxf(rho[c - 1], rho[c]) * mx[c] + maxf(rho[c], rho[c + 1]) * mx[c + 1]) * idx2 +
                      (maxf(rho[c - P], rho[c]) * mz[c] + maxf(rho[c], rho[c + P]) * mz[c + P]) * idz2;
            lamac = maxf(lamac, 2.0f * dp[c] * w);
            float r = (fabsf(vx[c]) + fabsf(vx[c + 1])) * h->idx + (fabsf(vz[c]) + fabsf(vz[c + P])) * h->idz;
            bad |= !(r <= FLT_MAX);
            radv = maxf(radv, r);
            /* compaction: rho grows at rho (-div v); near rho_c the gap
             * rho_c - rho, not rho, sets how far a step may go */
            float cmp = -((vx[c + 1] - vx[c]) * h->idx + (vz[c + P] - vz[c]) * h->idz);
            float gap = rcf * mxf - rho[c];   /* beyond the bound p and eta no longer change */
            if (cmp > 0.0f && rho[c] >= fl && gap > 0.0f) rpack = maxf(rpack, rho[c] * cmp / gap);
        }
    h->lam_v = lamv;
    h->lam_ac = lamac;
    h->r_adv = radv;
    h->r_pack = rpack;
    h->n_clamp_rho = ncr;
    h->n_clamp_eta = nce;
    h->n_empty = nem;
    h->top_rho = top;
    return bad ? GF_ERR_NANINF : GF_OK;
}

/* cfl times the root of (dt/dt_ac)^2 + dt/dt_adv [+ dt/dt_visc] = 1 */
static double root_step(const gf_hydro *h, int with_visc)
{
    double a = 0.25 * h->lam_ac, b = h->r_adv + (with_visc ? 0.5 * h->lam_v : 0.0);
    if (!(a > 0.0) && !(b > 0.0)) return HUGE_VAL;
    return h->c.cfl * 2.0 / (b + sqrt(b * b + 4.0 * a));
}

/* Stages of an RKL2 super-step of dt (1: dt is within the plain limit). */
static int stages_for(const gf_hydro *h, double dt)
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
    return h->c.viscous_scheme == GF_HYDRO_RKL2 ? stages_for(h, dt) : 1;
}

/* The largest sub-step of the scheme from the present bounds. */
static double step_size(const gf_hydro *h)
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
    if (h->c.drive != GF_DRIVE_NONE && h->amp_w2 > 0.0) {
        double most = h->c.period / GF_HYDRO_DRIVE_STEPS;
        if (dt > most) dt = most;
    }
    return dt;
}

/* ----------------------------------------------------------------- noise */

static inline uint64_t hash64(uint64_t x)
{
    x ^= x >> 31; x *= 0x7fb5d329728ea185ull;
    x ^= x >> 27; x *= 0x81dadef4bc2dd44dull;
    x ^= x >> 33;
    return x;
}

#if GF_HAVE_NOISE
/* Two standard normal numbers for (seed, step, place, component). */
static inline void normal2(uint64_t seed, uint64_t step, uint64_t place, uint64_t comp, float *n1, float *n2)
{
    uint64_t x = hash64(seed ^ hash64(step * 0x9e3779b97f4a7c15ull + (place << 2) + comp + 1));
    float u1 = ((float)(x >> 40) + 0.5f) * 0x1.0p-24f;
    float u2 = ((float)(x & 0xffffffu) + 0.5f) * 0x1.0p-24f;
    float r = sqrtf(-2.0f * logf(u1));
    float a = 6.28318530717958648f * u2;
    *n1 = r * cosf(a);
    *n2 = r * sinf(a);
}
#endif

/* --------------------------------------------------------------- kernels */

/* Stresses of (vx, vz) into sxx, szz (cells) and sxz (corners): the viscous
 * part if visc, minus p if pres, plus noise of amplitude ns if ns > 0. */
static void stress(gf_hydro *h, const float *vx, const float *vz, int visc, int pres, float ns)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float idx = h->idx, idz = h->idz, kk = stress_k(h);
    const float *eta = h->eta, *zeta = h->zeta, *p = h->p, *etac = h->etac;
    float *sxx = h->sxx, *szz = h->szz, *sxz = h->sxz;
    const uint64_t seed = h->c.seed, step = (uint64_t)h->steps;
    for (int k = 0; k < nz; ++k) {
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float a = 0.0f, b = 0.0f;
            if (visc) {
                float exx = (vx[c + 1] - vx[c]) * idx, ezz = (vz[c + P] - vz[c]) * idz;
                float e = eta[c], d = (zeta[c] - kk * e) * (exx + ezz);
                a = 2.0f * e * exx + d;
                b = 2.0f * e * ezz + d;
            }
            if (pres) { a -= p[c]; b -= p[c]; }
#if GF_HAVE_NOISE
            if (ns > 0.0f) {
                float n1, n2;
                normal2(seed, step, (uint64_t)k * (uint64_t)nx + (uint64_t)i, 0, &n1, &n2);
                a += ns * n1;
                b += ns * n2;
            }
#endif
            sxx[c] = a;
            szz[c] = b;
        }
        if (h->c.periodic_x) sxx[AT(h, -1, k)] = sxx[AT(h, nx - 1, k)];
    }
    const int per = h->c.periodic_x, ilast = per ? nx - 1 : nx;
    for (int k = 0; k <= nz; ++k) {
        for (int i = 0; i <= ilast; ++i) {
            size_t c = AT(h, i, k);
            float s = 0.0f;
            if (visc) s = etac[c] * ((vx[c] - vx[c - P]) * idz + (vz[c] - vz[c - 1]) * idx);
#if GF_HAVE_NOISE
            if (ns > 0.0f && k > 0 && k < nz && (per || (i > 0 && i < nx))) {
                float n1, n2;
                normal2(seed, step, (uint64_t)k * (uint64_t)(nx + 1) + (uint64_t)i, 1, &n1, &n2);
                s += ns * n1;
            }
#endif
            sxz[c] = s;
        }
        if (per) sxz[AT(h, nx, k)] = sxz[AT(h, 0, k)];
    }
}

static inline float force_x(const gf_hydro *h, size_t c)
{
    return ((h->sxx[c] - h->sxx[c - 1]) * h->idx + (h->sxz[c + h->P] - h->sxz[c]) * h->idz) * h->mx[c];
}

static inline float force_z(const gf_hydro *h, size_t c)
{
    return ((h->szz[c] - h->szz[c - h->P]) * h->idz + (h->sxz[c + 1] - h->sxz[c]) * h->idx) * h->mz[c];
}

/* out = keep in + dt (stress force + body force - advection), on the faces
 * that move (keep = 0, dt = 1: the acceleration itself, no ghosts) */
static void explicit_update(gf_hydro *h, const float *vx, const float *vz, float *ox, float *oz, double dt,
                            float keep, float bx, float bz)
{
    const int nx = h->nx, nz = h->nz, P = h->P, adv = h->c.advection;
    const float fdt = (float)dt, idx = h->idx, idz = h->idz, inf = h->inv_floor;
    const float *rho = h->rho;
    for (int k = 0; k < nz; ++k)
        for (int i = h->ix0; i < h->ix1; ++i) {
            size_t c = AT(h, i, k);
            float fill = minf(0.5f * (rho[c - 1] + rho[c]) * inf, 1.0f);
            float a = force_x(h, c) + bx * fill;
            if (adv) {
                float u = vx[c], w = 0.25f * (vz[c - 1] + vz[c] + vz[c - 1 + P] + vz[c + P]);
                float ux = u > 0.0f ? (u - vx[c - 1]) * idx : (vx[c + 1] - u) * idx;
                float uz = w > 0.0f ? (u - vx[c - P]) * idz : (vx[c + P] - u) * idz;
                a -= u * ux + w * uz;
            }
            ox[c] = flush_tiny(keep * vx[c] + fdt * a);
        }
    for (int k = 1; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float fill = minf(0.5f * (rho[c - P] + rho[c]) * inf, 1.0f);
            float a = force_z(h, c) + bz * fill;
            if (adv) {
                float w = vz[c], u = 0.25f * (vx[c - P] + vx[c - P + 1] + vx[c] + vx[c + 1]);
                float wx = u > 0.0f ? (w - vz[c - 1]) * idx : (vz[c + 1] - w) * idx;
                float wz = w > 0.0f ? (w - vz[c - P]) * idz : (vz[c + P] - w) * idz;
                a -= u * wx + w * wz;
            }
            oz[c] = flush_tiny(keep * vz[c] + fdt * a);
        }
    if (keep != 0.0f) ghost_vel(h, ox, oz);
}

/* RKL2 combination on the faces that move, with L = the force of the
 * present (viscous) stresses + the frozen non-viscous acceleration fh:
 * out = mu y1 + nu y2 + r0 y0 + mt L + gt l0. With y1 == NULL: out = L
 * (stores L(Y0)). out may be y2. */
static void combine(gf_hydro *h, float *ox, float *oz, const float *x1, const float *z1, const float *x2,
                    const float *z2, const float *x0, const float *z0, const float *lx, const float *lz,
                    float mu, float nu, float r0, float mt, float gt)
{
    const int nx = h->nx, nz = h->nz;
    for (int k = 0; k < nz; ++k)
        for (int i = h->ix0; i < h->ix1; ++i) {
            size_t c = AT(h, i, k);
            float L = force_x(h, c) + h->fhx[c];
            ox[c] = flush_tiny(x1 ? mu * x1[c] + nu * x2[c] + r0 * x0[c] + mt * L + gt * lx[c] : L);
        }
    for (int k = 1; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float L = force_z(h, c) + h->fhz[c];
            oz[c] = flush_tiny(z1 ? mu * z1[c] + nu * z2[c] + r0 * z0[c] + mt * L + gt * lz[c] : L);
        }
    if (x1) ghost_vel(h, ox, oz);
}

static double rkl_b(int j) { return j < 2 ? 1.0 / 3.0 : ((double)j * j + j - 2.0) / (2.0 * j * (j + 1.0)); }

/* RKL2 super-steps of dv/dt = viscous(v) + fh from Y0 = h->vx, stage by
 * stage: rkl_first forms Y1, rkl_stage Y(j) from Y(j-1) and Y(j-2), and
 * rkl_finish makes Y(s) the state. Y0 is never written, so h->vx is the
 * state at the start until the last stage is in. s = 1 is one forward
 * Euler step. */
static void rkl_first(gf_hydro *h, double dt, int s)
{
    float *y0x = h->vx, *y0z = h->vz, *ax = h->vx2, *az = h->vz2;
    stress(h, y0x, y0z, 1, 0, 0.0f);
    h->rhs_evals++;
    h->rhs_evals_last++;
    combine(h, h->l0x, h->l0z, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, 0, 0, 0, 0, 0);
    const double w1 = s > 1 ? 4.0 / ((double)s * s + s - 2.0) : 0.0;
    /* Y1 = Y0 + b1 w1 dt L(Y0) (s = 1: Y0 + dt L(Y0)); l0 is 0 off the moving faces */
    const float m1 = (float)(s > 1 ? rkl_b(1) * w1 * dt : dt);
    for (size_t j = 0; j < h->N; ++j) { ax[j] = flush_tiny(y0x[j] + m1 * h->l0x[j]); az[j] = flush_tiny(y0z[j] + m1 * h->l0z[j]); }
    ghost_vel(h, ax, az);
    h->ss_w1 = w1;
    h->ss_p1x = ax; h->ss_p1z = az; h->ss_p2x = y0x; h->ss_p2z = y0z;
    h->ss_j = 2;
}

static void rkl_stage(gf_hydro *h)
{
    const int j = h->ss_j;
    const double dt = h->ss_dt, w1 = h->ss_w1;
    float *y0x = h->vx, *y0z = h->vz, *bx = h->v3x, *bz = h->v3z;
    float *p1x = h->ss_p1x, *p1z = h->ss_p1z, *p2x = h->ss_p2x, *p2z = h->ss_p2z;
    double bj = rkl_b(j), bj1 = rkl_b(j - 1), bj2 = rkl_b(j - 2);
    double mu = (2.0 * j - 1.0) / j * bj / bj1, nu = -(j - 1.0) / j * bj / bj2;
    double mt = mu * w1 * dt, gt = -(1.0 - bj1) * mu * w1 * dt;
    stress(h, p1x, p1z, 1, 0, 0.0f);
    h->rhs_evals++;
    h->rhs_evals_last++;
    float *ox = j == 2 ? bx : p2x, *oz = j == 2 ? bz : p2z;
    combine(h, ox, oz, p1x, p1z, p2x, p2z, y0x, y0z, h->l0x, h->l0z, (float)mu, (float)nu,
            (float)(1.0 - mu - nu), (float)mt, (float)gt);
    h->ss_p2x = p1x; h->ss_p2z = p1z;
    h->ss_p1x = ox; h->ss_p1z = oz;
    h->ss_j = j + 1;
}

static void rkl_finish(gf_hydro *h)
{
    /* the sets {Y0, A, B} hold Y_s in p1; the other two become scratch */
    float *sets_x[3] = { h->vx, h->vx2, h->v3x }, *sets_z[3] = { h->vz, h->vz2, h->v3z };
    float *fx[2], *fz[2];
    int r = 0;
    for (int q = 0; q < 3; ++q)
        if (sets_x[q] != h->ss_p1x) { fx[r] = sets_x[q]; fz[r] = sets_z[q]; r++; }
    h->vx = h->ss_p1x; h->vz = h->ss_p1z;
    h->vx2 = fx[0]; h->vz2 = fz[0];
    h->v3x = fx[1]; h->v3z = fz[1];
}

/* Donor-cell mass update with the present velocities. */
static void mass_update(gf_hydro *h, double dt)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float ax = (float)(dt / h->dx), az = (float)(dt / h->dz);
    float *rho = h->rho, *fx = h->sxx, *fz = h->szz;
    const float *vx = h->vx, *vz = h->vz;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            float u = vx[c];
            fx[c] = ax * u * (u > 0.0f ? rho[c - 1] : rho[c]);
        }
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float w = vz[c];
            fz[c] = az * w * (w > 0.0f ? rho[c - P] : rho[c]);
        }
    /* compensated: lo carries what the float addition lost (Fast2Sum, exact
     * while |y| <= rho), so increments below half an ulp of rho still add up
     * over many small steps instead of being rounded away for ever */
    float *lo = h->lo;
    double rnd = 0.0;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float old = rho[c], olo = lo[c];
            float y = ((fx[c] - fx[c + 1]) + (fz[c] - fz[c + P])) + olo;
            float nw = old + y;
            float nlo = y - (nw - old);
            rho[c] = nw;
            lo[c] = nlo;
            rnd += (((double)nw - (double)old) + ((double)nlo - (double)olo)) -
                   (((double)fx[c] - (double)fx[c + 1]) + ((double)fz[c] - (double)fz[c + P]));
        }
    h->rounding += rnd;
}

/* A sub-step in three parts: sub_begin (the forcing, and the plain update
 * or the first RKL2 stage), the further stages (rkl_stage, while ss_j <=
 * ss_s) and sub_end (the new velocities become the state, the mass
 * update). */
static void sub_begin(gf_hydro *h, double dt, int s)
{
    double ph = h->omega * h->t + h->c.phase;
    double drive = h->amp_w2 * sin(ph);   /* -a_wall */
    if (h->c.walls_in_lab && h->omega > 0.0) {
        /* the walls at rest in the lab slide at -v_drive in the model's frame */
        float u = (float)(-(h->amp_w2 / h->omega) * (cos(ph) - cos(h->c.phase)));
        int vert = h->c.drive == GF_DRIVE_VERTICAL, horiz = h->c.drive == GF_DRIVE_HORIZONTAL;
        h->wall_u[GF_HYDRO_LEFT] = h->wall_u[GF_HYDRO_RIGHT] = vert ? u : 0.0f;
        h->wall_u[GF_HYDRO_FLOOR] = h->wall_u[GF_HYDRO_LID] = horiz ? u : 0.0f;
    }
    float bx = (float)(h->c.g_x + (h->c.drive == GF_DRIVE_HORIZONTAL ? drive : 0.0));
    float bz = (float)(-h->c.g + (h->c.drive == GF_DRIVE_VERTICAL ? drive : 0.0));
    float ns = h->c.noise > 0.0 ? (float)(h->c.noise / sqrt(dt * h->dx * h->dz)) : 0.0f;
    h->ss_dt = dt;
    if (h->c.viscous_scheme == GF_HYDRO_PLAIN) {
        stress(h, h->vx, h->vz, 1, 1, ns);
        h->rhs_evals++;
        h->rhs_evals_last++;
        explicit_update(h, h->vx, h->vz, h->vx2, h->vz2, dt, 1.0f, bx, bz);
        h->ss_s = 1;
        h->ss_j = 2;
    } else {
        stress(h, h->vx, h->vz, 0, 1, ns);
        explicit_update(h, h->vx, h->vz, h->fhx, h->fhz, 1.0, 0.0f, bx, bz);
        h->ss_s = s;
        rkl_first(h, dt, s);
    }
}

static void sub_end(gf_hydro *h)
{
    if (h->c.viscous_scheme == GF_HYDRO_PLAIN) {
        float *t = h->vx; h->vx = h->vx2; h->vx2 = t;
        t = h->vz; h->vz = h->vz2; h->vz2 = t;
    } else {
        rkl_finish(h);
    }
    mass_update(h, h->ss_dt);
    h->steps++;
    h->dt_last = h->ss_dt;
    h->dt_ramp = h->ss_dt;
    h->stages_last = h->ss_s;
    h->ss_s = 0;
}

static void substep(gf_hydro *h, double dt, int s)
{
    sub_begin(h, dt, s);
    while (h->ss_j <= h->ss_s) rkl_stage(h);
    sub_end(h);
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
    h->alpha[GF_HYDRO_FLOOR] = ghost_factor(c->wall[GF_HYDRO_FLOOR], c->slip[GF_HYDRO_FLOOR], h->dz);
    h->alpha[GF_HYDRO_LEFT] = ghost_factor(c->wall[GF_HYDRO_LEFT], c->slip[GF_HYDRO_LEFT], h->dx);
    h->alpha[GF_HYDRO_RIGHT] = ghost_factor(c->wall[GF_HYDRO_RIGHT], c->slip[GF_HYDRO_RIGHT], h->dx);
    h->alpha[GF_HYDRO_LID] = c->lid ? ghost_factor(c->wall[GF_HYDRO_LID], c->slip[GF_HYDRO_LID], h->dz) : 1.0f;
    for (int w = 0; w < 4; ++w) h->wall_u[w] = 0.0f;
    h->p0 = (float)c->p0;
    h->inv_rc = (float)(1.0 / c->rho_c);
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
    h->amp_w2 = c->drive == GF_DRIVE_NONE ? 0.0 : c->gamma * c->g;   /* A w^2 = Gamma g */
    h->stages_last = 1;
    (void)prepare(h);
    *out = h;
    return GF_OK;
}


/* Keeps the state for restore(); 0 when a density or velocity (ghosts
 * included) is not finite. */
static int save(gf_hydro *h)
{
    const size_t b = sizeof(float) * h->N;
    int ok = gf_copy_finite(h->b_rho, h->rho, h->N);
    ok &= gf_copy_finite(h->b_vx, h->vx, h->N);
    ok &= gf_copy_finite(h->b_vz, h->vz, h->N);
    memcpy(h->b_lo, h->lo, b);
    h->b_t = h->t; h->b_steps = h->steps; h->b_rounding = h->rounding; h->b_dt_ramp = h->dt_ramp;
    return ok;
}

static void restore(gf_hydro *h)
{
    const size_t b = sizeof(float) * h->N;
    h->ss_s = 0;
    memcpy(h->rho, h->b_rho, b);
    memcpy(h->vx, h->b_vx, b);
    memcpy(h->vz, h->b_vz, b);
    memcpy(h->lo, h->b_lo, b);
    h->t = h->b_t; h->steps = h->b_steps; h->rounding = h->b_rounding; h->dt_ramp = h->b_dt_ramp;
    (void)prepare(h);
}

gf_status gf_hydro_set_density(gf_hydro *h, const float *rho)
{
    if (!h || !rho) return GF_ERR_ARG;
    const size_t n = (size_t)h->nx * (size_t)h->nz;
    for (size_t j = 0; j < n; ++j) {
        if (!(fabsf(rho[j]) <= FLT_MAX)) return GF_ERR_NANINF;
        if (rho[j] < 0.0f) return GF_ERR_ARG;
    }
    (void)save(h);
    h->ss_s = 0;
    for (int k = 0; k < h->nz; ++k) memcpy(h->rho + AT(h, 0, k), rho + (size_t)k * h->nx, sizeof(float) * h->nx);
    memset(h->lo, 0, sizeof(float) * h->N);
    h->rounding = 0.0;
    h->dt_ramp = 0.0;
    gf_status st = prepare(h);
    if (st != GF_OK) restore(h);
    return st;
}

gf_status gf_hydro_set_velocity(gf_hydro *h, const float *vx, const float *vz)
{
    if (!h) return GF_ERR_ARG;
    const int nx = h->nx, nz = h->nz;
    const size_t nvx = (size_t)(nx + 1) * nz, nvz = (size_t)nx * (nz + 1);
    for (size_t j = 0; vx && j < nvx; ++j)
        if (!(fabsf(vx[j]) <= FLT_MAX)) return GF_ERR_NANINF;
    for (size_t j = 0; vz && j < nvz; ++j)
        if (!(fabsf(vz[j]) <= FLT_MAX)) return GF_ERR_NANINF;
    /* finite values can still overflow the stability bounds (|v| near
     * FLT_MAX): then the old state comes back */
    (void)save(h);
    h->ss_s = 0;
    if (vx)
        for (int k = 0; k < nz; ++k) memcpy(h->vx + AT(h, 0, k), vx + (size_t)k * (nx + 1), sizeof(float) * (nx + 1));
    if (vz)
        for (int k = 0; k <= nz; ++k) memcpy(h->vz + AT(h, 0, k), vz + (size_t)k * nx, sizeof(float) * nx);
    ghost_vel(h, h->vx, h->vz);
    h->dt_ramp = 0.0;
    gf_status st = prepare(h);
    if (st != GF_OK) restore(h);
    return st;
}

/* The size of the next sub-step towards t_end, as gf_hydro_advance sizes
 * it (the last two share what is left); *last: it ends at t_end. */
static double next_dt(const gf_hydro *h, double t_end, int *last)
{
    double rem = t_end - h->t, dt = step_size(h);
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
    gf_status st = prepare(h);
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
    double dt0 = step_size(h);
    if (!(dt0 > 0.0) || tick > dt0 * (double)max_substeps) return GF_ERR_BUDGET;
    /* a state made non-finite behind the stepper's back is refused before
     * anything, derived fields included, changes */
    if (!save(h)) return GF_ERR_NANINF;
    const double t_end = h->t + tick;
    const int rkl = h->c.viscous_scheme == GF_HYDRO_RKL2;
    for (long n = 0;; ++n) {
        if (n == max_substeps) { restore(h); return GF_ERR_BUDGET; }
        int last;
        const double dt = next_dt(h, t_end, &last);
        substep(h, dt, rkl ? stages_for(h, dt) : 1);
        gf_status st = close_substep(h, dt, last, t_end);
        if (st != GF_OK) { restore(h); return st; }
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
            if (!save(h)) { st = GF_ERR_NANINF; break; }
            h->ss_tend = t_end;
            h->ss_last = last;
            sub_begin(h, dt, rkl ? stages_for(h, dt) : 1);
            used += begin_passes(h);
        } else if (h->ss_j <= h->ss_s) {
            if (used + 1 > max_passes) { st = GF_ERR_BUDGET; break; }
            rkl_stage(h);
            used += 1;
        } else {
            if (used + GF_HYDRO_PASSES_END > max_passes) { st = GF_ERR_BUDGET; break; }
            const double dt = h->ss_dt;
            const int last = h->ss_last;
            sub_end(h);
            used += GF_HYDRO_PASSES_END;
            st = close_substep(h, dt, last, t_end);
            if (st != GF_OK) { restore(h); break; }
        }
    }
    if (passes) *passes = used;
    return st;
}

double gf_hydro_dt_limit(const gf_hydro *h, double *adv, double *acoustic, double *viscous)
{
    if (adv) *adv = h->r_adv > 0.0 ? 1.0 / h->r_adv : HUGE_VAL;
    if (acoustic) *acoustic = h->lam_ac > 0.0 ? 2.0 / sqrt(h->lam_ac) : HUGE_VAL;
    if (viscous) *viscous = h->lam_v > 0.0 ? 2.0 / h->lam_v : HUGE_VAL;
    return step_size(h);
}

gf_hydro_view gf_hydro_get_view(const gf_hydro *h)
{
    gf_hydro_view v;
    size_t o = AT(h, 0, 0);
    v.nx = h->nx; v.nz = h->nz; v.stride = h->P;
    v.dx = h->dx; v.dz = h->dz; v.t = h->t;
    v.rho = h->rho + o; v.vx_face = h->vx + o; v.vz_face = h->vz + o;
    v.p = h->p + o; v.eta = h->eta + o;
    return v;
}

void gf_hydro_cell_velocity(const gf_hydro *h, int ix, int iz, double *vx, double *vz)
{
    if (ix < 0 || ix >= h->nx || iz < 0 || iz >= h->nz) {
        if (vx) *vx = 0.0;
        if (vz) *vz = 0.0;
        return;
    }
    size_t c = AT(h, ix, iz);
    if (vx) *vx = 0.5 * ((double)h->vx[c] + (double)h->vx[c + 1]);
    if (vz) *vz = 0.5 * ((double)h->vz[c] + (double)h->vz[c + h->P]);
}

void gf_hydro_copy_density(const gf_hydro *h, float *out)
{
    for (int k = 0; k < h->nz; ++k) memcpy(out + (size_t)k * h->nx, h->rho + AT(h, 0, k), sizeof(float) * h->nx);
}

gf_hydro_stats gf_hydro_get_stats(const gf_hydro *h)
{
    gf_hydro_stats s;
    double m = 0.0;
    for (int k = 0; k < h->nz; ++k)
        for (int i = 0; i < h->nx; ++i) m += (double)h->rho[AT(h, i, k)] + (double)h->lo[AT(h, i, k)];
    const double cell = h->c.rho_s * h->dx * h->dz;
    s.steps = h->steps;
    s.substeps_last = h->substeps_last;
    s.dt_last = h->dt_last;
    s.t = h->t;
    s.clamped_rho = h->clamp_rho_last;
    s.clamped_eta = h->clamp_eta_last;
    s.empty = h->n_empty;
    s.mass = m * cell;
    s.mass_rounding = h->rounding * cell;
    s.top_rho = h->top_rho;
    s.rkl_stages = h->stages_last;
    s.rhs_evals = h->rhs_evals;
    s.rhs_evals_last = h->rhs_evals_last;
    return s;
}
