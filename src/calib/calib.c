/*
 * The constitutive laws of the continuum model from a particle run's
 * fields (include/granflow/calib.h gives the method). Every array is placed
 * in the caller's buffer by the same layout code that sizes it (plan), each
 * with the capacity the loops below can fill at most, so a push never
 * overflows and nothing is allocated.
 *
 * Capacities, for nfr frames fitted (1 for the cycle average), nx x ny cells
 * and F frames in all:
 *   P (rho, ln P)               nfr (nx - 2) (ny - 2)   interior cells
 *   V (rho, rate), (-s_xz, 0)   2 nfr (nx - 2) (ny - 2) a pair per interior cell
 *   |rate|                      nfr (nx - 2) (ny - 2)
 *   W (rho, |tau|), (grad, 0)   2 nfr 2 ny              a pair per side-wall cell
 *   eta0_i, |tau|, eta grad     nfr 2 ny each
 *   S (v_rel, tau)              F 2 ny                  the slip pass reads every frame
 * The viscosity points E take P's arrays once the pressure fit is done
 * (E holds at most one point per pair of V, so at most P's capacity).
 */
#include <math.h>
#include <string.h>
#include "granflow/calib.h"
#include "granflow/fit.h"
#include "core/arena.h"

typedef struct calib_pts { long n; double *x, *y; } calib_pts;

/* capacities are planned (see the top), so there is no check here */
static void push(calib_pts *p, double x, double y)
{
    p->x[p->n] = x;
    p->y[p->n] = y;
    p->n++;
}

/* ln P = ln p0 - ln(1 - rho / rho_c);  q = (ln p0, rho_c) */
static double model_pressure(void *ctx, long i, const double *q, double *d)
{
    const calib_pts *p = ctx;
    double u = 1.0 - p->x[i] / q[1];
    if (!(u > 0.0)) return NAN;
    if (d) { d[0] = 1.0; d[1] = -(p->x[i] / (q[1] * q[1])) / u; }
    return q[0] - log(u);
}

typedef struct visc_ctx { const calib_pts *p; double rho_c; } visc_ctx;

/* ln eta = ln eta0 + c / (1 - rho / rho_c);  q = (ln eta0, c) */
static double model_visc(void *ctx, long i, const double *q, double *d)
{
    const visc_ctx *v = ctx;
    double u = 1.0 - v->p->x[i] / v->rho_c;
    if (d) { d[0] = 1.0; d[1] = 1.0 / u; }
    return q[0] + q[1] / u;
}

/* the result of a fit that was not run (too few points): NaN throughout */
static void lm_not_run(gf_fit_result *r)
{
    memset(r, 0, sizeof *r);
    r->status = GF_ERR_ARG;
    for (int i = 0; i < GF_FIT_MAX_PARAMS; ++i) r->p[i] = r->se[i] = NAN;
    r->ssr = r->s2 = r->rms = r->r2 = NAN;
}

/* ascending heap sort in place (no NaN among the values): an ordering
 * without allocation or libc's qsort; any correct sort gives the same
 * array, so the quantiles do not depend on it */
static void sift(double *v, long root, long n)
{
    double t = v[root];
    for (long c = 2 * root + 1; c < n; root = c, c = 2 * root + 1) {
        if (c + 1 < n && v[c] < v[c + 1]) c++;
        if (!(t < v[c])) break;
        v[root] = v[c];
    }
    v[root] = t;
}

static void sort_d(double *v, long n)
{
    for (long i = n / 2 - 1; i >= 0; --i) sift(v, i, n);
    for (long e = n - 1; e > 0; --e) {
        double t = v[0];
        v[0] = v[e];
        v[e] = t;
        sift(v, 0, e);
    }
}

/* the element at (n - 1) q of the sorted values (sorts v) */
static double quantile(double *v, long n, double q)
{
    if (n == 0) return NAN;
    sort_d(v, n);
    return v[(long)((n - 1) * q)];
}

/* the arrays of one fit, placed (or, with a planning arena, counted) */
typedef struct calib_mem {
    gf_fields_cell_values *cyc, *fr;
    calib_pts P, V, W, S;
    double *absr, *e0, *taus, *grads;
} calib_mem;

static int range_ok(const gf_fields_dims *k, int lo, int hi)
{
    return (lo == -1 && hi == -1) || (lo >= 0 && lo <= hi && hi < k->frames);
}

static void layout(gf_arena *a, const gf_fields_dims *k, int lo, int hi, calib_mem *m)
{
    const size_t nfr = lo < 0 ? 1 : (size_t)(hi - lo + 1);
    const size_t cells = (size_t)k->nx * k->ny;
    const size_t in = nfr * (size_t)(k->nx > 2 ? k->nx - 2 : 0) * (size_t)(k->ny > 2 ? k->ny - 2 : 0);
    const size_t wall = nfr * 2 * (size_t)k->ny, slip = (size_t)k->frames * 2 * (size_t)k->ny;
    m->cyc = GF_TAKE(a, gf_fields_cell_values, cells);
    m->fr = GF_TAKE(a, gf_fields_cell_values, cells);
    m->P.x = GF_TAKE(a, double, in);
    m->P.y = GF_TAKE(a, double, in);
    m->V.x = GF_TAKE(a, double, 2 * in);
    m->V.y = GF_TAKE(a, double, 2 * in);
    m->absr = GF_TAKE(a, double, in);
    m->W.x = GF_TAKE(a, double, 2 * wall);
    m->W.y = GF_TAKE(a, double, 2 * wall);
    m->e0 = GF_TAKE(a, double, wall);
    m->taus = GF_TAKE(a, double, wall);
    m->grads = GF_TAKE(a, double, wall);
    m->S.x = GF_TAKE(a, double, slip);
    m->S.y = GF_TAKE(a, double, slip);
    m->P.n = m->V.n = m->W.n = m->S.n = 0;
}

size_t gf_calib_bytes(const gf_fields *f, int frame_lo, int frame_hi)
{
    if (!f) return 0;
    const gf_fields_dims k = gf_fields_get_dims(f);
    if (!range_ok(&k, frame_lo, frame_hi)) return 0;
    gf_arena a = gf_arena_plan();
    calib_mem m;
    layout(&a, &k, frame_lo, frame_hi, &m);
    return a.overflow ? 0 : gf_arena_bytes(&a);
}

gf_status gf_calib_fit(const gf_fields *f, const gf_scene *s, int fa, int fb, void *buf, size_t size,
                       gf_calib_result *out)
{
    if (!f || !s || !out) return GF_ERR_ARG;
    const gf_fields_dims k = gf_fields_get_dims(f), ks = gf_fields_dims_of(s);
    if (!range_ok(&k, fa, fb)) return GF_ERR_ARG;
    if (ks.frames != k.frames || ks.nx != k.nx || ks.ny != k.ny || ks.cx != k.cx || ks.cy != k.cy) return GF_ERR_ARG;
    const size_t need = gf_calib_bytes(f, fa, fb);
    if (!buf || need == 0 || size < need) return GF_ERR_CAPACITY;
    gf_arena a = gf_arena_make(buf, size);
    calib_mem m;
    layout(&a, &k, fa, fb, &m);
    if (a.overflow) return GF_ERR_CAPACITY;

    gf_calib_result res;
    gf_calib_result *r = &res;
    memset(r, 0, sizeof *r);
    r->frame_lo = fa;
    r->frame_hi = fb;
    const double dmean = 0.5 * (s->diameter_min + s->diameter_max), band = 2.0 * dmean;
    const int nx = k.nx, ny = k.ny;
    gf_fields_cell_values *cyc = m.cyc, *fr = m.fr;
    calib_pts P = m.P, V = m.V, W = m.W, S = m.S;   /* pressure, viscosity, wall eta0, slip */
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) gf_fields_cell(f, -1, ix, iy, &cyc[(size_t)iy * nx + ix]);
    double rho_max = 0.0;
    for (int q = fa; q <= fb; ++q) {
        if (gf_fields_samples(f, q) == 0) continue;   /* (-1: all samples) */
        for (int iy = 0; iy < ny; ++iy)
            for (int ix = 0; ix < nx; ++ix) gf_fields_cell(f, q, ix, iy, &fr[(size_t)iy * nx + ix]);
        for (int iy = 1; iy + 1 < ny; ++iy)
            for (int ix = 1; ix + 1 < nx; ++ix) {
                const gf_fields_cell_values *c = &fr[(size_t)iy * nx + ix];
                if (cyc[(size_t)iy * nx + ix].phi < 0.3 || c->mass <= 0) continue;
                double x = (ix + 0.5) * k.cx, z = (iy + 0.5) * k.cy;
                if (x < band || nx * k.cx - x < band || z < band || (s->height > 0 && s->height - z < band)) continue;
                if (c->phi > rho_max) rho_max = c->phi;
                double Pm = 0.5 * (c->sxx + c->syy);
                if (Pm > 0) push(&P, c->phi, log(Pm));
                const gf_fields_cell_values *l = c - 1, *r = c + 1, *d = c - nx, *u = c + nx;
                if (l->mass <= 0 || r->mass <= 0 || d->mass <= 0 || u->mass <= 0) continue;
                double rate = (u->vx - d->vx) / (2 * k.cy) + (r->vy - l->vy) / (2 * k.cx);
                push(&V, c->phi, rate);
                push(&V, -c->sxy, 0.0);   /* shear stress, second half of the pair */
            }
        /* the side walls, cycle-averaged or frame by frame as the bulk:
         * |tau_w| against eta(rho) |dv_z/dx| between the first two cells */
        for (int side = 0; side < 2; ++side)
            for (int iy = 0; iy < ny; ++iy) {
                int i0 = side ? nx - 1 : 0, i1 = side ? nx - 2 : 1;
                const gf_fields_cell_values *c0 = &fr[(size_t)iy * nx + i0], *c1 = &fr[(size_t)iy * nx + i1];
                if (cyc[(size_t)iy * nx + i0].phi < 0.3 || c0->mass <= 0 || c1->mass <= 0) continue;
                double fn, ft;
                gf_fields_wall(f, q, side ? GF_FIELDS_WALL_RIGHT : GF_FIELDS_WALL_LEFT, iy, &fn, &ft);
                push(&W, c0->phi, fabs(ft) / k.cy);
                push(&W, fabs(c1->vy - c0->vy) / k.cx, 0.0);
            }
    }
    /* slip: always frame by frame, since a side wall moves against the
     * container's frame (vertical drive: the floor moves, the side walls
     * stay, so in the floor's frame they move at -A omega sin(omega t)) */
    const double A = gf_scene_amplitude(s), om = 2.0 * 3.14159265358979323846 / s->period;
    for (int q = 0; q < k.frames; ++q) {
        if (gf_fields_samples(f, q) == 0) continue;
        double vw = s->drive == GF_SCENE_DRIVE_VERTICAL ? -A * om * sin(om * (q + 0.5) * s->period / k.frames) : 0.0;
        for (int side = 0; side < 2; ++side)
            for (int iy = 0; iy < ny; ++iy) {
                int i0 = side ? nx - 1 : 0;
                if (cyc[(size_t)iy * nx + i0].phi < 0.3) continue;
                gf_fields_cell_values c0;
                gf_fields_cell(f, q, i0, iy, &c0);
                if (c0.mass <= 0) continue;
                double fn, ft;
                gf_fields_wall(f, q, side ? GF_FIELDS_WALL_RIGHT : GF_FIELDS_WALL_LEFT, iy, &fn, &ft);
                /* ft is along +y on the left wall, -y on the right: upward on the medium */
                push(&S, c0.vy - vw, (side ? -ft : ft) / k.cy);
            }
    }
    /* 1. pressure */
    gf_fit_problem pp = { 2, P.n, model_pressure, 1, P.y, NULL, &P };
    gf_fit_options o = gf_fit_options_defaults();
    o.lower[1] = rho_max * (1.0 + 1e-6);
    o.upper[1] = 1.0;
    /* start: for a fixed rho_c, ln p0 is the mean of ln P + ln(1 - rho/rho_c);
     * scan rho_c / rho_max over 1.0005 .. 1.5 and polish the best */
    double q0[2] = { 0.0, 1.02 * rho_max }, best = INFINITY;
    for (int t = 0; t <= 200 && P.n > 0; ++t) {
        double rc_try = rho_max * (1.0 + 0.0005 * pow(1000.0, t / 200.0));
        double mp = 0.0, ss = 0.0;
        for (long i = 0; i < P.n; ++i) mp += P.y[i] + log(1.0 - P.x[i] / rc_try);
        mp /= P.n;
        for (long i = 0; i < P.n; ++i) { double e = P.y[i] - mp + log(1.0 - P.x[i] / rc_try); ss += e * e; }
        if (ss < best) { best = ss; q0[0] = mp; q0[1] = rc_try; }
    }
    gf_fit_result rp;
    lm_not_run(&rp);
    gf_status stp = P.n >= 3 ? gf_fit_lm(&pp, &o, q0, &rp) : GF_ERR_ARG;
    double p0 = exp(rp.p[0]), rho_c = rp.p[1];
    if (stp != GF_OK && stp != GF_ERR_NOCONV) rho_c = 1.01 * rho_max;
    /* 2. viscosity from the local shear: pairs (phi, rate), (stress, 0);
     * its points E take P's arrays, the pressure fit being done */
    long nv = V.n / 2;
    calib_pts E = { 0, m.P.x, m.P.y };
    double *absr = m.absr;
    for (long i = 0; i < nv; ++i) absr[i] = fabs(V.y[2 * i]);
    double rate_med = quantile(absr, nv, 0.5);
    for (long i = 0; i < nv; ++i) {
        double rate = V.y[2 * i], tau = V.x[2 * i + 1], phi = V.x[2 * i];
        if (fabs(rate) < rate_med || !(tau / rate > 0) || phi >= rho_c) continue;
        push(&E, phi, log(tau / rate));
    }
    visc_ctx vc = { &E, rho_c };
    gf_fit_problem pv = { 2, E.n, model_visc, 1, E.y, NULL, &vc };
    double v0[2] = { 0.0, 0.1 };
    gf_fit_result rv;
    lm_not_run(&rv);
    gf_status stv = E.n >= 3 ? gf_fit_lm(&pv, NULL, v0, &rv) : GF_ERR_ARG;
    double eta0 = exp(rv.p[0]), cc = rv.p[1];
    /* 3. eta0 at the walls */
    long nw = W.n / 2, ne = 0;
    double *e0 = m.e0, *taus = m.taus, *grads = m.grads;
    double phi_wall = 0.0;
    for (long i = 0; i < nw; ++i) {
        double phi = W.x[2 * i], tau = W.y[2 * i], grad = W.x[2 * i + 1];
        if (!(tau > 0 && grad > 0) || phi >= rho_c) continue;
        double shape = exp(cc / (1.0 - phi / rho_c));
        phi_wall += phi;
        taus[ne] = tau;
        grads[ne] = shape * grad;
        e0[ne++] = tau / (shape * grad);
    }
    if (ne) phi_wall /= ne;
    double eta0_wall = quantile(e0, ne, 0.5), eta0_w10 = quantile(e0, ne, 0.1), eta0_w90 = quantile(e0, ne, 0.9);
    /* 4. slip: tau = -beta v_rel by least squares through the origin */
    double svv = 0, s_tv = 0, stt = 0;
    for (long i = 0; i < S.n; ++i) { svv += S.x[i] * S.x[i]; s_tv += S.y[i] * S.x[i]; stt += S.y[i] * S.y[i]; }
    double beta_med = svv > 0 ? -s_tv / svv : NAN;
    double slip_corr = svv > 0 && stt > 0 ? -s_tv / sqrt(svv * stt) : NAN;
    double eta_wall = ne ? eta0 * exp(cc / (1.0 - phi_wall / rho_c)) : NAN;
    double blen_med = beta_med > 0 ? eta_wall / beta_med : NAN;
    /* the initial fill: the bed's solid area at its mean density */
    double area = 0.0, sphi = 0.0, sw = 0.0;
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            const gf_fields_cell_values *c = &cyc[(size_t)iy * nx + ix];
            area += c->phi * k.cx * k.cy;
            if (c->phi >= 0.3) { sphi += c->phi * c->phi; sw += c->phi; }
        }
    const double fill_phi = sw > 0 ? sphi / sw : 0.0;

    r->rho_max = rho_max;
    r->st_pressure = P.n >= 3 ? stp : GF_ERR_ARG;
    r->n_pressure = P.n;
    r->p0 = p0; r->se_p0 = p0 * rp.se[0]; r->rho_c = rho_c; r->se_rho_c = rp.se[1]; r->rms_pressure = rp.rms;
    r->st_visc = stv;
    r->n_visc = E.n;
    r->rate_floor = rate_med;
    r->c = cc; r->se_c = rv.se[1]; r->eta0 = eta0; r->se_eta0 = eta0 * rv.se[0]; r->rms_visc = rv.rms;
    r->n_wall = ne;
    r->eta0_wall = eta0_wall; r->eta0_wall_p10 = eta0_w10; r->eta0_wall_p90 = eta0_w90;
    r->tau_wall = taus; r->eta_grad = grads;
    r->n_slip = S.n;
    r->beta = beta_med; r->slip_corr = slip_corr; r->eta_at_wall = eta_wall; r->slip_length = blen_med;
    r->rho_s = s->areal_density;
    r->fill_phi = fill_phi;
    r->fill_height = fill_phi > 0 ? area / (k.nx * k.cx * fill_phi) : 0.0;
    r->domain_height = k.ny * k.cy;
    r->eta_max = 20.0 * eta0 * exp(cc / (1.0 - rho_max / rho_c));
    *out = res;
    return GF_OK;
}

gf_status gf_calib_to_hydro(const gf_calib_result *r, gf_hydro_config *c)
{
    if (!r || !c) return GF_ERR_ARG;
    if (r->st_pressure != GF_OK && r->st_pressure != GF_ERR_NOCONV) return r->st_pressure;
    if (r->st_visc != GF_OK && r->st_visc != GF_ERR_NOCONV) return r->st_visc;
    if (!isfinite(r->p0) || !isfinite(r->rho_c) || !isfinite(r->c) || !isfinite(r->eta0)) return GF_ERR_NANINF;
    c->p0 = r->p0;
    c->rho_c = r->rho_c;
    c->c = r->c;
    c->eta0 = r->eta0;
    c->zeta0 = r->eta0;   /* not measured: taken equal to eta0 */
    if (r->rho_s > 0.0 && isfinite(r->rho_s)) c->rho_s = r->rho_s;
    if (r->eta_max > 0.0 && isfinite(r->eta_max)) c->eta_max = r->eta_max;
    const int navier = isfinite(r->slip_length) && r->slip_length >= 0.0;
    for (int w = 0; w < 4; ++w) {
        c->wall[w] = navier ? GF_HYDRO_NAVIER : GF_HYDRO_NOSLIP;
        c->slip[w] = navier ? r->slip_length : 0.0;
    }
    return GF_OK;
}
