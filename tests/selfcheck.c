/*
 * Self-check of the library alone: a short reference scene through every
 * stage, printing what each stage computed, one figure a line:
 *
 *     <stage>.<figure> <rule> <value>    [# decimal value]
 *
 * <value> carries the exact bits: i:<decimal> an integer (a count),
 * x:<16 hex digits> a 64-bit hash, d:<16 hex digits> the bits of a double
 * (IEEE binary64; not printf's %a, which newlib's printf lacks). <rule>
 * says how another target's run of this program must agree with this one
 * (tools/selfcheck_compare.py compares two outputs):
 *     exact      the same bits: the stage does IEEE single and double
 *                operations in a fixed order (the build has no FMA
 *                contraction, -ffp-contract=off), and what it takes from
 *                the C library's functions it rounds so coarsely (to float,
 *                to integers of 2^-24) that an ulp there shows only where
 *                it crosses a rounding boundary (about 2^-29 of the time;
 *                never in the stand-in runs below)
 *     rel=TOL    within a relative TOL of the larger magnitude: the figure
 *                goes through the C library's transcendental functions
 *                (exp, log, pow, ...), which are not correctly rounded and
 *                may differ by an ulp between C libraries (or between code
 *                paths of one C library on different CPUs); the stage's
 *                comment says why TOL
 *     note       reported when it differs, never a failure: the hash or
 *                count of a stage whose figures have tolerances (an ulp
 *                anywhere changes a hash)
 *
 * The program links only the library and the C library (printf). Every
 * buffer is static: like a firmware caller, it asks each stage for the bytes
 * it needs and hands it memory; nothing is allocated. It exits 1 when a
 * library call fails or a figure is not finite, 2 when a buffer is too small.
 *
 * Stages run in the order of the table at the bottom; a stage may use what
 * earlier ones left in the context (fields samples the particles of dem). A
 * new stage is a function putting its figures with put_*() and one row of
 * the table.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "granflow/granflow.h"
#include "test_bed.h"

/* ---- figures ------------------------------------------------------------ */

static const char *stage_name = "";
static int failures = 0;

/* rule: "exact" or "note" */
static inline void put_int(const char *fig, const char *rule, long long v)
{
    printf("%s.%s %s i:%lld\n", stage_name, fig, rule, v);
}

/* rule: "exact" or "note" */
static inline void put_hash(const char *fig, const char *rule, uint64_t h)
{
    printf("%s.%s %s x:%016llx\n", stage_name, fig, rule, (unsigned long long)h);
}

/* rule: "exact" or "rel=TOL" */
static inline void put_real(const char *fig, const char *rule, double v)
{
    if (!isfinite(v)) {
        fprintf(stderr, "selfcheck: %s.%s is not finite\n", stage_name, fig);
        failures++;
    }
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    printf("%s.%s %s d:%016llx  # %.9g\n", stage_name, fig, rule, (unsigned long long)b, v);
}

/* A library call that must succeed; a failure is counted and reported. */
static int ok(gf_status st, const char *what)
{
    if (st == GF_OK) return 1;
    fprintf(stderr, "selfcheck: %s.%s: %s (%s)\n", stage_name, what, gf_status_str(st), gf_status_describe(st));
    failures++;
    return 0;
}

/* FNV-1a over 32-bit words: the bits of float arrays, in a fixed order */
typedef struct hash { uint64_t h; } hash;
static inline hash hash_start(void) { hash h = { 1469598103934665603ull }; return h; }
static inline void hash_u32(hash *h, uint32_t w) { h->h = (h->h ^ w) * 1099511628211ull; }
static inline void hash_u64(hash *h, uint64_t w) { hash_u32(h, (uint32_t)w); hash_u32(h, (uint32_t)(w >> 32)); }
static inline void hash_float(hash *h, float f)
{
    uint32_t w;
    memcpy(&w, &f, sizeof w);
    hash_u32(h, w);
}

/* ---- caller memory -------------------------------------------------------- */

#if GF_HAVE_PARTICLES
static _Alignas(64) unsigned char dem_mem[1u << 20];
#endif
#if GF_HAVE_FIELDS
static _Alignas(64) unsigned char fields_mem[3u << 20];
#endif
#if GF_HAVE_HYDRO
static _Alignas(64) unsigned char hydro_mem[1u << 20];
#endif

static inline int fits(size_t need, size_t have, const char *what)
{
    if (need > 0 && need <= have) return 1;
    fprintf(stderr, "selfcheck: %s needs %lu bytes, the static buffer has %lu\n", what, (unsigned long)need,
            (unsigned long)have);
    return 0;
}

/* ---- the reference scene -------------------------------------------------- */

/* The dense bed of the determinism checks (tests/test_bed.h: 200 disks
 * settled for 8 time units, then shaken sideways at Gamma 1, T 2), where
 * most disks touch and a fifth of the contacts slide: a contact or friction
 * difference between targets shows in its bits. 50 phase frames a cycle. */
static inline gf_scene reference_scene(void)
{
    gf_scene s = dense_bed_scene();
    strcpy(s.name, "selfcheck");
    s.frames_per_cycle = 50;
    return s;
}

typedef struct context {
    gf_scene scene;
#if GF_HAVE_PARTICLES
    gf_dem *dem;        /* dem: the particles, at the end of its run */
#endif
} context;

#if GF_HAVE_PARTICLES
/* Particle state in particle order (independent of the slot layout). */
static uint64_t dem_state_hash(const gf_dem *d)
{
    gf_dem_view v = gf_dem_get_view(d);
    hash h = hash_start();
    const float *arr[] = { v.x, v.y, v.vx, v.vy, v.w };
    for (int a = 0; a < 5; ++a)
        for (int p = 0; p < v.n; ++p) hash_float(&h, arr[a] ? arr[a][v.slot[p]] : 0.0f);   /* no spins kept: 0 */
    return h.h;
}

#endif

/* ---- stages -------------------------------------------------------------- */

#if GF_HAVE_PARTICLES
/* Particles: the dense bed settled and through its first driven cycle
 * (71 429 steps), in chunks of 500. Float kernels, double sums of the
 * figures and the drive's cos/sin once a step (rounded to float before
 * use): exact. The hash is the one the golden test of tests/test_dem.c
 * takes of the same run. */
static int stage_dem(context *c)
{
    c->scene = reference_scene();
    size_t need = gf_dem_bytes(&c->scene);
    if (!fits(need, sizeof dem_mem, "gf_dem")) return 2;
    if (!ok(gf_dem_init(&c->dem, &c->scene, dem_mem, sizeof dem_mem), "init")) return 1;
    if (!ok(gf_dem_place_lattice(c->dem), "place_lattice")) return 1;
    put_hash("placed", "exact", dem_state_hash(c->dem));
    const long end = dense_bed_steps(&c->scene);
    for (long k = 0; k < end; k += 500)
        if (!ok(gf_dem_step(c->dem, end - k < 500 ? end - k : 500), "step")) return 1;
    gf_dem_stats st = gf_dem_get_stats(c->dem);
    put_int("steps", "exact", st.step);
    put_hash("state", "exact", dem_state_hash(c->dem));
    put_real("ke", "exact", st.ke);
    put_real("ke_rot", "exact", st.ke_rot);
    put_real("com_y", "exact", st.com_y);
    put_real("wall_y", "exact", st.wall_y);
    put_real("max_overlap", "exact", st.max_overlap);
    put_real("mean_ke_driven", "exact", st.mean_ke_driven);
    put_real("mean_com_y_driven", "exact", st.mean_com_y_driven);
    put_int("rebuilds", "exact", st.rebuilds);
    put_int("pairs", "exact", st.pairs);
    put_int("contacts", "exact", st.contacts);
    return 0;
}
#endif

#if GF_HAVE_FIELDS
/* Fields: the particles of dem 5000 steps further, sampled every 100 steps
 * (50 samples, in the 18 phase frames of 286 steps those steps span). A
 * particle's share of a cell is an exact disk-rectangle area (double asin and sqrt; the C library's asin is
 * within an ulp, and the sums are rounded to integers of 2^-24, which an
 * ulp of the area moves only when it lands on a rounding boundary): exact.
 * The cell figures are sums over the cycle-averaged cells. */
static int stage_fields(context *c)
{
    static gf_fields *f;
    size_t need = gf_fields_bytes(&c->scene);
    if (!fits(need, sizeof fields_mem, "gf_fields")) return 2;
    if (!ok(gf_fields_init(&f, &c->scene, fields_mem, sizeof fields_mem), "init")) return 1;
    for (int k = 0; k < 50; ++k) {
        if (!ok(gf_dem_step(c->dem, 100), "dem_step")) return 1;
        int added = 0;
        if (!ok(gf_fields_sample(f, c->dem, &added), "sample")) return 1;
        if (!added) {
            fprintf(stderr, "selfcheck: fields: a driven sample was not added\n");
            return 1;
        }
    }
    gf_fields_dims dm = gf_fields_get_dims(f);
    const int64_t *sums = gf_fields_sums(f);
    hash h = hash_start();
    for (size_t k = 0; k < dm.nsums; ++k) hash_u64(&h, (uint64_t)sums[k]);
    put_int("nx", "exact", dm.nx);
    put_int("ny", "exact", dm.ny);
    put_int("samples", "exact", gf_fields_samples(f, -1));
    int frames_used = 0;
    for (int fr = 0; fr < dm.frames; ++fr) frames_used += gf_fields_samples(f, fr) > 0;
    put_int("frames_sampled", "exact", frames_used);
    put_hash("sums", "exact", h.h);
    double area = 0.0, mass = 0.0, px = 0.0, py = 0.0, temp = 0.0, pressure = 0.0, diss = 0.0;
    for (int iy = 0; iy < dm.ny; ++iy)
        for (int ix = 0; ix < dm.nx; ++ix) {
            gf_fields_cell_values cell;
            if (!ok(gf_fields_cell(f, -1, ix, iy, &cell), "cell")) return 1;
            area += cell.phi * dm.cx * dm.cy;
            mass += cell.mass;
            px += cell.mass * cell.vx;
            py += cell.mass * cell.vy;
            temp += cell.mass * cell.T;
            pressure += 0.5 * (cell.sxx + cell.syy) * dm.cx * dm.cy;
            diss += cell.diss * dm.cx * dm.cy;
        }
    put_real("solid_area", "exact", area);
    put_real("mass", "exact", mass);
    put_real("momentum_x", "exact", px);
    put_real("momentum_y", "exact", py);
    put_real("mass_T", "exact", temp);
    put_real("pressure_area", "exact", pressure);
    put_real("dissipation", "exact", diss);
    double fn = 0.0, ft = 0.0;
    for (int k = 0; k < dm.nx; ++k) {
        double n1, t1;
        if (!ok(gf_fields_wall(f, -1, GF_FIELDS_WALL_FLOOR, k, &n1, &t1), "wall")) return 1;
        fn += n1;
        ft += t1;
    }
    put_real("floor_fn", "exact", fn);
    put_real("floor_ft", "exact", ft);
    return 0;
}

#endif

#if GF_HAVE_HYDRO
/* Hydrodynamics: the continuum model of the same bed (vshake-2000-hydro's
 * calibrated material: p0, rho_c, c, eta0 = zeta0, Navier walls) on a
 * 20 x 24 grid, 20 wide and 40 high, filled to phi 0.8 up to z = 10,
 * shaken as the particles (Gamma 2, T 7, the wall A (1 - cos w t)),
 * advection on. The viscosity goes through expf once per cell and sub-step,
 * the drive through sin and cos once per sub-step: C libraries differ there
 * by an ulp now and then, and the sub-steps carry such a difference on.
 *
 * Tolerances here and in fit: at least ten times the largest relative
 * change of the figure over 24 runs on x86-64 with a stand-in C library
 * that moves one result in four of every transcendental function by an ulp
 * (tests/selfcheck_ulp.c; `tools/cross.sh tolerances` runs them and prints
 * the changes and the margins). The changes are quoted with each stage;
 * the exact figures of dem and fields stay the same in all 24 runs. */
typedef struct hydro_rules { const char *mass, *sum_rho, *sum_rho2, *sum_p, *sum_v2; } hydro_rules;

static int run_hydro(gf_hydro_scheme scheme, int ticks, double tick, const hydro_rules *rule)
{
    static gf_hydro_config hc;
    hc = gf_hydro_config_defaults();
    hc.nx = 20; hc.nz = 24;
    hc.width = 20.0; hc.height = 40.0;
    hc.p0 = 1.01957; hc.rho_c = 0.847511; hc.c = 0.141786;
    hc.eta0 = 2.81373; hc.zeta0 = 2.81373;
    for (int w = 0; w < 4; ++w) { hc.wall[w] = GF_HYDRO_NAVIER; hc.slip[w] = 2.75512; }
    hc.drive = GF_SCENE_DRIVE_VERTICAL; hc.gamma = 2.0; hc.period = 7.0;
    hc.phase = -0.5 * 3.14159265358979323846;
    hc.walls_in_lab = 1;
    hc.advection = 1;
    hc.viscous_scheme = scheme;
    size_t need = gf_hydro_bytes(&hc);
    if (!fits(need, sizeof hydro_mem, "gf_hydro")) return 2;
    gf_hydro *h;
    if (!ok(gf_hydro_init(&h, &hc, hydro_mem, sizeof hydro_mem), "init")) return 1;
    static float rho[20 * 24];
    for (int k = 0; k < hc.nz; ++k)
        for (int i = 0; i < hc.nx; ++i) rho[k * hc.nx + i] = k < 6 ? 0.8f : 0.0f;
    if (!ok(gf_hydro_set_density(h, rho), "set_density")) return 1;
    for (int n = 0; n < ticks; ++n)
        if (!ok(gf_hydro_advance(h, tick, 1000000), "advance")) return 1;
    gf_hydro_stats st = gf_hydro_get_stats(h);
    gf_hydro_view v = gf_hydro_get_view(h);
    hash hs = hash_start();
    double sum_rho = 0.0, sum_rho2 = 0.0, sum_v2 = 0.0, sum_p = 0.0;
    for (int k = 0; k < v.nz; ++k)
        for (int i = 0; i < v.nx; ++i) {
            float r = v.rho[k * v.stride + i];
            hash_float(&hs, r);
            sum_rho += r;
            sum_rho2 += (double)r * r;
            sum_p += v.p[k * v.stride + i];
        }
    for (int k = 0; k < v.nz; ++k)
        for (int i = 0; i <= v.nx; ++i) {
            float u = v.vx_face[k * v.stride + i];
            hash_float(&hs, u);
            sum_v2 += (double)u * u;
        }
    for (int k = 0; k <= v.nz; ++k)
        for (int i = 0; i < v.nx; ++i) {
            float u = v.vz_face[k * v.stride + i];
            hash_float(&hs, u);
            sum_v2 += (double)u * u;
        }
    put_int("steps", "note", st.steps);
    put_int("rhs_evals", "note", st.rhs_evals);
    put_hash("state", "note", hs.h);
    put_real("t", "rel=1e-12", st.t);
    put_real("mass", rule->mass, st.mass);
    put_real("sum_rho", rule->sum_rho, sum_rho);
    put_real("sum_rho2", rule->sum_rho2, sum_rho2);
    put_real("sum_p", rule->sum_p, sum_p);
    put_real("sum_v2", rule->sum_v2, sum_v2);
    put_real("top_rho", "rel=1e-5", st.top_rho);
    return 0;
}

/* RKL2 super-steps (about 90 stages each), 20 ticks of 0.05: 72 sub-steps.
 * A super-step of s stages multiplies a stiff viscous mode by a polynomial
 * of degree s in lambda dt, with lambda dt up to about s^2 / 2, so a
 * relative change of lambda (an ulp of eta, 6e-8) changes the factor about
 * s^2 times as much: it comes out as about 1e-4 of the velocities (with the
 * plain scheme below, lambda dt <= 2, 1e-7). Measured: mass 1.8e-10,
 * sum_rho 5.7e-9, sum_rho2 3.3e-7, sum_p 2.7e-6, sum_v2 8.6e-5. */
static int stage_hydro(context *c)
{
    (void)c;
    static const hydro_rules rule = { "rel=1e-8", "rel=1e-7", "rel=1e-5", "rel=1e-4", "rel=1e-2" };
    return run_hydro(GF_HYDRO_RKL2, 20, 0.05, &rule);
}

/* The plain explicit scheme, where an ulp stays about an ulp: 5 ticks of
 * 0.01, 1117 sub-steps. Measured: mass 7.5e-13, sum_rho 2.4e-11, sum_rho2
 * 2.9e-13, sum_p 0 (p follows from rho alone: the bound of sum_rho),
 * sum_v2 1.2e-7. */
static int stage_hydro_plain(context *c)
{
    (void)c;
    static const hydro_rules rule = { "rel=1e-11", "rel=1e-9", "rel=1e-11", "rel=1e-9", "rel=1e-5" };
    return run_hydro(GF_HYDRO_PLAIN, 5, 0.01, &rule);
}

#endif

#if GF_HAVE_FIT
/* Fits: Knight's law and the log law on a curve computed in double from
 * known parameters with a fixed pseudo-random scatter of 1e-4 (integer
 * generator). Both go through exp, log, log1p and pow; an ulp there changes
 * the path of the Levenberg-Marquardt iteration, which stops within its
 * step tolerance (xtol 1e-10, scaled) of the optimum, so two C libraries
 * agree to about that times the problem's conditioning. Measured: Knight
 * rho_c 5.8e-11, A 9.0e-10, B 2.2e-9, tau 4.9e-9, rms 2.8e-13; log law
 * rho_c 3.2e-12, c 2.2e-10, K 8.0e-10, rms 3.0e-13. */
static int stage_fit(context *c)
{
    (void)c;
    enum { N = 60 };
    static double t[N], rho[N];
    uint64_t s = 0x2545F4914F6CDD1Dull;
    double tk = 1.0;
    for (int i = 0; i < N; ++i) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        double u = (double)(s >> 11) * 0x1.0p-53 - 0.5;     /* exact in double */
        t[i] = tk;
        rho[i] = gf_compaction_knight_rho(tk, 0.86, 0.12, 0.6, 3.0) + 2e-4 * u;
        tk *= 1.2;
    }
    gf_compaction_fit kf, lf;
    if (!ok(gf_compaction_fit_knight(t, rho, NULL, N, 0.0, NULL, &kf), "knight")) return 1;
    put_real("knight_rho_c", "rel=1e-9", kf.p[GF_COMPACTION_KNIGHT_RHO_C]);
    put_real("knight_A", "rel=1e-8", kf.p[GF_COMPACTION_KNIGHT_A]);
    put_real("knight_B", "rel=1e-7", kf.p[GF_COMPACTION_KNIGHT_B]);
    put_real("knight_tau", "rel=1e-7", kf.p[GF_COMPACTION_KNIGHT_TAU]);
    put_real("knight_rms", "rel=1e-11", kf.rms);
    if (!ok(gf_compaction_fit_loglaw(t, rho, NULL, N, 100.0, NULL, &lf), "loglaw")) return 1;
    put_int("loglaw_used", "exact", lf.n_used);
    put_real("loglaw_rho_c", "rel=1e-10", lf.p[GF_COMPACTION_LOGLAW_RHO_C]);
    put_real("loglaw_c", "rel=1e-8", lf.p[GF_COMPACTION_LOGLAW_C]);
    put_real("loglaw_K", "rel=1e-8", lf.p[GF_COMPACTION_LOGLAW_K]);
    put_real("loglaw_rms", "rel=1e-11", lf.rms);
    return 0;
}

#endif

#if GF_HAVE_MIX
/* Mixing: a time-periodic double gyre on 40 x 20 cells and 8 frames (the
 * flow set-up, the projection and the advection use only + - * / and
 * comparisons, so they are exact when the samples are), projected and read
 * conservatively;
 * 2000 tracers for 2 periods without noise (exact), their Lacey index
 * (exact), and FTLE over 2 periods (log: rel 1e-5). The noise draws go
 * through logf, sqrtf, sinf and cosf: one noisy period of a rigid rotation
 * (no chaos to amplify an ulp), compared by the mean radius (rel 1e-5). */
static _Alignas(64) unsigned char mix_mem[256u << 10];

/* A double gyre of polynomials, psi = 1.5 g(f(x)) h(y), g(s) = s^2 (2 - s)^2,
 * h(y) = y^2 (1 - y)^2, f = a x^2 + (1 - 2 a) x with a following a triangle
 * wave of amplitude 0.25 over the frames: only + - * /, so the samples are
 * the same bits everywhere. */
static void gyre_sample(float *vx, float *vy, int nx, int ny, int frames)
{
    for (int k = 0; k < frames; ++k) {
        const float ph = ((float)k + 0.5f) / (float)frames;               /* (0, 1) */
        const float tri = ph < 0.25f ? 4.0f * ph : (ph < 0.75f ? 2.0f - 4.0f * ph : 4.0f * ph - 4.0f);
        const float a = 0.25f * tri, b = 1.0f - 2.0f * a;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const float x = 2.0f * ((float)i + 0.5f) / (float)nx, y = ((float)j + 0.5f) / (float)ny;
                const float f = a * x * x + b * x, df = 2.0f * a * x + b;
                const float g = f * f * (2.0f - f) * (2.0f - f), dg = 2.0f * f * (2.0f - f) * (2.0f - 2.0f * f);
                const float h = y * y * (1.0f - y) * (1.0f - y), dh = 2.0f * y * (1.0f - y) * (1.0f - 2.0f * y);
                vx[(k * ny + j) * nx + i] = -1.5f * g * dh;
                vy[(k * ny + j) * nx + i] = 1.5f * dg * df * h;
            }
    }
}

static int stage_mix(context *c)
{
    (void)c;
    enum { NX = 40, NY = 20, F = 8, N = 2000 };
    static float vx[NX * NY * F], vy[NX * NY * F], x[N], y[N], lam[200];
    static uint8_t col[N];
    gyre_sample(vx, vy, NX, NY, F);
    gf_mix_flow_desc d;
    memset(&d, 0, sizeof d);
    d.nx = NX; d.ny = NY; d.frames = F; d.cx = 2.0f / NX; d.cy = 1.0f / NY; d.period = 10.0f;
    d.vx = vx; d.vy = vy; d.sample_cell = 0.1f; d.seed = 5; d.project = 1; d.interp = GF_MIX_CONSERVATIVE;
    const size_t need = gf_mix_bytes(&d);
    if (!fits(need, sizeof mix_mem, "mixer")) return 1;
    gf_mixer *m;
    if (!ok(gf_mix_init(&m, &d, mix_mem, sizeof mix_mem, NULL), "init")) return 1;
    int it;
    float d0, d1;
    gf_mix_projection(m, &it, &d0, &d1);
    put_int("projection_iterations", "exact", it);
    put_real("divergence_after", "exact", d1);
    if (!ok(gf_mix_seed(m, x, y, N), "seed") || !ok(gf_mix_colour_halves(m, x, y, N, 0, col), "colour")) return 1;
    const int steps = gf_mix_steps_per_period(m);
    put_int("steps_per_period", "exact", steps);
    if (!ok(gf_mix_advect(m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 2, .steps = steps,
            .noise = 0 })), "advect")) return 1;
    hash h = hash_start();
    for (int i = 0; i < N; ++i) { hash_float(&h, x[i]); hash_float(&h, y[i]); }
    put_hash("tracers", "exact", h.h);
    double lac, seg;
    if (!ok(gf_mix_indices(m, x, y, col, N, &lac, &seg), "indices")) return 1;
    put_real("lacey", "exact", lac);
    put_real("segregation", "exact", seg);
    if (!ok(gf_mix_ftle(m, x, y, 200, (&(gf_mix_ftle_desc){ .t0 = 0.0, .periods = 2, .steps = steps,
            .delta = 1e-3f }), lam), "ftle")) return 1;
    double ls = 0.0;
    for (int i = 0; i < 200; ++i) ls += lam[i];
    put_real("ftle_mean", "rel=1e-5", ls / 200.0);
#if GF_HAVE_NOISE
    /* rigid rotation with noise */
    for (int j = 0; j < NY; ++j)
        for (int i = 0; i < NX; ++i) {
            const float px = 2.0f * ((float)i + 0.5f) / NX - 1.0f, py = ((float)j + 0.5f) / NY - 0.5f;
            vx[j * NX + i] = -0.05f * py;
            vy[j * NX + i] = 0.05f * px;
        }
    d.frames = 1; d.diffusivity = 1e-5f; d.project = 0; d.interp = GF_MIX_BILINEAR;
    if (!ok(gf_mix_init(&m, &d, mix_mem, sizeof mix_mem, NULL), "init_rotation")) return 1;
    for (int i = 0; i < N; ++i) { x[i] = 0.8f + 0.4f * (float)(i % 40) / 40.0f; y[i] = 0.3f + 0.4f * (float)(i / 40) / 50.0f; }
    if (!ok(gf_mix_advect(m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 1, .steps = 40,
            .noise = 1 })), "advect_noise")) return 1;
    double r = 0.0;
    for (int i = 0; i < N; ++i) r += sqrt((double)(x[i] - 1.0f) * (x[i] - 1.0f) + (double)(y[i] - 0.5f) * (y[i] - 0.5f));
    put_real("noisy_mean_radius", "rel=1e-5", r / N);
#endif
    return 0;
}
#endif

/* ---- the table of stages -------------------------------------------------- */

typedef struct stage {
    const char *name;
    int (*run)(context *c);   /* 0, or the exit status of a failure */
} stage;

static const stage stages[] = {
#if GF_HAVE_PARTICLES
    { "dem", stage_dem },
#endif
#if GF_HAVE_FIELDS
    { "fields", stage_fields },
#endif
#if GF_HAVE_HYDRO
    { "hydro", stage_hydro },
    { "hydro_plain", stage_hydro_plain },
#endif
#if GF_HAVE_FIT
    { "fit", stage_fit },
#endif
#if GF_HAVE_MIX
    { "mix", stage_mix },
#endif
    { NULL, NULL }
};

int main(void)
{
    static context c;
    printf("# granflow %s selfcheck, simd %s\n", gf_version(), gf_simd_level());
    for (size_t k = 0; stages[k].name; ++k) {
        stage_name = stages[k].name;
        int rc = stages[k].run(&c);
        if (rc) {
            fprintf(stderr, "selfcheck: stage %s failed\n", stage_name);
            return rc;
        }
    }
    return failures ? 1 : 0;
}
