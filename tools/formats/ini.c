#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "ini.h"
#include "fileutil.h"

static char *trim(char *s)
{
    while (*s && isspace((unsigned char)*s)) ++s;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1])) *--e = '\0';
    return s;
}

static int valid_name(const char *s)
{
    if (!*s) return 0;
    for (; *s; ++s)
        if (!(isalnum((unsigned char)*s) || *s == '_')) return 0;
    return 1;
}

static int push(ini_file *f, const char *sec, const char *key, const char *val, int line)
{
    if (f->n == f->cap) {
        int cap = f->cap ? 2 * f->cap : 64;
        ini_entry *e = realloc(f->e, sizeof *e * (size_t)cap);
        if (!e) return -1;
        f->e = e;
        f->cap = cap;
    }
    ini_entry *e = &f->e[f->n++];
    memset(e, 0, sizeof *e);
    snprintf(e->section, sizeof e->section, "%s", sec);
    snprintf(e->key, sizeof e->key, "%s", key);
    snprintf(e->value, sizeof e->value, "%s", val);
    e->line = line;
    return 0;
}

int ini_parse(ini_file *f, const char *path, const char *text, char *err, size_t errlen)
{
    memset(f, 0, sizeof *f);
    snprintf(f->path, sizeof f->path, "%s", path);
    char section[32] = "";
    int line = 0;
    const char *p = text;
    char buf[1024];
    int got;
    while ((got = text_next_line(&p, buf, sizeof buf)) != 0) {
        ++line;
        if (got < 0) {
            snprintf(err, errlen, "%s:%d: line longer than %zu characters; accepted: shorter lines", path, line, sizeof buf - 1);
            return -1;
        }
        for (char *c = buf; *c; ++c) {
            if (*c == ';' || *c == '#') { *c = '\0'; break; }
            if (*c == '\0' || (unsigned char)*c < 0x09) {
                snprintf(err, errlen, "%s:%d: control character in line; accepted: printable text", path, line);
                return -1;
            }
        }
        char *s = trim(buf);
        if (!*s) continue;
        if (*s == '[') {
            char *close = strchr(s, ']');
            if (!close || *trim(close + 1)) {
                snprintf(err, errlen, "%s:%d: malformed section header '%s'; accepted: [name]", path, line, s);
                return -1;
            }
            *close = '\0';
            char *name = trim(s + 1);
            if (!valid_name(name) || strlen(name) >= sizeof section) {
                snprintf(err, errlen, "%s:%d: bad section name '%s'; accepted: letters, digits and _", path, line, name);
                return -1;
            }
            snprintf(section, sizeof section, "%s", name);
            if (f->nsec < (int)(sizeof f->sec / sizeof f->sec[0])) {
                snprintf(f->sec[f->nsec].name, sizeof f->sec[0].name, "%s", name);
                f->sec[f->nsec++].line = line;
            }
            continue;
        }
        char *eq = strchr(s, '=');
        if (!eq) {
            snprintf(err, errlen, "%s:%d: cannot read '%s'; accepted: 'key = value', '[section]', a comment or a blank line", path, line, s);
            return -1;
        }
        *eq = '\0';
        char *key = trim(s), *val = trim(eq + 1);
        if (!valid_name(key) || strlen(key) >= sizeof f->e[0].key) {
            snprintf(err, errlen, "%s:%d: bad key name '%s'; accepted: letters, digits and _", path, line, key);
            return -1;
        }
        if (!*section) {
            snprintf(err, errlen, "%s:%d: key '%s' before any [section]; accepted: keys inside a [section]", path, line, key);
            return -1;
        }
        if (!*val) {
            snprintf(err, errlen, "%s:%d: key '%s.%s' has no value; accepted: key = value", path, line, section, key);
            return -1;
        }
        if (strlen(val) >= sizeof f->e[0].value) {
            snprintf(err, errlen, "%s:%d: value of '%s.%s' too long; accepted: at most 511 characters", path, line, section, key);
            return -1;
        }
        for (int i = 0; i < f->n; ++i) {
            if (!strcmp(f->e[i].section, section) && !strcmp(f->e[i].key, key)) {
                snprintf(err, errlen, "%s:%d: key '%s.%s' repeated (first at line %d); accepted: each key once", path,
                         line, section, key, f->e[i].line);
                return -1;
            }
        }
        if (push(f, section, key, val, line)) {
            snprintf(err, errlen, "%s: out of memory", path);
            return -1;
        }
    }
    return 0;
}

int ini_load(ini_file *f, const char *path, char *err, size_t errlen)
{
    memset(f, 0, sizeof *f);
    char *text = NULL;
    if (file_slurp(path, &text, 1u << 24, err, errlen)) return -1;
    int rc = ini_parse(f, path, text, err, errlen);
    free(text);
    return rc;
}

ini_entry *ini_find(ini_file *f, const char *section, const char *key)
{
    for (int i = f->n - 1; i >= 0; --i)
        if (!strcmp(f->e[i].section, section) && !strcmp(f->e[i].key, key)) return &f->e[i];
    return NULL;
}

int ini_set(ini_file *f, const char *a, char *err, size_t errlen)
{
    const char *dot = strchr(a, '.'), *eq = strchr(a, '=');
    if (!dot || !eq || dot > eq) {
        snprintf(err, errlen, "--set '%s': not an assignment; accepted: section.key=value", a);
        return -1;
    }
    char sec[32], key[48], val[512];
    size_t ls = (size_t)(dot - a), lk = (size_t)(eq - dot - 1);
    if (ls == 0 || ls >= sizeof sec || lk == 0 || lk >= sizeof key || strlen(eq + 1) >= sizeof val) {
        snprintf(err, errlen, "--set '%s': not an assignment; accepted: section.key=value", a);
        return -1;
    }
    memcpy(sec, a, ls); sec[ls] = '\0';
    memcpy(key, dot + 1, lk); key[lk] = '\0';
    snprintf(val, sizeof val, "%s", eq + 1);
    char *v = trim(val);
    if (!valid_name(sec) || !valid_name(key) || !*v) {
        snprintf(err, errlen, "--set '%s': empty or malformed; accepted: section.key=value with a non-empty value", a);
        return -1;
    }
    ini_entry *e = ini_find(f, sec, key);
    if (e) {
        snprintf(e->value, sizeof e->value, "%s", v);
        e->line = 0;
        return 0;
    }
    if (push(f, sec, key, v, 0)) { snprintf(err, errlen, "out of memory"); return -1; }
    return 0;
}

void ini_free(ini_file *f)
{
    free(f->e);
    memset(f, 0, sizeof *f);
}
