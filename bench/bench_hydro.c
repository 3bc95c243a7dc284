/*
 * Cost of the hydrodynamic stepper, one figure a line:
 *   hydro.FIGURE VALUE UNIT  cpu="..." simd=LEVEL
 * On a vshake-like bed (50 x 40 cells on 50 x 80, open top, p0 1,
 * rho_c 0.85, c 0.15, eta0 = zeta0 0.1, rho_s 4/pi, vertical drive Gamma 2
 * at period 7; the mass of 2000 unit disks), after one settled cycle:
 *   bytes_plain, bytes_rkl2        gf_hydro_bytes
 *   plain_ns_per_cell_step         one plain sub-step per cell
 *   rkl2_ns_per_cell_step          one RKL2 super-step per cell (s stages)
 *   rkl2_ns_per_cell_eval          the same per viscous evaluation
 *   plain_s_per_cycle, rkl2_s_per_cycle   one shaking period, wall time
 *   *_substeps_per_cycle, rkl2_stages     the work behind it
 * The best of three repetitions (the machine is shared).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "granflow/granflow.h"
#include "bench_util.h"


static void figure(const char *name, double v, const char *unit) { bench_figure("hydro", name, v, unit); }

static gf_hydro_config vshake(gf_hydro_scheme scheme)
{
    gf_hydro_config c = gf_hydro_config_defaults();   /* 50 x 40 on 50 x 80, vshake material */
    c.drive = GF_SCENE_DRIVE_VERTICAL; c.gamma = 2.0; c.period = 7.0;
    c.viscous_scheme = scheme;
    return c;
}

/* 2000 unit disks (solid area 2000 pi/4) as a bed of solid fraction 0.75 */
static void bed(gf_hydro *h, const gf_hydro_config *c)
{
    static float rho[50 * 40];
    double area = 2000.0 * 3.14159265358979323846 / 4.0, dz = c->height / c->nz;
    double top = area / (0.75 * c->width);
    for (int k = 0; k < c->nz; ++k) {
        double z0 = k * dz, f = top >= z0 + dz ? 1.0 : (top > z0 ? (top - z0) / dz : 0.0);
        for (int i = 0; i < c->nx; ++i) rho[k * c->nx + i] = (float)(0.75 * f);
    }
    gf_hydro_set_density(h, rho);
}

static int run(gf_hydro_scheme scheme, const char *tag)
{
    gf_hydro_config c = vshake(scheme);
    size_t n = gf_hydro_bytes(&c);
    void *buf = malloc(n);
    gf_hydro *h;
    if (!buf || gf_hydro_init(&h, &c, buf, n) != GF_OK) { fprintf(stderr, "cannot set up\n"); return 1; }
    char name[64];
    snprintf(name, sizeof name, "bytes_%s", tag);
    figure(name, (double)n, "bytes");
    bed(h, &c);
    gf_status st = gf_hydro_advance(h, c.period, 100000000);   /* one cycle to settle */
    if (st != GF_OK) { fprintf(stderr, "%s: settling: %s\n", tag, gf_status_str(st)); return 1; }
    const double cells = (double)c.nx * c.nz;
    double best_cycle = 1e30, best_step = 1e30, best_eval = 1e30;
    long sub = 0, stages = 0;
    for (int rep = 0; rep < 3; ++rep) {
        gf_hydro_stats a = gf_hydro_get_stats(h);
        double t0 = now();
        st = gf_hydro_advance(h, c.period, 100000000);
        double wall = now() - t0;
        if (st != GF_OK) { fprintf(stderr, "%s: %s\n", tag, gf_status_str(st)); return 1; }
        gf_hydro_stats b = gf_hydro_get_stats(h);
        long steps = b.steps - a.steps, evals = b.rhs_evals - a.rhs_evals;
        if (wall < best_cycle) {
            best_cycle = wall;
            sub = steps;
            stages = b.rkl_stages;
        }
        if (wall / (steps * cells) < best_step) best_step = wall / (steps * cells);
        if (wall / (evals * cells) < best_eval) best_eval = wall / (evals * cells);
    }
    snprintf(name, sizeof name, "%s_ns_per_cell_step", tag);
    figure(name, 1e9 * best_step, "ns");
    if (scheme == GF_HYDRO_RKL2) {
        figure("rkl2_ns_per_cell_eval", 1e9 * best_eval, "ns");
        figure("rkl2_stages", (double)stages, "stages");
    }
    snprintf(name, sizeof name, "%s_substeps_per_cycle", tag);
    figure(name, (double)sub, "steps");
    snprintf(name, sizeof name, "%s_s_per_cycle", tag);
    figure(name, best_cycle, "s");
    free(buf);
    return 0;
}

int main(void)
{
    read_cpu();
    int bad = run(GF_HYDRO_PLAIN, "plain");
    bad |= run(GF_HYDRO_RKL2, "rkl2");
    return bad;
}
