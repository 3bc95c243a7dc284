/*
 * granflow mix DIR: the mixing stage on the fields of a run.
 * granflow compare-mixers A.ini|DIR ...: the whole chain for each scene (or
 * the fields already computed), ranked.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <math.h>
#include "args.h"
#include "commands.h"
#include "fileutil.h"
#include "mix_run.h"

static void print_result(const mix_result *r)
{
    char a[32], b[32];
    if (r->cyc_lr < 0) snprintf(a, sizeof a, "never (%d)", r->cycles); else snprintf(a, sizeof a, "%d", r->cyc_lr);
    if (r->cyc_tb < 0) snprintf(b, sizeof b, "never (%d)", r->cycles); else snprintf(b, sizeof b, "%d", r->cyc_tb);
    printf("%s: cycles to Lacey 0.9: left/right %s, top/bottom %s; Lacey at %d: %.3f / %.3f; unmixed fraction %.3f; "
           "D %.3g; %.1f s\n", r->name, a, b, r->cycles, r->lacey_lr, r->lacey_tb, r->unmixed, r->diffusivity,
           r->seconds);
    printf("%s: diffusivity: %s\n", r->name, r->dsource);
    if (r->coll_factor > 0.0) {
        printf("%s: collective motion: %.3g x (grains' spread growth %.3g - the tracers' %.3g) = %.3g a period "
               "(mean square per component), length %.3g, up to %.3g\n", r->name, r->coll_factor, r->coll_grains,
               r->coll_tracers, (double)r->coll.msd, (double)r->coll.length, (double)r->coll.height);
        if (r->coll_cycles < GF_COLL_SETTLED)
            printf("%s: the grains' spread growth is from %ld particle cycles, and it does not settle under %d (12 "
                   "cycles of vshake Gamma 2.5 gave 1.9 to 7.9 where 120 give 7.2): run %d or more\n", r->name,
                   r->coll_cycles, GF_COLL_SETTLED, GF_COLL_SETTLED);
    }
    if (r->confined > 0.0)
        printf("%s: confine: %.4f of the tracers a period were outside the bed and put back\n", r->name, r->confined);
    if (r->restore.gain_before > 0.0f)
        printf("%s: density restore: the tracers' gain a period %.3g -> %.3g of the bed's mean density (%d rounds "
               "kept)\n", r->name, (double)r->restore.gain_before, (double)r->restore.gain_after, r->restore.rounds);
    if (r->halves) {
        char c[2][64];
        const char *part = r->ngroups ? "group" : "half";
        for (int w = 0; w < 2; ++w) {   /* without a spread in cycles: the whole or a part gets there, or none */
            if (r->sigma_cyc[w] >= 0.0) snprintf(c[w], sizeof c[w], "+- %.1f cycles", r->sigma_cyc[w]);
            else if (!r->cyc_open[w]) snprintf(c[w], sizeof c[w], "no %s reaches 0.9", part);
            else snprintf(c[w], sizeof c[w], "a %s does not reach 0.9", part);
        }
        char by[96];
        if (r->ngroups)
            snprintf(by, sizeof by, "%d groups of the %d realizations", r->ngroups, r->nreal);
        else if (r->halves_real)
            snprintf(by, sizeof by, "two halves of the realizations, %d and %d,", r->halves_real,
                     r->nreal - r->halves_real);
        else snprintf(by, sizeof by, "the two halves");
        printf("%s: uncertainty (%s of the %ld particle cycles): Lacey +- %.3f / %.3f (rms), cycles to 0.9 %s / %s\n",
               r->name, by, r->field_cycles, r->sigma_rms[0], r->sigma_rms[1], c[0], c[1]);
        if (!r->ngroups)
            printf("%s: (two estimates are one degree of freedom: the true error lies between 0.5 and 16 times "
                   "this one at 90 %% confidence; an ensemble of 3 or more realizations states it better)\n", r->name);
        if (r->coll_factor > 0.0 && r->coll_half_grains[0] >= 0.0 && r->coll_half_grains[1] >= 0.0)
            printf("%s: each half's own collective motion: grains' growth %.3g and %.3g, msd %.3g and %.3g a period\n",
                   r->name, r->coll_half_grains[0], r->coll_half_grains[1], r->coll_half_msd[0], r->coll_half_msd[1]);
        if (r->noisy)
            printf("%s: too noisy to say: the fields of %ld particle cycles give the Lacey curve within %.3f%s; "
                   "about %.0f particle cycles would bring it within 0.05 and 20 %% (at least twice these)\n",
                   r->name, r->field_cycles, fmax(r->sigma_rms[0], r->sigma_rms[1]),
                   r->cyc_open[0] || r->cyc_open[1]
                       ? ", and the cycles to 0.9 not at all (some halves or groups get there, others not)" : "",
                   r->need_cycles);
        if (r->noisy && r->nreal > 1)
            printf("%s: that is about %.0f realizations of %.0f cycles (granflow ensemble --realizations)\n", r->name,
                   ceil(r->need_cycles * r->nreal / (double)r->field_cycles), (double)r->field_cycles / r->nreal);
    } else
        printf("%s: uncertainty: unknown (the run kept no halves: fields-first.gff, a run of granflow before them, "
               "an ensemble of one realization or a model)\n", r->name);
    if (r->truth_cycles > 0)
        printf("%s: against the particles' own indices over %ld cycles: rms difference of Lacey %.3f (left/right), "
               "%.3f (top/bottom)\n", r->name, r->truth_cycles, r->truth_rms[0], r->truth_rms[1]);
    if (r->departs)
        printf("%s: not to be trusted at this drive: the tracers depart from the run's own grains by %.3f rms within "
               "its %ld cycles (more than 0.05), and further beyond them; the particles' own run is the answer here\n",
               r->name, fmax(r->truth_rms[0], r->truth_rms[1]), r->truth_cycles);
}

/* --fit-diffusivity: the factor F on the Enskog diffusivity whose tracers
 * follow the particles' own Lacey indices best (least squares over both
 * starts and every cycle recorded), by golden-section search on [0, 2] to
 * 0.02; quick runs (no FTLE, a one-period Poincare section) into OUT/fit.
 * Leaves o->diffusivity = F, o->enskog = 1. */
static int fit_diffusivity(const char *src, mix_opts *o, const char *out, char *err, size_t errlen)
{
    mix_opts q = *o;
    q.enskog = 1;
    q.measured = 0;
    q.ftle_periods = 2;
    q.poincare_periods = 1;
    q.quiet = 1;
    char dir[1200];
    snprintf(dir, sizeof dir, "%s/fit", out);
    mix_result r;
    double a = 0.0, b = 2.0;
    const double g = 0.6180339887498949;
    double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = 0.0, f2 = 0.0;
    for (int k = 0; k < 2; ++k) {
        q.diffusivity = k ? x2 : x1;
        if (mix_fields(src, &q, dir, &r, err, errlen)) return -1;
        if (r.truth_cycles < 1) {
            snprintf(err, errlen, "--fit-diffusivity needs the particles' own indices, %s/particle_mixing.csv, which "
                     "granflow run --out writes (an ensemble or a continuum run has none)", src);
            return -1;
        }
        const double f = r.truth_rms[0] * r.truth_rms[0] + r.truth_rms[1] * r.truth_rms[1];
        if (k) f2 = f; else f1 = f;
        if (!o->quiet) printf("fit: F %.4f: rms %.4f (left/right), %.4f (top/bottom)\n", q.diffusivity,
                              r.truth_rms[0], r.truth_rms[1]);
    }
    while (b - a > 0.02) {
        if (f1 < f2) { b = x2; x2 = x1; f2 = f1; x1 = b - g * (b - a); q.diffusivity = x1; }
        else { a = x1; x1 = x2; f1 = f2; x2 = a + g * (b - a); q.diffusivity = x2; }
        if (mix_fields(src, &q, dir, &r, err, errlen)) return -1;
        double f = r.truth_rms[0] * r.truth_rms[0] + r.truth_rms[1] * r.truth_rms[1];
        if (q.diffusivity == x1) f1 = f; else f2 = f;
        if (!o->quiet) printf("fit: F %.4f: rms %.4f (left/right), %.4f (top/bottom)\n", q.diffusivity,
                              r.truth_rms[0], r.truth_rms[1]);
    }
    o->enskog = 1;
    o->measured = 0;
    o->diffusivity = f1 < f2 ? x1 : x2;
    printf("fit: the particles mix as tracers with %.3f times the Enskog diffusivity\n", o->diffusivity);
    return 0;
}

enum { MX_OUT = 1, MX_FIT, MX_QUIET, MX_THREADS, MX_SET };

static const gf_opt MIX_CMD_OPTS[] = {
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = MX_OUT, .writes = GF_WRITES_DIR,
      .help = "mixing.csv (Lacey and segregation per cycle), summary.json, bands.png, poincare.png, ftle.png",
      .def = "DIR/mix of the source (SRC_mix for a .gff)", .accepted = "a directory (made when missing)" },
    { .name = "--fit-diffusivity", .type = GF_FLAG, .key = MX_FIT,
      .help = "first finds the factor on the Enskog diffusivity whose tracers follow the particles' own indices "
              "best (quick runs into OUT/fit)" },
    { .name = "--quiet", .type = GF_FLAG, .key = MX_QUIET, .help = "no figures on stdout but the files written" },
    { .name = NULL }
};
static const gf_opt *const MIX_CMD_TABLES[] = { MIX_CMD_OPTS, MIX_OPTS, NULL };
static const gf_cmd MIX_CMD = {
    .prog = "granflow", .name = "mix", .synopsis = "DIR|FILE.gff [options]", .tables = MIX_CMD_TABLES,
    .about = "tracers through the flow of DIR/fields.gff (granflow run, ensemble or hydro --out): Lacey indices\n"
             "per cycle, their uncertainty (from the run's two halves, or from an ensemble's realizations, each\n"
             "mixed alone), the Poincare section and the FTLE",
};

typedef struct mix_args {
    mix_opts o;
    const char *src, *out;
    int fit;
    const char *srcs[64];
    char *sets[64];
    int ns, nsets;
    long threads;
} mix_args;

static int mix_arg(void *ctx, const gf_arg *g)
{
    mix_args *a = ctx;
    if (g->key >= MIX_KEY_FIRST) return mix_set_option(&a->o, g);
    switch (g->key) {
    case 0:
        if (a->src) { fprintf(stderr, "granflow mix: a second source '%s'; accepted: one DIR (or FILE.gff)\n", g->val); return -1; }
        a->src = g->val;
        return 0;
    case MX_OUT: a->out = g->val; return 0;
    case MX_FIT: a->fit = 1; return 0;
    case MX_QUIET: a->o.quiet = 1; return 0;
    }
    return -1;
}

int cmd_mix(int argc, char **argv)
{
    mix_args a;
    memset(&a, 0, sizeof a);
    mix_opts_default(&a.o);
    int pr = gf_parse(&MIX_CMD, argc, argv, mix_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    mix_opts o = a.o;
    const char *src = a.src, *out = a.out;
    const int fit = a.fit;
    if (!src) {
        fprintf(stderr, "granflow mix: no fields given; usage: granflow mix DIR [options], DIR from granflow run, "
                "ensemble or hydro --out\n");
        return 2;
    }
    char def[1100], err[1400];
    if (!out) {
        size_t L = strlen(src);
        if (L > 4 && !strcmp(src + L - 4, ".gff")) snprintf(def, sizeof def, "%.*s_mix", (int)(L - 4), src);
        else snprintf(def, sizeof def, "%s/mix", src);
        out = def;
    }
    mix_result r;
    if (fit && fit_diffusivity(src, &o, out, err, sizeof err)) { fprintf(stderr, "granflow mix: %s\n", err); return 1; }
    if (mix_fields(src, &o, out, &r, err, sizeof err)) { fprintf(stderr, "granflow mix: %s\n", err); return 1; }
    if (!o.quiet) print_result(&r);
    printf("wrote %s/mixing.csv, summary.json, bands.png, poincare.png, ftle.png\n", out);
    return 0;
}

static int is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

/* never within the budget sorts last, then fewer cycles, then less unmixed */
static int rank(const void *pa, const void *pb)
{
    const mix_result *a = pa, *b = pb;
    int ca = a->cyc_lr < 0 || a->cyc_tb < 0 ? 1 << 30 : (a->cyc_lr > a->cyc_tb ? a->cyc_lr : a->cyc_tb);
    int cb = b->cyc_lr < 0 || b->cyc_tb < 0 ? 1 << 30 : (b->cyc_lr > b->cyc_tb ? b->cyc_lr : b->cyc_tb);
    if (ca != cb) return ca < cb ? -1 : 1;
    if (a->unmixed != b->unmixed) return a->unmixed < b->unmixed ? -1 : 1;
    return 0;
}

static const gf_opt COMPARE_MIXERS_OPTS[] = {
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = MX_OUT, .writes = GF_WRITES_DIR,
      .help = "the particle runs (DIR/NAME) and each mixer's mixing (DIR/mix_K)", .def = "mixers",
      .accepted = "a directory (made when missing)" },
    { .name = "--threads", .type = GF_INT, .metavar = "N", .key = MX_THREADS, .lo = 1, .hi = 64,
      .help = "worker threads of each particle run", .def = "2" },
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = MX_SET,
      .help = "sets a key of every scene for the particle runs (up to 64, one --set each)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. run.cycles=4" },
    { .name = "--quiet", .type = GF_FLAG, .key = MX_QUIET, .help = "no progress and no figures but the ranking" },
    { .name = NULL }
};
static const gf_opt *const COMPARE_MIXERS_TABLES[] = { COMPARE_MIXERS_OPTS, MIX_OPTS, NULL };
static const gf_cmd COMPARE_MIXERS_CMD = {
    .prog = "granflow", .name = "compare-mixers", .synopsis = "A.ini|DIR ... [options]",
    .tables = COMPARE_MIXERS_TABLES,
    .about = "runs each scene (A.ini, with granflow run) or takes its fields (a DIR of granflow run, ensemble or\n"
             "hydro, or a .gff) through mix and ranks them by cycles to Lacey 0.9",
};

static int compare_mixers_arg(void *ctx, const gf_arg *g)
{
    mix_args *a = ctx;
    if (g->key >= MIX_KEY_FIRST) return mix_set_option(&a->o, g);
    switch (g->key) {
    case 0:
        if (a->ns == 64) { fprintf(stderr, "granflow compare-mixers: more than 64 mixers\n"); return -1; }
        a->srcs[a->ns++] = g->val;
        return 0;
    case MX_OUT: a->out = g->val; return 0;
    case MX_QUIET: a->o.quiet = 1; return 0;
    case MX_THREADS: a->threads = g->l; return 0;
    case MX_SET:
        return gf_arg_push(g, a->sets, &a->nsets, 64);
    }
    return -1;
}

int cmd_compare_mixers(int argc, char **argv)
{
    mix_args a;
    memset(&a, 0, sizeof a);
    mix_opts_default(&a.o);
    a.out = "mixers";
    a.threads = 2;
    int pr = gf_parse(&COMPARE_MIXERS_CMD, argc, argv, compare_mixers_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    mix_opts o = a.o;
    const char *out = a.out;
    const char **src = a.srcs;
    char **sets = a.sets;
    const int ns = a.ns, nsets = a.nsets;
    const long threads = a.threads;
    if (ns < 1) {
        fprintf(stderr, "granflow compare-mixers: no mixers given; usage: granflow compare-mixers A.ini|DIR ... "
                "[options] (a scene is run first, a DIR of granflow run/ensemble/hydro is used as it is)\n");
        return 2;
    }
    char err[1400];
    if (file_mkdirs(out, err, sizeof err)) { fprintf(stderr, "granflow compare-mixers: %s\n", err); return 1; }
    mix_result res[64];
    for (int k = 0; k < ns; ++k) {
        char fields[1100], mixdir[1200];
        size_t L = strlen(src[k]);
        if (L > 4 && !strcmp(src[k] + L - 4, ".ini")) {
            /* the particle chain first: granflow run SCENE --out OUT/NAME */
            const char *base = strrchr(src[k], '/');
            base = base ? base + 1 : src[k];
            snprintf(fields, sizeof fields, "%s/%.*s", out, (int)(strlen(base) - 4), base);
            char thr[16];
            snprintf(thr, sizeof thr, "%ld", threads);
            char *av[8 + 2 * 64];
            int ac = 0;
            av[ac++] = (char *)src[k];
            av[ac++] = "--out"; av[ac++] = fields;
            av[ac++] = "--threads"; av[ac++] = thr;
            av[ac++] = "--quiet";
            for (int q = 0; q < nsets; ++q) { av[ac++] = "--set"; av[ac++] = sets[q]; }
            if (!o.quiet) fprintf(stderr, "granflow compare-mixers: running %s into %s\n", src[k], fields);
            int rc = cmd_run(ac, av);
            if (rc) { fprintf(stderr, "granflow compare-mixers: the run of %s failed\n", src[k]); return 1; }
        } else if (is_dir(src[k]) || (L > 4 && !strcmp(src[k] + L - 4, ".gff"))) {
            snprintf(fields, sizeof fields, "%s", src[k]);
        } else {
            fprintf(stderr, "granflow compare-mixers: '%s' is neither a scene (.ini) nor a directory of fields nor a "
                    ".gff file\n", src[k]);
            return 2;
        }
        snprintf(mixdir, sizeof mixdir, "%s/mix_%d", out, k + 1);
        if (mix_fields(fields, &o, mixdir, &res[k], err, sizeof err)) {
            fprintf(stderr, "granflow compare-mixers: %s\n", err);
            return 1;
        }
        if (!o.quiet) print_result(&res[k]);
    }
    qsort(res, (size_t)ns, sizeof res[0], rank);
    printf("rank  mixer                 cycles to Lacey 0.9   time to 0.9   Lacey at end    unmixed   D\n"
           "                              l/r      t/b                       l/r    t/b\n");
    for (int k = 0; k < ns; ++k) {
        char a[24], b[24], t[24];
        const mix_result *q = &res[k];
        if (q->cyc_lr < 0) snprintf(a, sizeof a, "never"); else snprintf(a, sizeof a, "%d", q->cyc_lr);
        if (q->cyc_tb < 0) snprintf(b, sizeof b, "never"); else snprintf(b, sizeof b, "%d", q->cyc_tb);
        if (q->cyc_lr < 0 || q->cyc_tb < 0) snprintf(t, sizeof t, "never");
        else snprintf(t, sizeof t, "%.4g", (q->cyc_lr > q->cyc_tb ? q->cyc_lr : q->cyc_tb) * q->period);
        printf("%4d  %-20s  %8s %8s   %11s   %6.3f %6.3f    %6.3f   %.3g\n", k + 1, q->name, a, b, t, q->lacey_lr,
               q->lacey_tb, q->unmixed, q->diffusivity);
    }
    printf("(budget %ld cycles; ranked by cycles to Lacey 0.9 for both starts, then by unmixed fraction)\n", o.cycles);
    return 0;
}
