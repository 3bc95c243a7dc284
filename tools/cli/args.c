#include "args.h"
#include "fileutil.h"
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int int_arg(const char *cmd, const char *opt, const char *v, long lo, long hi, long *out)
{
    char *end;
    long t = strtol(v, &end, 10);
    if (*v == '\0' || *end || t < lo || t > hi) {
        fprintf(stderr, "granflow %s: %s '%s'; accepted: an integer in %ld .. %ld\n", cmd, opt, v, lo, hi);
        return -1;
    }
    *out = t;
    return 0;
}

int num_arg(const char *cmd, const char *opt, const char *v, double lo, double hi, double *out)
{
    char *end;
    double t = strtod(v, &end);
    if (*v == '\0' || *end || !isfinite(t) || t < lo || t > hi) {
        fprintf(stderr, "granflow %s: %s '%s'; accepted: a number in %g .. %g\n", cmd, opt, v, lo, hi);
        return -1;
    }
    *out = t;
    return 0;
}

/* ---- the tables ---------------------------------------------------------- */

/* a table's bound as a long: 2^63 and beyond are LONG_MAX (a double cannot
 * hold LONG_MAX itself) */
static long as_long(double x)
{
    if (x >= 0x1p63) return LONG_MAX;
    if (x <= -0x1p63) return LONG_MIN;
    return (long)x;
}

const char *gf_label(const gf_cmd *c, char *buf, size_t n)
{
    if (c->name) snprintf(buf, n, "%s %s", c->prog, c->name);
    else snprintf(buf, n, "%s", c->prog);
    return buf;
}

const char *gf_accepted(const gf_opt *o, char *buf, size_t n)
{
    if (o->accepted) snprintf(buf, n, "%s", o->accepted);
    else if (o->type == GF_INT) snprintf(buf, n, "an integer in %ld .. %ld", as_long(o->lo), as_long(o->hi));
    else if (o->type == GF_NUM) snprintf(buf, n, "a number in %g .. %g", o->lo, o->hi);
    else if (o->type == GF_FLAG) snprintf(buf, n, "%s alone (no value)", o->name);
    else snprintf(buf, n, "%s", o->metavar ? o->metavar : "a value");
    return buf;
}

static const gf_opt *find_opt(const gf_cmd *c, const char *name)
{
    for (const gf_opt *const *t = c->tables; t && *t; ++t)
        for (const gf_opt *o = *t; o->name; ++o)
            if (!strcmp(o->name, name) || (o->alias && !strcmp(o->alias, name))) return o;
    return NULL;
}

/* "--out DIR" of one option */
static int opt_words(const gf_opt *o, char *buf, size_t n)
{
    if (o->type == GF_FLAG) return snprintf(buf, n, "%s", o->name);
    return snprintf(buf, n, "%s %s", o->name, o->metavar ? o->metavar : "VALUE");
}

const char *gf_option_list(const gf_cmd *c, char *buf, size_t n)
{
    size_t used = 0;
    buf[0] = '\0';
    for (const gf_opt *const *t = c->tables; t && *t; ++t)
        for (const gf_opt *o = *t; o->name && used < n; ++o) {
            char w[160];
            opt_words(o, w, sizeof w);
            int k = snprintf(buf + used, n - used, "%s%s", used ? ", " : "", w);
            if (k < 0) break;
            used += (size_t)k;
        }
    return buf;
}

/* one option's line of the help: what it does, its default, what it accepts */
static void help_line(FILE *fp, const gf_opt *o, int width)
{
    char w[160], acc[600];
    opt_words(o, w, sizeof w);
    fprintf(fp, "  %-*s  %s", width, w, o->help ? o->help : "");
    if (o->alias) fprintf(fp, " (also %s)", o->alias);
    if (o->def) fprintf(fp, "; default %s", o->def);
    if (o->type != GF_FLAG) fprintf(fp, "; accepted: %s", gf_accepted(o, acc, sizeof acc));
    fprintf(fp, "\n");
}

void gf_help(FILE *fp, const gf_cmd *c)
{
    char label[128];
    gf_label(c, label, sizeof label);
    fprintf(fp, "usage: %s%s%s\n", label, c->synopsis && *c->synopsis ? " " : "", c->synopsis ? c->synopsis : "");
    /* what it does, each line indented */
    for (const char *p = c->about; p && *p;) {
        const char *e = strchr(p, '\n');
        int len = e ? (int)(e - p) : (int)strlen(p);
        fprintf(fp, "  %.*s\n", len, p);
        p = e ? e + 1 : p + len;
    }
    int width = 10;   /* "-h, --help" */
    for (const gf_opt *const *t = c->tables; t && *t; ++t)
        for (const gf_opt *o = *t; o->name; ++o) {
            char w[160];
            int k = opt_words(o, w, sizeof w);
            if (k > width) width = k;
        }
    if (width > 30) width = 30;
    fprintf(fp, "options:\n");
    for (const gf_opt *const *t = c->tables; t && *t; ++t)
        for (const gf_opt *o = *t; o->name; ++o) help_line(fp, o, width);
    fprintf(fp, "  %-*s  this help\n", width, "-h, --help");
}

int gf_arg_bad(const gf_arg *a)
{
    char label[128], acc[600];
    fprintf(stderr, "%s: %s '%s'; accepted: %s\n", gf_label(a->cmd, label, sizeof label), a->name,
            a->val ? a->val : "", a->opt ? gf_accepted(a->opt, acc, sizeof acc) : "see the help");
    return -1;
}

/* ---- the parser ---------------------------------------------------------- */

static int is_number(const char *w)
{
    char *end;
    (void)strtod(w, &end);
    return end != w && *end == '\0';
}

/* w names an option of c (or the help), with or without =VALUE */
static int is_option_word(const gf_cmd *c, const char *w)
{
    if (w[0] != '-' || w[1] == '\0') return 0;
    if (c->numbers_positional && is_number(w)) return 0;
    if (!strcmp(w, "--help") || !strcmp(w, "-h")) return 1;
    char name[80];
    const char *eq = w[1] == '-' ? strchr(w, '=') : NULL;
    size_t len = eq ? (size_t)(eq - w) : strlen(w);
    if (len >= sizeof name) return 0;
    memcpy(name, w, len);
    name[len] = '\0';
    return find_opt(c, name) != NULL;
}

static int unknown(const gf_cmd *c, const char *w)
{
    char label[128], list[3000];
    gf_label(c, label, sizeof label);
    gf_option_list(c, list, sizeof list);
    fprintf(stderr, "%s: unknown option '%s'; accepted: %s; see %s --help\n", label, w, *list ? list : "no options",
            label);
    return -1;
}

/* the number of an option of type GF_INT or GF_NUM: 0, or -1 after the message */
static int take_number(gf_arg *a)
{
    const gf_opt *o = a->opt;
    const char *v = a->val;
    char *end;
    if (o->type == GF_INT) {
        long t = strtol(v, &end, 10);
        if (*end || t < as_long(o->lo) || t > as_long(o->hi)) return gf_arg_bad(a);
        a->l = t;
        a->d = (double)t;
    } else {
        double t = strtod(v, &end);
        if (*end || !isfinite(t) || t < o->lo || t > o->hi) return gf_arg_bad(a);
        a->d = t;
    }
    return 0;
}

int gf_parse(const gf_cmd *c, int argc, char **argv, gf_arg_fn fn, void *ctx)
{
    char label[128], acc[600];
    gf_label(c, label, sizeof label);
    int words_only = 0;
    for (int i = 0; i < argc; ++i) {
        const char *w = argv[i];
        gf_arg a = { c, NULL, 0, NULL, w, 0, 0.0 };
        if (words_only || w[0] != '-' || w[1] == '\0' || (c->numbers_positional && is_number(w))) {
            if (fn(ctx, &a)) return -1;
            continue;
        }
        if (!strcmp(w, "--")) { words_only = 1; continue; }
        if (!strcmp(w, "--help") || !strcmp(w, "-h")) { gf_help(stdout, c); return 1; }
        /* --name=VALUE (long names only) */
        char name[80];
        const char *eq = w[1] == '-' ? strchr(w, '=') : NULL;
        size_t len = eq ? (size_t)(eq - w) : strlen(w);
        if (len >= sizeof name) return unknown(c, w);
        memcpy(name, w, len);
        name[len] = '\0';
        const gf_opt *o = find_opt(c, name);
        if (!o) return unknown(c, eq ? name : w);
        a.opt = o;
        a.key = o->key;
        a.name = name;
        if (o->type == GF_FLAG) {
            if (eq) {
                fprintf(stderr, "%s: %s takes no value (given '%s'); accepted: %s alone\n", label, name, eq + 1, name);
                return -1;
            }
            a.val = NULL;
        } else {
            const char *v = eq ? eq + 1 : i + 1 < argc ? argv[i + 1] : NULL;
            /* the next word one of the options: the value was left out */
            const int next_is_opt = !eq && v && is_option_word(c, v);
            if (!v || !*v || next_is_opt) {
                fprintf(stderr, "%s: %s needs a value", label, name);
                if (next_is_opt) fprintf(stderr, " (the next word, %s, is an option)", v);
                fprintf(stderr, "; accepted: %s\n", gf_accepted(o, acc, sizeof acc));
                return -1;
            }
            if (!eq) ++i;
            a.val = v;
            if ((o->type == GF_INT || o->type == GF_NUM) && take_number(&a)) return -1;
            char why[1400];
            if ((o->writes == GF_WRITES_FILE && file_check_writable(v, why, sizeof why)) ||
                (o->writes == GF_WRITES_DIR && file_check_dir_writable(v, why, sizeof why))) {
                fprintf(stderr, "%s: %s %s\n", label, name, why);
                return -1;
            }
        }
        if (fn(ctx, &a)) return -1;
    }
    return 0;
}

int gf_arg_one(const gf_arg *a, const char **slot, const char *noun, const char *accepted)
{
    if (*slot) {
        char label[128];
        fprintf(stderr, "%s: a second %s '%s'; accepted: %s\n", gf_label(a->cmd, label, sizeof label), noun, a->val,
                accepted);
        return -1;
    }
    *slot = a->val;
    return 0;
}

int gf_arg_push(const gf_arg *a, char **list, int *n, int max)
{
    if (*n >= max) {
        char label[128];
        fprintf(stderr, "%s: more than %d %s options\n", gf_label(a->cmd, label, sizeof label), max, a->name);
        return -1;
    }
    list[(*n)++] = (char *)a->val;
    return 0;
}
