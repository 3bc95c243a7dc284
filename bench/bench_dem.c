/*
 * DEM benchmarks, one figure a line:
 *   FIGURE VALUE UNIT  cpu="..." simd=LEVEL
 * micro: ns per pair of the contact kernel, ns per particle of the
 * neighbour-list rebuild and of the per-particle pass; macro: particle-steps
 * per second of whole steps on 1 and 2 workers; memory: bytes of the plan.
 *
 *   bench_dem [SCENE.ini ...]   (default: scenes/vshake-2000.ini scenes/hshake-2000.ini)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "granflow/granflow.h"
#include "dem/dem_internal.h"
#include "scene_io.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char cpu[128] = "unknown";

static void read_cpu(void)
{
    FILE *fp = fopen("/proc/cpuinfo", "r");
    char line[512];
    if (!fp) return;
    while (fgets(line, sizeof line, fp)) {
        if (!strncmp(line, "model name", 10)) {
            char *c = strchr(line, ':');
            if (c) {
                snprintf(cpu, sizeof cpu, "%s", c + 2);
                cpu[strcspn(cpu, "\n")] = '\0';
            }
            break;
        }
    }
    fclose(fp);
}

static void figure(const char *scene, const char *name, double v, const char *unit)
{
    printf("%s.%s %.4g %s cpu=\"%s\" simd=%s\n", scene, name, v, unit, cpu, gf_simd_level());
    fflush(stdout);
}

/* best of several timings of fn, in seconds per call */
#define BEST_OF(reps, calls, stmt) ({ double best_ = 1e30; \
    for (int r_ = 0; r_ < (reps); ++r_) { double t0_ = now(); \
        for (int c_ = 0; c_ < (calls); ++c_) { stmt; } \
        double t_ = (now() - t0_) / (calls); if (t_ < best_) best_ = t_; } best_; })

static int bench_scene(const char *path)
{
    char err[2048];
    scene_file sf;
    if (scene_load(&sf, path, NULL, 0, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
    const gf_scene *s = &sf.s;
    size_t bytes = gf_dem_bytes(s);
    void *buf = malloc(bytes);
    gf_dem *d;
    if (!buf || gf_dem_init(&d, s, buf, bytes) != GF_OK || gf_dem_place_lattice(d) != GF_OK) {
        fprintf(stderr, "%s: cannot set up\n", path);
        return 1;
    }
    const char *name = s->name;
    figure(name, "plan_bytes_total", (double)bytes, "bytes");
    figure(name, "plan_bytes_per_particle", (double)bytes / s->count, "bytes");
    /* a dense, touching state: settle 60000 steps (8.4 time units) */
    gf_dem_step(d, 60000);
    gf_dem_stats st = gf_dem_get_stats(d);
    figure(name, "pairs_per_particle", (double)st.pairs / s->count, "pairs");
    figure(name, "contacts_per_particle", (double)st.contacts / s->count, "contacts");

    int contacts = 0;
    double t = BEST_OF(5, 200, gf_dem_pair_forces(d, 0, d->npairs_pad, &contacts));
    figure(name, "contact_kernel_ns_per_pair", 1e9 * t / d->npairs, "ns");
    gf_wall_state ws = gf_dem_walls_at(d, d->step);
    t = BEST_OF(5, 200, gf_dem_particle_pass(d, 0, d->np, &ws, 1, 0));
    figure(name, "particle_pass_ns_per_particle", 1e9 * t / s->count, "ns");
    t = BEST_OF(5, 50, gf_dem_rebuild(d));
    figure(name, "rebuild_ns_per_particle", 1e9 * t / s->count, "ns");

    /* whole driven steps: every team size starts from the same settled
     * state (a fresh instance, same seed, same bits) and runs the same 1.2
     * cycles, so the figures compare like with like */
    for (int threads = 1; threads <= 2; ++threads) {
        gf_dem *e;
        if (gf_dem_init(&e, s, buf, bytes) != GF_OK || gf_dem_place_lattice(e) != GF_OK) return 1;
        gf_dem_step(e, gf_scene_settle_steps(s));
        const long steps = 60000;
        double t0 = now();
        gf_dem_step_threads(e, steps, threads);
        double dt = now() - t0;
        char fig[64];
        snprintf(fig, sizeof fig, "particle_steps_per_s_threads%d", threads);
        figure(name, fig, (double)steps * s->count / dt, "1/s");
    }
    free(buf);
    scene_free(&sf);
    return 0;
}

int main(int argc, char **argv)
{
    read_cpu();
    const char *def[] = { "scenes/vshake-2000.ini", "scenes/hshake-2000.ini" };
    int rc = 0;
    if (argc > 1)
        for (int i = 1; i < argc; ++i) rc |= bench_scene(argv[i]);
    else
        for (int i = 0; i < 2; ++i) rc |= bench_scene(def[i]);
    return rc;
}
