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
/*
 * The files of src/hydro/, one part of the stepper each, share this layout:
 *   config.c   defaults, checks, the buffer's layout and size, gf_hydro_init
 *   ghosts.c   wall factors and the ghost values of cells and velocities
 *   derived.c  p, eta, zeta, corner viscosities, face masses and the
 *              eigenvalue bounds from the state (gf__hydro_prepare)
 *   limits.c   the sub-step and RKL2 stage count from those bounds
 *   stress.c   the stresses, with the hashed noise
 *   step.c     the velocity update: plain (symplectic Euler) and RKL2
 *              super-steps, a sub-step in its parts
 *   mass.c     the compensated donor-cell mass update
 *   state.c    setting the state, and keeping it for a failed call
 *   advance.c  gf_hydro_advance and gf_hydro_advance_within
 *   view.c     views, read-outs and statistics of the state
 */
#ifndef GF_HYDRO_INTERNAL_H
#define GF_HYDRO_INTERNAL_H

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
    float iv_onset;      /* 1 / (1 - rho_onset / rho_c), 0 without an onset */
    float fric[4];       /* Coulomb friction of each wall (gf_hydro_config.friction) */
    int any_friction;    /* some wall has friction > 0 */
    float mu_in;         /* Coulomb friction inside the medium (gf_hydro_config.internal_friction) */
    float log_eta0, log_zeta0, log_cap;
    float th_eta, th_zeta, x_top, eta0f, zeta0f;   /* one-exp path, see gf__hydro_prepare */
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
    /* derived from the state by gf__hydro_prepare() (derived.c) */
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

/* k of the stress's isotropic part (gf_hydro_stress) */
static inline float stress_k(const gf_hydro *h) { return h->c.stress == GF_HYDRO_STRESS_2D ? 1.0f : 2.0f / 3.0f; }

/* ghosts.c */
float gf__hydro_ghost_factor(gf_hydro_wall w, double slip, double h);
void gf__hydro_ghost_cells(const gf_hydro *h, float *a);
void gf__hydro_ghost_vel(const gf_hydro *h, float *vx, float *vz);

/* derived.c: the derived fields and bounds; NANINF if a state value is not finite */
gf_status gf__hydro_prepare(gf_hydro *h);

/* limits.c */
int gf__hydro_stages_for(const gf_hydro *h, double dt);
double gf__hydro_step_size(const gf_hydro *h);

/* stress.c */
void gf__hydro_stress(gf_hydro *h, const float *vx, const float *vz, int visc, int pres, float ns);

/* step.c: a sub-step in its parts, or whole */
void gf__hydro_rkl_stage(gf_hydro *h);
void gf__hydro_sub_begin(gf_hydro *h, double dt, int s);
void gf__hydro_sub_end(gf_hydro *h);
void gf__hydro_substep(gf_hydro *h, double dt, int s);

/* mass.c */
void gf__hydro_mass_update(gf_hydro *h, double dt);

/* state.c */
int gf__hydro_save(gf_hydro *h);
void gf__hydro_restore(gf_hydro *h);

#endif
