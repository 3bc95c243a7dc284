/* Solver set-up and the stepping loop shared by granflow run and ensemble. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "particles_io.h"
#include "solver_run.h"
#include <time.h>

double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Builds a solver for the scene in a fresh buffer; prints why on failure. */
gf_dem *make_solver(scene_file *sf, void **buf_out)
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
        double mmin = s->areal_density * 3.14159265358979 * 0.25 * s->diameter_min * s->diameter_min;
        fprintf(stderr, "%s: run.dt = %g exceeds the contact law's stability limit %.4g (t_0 / 10, t_0 the "
                "undamped contact time of the lightest pair, or 0.5 / gamma when the dashpot is stronger; "
                "see gf_dem_dt_limit); accepted: dt <= %.4g (t_c / 50 = %.4g for the lightest pair is the "
                "usual choice)\n",
                scene_where(sf, "run.dt", where, sizeof where), s->dt, gf_dem_dt_limit(s), gf_dem_dt_limit(s),
                gf_dem_contact_time(s->kn, s->gamma_n, mmin, mmin) / 50.0);
        free(buf);
        return NULL;
    }
    if (st != GF_OK) {
        fprintf(stderr, "%s: solver init failed: %s\n", sf->ini.path, gf_status_describe(st));
        free(buf);
        return NULL;
    }
    if (s->placement == GF_SCENE_PLACE_LATTICE || s->placement == GF_SCENE_PLACE_RAIN) {
        const int rain = s->placement == GF_SCENE_PLACE_RAIN;
        st = rain ? gf_dem_place_rain(dem) : gf_dem_place_lattice(dem);
        if (st != GF_OK) {
            fprintf(stderr, "%s: the %s does not fit the container%s\n", sf->ini.path,
                    rain ? "rain's column (particles.rain_fraction)" : "lattice",
                    rain ? "; accepted: a higher rain_fraction, a taller container or fewer particles" : "");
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
        gf_fault bad;
        char where[600];
        scene_where(sf, "particles.file", where, sizeof where);
        if (ps.n != s->count) {
            fprintf(stderr, "%s: %s holds %d particles but particles.count = %d; accepted: equal counts\n",
                    where, sf->particle_file, ps.n, s->count);
            particles_free(&ps); free(buf);
            return NULL;
        }
        const gf_dem_particles_desc given = { .n = ps.n, .x = ps.x, .y = ps.y, .vx = ps.vx, .vy = ps.vy,
                                              .w = ps.w, .d = ps.d, .max_overlap = 0.01f };
        st = gf_dem_set_particles(dem, &given, &bad);
        if (st != GF_OK) {
            if (st == GF_ERR_OVERLAP)
                fprintf(stderr, "%s:%d: particles %d and %d (data lines %d and %d) overlap by more than 1%% "
                        "of a diameter; accepted: overlaps <= 0.01\n", sf->particle_file, ps.line[bad.other], (int)bad.index,
                        (int)bad.other, ps.line[bad.index], ps.line[bad.other]);
            else if (st == GF_ERR_ARG && bad.index >= 0) {
                int i = (int)bad.index;
                float dmin = (float)s->diameter_min, dmax = (float)s->diameter_max;
                if (ps.w[i] != 0.0f && !gf_dem_get_view(dem).w)
                    fprintf(stderr, "%s:%d: particle %d has spin %g, but this scene keeps no spins "
                            "(it has no friction, or the build leaves rotation out: no torque acts, so a spin would "
                            "never change nor matter); accepted: spin 0, or contact.mu > 0 or "
                            "solver.general_kernel = 1 in a build with rotation\n",
                            sf->particle_file, ps.line[i], i, ps.w[i]);
                else if (!(ps.d[i] >= dmin * (1.0f - 1e-6f) && ps.d[i] <= dmax * (1.0f + 1e-6f)))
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
            else if (st == GF_ERR_CAPACITY) {
                char key[600];
                fprintf(stderr, "%s: some particle of %s has more than solver.neighbors = %d neighbours; accepted: "
                        "a larger solver.neighbors (at most 1024) for crowded or very polydisperse packings\n",
                        scene_where(sf, "solver.neighbors", key, sizeof key), sf->particle_file, s->neighbors);
            }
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


/* k, shortened so that a chunk from done ends on the next multiple of
 * `every` steps after settling, when it would pass one */
static long stop_at(long done, long k, long settle, long every)
{
    if (done + k <= settle) return k;
    long next = done < settle ? settle + every : done + every - (done - settle) % every;
    return next - done < k ? next - done : k;
}

gf_status drive_solver(gf_dem *dem, const gf_scene *s, gf_fields *fld, const drive_opts *o, drive_result *r)
{
    long settle = gf_scene_settle_steps(s), per = gf_scene_cycle_steps(s);
    long total = settle + per * (long)s->cycles;
    int frames = s->drive == GF_SCENE_DRIVE_NONE ? 1 : s->frames_per_cycle;
    long every = per / ((long)(o->samples_per_frame > 0 ? o->samples_per_frame : 5) * frames);
    if (every < 1) every = 1;
    memset(r, 0, sizeof *r);
    double t0 = now_seconds(), last = t0, rate = 0.0;
    long done = o->start, last_done = done;
    r->samples = o->start_samples;
    gf_status st = gf_dem_step_threads(dem, 0, o->threads);
    const long chunk = 1000;
    const long ck_steps = o->on_checkpoint && o->checkpoint_every > 0 ? per * o->checkpoint_every : 0;
    if (st == GF_OK && o->on_cycle && settle == 0 && done == 0) o->on_cycle(o->ctx, dem, 0);
    long watch = o->on_watch ? o->watch_next(o->watch_ctx, done - 1) : -1;
    if (st == GF_OK && watch == done) {
        o->on_watch(o->watch_ctx, dem, done);
        watch = o->watch_next(o->watch_ctx, done);
    }
    while (st == GF_OK && done < total) {
        long k = total - done < chunk ? total - done : chunk;
        if (fld) k = stop_at(done, k, settle, every);             /* the next sample */
        if (o->on_cycle || ck_steps) k = stop_at(done, k, settle, per);   /* the end of the cycle */
        if (o->on_cycle && done < settle && done + k > settle) k = settle - done;   /* and the start of driving */
        if (watch > done && watch - done < k) k = watch - done;             /* and the next watch point */
        if (o->stop && *o->stop) {
            if (done < settle) { r->interrupted = (int)*o->stop; break; }
            k = stop_at(done, k, settle, per);                              /* on to the cycle's end */
        }
        st = gf_dem_step_threads(dem, k, o->threads);
        if (st != GF_OK) break;
        done += k;
        if (fld && done > settle && (done - settle) % every == 0) {
            double ts = now_seconds();
            int added = 0;
            st = gf_fields_sample(fld, dem, &added);
            if (st == GF_OK && o->fld_first && 2 * (done - settle) <= per * (long)s->cycles)
                st = gf_fields_sample(o->fld_first, dem, &added);
            r->samples += added;
            r->fields_s += now_seconds() - ts;
            if (st != GF_OK) break;
        }
        if (o->on_cycle && done >= settle && (done - settle) % per == 0) o->on_cycle(o->ctx, dem, (done - settle) / per);
        if (watch == done) {
            o->on_watch(o->watch_ctx, dem, done);
            watch = o->watch_next(o->watch_ctx, done);
        }
        if (ck_steps && done > settle && (done - settle) % ck_steps == 0) {
            r->stopped = o->on_checkpoint(o->ck_ctx, dem, done, r->samples);
            if (r->stopped) break;
        }
        if (o->stop && *o->stop && done > settle && (done - settle) % per == 0) {
            r->interrupted = (int)*o->stop;
            if (o->on_checkpoint && o->checkpoint_every > 0 && (done - settle) % ck_steps != 0) {
                o->on_checkpoint(o->ck_ctx, dem, done, r->samples);
                r->interrupt_checkpoint = 1;
            } else if (ck_steps) r->interrupt_checkpoint = 1;
            break;
        }
        double t = now_seconds();
        if (!o->quiet && t - last > 1.0) {
            /* the rate of the last stretch, smoothed: settling has no samples and is faster than driving */
            double now_rate = (double)(done - last_done) * s->count / (t - last);
            rate = rate > 0.0 && (done > settle) == (last_done > settle) ? 0.7 * rate + 0.3 * now_rate : now_rate;
            last_done = done;
            long cyc = done > settle ? (done - settle) / per : 0;
            fprintf(stderr, "\r%s: %s, cycle %ld/%d, %.3g particle-steps/s, %.0f s left   ", s->name,
                    done <= settle ? "settling" : "driven", cyc, s->cycles, rate,
                    (double)(total - done) * s->count / rate);
            last = t;
        }
    }
    r->wall_s = now_seconds() - t0;
    if (!o->quiet && r->wall_s > 1.0) fprintf(stderr, "\n");
    r->status = st;
    return st;
}
