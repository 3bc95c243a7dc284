/* granflow calibrate DIR: runs the library's calibration (gf_calib_fit,
 * include/granflow/calib.h, through tools/drivers/calibrate.c) on DIR/fields.gff,
 * prints the figures as JSON and writes a [hydro] section. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "args.h"
#include "calibrate.h"
#include "commands.h"
#include "fileutil.h"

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

enum { C_FRAMES = 1, C_OUT };

static const gf_opt CALIBRATE_OPTS[] = {
    { .name = "--frames", .type = GF_STR, .metavar = "A-B", .key = C_FRAMES,
      .help = "fits the phase frames A to B (or the one frame A)", .def = "the cycle average",
      .accepted = "A or A-B with 0 <= A <= B < the fields' frames" },
    { .name = "-o", .type = GF_STR, .metavar = "FILE.ini", .key = C_OUT, .writes = GF_WRITES_FILE,
      .help = "where the [hydro] section goes", .def = "hydro.ini beside DIR/fields.gff",
      .accepted = "a file path (replaced whole)" },
    { .name = NULL }
};
static const gf_opt *const CALIBRATE_TABLES[] = { CALIBRATE_OPTS, NULL };
static const gf_cmd CALIBRATE_CMD = {
    .prog = "granflow", .name = "calibrate", .synopsis = "DIR [--frames A-B] [-o FILE.ini]",
    .tables = CALIBRATE_TABLES,
    .about = "p0, rho_c, c, eta0 and the wall slip of the hydrodynamic model fitted to DIR/fields.gff (from\n"
             "granflow run --out, ensemble or merge): JSON on stdout and a [hydro] section",
};

typedef struct calibrate_args { const char *dir, *frames, *out; } calibrate_args;

static int calibrate_arg(void *ctx, const gf_arg *g)
{
    calibrate_args *a = ctx;
    if (g->key == C_FRAMES) a->frames = g->val;
    else if (g->key == C_OUT) a->out = g->val;
    else if (!a->dir) a->dir = g->val;
    else { fprintf(stderr, "granflow calibrate: a second directory '%s'; accepted: one DIR\n", g->val); return -1; }
    return 0;
}

int cmd_calibrate(int argc, char **argv)
{
    calibrate_args ca = { NULL, NULL, NULL };
    int pr = gf_parse(&CALIBRATE_CMD, argc, argv, calibrate_arg, &ca);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *dir = ca.dir, *frames_arg = ca.frames, *section_out = ca.out;
    if (!dir) {
        fprintf(stderr, "granflow calibrate: no directory given; usage: granflow calibrate DIR [--frames A-B] [-o FILE.ini] "
                "(DIR holds fields.gff from granflow run --out, ensemble or merge)\n");
        return 2;
    }
    char path[1100], err[2048];
    fields_gff_path(dir, path, sizeof path);
    fields_file ff;
    if (fields_file_read(path, &ff, err, sizeof err)) { fprintf(stderr, "granflow calibrate: %s\n", err); return 2; }
    const gf_fields_dims k = gf_fields_get_dims(ff.f);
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
    gf_calib_result R;
    void *cbuf = NULL;
    gf_status cst = calibrate_fields(&ff, fa, fb, &R, &cbuf);
    if (cst != GF_OK) {
        fprintf(stderr, "granflow calibrate: %s\n", cst == GF_ERR_CAPACITY ? "out of memory" : gf_status_describe(cst));
        fields_file_free(&ff);
        return 1;
    }
    const gf_scene *s = &ff.sf.s;
    const double rho_max = R.rho_max, p0 = R.p0, rho_c = R.rho_c, cc = R.c, eta0 = R.eta0;
    const gf_status stp = R.st_pressure, stv = R.st_visc;
    printf("{\"source\":\"%s\",\"scene\":\"%s\",\"frames\":[%d,%d],\"realizations\":%d,\"rho_max\":%.6g,\n", path,
           s->name, fa, fb, ff.nreal, rho_max);
    printf(" \"pressure\":{\"status\":\"%s\",\"cells\":%ld,\"p0\":", gf_status_str(stp), R.n_pressure);
    num(stdout, p0);
    printf(",\"se_p0\":"); num(stdout, p0 * R.se_p0 / p0);
    printf(",\"rho_c\":"); num(stdout, rho_c);
    printf(",\"se_rho_c\":"); num(stdout, R.se_rho_c);
    printf(",\"rho_c_over_rho_max\":"); num(stdout, rho_c / rho_max);
    printf(",\"rms_log\":"); num(stdout, R.rms_pressure);
    printf("},\n \"viscosity\":{\"status\":\"%s\",\"cells\":%ld,\"shear_rate_floor\":", gf_status_str(stv), R.n_visc);
    num(stdout, R.rate_floor);
    printf(",\"c\":"); num(stdout, cc);
    printf(",\"se_c\":"); num(stdout, R.se_c);
    printf(",\"eta0\":"); num(stdout, eta0);
    printf(",\"se_eta0\":"); num(stdout, R.se_eta0);
    printf(",\"rms_log\":"); num(stdout, R.rms_visc);
    printf("},\n \"walls\":{\"samples\":%ld,\"eta0\":", R.n_wall);
    num(stdout, R.eta0_wall);
    printf(",\"eta0_p10\":"); num(stdout, R.eta0_wall_p10);
    printf(",\"eta0_p90\":"); num(stdout, R.eta0_wall_p90);
    printf(",");
    log_hist(stdout, "tau_wall", R.tau_wall, R.n_wall, -3, 2);
    printf(",");
    log_hist(stdout, "eta_grad", R.eta_grad, R.n_wall, -3, 2);
    printf("},\n \"slip\":{\"samples\":%ld,\"beta\":", R.n_slip);
    num(stdout, R.beta);
    printf(",\"correlation\":"); num(stdout, R.slip_corr);
    printf(",\"eta_at_wall\":"); num(stdout, R.eta_at_wall);
    printf(",\"slip_length\":"); num(stdout, R.slip_length);
    printf("}}\n");

    int rc = (stp == GF_OK || stp == GF_ERR_NOCONV) && (stv == GF_OK || stv == GF_ERR_NOCONV) ? 0 : 1;
    if (rc) fprintf(stderr, "granflow calibrate: %s: too few bed cells to fit (pressure %ld, viscosity %ld)\n", path,
                    R.n_pressure, R.n_visc);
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
                    p0 * R.se_p0 / p0, rho_c, R.se_rho_c, rho_c / rho_max);
            fprintf(fp, "c = %.6g           ; +- %.2g\neta0 = %.6g        ; +- %.2g (bulk shear); side walls: %.3g\n", cc,
                    R.se_c, eta0, R.se_eta0, R.eta0_wall);
            fprintf(fp, "zeta0 = %.6g       ; not measured: taken equal to eta0\n", eta0);
            fprintf(fp, "material_density = %.17g\n", s->areal_density);
            /* the initial fill: the bed's solid area at its mean density */
            if (R.fill_phi > 0)
                fprintf(fp, "fill_phi = %.6g        ; the bed's mean solid fraction\nfill_height = %.6g     ; its solid "
                        "area over width x fill_phi\ndomain_height = %.6g   ; the fields' grid\n", R.fill_phi,
                        R.fill_height, R.domain_height);
            fprintf(fp, "eta_max = %.6g       ; regularisation: 20 x eta at the densest state seen\n", R.eta_max);
            if (isfinite(R.slip_length) && R.slip_length >= 0.0)
                fprintf(fp, "wall_bc = navier\nslip_length = %.6g   ; wall friction %.3g (tau = -beta v_slip, correlation %.2f)\n",
                        R.slip_length, R.beta, R.slip_corr);
            else   /* no slip fit (too few wall samples, e.g. walls that do not slide past the bed) */
                fprintf(fp, "wall_bc = no_slip   ; the Navier slip could not be fitted from these fields\n");
            if (file_commit(fp, tmp, section_out, err, sizeof err)) fp = NULL;
            else fprintf(stderr, "granflow calibrate: [hydro] section written to %s\n", section_out);
        }
        if (!fp) { fprintf(stderr, "%s\n", err); rc = 1; }
    }
    free(cbuf);
    fields_file_free(&ff);
    return rc;
}
