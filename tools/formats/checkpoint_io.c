/* Checkpoint files of granflow run: see checkpoint_io.h for the layout. */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "checkpoint_io.h"
#include "fileutil.h"

static const char MAGIC[] = "granflow-checkpoint 1\n";
static const size_t MAX_FILE = (size_t)1 << 34;   /* 16 GiB */

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    return h;
}

int ckfile_write(const char *path, const ck_part *parts, int nparts, char *err, size_t errlen)
{
    char tmp[1200], line[160];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    uint64_t h = fnv(1469598103934665603ull, MAGIC, strlen(MAGIC));
    int bad = fputs(MAGIC, fp) < 0;
    for (int q = 0; q < nparts && !bad; ++q) {
        int l = snprintf(line, sizeof line, "part %s %zu\n", parts[q].name, parts[q].bytes);
        h = fnv(h, line, (size_t)l);
        h = fnv(h, parts[q].data, parts[q].bytes);
        h = fnv(h, "\n", 1);
        bad = fputs(line, fp) < 0 || (parts[q].bytes && fwrite(parts[q].data, 1, parts[q].bytes, fp) != parts[q].bytes) ||
              fputc('\n', fp) == EOF;
    }
    if (!bad) bad = fprintf(fp, "checksum %016" PRIx64 "\n", h) < 0;
    if (bad) {
        snprintf(err, errlen, "%s: write error: %s", tmp, strerror(errno));
        fclose(fp);
        remove(tmp);
        return -1;
    }
    return file_commit(fp, tmp, path, err, errlen);
}

void ckfile_free(ckfile *f)
{
    free(f->data);
    memset(f, 0, sizeof *f);
}

int ckfile_read(const char *path, ckfile *f, char *err, size_t errlen)
{
    memset(f, 0, sizeof *f);
    snprintf(f->path, sizeof f->path, "%s", path);
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        snprintf(err, errlen, "%s: cannot open: %s; accepted: a checkpoint written by granflow run --checkpoint-every",
                 path, strerror(errno));
        return -1;
    }
    size_t cap = 1 << 16, n = 0, got;
    unsigned char *t = malloc(cap);
    while (t && (got = fread(t + n, 1, cap - n, fp)) > 0) {
        n += got;
        if (n == cap) {
            unsigned char *u = cap < MAX_FILE ? realloc(t, cap * 2) : NULL;
            if (!u) { free(t); t = NULL; break; }
            t = u;
            cap *= 2;
        }
    }
    int rerr = ferror(fp);
    fclose(fp);
    if (!t || rerr) {
        free(t);
        snprintf(err, errlen, "%s: %s", path, rerr ? "read error" : "out of memory (or larger than 16 GiB)");
        return -1;
    }
    f->data = t;
    f->size = n;
    const size_t ml = strlen(MAGIC);
    if (n < ml || memcmp(t, MAGIC, ml)) {
        snprintf(err, errlen, "%s: not a granflow checkpoint (the first line is not 'granflow-checkpoint 1'); "
                 "accepted: a checkpoint written by granflow run --checkpoint-every", path);
        ckfile_free(f);
        return -1;
    }
    /* the last line is the checksum of every byte before it: checked first,
     * so nothing of a damaged or truncated file is parsed */
    const size_t cl = 26;   /* "checksum " + 16 hex digits + newline */
    char hex[17];
    uint64_t want = 0;
    int have = n >= ml + cl && t[n - 1] == '\n' && !memcmp(t + n - cl, "checksum ", 9);
    if (have) {
        memcpy(hex, t + n - 17, 16);
        hex[16] = '\0';
        char *end = NULL;
        want = strtoull(hex, &end, 16);
        have = end == hex + 16;
    }
    if (!have) {
        snprintf(err, errlen, "%s: no checksum line at the end: the file is truncated or not written by granflow; "
                 "accepted: a whole checkpoint (a run stopped while writing leaves the previous one under its name)",
                 path);
        ckfile_free(f);
        return -1;
    }
    const size_t body = n - cl;
    uint64_t h = fnv(1469598103934665603ull, t, body);
    if (h != want) {
        snprintf(err, errlen, "%s: checksum mismatch (stored %016" PRIx64 ", computed %016" PRIx64 "): the file is "
                 "damaged; accepted: a checkpoint as written", path, want, h);
        ckfile_free(f);
        return -1;
    }
    size_t at = ml;
    while (at < body) {
        char *line = (char *)t + at;
        size_t left = body - at;
        unsigned char *nl = memchr(line, '\n', left < 200 ? left : 200);
        char name[64];
        size_t bytes = 0;
        int used = 0;
        if (nl) *nl = '\0';
        if (!nl || sscanf(line, "part %63s %zu%n", name, &bytes, &used) != 2 || line + used != (char *)nl) {
            snprintf(err, errlen, "%s: byte %zu: not a part header; accepted: a checkpoint as written", path, at);
            ckfile_free(f);
            return -1;
        }
        at += (size_t)(nl - (unsigned char *)line) + 1;
        if (bytes >= body - at || t[at + bytes] != '\n') {
            snprintf(err, errlen, "%s: part '%s' declares %zu bytes, %zu remain; accepted: a checkpoint as written",
                     path, name, bytes, body - at);
            ckfile_free(f);
            return -1;
        }
        if (f->nparts == (int)(sizeof f->part / sizeof f->part[0])) {
            snprintf(err, errlen, "%s: more than 16 parts; accepted: a checkpoint as written", path);
            ckfile_free(f);
            return -1;
        }
        /* the name stays in the data: the space after it ends it */
        line[5 + strlen(name)] = '\0';
        f->part[f->nparts++] = (ck_part){ line + 5, t + at, bytes };
        at += bytes + 1;
    }
    return 0;
}

const void *ckfile_find(const ckfile *f, const char *name, size_t *bytes)
{
    for (int q = 0; q < f->nparts; ++q)
        if (!strcmp(f->part[q].name, name)) { *bytes = f->part[q].bytes; return f->part[q].data; }
    *bytes = 0;
    return NULL;
}

/* The next line of *p that is not a comment (;) and not blank, into buf. */
static int next_line(const char **p, char *buf, size_t n)
{
    int r;
    while ((r = text_next_line(p, buf, n)) != 0) {
        const char *s = buf;
        while (*s == ' ' || *s == '\t') ++s;
        if (*s && *s != ';' && *s != '#') return 1;
    }
    return 0;
}

static void key_of(const char *sec, const char *line, char *key, size_t n)
{
    size_t l = strcspn(line, " =");
    snprintf(key, n, "%s.%.*s", sec, (int)l, line);
}

int scene_text_diff(const char *x, const char *y, char *key, size_t keylen, char *a, char *b, size_t linelen)
{
    char la[1024], lb[1024], sec[64] = "";
    for (;;) {
        int ga = next_line(&x, la, sizeof la), gb = next_line(&y, lb, sizeof lb);
        if (!ga && !gb) return 0;
        if (ga && la[0] == '[' && gb && !strcmp(la, lb)) {
            snprintf(sec, sizeof sec, "%.*s", (int)strcspn(la + 1, "]"), la + 1);
            continue;
        }
        if (ga && gb && !strcmp(la, lb)) continue;
        const char *ref = ga ? la : lb;
        if (ref[0] == '[') snprintf(key, keylen, "section %s", ref);
        else key_of(sec, ref, key, keylen);
        snprintf(a, linelen, "%s", ga ? la : "(nothing)");
        snprintf(b, linelen, "%s", gb ? lb : "(nothing)");
        return 1;
    }
}
