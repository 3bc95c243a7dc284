/* granflow run: the particle solver from a scene file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "commands.h"
#include "fields_out.h"
#include "fileutil.h"
#include "particles_io.h"
#include "scene_io.h"

double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct run_args {
    const char *scene, *dump, *out;
    char *sets[64];
    int nsets, quiet, threads;
} run_args;

static int parse_args(run_args *a, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    a->threads = 1;
    for (int i = 0; i < argc; ++i) {
        const char *s = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(s, "--set") && more) {
            if (a->nsets == 64) { fprintf(stderr, "granflow run: more than 64 --set options\n"); return -1; }
            a->sets[a->nsets++] = argv[++i];
        } else if (!strcmp(s, "--dump") && more) a->dump = argv[++i];
        else if (!strcmp(s, "--out") && more) a->out = argv[++i];
        else if (!strcmp(s, "--quiet")) a->quiet = 1;
        else if (!strcmp(s, "--threads") && more) {
            char *end;
            long t = strtol(argv[++i], &end, 10);
            if (*end || t < 1 || t > 64) {
                fprintf(stderr, "granflow run: --threads '%s'; accepted: an integer in 1 .. 64\n", argv[i]);
                return -1;
            }
            a->threads = (int)t;
        }
        else if (s[0] == '-') {
            fprintf(stderr, "granflow run: unknown option '%s' (or it lacks its value); accepted: "
                    "--set section.key=value, --dump FILE, --out DIR, --threads N, --quiet\n", s);
            return -1;
        } else if (!a->scene) a->scene = s;
        else { fprintf(stderr, "granflow run: a second scene '%s'; accepted: one SCENE.ini\n", s); return -1; }
    }
    if (!a->scene) { fprintf(stderr, "granflow run: no scene given; usage: granflow run SCENE.ini [options]\n"); return -1; }
    return 0;
}

/* Builds a solver for the scene in a fresh buffer; prints why on failure. */
static gf_dem *make_solver(scene_file *sf, void **buf_out)
{
    char err[2048];
    const gf_scene *s = &sf->s;
    size_t bytes = gf_dem_bytes(s);
    void *buf = malloc(bytes);
    gf_dem *dem = NULL;
    if (!buf) { fprintf(stderr, "granflow: cannot allocate %zu bytes\n", bytes); return NULL; }
    gf_status st = gf_dem_init(&dem, s, buf, bytes);
    if (st == GF_ERR_UNSTABLE) {
        char where[600];
        double dm = 0.5 * (s->diameter_min + s->diameter_max);
        double mean_mass = s->areal_density * 3.14159265358979 * 0.25 * dm * dm;
        fprintf(stderr, "%s: run.dt = %g exceeds the contact law's stability limit %.4g (2 / omega_n of the "
                "lightest pair); accepted: dt <= %.4g (t_c / 50 = %.4g is the usual choice)\n",
                scene_where(sf, "run.dt", where, sizeof where), s->dt, gf_dem_dt_limit(s), gf_dem_dt_limit(s),
                gf_contact_time(s->kn, s->gamma_n, mean_mass, mean_mass) / 50.0);
        free(buf);
        return NULL;
    }
    if (st != GF_OK) {
        fprintf(stderr, "%s: solver init failed: %s\n", sf->ini.path, gf_status_describe(st));
        free(buf);
        return NULL;
    }
    if (s->placement == GF_PLACE_LATTICE) {
        st = gf_dem_place_lattice(dem);
        if (st != GF_OK) {
            fprintf(stderr, "%s: the lattice does not fit the container\n", sf->ini.path);
            free(buf);
            return NULL;
        }
    } else {
        particle_set ps;
        if (particles_read(&ps, sf->particle_file, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            free(buf);
            return NULL;
        }
        int bad[2];
        char where[600];
        scene_where(sf, "particles.file", where, sizeof where);
        if (ps.n != s->count) {
            fprintf(stderr, "%s: %s holds %d particles but particles.count = %d; accepted: equal counts\n",
                    where, sf->particle_file, ps.n, s->count);
            particles_free(&ps); free(buf);
            return NULL;
        }
        st = gf_dem_set_particles(dem, ps.n, ps.x, ps.y, ps.vx, ps.vy, ps.w, ps.d, 0.01f, bad);
        if (st != GF_OK) {
            if (st == GF_ERR_OVERLAP)
                fprintf(stderr, "%s:%d: particles %d and %d (data lines %d and %d) overlap by more than 1%% "
                        "of a diameter; accepted: overlaps <= 0.01\n", sf->particle_file, ps.line[bad[1]], bad[0],
                        bad[1], ps.line[bad[0]], ps.line[bad[1]]);
            else if (st == GF_ERR_ARG && bad[0] >= 0) {
                int i = bad[0];
                float dmin = (float)s->diameter_min, dmax = (float)s->diameter_max;
                if (!(ps.d[i] >= dmin * (1.0f - 1e-6f) && ps.d[i] <= dmax * (1.0f + 1e-6f)))
                    fprintf(stderr, "%s:%d: particle %d has diameter %g; accepted: diameters in "
                            "[particles.diameter_min, particles.diameter_max] = [%g, %g]\n",
                            sf->particle_file, ps.line[i], i, ps.d[i], s->diameter_min, s->diameter_max);
                else if (s->height > 0)
                    fprintf(stderr, "%s:%d: particle %d at (%g, %g) with diameter %g does not lie inside the "
                            "container; accepted: disks within [0, %g] x [0, %g] (1%% overlap allowed)\n",
                            sf->particle_file, ps.line[i], i, ps.x[i], ps.y[i], ps.d[i], s->width, s->height);
                else
                    fprintf(stderr, "%s:%d: particle %d at (%g, %g) with diameter %g does not lie inside the "
                            "container; accepted: disks within [0, %g] x [0, inf) (1%% overlap allowed)\n",
                            sf->particle_file, ps.line[i], i, ps.x[i], ps.y[i], ps.d[i], s->width);
            }
            else if (st == GF_ERR_CAPACITY)
                fprintf(stderr, "%s: some particle has more than solver.neighbors = %d neighbours; accepted: a "
                        "larger solver.neighbors (at most 1024) for crowded or very polydisperse packings\n",
                        sf->particle_file, s->neighbors);
            else
                fprintf(stderr, "%s: particles rejected: %s\n", sf->particle_file, gf_status_describe(st));
            particles_free(&ps); free(buf);
            return NULL;
        }
        particles_free(&ps);
    }
    *buf_out = buf;
    return dem;
}

int cmd_run(int argc, char **argv)
{
    run_args a;
    char err[2048];
    if (parse_args(&a, argc, argv)) return 2;
    scene_file sf;
    if (scene_load(&sf, a.scene, a.sets, a.nsets, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        scene_free(&sf);
        return 2;
    }
    if (a.out && file_mkdirs(a.out, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&sf); return 2; }
    void *buf = NULL;
    gf_dem *dem = make_solver(&sf, &buf);
    if (!dem) { scene_free(&sf); return 2; }
    const gf_scene *s = &sf.s;
    long settle = gf_scene_settle_steps(s), per = gf_scene_cycle_steps(s);
    long total = settle + per * (long)s->cycles;
    /* fields: with --out, sampled in the driven phase so that every frame of
     * every cycle gets about five samples */
    gf_fields *fld = NULL;
    void *fbuf = NULL;
    long every = 0;
    double t_fields = 0.0;
    long samples = 0;
    if (a.out) {
        size_t fb = gf_fields_bytes(s);
        fbuf = fb ? malloc(fb) : NULL;
        if (!fbuf || gf_fields_init(&fld, s, fbuf, fb) != GF_OK) {
            fprintf(stderr, "%s: cannot set up the field accumulator (%zu bytes)\n", a.scene, fb);
            free(fbuf); free(buf); scene_free(&sf);
            return 2;
        }
        every = per / (5L * (s->drive == GF_DRIVE_NONE ? 1 : s->frames_per_cycle));
        if (every < 1) every = 1;
    }
    double t0 = now_seconds(), last = t0;
    long done = 0;
    gf_status st = gf_dem_step_threads(dem, 0, a.threads);
    const long chunk = 1000;
    while (st == GF_OK && done < total) {
        long k = total - done < chunk ? total - done : chunk;
        if (fld && done + k > settle) {             /* stop at the next sample */
            long next = done < settle ? settle + every : done + every - (done - settle) % every;
            if (next - done < k) k = next - done;
        }
        st = gf_dem_step_threads(dem, k, a.threads);
        if (st != GF_OK) break;
        done += k;
        if (fld && done > settle && (done - settle) % every == 0) {
            double ts = now_seconds();
            int added = 0;
            st = gf_fields_sample(fld, dem, &added);
            samples += added;
            t_fields += now_seconds() - ts;
            if (st != GF_OK) break;
        }
        double t = now_seconds();
        if (!a.quiet && t - last > 1.0) {
            double rate = (double)done * s->count / (t - t0);
            long cyc = done > settle ? (done - settle) / per : 0;
            fprintf(stderr, "\r%s: %s, cycle %ld/%d, %.3g particle-steps/s, %.0f s left   ", s->name,
                    done <= settle ? "settling" : "driven", cyc, s->cycles, rate,
                    (double)(total - done) * s->count / rate);
            last = t;
        }
    }
    double wall = now_seconds() - t0;
    if (!a.quiet && wall > 1.0) fprintf(stderr, "\n");
    gf_dem_stats ds = gf_dem_get_stats(dem);
    if (st == GF_ERR_CAPACITY)
        fprintf(stderr, "%s: run stopped at step %ld: a particle has more than solver.neighbors = %d neighbours; "
                "accepted: a larger solver.neighbors (at most 1024)\n", a.scene, ds.step, s->neighbors);
    else if (st != GF_OK)
        fprintf(stderr, "%s: run stopped at step %ld: %s (%s)\n", a.scene, ds.step, gf_status_str(st),
                gf_status_describe(st));
    double dmean = 0.5 * (s->diameter_min + s->diameter_max);
    char json[2048];
    snprintf(json, sizeof json,
             "{\"scene\":\"%s\",\"particles\":%d,\"steps\":%ld,\"wall_s\":%.4f,\"particle_steps_per_s\":%.6g,"
             "\"mean_ke\":%.8g,\"mean_com_y\":%.8g,\"max_overlap\":%.6g,\"rebuilds\":%ld,\"simd\":\"%s\",\"threads\":%d,"
             "\"field_samples\":%ld,\"fields_s\":%.4f,"
             "\"status\":\"%s\"}",
             s->name, s->count, ds.step, wall, wall > 0 ? (double)ds.step * s->count / wall : 0.0,
             ds.mean_ke_driven / s->count, ds.mean_com_y_driven, ds.max_overlap / dmean, ds.rebuilds, gf_simd_level(), a.threads, samples, t_fields,
             st == GF_OK ? "ok" : gf_status_str(st));
    int rc = st == GF_OK ? 0 : 1;
    if (a.dump) {
        gf_dem_view v = gf_dem_get_view(dem);
        if (particles_write(a.dump, &v, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 1; }
    }
    if (a.out) {
        char path[1100], tmp[1200];
        snprintf(path, sizeof path, "%s/scene.ini", a.out);
        FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
        if (fp) { scene_write(fp, &sf); if (file_commit(fp, tmp, path, err, sizeof err)) fp = NULL; }
        if (!fp) { fprintf(stderr, "%s\n", err); rc = 1; }
        if (fld && samples > 0 && fields_write_all(a.out, fld, err, sizeof err)) { fprintf(stderr, "%s\n", err); rc = 1; }
        snprintf(path, sizeof path, "%s/summary.json", a.out);
        fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
        if (fp) { fprintf(fp, "%s\n", json); if (file_commit(fp, tmp, path, err, sizeof err)) fp = NULL; }
        if (!fp) { fprintf(stderr, "%s\n", err); rc = 1; }
    }
    printf("%s\n", json);
    free(fbuf);
    free(buf);
    scene_free(&sf);
    return rc;
}
