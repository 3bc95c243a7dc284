/*
 * granflow calibrate DIR: the constitutive laws of the hydrodynamic model
 * from the phase-resolved fields of a particle run (DIR/fields.gff).
 *
 * Model: p = p0 / (1 - rho/rho_c), eta = eta0 exp(c / (1 - rho/rho_c)),
 * rho the solid fraction; stresses as the fields give them (compression
 * positive: sigma = -s).
 *
 * 1. p0, rho_c: the mean pressure P = (s_xx + s_yy) / 2 (contact plus
 *    kinetic) of the bed's interior (frame, cell)s against rho, fitted as
 *    ln P = ln p0 - ln(1 - rho/rho_c) (relative errors: P spans decades).
 * 2. c (and eta0): local viscosities eta_i = -s_xz / (dv_x/dz + dv_z/dx),
 *    the gradients by central differences, dv_z/dx from the horizontal
 *    profiles of v_z in the chosen frames, over the interior cells whose
 *    shear rate is in the upper half (smaller rates leave eta_i to noise)
 *    and whose eta_i > 0; fitted as ln eta_i = ln eta0 + c / (1 - rho/rho_c)
 *    with rho_c from 1 (linear in ln eta0, c).
 * 3. eta0 at the side walls: the tangential force density on a side wall,
 *    |tau_w| = |f_t| / cell height, against exp(c / (1 - rho/rho_c)) |dv_z/dx|
 *    between the first two cells: eta0_i = their ratio; the median and
 *    histograms of both sides, as the particle data scatter.
 * 4. Slip: frame by frame, the upward force density of a side wall on the
 *    medium against the velocity of the first cell relative to the wall,
 *    v_rel (in vertical drive the side walls stay in the lab, so in the
 *    floor's frame they move at -A omega sin(omega t)): tau = -beta v_rel by
 *    least squares through the origin, and the Navier slip length
 *    b = eta(rho_wall) / beta of scene files ([hydro] slip_length).
 * Only (frame, cell)s with a cycle-averaged rho >= 0.3 count (the bed);
 * "interior" excludes two mean diameters along every wall. By default the
 * fields are the cycle averages (the constitutive laws of the cycle-averaged
 * flow); --frames A-B uses the phase-resolved frames A to B instead.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fields_io.h"
#include "calibrate.h"

typedef struct calib_pts { long n, cap; double *x, *y; } calib_pts;

static int push(calib_pts *p, double x, double y)
{
    if (p->n == p->cap) {
        long cap = p->cap ? 2 * p->cap : 4096;
        double *nx = realloc(p->x, sizeof(double) * cap), *ny;
        if (!nx) return -1;
        p->x = nx;
        ny = realloc(p->y, sizeof(double) * cap);
        if (!ny) return -1;
        p->y = ny;
        p->cap = cap;
    }
    p->x[p->n] = x;
    p->y[p->n] = y;
    p->n++;
    return 0;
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

/* the result of a fit that was not run (too few points): NaN throughout,
 * so that no caller reads the uninitialised figures of an unfilled result */
static void lm_not_run(gf_lm_result *r)
{
    memset(r, 0, sizeof *r);
    r->status = GF_ERR_ARG;
    for (int i = 0; i < GF_LM_MAX_PARAMS; ++i) r->p[i] = r->se[i] = NAN;
    r->ssr = r->s2 = r->rms = r->r2 = NAN;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double quantile(double *v, long n, double q)
{
    if (n == 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return v[(long)((n - 1) * q)];
}

int calibrate_fields(const fields_file *ff, int fa, int fb, calib_result *r)
{
    memset(r, 0, sizeof *r);
    r->frame_lo = fa;
    r->frame_hi = fb;
    const gf_scene *s = &ff->sf.s;
    const gf_fields *f = ff->f;
    const gf_fields_dims k = gf_fields_get_dims(f);
    const double dmean = 0.5 * (s->diameter_min + s->diameter_max), band = 2.0 * dmean;
    const int nx = k.nx, ny = k.ny;
    gf_field_cell *cyc = malloc(sizeof *cyc * (size_t)nx * ny), *fr = malloc(sizeof *fr * (size_t)nx * ny);
    calib_pts P = { 0 }, V = { 0 }, W = { 0 }, S = { 0 };   /* pressure, viscosity, wall eta0, slip */
    if (!cyc || !fr) { free(cyc); free(fr); return -1; }
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) gf_fields_cell(f, -1, ix, iy, &cyc[(size_t)iy * nx + ix]);
    double rho_max = 0.0;
    for (int q = fa; q <= fb; ++q) {
        if (gf_fields_samples(f, q) == 0) continue;   /* (-1: all samples) */
        for (int iy = 0; iy < ny; ++iy)
            for (int ix = 0; ix < nx; ++ix) gf_fields_cell(f, q, ix, iy, &fr[(size_t)iy * nx + ix]);
        for (int iy = 1; iy + 1 < ny; ++iy)
            for (int ix = 1; ix + 1 < nx; ++ix) {
                const gf_field_cell *c = &fr[(size_t)iy * nx + ix];
                if (cyc[(size_t)iy * nx + ix].phi < 0.3 || c->mass <= 0) continue;
                double x = (ix + 0.5) * k.cx, z = (iy + 0.5) * k.cy;
                if (x < band || nx * k.cx - x < band || z < band || (s->height > 0 && s->height - z < band)) continue;
                if (c->phi > rho_max) rho_max = c->phi;
                double Pm = 0.5 * (c->sxx + c->syy);
                if (Pm > 0) push(&P, c->phi, log(Pm));
                const gf_field_cell *l = c - 1, *r = c + 1, *d = c - nx, *u = c + nx;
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
                const gf_field_cell *c0 = &fr[(size_t)iy * nx + i0], *c1 = &fr[(size_t)iy * nx + i1];
                if (cyc[(size_t)iy * nx + i0].phi < 0.3 || c0->mass <= 0 || c1->mass <= 0) continue;
                double fn, ft;
                gf_fields_wall(f, q, side ? GF_FW_RIGHT : GF_FW_LEFT, iy, &fn, &ft);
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
        double vw = s->drive == GF_DRIVE_VERTICAL ? -A * om * sin(om * (q + 0.5) * s->period / k.frames) : 0.0;
        for (int side = 0; side < 2; ++side)
            for (int iy = 0; iy < ny; ++iy) {
                int i0 = side ? nx - 1 : 0;
                if (cyc[(size_t)iy * nx + i0].phi < 0.3) continue;
                gf_field_cell c0;
                gf_fields_cell(f, q, i0, iy, &c0);
                if (c0.mass <= 0) continue;
                double fn, ft;
                gf_fields_wall(f, q, side ? GF_FW_RIGHT : GF_FW_LEFT, iy, &fn, &ft);
                /* ft is along +y on the left wall, -y on the right: upward on the medium */
                push(&S, c0.vy - vw, (side ? -ft : ft) / k.cy);
            }
    }
    /* 1. pressure */
    gf_lm_problem pp = { 2, P.n, model_pressure, 1, P.y, NULL, &P };
    gf_lm_options o = gf_lm_default_options();
    o.lower[1] = rho_max * (1.0 + 1e-6);
    o.upper[1] = 1.0;
    /* start: for a fixed rho_c, ln p0 is the mean of ln P + ln(1 - rho/rho_c);
     * scan rho_c / rho_max over 1.0005 .. 1.5 and polish the best */
    double q0[2] = { 0.0, 1.02 * rho_max }, best = INFINITY;
    for (int t = 0; t <= 200 && P.n > 0; ++t) {
        double rc_try = rho_max * (1.0 + 0.0005 * pow(1000.0, t / 200.0));
        double m = 0.0, ss = 0.0;
        for (long i = 0; i < P.n; ++i) m += P.y[i] + log(1.0 - P.x[i] / rc_try);
        m /= P.n;
        for (long i = 0; i < P.n; ++i) { double r = P.y[i] - m + log(1.0 - P.x[i] / rc_try); ss += r * r; }
        if (ss < best) { best = ss; q0[0] = m; q0[1] = rc_try; }
    }
    gf_lm_result rp;
    lm_not_run(&rp);
    gf_status stp = P.n >= 3 ? gf_lm_fit(&pp, &o, q0, &rp) : GF_ERR_ARG;
    double p0 = exp(rp.p[0]), rho_c = rp.p[1];
    if (stp != GF_OK && stp != GF_ERR_NOCONV) rho_c = 1.01 * rho_max;
    /* 2. viscosity from the local shear: pairs (phi, rate), (stress, 0) */
    long nv = V.n / 2;
    calib_pts E = { 0 };
    double *absr = malloc(sizeof(double) * (size_t)(nv > 0 ? nv : 1));
    for (long i = 0; i < nv; ++i) absr[i] = fabs(V.y[2 * i]);
    double rate_med = quantile(absr, nv, 0.5);
    for (long i = 0; i < nv; ++i) {
        double rate = V.y[2 * i], tau = V.x[2 * i + 1], phi = V.x[2 * i];
        if (fabs(rate) < rate_med || !(tau / rate > 0) || phi >= rho_c) continue;
        push(&E, phi, log(tau / rate));
    }
    visc_ctx vc = { &E, rho_c };
    gf_lm_problem pv = { 2, E.n, model_visc, 1, E.y, NULL, &vc };
    double v0[2] = { 0.0, 0.1 };
    gf_lm_result rv;
    lm_not_run(&rv);
    gf_status stv = E.n >= 3 ? gf_lm_fit(&pv, NULL, v0, &rv) : GF_ERR_ARG;
    double eta0 = exp(rv.p[0]), cc = rv.p[1];
    /* 3. eta0 at the walls */
    long nw = W.n / 2, ne = 0;
    double *e0 = malloc(sizeof(double) * (size_t)(nw > 0 ? nw : 1)), *taus = malloc(sizeof(double) * (size_t)(nw > 0 ? nw : 1));
    double *grads = malloc(sizeof(double) * (size_t)(nw > 0 ? nw : 1));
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
    free(P.x); free(P.y); free(V.x); free(V.y); free(W.x); free(W.y); free(S.x); free(S.y); free(E.x); free(E.y);
    free(absr); free(e0); free(cyc); free(fr);
    return 0;
}

void calib_result_free(calib_result *r)
{
    free(r->tau_wall);
    free(r->eta_grad);
    r->tau_wall = r->eta_grad = NULL;
}
