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
#include "commands.h"
#include "fields_io.h"
#include "fileutil.h"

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

/* histogram of log10 values in 12 bins from lo to hi */
static void log_hist(FILE *fp, const char *name, const double *v, long n, double lo, double hi)
{
    enum { B = 12 };
    int c[B] = { 0 };
    for (long i = 0; i < n; ++i) {
        if (!(v[i] > 0)) continue;
        int b = (int)floor((log10(v[i]) - lo) / (hi - lo) * B);
        if (b >= 0 && b < B) c[b]++;
    }
    fprintf(fp, "\"%s\":{\"log10_lo\":%.3g,\"log10_hi\":%.3g,\"counts\":[", name, lo, hi);
    for (int b = 0; b < B; ++b) fprintf(fp, "%s%d", b ? "," : "", c[b]);
    fprintf(fp, "]}");
}

static void num(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, "%.6g", v);
    else fprintf(fp, "null");
}

int cmd_calibrate(int argc, char **argv)
{
    const char *dir = NULL, *frames_arg = NULL, *section_out = NULL;
    for (int i = 0; i < argc; ++i) {
        if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames_arg = argv[++i];
        else if (!strcmp(argv[i], "-o") && i + 1 < argc) section_out = argv[++i];
        else if (argv[i][0] == '-') {
            fprintf(stderr, "granflow calibrate: unknown option '%s' (or it lacks its value); accepted: --frames A-B, "
                    "-o FILE.ini\n", argv[i]);
            return 2;
        } else if (!dir) dir = argv[i];
        else { fprintf(stderr, "granflow calibrate: a second directory '%s'; accepted: one DIR\n", argv[i]); return 2; }
    }
    if (!dir) {
        fprintf(stderr, "granflow calibrate: no directory given; usage: granflow calibrate DIR [--frames A-B] [-o FILE.ini] "
                "(DIR holds fields.gff from granflow run --out, ensemble or merge)\n");
        return 2;
    }
    char path[1100], err[2048];
    size_t dl = strlen(dir);
    if (dl > 4 && !strcmp(dir + dl - 4, ".gff")) snprintf(path, sizeof path, "%s", dir);
    else snprintf(path, sizeof path, "%s/fields.gff", dir);
    fields_file ff;
    if (fields_file_read(path, &ff, err, sizeof err)) { fprintf(stderr, "granflow calibrate: %s\n", err); return 2; }
    const gf_scene *s = &ff.sf.s;
    const gf_fields *f = ff.f;
    const gf_fields_dims k = gf_fields_get_dims(f);
    int fa = -1, fb = -1;   /* default: the cycle average (frame -1) */
    if (frames_arg) {
        char *e1, *e2;
        long a = strtol(frames_arg, &e1, 10), b = a;
        if (*e1 == '-') b = strtol(e1 + 1, &e2, 10), e1 = e2;
        if (*e1 || a < 0 || b < a || b >= k.frames) {
            fprintf(stderr, "granflow calibrate: --frames '%s'; accepted: A or A-B with 0 <= A <= B < %d\n", frames_arg,
                    k.frames);
            fields_file_free(&ff);
            return 2;
        }
        fa = (int)a; fb = (int)b;
    }
    const double dmean = 0.5 * (s->diameter_min + s->diameter_max), band = 2.0 * dmean;
    const int nx = k.nx, ny = k.ny;
    gf_field_cell *cyc = malloc(sizeof *cyc * (size_t)nx * ny), *fr = malloc(sizeof *fr * (size_t)nx * ny);
    calib_pts P = { 0 }, V = { 0 }, W = { 0 }, S = { 0 };   /* pressure, viscosity, wall eta0, slip */
    if (!cyc || !fr) { fprintf(stderr, "granflow calibrate: out of memory\n"); return 1; }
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

    printf("{\"source\":\"%s\",\"scene\":\"%s\",\"frames\":[%d,%d],\"realizations\":%d,\"rho_max\":%.6g,\n", path,
           s->name, fa, fb, ff.nreal, rho_max);
    printf(" \"pressure\":{\"status\":\"%s\",\"cells\":%ld,\"p0\":", gf_status_str(stp), P.n);
    num(stdout, p0);
    printf(",\"se_p0\":"); num(stdout, p0 * rp.se[0]);
    printf(",\"rho_c\":"); num(stdout, rho_c);
    printf(",\"se_rho_c\":"); num(stdout, rp.se[1]);
    printf(",\"rho_c_over_rho_max\":"); num(stdout, rho_c / rho_max);
    printf(",\"rms_log\":"); num(stdout, rp.rms);
    printf("},\n \"viscosity\":{\"status\":\"%s\",\"cells\":%ld,\"shear_rate_floor\":", gf_status_str(stv), E.n);
    num(stdout, rate_med);
    printf(",\"c\":"); num(stdout, cc);
    printf(",\"se_c\":"); num(stdout, rv.se[1]);
    printf(",\"eta0\":"); num(stdout, eta0);
    printf(",\"se_eta0\":"); num(stdout, eta0 * rv.se[0]);
    printf(",\"rms_log\":"); num(stdout, rv.rms);
    printf("},\n \"walls\":{\"samples\":%ld,\"eta0\":", ne);
    num(stdout, eta0_wall);
    printf(",\"eta0_p10\":"); num(stdout, eta0_w10);
    printf(",\"eta0_p90\":"); num(stdout, eta0_w90);
    printf(",");
    log_hist(stdout, "tau_wall", taus, ne, -3, 2);
    printf(",");
    log_hist(stdout, "eta_grad", grads, ne, -3, 2);
    printf("},\n \"slip\":{\"samples\":%ld,\"beta\":", S.n);
    num(stdout, beta_med);
    printf(",\"correlation\":"); num(stdout, slip_corr);
    printf(",\"eta_at_wall\":"); num(stdout, eta_wall);
    printf(",\"slip_length\":"); num(stdout, blen_med);
    printf("}}\n");

    int rc = (stp == GF_OK || stp == GF_ERR_NOCONV) && (stv == GF_OK || stv == GF_ERR_NOCONV) ? 0 : 1;
    if (rc) fprintf(stderr, "granflow calibrate: %s: too few bed cells to fit (pressure %ld, viscosity %ld)\n", path,
                    P.n, E.n);
    char defout[1100];
    if (!section_out) {
        snprintf(defout, sizeof defout, "%s", path);
        char *sl = strrchr(defout, '/');
        if (sl) snprintf(sl + 1, sizeof defout - (size_t)(sl + 1 - defout), "hydro.ini");
        else snprintf(defout, sizeof defout, "hydro.ini");
        section_out = defout;
    }
    if (!rc) {
        char tmp[1200];
        FILE *fp = file_open_tmp(section_out, tmp, sizeof tmp, err, sizeof err);
        if (fp) {
            if (fa < 0) fprintf(fp, "; written by granflow calibrate from %s (%d realizations, cycle average)\n", path, ff.nreal);
            else fprintf(fp, "; written by granflow calibrate from %s (%d realizations, frames %d-%d)\n", path, ff.nreal, fa, fb);
            fprintf(fp, "[hydro]\np0 = %.6g          ; +- %.2g\nrho_c = %.6g       ; +- %.2g (%.4f x max rho)\n", p0,
                    p0 * rp.se[0], rho_c, rp.se[1], rho_c / rho_max);
            fprintf(fp, "c = %.6g           ; +- %.2g\neta0 = %.6g        ; +- %.2g (bulk shear); side walls: %.3g\n", cc,
                    rv.se[1], eta0, eta0 * rv.se[0], eta0_wall);
            fprintf(fp, "zeta0 = %.6g       ; not measured: taken equal to eta0\n", eta0);
            fprintf(fp, "material_density = %.17g\n", s->areal_density);
            fprintf(fp, "wall_bc = navier\nslip_length = %.6g   ; wall friction %.3g (tau = -beta v_slip, correlation %.2f)\n",
                    blen_med, beta_med, slip_corr);
            if (file_commit(fp, tmp, section_out, err, sizeof err)) fp = NULL;
            else fprintf(stderr, "granflow calibrate: [hydro] section written to %s\n", section_out);
        }
        if (!fp) { fprintf(stderr, "%s\n", err); rc = 1; }
    }
    free(P.x); free(P.y); free(V.x); free(V.y); free(W.x); free(W.y); free(S.x); free(S.y); free(E.x); free(E.y);
    free(absr); free(e0); free(taus); free(grads); free(cyc); free(fr);
    fields_file_free(&ff);
    return rc;
}
