/*
 * Bad-input tests for the scene reader (scene_parse) and the particle CSV
 * reader (particles_parse): every bad input must be rejected (-1) with a
 * message that names the file, the line ("path:LINE:") where there is one,
 * the key, and the accepted values ("accepted").
 *
 * Each case is one table entry: a few edits of the verbatim text of
 * tools/scenes/smoke-200.ini (or a whole CSV text) and the substrings the message
 * must hold. In expected substrings, "{PREFIX}" stands for "PATH:N:" where N
 * is the line of the edited text that starts with PREFIX, so the tables do
 * not hard-code line numbers.
 *
 * Cases marked GAP are messages that today lack the word "accepted"; they
 * still must fail and name file, line and key, and the test prints a note.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "particles_io.h"
#include "scene_io.h"

#define SCENE_PATH "tools/scenes/t.ini"
#define CSV_PATH "data/p.csv"

/* Verbatim copy of tools/scenes/smoke-200.ini. */
static const char SMOKE[] =
    "; smoke-200: a small, fast scene for tests and CI (seconds, not minutes).\n"
    "[scene]\n"
    "name = smoke-200\n"
    "dimension = 2\n"
    "seed = 7\n"
    "\n"
    "[particles]\n"
    "count = 200\n"
    "diameter_min = 0.8\n"
    "diameter_max = 1.2\n"
    "areal_density = 1.2732395447351628\n"
    "placement = lattice\n"
    "lattice_spacing = 1.25\n"
    "lattice_jitter = 0.02     ; each site moved uniformly in [-0.02, 0.02] in x and y\n"
    "\n"
    "[contact]\n"
    "model = hooke_history\n"
    "kn = 1.0e5\n"
    "gamma_n = 63.4\n"
    "kt = 28571.428571428572\n"
    "gamma_t = 31.7\n"
    "mu = 0.5\n"
    "\n"
    "[container]\n"
    "width = 20\n"
    "height = 0\n"
    "\n"
    "[drive]\n"
    "mode = vertical\n"
    "gamma = 2.0\n"
    "period = 7.0\n"
    "\n"
    "[gravity]\n"
    "g = 1.0\n"
    "\n"
    "[run]\n"
    "dt = 1.4e-4\n"
    "settle_time = 5.0\n"
    "cycles = 2\n"
    "frames_per_cycle = 10\n"
    "\n"
    "[grid]\n"
    "cell = 1.0\n";

#define DEL NULL /* as a replacement: delete the line */

typedef struct edit {
    const char *match; /* the first line starting with this ... */
    const char *repl;  /* ... becomes this (may hold '\n'); DEL deletes it */
} edit;

typedef struct scene_case {
    const char *name;
    edit ed[2];
    const char *sets[3];
    const char *expect[6];
    int gap; /* 1: message lacks "accepted" today (reported, not failed) */
} scene_case;

static const scene_case SCENE_CASES[] = {
    /* --- lines the INI reader cannot read --- */
    { "line without '='", { { "count = 200", "count 200" } }, { 0 },
      { "{count 200}", "count", "accepted: 'key = value'" }, 0 },
    { "malformed section header", { { "[contact]", "[contact" } }, { 0 },
      { "{[contact}", "malformed section header", "[contact" }, 0 },
    { "key before any section", { { "; smoke-200", "name = early" } }, { 0 },
      { "{name = early}", "'name'", "before any [section]" }, 0 },
    { "key without a value", { { "kn =", "kn =" } }, { 0 },
      { "{kn =}", "contact.kn", "no value" }, 0 },
    { "bad key name", { { "kn =", "k-n = 1e5" } }, { 0 },
      { "{k-n}", "k-n", "bad key name" }, 0 },
    { "repeated key", { { "count = 200", "count = 200\ncount = 300" } }, { 0 },
      { "{count = 300}", "particles.count", "repeated", "first at line 8" }, 0 },
    /* --- unknown names --- */
    { "unknown section", { { "[grid]", "[grids]" } }, { 0 },
      { "{[grids]}", "[grids]", "unknown section", "accepted: scene, particles, contact" }, 0 },
    { "empty unknown section", { { "[grid]", "[bogus]\n[grid]" } }, { 0 },
      { "{[bogus]}", "[bogus]", "unknown section", "accepted: scene, particles" }, 0 },
    { "unknown key lists accepted keys", { { "count = 200", "count = 200\ncolour = red" } }, { 0 },
      { "{colour =}", "colour", "[particles]", "accepted: count, diameter_min, diameter_max" }, 0 },
    { "unknown key in [run]", { { "dt =", "timestep = 1e-4" } }, { 0 },
      { "{timestep =}", "timestep", "accepted: dt, settle_time, cycles, frames_per_cycle" }, 0 },
    /* --- missing keys --- */
    { "missing kn", { { "kn =", DEL } }, { 0 },
      { SCENE_PATH ": missing key 'kn' in [contact]", "accepted: a number in (0, 1e12]" }, 0 },
    { "missing drive.mode", { { "mode =", DEL } }, { 0 },
      { SCENE_PATH ": missing key 'mode' in [drive]", "accepted: vertical, horizontal, taps or none" }, 0 },
    { "placement = file without file", { { "placement =", "placement = file" } }, { 0 },
      { SCENE_PATH ": missing key 'file' in [particles]", "accepted: a path to a CSV" }, 0 },
    /* --- values that do not parse --- */
    { "count = abc", { { "count =", "count = abc" } }, { 0 },
      { "{count =}", "particles.count", "'abc'", "accepted: an integer in 1 .. 10000000" }, 0 },
    { "count = 1.5", { { "count =", "count = 1.5" } }, { 0 },
      { "{count =}", "particles.count", "'1.5'", "accepted: an integer" }, 0 },
    { "kn = 1e5x", { { "kn =", "kn = 1e5x" } }, { 0 },
      { "{kn =}", "contact.kn", "'1e5x'", "accepted: a number in (0, 1e12]" }, 0 },
    { "seed = -3", { { "seed =", "seed = -3" } }, { 0 },
      { "{seed =}", "scene.seed", "'-3'", "accepted: a decimal integer in 0 .. 18446744073709551615" }, 0 },
    { "seed overflows 64 bits", { { "seed =", "seed = 18446744073709551616" } }, { 0 },
      { "{seed =}", "scene.seed", "accepted: a decimal integer in 0 .. 18446744073709551615" }, 0 },
    { "name with a space", { { "name =", "name = smoke 200" } }, { 0 },
      { "{name =}", "scene.name", "accepted: an identifier" }, 0 },
    { "cycles = 2x", { { "cycles =", "cycles = 2x" } }, { 0 },
      { "{cycles =}", "run.cycles", "accepted: an integer in 0 .. 100000000" }, 0 },
    /* --- NaN and infinities --- */
    { "kn = nan", { { "kn =", "kn = nan" } }, { 0 },
      { "{kn =}", "contact.kn", "'nan'", "accepted" }, 0 },
    { "mu = inf", { { "mu =", "mu = inf" } }, { 0 },
      { "{mu =}", "contact.mu", "'inf'", "accepted: a number in [0, 100]" }, 0 },
    { "dt = -infinity", { { "dt =", "dt = -infinity" } }, { 0 },
      { "{dt =}", "run.dt", "accepted: a number in (0, 1]" }, 0 },
    { "width = 1e999 (overflow)", { { "width =", "width = 1e999" } }, { 0 },
      { "{width =}", "container.width", "accepted" }, 0 },
    /* --- values out of range (gf_scene_check) --- */
    { "count = 0", { { "count =", "count = 0" } }, { 0 },
      { "{count =}", "particles.count = 0", "out of range", "accepted: an integer in 1 .. 10000000" }, 0 },
    { "count = 20000000", { { "count =", "count = 20000000" } }, { 0 },
      { "{count =}", "particles.count", "out of range", "accepted" }, 0 },
    { "dt = 0", { { "dt =", "dt = 0" } }, { 0 },
      { "{dt =}", "run.dt = 0", "out of range", "accepted: a number in (0, 1]" }, 0 },
    { "mu = -1", { { "mu =", "mu = -1" } }, { 0 },
      { "{mu =}", "contact.mu = -1", "accepted: a number in [0, 100]" }, 0 },
    { "kn = 0", { { "kn =", "kn = 0" } }, { 0 },
      { "{kn =}", "contact.kn = 0", "accepted: a number in (0, 1e12]" }, 0 },
    { "diameter_max < diameter_min", { { "diameter_max =", "diameter_max = 0.5" } }, { 0 },
      { "{diameter_max =}", "particles.diameter_max", "accepted: a number in [diameter_min, 100]" }, 0 },
    { "lattice_spacing = diameter_max", { { "lattice_spacing =", "lattice_spacing = 1.2" } }, { 0 },
      { "{lattice_spacing =}", "particles.lattice_spacing", "accepted: a number in (diameter_max, container.width]" }, 0 },
    { "lattice_spacing < diameter_max", { { "lattice_spacing =", "lattice_spacing = 1.0" } }, { 0 },
      { "{lattice_spacing =}", "particles.lattice_spacing", "accepted: a number in (diameter_max, container.width]" }, 0 },
    { "lattice_spacing > width (no column: was a division by zero)", { { "lattice_spacing =", "lattice_spacing = 1e9" } },
      { 0 }, { "{lattice_spacing =}", "particles.lattice_spacing", "accepted: a number in (diameter_max, container.width]" },
      0 },
    { "subnormal number (read as 0x1p-1074, refused as 4.9e-324 before: written scenes must read back)",
      { { "gamma_t =", "gamma_t = 0x1p-1074" } }, { 0 },
      { "{gamma_t =}", "contact.gamma_t", "too small to be represented", "accepted: 0 or a number in [0, 1e9]" }, 0 },
    { "underflowing number", { { "gamma_t =", "gamma_t = 1e-400" } }, { 0 },
      { "{gamma_t =}", "contact.gamma_t", "too small to be represented" }, 0 },
    { "lattice_jitter too large", { { "lattice_jitter =", "lattice_jitter = 0.1" } }, { 0 },
      { "{lattice_jitter =}", "particles.lattice_jitter", "accepted: a number >= 0 with 2 jitter" }, 0 },
    { "lattice_jitter < 0", { { "lattice_jitter =", "lattice_jitter = -0.01" } }, { 0 },
      { "{lattice_jitter =}", "particles.lattice_jitter", "accepted" }, 0 },
    { "frames_per_cycle = 0", { { "frames_per_cycle =", "frames_per_cycle = 0" } }, { 0 },
      { "{frames_per_cycle =}", "run.frames_per_cycle = 0", "accepted: an integer in 1 .. min(100000, steps per cycle)" }, 0 },
    { "frames_per_cycle > period / dt", { { "frames_per_cycle =", "frames_per_cycle = 60000" } }, { 0 },
      { "{frames_per_cycle =}", "run.frames_per_cycle", "accepted" }, 0 },
    { "grid.cell = 0.01 (too fine)", { { "cell =", "cell = 0.01" } }, { 0 },
      { "{cell =}", "grid.cell = 0.01", "accepted: a number in [diameter_min / 4, width]" }, 0 },
    { "grid.cell > width", { { "cell =", "cell = 25" } }, { 0 },
      { "{cell =}", "grid.cell", "accepted: a number in [diameter_min / 4, width]" }, 0 },
    { "height below 2 diameter_max", { { "height =", "height = 1" } }, { 0 },
      { "{height =}", "container.height", "accepted: 0 (open top) or a number" }, 0 },
    { "cycles = -1", { { "cycles =", "cycles = -1" } }, { 0 },
      { "{cycles =}", "run.cycles", "accepted: an integer in 0 .. 100000000" }, 0 },
    { "settle_time < 0", { { "settle_time =", "settle_time = -1" } }, { 0 },
      { "{settle_time =}", "run.settle_time", "accepted" }, 0 },
    { "dimension = 3", { { "dimension =", "dimension = 3" } }, { 0 },
      { "{dimension =}", "scene.dimension = 3", "accepted: 2" }, 0 },
    /* --- enums --- */
    { "placement = spiral", { { "placement =", "placement = spiral" } }, { 0 },
      { "{placement =}", "particles.placement", "'spiral'", "accepted: lattice, rain or file" }, 0 },
    { "rain_fraction above 0.5", { { "placement =", "placement = rain\nrain_fraction = 0.9" } }, { 0 },
      { "{rain_fraction =}", "particles.rain_fraction = 0.9", "accepted: a number in [0.01, 0.5]" }, 0 },
    { "settle_mu < 0 (not -1)", { { "mu =", "mu = 0.5\nsettle_mu = -0.5" } }, { 0 },
      { "{settle_mu =}", "contact.settle_mu = -0.5", "accepted: a number in [0, 100], or -1 for contact.mu" }, 0 },
    { "drive mode = diagonal", { { "mode =", "mode = diagonal" } }, { 0 },
      { "{mode =}", "drive.mode", "'diagonal'", "accepted: vertical, horizontal, taps or none" }, 0 },
    { "contact model = hertz", { { "model =", "model = hertz" } }, { 0 },
      { "{model =}", "contact.model", "'hertz'", "accepted: hooke_history" }, 0 },
    /* --- a lattice that does not fit under the lid --- */
    { "lattice does not fit under the lid", { { "height =", "height = 5" } }, { 0 },
      { "{count =}", "particles.count = 200", "does not fit", "container.height = 5", "accepted: count <=" }, 0 },
    { "lattice does not fit: count large", { { "height =", "height = 20" }, { "count =", "count = 1000" } }, { 0 },
      { "{count =}", "particles.count = 1000", "does not fit", "accepted: count <=" }, 0 },
    /* --- --set overrides --- */
    { "--set without '='", { { 0 } }, { "run.cycles" },
      { "--set", "run.cycles", "accepted: section.key=value" }, 0 },
    { "--set without a section", { { 0 } }, { "nosection=3" },
      { "--set", "nosection=3", "accepted: section.key=value" }, 0 },
    { "--set with an empty value", { { 0 } }, { "run.cycles=" },
      { "--set", "run.cycles", "non-empty value" }, 0 },
    { "--set out of range", { { 0 } }, { "run.dt=5" },
      { "--set run.dt", "run.dt = 5", "out of range", "accepted: a number in (0, 1]" }, 0 },
    { "--set does not parse", { { 0 } }, { "particles.count=many" },
      { "--set particles.count", "'many'", "accepted: an integer in 1 .. 10000000" }, 0 },
    { "--set nan", { { 0 } }, { "contact.kn=nan" },
      { "--set contact.kn", "'nan'", "accepted" }, 0 },
    { "--set unknown key", { { 0 } }, { "run.cycle=3" },
      { "--set run.cycle", "unknown key 'cycle'", "accepted: dt, settle_time" }, 0 },
    { "--set unknown section", { { 0 } }, { "runs.cycles=3" },
      { "--set runs.cycles", "unknown section [runs]", "accepted: scene, particles" }, 0 },
    { "--set makes the lattice overflow the lid", { { 0 } }, { "container.height=5" },
      { "{count =}", "does not fit", "accepted" }, 0 },
};
#define N_SCENE_CASES ((int)(sizeof SCENE_CASES / sizeof SCENE_CASES[0]))

typedef struct csv_case {
    const char *name;
    const char *text;
    const char *expect[5];
} csv_case;

#define HDR "x,y,vx,vy,w,d\n"
static const csv_case CSV_CASES[] = {
    { "wrong header", "x,y,vx,vy,d\n1,1,0,0,1\n",
      { CSV_PATH ":1:", "header 'x,y,vx,vy,d'", "accepted: x,y,vx,vy,w,d" } },
    { "header with spaces", "x, y, vx, vy, w, d\n1,1,0,0,0,1\n",
      { CSV_PATH ":1:", "header", "accepted: x,y,vx,vy,w,d" } },
    { "no header, data first", "1,1,0,0,0,1\n",
      { CSV_PATH ":1:", "header", "accepted: x,y,vx,vy,w,d" } },
    { "too few columns", HDR "1,1,0,0,0\n",
      { CSV_PATH ":2:", "column 5 (w)", "too few columns", "accepted: six comma-separated" } },
    { "too many columns", HDR "1,1,0,0,0,1,7\n",
      { CSV_PATH ":2:", "column 6 (d)", "too many columns", "accepted: six comma-separated" } },
    { "not a number", HDR "1,abc,0,0,0,1\n",
      { CSV_PATH ":2:", "column 2 (y)", "finite number", "accepted" } },
    { "empty field", HDR "1,,0,0,0,1\n",
      { CSV_PATH ":2:", "column 2 (y)", "accepted" } },
    { "NaN", HDR "1,nan,0,0,0,1\n",
      { CSV_PATH ":2:", "column 2 (y)", "finite number", "accepted" } },
    { "infinite diameter", HDR "1,1,0,0,0,inf\n",
      { CSV_PATH ":2:", "column 6 (d)", "accepted" } },
    { "huge velocity", HDR "1,1,1e40,0,0,1\n",
      { CSV_PATH ":2:", "column 3 (vx)", "accepted" } },
    { "d = 0", HDR "1,1,0,0,0,0\n",
      { CSV_PATH ":2:", "diameter d = 0", "accepted: d > 0" } },
    { "d < 0", HDR "1,1,0,0,0,-1\n",
      { CSV_PATH ":2:", "diameter d = -1", "accepted: d > 0" } },
    { "bad line after good ones", HDR "1,1,0,0,0,1\n3,1,0,0,0,1\n\n5,1,0,0,0,x\n",
      { CSV_PATH ":5:", "column 6 (d)", "accepted" } },
    { "empty file", "",
      { CSV_PATH ": empty file", "accepted: a header x,y,vx,vy,w,d" } },
    { "blank lines only", "\n\n\n",
      { CSV_PATH ": empty file", "accepted" } },
};
#define N_CSV_CASES ((int)(sizeof CSV_CASES / sizeof CSV_CASES[0]))

/* Applies a case's edits to SMOKE; returns a malloc'd text. */
static char *edited_scene(const scene_case *c)
{
    size_t cap = sizeof SMOKE + 1024;
    char *out = malloc(cap);
    ck_assert_ptr_nonnull(out);
    out[0] = '\0';
    int done[2] = { 0, 0 };
    const char *p = SMOKE;
    while (*p) {
        const char *eol = strchr(p, '\n');
        size_t len = eol ? (size_t)(eol - p) + 1 : strlen(p);
        int replaced = 0;
        for (int q = 0; q < 2; ++q) {
            const edit *e = &c->ed[q];
            if (!e->match || done[q] || strncmp(p, e->match, strlen(e->match))) continue;
            done[q] = 1;
            replaced = 1;
            if (e->repl) {
                strcat(out, e->repl);
                strcat(out, "\n");
            }
            break;
        }
        if (!replaced) strncat(out, p, len);
        p += len;
    }
    for (int q = 0; q < 2; ++q)
        if (c->ed[q].match)
            ck_assert_msg(done[q], "case '%s': no line starts with '%s'", c->name, c->ed[q].match);
    return out;
}

/* Expands "{PREFIX}" into "PATH:N:" with N the line of text starting with PREFIX. */
static void expand(const char *pat, const char *text, const char *path, char *out, size_t n)
{
    const char *open = strchr(pat, '{'), *close = open ? strchr(open, '}') : NULL;
    if (!open || !close) { snprintf(out, n, "%s", pat); return; }
    char prefix[128];
    size_t lp = (size_t)(close - open - 1);
    ck_assert_uint_lt(lp, sizeof prefix);
    memcpy(prefix, open + 1, lp);
    prefix[lp] = '\0';
    int line = 0, found = 0;
    const char *p = text;
    while (*p && !found) {
        ++line;
        if (!strncmp(p, prefix, lp)) found = line;
        const char *eol = strchr(p, '\n');
        p = eol ? eol + 1 : p + strlen(p);
    }
    ck_assert_msg(found, "test bug: no line starts with '%s'", prefix);
    snprintf(out, n, "%.*s%s:%d:%s", (int)(open - pat), pat, path, found, close + 1);
}

static void check_message(const char *name, const char *err, const char *const *expect, int n,
                          const char *text, const char *path)
{
    for (int q = 0; q < n && expect[q]; ++q) {
        char want[512];
        expand(expect[q], text, path, want, sizeof want);
        ck_assert_msg(strstr(err, want), "case '%s': message lacks \"%s\"; message: %s", name, want, err);
    }
}

START_TEST(scene_bad_input)
{
    const scene_case *c = &SCENE_CASES[_i];
    char *text = edited_scene(c);
    int nsets = 0;
    while (nsets < 3 && c->sets[nsets]) ++nsets;
    scene_file sf;
    char err[2048] = "";
    int rc = scene_parse(&sf, SCENE_PATH, text, (char *const *)c->sets, nsets, err, sizeof err);
    ck_assert_msg(rc == -1, "case '%s': scene_parse returned %d, expected -1 (err: %s)", c->name, rc, err);
    ck_assert_msg(err[0], "case '%s': no message", c->name);
    /* the file, or "--set" for an override */
    ck_assert_msg(strstr(err, SCENE_PATH) || strstr(err, "--set"),
                  "case '%s': message names neither the file nor --set: %s", c->name, err);
    if (nsets > 0 && !strstr(c->expect[0], "{"))
        ck_assert_msg(strstr(err, "--set"), "case '%s': message does not say --set: %s", c->name, err);
    check_message(c->name, err, c->expect, 6, text, SCENE_PATH);
    if (c->gap) {
        if (!strstr(err, "accepted"))
            printf("GAP (no \"accepted\") in case '%s': %s\n", c->name, err);
    } else {
        ck_assert_msg(strstr(err, "accepted"), "case '%s': message lacks \"accepted\": %s", c->name, err);
    }
    scene_free(&sf);
    free(text);
}
END_TEST

START_TEST(csv_bad_input)
{
    const csv_case *c = &CSV_CASES[_i];
    particle_set ps;
    char err[2048] = "";
    int rc = particles_parse(&ps, CSV_PATH, c->text, err, sizeof err);
    ck_assert_msg(rc == -1, "case '%s': particles_parse returned %d, expected -1", c->name, rc);
    ck_assert_msg(strstr(err, CSV_PATH), "case '%s': message does not name the file: %s", c->name, err);
    ck_assert_msg(strstr(err, "accepted"), "case '%s': message lacks \"accepted\": %s", c->name, err);
    check_message(c->name, err, c->expect, 5, c->text, CSV_PATH);
    particles_free(&ps);
}
END_TEST

START_TEST(scene_smoke_parses)
{
    scene_file sf;
    char err[2048] = "";
    int rc = scene_parse(&sf, "tools/scenes/smoke-200.ini", SMOKE, NULL, 0, err, sizeof err);
    ck_assert_msg(rc == 0, "smoke-200 rejected: %s", err);
    ck_assert_int_eq(gf_scene_check(&sf.s, NULL), GF_OK);
    ck_assert_str_eq(sf.s.name, "smoke-200");
    ck_assert_int_eq(sf.s.count, 200);
    ck_assert(sf.s.kn == 1e5);
    ck_assert_int_eq(sf.s.drive, GF_SCENE_DRIVE_VERTICAL);
    ck_assert_int_eq(sf.s.placement, GF_SCENE_PLACE_LATTICE);
    ck_assert(sf.s.lattice_jitter == 0.02);
    ck_assert_int_eq(sf.s.cycles, 2);
    ck_assert(sf.s.dt == 1.4e-4);
    char where[600];
    ck_assert_str_eq(scene_where(&sf, "contact.kn", where, sizeof where), "tools/scenes/smoke-200.ini:18");
    scene_free(&sf);
}
END_TEST

START_TEST(scene_set_applies)
{
    scene_file sf;
    char err[2048] = "";
    char *sets[] = { "run.cycles=5", "drive.mode=horizontal", "solver.skin=0.3" };
    int rc = scene_parse(&sf, "tools/scenes/smoke-200.ini", SMOKE, sets, 3, err, sizeof err);
    ck_assert_msg(rc == 0, "--set rejected: %s", err);
    ck_assert_int_eq(sf.s.cycles, 5);
    ck_assert_int_eq(sf.s.drive, GF_SCENE_DRIVE_HORIZONTAL);
    ck_assert(sf.s.skin == 0.3);
    ck_assert_int_eq(sf.s.count, 200);
    char where[600];
    ck_assert_str_eq(scene_where(&sf, "run.cycles", where, sizeof where), "--set run.cycles");
    scene_free(&sf);
}
END_TEST

START_TEST(csv_three_particles)
{
    static const char text[] = "x,y,vx,vy,w,d\r\n"
                               "1.5,0.75,0,0,0,1\r\n"
                               "\n"
                               "3,0.5,-0.25,1e-3,2,0.8\n"
                               "4.5,2,0,0,0,1.2";
    particle_set ps;
    char err[2048] = "";
    int rc = particles_parse(&ps, CSV_PATH, text, err, sizeof err);
    ck_assert_msg(rc == 0, "rejected: %s", err);
    ck_assert_int_eq(ps.n, 3);
    ck_assert(ps.x[0] == 1.5f && ps.y[0] == 0.75f && ps.d[0] == 1.0f);
    ck_assert(ps.x[1] == 3.0f && ps.vx[1] == -0.25f && ps.vy[1] == 1e-3f && ps.w[1] == 2.0f && ps.d[1] == 0.8f);
    ck_assert(ps.x[2] == 4.5f && ps.y[2] == 2.0f && ps.d[2] == 1.2f);
    particles_free(&ps);
}
END_TEST

/* ---- numbers as scene_write() writes them -------------------------------- */

/* the double keys of a scene file and where they are in a scene_file */
typedef struct num_key { const char *name; double *v; } num_key;
static int scene_num_keys(scene_file *sf, num_key *k)
{
    gf_scene *s = &sf->s;
    hydro_keys *h = &sf->hydro;
    int n = 0;
#define NK(nm, field) k[n++] = (num_key){ nm, &(field) }
    NK("diameter_min", s->diameter_min); NK("diameter_max", s->diameter_max); NK("areal_density", s->areal_density);
    NK("lattice_spacing", s->lattice_spacing); NK("lattice_jitter", s->lattice_jitter);
    NK("kn", s->kn); NK("gamma_n", s->gamma_n); NK("kt", s->kt); NK("gamma_t", s->gamma_t); NK("mu", s->mu);
    NK("width", s->width); NK("height", s->height); NK("gamma", s->gamma); NK("period", s->period);
    NK("tap_rest", s->tap_rest); NK("g", s->g); NK("dt", s->dt); NK("settle_time", s->settle_time);
    NK("cell", s->cell); NK("skin", s->skin);
    NK("material_density", h->material_density); NK("p0", h->p0); NK("rho_c", h->rho_c); NK("c", h->c);
    NK("eta0", h->eta0); NK("zeta0", h->zeta0); NK("domain_height", h->domain_height); NK("fill_phi", h->fill_phi);
    NK("fill_height", h->fill_height); NK("rho_floor", h->rho_floor); NK("rho_max_ratio", h->rho_max_ratio);
    NK("eta_max", h->eta_max); NK("slip_length", h->slip_length); NK("noise", h->noise); NK("cfl", h->cfl);
    NK("tick", h->tick);
#undef NK
    return n;
}

/* smoke-200 with taps and a [hydro] section: every double key is written */
static void smoke_all_keys(scene_file *sf)
{
    char err[2048] = "";
    ck_assert_msg(scene_parse(sf, "tools/scenes/smoke-200.ini", SMOKE, NULL, 0, err, sizeof err) == 0, "%s", err);
    sf->s.drive = GF_SCENE_DRIVE_TAPS;
    sf->hydro.present = 1;
}

/* The value of "NAME = " at the start of a line of text (NULL if none),
 * copied into buf up to the end of the line. */
static const char *value_of(const char *text, const char *name, char *buf, size_t n)
{
    size_t len = strlen(name);
    for (const char *p = text; p && *p; p = strchr(p, '\n'), p = p ? p + 1 : NULL) {
        if (strncmp(p, name, len) || strncmp(p + len, " = ", 3)) continue;
        const char *v = p + len + 3, *e = strchr(v, '\n');
        size_t m = e ? (size_t)(e - v) : strlen(v);
        if (m >= n) m = n - 1;
        memcpy(buf, v, m);
        buf[m] = '\0';
        return buf;
    }
    return NULL;
}

static uint64_t bits_of(double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* significant digits of a %g text: the digits of its mantissa, leading zeros
 * (and the point) left out */
static int sig_digits(const char *t)
{
    int n = 0, lead = 1;
    for (; *t && *t != 'e' && *t != 'E'; ++t) {
        if (*t < '0' || *t > '9') continue;
        if (lead && *t == '0') continue;
        lead = 0;
        n++;
    }
    return n;
}

/* splitmix64: the draws of the round trips below */
static uint64_t mix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

START_TEST(scene_numbers_shortest)
{
    scene_file sf;
    smoke_all_keys(&sf);
    sf.s.gamma = 0.1 + 0.2;   /* 0.30000000000000004: takes all 17 digits */
    sf.s.period = 1.0 / 3.0;  /* 16 digits */
    char *text = scene_to_text(&sf);
    ck_assert_ptr_nonnull(text);
    char v[64];
    static const struct { const char *key, *text; } want[] = {
        { "dt", "0.00014" }, { "gamma_n", "63.4" }, { "kn", "100000" }, { "lattice_jitter", "0.02" },
        { "cell", "1" }, { "height", "0" }, { "settle_time", "5" }, { "areal_density", "1.2732395447351628" },
        { "kt", "28571.428571428572" }, { "gamma", "0.30000000000000004" }, { "period", "0.3333333333333333" },
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; ++i) {
        ck_assert_msg(value_of(text, want[i].key, v, sizeof v), "no '%s = ' in\n%s", want[i].key, text);
        ck_assert_msg(!strcmp(v, want[i].text), "%s written as '%s', not '%s'", want[i].key, v, want[i].text);
    }
    free(text);
    scene_free(&sf);
}
END_TEST

START_TEST(scene_numbers_round_trip)
{
    scene_file sf;
    smoke_all_keys(&sf);
    num_key keys[64];
    const int nk = scene_num_keys(&sf, keys);
    uint64_t seed = 0x5ce9e5eedull;
    long checked = 0, short_ones = 0;
    for (int round = 0; round < 400; ++round) {
        /* half the keys any finite double (random bits: every exponent,
         * subnormals and signed zeros among them), half a decimal of at most
         * 15 digits, which must come back that short */
        int is_short[64];
        for (int i = 0; i < nk; ++i) {
            uint64_t r = mix64(&seed);
            is_short[i] = (int)((r >> 7) & 1);
            if (is_short[i]) {
                char dec[64];
                int digits = 1 + (int)(r % 15), e = (int)((r >> 8) % 61) - 30;
                long long m = (long long)(mix64(&seed) % 1000000000000000ull);
                long long lim = 1;
                for (int d = 0; d < digits; ++d) lim *= 10;
                snprintf(dec, sizeof dec, "%s%llde%d", (r >> 20) & 1 ? "-" : "", m % lim, e);
                *keys[i].v = strtod(dec, NULL);
            } else {
                double d;
                do {
                    uint64_t b = mix64(&seed);
                    if ((round & 7) == 0) b &= 0x800fffffffffffffull;   /* subnormals and zeros */
                    memcpy(&d, &b, sizeof d);
                } while (!isfinite(d));
                *keys[i].v = d;
            }
        }
        char *text = scene_to_text(&sf);
        ck_assert_ptr_nonnull(text);
        for (int i = 0; i < nk; ++i) {
            char v[64], *end;
            ck_assert_msg(value_of(text, keys[i].name, v, sizeof v), "no '%s = ' in\n%s", keys[i].name, text);
            double back = strtod(v, &end);
            ck_assert_msg(*end == '\0' && end != v, "%s written as '%s': not a number", keys[i].name, v);
            ck_assert_msg(bits_of(back) == bits_of(*keys[i].v), "%s: %.17g (%016llx) written as '%s', read back %016llx",
                          keys[i].name, *keys[i].v, (unsigned long long)bits_of(*keys[i].v), v,
                          (unsigned long long)bits_of(back));
            ck_assert_msg(sig_digits(v) <= 17, "%s written with %d digits: '%s'", keys[i].name, sig_digits(v), v);
            if (is_short[i]) {
                ck_assert_msg(sig_digits(v) <= 15, "%s: a decimal of 15 digits or fewer written as '%s'", keys[i].name, v);
                short_ones++;
            }
            checked++;
        }
        free(text);
    }
    ck_assert_int_eq(checked, 400L * nk);
    ck_assert(short_ones > checked / 3);
    scene_free(&sf);
}
END_TEST

static Suite *scene_suite(void)
{
    Suite *s = suite_create("scene");
    TCase *bad = tcase_create("bad_input");
    tcase_add_loop_test(bad, scene_bad_input, 0, N_SCENE_CASES);
    tcase_add_loop_test(bad, csv_bad_input, 0, N_CSV_CASES);
    tcase_set_timeout(bad, 60);
    suite_add_tcase(s, bad);
    TCase *good = tcase_create("positive");
    tcase_add_test(good, scene_smoke_parses);
    tcase_add_test(good, scene_set_applies);
    tcase_add_test(good, csv_three_particles);
    tcase_add_test(good, scene_numbers_shortest);
    tcase_add_test(good, scene_numbers_round_trip);
    tcase_set_timeout(good, 60);
    suite_add_tcase(s, good);
    printf("%d scene cases, %d particle CSV cases\n", N_SCENE_CASES, N_CSV_CASES);
    fflush(stdout);   /* before the runner forks: the children would print it again */
    return s;
}

CHECK_MAIN(scene_suite)
