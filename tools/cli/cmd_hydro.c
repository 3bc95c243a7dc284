/*
 * granflow hydro SCENE.ini: the continuum model of [hydro] on the scene's
 * grid, settled (drive off) for run.settle_time, then driven for run.cycles
 * periods. Every tick of the driven phase adds the model's state to a field
 * accumulator on the particle run's grid, so the outputs (fields.csv, VTK,
 * PNG, summary.json) are formed as a particle run's and --compare DIR reads
 * a particle run's fields.gff side by side.
 *
 * Stress written to the fields (compression positive, s = -sigma):
 *   s_xx = p - eta (2 dvx/dx - (2/3) div v) - zeta div v, likewise s_zz,
 *   s_xz = -eta (dvx/dz + dvz/dx), gradients by central differences of the
 *   cell-centred velocity (one-sided at the edges); T = 0.
 * Frame of a tick: the phase of its end time since driving began.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "args.h"
#include "commands.h"
#include "fields_compare.h"
#include "fields_io.h"
#include "fields_out.h"
#include "fileutil.h"
#include "hydro_run.h"


typedef struct hydro_args {
    const char *scene, *out, *compare;
    char *sets[64];
    int nsets, quiet, formats, skip;
} hydro_args;

enum { H_SET = 1, H_OUT, H_COMPARE, H_QUIET, H_SKIP };

static const gf_opt HYDRO_OPTS[] = {
    { .name = "--set", .type = GF_STR, .metavar = "section.key=value", .key = H_SET,
      .help = "sets a key of the scene file, [hydro] included (up to 64, one --set each)",
      .accepted = "a key of the scene's sections and a value it accepts, e.g. hydro.tick=0.01" },
    { .name = "--out", .type = GF_STR, .metavar = "DIR", .key = H_OUT, .writes = GF_WRITES_DIR,
      .help = "the model's fields and the outputs of granflow run into DIR", .def = "none",
      .accepted = "a directory (made when missing)" },
    { .name = "--compare", .type = GF_STR, .metavar = "DIR", .key = H_COMPARE,
      .help = "the model's errors against a particle run's fields (JSON; pictures with --out)", .def = "none",
      .accepted = "a directory holding fields.gff, or a .gff file" },
    { .name = "--skip-cycles", .type = GF_INT, .metavar = "N", .key = H_SKIP, .lo = 0, .hi = 100000,
      .help = "driven cycles run before the fields are recorded (the start-up from the settled bed; the fields "
              "then hold the run.cycles after them)", .def = "0" },
    { .name = "--quiet", .type = GF_FLAG, .key = H_QUIET, .help = "no progress on stderr" },
    { .name = NULL }
};
static const gf_opt *const HYDRO_TABLES[] = { HYDRO_OPTS, FIELD_FORMAT_OPTS, NULL };
static const gf_cmd HYDRO_CMD = {
    .prog = "granflow", .name = "hydro", .synopsis = "SCENE.ini [options]", .tables = HYDRO_TABLES,
    .about = "the continuum model of the scene's [hydro] section: settled for run.settle_time, driven for\n"
             "run.cycles periods; its fields on the particle run's grid, one JSON line on stdout",
};

static int hydro_arg(void *ctx, const gf_arg *g)
{
    hydro_args *a = ctx;
    switch (g->key) {
    case 0:
        return gf_arg_one(g, &a->scene, "scene", "one SCENE.ini");
    case H_SET:
        return gf_arg_push(g, a->sets, &a->nsets, 64);
    case H_OUT: a->out = g->val; return 0;
    case H_COMPARE: a->compare = g->val; return 0;
    case H_QUIET: a->quiet = 1; return 0;
    case H_SKIP: a->skip = (int)g->l; return 0;
    case FIELDS_OPT_CSV: a->formats |= FIELDS_CSV; return 0;
    case FIELDS_OPT_VTK: a->formats |= FIELDS_VTK; return 0;
    }
    return -1;
}

/* 0, 1 after the help, -1 after a message */
static int parse(hydro_args *a, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    int r = gf_parse(&HYDRO_CMD, argc, argv, hydro_arg, a);
    if (r) return r;
    if (!a->scene) { fprintf(stderr, "granflow hydro: no scene given; usage: granflow hydro SCENE.ini [options]\n"); return -1; }
    return 0;
}

int cmd_hydro(int argc, char **argv)
{
    hydro_args a;
    char err[2048];
    int pr = parse(&a, argc, argv);
    if (pr) return GF_PARSE_EXIT(pr);
    scene_file sf;
    if (scene_load_hydro(&sf, a.scene, a.sets, a.nsets, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        scene_free(&sf);
        return 2;
    }
    if (!sf.hydro.present) {
        fprintf(stderr, "%s: no [hydro] section; accepted: a scene with the model's keys (granflow calibrate writes one)\n",
                a.scene);
        scene_free(&sf);
        return 2;
    }
    const gf_scene *s = &sf.s;
    fields_file ff;
    hydro_run_result r;
    if (hydro_run(&sf, a.quiet, a.skip, &ff, &r, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        scene_free(&sf);
        return 2;
    }
    int rc = 0;
    gf_status st = r.status;
    if (st != GF_OK)
        fprintf(stderr, "%s: the model stopped at t = %g (%s: %s)%s\n", a.scene, r.last.t, gf_status_str(st),
                gf_status_describe(st), st == GF_ERR_BUDGET ? "; accepted: a larger hydro.max_substeps, a smaller "
                "hydro.tick, or hydro.scheme = rkl2" : "");
    static char json[1 << 17];
    int n = snprintf(json, sizeof json,
             "\"scene\":\"%s\",\"model\":\"hydro\",\"nx\":%d,\"nz\":%d,\"bytes\":%zu,\"tick\":%.6g,\"ticks\":%ld,"
             "\"wall_s\":%.4f,\"settle_s\":%.4f,\"model_s_per_cycle\":%.5g,\"max_substeps_per_tick\":%ld,"
             "\"substeps\":%ld,\"rhs_evals\":%ld,\"scheme\":\"%s\",\"clamped_rho_max\":%ld,\"clamped_eta_max\":%ld,"
             "\"mass_drift\":%.3g,\"settle_substeps\":%ld,\"samples\":%ld,\"status\":\"%s\"",
             s->name, r.nx, r.nz, r.bytes, r.tick, r.ticks, r.wall_s, r.settle_s, r.ticks ? r.model_s * (double)r.per_cycle / (double)r.ticks : 0.0,
             r.max_sub, r.last.steps, r.last.rhs_evals, r.rkl2 ? "rkl2" : "plain", r.clamped_rho, r.clamped_eta,
             r.mass_drift, r.settle_steps, r.samples, st == GF_OK ? "ok" : gf_status_str(st));
    if (st != GF_OK) rc = 1;
    if (a.compare && r.samples > 0) {
        char path[1100];
        fields_gff_path(a.compare, path, sizeof path);
        fields_file ref;
        if (fields_file_read(path, &ref, err, sizeof err)) { fprintf(stderr, "granflow hydro: --compare: %s\n", err); rc = 1; }
        else {
            char *buf = NULL;
            size_t blen = 0;
            FILE *mf = open_memstream(&buf, &blen);
            if (a.out && file_mkdirs(a.out, err, sizeof err)) fprintf(stderr, "%s\n", err);
            if (mf && fields_compare(ff.f, ref.f, mf, a.out, err, sizeof err) == 0) {
                fclose(mf);
                if (n < (int)sizeof json) n += snprintf(json + n, sizeof json - (size_t)n, ",\"compare\":%s", buf);
            } else {
                if (mf) fclose(mf);
                fprintf(stderr, "granflow hydro: --compare %s: %s\n", path, err);
                rc = 1;
            }
            free(buf);
            fields_file_free(&ref);
        }
    }
    if (a.out) {
        if (file_mkdirs(a.out, err, sizeof err) || write_run_outputs(a.out, &ff, json, a.formats, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            rc = 1;
        }
    }
    printf("{%s}\n", json);
    fields_file_free(&ff);
    scene_free(&sf);
    return rc;
}
