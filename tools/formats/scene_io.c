/*
 * Scene file keys: one table says every key's section, type and where it
 * lands in gf_scene; the library's gf_scene_check() says the accepted ranges.
 */
#include <ctype.h>
#include <errno.h>
#include <float.h>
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
    int required;         /* 1 always, 2 only for lattice, 3 only for file, 4 unless drive none,
                             5 for hydrodynamic runs */
    const char *accepted; /* for parse errors */
    const char *choices[5];
    int values[5];
    int hydro;            /* off is into scene_file.hydro, not gf_scene */
} key_def;

#define OFF(f) offsetof(gf_scene, f)
#define HOFF(f) offsetof(hydro_keys, f)
#define NUM_H(k, req, acc) { "hydro", #k, K_NUM, HOFF(k), req, acc, {0}, {0}, 1 }
static const key_def KEYS[] = {
    { "scene", "name", K_STR, OFF(name), 1, "an identifier of letters, digits, '-', '_', '.' (at most 63)", {0}, {0}, 0 },
    { "scene", "dimension", K_INT, OFF(dimension), 1, "2", {0}, {0}, 0 },
    { "scene", "seed", K_U64, OFF(seed), 1, "a decimal integer in 0 .. 18446744073709551615", {0}, {0}, 0 },
    { "particles", "count", K_INT, OFF(count), 1, "an integer in 1 .. 10000000", {0}, {0}, 0 },
    { "particles", "diameter_min", K_NUM, OFF(diameter_min), 1, "a number in (0, 100]", {0}, {0}, 0 },
    { "particles", "diameter_max", K_NUM, OFF(diameter_max), 1, "a number in [diameter_min, 100]", {0}, {0}, 0 },
    { "particles", "areal_density", K_NUM, OFF(areal_density), 1, "a number in (0, 1e6]", {0}, {0}, 0 },
    { "particles", "placement", K_ENUM, OFF(placement), 1, "lattice, rain or file", { "lattice", "file", "rain" }, { GF_SCENE_PLACE_LATTICE, GF_SCENE_PLACE_FILE, GF_SCENE_PLACE_RAIN }, 0 },
    { "particles", "lattice_spacing", K_NUM, OFF(lattice_spacing), 2, "a number in (diameter_max, container.width]", {0}, {0}, 0 },
    { "particles", "lattice_jitter", K_NUM, OFF(lattice_jitter), 0, "a number >= 0 with 2 jitter + diameter_max < lattice_spacing", {0}, {0}, 0 },
    { "particles", "rain_fraction", K_NUM, OFF(rain_fraction), 0, "a number in [0.01, 0.5] (packing fraction of the column the disks fall from)", {0}, {0}, 0 },
    { "particles", "file", K_PATH, 0, 3, "a path to a CSV with header x,y,vx,vy,w,d", {0}, {0}, 0 },
    { "contact", "model", K_ENUM, 0, 1, "hooke_history", { "hooke_history" }, { 0 }, 0 },
    { "contact", "kn", K_NUM, OFF(kn), 1, "a number in (0, 1e12]", {0}, {0}, 0 },
    { "contact", "gamma_n", K_NUM, OFF(gamma_n), 1, "a number in [0, 1e9]", {0}, {0}, 0 },
    { "contact", "kt", K_NUM, OFF(kt), 1, "a number in [0, 1e12]", {0}, {0}, 0 },
    { "contact", "gamma_t", K_NUM, OFF(gamma_t), 1, "a number in [0, 1e9]", {0}, {0}, 0 },
    { "contact", "mu", K_NUM, OFF(mu), 1, "a number in [0, 100]", {0}, {0}, 0 },
    { "contact", "settle_mu", K_NUM, OFF(settle_mu), 0, "a number in [0, 100] (friction while settling), or -1 for mu", {0}, {0}, 0 },
    { "container", "width", K_NUM, OFF(width), 1, "a number in [2 diameter_max, 1e6]", {0}, {0}, 0 },
    { "container", "height", K_NUM, OFF(height), 1, "0 (open top) or a number in [2 diameter_max, 1e6]", {0}, {0}, 0 },
    { "drive", "mode", K_ENUM, OFF(drive), 1, "vertical, horizontal, taps or none", { "none", "vertical", "horizontal", "taps" }, { GF_SCENE_DRIVE_NONE, GF_SCENE_DRIVE_VERTICAL, GF_SCENE_DRIVE_HORIZONTAL, GF_SCENE_DRIVE_TAPS }, 0 },
    { "drive", "tap_rest", K_NUM, OFF(tap_rest), 0, "a number in [0, 1e6] (time at rest after each tap)", {0}, {0}, 0 },
    { "drive", "gamma", K_NUM, OFF(gamma), 4, "a number in [0, 1000]", {0}, {0}, 0 },
    { "drive", "period", K_NUM, OFF(period), 1, "a number in (0, 1e6]", {0}, {0}, 0 },
    { "gravity", "g", K_NUM, OFF(g), 1, "a number in [0, 1000]", {0}, {0}, 0 },
    { "run", "dt", K_NUM, OFF(dt), 1, "a number in (0, 1]", {0}, {0}, 0 },
    { "run", "settle_time", K_NUM, OFF(settle_time), 1, "a number >= 0", {0}, {0}, 0 },
    { "run", "cycles", K_INT, OFF(cycles), 1, "an integer in 0 .. 100000000", {0}, {0}, 0 },
    { "run", "frames_per_cycle", K_INT, OFF(frames_per_cycle), 1, "an integer in 1 .. min(100000, period / dt)", {0}, {0}, 0 },
    { "run", "allow_unstable_dt", K_ENUM, OFF(allow_unstable_dt), 0, "false or true", { "false", "true" }, { 0, 1 }, 0 },
    { "grid", "cell", K_NUM, OFF(cell), 1, "a number in [diameter_min / 4, width]", {0}, {0}, 0 },
    { "solver", "skin", K_NUM, OFF(skin), 0, "a number in [0, 10]", {0}, {0}, 0 },
    { "solver", "neighbors", K_INT, OFF(neighbors), 0, "an integer in 4 .. 1024", {0}, {0}, 0 },
    { "solver", "general_kernel", K_INT, OFF(general_kernel), 0, "0 (the kernel specialised to the scene) or 1 (the full one)", {0}, {0}, 0 },
    NUM_H(material_density, 0, "a number in (0, 1e6]"),
    NUM_H(p0, 5, "a number in (0, 1e12]"),
    NUM_H(rho_c, 5, "a number in (0, 1]"),
    NUM_H(c, 5, "a number in [0, 100]"),
    NUM_H(eta0, 5, "a number in [0, 1e12]"),
    NUM_H(zeta0, 0, "a number in [0, 1e12]"),
    NUM_H(domain_height, 0, "a number > 0 (with a lid: container.height)"),
    NUM_H(fill_phi, 5, "a number in (0, rho_c)"),
    NUM_H(fill_height, 5, "a number in (0, domain_height]"),
    NUM_H(rho_floor, 0, "a number in (0, fill_phi)"),
    NUM_H(rho_max_ratio, 0, "a number in (0, 1)"),
    NUM_H(eta_max, 0, "0 (no cap) or a number > 0"),
    { "hydro", "wall_bc", K_ENUM, HOFF(wall_bc), 0, "no_slip, free_slip or navier", { "no_slip", "free_slip", "navier" },
      { HYDRO_NO_SLIP, HYDRO_FREE_SLIP, HYDRO_NAVIER }, 1 },
    NUM_H(slip_length, 0, "a number >= 0"),
    NUM_H(noise, 0, "a number >= 0"),
    { "hydro", "advection", K_ENUM, HOFF(advection), 0, "false or true", { "false", "true" }, { 0, 1 }, 1 },
    { "hydro", "scheme", K_ENUM, HOFF(scheme), 0, "plain or rkl2", { "plain", "rkl2" }, { HYDRO_PLAIN, HYDRO_RKL2 }, 1 },
    { "hydro", "stress", K_ENUM, HOFF(stress_2d), 0, "paper (zeta - 2/3 eta, the reference) or 2d (zeta - eta)",
      { "paper", "2d" }, { 0, 1 }, 1 },
    NUM_H(cfl, 0, "a number in (0, 1]"),
    NUM_H(tick, 0, "0 (period / (5 frames_per_cycle)) or a number > 0"),
    { "hydro", "max_substeps", K_INT, HOFF(max_substeps), 0, "an integer in 1 .. 1000000000", {0}, {0}, 1 },
    { "hydro", "walls_in_lab", K_ENUM, HOFF(walls_in_lab), 0, "true (the walls the drive does not move stay in the lab, "
      "as in the particle scenes) or false (all walls move with the container)", { "false", "true" }, { 0, 1 }, 1 },
    NUM_H(wall_friction, 0, "0 (the wall's condition alone, the paper's) or a number > 0: the Coulomb coefficient bounding "
          "the walls' shear stress by the normal stress on them"),
    NUM_H(internal_friction, 0, "0 (the viscous shear stress alone, the paper's) or a number > 0: the Coulomb "
          "coefficient bounding the shear stress inside the medium by its pressure"),
    NUM_H(rho_onset, 0, "0 (the paper's pressure law) or a number in (0, rho_c): the density below which the pressure is 0"),
    { "hydro", "tension", K_ENUM, HOFF(no_tension), 0, "viscous (the paper's: the viscous stress resists a dilation as a compression) "
      "or none (the normal stresses never pull, so the bed can leave the floor)", { "viscous", "none" }, { 0, 1 }, 1 },
    { "hydro", "empty_inviscid", K_ENUM, HOFF(empty_inviscid), 0, "false (the paper's: empty cells keep eta0 e^c) or true "
      "(empty cells carry no viscous stress)", { "false", "true" }, { 0, 1 }, 1 },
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
    char *base = k->hydro ? (char *)&sf->hydro : (char *)&sf->s;
    char *end = NULL;
    const char *v = e->value;
    errno = 0;
    switch (k->type) {
    case K_STR: {
        size_t len = strlen(v);
        int ok = len > 0 && len < GF_SCENE_NAME_MAX;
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
        if (k->hydro) *(long *)(void *)(base + k->off) = l;   /* the hydro integers are long */
        else *(int *)(void *)(base + k->off) = (int)l;
        return 0;
    }
    case K_NUM: {
        double d = strtod(v, &end);
        /* out of range and subnormal values are refused alike, however
         * written (strtod flags 4.9e-324 but not 0x1p-1074) */
        if (!*end && end != v && ((errno == ERANGE && fabs(d) <= DBL_MIN) || (d != 0.0 && fabs(d) < DBL_MIN))) {
            snprintf(err, errlen, "%s: %s.%s = '%s' is too small to be represented (magnitude below 2.2e-308); "
                     "accepted: 0 or %s", where, e->section, e->key, v, k->accepted);
            return -1;
        }
        if (errno == ERANGE || *end || end == v || !isfinite(d)) goto bad;
        *(double *)(void *)(base + k->off) = d;
        return 0;
    }
    case K_ENUM:
        for (int i = 0; i < 5 && k->choices[i]; ++i) {
            if (!strcmp(v, k->choices[i])) {
                if (k->off || k->hydro) /* contact.model has a single choice and no field */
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

static void hydro_defaults(hydro_keys *h)
{
    memset(h, 0, sizeof *h);
    h->material_density = 1.2732395447351628;   /* 4 / pi */
    h->zeta0 = -1.0;                            /* unset: zeta0 = eta0 */
    h->rho_floor = 1e-3;
    h->rho_max_ratio = 0.999;
    h->wall_bc = HYDRO_NO_SLIP;
    h->scheme = HYDRO_RKL2;
    h->cfl = 0.5;
    h->max_substeps = 1000000;
    h->walls_in_lab = 1;
}

/* ranges of the [hydro] keys, with the key's place in the message */
static int hydro_check(scene_file *sf, char *err, size_t errlen)
{
    hydro_keys *h = &sf->hydro;
    const gf_scene *s = &sf->s;
    if (h->zeta0 < 0.0) h->zeta0 = h->eta0;
    if (h->domain_height <= 0.0) h->domain_height = s->height > 0.0 ? s->height : 2.0 * h->fill_height;
    const char *key = NULL, *acc = NULL;
#define HCHK(cond, k, a) if (!key && !(cond)) { key = k; acc = a; }
    HCHK(h->material_density > 0 && h->material_density <= 1e6, "material_density", "a number in (0, 1e6]");
    HCHK(h->p0 > 0 && h->p0 <= 1e12, "p0", "a number in (0, 1e12]");
    HCHK(h->rho_c > 0 && h->rho_c <= 1, "rho_c", "a number in (0, 1]");
    HCHK(h->c >= 0 && h->c <= 100, "c", "a number in [0, 100]");
    HCHK(h->eta0 >= 0 && h->eta0 <= 1e12, "eta0", "a number in [0, 1e12]");
    HCHK(h->zeta0 >= 0 && h->zeta0 <= 1e12, "zeta0", "a number in [0, 1e12]");
    HCHK(h->fill_phi > 0 && h->fill_phi < h->rho_c, "fill_phi", "a number in (0, rho_c)");
    HCHK(h->fill_height > 0 && h->fill_height <= h->domain_height, "fill_height", "a number in (0, domain_height]");
    HCHK(s->height <= 0 || h->domain_height == s->height, "domain_height", "container.height when the container has a lid");
    HCHK(h->rho_floor > 0 && h->rho_floor < h->fill_phi, "rho_floor", "a number in (0, fill_phi)");
    HCHK(h->rho_max_ratio > 0 && h->rho_max_ratio < 1, "rho_max_ratio", "a number in (0, 1)");
    HCHK(h->eta_max >= 0, "eta_max", "0 (no cap) or a number > 0");
    HCHK(h->slip_length >= 0, "slip_length", "a number >= 0");
    HCHK(h->noise >= 0, "noise", "a number >= 0");
    HCHK(h->wall_friction >= 0 && h->wall_friction <= 1e6, "wall_friction", "0 (none) or a number in (0, 1e6]");
    HCHK(h->internal_friction >= 0 && h->internal_friction <= 1e6, "internal_friction", "0 (none) or a number in (0, 1e6]");
    HCHK(h->rho_onset >= 0 && h->rho_onset < h->rho_c, "rho_onset", "0 (the paper's pressure law) or a number in (0, rho_c)");
    HCHK(h->cfl > 0 && h->cfl <= 1, "cfl", "a number in (0, 1]");
    HCHK(h->tick >= 0, "tick", "0 (period / (5 frames_per_cycle)) or a number > 0");
    HCHK(h->max_substeps >= 1 && h->max_substeps <= 1000000000L, "max_substeps", "an integer in 1 .. 1000000000");
#undef HCHK
    if (!key) return 0;
    char dotted[64], where[600];
    snprintf(dotted, sizeof dotted, "hydro.%s", key);
    scene_where(sf, dotted, where, sizeof where);
    ini_entry *e = ini_find(&sf->ini, "hydro", key);
    snprintf(err, errlen, "%s: hydro.%s = %s is out of range; accepted: %s", where, key, e ? e->value : "(missing or default)",
             acc);
    return -1;
}

static int finish(scene_file *sf, char *err, size_t errlen)
{
    ini_file *f = &sf->ini;
    for (int i = 0; i < f->nsec; ++i) {
        if (!known_section(f->sec[i].name)) {
            snprintf(err, errlen, "%s:%d: unknown section [%s]; accepted: scene, particles, contact, "
                     "container, drive, gravity, run, grid, solver, hydro", f->path, f->sec[i].line, f->sec[i].name);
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
                     "container, drive, gravity, run, grid, solver, hydro", where, e->section);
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
    if (sf->hydro_mode) {
        int has = 0;
        for (int i = 0; i < f->nsec; ++i) has |= !strcmp(f->sec[i].name, "hydro");
        for (int i = 0; i < f->n && !has; ++i) has |= !strcmp(f->e[i].section, "hydro");
        if (!has) {
            snprintf(err, errlen, "%s: no [hydro] section; accepted: a scene with the model's keys p0, rho_c, c, eta0, "
                     "fill_phi, fill_height (granflow calibrate writes them)", f->path);
            return -1;
        }
    }
    for (size_t q = 0; q < NKEYS; ++q) {
        const key_def *k = &KEYS[q];
        const int particle_key = !strcmp(k->section, "particles") || !strcmp(k->section, "contact");
        int need = (k->required == 1 && !(sf->hydro_mode && particle_key)) || (k->required == 5 && sf->hydro_mode) ||
                   (k->required == 2 && sf->s.placement == GF_SCENE_PLACE_LATTICE && !sf->hydro_mode) ||
                   (k->required == 3 && sf->s.placement == GF_SCENE_PLACE_FILE && !sf->hydro_mode) ||
                   (k->required == 4 && sf->s.drive != GF_SCENE_DRIVE_NONE);
        if (need && !ini_find(f, k->section, k->key)) {
            snprintf(err, errlen, "%s: missing key '%s' in [%s]; accepted: %s", f->path, k->key,
                     k->section, k->accepted);
            return -1;
        }
    }
    gf_fault is;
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
    for (int i = 0; i < f->nsec; ++i) sf->hydro.present |= !strcmp(f->sec[i].name, "hydro");
    if (sf->hydro.present && hydro_check(sf, err, errlen)) return -1;
    if (sf->s.placement == GF_SCENE_PLACE_LATTICE && !sf->hydro_mode) {
        const gf_scene *s = &sf->s;
        /* gf_scene_check holds lattice_spacing <= width: one column at least */
        double cd = floor(s->width / s->lattice_spacing);
        int cols = cd >= s->count ? s->count : (int)cd;
        int rows = (s->count + cols - 1) / cols;
        double top = (rows - 0.5) * s->lattice_spacing + s->lattice_jitter + 0.5 * s->diameter_max;
        if (s->height > 0.0 && top > s->height) {
            char where[600];
            scene_where(sf, "particles.count", where, sizeof where);
            double fit = cols * floor((s->height - 0.5 * s->diameter_max - s->lattice_jitter) / s->lattice_spacing + 0.5);
            snprintf(err, errlen, "%s: particles.count = %d does not fit: the lattice needs %d rows of %d "
                     "(top at %.4g) but container.height = %.4g; accepted: count <= %.0f, or a wider or taller "
                     "container, or a smaller lattice_spacing", where, s->count, rows, cols, top,
                     s->height, fit > 0.0 ? fit : 0.0);
            return -1;
        }
    }
    return 0;
}

static int parse_text(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets, int hydro,
                      char *err, size_t errlen)
{
    memset(sf, 0, sizeof *sf);
    sf->s = gf_scene_defaults();
    hydro_defaults(&sf->hydro);
    sf->hydro_mode = hydro;
    if (ini_parse(&sf->ini, path, text, err, errlen)) return -1;
    for (int i = 0; i < nsets; ++i)
        if (ini_set(&sf->ini, sets[i], err, errlen)) return -1;
    return finish(sf, err, errlen);
}

int scene_parse(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                char *err, size_t errlen)
{
    return parse_text(sf, path, text, sets, nsets, 0, err, errlen);
}

int scene_parse_hydro(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                      char *err, size_t errlen)
{
    return parse_text(sf, path, text, sets, nsets, 1, err, errlen);
}

static int load(scene_file *sf, const char *path, char *const *sets, int nsets, int hydro, char *err, size_t errlen)
{
    memset(sf, 0, sizeof *sf);
    sf->s = gf_scene_defaults();
    hydro_defaults(&sf->hydro);
    sf->hydro_mode = hydro;
    if (ini_load(&sf->ini, path, err, errlen)) return -1;
    for (int i = 0; i < nsets; ++i)
        if (ini_set(&sf->ini, sets[i], err, errlen)) return -1;
    return finish(sf, err, errlen);
}

int scene_load(scene_file *sf, const char *path, char *const *sets, int nsets, char *err, size_t errlen)
{
    return load(sf, path, sets, nsets, 0, err, errlen);
}

int scene_load_hydro(scene_file *sf, const char *path, char *const *sets, int nsets, char *err, size_t errlen)
{
    return load(sf, path, sets, nsets, 1, err, errlen);
}

/* A double as the shortest of %.15g, %.16g and %.17g that strtod reads back
 * to the same bits (%.17g always does, but writes 1.4e-4 as
 * 0.00013999999999999999): what a person typed comes back as typed, and
 * the file still holds the exact value. In a struct so that a call can
 * stand in an argument list: the array lives to the end of the full
 * expression (C11 6.2.4). */
typedef struct num_text { char s[32]; } num_text;
static num_text num(double v)
{
    num_text t;
    for (int digits = 15; digits <= 17; ++digits) {
        snprintf(t.s, sizeof t.s, "%.*g", digits, v);
        double back = strtod(t.s, NULL);
        if (memcmp(&back, &v, sizeof v) == 0) break;
    }
    return t;
}

void scene_write(FILE *fp, const scene_file *sf)
{
    const gf_scene *s = &sf->s;
    static const char *drives[] = { "none", "vertical", "horizontal", "taps" };
    fprintf(fp, "; written by granflow %s: every key resolved\n", gf_version());
    fprintf(fp, "[scene]\nname = %s\ndimension = %d\nseed = %" PRIu64 "\n\n", s->name, s->dimension, s->seed);
    fprintf(fp, "[particles]\ncount = %d\ndiameter_min = %s\ndiameter_max = %s\nareal_density = %s\n",
            s->count, num(s->diameter_min).s, num(s->diameter_max).s, num(s->areal_density).s);
    if (s->placement == GF_SCENE_PLACE_LATTICE)
        fprintf(fp, "placement = lattice\nlattice_spacing = %s\nlattice_jitter = %s\n\n",
                num(s->lattice_spacing).s, num(s->lattice_jitter).s);
    else if (s->placement == GF_SCENE_PLACE_RAIN)
        fprintf(fp, "placement = rain\nrain_fraction = %s\n\n", num(s->rain_fraction).s);
    else
        fprintf(fp, "placement = file\nfile = %s\n\n", sf->particle_file);
    fprintf(fp, "[contact]\nmodel = hooke_history\nkn = %s\ngamma_n = %s\nkt = %s\ngamma_t = %s\nmu = %s\n",
            num(s->kn).s, num(s->gamma_n).s, num(s->kt).s, num(s->gamma_t).s, num(s->mu).s);
    if (s->settle_mu != -1.0) fprintf(fp, "settle_mu = %s\n", num(s->settle_mu).s);
    fprintf(fp, "\n");
    fprintf(fp, "[container]\nwidth = %s\nheight = %s\n\n", num(s->width).s, num(s->height).s);
    fprintf(fp, "[drive]\nmode = %s\ngamma = %s\nperiod = %s\n", drives[s->drive], num(s->gamma).s, num(s->period).s);
    if (s->drive == GF_SCENE_DRIVE_TAPS) fprintf(fp, "tap_rest = %s\n", num(s->tap_rest).s);
    fprintf(fp, "\n");
    fprintf(fp, "[gravity]\ng = %s\n\n", num(s->g).s);
    fprintf(fp, "[run]\ndt = %s\nsettle_time = %s\ncycles = %d\nframes_per_cycle = %d\n",
            num(s->dt).s, num(s->settle_time).s, s->cycles, s->frames_per_cycle);
    if (s->allow_unstable_dt) fprintf(fp, "allow_unstable_dt = true\n");
    fprintf(fp, "\n");
    fprintf(fp, "[grid]\ncell = %s\n\n", num(s->cell).s);
    fprintf(fp, "[solver]\nskin = %s\nneighbors = %d\ngeneral_kernel = %d\n", num(s->skin).s, s->neighbors,
            s->general_kernel);
    const hydro_keys *h = &sf->hydro;
    if (h->present) {
        static const char *bcs[] = { "no_slip", "free_slip", "navier" }, *schemes[] = { "plain", "rkl2" };
        fprintf(fp, "\n[hydro]\nmaterial_density = %s\np0 = %s\nrho_c = %s\nc = %s\neta0 = %s\n"
                "zeta0 = %s\ndomain_height = %s\nfill_phi = %s\nfill_height = %s\nrho_floor = %s\n"
                "rho_max_ratio = %s\neta_max = %s\nwall_bc = %s\nslip_length = %s\nnoise = %s\n"
                "advection = %s\nscheme = %s\nstress = %s\ncfl = %s\ntick = %s\nmax_substeps = %ld\n"
                "walls_in_lab = %s\nwall_friction = %s\ninternal_friction = %s\nrho_onset = %s\ntension = %s\nempty_inviscid = %s\n",
                num(h->material_density).s, num(h->p0).s, num(h->rho_c).s, num(h->c).s, num(h->eta0).s,
                num(h->zeta0).s, num(h->domain_height).s, num(h->fill_phi).s, num(h->fill_height).s,
                num(h->rho_floor).s, num(h->rho_max_ratio).s, num(h->eta_max).s, bcs[h->wall_bc],
                num(h->slip_length).s, num(h->noise).s, h->advection ? "true" : "false", schemes[h->scheme],
                h->stress_2d ? "2d" : "paper", num(h->cfl).s, num(h->tick).s, h->max_substeps,
                h->walls_in_lab ? "true" : "false", num(h->wall_friction).s, num(h->internal_friction).s, num(h->rho_onset).s, h->no_tension ? "none" : "viscous",
                h->empty_inviscid ? "true" : "false");
    }
}

void scene_free(scene_file *sf) { ini_free(&sf->ini); }

char *scene_to_text(const scene_file *sf)
{
    char *text = NULL;
    size_t len = 0;
    FILE *fp = open_memstream(&text, &len);
    if (!fp) return NULL;
    scene_write(fp, sf);
    if (fclose(fp) != 0) { free(text); return NULL; }
    return text;
}
