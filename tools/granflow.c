/*
 * granflow: the command-line front end. All file work, clocks and printing
 * live here and in the other files of tools/; the library does none of it.
 */
#include <stdio.h>
#include <string.h>
#include "commands.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: granflow COMMAND [ARGS]\n"
            "  run SCENE.ini [--set section.key=value]... [--dump FILE] [--out DIR] [--threads N] [--quiet]\n"
            "      particle run: settling, then run.cycles driven periods\n"
            "      with --out DIR: phase-resolved fields (fields.gff, CSV, VTK, PNG, summary.json)\n"
            "      --checkpoint-every N [--checkpoint FILE] [--stop-after N]: a checkpoint every N driven cycles\n"
            "      (default DIR/checkpoint.gfc); --resume FILE goes on from one with the same bits\n"
            "      --trajectory FILE.xyz|.vtk|.vtp --every N [--from T] [--to T] [--max-trajectory-mb M]: particle frames\n"
            "      (extended XYZ for OVITO, VTK series for ParaView); --snapshot-png DIR [--snapshot-phases P,..]\n"
            "      [--snapshot-cycles A-B|all] [--snapshot-colour speed|tag] [--snapshot-width PX]: pictures of the disks\n"
            "  ensemble SCENE.ini --realizations N [--threads T] [--seed S] [--out DIR] [--resume]\n"
            "      N seeds of the scene, T at a time, merged into DIR/fields.gff and its outputs\n"
            "  merge IN.gff... [-o OUT.gff] [--out DIR] [--allow-duplicates]\n"
            "      adds accumulators of one scene exactly (e.g. from the tasks of a job array)\n"
            "  calibrate DIR [--frames A-B] [-o FILE.ini]\n"
            "      p0, rho_c, c, eta0 and wall slip of the hydrodynamic model from DIR/fields.gff\n"
            "  hydro SCENE.ini [--set section.key=value]... [--out DIR] [--compare DIR] [--quiet]\n"
            "      the continuum model of [hydro]: settle, drive run.cycles periods, fields as a particle run's\n"
            "  compare MODEL REFERENCE [--out DIR]\n"
            "      relative L2 error of vx, vy and phi, frame by frame, and side-by-side pictures\n"
            "  fit knight FILE.csv [--from T] [--plot FILE.svg]\n"
            "  fit loglaw FILE.csv [--from T] [--knight] [--plot FILE.svg]\n"
            "      compaction laws fitted to a tapping series (CSV header t,rho or tap,phi): JSON, SVG with --plot\n"
            "  fit onset GAMMA=FILE.csv ... [--from T] [--percent P] [--plot FILE.svg]\n"
            "      where the late-time log law starts to hold, curve by curve, against Gamma\n"
            "  mix DIR [--cycles N] [--diffusivity D|enskog[:F]] [--tracers N] [--flow frames|average] [--out DIR] ...\n"
            "      tracers through the flow of DIR/fields.gff: mixing.csv (Lacey, segregation per cycle), summary.json,\n"
            "      bands.png, poincare.png, ftle.png (default DIR/mix)\n"
            "  compare-mixers A.ini|DIR ... [--out DIR] [--threads N] [--set section.key=value] [mix options]\n"
            "      runs each scene (or takes its fields) through mix and ranks them by cycles to Lacey 0.9\n"
            "  envelope SCENE.ini --gamma A:B:N --period P:Q:M [--realizations R] [--threads T] [--out DIR]\n"
            "           [--only K | --assemble] [--set section.key=value]... [mix options]\n"
            "      every drive setting of the grid: R realizations, calibration and mixing with uncertainties,\n"
            "      into DIR/envelope.gfe (the controller's table) and envelope.csv; resumable, one setting a job with --only\n"
            "  envelope-query TABLE.gfe GAMMA PERIOD\n"
            "      the table's interpolated estimate at one setting, with uncertainties and inside/outside\n"
            "  report [--quick] [--out DIR] [--scenes DIR] [--threads N]\n"
            "      accuracy against run time of every stage: DIR/report.html (inline SVG), report.csv, a table\n"
            "      (default DIR out/report; --quick: the CI subset, under two minutes)\n"
            "  plan SCENE.ini [--tracers N]\n"
            "      bytes every stage's buffer needs for the scene, and the code size of every stage of this build\n"
            "  regress MANIFEST [--update] [--junit FILE] [--work DIR] [--baseline FILE] [--quiet]\n"
            "      runs the manifest's cases, compares every figure with the baseline under its tolerance, a table and\n"
            "      JUnit XML; exit 1 on a regression; --update rewrites the baseline and says what moved\n"
            "  version        library version and SIMD level\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) { usage(stderr); return 2; }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "run")) return cmd_run(argc - 2, argv + 2);
    if (!strcmp(cmd, "ensemble")) return cmd_ensemble(argc - 2, argv + 2);
    if (!strcmp(cmd, "merge")) return cmd_merge(argc - 2, argv + 2);
    if (!strcmp(cmd, "calibrate")) return cmd_calibrate(argc - 2, argv + 2);
    if (!strcmp(cmd, "compare")) return cmd_compare(argc - 2, argv + 2);
    if (!strcmp(cmd, "hydro")) return cmd_hydro(argc - 2, argv + 2);
    if (!strcmp(cmd, "fit")) return cmd_fit(argc - 2, argv + 2);
    if (!strcmp(cmd, "mix")) return cmd_mix(argc - 2, argv + 2);
    if (!strcmp(cmd, "envelope")) return cmd_envelope(argc - 2, argv + 2);
    if (!strcmp(cmd, "envelope-query")) return cmd_envelope_query(argc - 2, argv + 2);
    if (!strcmp(cmd, "regress")) return cmd_regress(argc - 2, argv + 2);
    if (!strcmp(cmd, "plan")) return cmd_plan(argc - 2, argv + 2);
    if (!strcmp(cmd, "report")) return cmd_report(argc - 2, argv + 2);
    if (!strcmp(cmd, "compare-mixers")) return cmd_compare_mixers(argc - 2, argv + 2);
    if (!strcmp(cmd, "version")) {
        printf("granflow %s simd=%s\n", gf_version(), gf_simd_level());
        return 0;
    }
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help") || !strcmp(cmd, "help")) { usage(stdout); return 0; }
    fprintf(stderr, "granflow: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
