/*
 * Cost of the field accumulation against the particle step, one figure a line:
 *   FIGURE VALUE UNIT  cpu="..." simd=LEVEL
 * sample_ns_per_particle: one gf_fields_sample call per particle;
 * step_ns_per_particle: one whole driven step per particle (one worker);
 * and per shaking cycle, at the rate granflow run samples with --out (five
 * samples a frame), the seconds of accumulation and of stepping and their ratio.
 *
 *   bench_fields [SCENE.ini ...]   (default: tools/scenes/vshake-2000.ini)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "granflow/granflow.h"
#include "bench_util.h"
#include "scene_io.h"


static void figure(const char *scene, const char *name, double v, const char *unit) { bench_figure(scene, name, v, unit); }

static int bench_scene(const char *path)
{
    char err[2048];
    scene_file sf;
    if (scene_load(&sf, path, NULL, 0, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
    const gf_scene *s = &sf.s;
    size_t bytes = gf_dem_bytes(s), fb = gf_fields_bytes(s);
    void *buf = malloc(bytes), *fbuf = malloc(fb);
    gf_dem *d;
    gf_fields *f;
    if (!buf || !fbuf || gf_dem_init(&d, s, buf, bytes) != GF_OK || gf_dem_place_lattice(d) != GF_OK ||
        gf_fields_init(&f, s, fbuf, fb) != GF_OK) {
        fprintf(stderr, "%s: cannot set up\n", path);
        return 1;
    }
    figure(s->name, "fields_bytes", (double)fb, "bytes");
    gf_dem_step(d, gf_scene_settle_steps(s) + 5000);
    const long per = gf_scene_cycle_steps(s);
    long every = per / (5L * s->frames_per_cycle);
    if (every < 1) every = 1;
    /* interleaved: a block of steps, then a block of samples, three times;
     * the best of each (the machine is shared) */
    double best_step = 1e30, best_sample = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
        double t0 = now();
        gf_dem_step(d, 5000);
        double ts = (now() - t0) / 5000;
        t0 = now();
        int added;
        for (int k = 0; k < 200; ++k) gf_fields_sample(f, d, &added);
        double tf = (now() - t0) / 200;
        if (ts < best_step) best_step = ts;
        if (tf < best_sample) best_sample = tf;
    }
    figure(s->name, "step_ns_per_particle", 1e9 * best_step / s->count, "ns");
    figure(s->name, "sample_ns_per_particle", 1e9 * best_sample / s->count, "ns");
    figure(s->name, "samples_per_cycle", (double)(per / every), "");
    figure(s->name, "stepping_s_per_cycle", best_step * per, "s");
    figure(s->name, "fields_s_per_cycle", best_sample * (per / every), "s");
    figure(s->name, "fields_share_of_step", best_sample * (per / every) / (best_step * per), "");
    free(fbuf);
    free(buf);
    scene_free(&sf);
    return 0;
}

int main(int argc, char **argv)
{
    read_cpu();
    int rc = 0;
    if (argc > 1)
        for (int i = 1; i < argc; ++i) rc |= bench_scene(argv[i]);
    else
        rc = bench_scene("tools/scenes/vshake-2000.ini");
    return rc;
}
