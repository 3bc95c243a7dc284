/* granflow fit knight|loglaw FILE.csv: the compaction laws of
 * include/granflow/compaction.h fitted to a tapping series read from a CSV
 * (header `t,rho`, or `tap,phi` as in taps.csv; further columns ignored); one JSON object on stdout and,
 * with --plot, an SVG of the data and the fitted curves.
 *
 * Exit status: 0 when every fit converged (status "ok", or "weak" /
 * "at_bound", which are reported on stderr too); 1 when the data do not
 * determine a law (constant, no trend, undetermined, no convergence: the
 * JSON says which); 2 for bad input (arguments, file, header, values, too
 * few points), with a message that says what, where and what is accepted.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "args.h"
#include "commands.h"
#include "fileutil.h"
#include "svgplot.h"

#define FIT_USAGE "usage: granflow fit knight FILE.csv [--from T] [--plot FILE.svg]\n" \
                  "       granflow fit loglaw FILE.csv [--from T] [--knight] [--plot FILE.svg]\n" \
                  "       granflow fit onset GAMMA=FILE.csv ... [--from T] [--percent P] [--plot FILE.svg]\n" \
                  "       granflow fit column --rho-c R --c C --rate R --phi0 PHI [options]\n" \
                  "       granflow fit knight|loglaw|onset|column --help: the options\n"

/* ---- the options of the three forms ----------------------------------- */

enum { F_FROM = 1, F_PLOT, F_KNIGHT, F_PERCENT };

static const gf_opt FIT_OPTS[] = {
    { .name = "--from", .type = GF_NUM, .metavar = "T", .key = F_FROM, .lo = 0.0, .hi = HUGE_VAL,
      .help = "fits the points with t >= T", .def = "0", .accepted = "a number of taps >= 0" },
    { .name = "--plot", .type = GF_STR, .metavar = "FILE.svg", .key = F_PLOT, .writes = GF_WRITES_FILE,
      .help = "an SVG of the data and the fitted curves", .def = "none", .accepted = "a file path (replaced whole)" },
    { .name = NULL }
};
static const gf_opt FIT_LOGLAW_OPTS[] = {
    { .name = "--knight", .type = GF_FLAG, .key = F_KNIGHT,
      .help = "Knight's law fitted to every point as well, and the mapping between the two" },
    { .name = NULL }
};
static const gf_opt FIT_ONSET_OPTS[] = {
    { .name = "--from", .type = GF_NUM, .metavar = "T", .key = F_FROM, .lo = 0.0, .hi = HUGE_VAL,
      .help = "the late-time log law is fitted to t >= T", .def = "0", .accepted = "a number of taps >= 0" },
    { .name = "--percent", .type = GF_NUM, .metavar = "P", .key = F_PERCENT, .lo = 0.0, .hi = HUGE_VAL,
      .help = "the law holds where the data are within P % of it", .def = "0.5", .accepted = "a percentage > 0" },
    { .name = "--plot", .type = GF_STR, .metavar = "FILE.svg", .key = F_PLOT, .writes = GF_WRITES_FILE,
      .help = "an SVG of the onset density against Gamma", .def = "none", .accepted = "a file path (replaced whole)" },
    { .name = NULL }
};
static const gf_opt *const FIT_KNIGHT_TABLES[] = { FIT_OPTS, NULL };
static const gf_opt *const FIT_LOGLAW_TABLES[] = { FIT_OPTS, FIT_LOGLAW_OPTS, NULL };
static const gf_opt *const FIT_ONSET_TABLES[] = { FIT_ONSET_OPTS, NULL };
static const gf_cmd FIT_KNIGHT_CMD = {
    .prog = "granflow", .name = "fit knight", .synopsis = "FILE.csv [--from T] [--plot FILE.svg]",
    .tables = FIT_KNIGHT_TABLES,
    .about = "Knight's law rho(t) = rho_c - A / (1 + B ln(1 + t / tau)) fitted to a tapping series (CSV header\n"
             "t,rho or tap,phi as granflow run writes taps.csv); one JSON object on stdout",
};
static const gf_cmd FIT_LOGLAW_CMD = {
    .prog = "granflow", .name = "fit loglaw", .synopsis = "FILE.csv [--from T] [--knight] [--plot FILE.svg]",
    .tables = FIT_LOGLAW_TABLES,
    .about = "the late-time log law rho(t) = rho_c - c / ln(K t) fitted to a tapping series (CSV header t,rho\n"
             "or tap,phi); one JSON object on stdout",
};
static const gf_cmd FIT_ONSET_CMD = {
    .prog = "granflow", .name = "fit onset", .synopsis = "GAMMA=FILE.csv ... [--from T] [--percent P] [--plot FILE.svg]",
    .tables = FIT_ONSET_TABLES,
    .about = "where the late-time log law starts to hold, curve by curve (one tapping series a Gamma), against\n"
             "Gamma; one JSON object on stdout",
};

typedef struct sample { double t, rho; long line; } sample;

typedef struct series {
    double *t, *rho;
    long *line;      /* file line of each point, after sorting */
    long n;
    int sorted;      /* 1 when the file was already in non-decreasing t */
} series;

static void series_free(series *s)
{
    free(s->t);
    free(s->rho);
    free(s->line);
    memset(s, 0, sizeof *s);
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t')) *--e = '\0';
    return s;
}

/* Splits line in place at commas into at most nf fields; returns the count. */
static int split_fields(char *line, char **f, int nf)
{
    int k = 0;
    char *p = line;
    while (k < nf) {
        char *c = strchr(p, ',');
        if (c) *c = '\0';
        f[k++] = trim(p);
        if (!c) break;
        p = c + 1;
    }
    return k;
}

static int parse_number(const char *s, double *v)
{
    if (!*s) return 0;
    char *end;
    *v = strtod(s, &end);
    return *end == '\0' && isfinite(*v);
}

static int by_t(const void *a, const void *b)
{
    const sample *x = a, *y = b;
    if (x->t < y->t) return -1;
    if (x->t > y->t) return 1;
    return (x->line > y->line) - (x->line < y->line);   /* stable: file order for ties */
}

/* Reads FILE: comment lines (#) and blank lines anywhere, then the header
 * naming t and rho as its first two columns, then data. Returns 0 or prints
 * the reason and returns -1. */
static int read_series(const char *path, series *out)
{
    memset(out, 0, sizeof *out);
    char err[1400];
    char *text = NULL;
    if (file_slurp(path, &text, (size_t)1 << 28, err, sizeof err)) {
        fprintf(stderr, "granflow fit: %s\n", err);
        return -1;
    }
    const char *p = text;
    if ((unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB && (unsigned char)p[2] == 0xBF) p += 3;
    enum { LINE_MAX_LEN = 65536 };
    char *buf = malloc(LINE_MAX_LEN);
    sample *v = NULL;
    long n = 0, cap = 0, lineno = 0;
    int have_header = 0, rc = -1;
    if (!buf) { fprintf(stderr, "granflow fit: out of memory\n"); goto done; }
    for (;;) {
        int got = text_next_line(&p, buf, LINE_MAX_LEN);
        if (got == 0) break;
        lineno++;
        if (got < 0) {
            fprintf(stderr, "granflow fit: %s:%ld: line longer than %d characters; accepted: CSV lines 't,rho[,...]'\n",
                    path, lineno, LINE_MAX_LEN - 1);
            goto done;
        }
        char *s = trim(buf);
        if (!*s || *s == '#') continue;
        char *f[3];
        int nf = split_fields(s, f, 3);
        if (!have_header) {
            double dummy;
            if (parse_number(f[0], &dummy)) {
                fprintf(stderr, "granflow fit: %s:%ld: no header line (this line holds numbers); accepted: a first line "
                        "'t,rho' naming the columns (further columns may follow and are ignored)\n", path, lineno);
                goto done;
            }
            /* t,rho; or tap,phi as granflow run writes taps.csv */
            if (nf < 2 || !((!strcmp(f[0], "t") && !strcmp(f[1], "rho")) || (!strcmp(f[0], "tap") && !strcmp(f[1], "phi")))) {
                fprintf(stderr, "granflow fit: %s:%ld: header '%s%s%s' does not start with the columns t,rho; accepted: "
                        "a header 't,rho' or 'tap,phi' (further columns may follow and are ignored)\n", path, lineno,
                        f[0], nf > 1 ? "," : "", nf > 1 ? f[1] : "");
                goto done;
            }
            have_header = 1;
            continue;
        }
        if (nf < 2) {
            fprintf(stderr, "granflow fit: %s:%ld: one column '%s', two needed; accepted: 't,rho' values such as "
                    "'100,0.612'\n", path, lineno, f[0]);
            goto done;
        }
        double t, rho;
        if (!parse_number(f[0], &t) || t < 0.0) {
            fprintf(stderr, "granflow fit: %s:%ld: t = '%s' is not a number >= 0; accepted: a finite decimal number of "
                    "taps, t >= 0\n", path, lineno, f[0]);
            goto done;
        }
        if (!parse_number(f[1], &rho)) {
            fprintf(stderr, "granflow fit: %s:%ld: rho = '%s' is not a number; accepted: a finite decimal number\n",
                    path, lineno, f[1]);
            goto done;
        }
        if (n == cap) {
            long nc = cap ? 2 * cap : 256;
            sample *u = realloc(v, sizeof *v * (size_t)nc);
            if (!u) { fprintf(stderr, "granflow fit: out of memory\n"); goto done; }
            v = u;
            cap = nc;
        }
        v[n].t = t;
        v[n].rho = rho;
        v[n].line = lineno;
        n++;
    }
    if (!have_header) {
        fprintf(stderr, "granflow fit: %s: empty (no header and no data); accepted: a header 't,rho' and one line "
                "'t,rho' per measurement\n", path);
        goto done;
    }
    out->sorted = 1;
    for (long i = 1; i < n; ++i)
        if (v[i].t < v[i - 1].t) out->sorted = 0;
    if (!out->sorted) qsort(v, (size_t)n, sizeof *v, by_t);
    out->t = malloc(sizeof(double) * (size_t)(n ? n : 1));
    out->rho = malloc(sizeof(double) * (size_t)(n ? n : 1));
    out->line = malloc(sizeof(long) * (size_t)(n ? n : 1));
    if (!out->t || !out->rho || !out->line) { fprintf(stderr, "granflow fit: out of memory\n"); series_free(out); goto done; }
    for (long i = 0; i < n; ++i) {
        out->t[i] = v[i].t;
        out->rho[i] = v[i].rho;
        out->line[i] = v[i].line;
    }
    out->n = n;
    rc = 0;
done:
    free(v);
    free(buf);
    free(text);
    return rc;
}

/* ---- JSON -------------------------------------------------------------- */

static void jnum(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, "%.10g", v);
    else fprintf(fp, "null");
}

static void jstr(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; ++s) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\') fprintf(fp, "\\%c", ch);
        else if (ch < 0x20) fprintf(fp, "\\u%04x", ch);
        else fputc(ch, fp);
    }
    fputc('"', fp);
}

static const char *fit_status(const gf_compaction_fit *f) { return gf_compaction_issue_str(f->issue); }

static void json_fit(FILE *fp, const gf_compaction_fit *f, int knight, double from)
{
    static const char *kn[4] = { "rho_c", "A", "B", "tau" }, *ln[3] = { "rho_c", "c", "K" };
    const char **nm = knight ? kn : ln;
    fprintf(fp, "\"law\":\"%s\",\"from\":", knight ? "knight" : "loglaw");
    jnum(fp, from);
    fprintf(fp, ",\"points\":%ld,\"status\":\"%s\",\"library_status\":\"%s\"", f->n_used, fit_status(f),
            gf_status_str(f->status));
    for (int j = 0; j < f->nparams; ++j) {
        fprintf(fp, ",\"%s\":", nm[j]);
        jnum(fp, f->p[j]);
    }
    fprintf(fp, ",\"se\":{");
    for (int j = 0; j < f->nparams; ++j) {
        fprintf(fp, "%s\"%s\":", j ? "," : "", nm[j]);
        jnum(fp, f->se[j]);
    }
    fprintf(fp, "},\"rms\":");
    jnum(fp, f->rms);
    fprintf(fp, ",\"r2\":");
    jnum(fp, f->r2);
    fprintf(fp, ",\"iterations\":%d,\"trend_z\":", f->iterations);
    jnum(fp, f->trend_z);
    fprintf(fp, ",\"t_range\":[");
    jnum(fp, f->t_min);
    fputc(',', fp);
    jnum(fp, f->t_max);
    fprintf(fp, "]");
}

/* ---- SVG --------------------------------------------------------------- */

typedef struct curve {
    const gf_compaction_fit *f;
    int knight;
    double t_lo;              /* drawn from here to the right edge */
    const char *label, *color, *dash;
} curve;

static double curve_at(const curve *c, double t)
{
    const double *p = c->f->p;
    return c->knight ? gf_compaction_knight_rho(t, p[0], p[1], p[2], p[3]) : gf_compaction_loglaw_rho(t, p[0], p[1], p[2]);
}

static int write_plot(const char *svg, const char *csv, const series *S, double from, const curve *cv, int ncv)
{
    enum { NC = 400 };
    svg_frame P = { 86.0, 730.0, 48.0, 418.0, 0, 0, 0, 0, 1, 0 };
    const double W = 760.0, H = 490.0;
    double tmin = INFINITY, tmax = -INFINITY, rmin = INFINITY, rmax = -INFINITY;
    long hidden = 0;
    for (long i = 0; i < S->n; ++i) {
        if (!(S->t[i] > 0.0)) { hidden++; continue; }
        tmin = fmin(tmin, S->t[i]);
        tmax = fmax(tmax, S->t[i]);
        rmin = fmin(rmin, S->rho[i]);
        rmax = fmax(rmax, S->rho[i]);
    }
    if (!isfinite(tmin)) {
        fprintf(stderr, "granflow fit: --plot %s: no point with t > 0 to show on a log t axis\n", svg);
        return -1;
    }
    P.a0 = floor(log10(tmin));
    P.a1 = ceil(log10(tmax));
    if (P.a1 <= P.a0) P.a1 = P.a0 + 1.0;
    /* the curves may reach beyond the data, but only a little is worth showing */
    double span = fmax(rmax - rmin, 1e-6 * fmax(fabs(rmax), 1.0));
    const double lo_cap = rmin - 0.25 * span, hi_cap = rmax + 0.25 * span;   /* from the data alone */
    for (int k = 0; k < ncv; ++k)
        for (int i = 0; i < NC; ++i) {
            double t = pow(10.0, P.a0 + (P.a1 - P.a0) * i / (NC - 1));
            if (t < cv[k].t_lo) continue;
            double r = curve_at(&cv[k], t);
            if (!isfinite(r)) continue;
            rmin = fmin(rmin, fmax(r, lo_cap));
            rmax = fmax(rmax, fmin(r, hi_cap));
        }
    double pad = 0.05 * (rmax - rmin > 0 ? rmax - rmin : span);
    P.b0 = rmin - pad;
    P.b1 = rmax + pad;

    char tmp[1200], err[1400];
    FILE *fp = file_open_tmp(svg, tmp, sizeof tmp, err, sizeof err);
    if (!fp) { fprintf(stderr, "granflow fit: --plot: %s\n", err); return -1; }
    fprintf(fp, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" viewBox=\"0 0 %g %g\" "
            "font-family=\"Helvetica, Arial, sans-serif\" font-size=\"12\">\n", W, H, W, H);
    fprintf(fp, "<rect width=\"%g\" height=\"%g\" fill=\"white\"/>\n", W, H);
    fprintf(fp, "<defs><clipPath id=\"plot\"><rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\"/></clipPath></defs>\n",
            P.x0, P.y0, P.x1 - P.x0, P.y1 - P.y0);
    fprintf(fp, "<text x=\"%g\" y=\"26\" font-size=\"14\" text-anchor=\"middle\">", 0.5 * (P.x0 + P.x1));
    svg_xml_text(fp, csv);
    fprintf(fp, ": compaction</text>\n");

    svg_axes(fp, &P, "t (taps)", "density \xcf\x81");

    /* --from, data, curves */
    if (from > 0.0 && log10(from) > P.a0 && log10(from) < P.a1)
        fprintf(fp, "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"#888\" stroke-dasharray=\"3 3\"/>\n"
                "<text x=\"%.2f\" y=\"%g\" fill=\"#666\" font-size=\"10\">--from %g</text>\n",
                svg_px(&P, from), P.y0, svg_px(&P, from), P.y1, svg_px(&P, from) + 4, P.y1 - 6, from);
    /* the data lie inside the frame by construction: not clipped, so points on the edge stay whole */
    fprintf(fp, "<g stroke=\"#1f4e99\" stroke-width=\"1\">\n");
    for (long i = 0; i < S->n; ++i) {
        if (!(S->t[i] > 0.0)) continue;
        int used = S->t[i] >= from;
        fprintf(fp, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"2.6\" fill=\"%s\"/>\n", svg_px(&P, S->t[i]), svg_py(&P, S->rho[i]),
                used ? "#1f4e99" : "none");
    }
    fprintf(fp, "</g>\n<g clip-path=\"url(#plot)\">\n");
    for (int k = 0; k < ncv; ++k) {
        int open = 0;
        for (int i = 0; i < NC; ++i) {
            double t = pow(10.0, P.a0 + (P.a1 - P.a0) * i / (NC - 1));
            double r = t >= cv[k].t_lo ? curve_at(&cv[k], t) : NAN;
            if (!isfinite(r)) {
                if (open) fprintf(fp, "\"/>\n");
                open = 0;
                continue;
            }
            if (!open)
                fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s%s%s points=\"", cv[k].color,
                        cv[k].dash ? " stroke-dasharray=\"" : "", cv[k].dash ? cv[k].dash : "", cv[k].dash ? "\"" : "");
            fprintf(fp, "%s%.2f,%.2f", open ? " " : "", svg_px(&P, t), svg_py(&P, r));
            open = 1;
        }
        if (open) fprintf(fp, "\"/>\n");
    }
    fprintf(fp, "</g>\n");

    /* legend, top left (the data rise to the right) */
    double lx = P.x0 + 12, ly = P.y0 + 12, lh = 18.0 * (ncv + 1 + (from > 0.0) + (hidden > 0)) + 8;
    fprintf(fp, "<rect x=\"%g\" y=\"%g\" width=\"300\" height=\"%g\" fill=\"white\" fill-opacity=\"0.9\" "
            "stroke=\"#999\"/>\n", lx, ly, lh);
    double yy = ly + 17;
    fprintf(fp, "<circle cx=\"%g\" cy=\"%g\" r=\"2.6\" fill=\"#1f4e99\" stroke=\"#1f4e99\"/><text x=\"%g\" y=\"%g\">"
            "data (%ld points)</text>\n", lx + 14, yy - 4, lx + 30, yy, S->n - hidden);
    if (from > 0.0) {
        yy += 18;
        fprintf(fp, "<circle cx=\"%g\" cy=\"%g\" r=\"2.6\" fill=\"none\" stroke=\"#1f4e99\"/><text x=\"%g\" y=\"%g\">"
                "data with t &lt; --from</text>\n", lx + 14, yy - 4, lx + 30, yy);
    }
    for (int k = 0; k < ncv; ++k) {
        yy += 18;
        fprintf(fp, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-width=\"2\"%s%s%s/>"
                "<text x=\"%g\" y=\"%g\">", lx + 6, yy - 4, lx + 24, yy - 4, cv[k].color,
                cv[k].dash ? " stroke-dasharray=\"" : "", cv[k].dash ? cv[k].dash : "", cv[k].dash ? "\"" : "",
                lx + 30, yy);
        svg_xml_text(fp, cv[k].label);
        fprintf(fp, "</text>\n");
    }
    if (hidden > 0) {
        yy += 18;
        fprintf(fp, "<text x=\"%g\" y=\"%g\" fill=\"#666\">%ld point%s at t = 0 not shown (log axis)</text>\n", lx + 6,
                yy, hidden, hidden == 1 ? "" : "s");
    }
    fprintf(fp, "</svg>\n");
    if (file_commit(fp, tmp, svg, err, sizeof err)) {
        fprintf(stderr, "granflow fit: --plot: %s\n", err);
        return -1;
    }
    return 0;
}

/* ---- the command ------------------------------------------------------- */

static int fit_failed(const gf_compaction_fit *f) { return f->status != GF_OK; }

static void report_issue(const char *path, const char *what, const gf_compaction_fit *f)
{
    if (f->issue == GF_COMPACTION_FIT_OK) return;
    fprintf(stderr, "granflow fit: %s: %s fit: %s (%s)%s\n", path, what, gf_compaction_issue_str(f->issue),
            gf_compaction_issue_describe(f->issue),
            f->issue == GF_COMPACTION_FIT_NO_TREND ? "; accepted: data whose rho rises with ln t" : "");
}

/* points the law would use: t >= from (and t > 0 for the log law) */
static long count_used(const series *S, double from, int loglaw, long *first)
{
    long c = 0;
    *first = -1;
    for (long i = 0; i < S->n; ++i)
        if (S->t[i] >= from && (!loglaw || S->t[i] > 0.0)) {
            if (*first < 0) *first = i;
            c++;
        }
    return c;
}

/* granflow fit onset G=FILE.csv ... [--from T] [--percent P] [--plot FILE.svg]:
 * for every curve (Gamma G), the log law fitted to t >= T and the density
 * from which on it holds within P % (gf_compaction_find_onset); one JSON
 * object, and an SVG of the onset density against Gamma. */
typedef struct onset_args {
    const char *plot;
    double from, percent;
    double gam[64];
    const char *files[64];
    int nc;
} onset_args;

static int onset_arg(void *ctx, const gf_arg *g)
{
    onset_args *a = ctx;
    switch (g->key) {
    case F_PLOT: a->plot = g->val; return 0;
    case F_FROM: a->from = g->d; return 0;
    case F_PERCENT:
        if (!(g->d > 0.0)) return gf_arg_bad(g);
        a->percent = g->d;
        return 0;
    }
    const char *w = g->val, *eq = strchr(w, '=');
    char *end;
    double gm = eq ? strtod(w, &end) : NAN;
    if (!eq || end != eq || !isfinite(gm) || !eq[1]) {
        fprintf(stderr, "granflow fit onset: '%s'; accepted: GAMMA=FILE.csv, e.g. 1.5=taps.csv\n", w);
        return -1;
    }
    if (a->nc == 64) { fprintf(stderr, "granflow fit onset: more than 64 curves\n"); return -1; }
    a->gam[a->nc] = gm;
    a->files[a->nc++] = eq + 1;
    return 0;
}

static int cmd_onset(int argc, char **argv)
{
    onset_args a = { .percent = 0.5 };
    int pr = gf_parse(&FIT_ONSET_CMD, argc - 1, argv + 1, onset_arg, &a);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *plot = a.plot;
    const double from = a.from, percent = a.percent;
    const double *gam = a.gam;
    const char **files = a.files;
    const int nc = a.nc;
    if (nc == 0) {
        fprintf(stderr, "granflow fit onset: no curves; usage: granflow fit onset GAMMA=FILE.csv ... [--from T] "
                "[--percent P] [--plot FILE.svg]\n");
        return 2;
    }
    double orho[64], ot[64];
    int ok[64];
    printf("{\"percent\":%g,\"from\":%g,\"curves\":[", percent, from);
    for (int k = 0; k < nc; ++k) {
        series S;
        if (read_series(files[k], &S)) { printf("]}\n"); return 2; }
        gf_compaction_fit f;
        gf_compaction_fit_loglaw(S.t, S.rho, NULL, S.n, from, NULL, &f);
        gf_compaction_onset o;
        gf_compaction_find_onset(S.t, S.rho, S.n, &f, percent, &o);
        ok[k] = o.status == GF_OK;
        orho[k] = o.rho;
        ot[k] = o.t;
        printf("%s\n {\"gamma\":%g,\"file\":", k ? "," : "", gam[k]);
        jstr(stdout, files[k]);
        printf(",\"fit\":\"%s\",\"rho_c\":", fit_status(&f));
        jnum(stdout, f.p[GF_COMPACTION_LOGLAW_RHO_C]);
        printf(",\"c\":"); jnum(stdout, f.p[GF_COMPACTION_LOGLAW_C]);
        printf(",\"K\":"); jnum(stdout, f.p[GF_COMPACTION_LOGLAW_K]);
        printf(",\"onset_status\":\"%s\",\"onset_t\":", gf_status_str(o.status));
        jnum(stdout, o.t);
        printf(",\"onset_rho\":"); jnum(stdout, o.rho);
        printf(",\"deviation_before\":"); jnum(stdout, o.worst_before);
        printf("}");
        if (!ok[k]) fprintf(stderr, "granflow fit onset: %s (Gamma %g): %s\n", files[k], gam[k],
                            f.status != GF_OK ? "the late-time fit failed" : "not even the last point is within the tolerance");
        series_free(&S);
    }
    printf("]}\n");
    if (plot) {
        char tmp[1200], err[1024];
        FILE *fp = file_open_tmp(plot, tmp, sizeof tmp, err, sizeof err);
        if (!fp) { fprintf(stderr, "%s\n", err); return 1; }
        double g0 = INFINITY, g1 = -INFINITY, r0 = INFINITY, r1 = -INFINITY;
        for (int k = 0; k < nc; ++k) {
            g0 = fmin(g0, gam[k]); g1 = fmax(g1, gam[k]);
            if (ok[k]) { r0 = fmin(r0, orho[k]); r1 = fmax(r1, orho[k]); }
        }
        if (!(g1 > g0)) { g0 -= 0.5; g1 += 0.5; }
        if (!(r1 > r0)) { r0 = isfinite(r0) ? r0 - 0.01 : 0.5; r1 = isfinite(r1) ? r1 + 0.01 : 0.9; }
        { double dg = 0.1 * (g1 - g0), dr = 0.1 * (r1 - r0); g0 -= dg; g1 += dg; r0 -= dr; r1 += dr; }
        const double W = 560, H = 380, L = 70, R = 20, T = 30, B = 50;
        fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" font-family=\"sans-serif\" "
                "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n", W, H);
        fprintf(fp, "<text x=\"%g\" y=\"18\" text-anchor=\"middle\">onset of the log law within %g %% (fit from t = %g)</text>\n",
                W / 2, percent, from);
        fprintf(fp, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" stroke=\"black\"/>\n", L, T,
                W - L - R, H - T - B);
        for (int q = 0; q <= 4; ++q) {
            double g = g0 + (g1 - g0) * q / 4, r = r0 + (r1 - r0) * q / 4;
            double x = L + (W - L - R) * q / 4, y = H - B - (H - T - B) * q / 4;
            fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%.3g</text>\n", x, H - B + 16, g);
            fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"end\">%.4g</text>\n", L - 6, y + 4, r);
        }
        fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">Gamma</text>\n", (L + W - R) / 2, H - 12);
        fprintf(fp, "<text x=\"16\" y=\"%g\" transform=\"rotate(-90 16 %g)\" text-anchor=\"middle\">onset density</text>\n",
                (T + H - B) / 2, (T + H - B) / 2);
        fprintf(fp, "<polyline fill=\"none\" stroke=\"#c0392b\" points=\"");
        for (int k = 0; k < nc; ++k)
            if (ok[k])
                fprintf(fp, "%.1f,%.1f ", L + (gam[k] - g0) / (g1 - g0) * (W - L - R),
                        H - B - (orho[k] - r0) / (r1 - r0) * (H - T - B));
        fprintf(fp, "\"/>\n");
        for (int k = 0; k < nc; ++k) {
            if (!ok[k]) continue;
            double x = L + (gam[k] - g0) / (g1 - g0) * (W - L - R), y = H - B - (orho[k] - r0) / (r1 - r0) * (H - T - B);
            int right = x > W / 2;   /* labels towards the middle, inside the frame */
            fprintf(fp, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"#c0392b\"/><text x=\"%.1f\" y=\"%.1f\" "
                    "text-anchor=\"%s\">from tap %.3g</text>\n", x, y, right ? x - 6 : x + 6, y - 8,
                    right ? "end" : "start", ot[k]);
        }
        fprintf(fp, "</svg>\n");
        if (file_commit(fp, tmp, plot, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
    }
    for (int k = 0; k < nc; ++k)
        if (!ok[k]) return 1;
    return 0;
}

typedef struct law_args { const gf_cmd *cmd; const char *path, *plot; double from; int also_knight; } law_args;

static int law_arg(void *ctx, const gf_arg *g)
{
    law_args *a = ctx;
    switch (g->key) {
    case F_FROM: a->from = g->d; return 0;
    case F_PLOT: a->plot = g->val; return 0;
    case F_KNIGHT: a->also_knight = 1; return 0;
    }
    if (a->path) {
        fprintf(stderr, "granflow %s: a second file '%s'; accepted: one FILE.csv\n", a->cmd->name, g->val);
        return -1;
    }
    a->path = g->val;
    return 0;
}

/* --knight of the log law: Knight's fit read as the log law (c = A / B,
 * K = exp(1/B) / tau) against the log law's own, the "mapping" object. */
static void json_knight_mapping(const gf_compaction_fit *kfit, const gf_compaction_fit *main_fit)
{
    /* Knight = log law in t + tau: c = A/B, K = exp(1/B) / tau. The
     * hydrodynamic reading tau = c eta0 / F = 1 / K holds for B >> 1. */
    const double *k = kfit->p, *l = main_fit->p;
    double ab = k[GF_COMPACTION_KNIGHT_A] / k[GF_COMPACTION_KNIGHT_B], Kk = exp(1.0 / k[GF_COMPACTION_KNIGHT_B]) / k[GF_COMPACTION_KNIGHT_TAU];
    printf("},\"mapping\":{\"c\":");
    jnum(stdout, l[GF_COMPACTION_LOGLAW_C]);
    printf(",\"A_over_B\":");
    jnum(stdout, ab);
    printf(",\"c_rel_diff\":");
    jnum(stdout, l[GF_COMPACTION_LOGLAW_C] / ab - 1.0);
    printf(",\"tau_knight\":");
    jnum(stdout, k[GF_COMPACTION_KNIGHT_TAU]);
    printf(",\"tau_hydro\":");   /* c eta0 / F = 1 / K */
    jnum(stdout, 1.0 / l[GF_COMPACTION_LOGLAW_K]);
    printf(",\"tau_late_time\":");   /* exp(1/B) / K, the exact late-time identity */
    jnum(stdout, exp(1.0 / k[GF_COMPACTION_KNIGHT_B]) / l[GF_COMPACTION_LOGLAW_K]);
    printf(",\"K\":");
    jnum(stdout, l[GF_COMPACTION_LOGLAW_K]);
    printf(",\"K_knight\":");
    jnum(stdout, Kk);
    printf(",\"K_rel_diff\":");
    jnum(stdout, l[GF_COMPACTION_LOGLAW_K] / Kk - 1.0);
    printf(",\"rho_c_diff\":");
    jnum(stdout, l[GF_COMPACTION_LOGLAW_RHO_C] - k[GF_COMPACTION_KNIGHT_RHO_C]);
    printf("}");
}

/* --plot: the data and the fitted curves (Knight's, the log law's) as an
 * SVG; the "plot" member on success. 0, or 1 when it was not written. */
static int plot_fits(const char *plot, const char *path, const series *S, double from, int knight, int loglaw,
                     const gf_compaction_fit *main_fit, const gf_compaction_fit *kfit)
{
    curve cv[2];
    int ncv = 0;
    char lab[2][160];
    const gf_compaction_fit *kf = knight ? main_fit : kfit;
    if (kf && isfinite(kf->p[0])) {
        snprintf(lab[ncv], sizeof lab[ncv], "Knight: rho_c %.4g, A %.3g, B %.3g, tau %.3g", kf->p[0], kf->p[1],
                 kf->p[2], kf->p[3]);
        cv[ncv] = (curve){ kf, 1, knight ? from : 0.0, lab[ncv], "#c0392b", NULL };
        ncv++;
    }
    if (loglaw && isfinite(main_fit->p[0])) {
        snprintf(lab[ncv], sizeof lab[ncv], "log law: rho_c %.4g, c %.3g, K %.3g", main_fit->p[0], main_fit->p[1],
                 main_fit->p[2]);
        cv[ncv] = (curve){ main_fit, 0, main_fit->t_min, lab[ncv], "#1e8449", "7 4" };
        ncv++;
    }
    if (write_plot(plot, path, S, from, cv, ncv)) return 1;
    printf(",\"plot\":");
    jstr(stdout, plot);
    return 0;
}

int cmd_fit(int argc, char **argv)
{
    if (argc < 1) {
        fprintf(stderr, "granflow fit: no law given\n" FIT_USAGE);
        return 2;
    }
    const char *law = argv[0];
    if (!strcmp(law, "--help") || !strcmp(law, "-h")) {
        printf("usage: granflow fit knight|loglaw|onset|column ARGS [options]; the four forms:\n\n");
        gf_help(stdout, &FIT_KNIGHT_CMD);
        printf("\n");
        gf_help(stdout, &FIT_LOGLAW_CMD);
        printf("\n");
        gf_help(stdout, &FIT_ONSET_CMD);
        printf("\n");
        gf_help(stdout, &FIT_COLUMN_CMD);
        return 0;
    }
    if (!strcmp(law, "onset")) return cmd_onset(argc, argv);
    if (!strcmp(law, "column")) return cmd_fit_column(argc, argv);
    int knight = !strcmp(law, "knight"), loglaw = !strcmp(law, "loglaw");
    if (!knight && !loglaw) {
        fprintf(stderr, "granflow fit: unknown law '%s'; accepted: knight, loglaw, onset, column\n" FIT_USAGE, law);
        return 2;
    }
    law_args la = { knight ? &FIT_KNIGHT_CMD : &FIT_LOGLAW_CMD, NULL, NULL, 0.0, 0 };
    int pr = gf_parse(la.cmd, argc - 1, argv + 1, law_arg, &la);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *path = la.path, *plot = la.plot;
    const int also_knight = la.also_knight;
    const double from = la.from;
    if (!path) {
        fprintf(stderr, "granflow fit %s: no CSV file given\n" FIT_USAGE, law);
        return 2;
    }

    series S;
    if (read_series(path, &S)) return 2;
    const int need = knight ? 5 : 4;
    long first, used = count_used(&S, from, loglaw, &first);
    double tlast = S.n ? S.t[S.n - 1] : NAN;
    if (S.n > 0 && used == 0 && from > tlast) {
        fprintf(stderr, "granflow fit %s: --from %g is beyond the data: the largest t in %s is %g (line %ld); accepted: "
                "--from T with T <= %g, leaving at least %d points\n", law, from, path, tlast, S.line[S.n - 1], tlast,
                need);
        series_free(&S);
        return 2;
    }
    if (used < need) {
        if (S.n == 0)
            fprintf(stderr, "granflow fit %s: %s: a header but no data lines; the %s law needs at least %d points; "
                    "accepted: one line 't,rho' per measurement\n", law, path, knight ? "Knight" : "log", need);
        else
            fprintf(stderr, "granflow fit %s: %s: %ld data point%s with t %s %g%s (of %ld, lines %ld-%ld); the %s law "
                    "needs at least %d; accepted: at least %d points there, or a smaller --from\n", law, path, used,
                    used == 1 ? "" : "s", loglaw && from <= 0.0 ? ">" : ">=", from,
                    loglaw && from > 0.0 ? " (and t > 0)" : "", S.n, S.line[0], S.line[S.n - 1],
                    knight ? "Knight" : "log", need, need);
        series_free(&S);
        return 2;
    }
    if (also_knight && S.n < 5) {
        fprintf(stderr, "granflow fit loglaw --knight: %s: %ld data points; Knight's law (fitted to every point) needs "
                "at least 5; accepted: at least 5 points, or no --knight\n", path, S.n);
        series_free(&S);
        return 2;
    }
    if (!S.sorted) fprintf(stderr, "granflow fit: %s: rows not in increasing t; sorted by t\n", path);

    gf_compaction_fit main_fit, kfit;
    if (knight) gf_compaction_fit_knight(S.t, S.rho, NULL, S.n, from, NULL, &main_fit);
    else gf_compaction_fit_loglaw(S.t, S.rho, NULL, S.n, from, NULL, &main_fit);
    if (also_knight) gf_compaction_fit_knight(S.t, S.rho, NULL, S.n, 0.0, NULL, &kfit);

    printf("{\"file\":");
    jstr(stdout, path);
    printf(",");
    json_fit(stdout, &main_fit, knight, from);
    if (loglaw) {
        printf(",\"one_over_K\":");
        jnum(stdout, 1.0 / main_fit.p[GF_COMPACTION_LOGLAW_K]);
    }
    if (also_knight) {
        printf(",\"knight\":{");
        json_fit(stdout, &kfit, 1, 0.0);
        json_knight_mapping(&kfit, &main_fit);
    }
    int rc = fit_failed(&main_fit) || (also_knight && fit_failed(&kfit)) ? 1 : 0;
    if (plot && plot_fits(plot, path, &S, from, knight, loglaw, &main_fit, also_knight ? &kfit : NULL)) rc = rc ? rc : 1;
    printf("}\n");
    report_issue(path, knight ? "Knight" : "log-law", &main_fit);
    if (also_knight) report_issue(path, "Knight (every point)", &kfit);
    series_free(&S);
    return rc;
}
