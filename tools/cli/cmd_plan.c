/*
 * granflow plan SCENE.ini: for that scene and this build, the bytes the
 * caller's buffer of every stage needs and the code size of every stage
 * (size(1) on the library's objects when the tool was built). It builds in
 * every profile (as granflow-plan where the full tool does not): a stage the
 * build leaves out is listed as such.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "args.h"
#include "commands.h"
#include "scene_io.h"
#include "hydro_config.h"
#include "stage_sizes.h"

static const struct stage_size *code_of(const char *stage)
{
    for (size_t k = 0; k < sizeof STAGE_SIZES / sizeof STAGE_SIZES[0]; ++k)
        if (!strcmp(STAGE_SIZES[k].stage, stage)) return &STAGE_SIZES[k];
    return NULL;
}

static void row(const char *stage, const char *what, double bytes, long *tot_b, long *tot_t)
{
    const struct stage_size *z = code_of(stage);
    printf("  %-10s %-44s %12.0f %10ld %6ld %6ld\n", stage, what, bytes, z ? z->text : 0L, z ? z->data : 0L,
           z ? z->bss : 0L);
    *tot_b += (long)bytes;
    *tot_t += z ? z->text : 0L;
}

/* The stages and features of this build (granflow/config.h). */
static const char *build_profile(void)
{
    static char buf[256];
    static const struct { const char *name; int on; } f[] = {
        { "particles", GF_HAVE_PARTICLES }, { "fields", GF_HAVE_FIELDS }, { "hydro", GF_HAVE_HYDRO },
        { "fit", GF_HAVE_FIT }, { "mix", GF_HAVE_MIX }, { "friction", GF_HAVE_FRICTION },
        { "rotation", GF_HAVE_ROTATION }, { "polydisperse", GF_HAVE_POLYDISPERSE }, { "lid", GF_HAVE_LID },
        { "noise", GF_HAVE_NOISE } };
    size_t used = 0;
    int all = 1;
    for (size_t k = 0; k < sizeof f / sizeof f[0]; ++k) all &= f[k].on;
    if (all) return "every stage and feature";
    buf[0] = 0;
    for (size_t k = 0; k < sizeof f / sizeof f[0] && used < sizeof buf; ++k)
        used += (size_t)snprintf(buf + used, sizeof buf - used, "%s%s%s", used ? " " : "", f[k].on ? "+" : "-",
                                 f[k].name);
    return buf;
}

enum { P_SET = 1, P_TRACERS };

static const gf_opt PLAN_OPTS[] = {
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = P_SET,
      .help = "sets a key of the scene file (up to 64, one --set each)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. particles.count=5000" },
    { .name = "--tracers", .type = GF_INT, .metavar = "N", .key = P_TRACERS, .lo = 0, .hi = 100000000,
      .help = "the tracers the mixer's buffer is planned for", .def = "20000" },
    { .name = NULL }
};
static const gf_opt *const PLAN_TABLES[] = { PLAN_OPTS, NULL };
static const char PLAN_ABOUT[] =
    "bytes every stage's buffer needs for the scene in this build, and the code size of every stage";
static const gf_cmd PLAN_CMD = {
    .prog = "granflow", .name = "plan", .synopsis = "SCENE.ini [options]", .tables = PLAN_TABLES, .about = PLAN_ABOUT,
};
/* the same as the program of the reduced profiles (plan_main.c) */
static const gf_cmd PLAN_ALONE_CMD = {
    .prog = "granflow-plan", .synopsis = "SCENE.ini [options]", .tables = PLAN_TABLES, .about = PLAN_ABOUT,
};

typedef struct plan_args { const gf_cmd *cmd; const char *path; char *sets[64]; int nsets; long tracers; } plan_args;

static int plan_arg(void *ctx, const gf_arg *g)
{
    plan_args *a = ctx;
    switch (g->key) {
    case 0:
        return gf_arg_one(g, &a->path, "scene", "one SCENE.ini");
    case P_SET:
        return gf_arg_push(g, a->sets, &a->nsets, 64);
    case P_TRACERS: a->tracers = g->l; return 0;
    }
    return -1;
}

static int plan(plan_args *a, int argc, char **argv);

int cmd_plan(int argc, char **argv)
{
    plan_args a = { .cmd = &PLAN_CMD, .tracers = 20000 };
    return plan(&a, argc, argv);
}

int cmd_plan_alone(int argc, char **argv)
{
    plan_args a = { .cmd = &PLAN_ALONE_CMD, .tracers = 20000 };
    return plan(&a, argc, argv);
}

static int plan(plan_args *a, int argc, char **argv)
{
    int pr = gf_parse(a->cmd, argc, argv, plan_arg, a);
    if (pr) return GF_PARSE_EXIT(pr);
    if (!a->path) { fprintf(stderr, "granflow plan: no scene given; usage: granflow plan SCENE.ini [--tracers N]\n"); return 2; }
    const char *path = a->path;
    char **sets = a->sets;
    const int nsets = a->nsets;
    const long tracers = a->tracers;
    (void)tracers;   /* read only by a build with the mixing stage */
    scene_file sf;
    char err[2048];
    if (scene_load(&sf, path, sets, nsets, err, sizeof err)) {
        /* a continuum model's scene may leave the particle sections out */
        char err2[2048];
        scene_free(&sf);
        if (scene_load_hydro(&sf, path, sets, nsets, err2, sizeof err2)) {
            fprintf(stderr, "%s\n", err);
            scene_free(&sf);
            return 2;
        }
    }
    const gf_scene *s = &sf.s;
    long tb = 0, tt = 0;
    printf("granflow plan for %s (%s), library %s, simd %s\n", path, s->name, gf_version(), gf_simd_level());
    printf("  build: %s\n", build_profile());
    printf("  %-10s %-44s %12s %10s %6s %6s\n", "stage", "what the caller's buffer holds", "bytes", "text", "data", "bss");
    row("core", "scene, status, random numbers (no buffer)", 0, &tb, &tt);
    char what[128];
    const char *out = "(left out of this build)";
    (void)out;
#if GF_HAVE_PARTICLES
    {
        /* what the particle kernel keeps for this scene (see gf_dem_init) */
        const int fric = s->mu > 0.0 || s->general_kernel;
        const int spin = GF_HAVE_ROTATION && fric, mono = !GF_HAVE_POLYDISPERSE ||
                         (s->diameter_min == s->diameter_max && !s->general_kernel);
        snprintf(what, sizeof what, "%d disks, pairs, cells%s%s%s", s->count, fric ? ", springs" : "",
                 spin ? ", spins" : "", mono ? ", 1 radius" : ", radii");
        row("particles", what, (double)gf_dem_bytes(s), &tb, &tt);
    }
#else
    row("particles", out, 0, &tb, &tt);
#endif
    /* the grid of the fields, which the mixer's flow is on */
    int nx = 0, ny = 0, frames = 0;
    double cx = 0.0, cy = 0.0;
    (void)nx; (void)ny; (void)frames; (void)cx; (void)cy;   /* a build without mix reads none */
#if GF_HAVE_FIELDS
    const gf_fields_dims k = gf_fields_dims_of(s);
    nx = k.nx; ny = k.ny; frames = k.frames; cx = k.cx; cy = k.cy;
    snprintf(what, sizeof what, "%d frames x %d x %d cells of sums", k.frames, k.nx, k.ny);
    row("fields", what, (double)gf_fields_bytes(s), &tb, &tt);
#else
    row("fields", out, 0, &tb, &tt);
#endif
#if GF_HAVE_HYDRO
    if (sf.hydro.present) {
        gf_hydro_config c = hydro_config(&sf, 1);
        snprintf(what, sizeof what, "%d x %d cells, %s", c.nx, c.nz, c.viscous_scheme == GF_HYDRO_RKL2 ? "RKL2" : "plain");
        row("hydro", what, (double)gf_hydro_bytes(&c), &tb, &tt);
        if (!nx) {   /* no fields stage: the flow is the model's, on its grid */
            nx = c.nx; ny = c.nz; cx = c.width / c.nx; cy = c.height / c.nz;
            frames = s->drive == GF_SCENE_DRIVE_NONE ? 1 : s->frames_per_cycle;
        }
    } else {
        row("hydro", "(no [hydro] section)", 0, &tb, &tt);
    }
#else
    row("hydro", out, 0, &tb, &tt);
#endif
#if GF_HAVE_FIT
    row("fit", "none: the caller's arrays and the stack", 0, &tb, &tt);
#else
    row("fit", out, 0, &tb, &tt);
#endif
#if GF_HAVE_MIX
    if (nx > 0) {
        /* the mixer of this scene's fields, phase-resolved, and its tracers */
        const size_t n = (size_t)nx * ny * frames;
        float *z = calloc(n ? n : 1, sizeof(float));
        if (!z) { fprintf(stderr, "granflow plan: out of memory\n"); scene_free(&sf); return 1; }
        gf_mix_flow_desc d;
        memset(&d, 0, sizeof d);
        d.nx = nx; d.ny = ny; d.frames = frames; d.cx = (float)cx; d.cy = (float)cy;
        d.period = (float)gf_scene_cycle_time(s); d.vx = z; d.vy = z;
        d.sample_cell = (float)(2.5 * 0.5 * (s->diameter_min + s->diameter_max));
        snprintf(what, sizeof what, "flow of %d frames, projection%s", frames, GF_HAVE_NOISE ? ", noise grids" : "");
        row("mix", what, (double)gf_mix_bytes(&d), &tb, &tt);
        snprintf(what, sizeof what, "%ld tracers: x, y and 4 colourings", tracers);
        printf("  %-10s %-44s %12.0f\n", "", what, (double)tracers * 12.0);
        tb += tracers * 12;
        free(z);
    } else {
        row("mix", "(no grid: needs the fields or a [hydro] section)", 0, &tb, &tt);
    }
#else
    row("mix", out, 0, &tb, &tt);
#endif
    printf("  %-10s %-44s %12ld %10ld\n", "total", "", tb, tt);
    printf("(text: code and constants of each stage in this build, from size(1) on the library's objects)\n");
    scene_free(&sf);
    return 0;
}
