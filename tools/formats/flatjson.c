/* JSON flattened into named figures (see flatjson.h): a recursive-descent
 * reader of RFC 8259 values that keeps the leaves, not the tree. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "flatjson.h"

typedef struct reader {
    const char *s, *p;
    flat_doc *d;
    char *err;
    size_t errlen;
    int depth;
} reader;

static int fail(reader *r, const char *what)
{
    snprintf(r->err, r->errlen, "%s, at byte %ld", what, (long)(r->p - r->s));
    return -1;
}

static void skip(reader *r)
{
    while (*r->p == ' ' || *r->p == '\t' || *r->p == '\n' || *r->p == '\r') r->p++;
}

int flat_add(flat_doc *d, const char *name, const char *text)
{
    if (d->n == d->cap) {
        int cap = d->cap ? 2 * d->cap : 64;
        flat_figure *f = realloc(d->f, sizeof *f * (size_t)cap);
        if (!f) return -1;
        d->f = f;
        d->cap = cap;
    }
    flat_figure *f = &d->f[d->n++];
    snprintf(f->name, sizeof f->name, "%s", name);
    snprintf(f->text, sizeof f->text, "%s", text);
    char *end;
    f->num = strtod(text, &end);
    f->is_number = end != text && *end == '\0' && text[0] != '"';
    return 0;
}

/* A string's extent (quotes included) from r->p; escapes are kept as
 * written, which is all a comparison needs. */
static int string_span(reader *r, const char **a, size_t *n)
{
    const char *q = r->p;
    if (*q != '"') return fail(r, "expected a string");
    for (++q; *q && *q != '"'; ++q)
        if (*q == '\\' && q[1]) ++q;
    if (*q != '"') return fail(r, "unterminated string");
    *a = r->p;
    *n = (size_t)(q + 1 - r->p);
    r->p = q + 1;
    return 0;
}

static int value(reader *r, const char *name);

static int leaf(reader *r, const char *name, const char *a, size_t n)
{
    char text[160];
    if (n >= sizeof text) n = sizeof text - 1;
    memcpy(text, a, n);
    text[n] = '\0';
    if (flat_add(r->d, name, text)) return fail(r, "out of memory");
    return 0;
}

static int value(reader *r, const char *name)
{
    char child[160];
    skip(r);
    if (++r->depth > 64) return fail(r, "nested deeper than 64");
    const char *a = r->p;
    int rc = 0;
    if (*r->p == '{') {
        r->p++;
        skip(r);
        if (*r->p == '}') r->p++;
        else for (;;) {
            const char *k;
            size_t kn;
            skip(r);
            if (string_span(r, &k, &kn)) return -1;
            skip(r);
            if (*r->p != ':') return fail(r, "expected ':'");
            r->p++;
            int l = snprintf(child, sizeof child, "%s%s%.*s", name, *name ? "." : "", (int)(kn - 2), k + 1);
            if (l >= (int)sizeof child) return fail(r, "a member name longer than 159 characters");
            for (char *c = child; *c; ++c) if (*c == ' ') *c = '_';
            if (value(r, child)) return -1;
            skip(r);
            if (*r->p == ',') { r->p++; continue; }
            if (*r->p == '}') { r->p++; break; }
            return fail(r, "expected ',' or '}'");
        }
    } else if (*r->p == '[') {
        r->p++;
        skip(r);
        if (*r->p == ']') r->p++;
        else for (int i = 0;; ++i) {
            int l = snprintf(child, sizeof child, "%s[%d]", name, i);
            if (l >= (int)sizeof child) return fail(r, "a member name longer than 159 characters");
            if (value(r, child)) return -1;
            skip(r);
            if (*r->p == ',') { r->p++; continue; }
            if (*r->p == ']') { r->p++; break; }
            return fail(r, "expected ',' or ']'");
        }
    } else if (*r->p == '"') {
        size_t n;
        if (string_span(r, &a, &n)) return -1;
        rc = leaf(r, name, a, n);
    } else if (!strncmp(r->p, "true", 4) || !strncmp(r->p, "null", 4)) {
        r->p += 4;
        rc = leaf(r, name, a, 4);
    } else if (!strncmp(r->p, "false", 5)) {
        r->p += 5;
        rc = leaf(r, name, a, 5);
    } else {
        char *end;
        strtod(r->p, &end);
        if (end == r->p || !(*r->p == '-' || isdigit((unsigned char)*r->p))) return fail(r, "expected a value");
        r->p = end;
        rc = leaf(r, name, a, (size_t)(end - a));
    }
    r->depth--;
    return rc;
}

int flat_parse(flat_doc *d, const char *text, char *err, size_t errlen)
{
    reader r = { text, text, d, err, errlen, 0 };
    if (value(&r, "")) return -1;
    skip(&r);
    if (*r.p) return fail(&r, "text after the JSON value");
    return 0;
}

const flat_figure *flat_find(const flat_doc *d, const char *name)
{
    for (int i = 0; i < d->n; ++i)
        if (!strcmp(d->f[i].name, name)) return &d->f[i];
    return NULL;
}

void flat_free(flat_doc *d)
{
    free(d->f);
    memset(d, 0, sizeof *d);
}
