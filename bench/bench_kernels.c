/*
 * The kernels specialised to a scene against the general kernel
 * (solver.general_kernel = 1) on the same scene, side by side: for the
 * reference scene vshake-2000 as given and as frictionless, monodisperse
 * (diameter 1) and both, the particle-steps per second of each, measured
 * interleaved (rounds of A then B, best of the rounds), their ratio, the
 * bytes each needs, and whether both ended with the same bits.
 *
 *   bench_kernels [SCENE.ini] [ROUNDS]   (default tools/scenes/vshake-2000.ini, 5)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "bench_util.h"
#include "scene_io.h"

typedef struct inst { gf_dem *d; void *buf; } inst;

static inst make(const gf_scene *s)
{
    inst v = { NULL, NULL };
    size_t n = gf_dem_bytes(s);
    v.buf = malloc(n);
    if (!v.buf || gf_dem_init(&v.d, s, v.buf, n) != GF_OK || gf_dem_place_lattice(v.d) != GF_OK) {
        fprintf(stderr, "bench_kernels: cannot set up %s\n", s->name);
        exit(1);
    }
    return v;
}

static int same_state(const gf_dem *a, const gf_dem *b)
{
    gf_dem_view va = gf_dem_get_view(a), vb = gf_dem_get_view(b);
    for (int p = 0; p < va.n; ++p) {
        int i = va.slot[p], j = vb.slot[p];
        if (va.x[i] != vb.x[j] || va.y[i] != vb.y[j] || va.vx[i] != vb.vx[j] || va.vy[i] != vb.vy[j] ||
            gf_dem_view_w(&va, i) != gf_dem_view_w(&vb, j))
            return 0;
    }
    return gf_dem_get_stats(a).ke == gf_dem_get_stats(b).ke;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "tools/scenes/vshake-2000.ini";
    const int rounds = argc > 2 ? atoi(argv[2]) : 5;
    read_cpu();
    scene_file sf;
    char err[2048];
    if (scene_load(&sf, path, NULL, 0, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
    static const char *names[4] = { "as_given", "frictionless", "monodisperse", "mono_frictionless" };
    for (int v = 0; v < 4; ++v) {
        gf_scene s = sf.s;
        if (v & 1) { s.mu = 0.0; s.kt = 0.0; s.gamma_t = 0.0; }
        if (v & 2) { s.diameter_min = s.diameter_max = 1.0; }
        s.dt = s.dt < gf_dem_dt_limit(&s) ? s.dt : gf_dem_dt_limit(&s);
        gf_scene g = s;
        g.general_kernel = 1;
        inst a = make(&s), b = make(&g);
        const long chunk = 2000;
        /* settle into a bed first, the same for both */
        long settle = gf_scene_settle_steps(&s);
        if (gf_dem_step(a.d, settle) != GF_OK || gf_dem_step(b.d, settle) != GF_OK) return 1;
        double best_a = 1e30, best_b = 1e30;
        for (int r = 0; r < rounds; ++r) {
            double t0 = now();
            if (gf_dem_step(a.d, chunk) != GF_OK) return 1;
            double t1 = now();
            if (gf_dem_step(b.d, chunk) != GF_OK) return 1;
            double t2 = now();
            if (t1 - t0 < best_a) best_a = t1 - t0;
            if (t2 - t1 < best_b) best_b = t2 - t1;
        }
        char pre[160];
        snprintf(pre, sizeof pre, "kernels.%s", names[v]);
        const double n = (double)s.count * chunk;
        bench_figure(pre, "specialised_steps_per_s", n / best_a, "particle-steps/s");
        bench_figure(pre, "general_steps_per_s", n / best_b, "particle-steps/s");
        bench_figure(pre, "speedup", best_b / best_a, "x");
        bench_figure(pre, "specialised_bytes", (double)gf_dem_bytes(&s), "B");
        bench_figure(pre, "general_bytes", (double)gf_dem_bytes(&g), "B");
        bench_figure(pre, "same_bits", same_state(a.d, b.d), "bool");
        free(a.buf);
        free(b.buf);
    }
    scene_free(&sf);
    return 0;
}
