/*
 * Scene file keys: one table says every key's section, type and where it
 * lands in gf_scene; the library's gf_scene_check() says the accepted ranges.
 */
#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "scene_io.h"

typedef enum { K_STR, K_U64, K_INT, K_NUM, K_ENUM, K_PATH } ktype;

typedef struct key_def {
    const char *section, *key;
    ktype type;
    size_t off;           /* offset in gf_scene (unused for K_PATH) */
    int required;         /* 1 always, 2 only for lattice, 3 only for file, 4 unless drive none */
    const char *accepted; /* for parse errors */
    const char *choices[5];
    int values[5];
} key_def;

#define OFF(f) offsetof(gf_scene, f)
static const key_def KEYS[] = {
    { "scene", "name", K_STR, OFF(name), 1, "an identifier of letters, digits, '-', '_', '.' (at most 63)", {0}, {0} },
    { "scene", "dimension", K_INT, OFF(dimension), 1, "2", {0}, {0} },
    { "scene", "seed", K_U64, OFF(seed), 1, "a decimal integer in 0 .. 18446744073709551615", {0}, {0} },
    { "particles", "count", K_INT, OFF(count), 1, "an integer in 1 .. 10000000", {0}, {0} },
    { "particles", "diameter_min", K_NUM, OFF(diameter_min), 1, "a number in (0, 100]", {0}, {0} },
    { "particles", "diameter_max", K_NUM, OFF(diameter_max), 1, "a number in [diameter_min, 100]", {0}, {0} },
    { "particles", "areal_density", K_NUM, OFF(areal_density), 1, "a number in (0, 1e6]", {0}, {0} },
    { "particles", "placement", K_ENUM, OFF(placement), 1, "lattice or file", { "lattice", "file" }, { GF_PLACE_LATTICE, GF_PLACE_FILE } },
    { "particles", "lattice_spacing", K_NUM, OFF(lattice_spacing), 2, "a number > diameter_max", {0}, {0} },
    { "particles", "lattice_jitter", K_NUM, OFF(lattice_jitter), 0, "a number >= 0 with 2 jitter + diameter_max < lattice_spacing", {0}, {0} },
    { "particles", "file", K_PATH, 0, 3, "a path to a CSV with header x,y,vx,vy,w,d", {0}, {0} },
    { "contact", "model", K_ENUM, 0, 1, "hooke_history", { "hooke_history" }, { 0 } },
    { "contact", "kn", K_NUM, OFF(kn), 1, "a number in (0, 1e12]", {0}, {0} },
    { "contact", "gamma_n", K_NUM, OFF(gamma_n), 1, "a number in [0, 1e9]", {0}, {0} },
    { "contact", "kt", K_NUM, OFF(kt), 1, "a number in [0, 1e12]", {0}, {0} },
    { "contact", "gamma_t", K_NUM, OFF(gamma_t), 1, "a number in [0, 1e9]", {0}, {0} },
    { "contact", "mu", K_NUM, OFF(mu), 1, "a number in [0, 100]", {0}, {0} },
    { "container", "width", K_NUM, OFF(width), 1, "a number in [2 diameter_max, 1e6]", {0}, {0} },
    { "container", "height", K_NUM, OFF(height), 1, "0 (open top) or a number in [2 diameter_max, 1e6]", {0}, {0} },
    { "drive", "mode", K_ENUM, OFF(drive), 1, "vertical, horizontal or none", { "none", "vertical", "horizontal" }, { GF_DRIVE_NONE, GF_DRIVE_VERTICAL, GF_DRIVE_HORIZONTAL } },
    { "drive", "gamma", K_NUM, OFF(gamma), 4, "a number in [0, 1000]", {0}, {0} },
    { "drive", "period", K_NUM, OFF(period), 1, "a number in (0, 1e6]", {0}, {0} },
    { "gravity", "g", K_NUM, OFF(g), 1, "a number in [0, 1000]", {0}, {0} },
    { "run", "dt", K_NUM, OFF(dt), 1, "a number in (0, 1]", {0}, {0} },
    { "run", "settle_time", K_NUM, OFF(settle_time), 1, "a number >= 0", {0}, {0} },
    { "run", "cycles", K_INT, OFF(cycles), 1, "an integer in 0 .. 100000000", {0}, {0} },
    { "run", "frames_per_cycle", K_INT, OFF(frames_per_cycle), 1, "an integer in 1 .. min(100000, period / dt)", {0}, {0} },
    { "grid", "cell", K_NUM, OFF(cell), 1, "a number in [diameter_min / 4, width]", {0}, {0} },
    { "solver", "skin", K_NUM, OFF(skin), 0, "a number in [0, 10]", {0}, {0} },
    { "solver", "neighbors", K_INT, OFF(neighbors), 0, "an integer in 4 .. 1024", {0}, {0} },
};
#define NKEYS (sizeof KEYS / sizeof KEYS[0])

static const key_def *find_def(const char *sec, const char *key)
{
    for (size_t i = 0; i < NKEYS; ++i)
        if (!strcmp(KEYS[i].section, sec) && !strcmp(KEYS[i].key, key)) return &KEYS[i];
    return NULL;
}

static int known_section(const char *sec)
{
    for (size_t i = 0; i < NKEYS; ++i)
        if (!strcmp(KEYS[i].section, sec)) return 1;
    return 0;
}

const char *scene_where(scene_file *sf, const char *dotted, char *buf, size_t n)
{
    char sec[32];
    const char *dot = strchr(dotted, '.');
    size_t ls = dot ? (size_t)(dot - dotted) : 0;
    if (!dot || ls >= sizeof sec) { snprintf(buf, n, "%s", sf->ini.path); return buf; }
    memcpy(sec, dotted, ls);
    sec[ls] = '\0';
    ini_entry *e = ini_find(&sf->ini, sec, dot + 1);
    if (!e) snprintf(buf, n, "%s", sf->ini.path);
    else if (e->line == 0) snprintf(buf, n, "--set %s", dotted);
    else snprintf(buf, n, "%s:%d", sf->ini.path, e->line);
    return buf;
}

static int parse_entry(scene_file *sf, const key_def *k, ini_entry *e, char *err, size_t errlen)
{
    char where[600];
    if (e->line) snprintf(where, sizeof where, "%s:%d", sf->ini.path, e->line);
    else snprintf(where, sizeof where, "--set %s.%s", e->section, e->key);
    char *base = (char *)&sf->s;
    char *end = NULL;
    const char *v = e->value;
    errno = 0;
    switch (k->type) {
    case K_STR: {
        size_t len = strlen(v);
        int ok = len > 0 && len < GF_NAME_MAX;
        for (const char *c = v; *c && ok; ++c)
            ok = isalnum((unsigned char)*c) || *c == '-' || *c == '_' || *c == '.';
        if (!ok) goto bad;
        memcpy(base + k->off, v, len + 1);
        return 0;
    }
    case K_U64: {
        if (!isdigit((unsigned char)v[0])) goto bad;
        unsigned long long u = strtoull(v, &end, 10);
        if (errno || *end) goto bad;
        *(uint64_t *)(void *)(base + k->off) = (uint64_t)u;
        return 0;
    }
    case K_INT: {
        long l = strtol(v, &end, 10);
        if (errno || *end || end == v || l < -2147483647L || l > 2147483647L) goto bad;
        *(int *)(void *)(base + k->off) = (int)l;
        return 0;
    }
    case K_NUM: {
        double d = strtod(v, &end);
        if (errno == ERANGE || *end || end == v || !isfinite(d)) goto bad;
        *(double *)(void *)(base + k->off) = d;
        return 0;
    }
    case K_ENUM:
        for (int i = 0; i < 5 && k->choices[i]; ++i) {
            if (!strcmp(v, k->choices[i])) {
                if (k->off) /* contact.model has a single choice and no field */
                    *(int *)(void *)(base + k->off) = k->values[i];
                return 0;
            }
        }
        goto bad;
    case K_PATH: {
        int w;
        if (v[0] == '/') {
            w = snprintf(sf->particle_file, sizeof sf->particle_file, "%s", v);
        } else {
            const char *slash = strrchr(sf->ini.path, '/');
            int dl = slash ? (int)(slash - sf->ini.path) + 1 : 0;
            w = snprintf(sf->particle_file, sizeof sf->particle_file, "%.*s%s", dl, sf->ini.path, v);
        }
        if (w < 0 || (size_t)w >= sizeof sf->particle_file) goto bad;
        return 0;
    }
    }
bad:
    snprintf(err, errlen, "%s: %s.%s = '%s' is not accepted; accepted: %s", where, e->section,
             e->key, v, k->accepted);
    return -1;
}

static int finish(scene_file *sf, char *err, size_t errlen)
{
    ini_file *f = &sf->ini;
    for (int i = 0; i < f->nsec; ++i) {
        if (!known_section(f->sec[i].name)) {
            snprintf(err, errlen, "%s:%d: unknown section [%s]; accepted: scene, particles, contact, "
                     "container, drive, gravity, run, grid, solver", f->path, f->sec[i].line, f->sec[i].name);
            return -1;
        }
    }
    for (int i = 0; i < f->n; ++i) {
        ini_entry *e = &f->e[i];
        char where[600];
        if (e->line) snprintf(where, sizeof where, "%s:%d", f->path, e->line);
        else snprintf(where, sizeof where, "--set %s.%s", e->section, e->key);
        if (!known_section(e->section)) {
            snprintf(err, errlen, "%s: unknown section [%s]; accepted: scene, particles, contact, "
                     "container, drive, gravity, run, grid, solver", where, e->section);
            return -1;
        }
        const key_def *k = find_def(e->section, e->key);
        if (!k) {
            char list[512] = "";
            for (size_t q = 0; q < NKEYS; ++q) {
                if (strcmp(KEYS[q].section, e->section)) continue;
                if (*list) strncat(list, ", ", sizeof list - strlen(list) - 1);
                strncat(list, KEYS[q].key, sizeof list - strlen(list) - 1);
            }
            snprintf(err, errlen, "%s: unknown key '%s' in [%s]; accepted: %s", where, e->key,
                     e->section, list);
            return -1;
        }
        if (parse_entry(sf, k, e, err, errlen)) return -1;
    }
    for (size_t q = 0; q < NKEYS; ++q) {
        const key_def *k = &KEYS[q];
        int need = k->required == 1 ||
                   (k->required == 2 && sf->s.placement == GF_PLACE_LATTICE) ||
                   (k->required == 3 && sf->s.placement == GF_PLACE_FILE) ||
                   (k->required == 4 && sf->s.drive != GF_DRIVE_NONE);
        if (need && !ini_find(f, k->section, k->key)) {
            snprintf(err, errlen, "%s: missing key '%s' in [%s]; accepted: %s", f->path, k->key,
                     k->section, k->accepted);
            return -1;
        }
    }
    gf_scene_issue is;
    if (gf_scene_check(&sf->s, &is) != GF_OK) {
        char where[600];
        scene_where(sf, is.key, where, sizeof where);
        const char *dot = strchr(is.key, '.');
        char sec[32] = "";
        if (dot && (size_t)(dot - is.key) < sizeof sec) { memcpy(sec, is.key, (size_t)(dot - is.key)); sec[dot - is.key] = '\0'; }
        ini_entry *e = dot ? ini_find(f, sec, dot + 1) : NULL;
        snprintf(err, errlen, "%s: %s = %s is out of range; accepted: %s", where, is.key,
                 e ? e->value : "(default)", is.accepted);
        return -1;
    }
    if (sf->s.placement == GF_PLACE_LATTICE) {
        const gf_scene *s = &sf->s;
        int cols = (int)floor(s->width / s->lattice_spacing);
        int rows = (s->count + cols - 1) / cols;
        double top = (rows - 0.5) * s->lattice_spacing + s->lattice_jitter + 0.5 * s->diameter_max;
        if (s->height > 0.0 && top > s->height) {
            char where[600];
            scene_where(sf, "particles.count", where, sizeof where);
            snprintf(err, errlen, "%s: particles.count = %d does not fit: the lattice needs %d rows of %d "
                     "(top at %.4g) but container.height = %.4g; accepted: count <= %d, or a wider or taller "
                     "container, or a smaller lattice_spacing", where, s->count, rows, cols, top,
                     s->height, cols * (int)floor((s->height - 0.5 * s->diameter_max - s->lattice_jitter) /
                                                  s->lattice_spacing + 0.5));
            return -1;
        }
    }
    return 0;
}

int scene_parse(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                char *err, size_t errlen)
{
    memset(sf, 0, sizeof *sf);
    sf->s = gf_scene_default();
    if (ini_parse(&sf->ini, path, text, err, errlen)) return -1;
    for (int i = 0; i < nsets; ++i)
        if (ini_set(&sf->ini, sets[i], err, errlen)) return -1;
    return finish(sf, err, errlen);
}

int scene_load(scene_file *sf, const char *path, char *const *sets, int nsets, char *err, size_t errlen)
{
    memset(sf, 0, sizeof *sf);
    sf->s = gf_scene_default();
    if (ini_load(&sf->ini, path, err, errlen)) return -1;
    for (int i = 0; i < nsets; ++i)
        if (ini_set(&sf->ini, sets[i], err, errlen)) return -1;
    return finish(sf, err, errlen);
}

void scene_write(FILE *fp, const scene_file *sf)
{
    const gf_scene *s = &sf->s;
    static const char *drives[] = { "none", "vertical", "horizontal" };
    fprintf(fp, "; written by granflow %s: every key resolved\n", gf_version());
    fprintf(fp, "[scene]\nname = %s\ndimension = %d\nseed = %" PRIu64 "\n\n", s->name, s->dimension, s->seed);
    fprintf(fp, "[particles]\ncount = %d\ndiameter_min = %.17g\ndiameter_max = %.17g\nareal_density = %.17g\n",
            s->count, s->diameter_min, s->diameter_max, s->areal_density);
    if (s->placement == GF_PLACE_LATTICE)
        fprintf(fp, "placement = lattice\nlattice_spacing = %.17g\nlattice_jitter = %.17g\n\n",
                s->lattice_spacing, s->lattice_jitter);
    else
        fprintf(fp, "placement = file\nfile = %s\n\n", sf->particle_file);
    fprintf(fp, "[contact]\nmodel = hooke_history\nkn = %.17g\ngamma_n = %.17g\nkt = %.17g\ngamma_t = %.17g\nmu = %.17g\n\n",
            s->kn, s->gamma_n, s->kt, s->gamma_t, s->mu);
    fprintf(fp, "[container]\nwidth = %.17g\nheight = %.17g\n\n", s->width, s->height);
    fprintf(fp, "[drive]\nmode = %s\ngamma = %.17g\nperiod = %.17g\n\n", drives[s->drive], s->gamma, s->period);
    fprintf(fp, "[gravity]\ng = %.17g\n\n", s->g);
    fprintf(fp, "[run]\ndt = %.17g\nsettle_time = %.17g\ncycles = %d\nframes_per_cycle = %d\n\n",
            s->dt, s->settle_time, s->cycles, s->frames_per_cycle);
    fprintf(fp, "[grid]\ncell = %.17g\n\n", s->cell);
    fprintf(fp, "[solver]\nskin = %.17g\nneighbors = %d\n", s->skin, s->neighbors);
}

void scene_free(scene_file *sf) { ini_free(&sf->ini); }
