/*
 * The cases of granflow report: every stage run at a few settings of the
 * knob that buys accuracy (time step, cycles, grid, tracers, ...), each
 * against a reference that does not share that knob's error:
 *
 *   particles  an isolated head-on collision against the damped oscillator's
 *              e = exp(-gamma_n t_c / 2), against the same velocity-Verlet
 *              scheme in double precision (below), and its energy balance;
 *              mean_ke of a short driven smoke-200 run against the finest dt
 *   fields     the standard error of the cycle-averaged phi and v per cell
 *              over N cycles of smoke-200 (cycles taken as independent)
 *   mixing     Lacey curves of tracers through those fields against a run
 *              with many tracers and a small step
 *   hydro      the exact hydrostatic column and channel flow (hydro_ref.h) on
 *              grids of 16 to 128 cells, plain and RKL2; the model of
 *              smoke-200 against its particle fields
 *   online     the calibrated vshake-2000 model: seconds per estimate of the
 *              cycles to Lacey 0.9 against its error, with the 100 ms a
 *              10 Hz controller allows
 *   stability  the largest step that stays stable, found by bisection,
 *              against stiffness, next to the solvers' own limits
 *
 * Double-precision collision: the relative coordinate s = x2 - x1 of two
 * disks of masses m1, m2 (m_eff = m1 m2 / (m1 + m2)), overlap
 * delta = R1 + R2 - s, repulsion f = kn delta + m_eff gamma_n (-ds/dt) while
 * delta > 0, s'' = f / m_eff; stepped kick (dt/2), drift, force from the
 * half-step velocity, kick (dt/2): the library's splitting, without its
 * float rounding.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "commands.h"
#include "fields_io.h"
#include "hydro_ref.h"
#include "hydro_run.h"
#include "mix_run.h"
#include "report.h"
#include "solver_run.h"

static const double PI = 3.14159265358979323846;

/* ---- shared pieces ------------------------------------------------------ */

static int load_scene(const report *r, const char *file, int hydro, scene_file *sf, char *err, size_t errlen)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", r->scenes, file);
    int rc = hydro ? scene_load_hydro(sf, path, NULL, 0, err, errlen) : scene_load(sf, path, NULL, 0, err, errlen);
    if (rc) scene_free(sf);
    return rc;
}

static const char *const COLOUR[] = { "#1f4e99", "#d0641e", "#2a8a3a", "#9b2fae", "#b22", "#777" };

/* point labels kept for the figures (the plot only points at them) */
typedef struct labels { char text[32][24]; const char *p[32]; } labels;

static void label_set(labels *L, int i, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(L->text[i], sizeof L->text[i], fmt, ap);
    va_end(ap);
    L->p[i] = L->text[i];
}

/* ---- particles ---------------------------------------------------------- */

typedef struct collision { double e, energy_err, seconds; long steps; gf_status st; } collision;

/* Head-on collision of two diameter-1 disks in the library (float): e from
 * the relative velocity after contact; the energy balance kinetic +
 * 0.5 kn delta^2 + dissipated (m_eff gamma_n v_n^2, trapezoid in time)
 * against the start, its largest departure over the run. The pair meets at
 * x = xmid (the float positions' rounding grows with |x|). */
static collision collide_library(const gf_scene *base, double dt, double v0, float xmid)
{
    collision c = { 0, 0, 0, 0, GF_OK };
    gf_scene s = *base;
    s.dt = dt;
    size_t n = gf_dem_bytes(&s);
    void *buf = malloc(n);
    gf_dem *d = NULL;
    if (!buf || (c.st = gf_dem_init(&d, &s, buf, n)) != GF_OK) { free(buf); if (c.st == GF_OK) c.st = GF_ERR_CAPACITY; return c; }
    const float x[2] = { xmid - 0.51f, xmid + 0.51f }, y[2] = { 5.0f, 5.0f }, vx[2] = { (float)(0.5 * v0), (float)(-0.5 * v0) };
    const float vy[2] = { 0, 0 }, dd[2] = { 1.0f, 1.0f };
    if ((c.st = gf_dem_set_particles(d, &(gf_dem_particles_desc){ .n = 2, .x = x, .y = y, .vx = vx, .vy = vy, .d = dd,
            .max_overlap = 0.0f }, NULL)) != GF_OK) { free(buf); return c; }
    gf_dem_view v = gf_dem_get_view(d);
    const double m1 = gf_dem_view_m(&v, v.slot[0]), m2 = gf_dem_view_m(&v, v.slot[1]), me = m1 * m2 / (m1 + m2);
    const double E0 = 0.5 * (m1 + m2) * 0.25 * v0 * v0;
    double diss = 0.0, p_last = 0.0, worst = 0.0;
    int touched = 0;
    const double t0 = now_seconds();
    for (long k = 0; k < 1000000; ++k) {
        if ((c.st = gf_dem_step(d, 1)) != GF_OK) break;
        v = gf_dem_get_view(d);
        const int a = v.slot[0], b = v.slot[1];
        const double sep = (double)v.x[b] - v.x[a], w = (double)v.vx[b] - v.vx[a];
        const double delta = (double)gf_dem_view_r(&v, a) + gf_dem_view_r(&v, b) - sep;
        const double p = delta > 0.0 ? me * s.gamma_n * w * w : 0.0;
        diss += 0.5 * (p + p_last) * dt;
        p_last = p;
        double ke = 0.5 * (m1 * ((double)v.vx[a] * v.vx[a] + (double)v.vy[a] * v.vy[a]) +
                           m2 * ((double)v.vx[b] * v.vx[b] + (double)v.vy[b] * v.vy[b]));
        double E = ke + (delta > 0.0 ? 0.5 * s.kn * delta * delta : 0.0) + diss;
        worst = fmax(worst, fabs(E / E0 - 1.0));
        if (delta > 0.0) touched = 1;
        else if (touched && sep > 1.02) { c.e = w / v0; c.steps = k + 1; break; }
    }
    c.seconds = now_seconds() - t0;
    c.energy_err = worst;
    free(buf);
    return c;
}

/* the same collision, the same scheme, in double (see the top of the file) */
static collision collide_double(double kn, double gn, double m1, double m2, double dt, double v0)
{
    collision c = { 0, 0, 0, 0, GF_OK };
    /* the inputs read, and the result written, through volatiles between the
     * clock's calls, so the compiler cannot move the loop out of the timing */
    volatile double in[2] = { kn, gn };
    const double t0 = now_seconds();
    kn = in[0]; gn = in[1];
    const double me = m1 * m2 / (m1 + m2);
    double s = 1.02, w = -v0, f = 0.0;
    int touched = 0;
    for (long k = 0; k < 10000000; ++k) {
        w += 0.5 * dt * f / me;
        s += dt * w;
        double delta = 1.0 - s;
        f = delta > 0.0 ? kn * delta - me * gn * w : 0.0;
        w += 0.5 * dt * f / me;
        if (delta > 0.0) touched = 1;
        else if (touched && s > 1.02) { c.e = w / v0; c.steps = k + 1; break; }
    }
    volatile double out = c.e;
    c.e = out;
    c.seconds = now_seconds() - t0;
    return c;
}

int report_particles(report *r, char *err, size_t errlen)
{
    scene_file sf;
    if (load_scene(r, "smoke-200.ini", 0, &sf, err, errlen)) return -1;
    /* the collision: two disks, no gravity, no drive, walls far away */
    gf_scene s = sf.s;
    s.count = 2; s.diameter_min = s.diameter_max = 1.0; s.g = 0.0; s.drive = GF_SCENE_DRIVE_NONE;
    s.settle_time = 0.0; s.cycles = 0; s.allow_unstable_dt = 1;
    const double m = s.areal_density * PI * 0.25;
    const double tc = gf_dem_contact_time(s.kn, s.gamma_n, m, m), e_exact = gf_dem_contact_restitution(s.kn, s.gamma_n, m, m);
    static const int div[] = { 10, 20, 50, 100, 200 };
    enum { ND = 5 };
    double tl[ND], el[ND], td[ND], ed[ND], ee[ND], dfl[ND], t2[ND], e2[ND], d2[ND];
    labels L;
    memset(&L, 0, sizeof L);
    for (int i = 0; i < ND; ++i) {
        const double dt = tc / div[i];
        collision a = collide_library(&s, dt, 1.0, 10.0f), b = collide_double(s.kn, s.gamma_n, m, m, dt, 1.0);
        collision a1 = collide_library(&s, dt, 1.0, 2.0f);
        /* the fastest of a few repeats: a collision lasts micro- to milliseconds */
        for (int rep = 0; rep < 4; ++rep) {
            collision a2 = collide_library(&s, dt, 1.0, 10.0f), b2 = collide_double(s.kn, s.gamma_n, m, m, dt, 1.0);
            collision a3 = collide_library(&s, dt, 1.0, 2.0f);
            a.seconds = fmin(a.seconds, a2.seconds);
            b.seconds = fmin(b.seconds, b2.seconds);
            a1.seconds = fmin(a1.seconds, a3.seconds);
        }
        if (a.st != GF_OK || a.steps == 0) {
            snprintf(err, errlen, "report: the collision at dt = t_c/%d did not finish (%s)", div[i], gf_status_str(a.st));
            scene_free(&sf);
            return -1;
        }
        tl[i] = a.seconds; el[i] = fabs(a.e / e_exact - 1.0);
        td[i] = b.seconds; ed[i] = fabs(b.e / e_exact - 1.0);
        ee[i] = a.energy_err;
        dfl[i] = fabs(a.e / b.e - 1.0);
        t2[i] = a1.seconds; e2[i] = fabs(a1.e / e_exact - 1.0); d2[i] = fabs(a1.e / b.e - 1.0);
        char p[48];
        snprintf(p, sizeof p, "dt=tc/%d", div[i]);
        label_set(&L, i, "tc/%d", div[i]);
        report_add(r, "particles", "restitution_float", p, dt, el[i], tl[i]);
        report_add(r, "particles", "restitution_double", p, dt, ed[i], td[i]);
        report_add(r, "particles", "energy_balance", p, dt, ee[i], tl[i]);
        report_add(r, "particles", "float_vs_double", p, dt, dfl[i], tl[i]);
        report_add(r, "particles", "restitution_float_at_x2", p, dt, e2[i], t2[i]);
        report_add(r, "particles", "float_vs_double_at_x2", p, dt, d2[i], t2[i]);
    }
    /* mean_ke of a short driven run of smoke-200 against the finest step */
    const int cyc = r->quick ? 1 : 3;
    double mk[ND], mt[ND], mke[ND];
    for (int i = 0; i < ND; ++i) {
        scene_file run = sf;
        run.s.dt = tc / div[i];
        run.s.cycles = cyc;
        run.s.allow_unstable_dt = 1;
        void *buf = NULL;
        gf_dem *d = make_solver(&run, &buf);
        if (!d) { snprintf(err, errlen, "report: cannot set up smoke-200 at dt = t_c/%d", div[i]); scene_free(&sf); return -1; }
        drive_opts o;
        memset(&o, 0, sizeof o);
        o.threads = r->threads; o.quiet = 1;
        drive_result dr;
        gf_status st = drive_solver(d, &run.s, NULL, &o, &dr);
        if (st != GF_OK) {
            snprintf(err, errlen, "report: smoke-200 at dt = t_c/%d stopped (%s)", div[i], gf_status_str(st));
            free(buf); scene_free(&sf);
            return -1;
        }
        mk[i] = gf_dem_get_stats(d).mean_ke_driven / run.s.count;
        mt[i] = dr.wall_s;
        free(buf);
    }
    for (int i = 0; i < ND; ++i) {
        mke[i] = i == ND - 1 ? 0.0 : fabs(mk[i] / mk[ND - 1] - 1.0);
        char p[48];
        snprintf(p, sizeof p, "dt=tc/%d", div[i]);
        report_add(r, "particles", i == ND - 1 ? "mean_ke_reference" : "mean_ke", p, tc / div[i], mke[i], mt[i]);
    }
    svg_series S[5] = {
        { "restitution, float, pair at x = 10", COLOUR[0], NULL, tl, el, L.p, ND, 0 },
        { "restitution, float, pair at x = 2", COLOUR[4], NULL, t2, e2, NULL, ND, 2 },
        { "restitution, double (tools/)", COLOUR[1], "5 3", td, ed, NULL, ND, 1 },
        { "energy balance, float, x = 10", COLOUR[2], NULL, tl, ee, NULL, ND, 2 },
        { "mean_ke of smoke-200 vs t_c/200", COLOUR[3], NULL, mt, mke, L.p, ND - 1, 0 },
    };
    char title[160];
    snprintf(title, sizeof title, "particles: time step t_c/10 .. t_c/200 (t_c = %.3g, e = %.4f)", tc, e_exact);
    svg_plot P = { title, "wall seconds", "relative error", NULL, 720, 480, 0, 1, 1, S, 5 };
    report_figure(r, "particles", &P,
        "An isolated head-on collision of two diameter-1 disks of smoke-200's contacts (kn %.3g, gamma_n %.3g) at "
        "dt = t_c/10 ... t_c/200: the measured restitution against e = exp(-gamma_n t_c/2) = %.5f "
        "(gf_dem_contact_restitution), the largest departure of the energy balance (kinetic + elastic + dissipated) from "
        "its start, and the same velocity-Verlet collision stepped in double precision in tools/ as an independent "
        "reference (fastest of five repeats each). The double scheme's error falls steadily: %.2g at t_c/10, %.2g at "
        "t_c/50, %.2g at t_c/200. The float library's, with the pair meeting at x = 10 (mid-container), does not: "
        "%.2g, %.2g, %.2g, because from about t_c/20 on its difference from the double run (%.2g at t_c/50, %.2g "
        "at t_c/200) exceeds the truncation error; the same collision at x = 2 differs from the double run by only "
        "%.2g and %.2g, and follows it (%.2g at t_c/200). The cause is the float positions' rounding, which grows "
        "with |x|: the overlap (at most 0.2 %% of a diameter here) is a difference of two positions. So single "
        "precision limits the restitution to about 0.2 to 1 %% in a container 20 wide, whatever the step below "
        "t_c/20, and a check of the contact law finer than that needs the double reference. "
        "mean_ke: %d driven cycle%s of smoke-200, each dt against t_c/200 (%.3g per particle); the differences at "
        "fine steps are the chaos of the bed (runs with different steps separate), not the step's truncation error.",
        s.kn, s.gamma_n, e_exact, ed[0], ed[2], ed[ND - 1], el[0], el[2], el[ND - 1], dfl[2], dfl[ND - 1], d2[2],
        d2[ND - 1], e2[ND - 1], cyc, cyc == 1 ? "" : "s", mk[ND - 1]);
    report_note(r, "particles: restitution error at t_c/50 %.2g (float, pair at x = 10), %.2g (float, x = 2), %.2g "
                "(double); mean_ke at t_c/50 off by %.2g from t_c/200", el[2], e2[2], ed[2], mke[2]);
    scene_free(&sf);
    return 0;
}

/* ---- fields, mixing, the model against the particles --------------------- */

typedef struct cycle_rec {
    gf_fields *cum;          /* the run's accumulator */
    fields_file scratch;     /* one cycle's sums */
    int64_t *prev;
    size_t nsums;
    int cells, nx, ny, cycles;
    double *val;             /* [cycle][cell][phi, vx, vy] */
    double *t;               /* wall clock at the end of each cycle (t[0]: driving starts) */
} cycle_rec;

static void on_cycle_rec(void *ctx, const gf_dem *dem, long c)
{
    (void)dem;
    cycle_rec *q = ctx;
    if (c > q->cycles) return;
    q->t[c] = now_seconds();
    const int64_t *cur = gf_fields_sums(q->cum);
    if (c > 0) {
        int64_t *dst = gf_fields_sums_mut(q->scratch.f);
        for (size_t i = 0; i < q->nsums; ++i) dst[i] = cur[i] - q->prev[i];
        for (int iy = 0; iy < q->ny; ++iy)
            for (int ix = 0; ix < q->nx; ++ix) {
                gf_fields_cell_values fc;
                gf_fields_cell(q->scratch.f, -1, ix, iy, &fc);
                double *v = q->val + 3 * ((size_t)(c - 1) * q->cells + (size_t)iy * q->nx + ix);
                v[0] = fc.phi; v[1] = fc.vx; v[2] = fc.vy;
            }
    }
    memcpy(q->prev, cur, sizeof(int64_t) * q->nsums);
}

/* drive options of the report's particle runs: quiet, the report's threads */
static drive_opts o1_quiet_make(const report *r)
{
    drive_opts o;
    memset(&o, 0, sizeof o);
    o.threads = r->threads;
    o.quiet = 1;
    return o;
}

/* mean over the bed's cells (mean phi >= 0.3 over all cycles) of the standard
 * error of the first n cycles' values of component k, sigma estimated without
 * bias (s / c4(n)) */
static double mean_se(const cycle_rec *q, int n, int k)
{
    /* the sample standard deviation underestimates sigma by c4(n) on average
     * (0.80 for n = 2, 0.97 for 8): divided out, so that the mean over cells
     * of independent samples falls as n^-1/2 exactly. Every block of n
     * cycles of the run counts (cycles / n of them, disjoint): the bed's
     * cells move together (the sloshing of the whole bed), so one block's
     * cells are far fewer independent samples than cells, and a standard
     * error from the first two cycles alone would hang on those two. */
    const double c4 = sqrt(2.0 / (n - 1)) * exp(lgamma(0.5 * n) - lgamma(0.5 * (n - 1)));
    double sum = 0.0;
    int cnt = 0;
    for (int i = 0; i < q->cells; ++i) {
        double all = 0.0;
        for (int c = 0; c < q->cycles; ++c) all += q->val[3 * ((size_t)c * q->cells + i)];
        if (all / q->cycles < 0.3) continue;
        for (int b = 0; b + n <= q->cycles; b += n) {
            double m = 0.0, s2 = 0.0;
            for (int c = b; c < b + n; ++c) m += q->val[3 * ((size_t)c * q->cells + i) + k];
            m /= n;
            for (int c = b; c < b + n; ++c) {
                double d = q->val[3 * ((size_t)c * q->cells + i) + k] - m;
                s2 += d * d;
            }
            sum += sqrt(s2 / (n - 1) / n) / c4;
            cnt++;
        }
    }
    return cnt ? sum / cnt : NAN;
}

/* rms difference of two Lacey curves (both indices, every cycle) */
static double curve_rms(const double *a, const double *b, long cycles)
{
    double s = 0.0;
    for (long i = 0; i < 2 * (cycles + 1); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s / (2.0 * (cycles + 1)));
}

/* The model's cycle-averaged fields on a grid f times finer, averaged onto
 * the particles' cells (phi by area, v by mass), against them: the
 * mass-weighted relative L2 of v and the relative L2 of phi over the cells
 * the particles' bed fills (phi >= 0.3). */
static void model_vs_particles(const gf_fields *model, const gf_fields *part, int f, double *err_v, double *err_phi)
{
    gf_fields_dims P = gf_fields_get_dims(part), M = gf_fields_get_dims(model);
    double nv = 0.0, dv = 0.0, np = 0.0, dp = 0.0;
    for (int iy = 0; iy < P.ny; ++iy)
        for (int ix = 0; ix < P.nx; ++ix) {
            gf_fields_cell_values pc;
            gf_fields_cell(part, -1, ix, iy, &pc);
            if (pc.phi < 0.3) continue;
            double phi = 0.0, mvx = 0.0, mvy = 0.0;
            int n = 0;
            for (int a = 0; a < f; ++a)
                for (int b = 0; b < f; ++b) {
                    int mx = ix * f + a, my = iy * f + b;
                    if (mx >= M.nx || my >= M.ny) continue;
                    gf_fields_cell_values mc;
                    gf_fields_cell(model, -1, mx, my, &mc);
                    phi += mc.phi; mvx += mc.phi * mc.vx; mvy += mc.phi * mc.vy;
                    n++;
                }
            if (!n) continue;
            double vx = phi > 0.0 ? mvx / phi : 0.0, vy = phi > 0.0 ? mvy / phi : 0.0;
            phi /= n;
            nv += pc.phi * ((vx - pc.vx) * (vx - pc.vx) + (vy - pc.vy) * (vy - pc.vy));
            dv += pc.phi * (pc.vx * pc.vx + pc.vy * pc.vy);
            np += (phi - pc.phi) * (phi - pc.phi);
            dp += pc.phi * pc.phi;
        }
    *err_v = dv > 0.0 ? sqrt(nv / dv) : NAN;
    *err_phi = dp > 0.0 ? sqrt(np / dp) : NAN;
}

/* the model of a particle scene: vshake-2000's calibrated [hydro] keys (the
 * same material) on the particle scene's container, filled with its disks */
static int model_of(const report *r, const scene_file *part, double cell, int cycles, scene_file *m, char *err,
                    size_t errlen)
{
    if (load_scene(r, "vshake-2000-hydro.ini", 1, m, err, errlen)) return -1;
    gf_fields_dims pd = gf_fields_dims_of(&part->s);
    m->s.count = part->s.count;
    m->s.width = part->s.width;
    m->s.period = part->s.period; m->s.gamma = part->s.gamma;
    m->s.frames_per_cycle = part->s.frames_per_cycle;
    m->s.settle_time = 7.0;
    m->s.cycles = cycles;
    m->s.cell = cell;
    const double dm = 0.5 * (part->s.diameter_min + part->s.diameter_max), spread = part->s.diameter_max - part->s.diameter_min;
    const double area = part->s.count * 0.25 * PI * (dm * dm + spread * spread / 12.0);
    m->hydro.domain_height = pd.ny * pd.cy;
    m->hydro.fill_height = area / (m->hydro.fill_phi * part->s.width);
    return 0;
}

/* The fields' statistical error of smoke-200 (sf, its driven run's cycles
 * in q, C of them on a grid of dims) against cycles of one run and against
 * independent realizations: rows, the figure "fields" and a note. */
static int fields_error_figure(report *r, const scene_file *sf, const cycle_rec *q, gf_fields_dims dims, int C,
                               char *err, size_t errlen)
{
    double ns[16], sp[16], sv[16], tt[16];
    labels L;
    memset(&L, 0, sizeof L);
    int k = 0;
    for (int n = 2; n <= C && k < 16; n *= 2, ++k) {
        ns[k] = n;
        sp[k] = mean_se(q, n, 0);
        sv[k] = 0.5 * (mean_se(q, n, 1) + mean_se(q, n, 2));
        tt[k] = q->t[n] - q->t[0];
        label_set(&L, k, "%d", n);
        char p[48];
        snprintf(p, sizeof p, "cycles=%d", n);
        report_add(r, "fields", "se_phi", p, n, sp[k], tt[k]);
        report_add(r, "fields", "se_velocity", p, n, sv[k], tt[k]);
    }
    const double slope = log(sp[k - 1] / sp[0]) / log(ns[k - 1] / ns[0]);
    /* realizations: independent seeds of the scene, one driven cycle each,
     * every one paying its own settling */
    const int RN = r->quick ? 8 : 16;
    cycle_rec rq;
    memset(&rq, 0, sizeof rq);
    rq.cells = q->cells; rq.nx = q->nx; rq.ny = q->ny; rq.cycles = RN;
    rq.val = calloc(3 * (size_t)q->cells * RN, sizeof(double));
    if (!rq.val) { snprintf(err, errlen, "report: out of memory"); return -1; }
    double rt[17];
    rt[0] = 0.0;
    const drive_opts oq = o1_quiet_make(r);
    for (int i = 0; i < RN; ++i) {
        scene_file one = *sf;
        one.s.seed = sf->s.seed + 1000u + (uint64_t)i;
        one.s.cycles = 1;
        fields_file f1;
        void *b1 = NULL;
        if (fields_file_new(&f1, &one, err, errlen)) { free(rq.val); return -1; }
        gf_dem *d1 = make_solver(&one, &b1);
        drive_result r1;
        gf_status s1 = d1 ? drive_solver(d1, &one.s, f1.f, &oq, &r1) : GF_ERR_ARG;
        if (s1 != GF_OK) {
            snprintf(err, errlen, "report: realization %d of smoke-200 failed (%s)", i, gf_status_str(s1));
            free(b1); fields_file_free(&f1); free(rq.val);
            return -1;
        }
        rt[i + 1] = rt[i] + r1.wall_s;
        for (int c = 0; c < q->cells; ++c) {
            gf_fields_cell_values fc;
            gf_fields_cell(f1.f, -1, c % q->nx, c / q->nx, &fc);
            double *v = rq.val + 3 * ((size_t)i * q->cells + c);
            v[0] = fc.phi; v[1] = fc.vx; v[2] = fc.vy;
        }
        free(b1);
        fields_file_free(&f1);
    }
    double rn[8], rp[8], rv[8], rtt[8];
    labels LR;
    memset(&LR, 0, sizeof LR);
    int kr = 0;
    for (int n = 2; n <= RN && kr < 8; n *= 2, ++kr) {
        rn[kr] = n;
        rp[kr] = mean_se(&rq, n, 0);
        rv[kr] = 0.5 * (mean_se(&rq, n, 1) + mean_se(&rq, n, 2));
        rtt[kr] = rt[n];
        label_set(&LR, kr, "%d", n);
        char p[48];
        snprintf(p, sizeof p, "realizations=%d", n);
        report_add(r, "fields", "se_phi_realizations", p, n, rp[kr], rtt[kr]);
        report_add(r, "fields", "se_velocity_realizations", p, n, rv[kr], rtt[kr]);
    }
    free(rq.val);
    const double rslope = log(rp[kr - 1] / rp[0]) / log(rn[kr - 1] / rn[0]);
    svg_series S[4] = {
        { "phi, N cycles of one run", COLOUR[0], NULL, tt, sp, L.p, k, 0 },
        { "v (vx, vy), N cycles of one run", COLOUR[1], NULL, tt, sv, L.p, k, 1 },
        { "phi, N realizations of 1 cycle", COLOUR[0], "5 3", rtt, rp, LR.p, kr, 2 },
        { "v, N realizations of 1 cycle", COLOUR[1], "5 3", rtt, rv, NULL, kr, 2 },
    };
    svg_plot P = { "fields: cycles and realizations of smoke-200 against the statistical error", "wall seconds",
                   "standard error per cell (phi; v in sqrt(g d))", NULL, 720, 480, 0, 1, 1, S, 4 };
    report_figure(r, "fields", &P,
        "smoke-200 (200 disks, Gamma 2) on %d x %d cells, %d phase frames. Solid: one run of %d driven cycles, "
        "every cycle's cycle-averaged phi and velocity per cell, and for every disjoint block of N cycles (N = 2, "
        "4, ...) the standard error of their mean (sample standard deviation, unbiased by c4(N), over sqrt(N)), "
        "averaged over the blocks and the bed's cells "
        "(mean phi >= 0.3); times are the driven cycles' (settling excluded). Dashed: N independent realizations "
        "(seeds), each settled and driven one cycle, their cycle averages treated alike; times include every "
        "realization's settling. Over cycles the error of phi falls as N^%.2f, from %.3g at N = 2 to %.3g at "
        "N = %d (v: %.3g to %.3g), %s; over realizations as N^%.2f (%.3g to %.3g at N = %d). The exponents come "
        "from few samples (one run, N up to %d), so they are good to about 0.1. Per cost, error x sqrt(seconds) "
        "(constant for independent samples): %.3g for the cycles of one run, %.3g for realizations, which pay "
        "their own settling (%.2f s for %d realizations, %.2f s for %d cycles).",
        dims.nx, dims.ny, dims.frames, C, slope, sp[0], sp[k - 1], (int)ns[k - 1], sv[0], sv[k - 1],
        fabs(slope + 0.5) < 0.1 ? "close to the N^-0.5 of independent samples"
                                : "not the N^-0.5 of independent samples: consecutive cycles are correlated",
        rslope, rp[0], rp[kr - 1], (int)rn[kr - 1], C, sp[k - 1] * sqrt(tt[k - 1]), rp[kr - 1] * sqrt(rtt[kr - 1]),
        rtt[kr - 1], (int)rn[kr - 1], tt[k - 1], (int)ns[k - 1]);
    report_note(r, "fields: standard error of phi %.3g after 2 cycles, %.3g after %d (slope %.2f); over "
                "realizations %.3g to %.3g (slope %.2f)", sp[0], sp[k - 1], (int)ns[k - 1], slope, rp[0],
                rp[kr - 1], rslope);
    return 0;
}

/* Mixing: tracers and step through the fields ff of smoke-200, each
 * against a reference run of the Lacey curves: rows, the figure "mixing"
 * and a note. */
static int mixing_error_figure(report *r, fields_file *ff, char *err, size_t errlen)
{
    mix_opts mo;
    mix_opts_default(&mo);
    mo.cycles = r->quick ? 12 : 30;
    const long R = r->quick ? 8000 : 32000;
    double *curve = malloc(sizeof(double) * 2 * (size_t)(mo.cycles + 1));
    double *ref = malloc(sizeof(double) * 2 * (size_t)(mo.cycles + 1));
    double *ref_fine = malloc(sizeof(double) * 2 * (size_t)(mo.cycles + 1));
    if (!curve || !ref || !ref_fine) { free(ref_fine); snprintf(err, errlen, "report: out of memory"); goto fail; }
    int s0 = 0;
    mo.tracers = R;
    double t0 = now_seconds();
    if (mix_curve(ff, &mo, ref, &s0, err, errlen)) { free(ref_fine); goto fail; }
    const double t_ref = now_seconds() - t0;
    mo.steps = 4L * s0;
    t0 = now_seconds();
    if (mix_curve(ff, &mo, ref_fine, NULL, err, errlen)) { free(ref_fine); goto fail; }
    const double t_fine = now_seconds() - t0;
    static const long NT[] = { 250, 500, 1000, 2000, 4000, 8000, 16000 };
    double xt[8], et[8], xs[8], es[8];
    long ntr[8];
    labels LT, LS;
    memset(&LT, 0, sizeof LT);
    memset(&LS, 0, sizeof LS);
    int kt = 0, ks = 0;
    mo.steps = 0;
    for (int i = 0; i < 7 && NT[i] < R; ++i) {
        if (r->quick && (i % 2)) continue;
        mo.tracers = NT[i];
        t0 = now_seconds();
        if (mix_curve(ff, &mo, curve, NULL, err, errlen)) { free(ref_fine); goto fail; }
        xt[kt] = now_seconds() - t0;
        et[kt] = curve_rms(curve, ref, mo.cycles);
        label_set(&LT, kt, "%ld", NT[i]);
        ntr[kt] = NT[i];
        char p[48];
        snprintf(p, sizeof p, "tracers=%ld", NT[i]);
        report_add(r, "mixing", "tracers", p, (double)NT[i], et[kt], xt[kt]);
        kt++;
    }
    static const double SF[] = { 0.125, 0.25, 0.5, 1.0, 2.0 };
    mo.tracers = R;
    for (int i = 0; i < 5; ++i) {
        mo.steps = (long)ceil(SF[i] * s0);
        if (mo.steps < 2) continue;
        t0 = now_seconds();
        if (mix_curve(ff, &mo, curve, NULL, err, errlen)) { free(ref_fine); goto fail; }
        xs[ks] = now_seconds() - t0;
        es[ks] = curve_rms(curve, ref_fine, mo.cycles);
        label_set(&LS, ks, "%ld/T", mo.steps);
        char p[48];
        snprintf(p, sizeof p, "steps=%ld", mo.steps);
        report_add(r, "mixing", "steps", p, (double)mo.steps, es[ks], xs[ks]);
        ks++;
    }
    const double e_ref = curve_rms(ref, ref_fine, mo.cycles);
    report_add(r, "mixing", "reference_step", "steps=default", s0, e_ref, t_ref);
    svg_series S[2] = {
        { "tracers (default step) vs the reference", COLOUR[0], NULL, xt, et, LT.p, kt, 0 },
        { "RK4 steps per period vs 4x default", COLOUR[1], NULL, xs, es, LS.p, ks, 1 },
    };
    char title[160];
    snprintf(title, sizeof title, "mixing: tracers and step against the Lacey curves (%ld cycles)", mo.cycles);
    svg_plot P = { title, "wall seconds", "rms error of the Lacey index", NULL, 700, 460, 0, 1, 1, S, 2 };
    report_figure(r, "mixing", &P,
        "Tracers through the phase-resolved flow of the smoke-200 fields above (granflow mix's defaults: no "
        "diffusivity, conservative interpolation, the projection on), %ld cycles; the error is the rms over "
        "cycles and both indices (left/right, top/bottom halves) of the Lacey index against a reference run. "
        "Tracers: N tracers at the default step (%d RK4 steps a period, from the flow's speed) against %ld tracers "
        "at that step (%.2f s); the error falls from %.3g (%ld tracers) to %.3g (%ld), sampling noise that goes "
        "as 1/sqrt(N). Steps: %ld tracers at 1/8 .. 2 times the default step count against 4 times it (%.2f s); "
        "the same seeds and no noise, so only the step differs: %.3g at %ld steps to %.3g at %ld. The default "
        "step is %.3g off the 4x run, far below the tracers' sampling error at any affordable count.",
        mo.cycles, s0, R, t_ref, et[0], NT[0], et[kt - 1], ntr[kt - 1],
        R, t_fine, es[0], (long)ceil(SF[0] * s0), es[ks - 1], (long)ceil(SF[4] * s0), e_ref);
    report_note(r, "mixing: Lacey rms error %.3g with %s tracers, %.3g with %s; step error at the default %d "
                "steps a period %.3g", et[0], LT.text[0], et[kt - 1], LT.text[kt - 1], s0, e_ref);
    free(ref_fine);
    free(curve); free(ref);
    return 0;
fail:
    free(curve); free(ref);
    return -1;
}

/* The continuum model of smoke-200 (sf) against its particle fields ff
 * (C cycles on a grid of dims), on grids 1, 2 and 4 times finer: rows, the
 * figure "hydro_particles", the stage's time since t_stage and a note. */
static int hydro_particles_figure(report *r, const scene_file *sf, const fields_file *ff, gf_fields_dims dims, int C,
                                  double t_stage, char *err, size_t errlen)
{
    static const int F[] = { 1, 2, 4 };
    const int SKIP = 1;   /* the first driven cycle is the start-up: the bed dilates */
    const int nf = r->quick ? 1 : 3;   /* quick: the particle grid only (the finer one costs a minute) */
    double xv[3], ev[3], ep[3];
    labels LV;
    memset(&LV, 0, sizeof LV);
    for (int i = 0; i < nf; ++i) {
        scene_file m;
        if (model_of(r, sf, sf->s.cell / F[i], 1, &m, err, errlen)) return -1;
        fields_file mf;
        hydro_run_result hr;
        if (hydro_run(&m, 1, SKIP, &mf, &hr, err, errlen)) { scene_free(&m); return -1; }
        if (hr.status != GF_OK) {
            snprintf(err, errlen, "report: the model of smoke-200 at %d x %d stopped (%s)", hr.nx, hr.nz,
                     gf_status_str(hr.status));
            fields_file_free(&mf); scene_free(&m);
            return -1;
        }
        model_vs_particles(mf.f, ff->f, F[i], &ev[i], &ep[i]);
        xv[i] = hr.wall_s;
        label_set(&LV, i, "%d x %d", hr.nx, hr.nz);
        char p[48];
        snprintf(p, sizeof p, "grid=%dx%d", hr.nx, hr.nz);
        report_add(r, "hydro", "model_vs_particles_v", p, hr.nx, ev[i], xv[i]);
        report_add(r, "hydro", "model_vs_particles_phi", p, hr.nx, ep[i], xv[i]);
        fields_file_free(&mf);
        scene_free(&m);
    }
    svg_series S[2] = {
        { "velocity (mass-weighted relative L2)", COLOUR[0], NULL, xv, ev, LV.p, nf, 0 },
        { "phi (relative L2)", COLOUR[1], NULL, xv, ep, LV.p, nf, 1 },
    };
    svg_plot P = { "hydro: the continuum model of smoke-200 against its particle fields", "wall seconds (model run)",
                   "relative L2 error of the cycle average", NULL, 700, 460, 0, 1, 1, S, 2 };
    report_figure(r, "hydro_particles", &P,
        "The continuum model with vshake-2000's calibrated material keys (tools/scenes/vshake-2000-hydro.ini: the same "
        "disks and contacts) on smoke-200's container, filled with its 200 disks at phi 0.8, settled 7 time units, "
        "driven one cycle unsampled (the start-up, in which the bed dilates: sampled, it doubles the error) and one "
        "sampled, on grids 1, 2%s times finer than the particle fields' %d x %d cells; its cycle average is "
        "averaged onto the particles' cells and compared over the bed (particle phi >= 0.3) with the %d-cycle "
        "particle fields above. The velocity's error, %.2g to %.2g, hardly moves with the grid: it is the "
        "model's (a continuum for a bed 10 disks deep, one cycle against the particles' %d), not the grid's; "
        "phi is within %.2g.",
        nf > 2 ? " and 4" : "", dims.nx, dims.ny, C, ev[0], ev[nf - 1], C, ep[nf - 1]);
    r->stage_s[2] += now_seconds() - t_stage;
    report_note(r, "hydro vs particles (smoke-200): velocity L2 %.2g, phi L2 %.2g on the finest model grid", ev[nf - 1],
                ep[nf - 1]);
    return 0;
}

int report_fields_mixing(report *r, char *err, size_t errlen)
{
    scene_file sf;
    if (load_scene(r, "smoke-200.ini", 0, &sf, err, errlen)) return -1;
    const int C = r->quick ? 8 : 32;
    sf.s.cycles = C;
    fields_file ff;
    cycle_rec q;
    memset(&q, 0, sizeof q);
    int rc = -1;
    void *buf = NULL;
    if (fields_file_new(&ff, &sf, err, errlen)) { scene_free(&sf); return -1; }
    if (fields_file_new(&q.scratch, &sf, err, errlen)) { fields_file_free(&ff); scene_free(&sf); return -1; }
    gf_fields_dims dims = gf_fields_get_dims(ff.f);
    q.cum = ff.f; q.nsums = dims.nsums; q.nx = dims.nx; q.ny = dims.ny; q.cells = dims.nx * dims.ny; q.cycles = C;
    q.prev = calloc(q.nsums, sizeof(int64_t));
    q.val = calloc(3 * (size_t)q.cells * C, sizeof(double));
    q.t = calloc((size_t)C + 1, sizeof(double));
    if (!q.prev || !q.val || !q.t) { snprintf(err, errlen, "report: out of memory"); goto done; }
    double t_stage = now_seconds();
    gf_dem *d = make_solver(&sf, &buf);
    if (!d) { snprintf(err, errlen, "report: cannot set up smoke-200"); goto done; }
    drive_opts o;
    memset(&o, 0, sizeof o);
    o.threads = r->threads; o.quiet = 1; o.on_cycle = on_cycle_rec; o.ctx = &q;
    drive_result dr;
    gf_status st = drive_solver(d, &sf.s, ff.f, &o, &dr);
    if (st != GF_OK) { snprintf(err, errlen, "report: smoke-200 stopped (%s)", gf_status_str(st)); goto done; }
    if (fields_error_figure(r, &sf, &q, dims, C, err, errlen)) goto done;
    r->stage_s[1] += now_seconds() - t_stage;   /* the page's sections: fields, hydro, mixing */
    t_stage = now_seconds();
    /* mixing: tracers and step through these fields */
    if (mixing_error_figure(r, &ff, err, errlen)) goto done;
    r->stage_s[3] += now_seconds() - t_stage;
    t_stage = now_seconds();
    /* the model of smoke-200 against its particle fields */
    if (hydro_particles_figure(r, &sf, &ff, dims, C, t_stage, err, errlen)) goto done;
    rc = 0;
done:
    free(buf); free(q.prev); free(q.val); free(q.t);
    fields_file_free(&q.scratch);
    fields_file_free(&ff);
    scene_free(&sf);
    return rc;
}

/* ---- hydro against exact solutions -------------------------------------- */

typedef struct hcase { double err, seconds; long substeps; gf_status st; } hcase;

static gf_hydro *hydro_new(const gf_hydro_config *c, void **buf)
{
    size_t n = gf_hydro_bytes(c);
    gf_hydro *h = NULL;
    *buf = n ? malloc(n) : NULL;
    if (!*buf || gf_hydro_init(&h, c, *buf, n) != GF_OK) { free(*buf); *buf = NULL; return NULL; }
    return h;
}

/* The closed column of tests/test_hydro.c on nz cells, from a uniform start
 * damped to rest: the largest relative error of rho against the exact
 * profile of the same mass. */
static hcase column_case(int nz, gf_hydro_scheme scheme)
{
    hcase r = { NAN, 0, 0, GF_OK };
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = nz; c.width = 20.0; c.height = 6.0;
    c.p0 = 1.0; c.rho_c = 1.0; c.c = 0.1; c.eta0 = 0.3; c.zeta0 = 0.3; c.rho_s = 1.0; c.g = 1.0;
    c.wall[GF_HYDRO_LEFT] = c.wall[GF_HYDRO_RIGHT] = GF_HYDRO_FREESLIP;
    c.lid = 1;
    c.viscous_scheme = scheme;
    void *buf;
    gf_hydro *h = hydro_new(&c, &buf);
    if (!h) { r.st = GF_ERR_ARG; return r; }
    float *rho = malloc(sizeof(float) * 2 * nz);
    for (int j = 0; j < 2 * nz; ++j) rho[j] = 0.5f;
    gf_hydro_set_density(h, rho);
    free(rho);
    const double t0 = now_seconds();
    double v = 1.0;
    for (int n = 0; n < 400 && (n < 10 || v > 1e-7) && r.st == GF_OK; ++n) {
        r.st = gf_hydro_advance(h, 1.0, 100000000);
        v = hydro_max_face_speed(h);
    }
    r.seconds = now_seconds() - t0;
    gf_hydro_view w = gf_hydro_get_view(h);
    double U = 0.0;
    for (int k = 0; k < nz; ++k) U += w.rho[k * w.stride] / c.rho_c * w.dz;
    const double K = c.rho_s * c.g * c.rho_c / c.p0, u0 = hs_u0(U, K, c.height);
    double worst = 0.0;
    for (int k = 0; k < nz; ++k) {
        double exact = hs_rho((k + 0.5) * w.dz, u0, K, c.rho_c);
        worst = fmax(worst, fabs(w.rho[k * w.stride] / exact - 1.0));
    }
    r.err = worst;
    r.substeps = gf_hydro_get_stats(h).steps;
    free(buf);
    return r;
}

/* The channel of tests/test_hydro.c on nz cells, advanced to t = 1 (steady):
 * the largest error of vx over the peak speed. */
static hcase channel_case(int nz, gf_hydro_scheme scheme)
{
    hcase r = { NAN, 0, 0, GF_OK };
    const channel_ref q = { 0.3, 0.55, 1.0, 0.5, 1.0, 1.0 };
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = nz; c.width = 2.0; c.height = q.H;
    c.periodic_x = 1; c.lid = 1;
    c.p0 = 0.0; c.g = 0.0; c.g_x = 1.0; c.rho_s = 1.0;
    c.rho_c = q.rho_c; c.c = q.c; c.eta0 = q.eta0; c.zeta0 = 0.2;
    c.viscous_scheme = scheme;
    void *buf;
    gf_hydro *h = hydro_new(&c, &buf);
    if (!h) { r.st = GF_ERR_ARG; return r; }
    float *rho = malloc(sizeof(float) * 2 * nz);
    for (int k = 0; k < nz; ++k) rho[2 * k] = rho[2 * k + 1] = (float)channel_rho(&q, (k + 0.5) * q.H / nz);
    gf_hydro_set_density(h, rho);
    free(rho);
    const double t0 = now_seconds();
    r.st = gf_hydro_advance(h, 1.0, 100000000);
    r.seconds = now_seconds() - t0;
    const double G = c.rho_s * c.g_x, tau0 = channel_tau0(&q, G);
    gf_hydro_view w = gf_hydro_get_view(h);
    double peak = 0.0, worst = 0.0;
    for (int k = 0; k < nz; ++k) {
        double exact = channel_vx(&q, G, tau0, (k + 0.5) * w.dz);
        peak = fmax(peak, fabs(exact));
        worst = fmax(worst, fabs(w.vx_face[k * w.stride] - exact));
    }
    r.err = worst / peak;
    r.substeps = gf_hydro_get_stats(h).steps;
    free(buf);
    return r;
}

int report_hydro(report *r, char *err, size_t errlen)
{
    static const int NZ[] = { 16, 32, 64, 128 };
    const int ng = r->quick ? 3 : 4;
    double x[4][4], e[4][4];
    labels L[4];
    memset(L, 0, sizeof L);
    static const char *const name[4] = { "column_plain", "column_rkl2", "channel_plain", "channel_rkl2" };
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < ng; ++i) {
            gf_hydro_scheme sc = (j % 2) ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
            hcase h = j < 2 ? column_case(NZ[i], sc) : channel_case(NZ[i], sc);
            if (h.st != GF_OK) {
                snprintf(err, errlen, "report: hydro %s on %d cells stopped (%s)", name[j], NZ[i], gf_status_str(h.st));
                return -1;
            }
            x[j][i] = h.seconds; e[j][i] = h.err;
            label_set(&L[j], i, "%d", NZ[i]);
            char p[48];
            snprintf(p, sizeof p, "nz=%d", NZ[i]);
            report_add(r, "hydro", name[j], p, NZ[i], h.err, h.seconds);
        }
    svg_series S[4] = {
        { "hydrostatic column, plain", COLOUR[0], NULL, x[0], e[0], L[0].p, ng, 0 },
        { "hydrostatic column, RKL2", COLOUR[0], "5 3", x[1], e[1], NULL, ng, 1 },
        { "channel flow, plain", COLOUR[1], NULL, x[2], e[2], L[2].p, ng, 0 },
        { "channel flow, RKL2", COLOUR[1], "5 3", x[3], e[3], NULL, ng, 1 },
    };
    svg_plot P = { "hydro: grids of 16 to 128 cells against the exact solutions", "wall seconds", "relative error",
                   NULL, 700, 460, 0, 1, 1, S, 4 };
    report_figure(r, "hydro", &P,
        "The two exact steady states of tests/test_hydro.c (formulas in tools/drivers/hydro_ref.h) on %d to %d cells: a "
        "closed column of height 6 settling from uniform phi 0.5 to the implicit hydrostatic profile of "
        "p = p0/(1 - rho/rho_c) (largest relative error of rho; run until the speed is below 1e-7), and the channel "
        "between no-slip walls driven by a body force with eta varying 14-fold across (largest error of vx over the "
        "peak, at t = 1). Both are second order in the cell size: column %.2g -> %.2g, channel %.2g -> %.2g (RKL2). "
        "The plain explicit scheme's cost grows as nz^3 (the viscous limit goes as dz^2); RKL2 reaches the same error "
        "(channel at %d cells: %.2g, plain %.2g) in %.3g s instead of %.3g s.%s",
        NZ[0], NZ[ng - 1], e[0][0], e[0][ng - 1], e[3][0], e[3][ng - 1], NZ[ng - 1], e[3][ng - 1], e[2][ng - 1],
        x[3][ng - 1], x[2][ng - 1],
        e[2][ng - 1] > 1.5 * e[3][ng - 1]
            ? " The plain channel's error rises again on the finest grid, where it takes millions of sub-steps in "
              "single precision; RKL2 on the same grid and time does not, so the likely cause is the rounding of that "
              "many small float updates, not the grid (not checked further here)."
            : "");
    report_note(r, "hydro: channel error at %d cells %.2g with RKL2 in %.3g s, %.2g plain in %.3g s; column %.2g",
                NZ[ng - 1], e[3][ng - 1], x[3][ng - 1], e[2][ng - 1], x[2][ng - 1], e[0][ng - 1]);
    return 0;
}

/* ---- the online estimate -------------------------------------------------- */

/* first cycle with the top/bottom Lacey index >= 0.9, -1: none */
static int cycles_to(const double *curve, long cycles, int which)
{
    for (long c = 0; c <= cycles; ++c)
        if (curve[2 * c + which] >= 0.9) return (int)c;
    return -1;
}

int report_online(report *r, char *err, size_t errlen)
{
    static const int NX[] = { 5, 10, 25, 50 };
    const int ng = r->quick ? 3 : 4;
    const long tracers = r->quick ? 2000 : 4000;
    mix_opts mo;
    mix_opts_default(&mo);
    mo.cycles = 200;
    mo.tracers = tracers;
    mo.diffusivity = 0.0244;   /* the Enskog mean of vshake-2000's particles (bench/results/mixing/hydro_D.txt) */
    double *curve = malloc(sizeof(double) * 2 * (size_t)(mo.cycles + 1));
    if (!curve) { snprintf(err, errlen, "report: out of memory"); return -1; }
    double tt[4], cyc[4], per_tick[4], tf[4], cf[4];
    int nzs[4];
    const long FEW = 500;
    for (int i = 0; i < ng; ++i) {
        scene_file sf;
        if (load_scene(r, "vshake-2000-hydro.ini", 1, &sf, err, errlen)) { free(curve); return -1; }
        sf.s.cell = sf.s.width / NX[i];
        sf.s.cycles = 1;
        fields_file ff;
        hydro_run_result hr;
        if (hydro_run(&sf, 1, 0, &ff, &hr, err, errlen)) { scene_free(&sf); free(curve); return -1; }
        if (hr.status != GF_OK) {
            snprintf(err, errlen, "report: the vshake-2000 model at %d x %d stopped (%s)", hr.nx, hr.nz,
                     gf_status_str(hr.status));
            fields_file_free(&ff); scene_free(&sf); free(curve);
            return -1;
        }
        double t0 = now_seconds();
        int rc = mix_curve(&ff, &mo, curve, NULL, err, errlen);
        double tmix = now_seconds() - t0;
        int c = cycles_to(curve, mo.cycles, 1);
        cyc[i] = c < 0 ? (double)mo.cycles + 1 : c;
        /* the same with few tracers: a cheaper, noisier prediction */
        mix_opts few = mo;
        few.tracers = FEW;
        t0 = now_seconds();
        if (!rc) rc = mix_curve(&ff, &few, curve, NULL, err, errlen);
        tf[i] = hr.model_s + now_seconds() - t0;
        c = cycles_to(curve, mo.cycles, 1);
        cf[i] = c < 0 ? (double)mo.cycles + 1 : c;
        fields_file_free(&ff);
        scene_free(&sf);
        if (rc) { free(curve); return -1; }
        tt[i] = hr.model_s + tmix;
        per_tick[i] = hr.model_s / (double)hr.ticks;
        nzs[i] = hr.nz;
    }
    /* the truth: the grains' own mixing of vshake-2000 (Gamma 2, T 7) from
     * bottom/top, three particle runs of 120 cycles (seeds 1001-1003) that
     * reach Lacey 0.9 at 108, 83 and 103 cycles
     * (bench/results/mixing_validation/validation-vshake-120.md) */
    static const double GRAINS[3] = { 108.0, 83.0, 103.0 };
    const double gm = (GRAINS[0] + GRAINS[1] + GRAINS[2]) / 3.0;
    const double gspread = fmax(fabs(GRAINS[0] / gm - 1.0), fmax(fabs(GRAINS[1] / gm - 1.0), fabs(GRAINS[2] / gm - 1.0)));
    double ex[4], ef[4];
    labels L;
    memset(&L, 0, sizeof L);
    for (int i = 0; i < ng; ++i) {
        ex[i] = fabs(cyc[i] / gm - 1.0);
        label_set(&L, i, "%d x %d: %.0f", NX[i], nzs[i], cyc[i]);
        char p[48];
        snprintf(p, sizeof p, "grid=%dx%d", NX[i], nzs[i]);
        report_add(r, "online", "mixing_time_vs_grains", p, NX[i], ex[i], tt[i]);
        report_add(r, "online", "mixing_time_vs_finest", p, NX[i], fabs(cyc[i] / cyc[ng - 1] - 1.0), tt[i]);
        report_add(r, "online", "model_tick", p, NX[i], ex[i], per_tick[i]);
        ef[i] = fabs(cf[i] / gm - 1.0);
        report_add(r, "online", "mixing_time_500_tracers", p, NX[i], ef[i], tf[i]);
    }
    char lab[64];
    snprintf(lab, sizeof lab, "model's period + %ld tracers' prediction", tracers);
    labels LF;
    memset(&LF, 0, sizeof LF);
    for (int i = 0; i < ng; ++i) label_set(&LF, i, "%d x %d: %.0f", NX[i], nzs[i], cf[i]);
    double xs[2] = { tf[0] < tt[0] ? tf[0] : tt[0], tt[ng - 1] }, ys[2] = { gspread, gspread };
    svg_series S[3] = {
        { lab, COLOUR[0], NULL, tt, ex, L.p, ng, 0 },
        { "model's period + 500 tracers' prediction", COLOUR[1], NULL, tf, ef, LF.p, ng, 1 },
        { "the grains' own spread over three seeds", COLOUR[5], "4 3", xs, ys, NULL, 2, 2 },
    };
    svg_plot P = { "online: seconds per estimate against its error from the grains' mixing time",
                   "wall seconds per estimate (one control tick)", "relative error of cycles to Lacey 0.9 (vs the grains)",
                   "10 Hz: 100 ms", 720, 460, 0.1, 1, 1, S, 3 };
    report_figure(r, "online", &P,
        "The calibrated model of vshake-2000 (tools/scenes/vshake-2000-hydro.ini, RKL2) on grids %d to %d cells across, "
        "settled, one driven period (ticks of period/500), then tracers (uniform D = 0.0244, the particles' Enskog "
        "mean) through that period's phase-resolved flow until the top/bottom Lacey index reaches 0.9; the error is "
        "the relative difference of that cycle count from the grains' own: three particle runs of vshake-2000 of "
        "120 cycles reach it at %.0f, %.0f and %.0f cycles (mean %.0f; bench/results/mixing_validation), a spread of "
        "%.2g (dashed). Labels: grid and cycles. The finest grid, %d across, gives %.0f cycles. One estimate (a "
        "period of the model plus the prediction) costs %.3g s on %d across with %ld tracers, %.3g s with %ld, and "
        "%.3g s on the finest; the model alone %.3g ms per tick of period/500 on %d across. The budget of a 10 Hz "
        "controller (100 ms a tick) %s.",
        NX[0], NX[ng - 1], GRAINS[0], GRAINS[1], GRAINS[2], gm, gspread, NX[ng - 1], cyc[ng - 1], tt[0], NX[0],
        tracers, tf[0], FEW, tt[ng - 1], 1e3 * per_tick[0], NX[0],
        tf[0] < 0.1 ? "holds the coarsest grid with few tracers, at the error shown: a finer estimate has to be "
        "spread over several ticks or refreshed less often"
                    : "holds no estimate of this kind: it has to be spread over several ticks or refreshed less often");
    report_note(r, "online: cycles to Lacey 0.9 = %.0f on the %d-across model (%.3g s per estimate, error %.2g against "
                "the grains' %.0f), %.0f on %d across (%.3g s, error %.2g)", cyc[ng - 1], NX[ng - 1], tt[ng - 1],
                ex[ng - 1], gm, cyc[0], NX[0], tt[0], ex[0]);
    free(curve);
    return 0;
}

/* ---- stability maps ------------------------------------------------------- */

/* contacts f times stiffer than smoke-200's, dashpots by sqrt(f): e stays */
static void stiffen(gf_scene *s, const gf_scene *base, double f)
{
    s->kn = base->kn * f; s->gamma_n = base->gamma_n * sqrt(f);
    s->kt = base->kt * f; s->gamma_t = base->gamma_t * sqrt(f);
}

/* 1 when the bed stays in control for `steps` steps at dt */
static int dem_stable(const gf_scene *s, double dt, const float *const a[6], long steps)
{
    gf_scene u = *s;
    u.dt = dt;
    u.allow_unstable_dt = 1;
    size_t n = gf_dem_bytes(&u);
    void *buf = malloc(n);
    gf_dem *d = NULL;
    int ok = 0;
    if (buf && gf_dem_init(&d, &u, buf, n) == GF_OK &&
        gf_dem_set_particles(d, &(gf_dem_particles_desc){ .n = u.count, .x = a[0], .y = a[1], .vx = a[2], .vy = a[3],
                .w = a[4], .d = a[5], .max_overlap = 0.5f }, NULL) == GF_OK) {
        gf_status st = GF_OK;
        for (long k = 0; k < steps && st == GF_OK; k += 100) st = gf_dem_step(d, 100);
        ok = st == GF_OK;
    }
    free(buf);
    return ok;
}

/* 1 when the plain hydro stepper keeps a uniform state at phi = frac rho_c,
 * its face velocities perturbed by noise of 1e-4, bounded (below 1e4 times
 * the start's speed, finite) for `steps` sub-steps at cfl times its limit */
static int hydro_stable(const gf_hydro_config *base, double frac, double cfl, long steps)
{
    gf_hydro_config c = *base;
    c.cfl = cfl;
    c.allow_unstable = cfl > 1.0;
    void *buf;
    gf_hydro *h = hydro_new(&c, &buf);
    if (!h) return 0;
    const int nx = c.nx, nz = c.nz;
    float *rho = malloc(sizeof(float) * nx * nz), *vx = malloc(sizeof(float) * (nx + 1) * nz),
          *vz = malloc(sizeof(float) * nx * (nz + 1));
    int ok = 0;
    if (rho && vx && vz) {
        uint64_t z = 0x9e3779b97f4a7c15ull;
        for (int j = 0; j < nx * nz; ++j) rho[j] = (float)(frac * c.rho_c);
        for (int j = 0; j < (nx + 1) * nz; ++j) { z = z * 6364136223846793005ull + 1442695040888963407ull; vx[j] = (float)(1e-4 * ((double)(z >> 11) / 9007199254740992.0 - 0.5)); }
        for (int j = 0; j < nx * (nz + 1); ++j) { z = z * 6364136223846793005ull + 1442695040888963407ull; vz[j] = (float)(1e-4 * ((double)(z >> 11) / 9007199254740992.0 - 0.5)); }
        gf_hydro_set_density(h, rho);
        gf_hydro_set_velocity(h, vx, vz);
        const double v0 = hydro_max_face_speed(h);
        ok = 1;
        for (long k = 0; k < steps && ok; ++k) {
            double dt = gf_hydro_dt_limit(h, NULL, NULL, NULL);
            if (gf_hydro_advance(h, dt, 4) != GF_OK) ok = 0;
            else if (!(hydro_max_face_speed(h) < 1e4 * v0)) ok = 0;
        }
    }
    free(rho); free(vx); free(vz); free(buf);
    return ok;
}

/* the stepper's own limit at cfl 1 and its viscous part */
static double hydro_limit(const gf_hydro_config *base, double frac, double *viscous, double *acoustic)
{
    gf_hydro_config c = *base;
    c.cfl = 1.0;
    void *buf;
    gf_hydro *h = hydro_new(&c, &buf);
    if (!h) return NAN;
    float *rho = malloc(sizeof(float) * c.nx * c.nz);
    for (int j = 0; rho && j < c.nx * c.nz; ++j) rho[j] = (float)(frac * c.rho_c);
    if (rho) gf_hydro_set_density(h, rho);
    double vis = NAN, ac = NAN, lim = gf_hydro_dt_limit(h, NULL, &ac, &vis);
    free(rho); free(buf);
    *viscous = vis;
    *acoustic = ac;
    return lim;
}

/* largest cfl in [lo, hi] (log bisection) for which stable(x) holds */
typedef int (*stable_fn)(const void *ctx, double x);

static double bisect(stable_fn ok, const void *ctx, double lo, double hi, int iters)
{
    if (!ok(ctx, lo)) return lo;
    if (ok(ctx, hi)) return hi;
    for (int i = 0; i < iters; ++i) {
        double mid = sqrt(lo * hi);
        if (ok(ctx, mid)) lo = mid; else hi = mid;
    }
    return sqrt(lo * hi);
}

typedef struct dem_ctx { const gf_scene *s; const float *const *a; long steps; double unit; } dem_ctx;
static int dem_ok(const void *ctx, double x)
{
    const dem_ctx *q = ctx;
    return dem_stable(q->s, x * q->unit, q->a, q->steps);
}

typedef struct hyd_ctx { const gf_hydro_config *c; double frac; long steps; } hyd_ctx;
static int hyd_ok(const void *ctx, double x)
{
    const hyd_ctx *q = ctx;
    return hydro_stable(q->c, q->frac, x, q->steps);
}

int report_stability(report *r, char *err, size_t errlen)
{
    /* the particles: smoke-200's bed settled 8 time units, no drive */
    gf_scene s = gf_scene_defaults();
    s.drive = GF_SCENE_DRIVE_NONE; s.settle_time = 0.0;
    size_t nb = gf_dem_bytes(&s);
    void *buf = malloc(nb);
    gf_dem *d = NULL;
    if (!buf || gf_dem_init(&d, &s, buf, nb) != GF_OK || gf_dem_place_lattice(d) != GF_OK ||
        gf_dem_step(d, (long)(8.0 / s.dt)) != GF_OK) {
        free(buf);
        snprintf(err, errlen, "report: the settled bed for the stability map failed");
        return -1;
    }
    const int N = s.count;
    float *arr = malloc(sizeof(float) * 6 * (size_t)N);
    if (!arr) { free(buf); snprintf(err, errlen, "report: out of memory"); return -1; }
    gf_dem_view v = gf_dem_get_view(d);
    for (int p = 0; p < N; ++p) {
        int k = v.slot[p];
        arr[p] = v.x[k]; arr[N + p] = v.y[k]; arr[2 * N + p] = v.vx[k]; arr[3 * N + p] = v.vy[k];
        arr[4 * N + p] = gf_dem_view_w(&v, k); arr[5 * N + p] = 2.0f * gf_dem_view_r(&v, k);
    }
    free(buf);
    const float *const a[6] = { arr, arr + N, arr + 2 * N, arr + 3 * N, arr + 4 * N, arr + 5 * N };
    static const double FQ[] = { 0.1, 1.0, 10.0 }, FF[] = { 0.01, 0.1, 1.0, 10.0, 100.0 };
    const double *fs = r->quick ? FQ : FF;
    const int nf = r->quick ? 3 : 5;
    double kn[5], meas[5], lim[5], spring[5], tsec[5];
    const double mmin = s.areal_density * PI * 0.25 * s.diameter_min * s.diameter_min;
    for (int i = 0; i < nf; ++i) {
        gf_scene u = s;
        stiffen(&u, &s, fs[i]);
        const double w0 = sqrt(u.kn / (0.5 * mmin));
        dem_ctx q = { &u, a, r->quick ? 1000 : 2000, 2.0 / w0 };
        double t0 = now_seconds();
        double x = bisect(dem_ok, &q, 0.05, 1.5, r->quick ? 6 : 8);
        tsec[i] = now_seconds() - t0;
        kn[i] = u.kn; meas[i] = x * q.unit; lim[i] = gf_dem_dt_limit(&u); spring[i] = q.unit;
        char p[48];
        snprintf(p, sizeof p, "kn=%.3g", u.kn);
        report_add(r, "stability", "dem_largest_stable_dt", p, u.kn, meas[i], tsec[i]);
        report_add(r, "stability", "dem_dt_limit", p, u.kn, lim[i], 0.0);
    }
    free(arr);
    svg_series SD[3] = {
        { "largest stable dt, measured (bisection)", COLOUR[0], NULL, kn, meas, NULL, nf, 0 },
        { "gf_dem_dt_limit: t_0/10", COLOUR[1], "5 3", kn, lim, NULL, nf, 1 },
        { "one spring under Verlet: 2/omega_0", COLOUR[5], "2 3", kn, spring, NULL, nf, -1 },
    };
    svg_plot PD = { "stability: the particle solver's largest stable step against kn", "kn (gamma_n scaled as sqrt(kn))",
                    "time step", NULL, 700, 460, 0, 1, 1, SD, 3 };
    report_figure(r, "stability_dem", &PD,
        "smoke-200's bed settled for 8 time units, then stepped %ld steps with contacts f = %g .. %g times as stiff "
        "(dashpots by sqrt(f), so e stays 0.80) and run.allow_unstable_dt set: the largest dt at which the library "
        "does not report a blow-up (GF_ERR_UNSTABLE, an overlap past diameter_min/4), by bisection in dt. It sits at "
        "%.2f to %.2f times 2/omega_0 of the lightest pair, %.2f to %.2f times gf_dem_dt_limit: the limit's margin. "
        "All three go as kn^-1/2.", r->quick ? 1000L : 2000L, fs[0], fs[nf - 1], meas[0] / spring[0],
        meas[nf - 1] / spring[nf - 1], meas[0] / lim[0], meas[nf - 1] / lim[nf - 1]);

    /* the hydro stepper: plain scheme, a closed 16 x 16 box at rest, no gravity */
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = c.nz = 16; c.width = c.height = 16.0; c.lid = 1; c.g = 0.0;
    static const double CC[] = { 0.05, 0.1, 0.2, 0.5, 1.0 }, RR[] = { 0.5, 0.7, 0.8, 0.9, 0.95 };
    double xc[5], mc[5], lc[5], vc[5], ac[5], xr[5], mr[5], lr[5], vr[5], ar[5];
    const long hsteps = r->quick ? 300 : 600;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 5; ++i) {
            gf_hydro_config u = c;
            double frac = 0.8;
            if (j == 0) u.c = CC[i]; else frac = RR[i];
            hyd_ctx q = { &u, frac, hsteps };
            double t0 = now_seconds();
            double x = bisect(hyd_ok, &q, 0.5, GF_HYDRO_CFL_UNSTABLE_MAX, r->quick ? 6 : 8);
            double ts = now_seconds() - t0, vis = NAN, aco = NAN;
            double l = hydro_limit(&u, frac, &vis, &aco);
            char p[48];
            if (j == 0) {
                xc[i] = CC[i]; mc[i] = x * l; lc[i] = l; vc[i] = vis; ac[i] = aco;
                snprintf(p, sizeof p, "c=%g", CC[i]);
            } else {
                xr[i] = 1.0 / (1.0 - RR[i]); mr[i] = x * l; lr[i] = l; vr[i] = vis; ar[i] = aco;
                snprintf(p, sizeof p, "rho/rho_c=%g", RR[i]);
            }
            report_add(r, "stability", "hydro_largest_stable_dt", p, j ? RR[i] : CC[i], x * l, ts);
            report_add(r, "stability", "hydro_dt_limit", p, j ? RR[i] : CC[i], l, 0.0);
        }
    svg_series SC[4] = {
        { "largest stable dt, measured", COLOUR[0], NULL, xc, mc, NULL, 5, 0 },
        { "the stepper's limit (cfl 1)", COLOUR[1], "5 3", xc, lc, NULL, 5, 1 },
        { "its viscous part 2/lambda_visc", COLOUR[5], "2 3", xc, vc, NULL, 5, -1 },
        { "its acoustic part", COLOUR[2], "2 3", xc, ac, NULL, 5, -1 },
    };
    svg_plot PC = { "stability: the plain hydro step against c (rho/rho_c = 0.8)", "c", "time step", NULL, 700, 460, 0, 1,
                    1, SC, 4 };
    report_figure(r, "stability_hydro_c", &PC,
        "The plain explicit hydro stepper on a closed 16 x 16 box of uniform phi = 0.8 rho_c, face velocities "
        "perturbed by 1e-4, no gravity (vshake-like p0 1, rho_c 0.85, eta0 0.1), %ld sub-steps at cfl times its "
        "own limit, cfl > 1 allowed by gf_hydro_config.allow_unstable; stable = the speed stays finite and below "
        "1e4 times its start. Bisection in cfl. Below c = 0.2 the acoustic bound (p = p0/(1 - rho/rho_c)) binds, "
        "above it eta = eta0 exp(c/(1 - rho/rho_c)) and the viscous one: measured %.2f to %.2f times the limit.", hsteps, mc[0] / lc[0], mc[4] / lc[4]);
    svg_series SR[4] = {
        { "largest stable dt, measured", COLOUR[0], NULL, xr, mr, NULL, 5, 0 },
        { "the stepper's limit (cfl 1)", COLOUR[1], "5 3", xr, lr, NULL, 5, 1 },
        { "its viscous part 2/lambda_visc", COLOUR[5], "2 3", xr, vr, NULL, 5, -1 },
        { "its acoustic part", COLOUR[2], "2 3", xr, ar, NULL, 5, -1 },
    };
    svg_plot PR = { "stability: the plain hydro step against rho/rho_c (c = 0.15)", "1 / (1 - rho/rho_c)", "time step",
                    NULL, 700, 460, 0, 1, 1, SR, 4 };
    report_figure(r, "stability_hydro_rho", &PR,
        "The same box at c = 0.15 and rho/rho_c = 0.5 .. 0.95 (x: 1/(1 - rho/rho_c), the argument of the "
        "exponential and the pressure's divergence). Measured %.2f to %.2f times the limit: the stepper's bound "
        "(Gershgorin bounds of the viscous and acoustic operators) is safe, by about that factor.",
        mr[0] / lr[0], mr[4] / lr[4]);
    report_note(r, "stability: particles stable up to %.2f-%.2f x gf_dem_dt_limit; hydro (plain) up to %.2f-%.2f x its "
                "limit", meas[0] / lim[0], meas[nf - 1] / lim[nf - 1], fmin(mc[0] / lc[0], mr[0] / lr[0]),
                fmax(mc[4] / lc[4], mr[4] / lr[4]));
    return 0;
}
