/*
 * granflow: the command-line front end. All file work, clocks and printing
 * live here and in the other files of tools/; the library does none of it.
 * Every command's options are its own table (tools/cli/args.h), which gives
 * both its parser and its --help.
 */
#include <stdio.h>
#include <string.h>
#include "args.h"
#include "commands.h"

static int cmd_version(int argc, char **argv);
static int cmd_help(int argc, char **argv);

/* the commands, in the order the help lists them */
static const struct command {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *what;
} COMMANDS[] = {
    { "run", cmd_run, "the particle run of a scene; with --out DIR its phase-resolved fields" },
    { "ensemble", cmd_ensemble, "N seeds of a scene, T at a time, merged into one accumulator and its outputs" },
    { "merge", cmd_merge, "adds accumulators of one scene exactly (e.g. from the tasks of a job array)" },
    { "calibrate", cmd_calibrate, "p0, rho_c, c, eta0 and wall slip of the hydrodynamic model from a run's fields" },
    { "hydro", cmd_hydro, "the continuum model of [hydro], its fields as a particle run's" },
    { "compare", cmd_compare, "relative L2 error of vx, vy and phi of two fields, frame by frame, and pictures" },
    { "fit", cmd_fit, "compaction laws (knight, loglaw) fitted to a tapping series; onset of the log law" },
    { "mix", cmd_mix, "tracers through the flow of a run's fields: Lacey indices per cycle, Poincare, FTLE" },
    { "compare-mixers", cmd_compare_mixers, "runs each scene (or takes its fields) through mix and ranks them" },
    { "envelope", cmd_envelope, "every drive setting of a grid: calibration and mixing with uncertainties, a table" },
    { "envelope-query", cmd_envelope_query, "an envelope table's interpolated estimate at one drive setting" },
    { "report", cmd_report, "accuracy against run time of every stage: report.html, report.csv" },
    { "plan", cmd_plan, "bytes every stage's buffer needs for a scene, and the code size of every stage" },
    { "regress", cmd_regress, "runs a manifest's cases against a baseline under tolerances; JUnit XML" },
    { "version", cmd_version, "library version and SIMD level" },
    { "help", cmd_help, "the commands, or with COMMAND that command's options (as COMMAND --help)" },
};
enum { NCOMMANDS = sizeof COMMANDS / sizeof COMMANDS[0] };

static void usage(FILE *fp)
{
    fprintf(fp, "usage: granflow COMMAND [ARGS]   (granflow COMMAND --help: its arguments and options)\n"
                "       granflow --version, granflow --help\n"
                "commands:\n");
    for (int k = 0; k < NCOMMANDS; ++k) fprintf(fp, "  %-16s %s\n", COMMANDS[k].name, COMMANDS[k].what);
}

static const struct command *find_command(const char *name)
{
    for (int k = 0; k < NCOMMANDS; ++k)
        if (!strcmp(COMMANDS[k].name, name)) return &COMMANDS[k];
    return NULL;
}

static int no_args(void *ctx, const gf_arg *a)
{
    (void)ctx;
    fprintf(stderr, "granflow %s: unexpected argument '%s'; accepted: none\n", a->cmd->name, a->val);
    return -1;
}

static int cmd_version(int argc, char **argv)
{
    static const gf_cmd c = { .prog = "granflow", .name = "version", .synopsis = "",
                              .about = "prints the library version and the SIMD level of this build (also granflow "
                                       "--version)" };
    int r = gf_parse(&c, argc, argv, no_args, NULL);
    if (r) return GF_PARSE_EXIT(r);
    printf("granflow %s simd=%s\n", gf_version(), gf_simd_level());
    return 0;
}

/* granflow help [COMMAND [ARGS]]: COMMAND ARGS --help, or the command list */
static int cmd_help(int argc, char **argv)
{
    if (argc == 0) { usage(stdout); return 0; }
    if (argv[0][0] == '-') {
        static const gf_cmd c = { .prog = "granflow", .name = "help", .synopsis = "[COMMAND [SUBCOMMAND]]",
                                  .about = "without COMMAND: the commands, one line each; with it: the usage and "
                                           "options of COMMAND,\nthe same as granflow COMMAND --help" };
        int r = gf_parse(&c, argc, argv, no_args, NULL);
        if (r) return GF_PARSE_EXIT(r);
    }
    const struct command *k = find_command(argv[0]);
    if (!k) {
        fprintf(stderr, "granflow help: unknown command '%s'; see granflow --help for the commands\n", argv[0]);
        return 2;
    }
    char *av[16];
    int ac = 0;
    for (int i = 1; i < argc && ac < 14; ++i) av[ac++] = argv[i];
    av[ac++] = "--help";
    av[ac] = NULL;
    return k->fn(ac, av);
}

int main(int argc, char **argv)
{
    if (argc < 2) { usage(stderr); return 2; }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) { usage(stdout); return 0; }
    if (!strcmp(cmd, "--version")) return cmd_version(argc - 2, argv + 2);
    const struct command *k = find_command(cmd);
    if (k) return k->fn(argc - 2, argv + 2);
    fprintf(stderr, "granflow: unknown command '%s'; see granflow --help for the commands\n", cmd);
    return 2;
}
