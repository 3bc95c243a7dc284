/*
 * DEM benchmarks, one figure a line:
 *   FIGURE VALUE UNIT  cpu="..." simd=LEVEL
 * micro: ns per pair of the contact kernel, ns per particle of the
 * neighbour-list rebuild and of the per-particle pass; macro: particle-steps
 * per second of whole steps on 1 and 2 workers, and of two independent
 * instances at once (the two cores' capacity), and of calls of 1, 10 and
 * 100 steps; the fixed cost of a call (call_setup_us) against a step
 * (step_us); memory: bytes of the plan; machine: the time a cache line
 * takes from one core to the other and back (core_round_trip_ns).
 *
 *   bench_dem [SCENE.ini ...]   (default: tools/scenes/vshake-2000.ini tools/scenes/hshake-2000.ini)
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "granflow/granflow.h"
#include "bench_util.h"
#include "dem/dem_internal.h"
#include "scene_io.h"


static void figure(const char *scene, const char *name, double v, const char *unit) { bench_figure(scene, name, v, unit); }

/* best of several timings of fn, in seconds per call */
#define BEST_OF(reps, calls, stmt) ({ double best_ = 1e30; \
    for (int r_ = 0; r_ < (reps); ++r_) { double t0_ = now(); \
        for (int c_ = 0; c_ < (calls); ++c_) { stmt; } \
        double t_ = (now() - t0_) / (calls); if (t_ < best_) best_ = t_; } best_; })

static double median3(const double *v)
{
    double a = v[0], b = v[1], c = v[2];
    if (a > b) { double t = a; a = b; b = t; }
    if (b > c) { double t = b; b = c; c = t; }
    if (a > b) { double t = a; a = b; b = t; }
    return b;
}

typedef struct lone { gf_dem *d; long steps; double t; } lone;

static void *lone_main(void *p)
{
    lone *l = p;
    double t0 = now();
    gf_dem_step(l->d, l->steps);
    l->t = now() - t0;
    return NULL;
}

/* Steps two instances at once, each on a thread of its own. */
static void run_pair_timed(gf_dem *e[2], long steps, double t[2])
{
    lone l[2] = { { e[0], steps, 0.0 }, { e[1], steps, 0.0 } };
    pthread_t th;
    if (pthread_create(&th, NULL, lone_main, &l[1]) != 0) {
        lone_main(&l[1]);
        lone_main(&l[0]);
    } else {
        lone_main(&l[0]);
        pthread_join(th, NULL);
    }
    t[0] = l[0].t;
    t[1] = l[1].t;
}

static void run_pair(gf_dem *e[2], long steps)
{
    double t[2];
    run_pair_timed(e, steps, t);
}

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
    gf_pstate cur = gf_dem_cur(d), alt = gf_dem_alt(d);
    double t = BEST_OF(5, 200, gf_dem_pair_forces(d, &cur, d->seg_lo[0], d->seg_hi[0], d->mu, &contacts));
    figure(name, "contact_kernel_ns_per_pair", 1e9 * t / d->npairs, "ns");
    gf_wall_state ws = gf_dem_walls_at(d, d->step);
    t = BEST_OF(5, 200, gf_dem_particle_pass(d, &cur, &alt, 0, d->np, &ws, 1, 0, 0));
    figure(name, "particle_pass_ns_per_particle", 1e9 * t / s->count, "ns");
    t = BEST_OF(5, 50, gf_dem_rebuild(d, 1));
    figure(name, "rebuild_ns_per_particle", 1e9 * t / s->count, "ns");
    /* the fixed cost of a stepping call: setting up the team (and keeping
     * the state a failed call returns to) */
    t = BEST_OF(5, 200, gf_dem_team_begin(d, 1));
    figure(name, "call_setup_us", 1e6 * t, "us");
    t = BEST_OF(3, 5, gf_dem_step(d, 100)) / 100.0;
    figure(name, "step_us", 1e6 * t, "us");

    /* whole driven steps, three ways, interleaved and repeated (the machine
     * is shared: its speed drifts within a run):
     *   threads1  one instance on one worker
     *   threads2  the same instance on a team of two
     *   two_instances  two independent instances at once, one a core: what
     *             the two cores deliver to perfectly parallel work just then,
     *             the ceiling of threads2 (capacity = two_instances/threads1)
     * Both instances start from the same settled state. */
    void *buf2 = malloc(bytes);
    gf_dem *e[2];
    if (!buf2 || gf_dem_init(&e[0], s, buf, bytes) != GF_OK || gf_dem_init(&e[1], s, buf2, bytes) != GF_OK ||
        gf_dem_place_lattice(e[0]) != GF_OK || gf_dem_place_lattice(e[1]) != GF_OK)
        return 1;
    const long steps = 30000;
    run_pair(e, gf_scene_settle_steps(s));
    enum { REPS = 3 };
    double r1[REPS], r2[REPS], rc[REPS];
    for (int rep = 0; rep < REPS; ++rep) {
        double t0 = now();
        gf_dem_step(e[0], steps);
        r1[rep] = (double)steps * s->count / (now() - t0);
        t0 = now();
        gf_dem_step_threads(e[0], steps, 2);
        r2[rep] = (double)steps * s->count / (now() - t0);
        double tt[2];
        run_pair_timed(e, steps, tt);
        rc[rep] = (double)steps * s->count / tt[0] + (double)steps * s->count / tt[1];
    }
    double m1 = median3(r1), m2 = median3(r2), mc = median3(rc);

    /* What a team step costs beyond its work: the same scene cut to 40 disks
     * (the box narrowed with it), so a step is almost all barrier and
     * crossings. overhead = t2 - t1 / 2 for the small bed; with it, the
     * fastest two workers can be on this scene is t1 / (t1 / 2 + overhead),
     * whatever the step's work is split into (a halo that saves crossings
     * adds work in proportion). */
    gf_scene small = *s;
    small.count = 40;
    small.width = s->width * 40.0 / s->count < 5.0 ? 5.0 : s->width * 40.0 / s->count;
    void *buf3 = malloc(gf_dem_bytes(&small));
    gf_dem *f;
    if (buf3 && gf_dem_init(&f, &small, buf3, gf_dem_bytes(&small)) == GF_OK && gf_dem_place_lattice(f) == GF_OK) {
        const long fsteps = 100000;
        gf_dem_step(f, gf_scene_settle_steps(&small));
        double o[REPS];
        for (int rep = 0; rep < REPS; ++rep) {
            double t0 = now();
            gf_dem_step(f, fsteps);
            double a = now() - t0;
            t0 = now();
            gf_dem_step_threads(f, fsteps, 2);
            double b = now() - t0;
            o[rep] = (b - a / 2) / fsteps;
        }
        double ov = median3(o), t1 = s->count / m1;
        figure(name, "team_step_overhead_us", 1e6 * ov, "us");
        figure(name, "step_us_threads1", 1e6 * t1, "us");
        figure(name, "speedup_threads2_bound", t1 / (t1 / 2 + ov), "x");
    }
    free(buf3);
    figure(name, "particle_steps_per_s_threads1", m1, "1/s");
    figure(name, "particle_steps_per_s_threads2", m2, "1/s");
    figure(name, "particle_steps_per_s_two_instances", mc, "1/s");
    figure(name, "speedup_threads2", m2 / m1, "x");
    figure(name, "two_core_capacity", mc / m1, "x");
    figure(name, "threads2_share_of_capacity", (m2 / m1) / (mc / m1), "");

    /* calls of 1, 10 and 100 steps, as a control loop makes them, against
     * the long calls above: what a call costs beyond its steps shows here on
     * a quiet machine; the fixed part of it (gf_dem_team_begin, which keeps
     * the state for a failed call to return to) is timed alone above */
    const long short_steps = 3000;
    const int lens[3] = { 1, 10, 100 };
    for (int q = 0; q < 3; ++q) {
        double r[REPS];
        for (int rep = 0; rep < REPS; ++rep) {
            double t0 = now();
            for (long c = 0; c < short_steps / lens[q]; ++c) gf_dem_step(e[0], lens[q]);
            r[rep] = (double)short_steps * s->count / (now() - t0);
        }
        char fig[64];
        snprintf(fig, sizeof fig, "particle_steps_per_s_calls_of_%d", lens[q]);
        figure(name, fig, median3(r), "1/s");
    }
    free(buf2);
    free(buf);
    scene_free(&sf);
    return 0;
}

/* The time for a cache line to go from one core to the other and back:
 * two threads take turns writing a counter on a line of its own and
 * waiting for the other's. A team step crosses cores at least twice (its
 * barrier, the boundary particles): on a machine where this is a
 * microsecond, a step of a few microseconds per worker cannot scale. */
typedef struct bounce { _Alignas(64) _Atomic long v; } bounce;
static bounce bounce_line[2];
enum { BOUNCES = 200000 };
static void *bounce_main(void *p)
{
    const int t = (int)(intptr_t)p;
    for (long i = 1; i <= BOUNCES; ++i) {
        if (t == 0) {
            atomic_store(&bounce_line[0].v, i);
            while (atomic_load(&bounce_line[1].v) < i) {}
        } else {
            while (atomic_load(&bounce_line[0].v) < i) {}
            atomic_store(&bounce_line[1].v, i);
        }
    }
    return NULL;
}

static void core_round_trip(void)
{
    pthread_t th;
    atomic_store(&bounce_line[0].v, 0);
    atomic_store(&bounce_line[1].v, 0);
    if (pthread_create(&th, NULL, bounce_main, (void *)(intptr_t)1) != 0) return;
    double t0 = now();
    bounce_main((void *)(intptr_t)0);
    double t = now() - t0;
    pthread_join(th, NULL);
    figure("machine", "core_round_trip_ns", 1e9 * t / BOUNCES, "ns");
}

int main(int argc, char **argv)
{
    read_cpu();
    core_round_trip();
    const char *def[] = { "tools/scenes/vshake-2000.ini", "tools/scenes/hshake-2000.ini" };
    int rc = 0;
    if (argc > 1)
        for (int i = 1; i < argc; ++i) rc |= bench_scene(argv[i]);
    else
        for (int i = 0; i < 2; ++i) rc |= bench_scene(def[i]);
    return rc;
}
