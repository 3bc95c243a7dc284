/*
 * Cost of the mixing stage, one figure a line:
 *   mix.FIGURE VALUE UNIT  cpu="..." simd=LEVEL
 * On a flow the size of vshake-2000's fields (50 x 80 cells, 100 phase
 * frames of a period 7): a double gyre stretched over the bed, its
 * separatrix swaying with the phase, top speed about 1.
 *   bytes                         gf_mix_bytes
 *   ns_per_tracer_step            one RK4 step of one tracer, no noise
 *   ns_per_tracer_step_noise      the same with the Euler-Maruyama kick
 *   ns_per_ftle_seed_period       one period of one FTLE seed (5 points)
 *   ns_per_index                  the Lacey index, per tracer
 * The best of three repetitions (the machine is shared).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "granflow/granflow.h"
#include "bench_util.h"

static void figure(const char *name, double v, const char *unit) { bench_figure("mix", name, v, unit); }

int main(void)
{
    read_cpu();
    enum { NX = 50, NY = 80, F = 100, N = 20000, STEPS = 40 };
    const double PI = 3.14159265358979323846;
    float *vx = malloc(sizeof(float) * NX * NY * F), *vy = malloc(sizeof(float) * NX * NY * F);
    for (int k = 0; k < F; ++k) {
        double e = 0.25 * sin(2.0 * PI * (k + 0.5) / F);
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) {
                double x = 2.0 * (i + 0.5) / NX, y = (j + 0.5) / NY;
                double f = e * x * x + (1 - 2 * e) * x, df = 2 * e * x + 1 - 2 * e;
                vx[(k * NY + j) * NX + i] = (float)(-PI * 0.3 * sin(PI * f) * cos(PI * y) * 25.0);
                vy[(k * NY + j) * NX + i] = (float)(PI * 0.3 * cos(PI * f) * sin(PI * y) * df * 40.0 / 25.0 * 25.0 / 40.0);
            }
    }
    gf_mix_flow_desc d = { 0 };
    d.nx = NX; d.ny = NY; d.frames = F; d.cx = 1.0f; d.cy = 1.0f; d.period = 7.0f;
    d.vx = vx; d.vy = vy; d.sample_cell = 2.5f; d.diffusivity = 0.05f; d.seed = 3;
    size_t bytes = gf_mix_bytes(&d);
    void *buf = malloc(bytes);
    gf_mixer *m;
    if (gf_mix_init(&m, &d, buf, bytes, NULL) != GF_OK) { fprintf(stderr, "bench_mix: init failed\n"); return 1; }
    figure("bytes", (double)bytes, "B");
    float *x = malloc(sizeof(float) * N), *y = malloc(sizeof(float) * N), *lam = malloc(sizeof(float) * 2000);
    uint8_t *col = malloc(N);
    gf_mix_seed(m, x, y, N);
    gf_mix_colour_halves(m, x, y, N, 0, col);
    double best[4] = { 1e30, 1e30, 1e30, 1e30 };
    for (int rep = 0; rep < 3; ++rep) {
        double t = now();
        gf_mix_advect(m, x, y, N, &(gf_mix_advect_desc){ .t0 = 0.0, .periods = 2, .steps = STEPS, .noise = 0 });
        t = now() - t;
        if (t < best[0]) best[0] = t;
        t = now();
        gf_mix_advect(m, x, y, N, &(gf_mix_advect_desc){ .t0 = 0.0, .periods = 2, .steps = STEPS, .noise = 1 });
        t = now() - t;
        if (t < best[1]) best[1] = t;
        t = now();
        gf_mix_ftle(m, x, y, 2000, &(gf_mix_ftle_desc){ .t0 = 0.0, .periods = 2, .steps = STEPS, .delta = 0.05f }, lam);
        t = now() - t;
        if (t < best[2]) best[2] = t;
        double l, s;
        t = now();
        for (int q = 0; q < 20; ++q) gf_mix_indices(m, x, y, col, N, &l, &s);
        t = now() - t;
        if (t < best[3]) best[3] = t;
    }
    figure("ns_per_tracer_step", 1e9 * best[0] / (2.0 * STEPS * N), "ns");
    figure("ns_per_tracer_step_noise", 1e9 * best[1] / (2.0 * STEPS * N), "ns");
    figure("ns_per_ftle_seed_period", 1e9 * best[2] / (2.0 * 2000), "ns");
    figure("ns_per_index", 1e9 * best[3] / (20.0 * N), "ns");
    free(vx); free(vy); free(buf); free(x); free(y); free(lam); free(col);
    return 0;
}
