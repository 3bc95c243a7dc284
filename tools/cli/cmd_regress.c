/*
 * granflow regress MANIFEST: runs the manifest's cases (granflow run, hydro
 * or mix as child processes of this binary), flattens each case's
 * summary.json (and, when asked, figures of its fields.gff) into named
 * figures, compares them with the stored baseline under each figure's
 * tolerance, prints a table, writes JUnit XML, and exits 1 on any
 * regression. --update rewrites the baseline and says what moved.
 *
 * Tolerances (README, "Regression runs and particle output"):
 *   exact          the same number (or the same string)
 *   abs A rel R    |now - base| <= A + R |base| (either alone)
 *   band K [abs A] over the case's seeds: |mean_now - mean_base| <= K std_base + A
 *   ignore         not compared
 * Strings, true, false and null are always compared exactly; timings (names
 * ending in _s, _per_s, _s_per_cycle, or starting with seconds) and the
 * figures simd, threads and source are shown, never compared.
 */
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <fnmatch.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <fcntl.h>
#include "args.h"
#include "commands.h"
#include "solver_run.h"
#include "fields_io.h"
#include "fileutil.h"
#include "flatjson.h"

enum { T_EXACT, T_NUM, T_BAND, T_IGNORE };
typedef struct tol { int kind; double abs, rel, k; } tol;
typedef struct tol_rule { char pattern[160]; tol t; } tol_rule;

enum { MAX_RULES = 64, MAX_ARGS = 96, MAX_SEEDS = 32 };

typedef struct rcase {
    char name[64];
    int line;
    char *argv[MAX_ARGS];   /* the command and its arguments, as the manifest gives them */
    int argc;
    char argbuf[4096];
    int checksum, l2;       /* figures of DIR/fields.gff */
    uint64_t seeds[MAX_SEEDS];
    int nseeds;
    tol_rule rules[MAX_RULES];
    int nrules;
} rcase;

typedef struct manifest {
    char path[1024], dir[1024], baseline[1200];
    tol_rule rules[MAX_RULES];   /* before the first case: every case's */
    int nrules;
    rcase *c;
    int n;
} manifest;

/* ------------------------------------------------------------ manifest */

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') ++s;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) s[--n] = '\0';
    return s;
}

static const char TOL_ACCEPTED[] = "exact, ignore, abs A, rel R, abs A rel R, band K [abs A] (A, R, K >= 0)";

/* "exact" | "ignore" | "abs A" | "rel R" | "abs A rel R" | "band K [abs A]" */
static int parse_tol(const char *spec, tol *t)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", spec);
    memset(t, 0, sizeof *t);
    char *save, *w = strtok_r(buf, " \t", &save);
    if (!w) return -1;
    if (!strcmp(w, "exact")) { t->kind = T_EXACT; return strtok_r(NULL, " \t", &save) ? -1 : 0; }
    if (!strcmp(w, "ignore")) { t->kind = T_IGNORE; return strtok_r(NULL, " \t", &save) ? -1 : 0; }
    t->kind = T_NUM;
    int seen = 0;
    for (; w; w = strtok_r(NULL, " \t", &save)) {
        char *v = strtok_r(NULL, " \t", &save), *end;
        if (!v) return -1;
        double x = strtod(v, &end);
        if (*end || !(x >= 0.0) || !isfinite(x)) return -1;
        if (!strcmp(w, "abs") && !(seen & 1)) { t->abs = x; seen |= 1; }
        else if (!strcmp(w, "rel") && !(seen & 2) && t->kind == T_NUM) { t->rel = x; seen |= 2; }
        else if (!strcmp(w, "band") && !seen) { t->kind = T_BAND; t->k = x; seen |= 4; }
        else return -1;
    }
    return 0;
}

static void tol_text(const tol *t, char *out, size_t n)
{
    if (t->kind == T_EXACT) snprintf(out, n, "exact");
    else if (t->kind == T_IGNORE) snprintf(out, n, "ignore");
    else if (t->kind == T_BAND) {
        if (t->abs > 0) snprintf(out, n, "band %g abs %g", t->k, t->abs);
        else snprintf(out, n, "band %g", t->k);
    } else if (t->abs > 0 && t->rel > 0) snprintf(out, n, "abs %g rel %g", t->abs, t->rel);
    else if (t->rel > 0) snprintf(out, n, "rel %g", t->rel);
    else snprintf(out, n, "abs %g", t->abs);
}

static int manifest_error(const manifest *m, int line, const char *what, const char *accepted)
{
    fprintf(stderr, "%s:%d: %s; accepted: %s\n", m->path, line, what, accepted);
    return -1;
}

static int add_rule(manifest *m, rcase *c, int line, const char *pattern, const char *spec)
{
    tol_rule *r = c ? c->rules : m->rules;
    int *n = c ? &c->nrules : &m->nrules;
    char what[400];
    if (*n == MAX_RULES) return manifest_error(m, line, "more than 64 tolerance and ignore lines", "at most 64 a case");
    snprintf(r[*n].pattern, sizeof r[*n].pattern, "%s", pattern);
    if (parse_tol(spec, &r[*n].t)) {
        snprintf(what, sizeof what, "tolerance '%s' not understood", spec);
        return manifest_error(m, line, what, TOL_ACCEPTED);
    }
    if (r[*n].t.kind == T_BAND && c && c->nseeds < 2) {
        snprintf(what, sizeof what, "a band tolerance in case [%s], which has %s", c->name,
                 c->nseeds ? "one seed" : "no seeds line before it");
        return manifest_error(m, line, what, "band K in a case with seeds = S1 S2 ... (two or more), given before it");
    }
    (*n)++;
    return 0;
}

static int parse_command(manifest *m, rcase *c, int line, const char *v)
{
    snprintf(c->argbuf, sizeof c->argbuf, "%s", v);
    char *save, *w;
    c->argc = 0;
    for (w = strtok_r(c->argbuf, " \t", &save); w; w = strtok_r(NULL, " \t", &save)) {
        if (c->argc == MAX_ARGS - 8) return manifest_error(m, line, "a command of too many words", "at most 88");
        c->argv[c->argc++] = w;
    }
    if (!c->argc || (strcmp(c->argv[0], "run") && strcmp(c->argv[0], "hydro") && strcmp(c->argv[0], "mix"))) {
        char what[300];
        snprintf(what, sizeof what, "command '%s' of case [%s]", c->argc ? c->argv[0] : "", c->name);
        return manifest_error(m, line, what, "run SCENE.ini [options], hydro SCENE.ini [options] or mix DIR|@CASE "
                              "[options] (granflow's own commands; --out and --quiet are added)");
    }
    for (int i = 1; i < c->argc; ++i) {
        if (!strcmp(c->argv[i], "--out") || !strcmp(c->argv[i], "--quiet") || !strncmp(c->argv[i], "--out=", 6) ||
            !strncmp(c->argv[i], "--quiet=", 8)) {
            char what[300];
            snprintf(what, sizeof what, "the command of [%s] gives %s", c->name, c->argv[i]);
            return manifest_error(m, line, what, "a command without --out and --quiet (regress adds them)");
        }
        if (c->argv[i][0] == '@') {
            int found = 0;
            for (int k = 0; k < m->n - 1; ++k)
                if (!strcmp(m->c[k].name, c->argv[i] + 1)) found = m->c[k].nseeds ? 2 : 1;
            if (found != 1) {
                char what[300];
                snprintf(what, sizeof what, "%s names %s", c->argv[i], found ? "a case with seeds (several directories)"
                         : "no earlier case");
                return manifest_error(m, line, what, "@NAME of a case above this one without seeds (its output "
                                      "directory)");
            }
        }
    }
    return 0;
}

static int manifest_load(manifest *m, const char *path)
{
    char err[2048], *text;
    memset(m, 0, sizeof *m);
    snprintf(m->path, sizeof m->path, "%s", path);
    if (file_slurp(path, &text, 1u << 20, err, sizeof err)) { fprintf(stderr, "granflow regress: %s\n", err); return -1; }
    snprintf(m->dir, sizeof m->dir, "%s", path);
    char *slash = strrchr(m->dir, '/');
    if (slash) *slash = '\0';
    else snprintf(m->dir, sizeof m->dir, ".");
    /* default baseline: the manifest's name with .baseline for its extension */
    snprintf(m->baseline, sizeof m->baseline, "%s", path);
    char *dot = strrchr(m->baseline, '.');
    if (dot && (!strrchr(m->baseline, '/') || dot > strrchr(m->baseline, '/'))) *dot = '\0';
    strncat(m->baseline, ".baseline", sizeof m->baseline - strlen(m->baseline) - 1);
    const char *p = text;
    char buf[4096];
    int line = 0, got, rc = 0, cap = 0;
    rcase *c = NULL;
    while (!rc && (got = text_next_line(&p, buf, sizeof buf)) != 0) {
        ++line;
        if (got < 0) { rc = manifest_error(m, line, "line too long", "at most 4095 characters"); break; }
        for (char *q = buf; *q; ++q)
            if ((*q == '#' || *q == ';') && (q == buf || q[-1] == ' ' || q[-1] == '\t')) { *q = '\0'; break; }
        char *s = trim(buf);
        if (!*s) continue;
        if (*s == '[') {
            char *e = strchr(s, ']');
            if (!e || e[1] || e == s + 1 || e - s - 1 >= 64) {
                rc = manifest_error(m, line, "a malformed case header", "[NAME] with a name of 1 to 63 characters");
                break;
            }
            *e = '\0';
            for (char *q = s + 1; *q; ++q)
                if (!(isalnum((unsigned char)*q) || *q == '-' || *q == '_' || *q == '.')) {
                    rc = manifest_error(m, line, "a case name with other characters", "letters, digits, - _ .");
                    break;
                }
            for (int k = 0; !rc && k < m->n; ++k)
                if (!strcmp(m->c[k].name, s + 1)) rc = manifest_error(m, line, "a second case of that name", "distinct names");
            if (rc) break;
            if (m->n == cap) {
                cap = cap ? 2 * cap : 16;
                rcase *nc = realloc(m->c, sizeof *nc * (size_t)cap);
                if (!nc) { rc = manifest_error(m, line, "out of memory", "a smaller manifest"); break; }
                m->c = nc;
            }
            c = &m->c[m->n++];
            memset(c, 0, sizeof *c);
            snprintf(c->name, sizeof c->name, "%s", s + 1);
            c->line = line;
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) { rc = manifest_error(m, line, "neither [CASE] nor KEY = VALUE", "[CASE] or KEY = VALUE"); break; }
        *eq = '\0';
        char *key = trim(s), *val = trim(eq + 1);
        if (!strcmp(key, "baseline") && !c) {
            if (val[0] == '/') snprintf(m->baseline, sizeof m->baseline, "%s", val);
            else snprintf(m->baseline, sizeof m->baseline, "%s/%s", m->dir, val);
        } else if (!strcmp(key, "tolerance")) rc = add_rule(m, c, line, "*", val);
        else if (!strncmp(key, "tolerance ", 10) || !strncmp(key, "tolerance\t", 10))
            rc = add_rule(m, c, line, trim(key + 10), val);
        else if (!strcmp(key, "ignore")) {
            char *save, *w;
            for (w = strtok_r(val, " \t", &save); w && !rc; w = strtok_r(NULL, " \t", &save)) rc = add_rule(m, c, line, w, "ignore");
        } else if (!c) {
            char what[300];
            snprintf(what, sizeof what, "key '%s' before the first case", key);
            rc = manifest_error(m, line, what, "baseline, tolerance [PATTERN], ignore (then [CASE] sections)");
        } else if (!strcmp(key, "command")) rc = parse_command(m, c, line, val);
        else if (!strcmp(key, "fields")) {
            char *save, *w;
            for (w = strtok_r(val, " \t", &save); w && !rc; w = strtok_r(NULL, " \t", &save)) {
                if (!strcmp(w, "checksum")) c->checksum = 1;
                else if (!strcmp(w, "l2")) c->l2 = 1;
                else rc = manifest_error(m, line, "an unknown fields figure", "checksum, l2 (or both)");
            }
        } else if (!strcmp(key, "seeds")) {
            char *save, *w;
            c->nseeds = 0;
            for (w = strtok_r(val, " \t", &save); w && !rc; w = strtok_r(NULL, " \t", &save)) {
                char *end;
                errno = 0;
                unsigned long long x = strtoull(w, &end, 10);
                if (*end || errno || w[0] == '-' || c->nseeds == MAX_SEEDS)
                    rc = manifest_error(m, line, "a seed that is not a decimal integer, or more than 32",
                                        "up to 32 seeds 0 .. 2^64-1");
                else c->seeds[c->nseeds++] = (uint64_t)x;
            }
        } else {
            char what[300];
            snprintf(what, sizeof what, "unknown key '%s' in case [%s]", key, c->name);
            rc = manifest_error(m, line, what, "command, fields, seeds, tolerance [PATTERN], ignore");
        }
    }
    free(text);
    for (int k = 0; !rc && k < m->n; ++k) {
        rcase *q = &m->c[k];
        if (!q->argc) rc = manifest_error(m, q->line, "a case without a command line", "command = run|hydro|mix ...");
        else if ((q->checksum || q->l2) && !strcmp(q->argv[0], "mix"))
            rc = manifest_error(m, q->line, "fields figures for a mix case (it writes no fields.gff)",
                                "fields = ... with run or hydro");
        else if (q->nseeds && !strcmp(q->argv[0], "mix"))
            rc = manifest_error(m, q->line, "seeds for a mix case", "seeds with run or hydro (scene.seed is set)");
    }
    if (!rc && !m->n) rc = manifest_error(m, line, "no case", "one [CASE] section or more");
    return rc;
}

/* ---------------------------------------------------------- the figures */

static int is_timing(const char *name)
{
    const char *leaf = strrchr(name, '.');
    leaf = leaf ? leaf + 1 : name;
    size_t n = strlen(leaf);
    if (!strncmp(leaf, "seconds", 7)) return 1;
    if (!strcmp(leaf, "simd") || !strcmp(leaf, "threads") || !strcmp(leaf, "source")) return 1;
    return (n > 2 && !strcmp(leaf + n - 2, "_s")) || (n > 6 && !strcmp(leaf + n - 6, "_per_s")) ||
           (n > 12 && !strcmp(leaf + n - 12, "_s_per_cycle"));
}

/* The tolerance of a figure: the last matching rule of the case, else of
 * the manifest's head, else exact. */
static tol tol_of(const manifest *m, const rcase *c, const char *name)
{
    for (int k = c->nrules - 1; k >= 0; --k)
        if (!fnmatch(c->rules[k].pattern, name, 0)) return c->rules[k].t;
    for (int k = m->nrules - 1; k >= 0; --k)
        if (!fnmatch(m->rules[k].pattern, name, 0)) return m->rules[k].t;
    return (tol){ T_EXACT, 0, 0, 0 };
}

/* One figure of a case: its value (mean over seeds), spread and count. */
typedef struct fig {
    char name[160], text[160];
    int is_number, timing;
    double num, std;
    int n;
} fig;

typedef struct figs { fig *f; int n, cap; } figs;

static fig *figs_add(figs *s)
{
    if (s->n == s->cap) {
        int cap = s->cap ? 2 * s->cap : 64;
        fig *f = realloc(s->f, sizeof *f * (size_t)cap);
        if (!f) return NULL;
        s->f = f;
        s->cap = cap;
    }
    fig *f = &s->f[s->n++];
    memset(f, 0, sizeof *f);
    return f;
}

static fig *figs_find(const figs *s, const char *name)
{
    for (int i = 0; i < s->n; ++i) if (!strcmp(s->f[i].name, name)) return &s->f[i];
    return NULL;
}

/* ------------------------------------------------------------ running */

/* The fields.gff checksum line: the FNV-1a hash of the exact sums. */
static int gff_checksum(const char *path, char *out, size_t n, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno)); return -1; }
    char head[8192];
    size_t got = fread(head, 1, sizeof head - 1, fp);
    fclose(fp);
    head[got] = '\0';
    char *c = strstr(head, "\nchecksum ");
    char hex[17];
    if (!c || sscanf(c + 10, "%16[0-9a-f]", hex) != 1) {
        snprintf(err, errlen, "%s: no checksum line in its head; accepted: a fields.gff granflow wrote", path);
        return -1;
    }
    snprintf(out, n, "\"%s\"", hex);
    return 0;
}

/* Root mean square of phi, vx, vy and T over every frame and filled cell. */
static int gff_l2(const char *path, flat_doc *d, char *err, size_t errlen)
{
    fields_file ff;
    if (fields_file_read(path, &ff, err, errlen)) return -1;
    gf_fields_dims k = gf_fields_get_dims(ff.f);
    double sum[4] = { 0, 0, 0, 0 };
    long cells = 0;
    for (int fr = 0; fr < k.frames; ++fr)
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_fields_cell_values c;
                if (gf_fields_cell(ff.f, fr, ix, iy, &c) != GF_OK || !(c.mass > 0)) continue;
                const double q[4] = { c.phi, c.vx, c.vy, c.T };
                for (int j = 0; j < 4; ++j) sum[j] += q[j] * q[j];
                cells++;
            }
    static const char *names[4] = { "fields.l2.phi", "fields.l2.vx", "fields.l2.vy", "fields.l2.T" };
    char text[64];
    int rc = 0;
    for (int j = 0; j < 4 && !rc; ++j) {
        snprintf(text, sizeof text, "%.9g", cells ? sqrt(sum[j] / cells) : 0.0);
        rc = flat_add(d, names[j], text);
    }
    fields_file_free(&ff);
    if (rc) snprintf(err, errlen, "out of memory");
    return rc;
}

static void exe_path(char *out, size_t n)
{
    ssize_t l = readlink("/proc/self/exe", out, n - 1);
    if (l <= 0) snprintf(out, n, "granflow");
    else out[l] = '\0';
}

/* The last line of a file (the child's stderr), for a failure message. */
static void last_line(const char *path, char *out, size_t n)
{
    char *text, err[256];
    out[0] = '\0';
    if (file_slurp(path, &text, 1u << 24, err, sizeof err)) return;
    size_t l = strlen(text);
    while (l && (text[l - 1] == '\n' || text[l - 1] == '\r')) text[--l] = '\0';
    char *s = strrchr(text, '\n');
    s = s ? s + 1 : text;
    char *cr = strrchr(s, '\r');
    snprintf(out, n, "%s", cr ? cr + 1 : s);
    free(text);
}

/* Runs one command of a case into dir (the child's working directory is
 * the manifest's, so paths in the manifest are relative to it). 0, or -1
 * with why in err. */
static int run_one(const manifest *m, const rcase *c, const char *work, const char *dir, int seeded, uint64_t seed,
                   flat_doc *d, char *err, size_t errlen)
{
    char exe[1024], path[1400], seedset[64];
    exe_path(exe, sizeof exe);
    if (file_mkdirs(dir, err, errlen)) return -1;
    const char *av[MAX_ARGS + 8];
    char refs[MAX_ARGS][1200];
    int ac = 0;
    av[ac++] = exe;
    for (int i = 0; i < c->argc; ++i) {
        if (c->argv[i][0] == '@') {
            snprintf(refs[i], sizeof refs[i], "%s/%s", work, c->argv[i] + 1);
            av[ac++] = refs[i];
        } else av[ac++] = c->argv[i];
    }
    if (seeded) {
        snprintf(seedset, sizeof seedset, "scene.seed=%" PRIu64, seed);
        av[ac++] = "--set";
        av[ac++] = seedset;
    }
    av[ac++] = "--out";
    av[ac++] = dir;
    av[ac++] = "--quiet";
    av[ac] = NULL;
    const char *stale[] = { "summary.json", "fields.gff" };
    for (int k = 0; k < 2; ++k) { snprintf(path, sizeof path, "%s/%s", dir, stale[k]); unlink(path); }
    char outp[1400], errp[1400];
    snprintf(outp, sizeof outp, "%s/stdout.txt", dir);
    snprintf(errp, sizeof errp, "%s/stderr.txt", dir);
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) { snprintf(err, errlen, "cannot start a process: %s", strerror(errno)); return -1; }
    if (pid == 0) {
        int fo = open(outp, O_WRONLY | O_CREAT | O_TRUNC, 0644), fe = open(errp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fo < 0 || fe < 0 || dup2(fo, 1) < 0 || dup2(fe, 2) < 0 || chdir(m->dir)) _exit(127);
        execv(exe, (char *const *)av);
        _exit(127);
    }
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) { snprintf(err, errlen, "waitpid: %s", strerror(errno)); return -1; }
    if (!WIFEXITED(status) || WEXITSTATUS(status)) {
        char last[600];
        last_line(errp, last, sizeof last);
        if (WIFEXITED(status))
            snprintf(err, errlen, "granflow %s exited with status %d (%s: %s)", c->argv[0], WEXITSTATUS(status), errp,
                     last[0] ? last : "no message");
        else snprintf(err, errlen, "granflow %s was killed by signal %d", c->argv[0], WTERMSIG(status));
        return -1;
    }
    char *text;
    snprintf(path, sizeof path, "%s/summary.json", dir);
    if (file_slurp(path, &text, 1u << 26, err, errlen)) return -1;
    char jerr[300];
    int rc = flat_parse(d, text, jerr, sizeof jerr);
    free(text);
    if (rc) { snprintf(err, errlen, "%s: not JSON: %s", path, jerr); return -1; }
    snprintf(path, sizeof path, "%s/fields.gff", dir);
    if (c->checksum) {
        char hex[40];
        if (gff_checksum(path, hex, sizeof hex, err, errlen) || flat_add(d, "fields.checksum", hex)) return -1;
    }
    if (c->l2 && gff_l2(path, d, err, errlen)) return -1;
    return 0;
}

/* Runs a case (every seed) and gathers its figures: with seeds, the mean,
 * the sample standard deviation and the count of every number, strings as
 * the first seed's (a string that differs between seeds is marked). */
static int run_case(const manifest *m, const rcase *c, const char *work, figs *out, double *secs, char *err,
                    size_t errlen)
{
    char dir[1400];
    memset(out, 0, sizeof *out);
    const int ns = c->nseeds ? c->nseeds : 1;
    double t0 = now_seconds();
    flat_doc *docs = calloc((size_t)ns, sizeof *docs);
    if (!docs) { snprintf(err, errlen, "out of memory"); return -1; }
    int rc = 0;
    for (int s = 0; s < ns && !rc; ++s) {
        if (c->nseeds) snprintf(dir, sizeof dir, "%s/%s/seed-%" PRIu64, work, c->name, c->seeds[s]);
        else snprintf(dir, sizeof dir, "%s/%s", work, c->name);
        rc = run_one(m, c, work, dir, c->nseeds > 0, c->nseeds ? c->seeds[s] : 0, &docs[s], err, errlen);
    }
    for (int i = 0; !rc && i < docs[0].n; ++i) {
        const flat_figure *f0 = &docs[0].f[i];
        fig *g = figs_add(out);
        if (!g) { snprintf(err, errlen, "out of memory"); rc = -1; break; }
        snprintf(g->name, sizeof g->name, "%s", f0->name);
        g->timing = is_timing(f0->name);
        g->n = ns;
        int all_num = f0->is_number;
        double sum = 0;
        for (int s = 0; s < ns; ++s) {
            const flat_figure *fs = flat_find(&docs[s], f0->name);
            if (!fs || !fs->is_number) all_num = 0;
            else sum += fs->num;
        }
        if (all_num && ns > 1) {
            double mean = sum / ns, ss = 0;
            for (int s = 0; s < ns; ++s) {
                double d = flat_find(&docs[s], f0->name)->num - mean;
                ss += d * d;
            }
            g->is_number = 1;
            g->num = mean;
            g->std = sqrt(ss / (ns - 1));
            snprintf(g->text, sizeof g->text, "%.17g", mean);   /* read back to the same double */
        } else {
            g->is_number = all_num;
            g->num = f0->num;
            snprintf(g->text, sizeof g->text, "%s", f0->text);
            for (int s = 1; s < ns && !all_num; ++s) {
                const flat_figure *fs = flat_find(&docs[s], f0->name);
                if (!fs || strcmp(fs->text, f0->text)) { snprintf(g->text, sizeof g->text, "\"(differs by seed)\""); break; }
            }
        }
    }
    for (int s = 0; s < ns; ++s) flat_free(&docs[s]);
    free(docs);
    *secs = now_seconds() - t0;
    return rc;
}

/* ------------------------------------------------------------ baselines */

typedef struct bcase { char name[64]; figs f; } bcase;

typedef struct baseline {
    char granflow[64], simd[32], machine[400], written[64];
    bcase *c;
    int n;
} baseline;

static void machine_text(char *out, size_t n)
{
    struct utsname u;
    char cpu[256] = "unknown CPU";
    FILE *fp = fopen("/proc/cpuinfo", "r");
    if (fp) {
        char line[512];
        while (fgets(line, sizeof line, fp))
            if (!strncmp(line, "model name", 10) || !strncmp(line, "Model", 5) || !strncmp(line, "Hardware", 8)) {
                char *c = strchr(line, ':');
                if (c) { snprintf(cpu, sizeof cpu, "%s", trim(c + 1)); cpu[strcspn(cpu, "\n")] = '\0'; }
                if (!strncmp(line, "model name", 10)) break;
            }
        fclose(fp);
    }
    if (uname(&u) == 0) snprintf(out, n, "%s %s %s; %s", u.sysname, u.release, u.machine, cpu);
    else snprintf(out, n, "unknown system; %s", cpu);
}

static void baseline_free(baseline *b)
{
    for (int i = 0; i < b->n; ++i) free(b->c[i].f.f);
    free(b->c);
    memset(b, 0, sizeof *b);
}

static bcase *baseline_find(const baseline *b, const char *name)
{
    for (int i = 0; i < b->n; ++i) if (!strcmp(b->c[i].name, name)) return &b->c[i];
    return NULL;
}

/* Format (written by --update):
 *   # comment lines
 *   granflow VERSION / simd LEVEL / machine TEXT / written DATE
 *   case NAME
 *   FIGURE VALUE [std S n N] [info]
 * 1 when the file does not exist, 0 when read, -1 with a message. */
static int baseline_load(baseline *b, const char *path)
{
    char err[2048], *text;
    memset(b, 0, sizeof *b);
    if (access(path, F_OK) != 0) return 1;
    if (file_slurp(path, &text, 1u << 26, err, sizeof err)) { fprintf(stderr, "granflow regress: %s\n", err); return -1; }
    const char *p = text;
    char buf[1024];
    int line = 0, got, rc = 0, cap = 0;
    bcase *c = NULL;
    while (!rc && (got = text_next_line(&p, buf, sizeof buf)) != 0) {
        ++line;
        char *s = trim(buf);
        if (got < 0 || (!*s || *s == '#')) continue;
        char *sp = strchr(s, ' ');
        char *rest = sp ? trim(sp + 1) : s + strlen(s);
        if (sp) *sp = '\0';
        if (!c && !strcmp(s, "granflow")) snprintf(b->granflow, sizeof b->granflow, "%s", rest);
        else if (!c && !strcmp(s, "simd")) snprintf(b->simd, sizeof b->simd, "%s", rest);
        else if (!c && !strcmp(s, "machine")) snprintf(b->machine, sizeof b->machine, "%s", rest);
        else if (!c && !strcmp(s, "written")) snprintf(b->written, sizeof b->written, "%s", rest);
        else if (!strcmp(s, "case")) {
            if (b->n == cap) {
                cap = cap ? 2 * cap : 16;
                bcase *nc = realloc(b->c, sizeof *nc * (size_t)cap);
                if (!nc) { rc = -1; break; }
                b->c = nc;
            }
            c = &b->c[b->n++];
            memset(c, 0, sizeof *c);
            snprintf(c->name, sizeof c->name, "%s", rest);
        } else if (c && *rest) {
            fig *g = figs_add(&c->f);
            if (!g) { rc = -1; break; }
            snprintf(g->name, sizeof g->name, "%s", s);
            char *q = rest;
            if (*q == '"') {           /* a string may hold spaces */
                char *e = strchr(q + 1, '"');
                q = e ? e + 1 : q + strlen(q);
            } else q += strcspn(q, " ");
            char tail[600];
            snprintf(tail, sizeof tail, "%s", q);
            *q = '\0';
            snprintf(g->text, sizeof g->text, "%s", rest);
            char *end;
            g->num = strtod(g->text, &end);
            g->is_number = end != g->text && !*end;
            g->n = 1;
            char *w, *save;
            for (w = strtok_r(tail, " ", &save); w; w = strtok_r(NULL, " ", &save)) {
                if (!strcmp(w, "info")) g->timing = 1;
                else if (!strcmp(w, "std") && (w = strtok_r(NULL, " ", &save))) g->std = strtod(w, NULL);
                else if (w && !strcmp(w, "n") && (w = strtok_r(NULL, " ", &save))) g->n = atoi(w);
            }
        } else {
            fprintf(stderr, "%s:%d: '%s' not understood; accepted: the lines granflow regress --update writes "
                    "(granflow, simd, machine, written, case NAME, FIGURE VALUE [std S n N] [info])\n", path, line, s);
            rc = -1;
        }
    }
    free(text);
    if (rc) baseline_free(b);
    return rc;
}

static int baseline_write(const char *path, const manifest *m, const figs *now, char *err, size_t errlen)
{
    char tmp[1400], mach[500], when[64];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    machine_text(mach, sizeof mach);
    time_t t = time(NULL);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", gmtime(&t));
    fprintf(fp, "# granflow regress baseline of %s, written by granflow regress --update.\n"
            "# FIGURE VALUE [std S n N] (mean, sample deviation and count over seeds) [info] (a timing or\n# the build's simd or threads: shown, not compared)\n",
            m->path);
    fprintf(fp, "granflow %s\nsimd %s\nmachine %s\nwritten %s\n", gf_version(), gf_simd_level(), mach, when);
    for (int k = 0; k < m->n; ++k) {
        fprintf(fp, "case %s\n", m->c[k].name);
        for (int i = 0; i < now[k].n; ++i) {
            const fig *g = &now[k].f[i];
            fprintf(fp, "%s %s", g->name, g->text);
            if (g->n > 1 && g->is_number) fprintf(fp, " std %.17g n %d", g->std, g->n);
            if (g->timing) fprintf(fp, " info");
            fputc('\n', fp);
        }
    }
    return file_commit(fp, tmp, path, err, errlen);
}

/* ------------------------------------------------------------ comparing */

enum { R_PASS, R_FAIL, R_NEW, R_MISSING, R_INFO, R_IGNORED };
static const char *const RESULT[] = { "pass", "FAIL", "FAIL (new)", "FAIL (missing)", "info", "ignored" };

typedef struct row {
    char name[160], base[160], now[160], tol[48];
    int result;
} row;

static int compare_fig(const fig *b, const fig *n, const tol *t, char *tt, size_t tn)
{
    tol_text(t, tt, tn);
    if (t->kind == T_IGNORE) return R_IGNORED;
    if (!b->is_number || !n->is_number) {
        snprintf(tt, tn, "exact");
        return strcmp(b->text, n->text) ? R_FAIL : R_PASS;
    }
    const double d = fabs(n->num - b->num);
    if (t->kind == T_EXACT) return n->num == b->num ? R_PASS : R_FAIL;
    if (t->kind == T_BAND) {
        snprintf(tt, tn, "band %g: %.3g", t->k, t->k * b->std + t->abs);
        return d <= t->k * b->std + t->abs ? R_PASS : R_FAIL;
    }
    return d <= t->abs + t->rel * fabs(b->num) ? R_PASS : R_FAIL;
}

/* A figure as the table shows it: as written, or a long number (a mean
 * over seeds, kept to 17 digits) to 9. */
static void shown(const fig *g, char *out, size_t n)
{
    if (g->is_number && strlen(g->text) > 12) snprintf(out, n, "%.9g", g->num);
    else snprintf(out, n, "%s", g->text);
}

/* Rows of one case: its figures now against the baseline's. */
static row *compare_case(const manifest *m, const rcase *c, const figs *now, const bcase *bc, int *nrows)
{
    row *r = calloc((size_t)now->n + (bc ? (size_t)bc->f.n : 0) + 1, sizeof *r);
    int n = 0;
    if (!r) { *nrows = 0; return NULL; }
    for (int i = 0; i < now->n; ++i) {
        const fig *g = &now->f[i];
        row *w = &r[n++];
        snprintf(w->name, sizeof w->name, "%s", g->name);
        const fig *b = bc ? figs_find(&bc->f, g->name) : NULL;
        shown(g, w->now, sizeof w->now);
        if (b) shown(b, w->base, sizeof w->base);
        else snprintf(w->base, sizeof w->base, "-");
        if (g->timing) { w->result = R_INFO; snprintf(w->tol, sizeof w->tol, "-"); continue; }
        if (!b) { w->result = R_NEW; snprintf(w->tol, sizeof w->tol, "-"); continue; }
        tol t = tol_of(m, c, g->name);
        w->result = compare_fig(b, g, &t, w->tol, sizeof w->tol);
    }
    for (int i = 0; bc && i < bc->f.n; ++i) {
        const fig *b = &bc->f.f[i];
        if (figs_find(now, b->name) || b->timing) continue;
        row *w = &r[n++];
        snprintf(w->name, sizeof w->name, "%s", b->name);
        shown(b, w->base, sizeof w->base);
        snprintf(w->now, sizeof w->now, "-");
        snprintf(w->tol, sizeof w->tol, "-");
        w->result = R_MISSING;
    }
    *nrows = n;
    return r;
}

static int failed(int result) { return result == R_FAIL || result == R_NEW || result == R_MISSING; }

static void xml_text(FILE *fp, const char *s)
{
    for (; *s; ++s) {
        switch (*s) {
        case '&': fputs("&amp;", fp); break;
        case '<': fputs("&lt;", fp); break;
        case '>': fputs("&gt;", fp); break;
        case '"': fputs("&quot;", fp); break;
        case '\'': fputs("&apos;", fp); break;
        default:
            if ((unsigned char)*s < 0x20 && *s != '\t') fputc(' ', fp);
            else fputc(*s, fp);
        }
    }
}

typedef struct case_result {
    row *rows;
    int nrows, nfail, run_failed;
    char run_err[2400];
    double secs;
} case_result;

/* One <property>, its value escaped. */
static void xml_property(FILE *fp, const char *name, const char *value)
{
    fprintf(fp, "<property name=\"%s\" value=\"", name);
    xml_text(fp, value);
    fprintf(fp, "\"/>");
}

static int write_junit(const char *path, const manifest *m, const case_result *cr, const baseline *b,
                       char *err, size_t errlen)
{
    char mach[500];
    machine_text(mach, sizeof mach);
    char tmp[1400];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    int tests = 0, fails = 0;
    double secs = 0;
    for (int k = 0; k < m->n; ++k) {
        tests += 1 + cr[k].nrows;
        fails += cr[k].nfail + cr[k].run_failed;
        secs += cr[k].secs;
    }
    fprintf(fp, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"granflow regress ");
    xml_text(fp, m->path);
    fprintf(fp, "\" tests=\"%d\" failures=\"%d\" errors=\"0\" time=\"%.3f\">\n", tests, fails, secs);
    for (int k = 0; k < m->n; ++k) {
        const rcase *c = &m->c[k];
        int skipped = 0;
        for (int i = 0; i < cr[k].nrows; ++i) skipped += cr[k].rows[i].result == R_INFO || cr[k].rows[i].result == R_IGNORED;
        fprintf(fp, "  <testsuite name=\"");
        xml_text(fp, c->name);
        fprintf(fp, "\" tests=\"%d\" failures=\"%d\" errors=\"0\" skipped=\"%d\" time=\"%.3f\">\n", 1 + cr[k].nrows,
                cr[k].nfail + cr[k].run_failed, skipped, cr[k].secs);
        fprintf(fp, "    <properties>");
        xml_property(fp, "granflow", gf_version());
        xml_property(fp, "simd", gf_simd_level());
        xml_property(fp, "machine", mach);
        xml_property(fp, "baseline", m->baseline);
        xml_property(fp, "baseline_simd", b->simd);
        xml_property(fp, "baseline_machine", b->machine);
        fprintf(fp, "</properties>\n");
        fprintf(fp, "    <testcase classname=\"");
        xml_text(fp, c->name);
        fprintf(fp, "\" name=\"command\" time=\"%.3f\">", cr[k].secs);
        if (cr[k].run_failed) {
            fprintf(fp, "<failure type=\"command\" message=\"");
            xml_text(fp, cr[k].run_err);
            fprintf(fp, "\"/>");
        }
        fprintf(fp, "</testcase>\n");
        for (int i = 0; i < cr[k].nrows; ++i) {
            const row *w = &cr[k].rows[i];
            fprintf(fp, "    <testcase classname=\"");
            xml_text(fp, c->name);
            fprintf(fp, "\" name=\"");
            xml_text(fp, w->name);
            fprintf(fp, "\" time=\"0\">");
            if (failed(w->result)) {
                char msg[700];
                snprintf(msg, sizeof msg, "%s: baseline %s, now %s, tolerance %s", w->name, w->base, w->now, w->tol);
                fprintf(fp, "<failure type=\"regression\" message=\"");
                xml_text(fp, msg);
                fprintf(fp, "\">");
                xml_text(fp, msg);
                fprintf(fp, "</failure>");
            } else if (w->result == R_INFO || w->result == R_IGNORED)
                fprintf(fp, "<skipped message=\"%s\"/>", w->result == R_INFO ? "a timing or build figure: shown, not compared" : "ignored");
            fprintf(fp, "</testcase>\n");
        }
        fprintf(fp, "  </testsuite>\n");
    }
    fprintf(fp, "</testsuites>\n");
    return file_commit(fp, tmp, path, err, errlen);
}

/* ------------------------------------------------------------ command */

static void usage_error(const char *what)
{
    fprintf(stderr, "granflow regress: %s; usage: granflow regress MANIFEST [--update] [--junit FILE] "
            "[--work DIR] [--baseline FILE] [--quiet] [--verbose]\n", what);
}

enum { RG_UPDATE = 1, RG_QUIET, RG_JUNIT, RG_WORK, RG_BASELINE, RG_VERBOSE };

static const gf_opt REGRESS_OPTS[] = {
    { .name = "--update", .type = GF_FLAG, .key = RG_UPDATE,
      .help = "rewrites the baseline from this build and says what moved" },
    { .name = "--junit", .type = GF_STR, .metavar = "FILE", .key = RG_JUNIT, .writes = GF_WRITES_FILE,
      .help = "the cases' results as JUnit XML", .def = "none", .accepted = "a file path (replaced whole)" },
    { .name = "--work", .type = GF_STR, .metavar = "DIR", .key = RG_WORK, .writes = GF_WRITES_DIR,
      .help = "where the cases' runs write", .def = "out/regress_work", .accepted = "a directory (made when missing)" },
    { .name = "--baseline", .type = GF_STR, .metavar = "FILE", .key = RG_BASELINE,
      .help = "the baseline to compare with (or to write with --update)", .def = "the manifest's baseline = FILE",
      .accepted = "a baseline file as granflow regress --update writes it" },
    { .name = "--quiet", .type = GF_FLAG, .key = RG_QUIET,
      .help = "no progress on stderr, and of the cases that pass nothing but the closing line" },
    { .name = "--verbose", .type = GF_FLAG, .key = RG_VERBOSE,
      .help = "every figure of every case in the table (by default only the failing ones)" },
    { .name = NULL }
};
static const gf_opt *const REGRESS_TABLES[] = { REGRESS_OPTS, NULL };
static const gf_cmd REGRESS_CMD = {
    .prog = "granflow", .name = "regress", .synopsis = "MANIFEST [options]", .tables = REGRESS_TABLES,
    .about = "runs the manifest's cases, compares every figure with the baseline under its tolerance: a table\n"
             "and JUnit XML; exit 1 on a regression",
};

typedef struct regress_args { const char *mpath, *junit, *work, *bpath; int update, quiet, verbose; } regress_args;

static int regress_arg(void *ctx, const gf_arg *g)
{
    regress_args *a = ctx;
    switch (g->key) {
    case 0:
        if (a->mpath) { usage_error("a second manifest"); return -1; }
        a->mpath = g->val;
        return 0;
    case RG_UPDATE: a->update = 1; return 0;
    case RG_QUIET: a->quiet = 1; return 0;
    case RG_VERBOSE: a->verbose = 1; return 0;
    case RG_JUNIT: a->junit = g->val; return 0;
    case RG_WORK: a->work = g->val; return 0;
    case RG_BASELINE: a->bpath = g->val; return 0;
    }
    return -1;
}

/* --update: what moved against the baseline b (bl 0: there is one) in the
 * figures now of the manifest's cases, a line each; the count of lines. */
static int say_moved(const manifest *m, const baseline *b, int bl, const figs *now)
{
    int moved = 0;
    if (bl == 0) printf("\nwhat moved against %s:\n", m->baseline);
    else {
        printf("\nno baseline before: writing");
        for (int k = 0; k < m->n; ++k) printf(" [%s] %d figures%s", m->c[k].name, now[k].n, k + 1 < m->n ? "," : "\n");
        moved = 1;
    }
    for (int k = 0; bl == 0 && k < m->n; ++k) {
        const bcase *bc = bl == 0 ? baseline_find(b, m->c[k].name) : NULL;
        for (int i = 0; i < now[k].n; ++i) {
            const fig *g = &now[k].f[i], *o = bc ? figs_find(&bc->f, g->name) : NULL;
            if (g->timing) continue;
            if (!o) { printf("  [%s] %s: new, %s\n", m->c[k].name, g->name, g->text); moved++; }
            else if (strcmp(o->text, g->text)) {
                if (g->is_number && o->is_number && o->num != 0)
                    printf("  [%s] %s: %s -> %s (%+.3g %%)\n", m->c[k].name, g->name, o->text, g->text,
                           100.0 * (g->num - o->num) / fabs(o->num));
                else printf("  [%s] %s: %s -> %s\n", m->c[k].name, g->name, o->text, g->text);
                moved++;
            }
        }
        for (int i = 0; bc && i < bc->f.n; ++i)
            if (!bc->f.f[i].timing && !figs_find(&now[k], bc->f.f[i].name)) {
                printf("  [%s] %s: removed (was %s)\n", m->c[k].name, bc->f.f[i].name, bc->f.f[i].text);
                moved++;
            }
    }
    if (bl == 0)
        for (int i = 0; i < b->n; ++i) {
            int found = 0;
            for (int k = 0; k < m->n; ++k) found |= !strcmp(m->c[k].name, b->c[i].name);
            if (!found) { printf("  [%s]: case removed\n", b->c[i].name); moved++; }
        }
    return moved;
}

int cmd_regress(int argc, char **argv)
{
    regress_args ra = { NULL, NULL, "out/regress_work", NULL, 0, 0, 0 };
    int pr = gf_parse(&REGRESS_CMD, argc, argv, regress_arg, &ra);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *mpath = ra.mpath, *junit = ra.junit, *work_arg = ra.work, *bpath = ra.bpath;
    const int update = ra.update, quiet = ra.quiet, verbose = ra.verbose;
    if (!mpath) { usage_error("no manifest given"); return 2; }
    manifest m;
    if (manifest_load(&m, mpath)) { free(m.c); return 2; }
    if (bpath) snprintf(m.baseline, sizeof m.baseline, "%s", bpath);
    char err[2400], work[1200];
    if (file_mkdirs(work_arg, err, sizeof err)) { fprintf(stderr, "granflow regress: %s\n", err); free(m.c); return 2; }
    /* absolute: the commands run in the manifest's directory */
    char cwd[1024];
    if (work_arg[0] != '/' && getcwd(cwd, sizeof cwd)) snprintf(work, sizeof work, "%s/%s", cwd, work_arg);
    else snprintf(work, sizeof work, "%s", work_arg);
    baseline b;
    int bl = baseline_load(&b, m.baseline);
    if (bl < 0) { free(m.c); return 2; }
    if (bl > 0 && !update) {
        fprintf(stderr, "granflow regress: no baseline %s; accepted: an existing baseline (baseline = FILE in the "
                "manifest, or --baseline FILE), or --update to write it from this build\n", m.baseline);
        free(m.c);
        return 2;
    }
    char mach[500];
    machine_text(mach, sizeof mach);
    printf("granflow regress %s: %d case%s, baseline %s\n", m.path, m.n, m.n == 1 ? "" : "s", m.baseline);
    if (bl == 0)
        printf("  baseline: granflow %s, simd=%s, %s, written %s\n", b.granflow, b.simd, b.machine, b.written);
    printf("  now:      granflow %s, simd=%s, %s\n", gf_version(), gf_simd_level(), mach);
    if (bl == 0 && strcmp(b.simd, gf_simd_level()))
        printf("  (another SIMD level than the baseline's: the DEM gives the same bits on every level, so exact "
               "figures stay exact)\n");
    figs *now = calloc((size_t)m.n, sizeof *now);
    case_result *cr = calloc((size_t)m.n, sizeof *cr);
    if (!now || !cr) { fprintf(stderr, "granflow regress: out of memory\n"); return 2; }
    int total_fail = 0;
    for (int k = 0; k < m.n; ++k) {
        const rcase *c = &m.c[k];
        const bcase *bc = bl == 0 ? baseline_find(&b, c->name) : NULL;
        if (!quiet && isatty(2)) {   /* where someone watches: which case is running */
            fprintf(stderr, "[%s] running granflow %s ...\n", c->name, c->argv[0]);
            fflush(stderr);
        }
        if (run_case(&m, c, work, &now[k], &cr[k].secs, cr[k].run_err, sizeof cr[k].run_err)) {
            cr[k].run_failed = 1;
            total_fail++;
            printf("[%s] %s: FAIL: %s\n", c->name, c->argv[0], cr[k].run_err);
            continue;
        }
        if (update) continue;
        cr[k].rows = compare_case(&m, c, &now[k], bc, &cr[k].nrows);
        for (int i = 0; i < cr[k].nrows; ++i) cr[k].nfail += failed(cr[k].rows[i].result);
        total_fail += cr[k].nfail;
        /* a line a case; its table when it fails (every figure with --verbose) */
        if (quiet && !cr[k].nfail && !verbose) continue;
        printf("[%s] granflow", c->name);
        for (int i = 0; i < c->argc; ++i) printf(" %s", c->argv[i]);
        if (c->nseeds) printf(" (seeds:%s%d)", " ", c->nseeds);
        printf(": %d figures, %d failed, %.1f s%s\n", cr[k].nrows, cr[k].nfail, cr[k].secs,
               bc ? "" : " (not in the baseline: run --update)");
        if (verbose || cr[k].nfail)
            printf("  %-46s %-16s %-16s %-18s %s\n", "figure", "baseline", "now", "tolerance", "result");
        for (int i = 0; i < cr[k].nrows; ++i) {
            const row *w = &cr[k].rows[i];
            if (!verbose && !failed(w->result)) continue;
            printf("  %-46s %-16s %-16s %-18s %s\n", w->name, w->base, w->now, w->tol, RESULT[w->result]);
        }
    }
    int rc = total_fail ? 1 : 0;
    if (junit && !update && write_junit(junit, &m, cr, &b, err, sizeof err)) {
        fprintf(stderr, "granflow regress: %s\n", err);
        rc = 2;
    }
    if (update) {
        int moved;
        if (total_fail) {
            fprintf(stderr, "granflow regress: %d case%s failed to run; the baseline %s is left as it was\n",
                    total_fail, total_fail == 1 ? "" : "s", m.baseline);
        } else {
            moved = say_moved(&m, &b, bl, now);
            if (!moved) printf("  nothing\n");
            if (baseline_write(m.baseline, &m, now, err, sizeof err)) {
                fprintf(stderr, "granflow regress: %s\n", err);
                rc = 2;
            } else printf("wrote %s (simd=%s, %s)\n", m.baseline, gf_simd_level(), mach);
        }
    } else
        printf("%s: %d case%s, %d failure%s%s\n", total_fail ? "REGRESSION" : "ok", m.n, m.n == 1 ? "" : "s",
               total_fail, total_fail == 1 ? "" : "s", total_fail || verbose ? "" : " (--verbose: every figure)");
    for (int k = 0; k < m.n; ++k) { free(now[k].f); free(cr[k].rows); }
    free(now);
    free(cr);
    if (bl == 0) baseline_free(&b);
    free(m.c);
    return rc;
}
