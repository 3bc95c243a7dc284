/*
 * granflow report [--quick] [--out DIR] [--scenes DIR] [--threads N]:
 * accuracy against run time for every stage (report_cases.c), written as
 * one self-contained page, DIR/report.html (inline SVG, no scripts, nothing
 * fetched), the numbers as DIR/report.csv, each figure as DIR/NAME.svg, and
 * a line per case on stdout.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "args.h"
#include "commands.h"
#include "solver_run.h"
#include "fileutil.h"
#include "report.h"

#ifndef GF_SCENES_DIR
#define GF_SCENES_DIR "tools/scenes"
#endif

enum { RP_QUICK = 1, RP_OUT, RP_SCENES, RP_THREADS, RP_ONLY };

static const gf_opt REPORT_OPTS[] = {
    { .name = "--quick", .type = GF_FLAG, .key = RP_QUICK, .help = "the CI subset of the cases, under two minutes" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = RP_OUT, .writes = GF_WRITES_DIR,
      .help = "DIR/report.html (inline SVG), report.csv and every figure as NAME.svg", .def = "out/report",
      .accepted = "a directory that can be created and written" },
    { .name = "--scenes", .type = GF_STR, .metavar = "DIR", .key = RP_SCENES,
      .help = "where the cases' scenes are", .def = GF_SCENES_DIR,
      .accepted = "a directory holding the project's scenes (smoke-200.ini and vshake-2000-hydro.ini)" },
    { .name = "--threads", .type = GF_INT, .metavar = "N", .key = RP_THREADS, .lo = 1, .hi = 64,
      .help = "worker threads of the particle cases", .def = "1" },
    { .name = "--only", .type = GF_STR, .metavar = "STAGE", .key = RP_ONLY,
      .help = "the cases of one stage", .def = "every stage",
      .accepted = "particles, fields (with mixing and the model against the particles), hydro, online or stability" },
    { .name = NULL }
};
static const gf_opt *const REPORT_TABLES[] = { REPORT_OPTS, NULL };
static const gf_cmd REPORT_CMD = {
    .prog = "granflow", .name = "report", .synopsis = "[options]", .tables = REPORT_TABLES,
    .about = "accuracy against run time of every stage on a fixed set of cases: DIR/report.html (inline SVG,\n"
             "nothing fetched), report.csv, each figure as SVG, and a table on stdout",
};

typedef struct report_args { report *r; const char *out; int only; } report_args;

static int report_arg(void *ctx, const gf_arg *g)
{
    static const char *const key[5] = { "particles", "fields", "hydro", "online", "stability" };
    report_args *a = ctx;
    switch (g->key) {
    case 0: {
        char list[600];
        fprintf(stderr, "granflow report: unexpected argument '%s' (the report takes no scene: it runs a fixed "
                "set of cases); accepted: %s\n", g->val, gf_option_list(&REPORT_CMD, list, sizeof list));
        return -1;
    }
    case RP_QUICK: a->r->quick = 1; return 0;
    case RP_OUT: a->out = g->val; return 0;
    case RP_SCENES: a->r->scenes = g->val; return 0;
    case RP_THREADS: a->r->threads = (int)g->l; return 0;
    case RP_ONLY:
        for (int k = 0; k < 5; ++k)
            if (!strcmp(g->val, key[k])) { a->only = k; return 0; }
        fprintf(stderr, "granflow report: --only '%s' is not a stage; accepted: %s\n", g->val, g->opt->accepted);
        return -1;
    }
    return -1;
}

int report_add(report *r, const char *stage, const char *kase, const char *param, double value, double error,
               double seconds)
{
    if (r->nrows == r->caprows) {
        int cap = r->caprows ? 2 * r->caprows : 64;
        report_row *q = realloc(r->rows, sizeof *q * (size_t)cap);
        if (!q) return -1;
        r->rows = q;
        r->caprows = cap;
    }
    report_row *w = &r->rows[r->nrows++];
    snprintf(w->stage, sizeof w->stage, "%s", stage);
    snprintf(w->kase, sizeof w->kase, "%s", kase);
    snprintf(w->param, sizeof w->param, "%s", param);
    w->value = value; w->error = error; w->seconds = seconds;
    return 0;
}

void report_figure(report *r, const char *name, const svg_plot *p, const char *fmt, ...)
{
    if (r->nfigs == (int)(sizeof r->figs / sizeof r->figs[0])) return;
    report_fig *f = &r->figs[r->nfigs];
    size_t len = 0;
    FILE *mf = open_memstream(&f->svg, &len);
    if (!mf) return;
    svg_plot_write(mf, p);
    fclose(mf);
    va_list ap, ap2;
    va_start(ap, fmt);
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    f->text = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (f->text) vsnprintf(f->text, (size_t)n + 1, fmt, ap2);
    va_end(ap2);
    va_end(ap);
    snprintf(f->name, sizeof f->name, "%s", name);
    r->nfigs++;
}

void report_note(report *r, const char *fmt, ...)
{
    if (r->nnotes == (int)(sizeof r->notes / sizeof r->notes[0])) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->notes[r->nnotes++], sizeof r->notes[0], fmt, ap);
    va_end(ap);
}

static int write_csv(const report *r, const char *dir, char *err, size_t errlen)
{
    char path[1100], tmp[1200];
    snprintf(path, sizeof path, "%s/report.csv", dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "stage,case,param,value,error,seconds\n");
    for (int i = 0; i < r->nrows; ++i) {
        const report_row *w = &r->rows[i];
        fprintf(fp, "%s,%s,%s,%.6g,%.6g,%.6g\n", w->stage, w->kase, w->param, w->value, w->error, w->seconds);
    }
    return file_commit(fp, tmp, path, err, errlen);
}

static int write_svgs(const report *r, const char *dir, char *err, size_t errlen)
{
    for (int i = 0; i < r->nfigs; ++i) {
        char path[1100], tmp[1200];
        snprintf(path, sizeof path, "%s/%s.svg", dir, r->figs[i].name);
        FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
        if (!fp) return -1;
        fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", fp);
        fputs(r->figs[i].svg, fp);
        if (file_commit(fp, tmp, path, err, errlen)) return -1;
    }
    return 0;
}

/* One plot of every stage's main error against its wall time: the page's
 * first figure (cases with a reference point of error 0 drop that point). */
static void overview(report *r)
{
    static const struct { const char *stage, *kase, *label, *color; int marker; } C[] = {
        { "particles", "restitution_float", "particles: restitution (dt)", "#1f4e99", 0 },
        { "fields", "se_phi", "fields: standard error of phi (cycles)", "#d0641e", 1 },
        { "hydro", "channel_plain", "hydro: channel, plain (grid)", "#2a8a3a", 2 },
        { "hydro", "channel_rkl2", "hydro: channel, RKL2 (grid)", "#2a8a3a", 0 },
        { "mixing", "tracers", "mixing: Lacey curve (tracers)", "#9b2fae", 1 },
        { "online", "mixing_time", "online: cycles to Lacey 0.9 (grid)", "#b22", 2 },
    };
    enum { NC = sizeof C / sizeof C[0] };
    static double xs[NC][16], ys[NC][16];
    svg_series S[NC];
    int ns = 0;
    for (int c = 0; c < (int)NC; ++c) {
        int n = 0;
        for (int i = 0; i < r->nrows && n < 16; ++i)
            if (!strcmp(r->rows[i].stage, C[c].stage) && !strcmp(r->rows[i].kase, C[c].kase)) {
                xs[c][n] = r->rows[i].seconds;
                ys[c][n++] = r->rows[i].error;
            }
        if (!n) continue;
        svg_series t = { C[c].label, C[c].color, strstr(C[c].kase, "rkl2") ? "5 3" : NULL, xs[c], ys[c], NULL, n,
                         C[c].marker };
        S[ns++] = t;
    }
    if (!ns) return;
    svg_plot P = { "accuracy against run time, every stage", "wall seconds", "error (each stage's own measure)",
                   "10 Hz: 100 ms", 760, 500, 0.1, 1, 1, S, ns };
    report_figure(r, "overview", &P,
        "Each stage's main case from the sections below on one log-log plot: what a second of computing buys in "
        "accuracy. The measures differ (relative error of the restitution, standard error of phi per cell, relative "
        "error of the channel's velocity, rms error of the Lacey index, relative error of the predicted mixing "
        "time); the dashed line is the 100 ms a 10 Hz controller allows per tick.");
}

static const char *const STAGES[] = { "particles", "fields", "hydro", "mixing", "online", "stability" };

static int write_html(const report *r, const char *dir, double total, char *err, size_t errlen)
{
    char path[1100], tmp[1200];
    snprintf(path, sizeof path, "%s/report.html", dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    char when[64];
    time_t now = time(NULL);
    strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", gmtime(&now));
    fprintf(fp, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<title>granflow report: accuracy against run time</title>\n<style>\n"
            "body{font-family:Helvetica,Arial,sans-serif;max-width:60em;margin:2em auto;padding:0 1em;color:#222}\n"
            "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0 1.5em}\n"
            "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}\nth{background:#f0f0f0}\n"
            "td.l,th.l{text-align:left}\nfigure{margin:1em 0}\nfigcaption{font-size:0.9em;max-width:52em}\n"
            "</style>\n</head>\n<body>\n");
    fprintf(fp, "<h1>granflow report: accuracy against run time</h1>\n");
    fprintf(fp, "<p>granflow %s, SIMD %s, %s run (<code>granflow report%s</code>), %d thread%s, %.1f s in all, "
            "written %s. Every figure and number below comes from this run; the same numbers are in "
            "<a href=\"report.csv\">report.csv</a>.</p>\n<ul>\n",
            gf_version(), gf_simd_level(), r->quick ? "quick" : "full", r->quick ? " --quick" : "", r->threads,
            r->threads == 1 ? "" : "s", total, when);
    for (int i = 0; i < r->nnotes; ++i) {
        fprintf(fp, "<li>");
        svg_xml_text(fp, r->notes[i]);
        fprintf(fp, "</li>\n");
    }
    fprintf(fp, "</ul>\n");
    for (int i = 0; i < r->nfigs; ++i)
        if (!strcmp(r->figs[i].name, "overview")) {
            fprintf(fp, "<h2>overview</h2>\n<figure>\n%s<figcaption>", r->figs[i].svg);
            svg_xml_text(fp, r->figs[i].text ? r->figs[i].text : "");
            fprintf(fp, "</figcaption>\n</figure>\n");
        }
    /* each stage: its figures, then its rows */
    for (int s = 0; s < 6; ++s) {
        int any = 0;
        for (int i = 0; i < r->nrows; ++i) any |= !strcmp(r->rows[i].stage, STAGES[s]);
        if (!any) continue;
        fprintf(fp, "<h2>%s <small>(%.1f s)</small></h2>\n", STAGES[s], r->stage_s[s]);
        for (int i = 0; i < r->nfigs; ++i) {
            const char *n = r->figs[i].name;
            int mine = !strncmp(n, STAGES[s], strlen(STAGES[s])) ||
                       (s == 2 && !strcmp(n, "hydro_particles"));
            if (!mine) continue;
            fprintf(fp, "<figure>\n%s<figcaption>", r->figs[i].svg);
            svg_xml_text(fp, r->figs[i].text ? r->figs[i].text : "");
            fprintf(fp, "</figcaption>\n</figure>\n");
        }
        fprintf(fp, "<table>\n<tr><th class=\"l\">case</th><th class=\"l\">param</th><th>value</th><th>error</th>"
                "<th>seconds</th></tr>\n");
        for (int i = 0; i < r->nrows; ++i) {
            const report_row *w = &r->rows[i];
            if (strcmp(w->stage, STAGES[s])) continue;
            fprintf(fp, "<tr><td class=\"l\">%s</td><td class=\"l\">", w->kase);
            svg_xml_text(fp, w->param);
            fprintf(fp, "</td><td>%.4g</td><td>%.3g</td><td>%.3g</td></tr>\n", w->value, w->error, w->seconds);
        }
        fprintf(fp, "</table>\n");
    }
    fprintf(fp, "<p>stability rows: <em>error</em> holds the time step itself (the largest stable one, or the "
            "solver's limit), <em>value</em> the stiffness.</p>\n</body>\n</html>\n");
    return file_commit(fp, tmp, path, err, errlen);
}

int cmd_report(int argc, char **argv)
{
    report r;
    memset(&r, 0, sizeof r);
    r.threads = 1;
    r.scenes = GF_SCENES_DIR;
    report_args ra = { &r, "out/report", -1 };
    int pr = gf_parse(&REPORT_CMD, argc, argv, report_arg, &ra);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *out = ra.out;
    const int only = ra.only;
    char err[2048];
    {
        char probe[1100];
        snprintf(probe, sizeof probe, "%s/smoke-200.ini", r.scenes);
        FILE *fp = fopen(probe, "r");
        if (!fp) {
            fprintf(stderr, "granflow report: --scenes %s: no smoke-200.ini there; accepted: the project's tools/scenes/ "
                    "folder (smoke-200.ini and vshake-2000-hydro.ini)\n", r.scenes);
            return 2;
        }
        fclose(fp);
    }
    if (file_mkdirs(out, err, sizeof err)) {
        fprintf(stderr, "granflow report: --out %s: %s; accepted: a directory that can be created and written\n", out, err);
        return 2;
    }
    int (*const run[6])(report *, char *, size_t) = { report_particles, report_fields_mixing, report_hydro,
                                                        report_online, report_stability, NULL };
    static const char *const what[5] = { "particles", "fields, mixing, model vs particles", "hydro, exact solutions",
                                         "online estimate", "stability maps" };
    const double t0 = now_seconds();
    int rc = 0;
    for (int k = 0; k < 5; ++k) {
        if (only >= 0 && k != only) continue;
        fprintf(stderr, "granflow report: %s ...\n", what[k]);
        double ts = now_seconds();
        if (run[k](&r, err, sizeof err)) {
            fprintf(stderr, "granflow report: %s: %s\n", what[k], err);
            rc = 1;
            break;
        }
        ts = now_seconds() - ts;
        /* the wall time by page section (report_fields_mixing books its own three) */
        static const int sect[5] = { 0, -1, 2, 4, 5 };
        if (sect[k] >= 0) r.stage_s[sect[k]] += ts;
    }
    const double total = now_seconds() - t0;
    if (rc == 0) overview(&r);
    printf("%-10s %-28s %-22s %12s %12s\n", "stage", "case", "param", "error", "seconds");
    for (int i = 0; i < r.nrows; ++i) {
        const report_row *w = &r.rows[i];
        printf("%-10s %-28s %-22s %12.4g %12.4g\n", w->stage, w->kase, w->param, w->error, w->seconds);
    }
    if (rc == 0 && (write_csv(&r, out, err, sizeof err) || write_svgs(&r, out, err, sizeof err) ||
                    write_html(&r, out, total, err, sizeof err))) {
        fprintf(stderr, "granflow report: %s\n", err);
        rc = 1;
    }
    if (rc == 0) printf("wrote %s/report.html, report.csv and %d figures (%.1f s)\n", out, r.nfigs, total);
    for (int i = 0; i < r.nfigs; ++i) { free(r.figs[i].svg); free(r.figs[i].text); }
    free(r.rows);
    return rc;
}
