/* granflow fit column: the one-dimensional hydrodynamic column (the
 * library's gf_hydro on a periodic strip two cells wide, no pressure, the
 * glass-like viscosity eta0 exp(c / (1 - rho / rho_c)), a lid above a
 * dilute top) compacting under its own weight, with eta0 set by the rate
 * of the reduced equation a tapping series was fitted with. In 1D the
 * stress is (4/3) eta dv/dz, so a cell under the weight S per unit area
 * closes its distance to close packing delta = 1 - rho/rho_c as
 * d delta/dt = -r exp(-c/delta) with r = (rho/rho_c) S / ((4/3) eta0)
 * (tests/test_compaction.c); a rate r per tap of length T_tap at the
 * middle of the bed gives
 *     eta0 = (3/4) (phi0 / rho_c) S_mid T_tap / r,
 * S_mid = phi0 g H / 2 the weight above the middle of the bed. The column
 * reports, after every tap, the mean density of the cells whose centres lie
 * in [2, top - 3] (the bulk the particle runs measure: 2 diameters above the
 * floor, 3 below the surface), top = the column's mass over the density of
 * the cell at a third of the bed's height (the surface sinks as the bed
 * compacts). CSV tap,phi on stdout or into --out.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "args.h"
#include "commands.h"

enum { C_RHO_C = 1, C_C, C_RATE, C_PHI0, C_TAPS, C_TAP_TIME, C_HEIGHT, C_CELL, C_CAP, C_OUT };

static const gf_opt COLUMN_OPTS[] = {
    { .name = "--rho-c", .type = GF_NUM, .metavar = "R", .key = C_RHO_C, .lo = 0.05, .hi = 1.0,
      .help = "close packing rho_c of the model (required)", .accepted = "a packing fraction in [0.05, 1]" },
    { .name = "--c", .type = GF_NUM, .metavar = "C", .key = C_C, .lo = 1e-6, .hi = 10.0,
      .help = "c of the viscosity eta0 exp(c / (1 - rho/rho_c)) (required)", .accepted = "a number in [1e-6, 10]" },
    { .name = "--rate", .type = GF_NUM, .metavar = "R", .key = C_RATE, .lo = 1e-12, .hi = 1e12,
      .help = "r per tap of d delta/dt = -r exp(-c/delta) at the bed's middle (required)",
      .accepted = "a number in [1e-12, 1e12]" },
    { .name = "--phi0", .type = GF_NUM, .metavar = "PHI", .key = C_PHI0, .lo = 0.01, .hi = 1.0,
      .help = "the start's uniform packing fraction (required)", .accepted = "a number in [0.01, rho_c)" },
    { .name = "--taps", .type = GF_INT, .metavar = "N", .key = C_TAPS, .lo = 1, .hi = 10000000,
      .help = "taps to run", .def = "1000" },
    { .name = "--tap-time", .type = GF_NUM, .metavar = "T", .key = C_TAP_TIME, .lo = 1e-3, .hi = 1e6,
      .help = "the length of a tap and its rest (taps-loose-500: 3)", .def = "3" },
    { .name = "--height", .type = GF_NUM, .metavar = "H", .key = C_HEIGHT, .lo = 6.0, .hi = 1e4,
      .help = "the bed's height (taps-loose-500: about 19.5)", .def = "19.5" },
    { .name = "--cell", .type = GF_NUM, .metavar = "DZ", .key = C_CELL, .lo = 0.05, .hi = 2.0,
      .help = "cell height", .def = "1" },
    { .name = "--eta-cap", .type = GF_NUM, .metavar = "X", .key = C_CAP, .lo = 1.0, .hi = 1e30,
      .help = "the viscosity capped at X eta0 (the cost of a tap grows as the square root of the largest viscosity; "
              "at the cap the bed is c / ln X from rho_c in delta)", .def = "1e4", .accepted = "a number in [1, 1e30]" },
    { .name = "--out", .type = GF_STR, .metavar = "FILE.csv", .key = C_OUT, .writes = GF_WRITES_FILE,
      .help = "the curve (tap,phi) into this file instead of stdout", .def = "stdout", .accepted = "a file path (replaced whole)" },
    { .name = NULL }
};
static const gf_opt *const COLUMN_TABLES[] = { COLUMN_OPTS, NULL };
const gf_cmd FIT_COLUMN_CMD = {
    .prog = "granflow", .name = "fit column",
    .synopsis = "--rho-c R --c C --rate R --phi0 PHI [--taps N] [--tap-time T] [--height H] [--cell DZ] [--out FILE.csv]",
    .tables = COLUMN_TABLES,
    .about = "the 1D hydrodynamic column compacting under its weight, eta0 set so that the bed's middle follows\n"
             "d delta/dt = -r exp(-c/delta) per tap, delta = 1 - rho/rho_c (eta0 = (3/4) (phi0/rho_c) S_mid T_tap / r,\n"
             "S_mid = phi0 g H / 2); the bulk density after every tap as CSV tap,phi; a summary line on stderr",
};

typedef struct column_args {
    double rho_c, c, rate, phi0, tap_time, height, cell, cap;
    long taps;
    const char *out;
    int have;   /* bits of the required options given */
} column_args;

static int column_arg(void *ctx, const gf_arg *g)
{
    column_args *a = ctx;
    switch (g->key) {
    case C_RHO_C: a->rho_c = g->d; a->have |= 1; return 0;
    case C_C: a->c = g->d; a->have |= 2; return 0;
    case C_RATE: a->rate = g->d; a->have |= 4; return 0;
    case C_PHI0: a->phi0 = g->d; a->have |= 8; return 0;
    case C_TAPS: a->taps = g->l; return 0;
    case C_TAP_TIME: a->tap_time = g->d; return 0;
    case C_HEIGHT: a->height = g->d; return 0;
    case C_CELL: a->cell = g->d; return 0;
    case C_CAP: a->cap = g->d; return 0;
    case C_OUT: a->out = g->val; return 0;
    }
    fprintf(stderr, "granflow fit column: '%s' is not an option; accepted: %s\n", g->val,
            "--rho-c, --c, --rate, --phi0, --taps, --tap-time, --height, --cell, --out");
    return -1;
}

int cmd_fit_column(int argc, char **argv)
{
    column_args a = { .taps = 1000, .tap_time = 3.0, .height = 19.5, .cell = 1.0, .cap = 1e4 };
    int pr = gf_parse(&FIT_COLUMN_CMD, argc - 1, argv + 1, column_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    static const char *names[4] = { "--rho-c", "--c", "--rate", "--phi0" };
    for (int q = 0; q < 4; ++q)
        if (!(a.have & (1 << q))) {
            fprintf(stderr, "granflow fit column: %s is required; usage: granflow fit column %s\n", names[q],
                    FIT_COLUMN_CMD.synopsis);
            return 2;
        }
    if (!(a.phi0 < a.rho_c)) {
        fprintf(stderr, "granflow fit column: --phi0 %g is not below --rho-c %g; accepted: a start looser than "
                "close packing\n", a.phi0, a.rho_c);
        return 2;
    }
    const int fill = (int)lround(a.height / a.cell);
    if (fill < 6) {
        fprintf(stderr, "granflow fit column: --height %g over --cell %g gives %d cells; accepted: at least 6 cells "
                "in the bed\n", a.height, a.cell, fill);
        return 2;
    }
    const int nz = fill + 2;
    const double H = fill * a.cell;
    const double s_mid = a.phi0 * 1.0 * 0.5 * H;
    const double eta0 = 0.75 * (a.phi0 / a.rho_c) * s_mid * a.tap_time / a.rate;
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = 2; c.nz = nz; c.width = 2.0 * a.cell; c.height = nz * a.cell; c.periodic_x = 1; c.lid = 1;
    c.p0 = 0.0; c.rho_c = a.rho_c; c.c = a.c; c.eta0 = eta0; c.zeta0 = 0.0; c.rho_s = 1.0; c.g = 1.0;
    c.drive = GF_SCENE_DRIVE_NONE;
    c.viscous_scheme = GF_HYDRO_RKL2; c.eta_max = a.cap * eta0 < 1e30 ? a.cap * eta0 : 1e30; c.rho_max_frac = 0.999999;
    c.empty_inviscid = 1;   /* the bed's surface free of stress (a viscous dilute layer would hold it) */
    c.rho_floor = 0.25 * a.rho_c;   /* the dilute top: forces over at least this mass (else the stiffest cells) */
    size_t bytes = gf_hydro_bytes(&c);
    void *buf = bytes ? malloc(bytes) : NULL;
    float *rho = malloc(sizeof(float) * 2 * (size_t)nz);
    gf_hydro *h = NULL;
    gf_status st = buf && rho ? gf_hydro_init(&h, &c, buf, bytes) : GF_ERR_CAPACITY;
    if (st != GF_OK) {
        fprintf(stderr, "granflow fit column: the column (eta0 %g) could not be set up: %s\n", eta0,
                gf_status_describe(st));
        free(buf); free(rho);
        return 1;
    }
    for (int i = 0; i < 2 * nz; ++i) rho[i] = i / 2 < fill ? (float)a.phi0 : 0.001f;
    st = gf_hydro_set_density(h, rho);
    FILE *fp = a.out ? fopen(a.out, "w") : stdout;
    if (st != GF_OK || !fp) {
        fprintf(stderr, "granflow fit column: %s\n", st != GF_OK ? gf_status_describe(st) : "cannot write --out");
        free(buf); free(rho);
        return 1;
    }
    fprintf(fp, "tap,phi\n");
    long k = 1, capped = 0;
    for (; k <= a.taps; ++k) {
        st = gf_hydro_advance(h, a.tap_time, 100000000);
        if (st != GF_OK) break;
        const long ce = gf_hydro_get_stats(h).clamped_eta;
        if (ce > capped) capped = ce;
        gf_hydro_view v = gf_hydro_get_view(h);
        double mass = 0.0, sum = 0.0;
        for (int iz = 0; iz < nz; ++iz) mass += 0.5 * ((double)v.rho[iz * v.stride] + v.rho[iz * v.stride + 1]) * v.dz;
        const int iref = fill / 3;
        const double top = mass / (0.5 * ((double)v.rho[iref * v.stride] + v.rho[iref * v.stride + 1]));
        int m = 0;
        for (int iz = 0; iz < fill; ++iz) {
            const double zc = (iz + 0.5) * v.dz;
            if (zc < 2.0 || zc > top - 3.0) continue;
            sum += 0.5 * ((double)v.rho[iz * v.stride] + v.rho[iz * v.stride + 1]);
            ++m;
        }
        fprintf(fp, "%ld,%.8g\n", k, m ? sum / m : NAN);
    }
    gf_hydro_stats hs = gf_hydro_get_stats(h);
    fprintf(stderr, "granflow fit column: rho_c %g, c %g, rate %g per tap -> eta0 %g (capped at %g: at most %ld "
            "cells); %ld taps of %g in %ld sub-steps%s%s\n", a.rho_c, a.c, a.rate, eta0, c.eta_max, capped, k - 1,
            a.tap_time, hs.steps,
            st != GF_OK ? "; stopped: " : "", st != GF_OK ? gf_status_describe(st) : "");
    int bad = fp != stdout ? fclose(fp) != 0 : fflush(fp) != 0;
    free(buf); free(rho);
    if (bad) fprintf(stderr, "granflow fit column: writing the curve failed\n");
    return st != GF_OK || bad ? 1 : 0;
}
