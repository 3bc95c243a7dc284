/*
 * granflow envelope: the offline side of the online mixer estimate. For every
 * drive setting (Gamma, period) of a grid, R realizations of the particles
 * and their fields (tools/drivers/realization.c, as granflow ensemble), merged; the
 * model's calibration of the merged fields (calibrate_fields) and the mixing
 * stage (mix_fields) on the merged fields and on every realization. The
 * settings' results go to DIR/settings/gG_pP/setting.json, then into the
 * library's table (gf_env_table_write) DIR/envelope.gfe and DIR/envelope.csv.
 *
 * Value and uncertainty of a node:
 *   p0, rho_c, c, eta0: the merged fields' fit and its standard errors;
 *   slip: the merged fields' slip length, sigma the standard error over the
 *         realizations' own slip lengths (0 with one realization);
 *   diffusivity, cycles_lr, cycles_tb, unmixed: the merged fields' mixing,
 *         sigma = sample std / sqrt(R) over the realizations (0 with R = 1).
 * Cycles to Lacey 0.9 never reached within the cycles followed (--cycles) are
 * stored as that cap with the censor bit: a lower bound; a realization that
 * never got there enters the spread with the cap.
 *
 * granflow envelope-query TABLE GAMMA PERIOD: the library's estimate there.
 */
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "args.h"
#include "calibrate.h"
#include "commands.h"
#include "solver_run.h"
#include "fields_io.h"
#include "dispersion_io.h"
#include "particle_mix.h"
#include "fileutil.h"
#include "mix_run.h"
#include "realization.h"
#include "granflow/envelope.h"

#define ENV_MAX_AXIS 256
#define ENV_LOG_MASK ((1u << GF_ENV_P0) | (1u << GF_ENV_ETA0) | (1u << GF_ENV_DIFF) | (1u << GF_ENV_CYCLES_LR) | \
                      (1u << GF_ENV_CYCLES_TB))

typedef struct axis { int n; double v[ENV_MAX_AXIS]; } axis;

/* What one realization gave: its own mixing figures and slip length. */
typedef struct real_res {
    int ok;
    double cyc_lr, cyc_tb;   /* the cap when never */
    int never_lr, never_tb;
    double unmixed, diff, slip;
} real_res;

typedef struct envelope {
    const char *scene, *dir;
    char **sets;             /* the user's --set, and two places for the setting's own */
    int nsets;
    axis ga, pa;
    int R, quiet;
    uint64_t seed0, scene_id;
    mix_opts mo;
    char opts_text[600];     /* what besides the scene decides a setting's result */
    /* the work of a run */
    int *todo, ntodo;        /* settings to compute */
    real_res *rr;            /* ntodo x R */
    int *failed;             /* per setting to compute */
    double *seconds;         /* per setting: the wall time of its realizations and its own stage */
    pthread_mutex_t lock;
    int next, ntasks, phase, done_tasks;
    double t0;
} envelope;

static uint64_t fnv1a(uint64_t h, const char *s)
{
    for (; *s; ++s) h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}
#define FNV_START 1469598103934665603ull

static int nsettings(const envelope *e) { return e->ga.n * e->pa.n; }
static double gamma_of(const envelope *e, int k) { return e->ga.v[k % e->ga.n]; }
static double period_of(const envelope *e, int k) { return e->pa.v[k / e->ga.n]; }

static void setting_name(const envelope *e, int k, char *out, size_t n)
{
    snprintf(out, n, "g%.6g_p%.6g", gamma_of(e, k), period_of(e, k));
}

static void setting_dir(const envelope *e, int k, char *out, size_t n)
{
    char name[64];
    setting_name(e, k, name, sizeof name);
    snprintf(out, n, "%s/settings/%s", e->dir, name);
}

/* The scene of setting k: the file, the user's --set, then drive.gamma and
 * drive.period of the setting. 0, or -1 with err. */
static int setting_scene(envelope *e, int k, scene_file *sf, char *err, size_t errlen)
{
    char g[64], p[64];
    snprintf(g, sizeof g, "drive.gamma=%.17g", gamma_of(e, k));
    snprintf(p, sizeof p, "drive.period=%.17g", period_of(e, k));
    char *sets[66];
    for (int i = 0; i < e->nsets; ++i) sets[i] = e->sets[i];
    sets[e->nsets] = g;
    sets[e->nsets + 1] = p;
    if (scene_load(sf, e->scene, sets, e->nsets + 2, err, errlen)) { scene_free(sf); return -1; }
    return 0;
}

/* The fingerprint of setting k: its resolved scene and every option that
 * decides its figures. */
static int setting_fingerprint(envelope *e, int k, uint64_t *fp, char *err, size_t errlen)
{
    scene_file sf;
    if (setting_scene(e, k, &sf, err, errlen)) return -1;
    char *text = scene_to_text(&sf);
    scene_free(&sf);
    if (!text) { snprintf(err, errlen, "out of memory"); return -1; }
    *fp = fnv1a(fnv1a(FNV_START, text), e->opts_text);
    free(text);
    return 0;
}

/* --gamma / --period A:B:N: N evenly spaced nodes from A to B (what_ok:
 * the option's accepted text) */
static int parse_axis(const char *opt, const char *v, const char *what_ok, double lo, int open_lo, axis *a)
{
    char accepted[400];
    snprintf(accepted, sizeof accepted, "accepted: %s", what_ok);
    char buf[256];
    snprintf(buf, sizeof buf, "%s", v);
    char *c1 = strchr(buf, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c1 || !c2 || strchr(c2 + 1, ':')) {
        fprintf(stderr, "granflow envelope: %s '%s' is not of the form A:B:N; %s\n", opt, v, accepted);
        return -1;
    }
    *c1 = *c2 = '\0';
    const char *part[3] = { buf, c1 + 1, c2 + 1 }, *what[3] = { "A", "B", "N" };
    double x[3];
    for (int i = 0; i < 3; ++i) {
        char *end;
        x[i] = strtod(part[i], &end);
        if (!*part[i] || *end || !isfinite(x[i])) {
            fprintf(stderr, "granflow envelope: %s '%s': %s = '%s' is not a number; %s\n", opt, v, what[i], part[i],
                    accepted);
            return -1;
        }
    }
    if (x[2] != floor(x[2]) || x[2] < 2 || x[2] > ENV_MAX_AXIS) {
        fprintf(stderr, "granflow envelope: %s '%s': N = %s nodes; %s\n", opt, v, part[2], accepted);
        return -1;
    }
    if (!(x[0] < x[1])) {
        fprintf(stderr, "granflow envelope: %s '%s': A = %s is not below B = %s; %s\n", opt, v, part[0], part[1],
                accepted);
        return -1;
    }
    if (open_lo ? !(x[0] > lo) : !(x[0] >= lo)) {
        fprintf(stderr, "granflow envelope: %s '%s': A = %s; accepted: A %s %g (the scene key's range)\n", opt, v,
                part[0], open_lo ? ">" : ">=", lo);
        return -1;
    }
    a->n = (int)x[2];
    for (int i = 0; i < a->n; ++i) a->v[i] = x[0] + (x[1] - x[0]) * i / (a->n - 1);
    a->v[a->n - 1] = x[1];
    for (int i = 1; i < a->n; ++i)
        if (!((float)a->v[i] > (float)a->v[i - 1])) {
            fprintf(stderr, "granflow envelope: %s '%s': nodes closer than single precision tells apart; accepted: "
                    "fewer nodes or a wider range\n", opt, v);
            return -1;
        }
    return 0;
}

/* ---- one setting's files ------------------------------------------------ */

typedef struct setting_res {
    double value[GF_ENV_NQ], sigma[GF_ENV_NQ];
    uint32_t censored;
    uint64_t fingerprint;
} setting_res;

static void json_num(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, "%.17g", v);
    else fprintf(fp, "null");
}

/* DIR/settings/NAME/setting.json */
static int write_setting(envelope *e, int k, const setting_res *s, const gf_calib_result *cr, const real_res *rr,
                         double seconds, char *err, size_t errlen)
{
    char dir[1100], path[1200], tmp[1300], name[64];
    setting_dir(e, k, dir, sizeof dir);
    setting_name(e, k, name, sizeof name);
    snprintf(path, sizeof path, "%s/setting.json", dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "{\n  \"setting\": %d,\n  \"name\": \"%s\",\n  \"gamma\": %.17g,\n  \"period\": %.17g,\n", k, name,
            gamma_of(e, k), period_of(e, k));
    fprintf(fp, "  \"fingerprint\": \"%016" PRIx64 "\",\n  \"realizations\": %d,\n  \"first_seed\": %" PRIu64 ",\n",
            s->fingerprint, e->R, e->seed0);
    fprintf(fp, "  \"options\": \"%s\",\n", e->opts_text);
    fprintf(fp, "  \"pressure_fit\": \"%s\",\n  \"viscosity_fit\": \"%s\",\n", gf_status_str(cr->st_pressure),
            gf_status_str(cr->st_visc));
    fprintf(fp, "  \"slip_sigma\": \"%s\",\n", e->R > 1 ? "standard error over the realizations" : "0: one realization");
    fprintf(fp, "  \"seconds\": %.3f,\n  \"per_realization\": [\n", seconds);
    for (int r = 0; r < e->R; ++r) {
        fprintf(fp, "    { \"seed\": %" PRIu64 ", \"cyc_lr\": %d, \"cyc_tb\": %d, \"unmixed\": ", e->seed0 + (uint64_t)r,
                rr[r].never_lr ? -1 : (int)rr[r].cyc_lr, rr[r].never_tb ? -1 : (int)rr[r].cyc_tb);
        json_num(fp, rr[r].unmixed);
        fprintf(fp, ", \"diff\": ");
        json_num(fp, rr[r].diff);
        fprintf(fp, ", \"slip\": ");
        json_num(fp, rr[r].slip);
        fprintf(fp, " }%s\n", r + 1 < e->R ? "," : "");
    }
    fprintf(fp, "  ],\n  \"quantities\": {\n");
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        fprintf(fp, "    \"%s\": { \"value\": ", gf_env_qty_name(q));
        json_num(fp, s->value[q]);
        fprintf(fp, ", \"sigma\": ");
        json_num(fp, s->sigma[q]);
        fprintf(fp, ", \"censored\": %u }%s\n", (unsigned)(s->censored >> q & 1u), q + 1 < GF_ENV_NQ ? "," : "");
    }
    fprintf(fp, "  }\n}\n");
    return file_commit(fp, tmp, path, err, errlen);
}

/* A number or null after the text `key` in s; 0, or -1 when absent. */
static int json_after(const char *s, const char *key, double *v)
{
    const char *p = strstr(s, key);
    if (!p) return -1;
    p += strlen(key);
    if (!strncmp(p, "null", 4)) { *v = NAN; return 0; }
    char *end;
    *v = strtod(p, &end);
    return end == p ? -1 : 0;
}

/* Reads DIR/settings/NAME/setting.json of setting k: 0, 1 when there is
 * none, -1 with err when it does not parse. */
static int read_setting(envelope *e, int k, setting_res *s, char *err, size_t errlen)
{
    char dir[1100], path[1200];
    setting_dir(e, k, dir, sizeof dir);
    snprintf(path, sizeof path, "%s/setting.json", dir);
    if (access(path, F_OK) != 0) return 1;
    char *text;
    if (file_slurp(path, &text, 1 << 20, err, errlen)) return -1;
    memset(s, 0, sizeof *s);
    const char *f = strstr(text, "\"fingerprint\": \"");
    int bad = !f || sscanf(f + 16, "%16" SCNx64, &s->fingerprint) != 1;
    const char *qs = strstr(text, "\"quantities\"");
    for (int q = 0; q < GF_ENV_NQ && !bad && qs; ++q) {
        char key[64];
        snprintf(key, sizeof key, "\"%s\": { \"value\": ", gf_env_qty_name(q));
        const char *line = strstr(qs, key);
        double c = 0.0;
        if (!line || json_after(line, key, &s->value[q]) || json_after(line, "\"sigma\": ", &s->sigma[q]) ||
            json_after(line, "\"censored\": ", &c))
            bad = 1;
        else if (c != 0.0) s->censored |= 1u << q;
    }
    free(text);
    if (bad || !qs) {
        snprintf(err, errlen, "%s: not a setting file of granflow envelope (no fingerprint or quantities); accepted: "
                 "the file as granflow envelope wrote it (remove it to compute the setting again)", path);
        return -1;
    }
    return 0;
}

static void stale(const envelope *e, const char *name, uint64_t theirs, uint64_t ours)
{
    fprintf(stderr, "granflow envelope: %s/settings/%s/setting.json was computed for another scene or other options "
            "(fingerprint %016" PRIx64 ", this invocation %016" PRIx64 "); accepted: the scene, --set, --realizations "
            "and mix options of the run that computed it, or another --out DIR\n", e->dir, name, theirs, ours);
}

/* ---- the work: realizations, then the settings' own stage --------------- */

static double mean_of(const double *v, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; ++i) m += v[i];
    return m / n;
}

/* sample std / sqrt(n) over the finite values; 0 for fewer than two */
static double std_err(const double *v, int n)
{
    double w[1024];
    int m = 0;
    for (int i = 0; i < n && m < 1024; ++i)
        if (isfinite(v[i])) w[m++] = v[i];
    if (m < 2) return 0.0;
    const double mu = mean_of(w, m);
    double ss = 0.0;
    for (int i = 0; i < m; ++i) ss += (w[i] - mu) * (w[i] - mu);
    return sqrt(ss / (m - 1) / m);
}

/* Realization r of setting k: its fields' file, and its mixing's directory (mixdir may be NULL) */
static void realization_paths(const envelope *e, int k, int r, char *gff, size_t n1, char *mixdir, size_t n2)
{
    char dir[1100];
    setting_dir(e, k, dir, sizeof dir);
    realization_path(dir, e->seed0 + (uint64_t)r, gff, n1);
    if (mixdir) realization_beside(gff, "mix", mixdir, n2);
}

/* Phase 0, task t: realization t % R of setting todo[t / R]: its fields,
 * their slip length and their mixing. */
static int do_realization(envelope *e, int t)
{
    const int i = t / e->R, r = t % e->R, k = e->todo[i];
    char err[2048], gff[1300], mixdir[1300], name[64];
    setting_name(e, k, name, sizeof name);
    realization_paths(e, k, r, gff, sizeof gff, mixdir, sizeof mixdir);
    scene_file sf;
    if (setting_scene(e, k, &sf, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); return -1; }
    char rdir[1300];
    snprintf(rdir, sizeof rdir, "%.*s", (int)(strrchr(gff, '/') - gff), gff);
    if (file_mkdirs(rdir, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); scene_free(&sf); return -1; }
    fields_file ff;
    realization_cost cost;
    const double t0 = now_seconds();
    /* with the grains' own mixing beside (seed_N_dispersion.csv for the
     * measured diffusivity, seed_N_particle_mixing.csv for its lag) */
    int rc = realization_fields(&sf, e->seed0 + (uint64_t)r, gff, 1, 1, 0, &ff, &cost);
    scene_free(&sf);
    if (rc) return -1;
    real_res *q = &e->rr[(size_t)i * e->R + r];
    gf_calib_result cr;
    if (calibrate_fields(&ff, -1, -1, &cr, NULL)) { fields_file_free(&ff); fprintf(stderr, "out of memory\n"); return -1; }
    q->slip = cr.slip_length;
    fields_file_free(&ff);
    mix_result mr;
    if (mix_fields(gff, &e->mo, mixdir, &mr, err, sizeof err)) {
        fprintf(stderr, "granflow envelope: setting %d (%s), seed %" PRIu64 ": %s\n", k, name, e->seed0 + (uint64_t)r,
                err);
        return -1;
    }
    q->never_lr = mr.cyc_lr < 0;
    q->never_tb = mr.cyc_tb < 0;
    q->cyc_lr = q->never_lr ? (double)e->mo.cycles : mr.cyc_lr;
    q->cyc_tb = q->never_tb ? (double)e->mo.cycles : mr.cyc_tb;
    q->unmixed = mr.unmixed;
    q->diff = mr.diffusivity;
    q->ok = 1;
    const double dt = now_seconds() - t0;
    pthread_mutex_lock(&e->lock);
    e->seconds[i] += dt;
    if (!e->quiet)
        fprintf(stderr, "granflow envelope: setting %d (%s) seed %" PRIu64 " %s, %.1f s\n", k, name,
                e->seed0 + (uint64_t)r, cost.reused ? "read back" : "done", dt);
    pthread_mutex_unlock(&e->lock);
    return 0;
}

/* Phase 1, task i: setting todo[i]: merge, calibrate, mix, setting.json. */
static int do_setting(envelope *e, int i)
{
    const int k = e->todo[i];
    char err[2048], dir[1100], path[1200], mixdir[1200], name[64];
    setting_name(e, k, name, sizeof name);
    setting_dir(e, k, dir, sizeof dir);
    const real_res *rr = &e->rr[(size_t)i * e->R];
    for (int r = 0; r < e->R; ++r)
        if (!rr[r].ok) return -1;   /* said when it failed */
    const double t0 = now_seconds();
    scene_file sf;
    if (setting_scene(e, k, &sf, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); return -1; }
    setting_res s;
    memset(&s, 0, sizeof s);
    char *text = scene_to_text(&sf);
    if (!text) { scene_free(&sf); fprintf(stderr, "out of memory\n"); return -1; }
    s.fingerprint = fnv1a(fnv1a(FNV_START, text), e->opts_text);
    free(text);
    fields_file total;
    if (fields_file_new(&total, &sf, err, sizeof err)) { scene_free(&sf); fprintf(stderr, "%s\n", err); return -1; }
    scene_free(&sf);
    int rc = 0;
    char (*gffs)[1300] = malloc(sizeof *gffs * (size_t)e->R);
    const char **gp = malloc(sizeof *gp * (size_t)e->R);
    if (!gffs || !gp) { fprintf(stderr, "out of memory\n"); rc = -1; }
    for (int r = 0; r < e->R && !rc; ++r) {
        realization_paths(e, k, r, gffs[r], sizeof gffs[r], NULL, 0);
        gp[r] = gffs[r];
        fields_file ff;
        if (fields_file_read(gp[r], &ff, err, sizeof err)) {
            fprintf(stderr, "granflow envelope: %s\n", err);
            rc = -1;
            break;
        }
        if (fields_file_merge(&total, "the setting's fields", &ff, gp[r], 0, err, sizeof err)) {
            fprintf(stderr, "granflow envelope: setting %d (%s): %s\n", k, name, err);
            rc = -1;
        }
        fields_file_free(&ff);
    }
    /* beside the setting's fields: the realizations' dispersions summed
     * (for the measured diffusivity), their grains' mean Lacey curve */
    if (!rc && realizations_beside(gp, e->R, 0, e->mo.measured != 0, dir, err, sizeof err) < 0) {
        fprintf(stderr, "granflow envelope: setting %d (%s): %s\n", k, name, err);
        rc = -1;
    }
    free(gffs);
    free((void *)gp);
    snprintf(path, sizeof path, "%s/fields.gff", dir);
    if (!rc && fields_file_write(path, &total, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); rc = -1; }
    gf_calib_result cr;
    memset(&cr, 0, sizeof cr);
    if (!rc && calibrate_fields(&total, -1, -1, &cr, NULL)) { fprintf(stderr, "out of memory\n"); rc = -1; }
    fields_file_free(&total);
    if (rc) return -1;
    snprintf(mixdir, sizeof mixdir, "%s/mix", dir);
    mix_result mr;
    mix_opts mo = e->mo;
    mo.no_groups = 1;   /* the realizations' spread: their own mixes above (phase 0) */
    if (mix_fields(dir, &mo, mixdir, &mr, err, sizeof err)) {
        fprintf(stderr, "granflow envelope: setting %d (%s): %s\n", k, name, err);
        return -1;
    }
    double v[5][1024];
    const int R = e->R < 1024 ? e->R : 1024;
    for (int r = 0; r < R; ++r) {
        v[0][r] = rr[r].slip; v[1][r] = rr[r].diff; v[2][r] = rr[r].cyc_lr; v[3][r] = rr[r].cyc_tb;
        v[4][r] = rr[r].unmixed;
    }
    s.value[GF_ENV_P0] = cr.p0;        s.sigma[GF_ENV_P0] = cr.se_p0;
    s.value[GF_ENV_RHO_C] = cr.rho_c;  s.sigma[GF_ENV_RHO_C] = cr.se_rho_c;
    s.value[GF_ENV_C] = cr.c;          s.sigma[GF_ENV_C] = cr.se_c;
    s.value[GF_ENV_ETA0] = cr.eta0;    s.sigma[GF_ENV_ETA0] = cr.se_eta0;
    s.value[GF_ENV_SLIP] = cr.slip_length; s.sigma[GF_ENV_SLIP] = std_err(v[0], R);
    s.value[GF_ENV_DIFF] = mr.diffusivity; s.sigma[GF_ENV_DIFF] = std_err(v[1], R);
    s.value[GF_ENV_CYCLES_LR] = mr.cyc_lr < 0 ? (double)e->mo.cycles : mr.cyc_lr;
    s.sigma[GF_ENV_CYCLES_LR] = std_err(v[2], R);
    s.value[GF_ENV_CYCLES_TB] = mr.cyc_tb < 0 ? (double)e->mo.cycles : mr.cyc_tb;
    s.sigma[GF_ENV_CYCLES_TB] = std_err(v[3], R);
    s.value[GF_ENV_UNMIXED] = mr.unmixed; s.sigma[GF_ENV_UNMIXED] = std_err(v[4], R);
    if (mr.cyc_lr < 0) s.censored |= 1u << GF_ENV_CYCLES_LR;
    if (mr.cyc_tb < 0) s.censored |= 1u << GF_ENV_CYCLES_TB;
    pthread_mutex_lock(&e->lock);
    e->seconds[i] += now_seconds() - t0;
    const double secs = e->seconds[i];
    pthread_mutex_unlock(&e->lock);
    rc = write_setting(e, k, &s, &cr, rr, secs, err, sizeof err);
    if (rc) { fprintf(stderr, "granflow envelope: %s\n", err); return -1; }
    if (!e->quiet) {
        pthread_mutex_lock(&e->lock);
        fprintf(stderr, "granflow envelope: setting %d (%s) done: %d realizations, %.1f s (realizations and mixing, "
                "summed over workers)\n", k, name, e->R, secs);
        pthread_mutex_unlock(&e->lock);
    }
    return 0;
}

static void *worker(void *p)
{
    envelope *e = p;
    for (;;) {
        pthread_mutex_lock(&e->lock);
        int t = e->next < e->ntasks ? e->next++ : -1;
        pthread_mutex_unlock(&e->lock);
        if (t < 0) return NULL;
        int i = e->phase == 0 ? t / e->R : t;
        if (e->phase == 0 ? do_realization(e, t) : do_setting(e, t)) {
            pthread_mutex_lock(&e->lock);
            e->failed[i] = 1;
            pthread_mutex_unlock(&e->lock);
        }
    }
}

static void run_phase(envelope *e, int phase, int ntasks, int threads)
{
    e->phase = phase;
    e->next = 0;
    e->ntasks = ntasks;
    pthread_t th[64];
    int started = 0;
    const int T = threads < ntasks ? threads : ntasks;
    for (int t = 1; t < T; ++t)
        if (pthread_create(&th[started], NULL, worker, e) == 0) started++;
    worker(e);
    for (int t = 0; t < started; ++t) pthread_join(th[t], NULL);
}

/* ---- the table ---------------------------------------------------------- */

static void print_pm(FILE *fp, double v, double s, int cens)
{
    char a[40];
    snprintf(a, sizeof a, "%s%.4g +- %.2g", cens ? ">=" : "", v, s);
    fprintf(fp, "  %-18s", a);
}

/* Gathers every setting's file into DIR/envelope.gfe and envelope.csv. 0;
 * 1 when some settings are missing; 2 for files of another scene or options
 * and values the table cannot hold. */
static int assemble(envelope *e)
{
    const int N = nsettings(e);
    char err[2048], name[64];
    setting_res *res = calloc((size_t)N, sizeof *res);
    gf_env_node *nodes = calloc((size_t)N, sizeof *nodes);
    if (!res || !nodes) { free(res); free(nodes); fprintf(stderr, "out of memory\n"); return 1; }
    int missing = 0, rc = 0;
    char list[1200] = "";
    for (int k = 0; k < N; ++k) {
        int r = read_setting(e, k, &res[k], err, sizeof err);
        if (r < 0) { fprintf(stderr, "granflow envelope: %s\n", err); rc = 2; continue; }
        uint64_t fp = 0;
        if (!r && setting_fingerprint(e, k, &fp, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); rc = 2; continue; }
        setting_name(e, k, name, sizeof name);
        if (r == 1) {
            if (missing < 24) {
                size_t L = strlen(list);
                snprintf(list + L, sizeof list - L, "%s%d (%s)", missing ? ", " : "", k, name);
            }
            missing++;
            continue;
        }
        if (res[k].fingerprint != fp) {
            stale(e, name, res[k].fingerprint, fp);
            rc = 2;
            continue;
        }
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            if (!isfinite(res[k].value[q]) || !isfinite(res[k].sigma[q]) || res[k].sigma[q] < 0) {
                fprintf(stderr, "granflow envelope: setting %d (%s): %s = %g +- %g is not a finite number (the fit or "
                        "the mixing failed there: see %s/settings/%s); accepted in a table: finite values, so give that "
                        "setting more cycles or realizations, or leave it out of the grid\n", k, name,
                        gf_env_qty_name(q), res[k].value[q], res[k].sigma[q], e->dir, name);
                rc = 2;
                break;
            }
            nodes[k].value[q] = (float)res[k].value[q];
            nodes[k].sigma[q] = (float)res[k].sigma[q];
        }
        nodes[k].censored = res[k].censored;
    }
    if (missing) {
        fprintf(stderr, "granflow envelope: %d of %d settings are not computed yet: %s%s; accepted: --assemble once "
                "every setting's setting.json is under %s/settings (run the missing ones with --only K)\n", missing, N,
                list, missing > 24 ? ", ..." : "", e->dir);
        if (!rc) rc = 1;
    }
    if (rc) { free(res); free(nodes); return rc; }
    /* log interpolation needs positive values at every node */
    uint32_t mask = ENV_LOG_MASK;
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        if (!(mask >> q & 1u)) continue;
        for (int k = 0; k < N; ++k)
            if (!(nodes[k].value[q] > 0.0f)) {
                mask &= ~(1u << q);
                if (!e->quiet)
                    fprintf(stderr, "granflow envelope: %s is %g at setting %d: interpolated linearly, not in log\n",
                            gf_env_qty_name(q), nodes[k].value[q], k);
                break;
            }
    }
    float gam[ENV_MAX_AXIS], per[ENV_MAX_AXIS];
    for (int g = 0; g < e->ga.n; ++g) gam[g] = (float)e->ga.v[g];
    for (int p = 0; p < e->pa.n; ++p) per[p] = (float)e->pa.v[p];
    const size_t bytes = gf_env_table_bytes(e->ga.n, e->pa.n);
    unsigned char *block = malloc(bytes);
    gf_status st = block ? gf_env_table_write(block, bytes, &(gf_env_table_desc){ .ng = e->ga.n, .gamma = gam,
            .np = e->pa.n, .period = per, .nodes = nodes, .log_mask = mask, .scene_id = e->scene_id })
                         : GF_ERR_CAPACITY;
    if (st != GF_OK) {
        fprintf(stderr, "granflow envelope: the table is refused: %s (%s)\n", gf_status_str(st), gf_status_describe(st));
        free(block); free(res); free(nodes);
        return 2;
    }
    char path[1200], tmp[1300];
    snprintf(path, sizeof path, "%s/envelope.gfe", e->dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
    if (fp) {
        fwrite(block, 1, bytes, fp);
        if (file_commit(fp, tmp, path, err, sizeof err)) fp = NULL;
    }
    free(block);
    if (!fp) { fprintf(stderr, "granflow envelope: %s\n", err); free(res); free(nodes); return 1; }
    snprintf(path, sizeof path, "%s/envelope.csv", e->dir);
    fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
    if (fp) {
        fprintf(fp, "gamma,period");
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            const char *n = gf_env_qty_name(q);
            fprintf(fp, ",%s,%s_sigma,%s_censored", n, n, n);
        }
        fprintf(fp, "\n");
        for (int k = 0; k < N; ++k) {
            fprintf(fp, "%.9g,%.9g", (double)gam[k % e->ga.n], (double)per[k / e->ga.n]);
            for (int q = 0; q < GF_ENV_NQ; ++q)
                fprintf(fp, ",%.9g,%.9g,%u", (double)nodes[k].value[q], (double)nodes[k].sigma[q],
                        (unsigned)(nodes[k].censored >> q & 1u));
            fprintf(fp, "\n");
        }
        if (file_commit(fp, tmp, path, err, sizeof err)) fp = NULL;
    }
    if (!fp) { fprintf(stderr, "granflow envelope: %s\n", err); free(res); free(nodes); return 1; }
    printf("setting  gamma     period    p0                  eta0                slip                diffusivity"
           "         cycles_lr           cycles_tb           unmixed\n");
    static const int shown[] = { GF_ENV_P0, GF_ENV_ETA0, GF_ENV_SLIP, GF_ENV_DIFF, GF_ENV_CYCLES_LR, GF_ENV_CYCLES_TB,
                                 GF_ENV_UNMIXED };
    for (int k = 0; k < N; ++k) {
        printf("%7d  %-8.4g  %-8.4g", k, (double)gam[k % e->ga.n], (double)per[k / e->ga.n]);
        for (size_t j = 0; j < sizeof shown / sizeof shown[0]; ++j) {
            const int q = shown[j];
            print_pm(stdout, nodes[k].value[q], nodes[k].sigma[q], nodes[k].censored >> q & 1u);
        }
        printf("\n");
    }
    printf("wrote %s/envelope.gfe (%zu bytes, %d x %d settings, scene id %016" PRIx64 ") and envelope.csv; "
           "cycles followed %ld (>= marks a lower bound)\n", e->dir, bytes, e->ga.n, e->pa.n, e->scene_id, e->mo.cycles);
    free(res);
    free(nodes);
    return 0;
}

enum { EN_GAMMA = 1, EN_PERIOD, EN_THREADS, EN_REAL, EN_ONLY, EN_ASSEMBLE, EN_OUT, EN_QUIET, EN_SET };

#define AXIS_ACCEPTED "A:B:N with numbers A < B and an integer N in 2 .. 256 (N nodes evenly spaced from A to B)"
static const gf_opt ENVELOPE_OPTS[] = {
    { .name = "--gamma", .type = GF_STR, .metavar = "A:B:N", .key = EN_GAMMA,
      .help = "the grid's drive.gamma nodes; required", .accepted = AXIS_ACCEPTED },
    { .name = "--period", .type = GF_STR, .metavar = "P:Q:M", .key = EN_PERIOD,
      .help = "the grid's drive.period nodes (P > 0); required", .accepted = AXIS_ACCEPTED },
    { .name = "--realizations", .type = GF_INT, .metavar = "R", .key = EN_REAL, .lo = 1, .hi = 1024,
      .help = "particle runs (seeds) of every setting", .def = "2" },
    { .name = "--threads", .type = GF_INT, .metavar = "T", .key = EN_THREADS, .lo = 1, .hi = 64,
      .help = "workers, one realization or setting each", .def = "1" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = EN_OUT, .writes = GF_WRITES_DIR,
      .help = "DIR/envelope.gfe (the controller's table), envelope.csv and DIR/settings/", .def = "out/NAME-envelope",
      .accepted = "a directory (made when missing)" },
    { .name = "--only", .type = GF_INT, .metavar = "K", .key = EN_ONLY, .lo = 0, .hi = 65535,
      .help = "computes setting K alone (one setting a job; Gamma fastest: K = g + N p)", .def = "every setting" },
    { .name = "--assemble", .type = GF_FLAG, .key = EN_ASSEMBLE,
      .help = "gathers the settings computed (with --only) into the table, computing none" },
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = EN_SET,
      .help = "sets a key of the scene (up to 64, one --set each; not drive.gamma or drive.period)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. run.cycles=4" },
    { .name = "--quiet", .type = GF_FLAG, .key = EN_QUIET, .help = "no progress on stderr" },
    { .name = NULL }
};
static const gf_opt *const ENVELOPE_TABLES[] = { ENVELOPE_OPTS, MIX_OPTS, NULL };
static const gf_cmd ENVELOPE_CMD = {
    .prog = "granflow", .name = "envelope", .synopsis = "SCENE.ini --gamma A:B:N --period P:Q:M [options]",
    .tables = ENVELOPE_TABLES,
    .about = "every drive setting of the grid: R realizations, calibration and mixing with uncertainties, into\n"
             "DIR/envelope.gfe (the controller's table) and envelope.csv; resumable (settings computed before\n"
             "are skipped), one setting a job with --only",
};

typedef struct envelope_args {
    envelope *e;
    char **sets;
    long threads, R, only;
    int assemble_only, have_g, have_p;
} envelope_args;

static int envelope_arg(void *ctx, const gf_arg *g)
{
    envelope_args *a = ctx;
    envelope *e = a->e;
    if (g->key >= MIX_KEY_FIRST) return mix_set_option(&e->mo, g);
    switch (g->key) {
    case 0:
        return gf_arg_one(g, &e->scene, "scene", "one SCENE.ini");
    case EN_GAMMA: a->have_g = 1; return parse_axis(g->name, g->val, g->opt->accepted, 0.0, 0, &e->ga);
    case EN_PERIOD: a->have_p = 1; return parse_axis(g->name, g->val, g->opt->accepted, 0.0, 1, &e->pa);
    case EN_THREADS: a->threads = g->l; return 0;
    case EN_REAL: a->R = g->l; return 0;
    case EN_ONLY: a->only = g->l; return 0;
    case EN_ASSEMBLE: a->assemble_only = 1; return 0;
    case EN_OUT: e->dir = g->val; return 0;
    case EN_QUIET: e->quiet = 1; return 0;
    case EN_SET: {
        const char *v = g->val;
        if (!strncmp(v, "drive.gamma=", 12) || !strncmp(v, "drive.period=", 13)) {
            fprintf(stderr, "granflow envelope: --set %s: the grid gives drive.gamma and drive.period; accepted: "
                    "--gamma A:B:N and --period P:Q:M for them, --set for any other key\n", v);
            return -1;
        }
        return gf_arg_push(g, a->sets, &e->nsets, 64);
    }
    }
    return -1;
}

int cmd_envelope(int argc, char **argv)
{
    envelope e;
    memset(&e, 0, sizeof e);
    mix_opts_default(&e.mo);
    char *sets[66];
    envelope_args ea = { &e, sets, 1, 2, -1, 0, 0, 0 };
    int pr = gf_parse(&ENVELOPE_CMD, argc, argv, envelope_arg, &ea);
    if (pr) return GF_PARSE_EXIT(pr);
    const long threads = ea.threads, R = ea.R, only = ea.only;
    const int assemble_only = ea.assemble_only, have_g = ea.have_g, have_p = ea.have_p;
    if (!e.scene || !have_g || !have_p) {
        fprintf(stderr, "granflow envelope: %s; usage: granflow envelope SCENE.ini --gamma A:B:N --period P:Q:M "
                "[--realizations R] [--threads T] [--out DIR] [--only K | --assemble] [--set k=v]... [mix options]\n",
                !e.scene ? "no scene given" : !have_g ? "--gamma A:B:N is required" : "--period P:Q:M is required");
        return 2;
    }
    if (e.mo.dispersion) {
        fprintf(stderr, "granflow envelope: --dispersion %s: every setting measures its own grains' dispersion; "
                "accepted: --diffusivity measured[:F] (the default) or --diffusivity D\n", e.mo.dispersion);
        return 2;
    }
    if (only >= 0 && assemble_only) {
        fprintf(stderr, "granflow envelope: --only and --assemble together; accepted: one of them (--only K computes "
                "setting K, --assemble gathers the settings computed)\n");
        return 2;
    }
    e.sets = sets;
    e.R = (int)R;
    const int N = nsettings(&e);
    if (only >= N) {
        fprintf(stderr, "granflow envelope: --only %ld; accepted: 0 .. %d (%d x %d settings, Gamma fastest: K = g + %d p)\n",
                only, N - 1, e.ga.n, e.pa.n, e.ga.n);
        return 2;
    }
    char err[2048];
    scene_file sf;
    if (scene_load(&sf, e.scene, sets, e.nsets, err, sizeof err)) { fprintf(stderr, "%s\n", err); scene_free(&sf); return 2; }
    if (sf.s.drive != GF_SCENE_DRIVE_VERTICAL && sf.s.drive != GF_SCENE_DRIVE_HORIZONTAL) {
        fprintf(stderr, "%s: drive.mode: an envelope over Gamma and period needs a shaken scene; accepted: drive.mode = "
                "vertical or horizontal\n", e.scene);
        scene_free(&sf);
        return 2;
    }
    if (sf.s.cycles < 1) {
        fprintf(stderr, "%s: run.cycles = %d; accepted: run.cycles >= 1 (the fields need driven cycles)\n", e.scene,
                sf.s.cycles);
        scene_free(&sf);
        return 2;
    }
    e.seed0 = sf.s.seed;
    char defdir[600];
    if (!e.dir) { snprintf(defdir, sizeof defdir, "out/%s-envelope", sf.s.name); e.dir = defdir; }
    const mix_opts *m = &e.mo;
    snprintf(e.opts_text, sizeof e.opts_text,
             "realizations=%d cycles=%ld tracers=%ld steps=%ld ftle_periods=%ld seed=%ld diffusivity=%.17g enskog=%d "
             "measured=%d dispersion_pool=%ld dispersion_lag=%ld dispersion_flow_pairs=%ld "
             "sample_cell=%.17g rho_min=%.17g average=%d bilinear=%d no_project=%d collective=%.17g "
             "collective_length=%.17g collective_isotropic=%d restore_density=%ld:%ld:%ld confine=%d", e.R, m->cycles, m->tracers,
             m->steps, m->ftle_periods, m->seed, m->diffusivity, m->enskog, m->measured, m->dpool, m->dlag,
             m->flow_pairs, m->sample_cell, m->rho_min, m->average, m->bilinear, m->no_project, m->collective,
             m->collective_len, m->collective_iso, m->restore, m->restore_periods, m->restore_lattice, m->confine);
    char *text = scene_to_text(&sf);
    scene_free(&sf);
    if (!text) { fprintf(stderr, "out of memory\n"); return 1; }
    e.scene_id = fnv1a(fnv1a(FNV_START, text), e.opts_text);
    free(text);
    e.mo.quiet = 1;
    /* every setting's scene must load (a period below dt, a Gamma out of range) */
    for (int k = 0; k < N; ++k) {
        scene_file t;
        if (setting_scene(&e, k, &t, err, sizeof err)) {
            char name[64];
            setting_name(&e, k, name, sizeof name);
            fprintf(stderr, "granflow envelope: setting %d (%s): %s\n", k, name, err);
            return 2;
        }
        scene_free(&t);
    }
    if (assemble_only) return assemble(&e);

    /* what is left to compute: settings without a setting.json of this scene */
    e.todo = malloc(sizeof(int) * (size_t)N);
    if (!e.todo) { fprintf(stderr, "out of memory\n"); return 1; }
    int skipped = 0;
    for (int k = only >= 0 ? (int)only : 0; k < (only >= 0 ? only + 1 : N); ++k) {
        setting_res s;
        char name[64];
        setting_name(&e, k, name, sizeof name);
        int r = read_setting(&e, k, &s, err, sizeof err);
        if (r < 0) { fprintf(stderr, "granflow envelope: %s\n", err); free(e.todo); return 2; }
        if (r == 1) { e.todo[e.ntodo++] = k; continue; }
        uint64_t fp;
        if (setting_fingerprint(&e, k, &fp, err, sizeof err)) { fprintf(stderr, "granflow envelope: %s\n", err); free(e.todo); return 2; }
        if (fp != s.fingerprint) {
            stale(&e, name, s.fingerprint, fp);
            free(e.todo);
            return 2;
        }
        skipped++;
        if (!e.quiet) fprintf(stderr, "granflow envelope: setting %d (%s) computed before: skipped\n", k, name);
    }
    e.rr = calloc((size_t)e.ntodo * e.R + 1, sizeof *e.rr);
    e.failed = calloc((size_t)e.ntodo + 1, sizeof *e.failed);
    e.seconds = calloc((size_t)e.ntodo + 1, sizeof *e.seconds);
    if (!e.rr || !e.failed || !e.seconds) { fprintf(stderr, "out of memory\n"); return 1; }
    pthread_mutex_init(&e.lock, NULL);
    e.t0 = now_seconds();
    if (e.ntodo > 0) {
        run_phase(&e, 0, e.ntodo * e.R, (int)threads);
        run_phase(&e, 1, e.ntodo, (int)threads);
    }
    const double wall = now_seconds() - e.t0;
    int nfailed = 0;
    for (int i = 0; i < e.ntodo; ++i) {
        if (!e.failed[i]) continue;
        char name[64];
        setting_name(&e, e.todo[i], name, sizeof name);
        fprintf(stderr, "granflow envelope: setting %d (%s) failed (said above)\n", e.todo[i], name);
        nfailed++;
    }
    if (!e.quiet)
        fprintf(stderr, "granflow envelope: %d settings computed, %d skipped, %d failed, %.1f s on %ld workers\n",
                e.ntodo - nfailed, skipped, nfailed, wall, threads);
    int rc = nfailed ? 1 : 0;
    if (only >= 0) {
        printf("{\"setting\":%ld,\"computed\":%d,\"skipped\":%d,\"failed\":%d,\"wall_s\":%.3f}\n", only, e.ntodo - nfailed,
               skipped, nfailed, wall);
    } else if (!nfailed) rc = assemble(&e);
    pthread_mutex_destroy(&e.lock);
    free(e.todo); free(e.rr); free(e.failed); free(e.seconds);
    return rc;
}

/* granflow envelope-query TABLE.gfe GAMMA PERIOD */
static const gf_cmd ENVELOPE_QUERY_CMD = {
    .prog = "granflow", .name = "envelope-query", .synopsis = "TABLE.gfe GAMMA PERIOD", .numbers_positional = 1,
    .about = "the table's interpolated estimate at one drive setting, with uncertainties, and whether the\n"
             "setting lies inside the envelope (outside: the values of its nearest edge, clamped)",
};

typedef struct query_args { char *w[3]; int n; } query_args;

static int query_arg(void *ctx, const gf_arg *g)
{
    query_args *a = ctx;
    if (a->n < 3) a->w[a->n] = (char *)g->val;
    a->n++;
    return 0;
}

int cmd_envelope_query(int argc, char **argv)
{
    query_args qa = { { NULL, NULL, NULL }, 0 };
    int pr = gf_parse(&ENVELOPE_QUERY_CMD, argc, argv, query_arg, &qa);
    if (pr) return GF_PARSE_EXIT(pr);
    if (qa.n != 3) {
        fprintf(stderr, "granflow envelope-query: %d arguments; usage: granflow envelope-query TABLE.gfe GAMMA PERIOD\n",
                qa.n);
        return 2;
    }
    argv = qa.w;
    double x[2];
    for (int i = 0; i < 2; ++i) {
        char *end;
        x[i] = strtod(argv[1 + i], &end);
        if (!*argv[1 + i] || *end || !isfinite(x[i]) || fabs(x[i]) > 3e38) {
            fprintf(stderr, "granflow envelope-query: %s '%s'; accepted: a finite number (single precision)\n",
                    i ? "PERIOD" : "GAMMA", argv[1 + i]);
            return 2;
        }
    }
    const double g = x[0], p = x[1];
    char err[1400];
    unsigned char *block;
    size_t n;
    if (file_read_bytes(argv[0], &block, &n, (size_t)1 << 28, err, sizeof err)) {
        fprintf(stderr, "granflow envelope-query: %s\n", err);
        return 2;
    }
    gf_env_table t;
    gf_fault why;
    gf_status st = gf_env_table_open(&t, block, n, &why);
    if (st != GF_OK) {
        char at[96] = "";
        if (why.key) snprintf(at, sizeof at, " at %s node %ld", why.key, why.index);
        fprintf(stderr, "granflow envelope-query: %s: refused: %s%s (%s); accepted: an envelope table (version %u) as "
                "granflow envelope writes it, whole and unchanged\n", argv[0],
                why.problem ? why.problem : gf_status_describe(st), at, gf_status_str(st), GF_ENV_VERSION);
        free(block);
        return 2;
    }
    gf_env_estimate est;
    st = gf_env_query(&t, (float)g, (float)p, &est);
    if (st != GF_OK && st != GF_ERR_RANGE) {
        fprintf(stderr, "granflow envelope-query: the query is refused: %s\n", gf_status_describe(st));
        free(block);
        return 2;
    }
    printf("table %s: %d x %d settings, Gamma %.9g .. %.9g, period %.9g .. %.9g, scene id %016" PRIx64 "\n", argv[0],
           t.ng, t.np, (double)t.gamma_lo, (double)t.gamma_hi, (double)t.period_lo, (double)t.period_hi, t.scene_id);
    if (est.inside) printf("status inside: Gamma %.9g, period %.9g\n", (double)est.gamma, (double)est.period);
    else
        printf("status outside: Gamma %.9g, period %.9g lies outside the envelope; the values are those at its nearest "
               "edge point, Gamma %.9g, period %.9g (clamped, not extrapolated)\n", (double)(float)g, (double)(float)p,
               (double)est.gamma, (double)est.period);
    printf("quantity     value            sigma            interp_err       bound\n");
    for (int q = 0; q < GF_ENV_NQ; ++q)
        printf("%-12s %-16.9g %-16.9g %-16.9g %s\n", gf_env_qty_name(q), (double)est.value[q], (double)est.sigma[q],
               (double)est.interp_err[q], est.censored >> q & 1u ? "lower" : "-");
    free(block);
    return 0;
}
