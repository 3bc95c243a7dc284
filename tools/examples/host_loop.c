/*
 * granflow-host: the control loop a firmware integrator wires, on a host.
 *
 *   granflow-host TABLE.gfe SCHEDULE.csv [--rate HZ]
 *
 * 1. The envelope table (granflow envelope's DIR/envelope.gfe) is loaded
 *    into one block of memory. On a controller that block is the table
 *    linked into flash (or copied into RAM); the library reads it in place
 *    and never copies, allocates or writes it.
 * 2. gf_env_table_open() checks the block once at start-up (magic, version,
 *    byte order, size, checksum, every node) and says why it refuses one.
 * 3. Every control tick (HZ a second, default 10) the loop takes the drive
 *    setting in force, asks gf_env_query() for the estimate there (a few
 *    hundred flops, no loop over the table) and reports it: here a CSV line,
 *    on a controller the value a supervisor or a display reads.
 *
 * The recorded drive schedule stands in for the drive's own set-points: a
 * CSV with the header time,gamma,period and one row a change of setting
 * (times ascending); the setting of a row holds until the next row's time.
 * The loop runs from the first row's time to the last one's.
 *
 * Output, one line a tick:
 *   time,gamma,period,cycles_lr,cycles_lr_sigma,cycles_lr_lower,cycles_tb,cycles_tb_sigma,cycles_tb_lower,
 *   unmixed,unmixed_sigma,status
 * cycles_*: drive cycles to Lacey 0.9 from a left/right or top/bottom start,
 * with one standard error; *_lower 1 when that count is a lower bound (a
 * table node it comes from never reached 0.9 within the cycles followed);
 * status: inside, or outside (the values are then those of the envelope's
 * nearest edge, clamped: treat them as unknown).
 *
 * Only this file, the library and the C library's stdio: no other granflow
 * tool code but the command line's parser (tools/cli/args.c, as every granflow
 * program's), so the loop here is the whole of what an integration needs.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/envelope.h"
#include "args.h"

#define MAX_TABLE (1u << 24)   /* 16 MB: far above a 256 x 256 table (5 MB) */
#define MAX_ROWS 100000

typedef struct row { double t, gamma, period; } row;

/* The whole file into a malloc'd block: on a controller, the table's
 * address and size in flash instead. */
static unsigned char *load_table(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { fprintf(stderr, "granflow-host: %s: cannot open; accepted: an envelope table file\n", path); return NULL; }
    unsigned char *b = malloc(MAX_TABLE);
    *n = b ? fread(b, 1, MAX_TABLE, fp) : 0;
    fclose(fp);
    if (!b) fprintf(stderr, "granflow-host: out of memory\n");
    return b;
}

/* The schedule: 0, or -1 after saying which line is wrong and why. */
static int load_schedule(const char *path, row *rows, int *nrows)
{
    FILE *fp = fopen(path, "r");
    if (!fp) { fprintf(stderr, "granflow-host: %s: cannot open; accepted: a CSV file time,gamma,period\n", path); return -1; }
    char line[512];
    int n = 0, ln = 0, rc = 0;
    if (!fgets(line, sizeof line, fp) || strncmp(line, "time,gamma,period", 17) != 0) {
        fprintf(stderr, "granflow-host: %s:1: no header; accepted: a first line 'time,gamma,period'\n", path);
        fclose(fp);
        return -1;
    }
    ln = 1;
    while (fgets(line, sizeof line, fp)) {
        ++ln;
        line[strcspn(line, "\r\n")] = '\0';
        if (!line[0]) continue;
        row r;
        char extra;
        if (sscanf(line, "%lf,%lf,%lf %c", &r.t, &r.gamma, &r.period, &extra) != 3 || !isfinite(r.t) ||
            !isfinite(r.gamma) || !isfinite(r.period)) {
            fprintf(stderr, "granflow-host: %s:%d: '%s'; accepted: three finite numbers time,gamma,period\n", path, ln,
                    line);
            rc = -1;
            break;
        }
        if (n > 0 && !(r.t > rows[n - 1].t)) {
            fprintf(stderr, "granflow-host: %s:%d: time %g is not after the previous row's %g; accepted: ascending "
                    "times\n", path, ln, r.t, rows[n - 1].t);
            rc = -1;
            break;
        }
        if (n == MAX_ROWS) {
            fprintf(stderr, "granflow-host: %s:%d: more than %d rows\n", path, ln, MAX_ROWS);
            rc = -1;
            break;
        }
        rows[n++] = r;
    }
    fclose(fp);
    if (!rc && n == 0) {
        fprintf(stderr, "granflow-host: %s: no rows after the header; accepted: at least one row time,gamma,period\n",
                path);
        rc = -1;
    }
    *nrows = n;
    return rc;
}

/* the command line: one table gives the parser and --help (tools/cli/args.h) */
static const gf_opt HOST_OPTS[] = {
    { .name = "--rate", .type = GF_NUM, .metavar = "HZ", .key = 1, .lo = 0.01, .hi = 1e5,
      .help = "control ticks a second", .def = "10", .accepted = "control ticks a second, 0.01 .. 1e5" },
    { .name = NULL }
};
static const gf_opt *const HOST_TABLES[] = { HOST_OPTS, NULL };
static const gf_cmd HOST_CMD = {
    .prog = "granflow-host", .synopsis = "TABLE.gfe SCHEDULE.csv [--rate HZ]", .tables = HOST_TABLES,
    .about = "the control loop on a host: the envelope table (granflow envelope's envelope.gfe) queried every\n"
             "tick at the drive setting of the schedule (CSV time,gamma,period); one CSV line a tick on stdout",
};

typedef struct host_args { const char *table, *sched; double rate; } host_args;

static int host_arg(void *ctx, const gf_arg *g)
{
    host_args *a = ctx;
    if (g->key) a->rate = g->d;
    else if (!a->table) a->table = g->val;
    else if (!a->sched) a->sched = g->val;
    else {
        fprintf(stderr, "granflow-host: a third argument '%s'; usage: granflow-host TABLE.gfe SCHEDULE.csv [--rate HZ]\n",
                g->val);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    host_args ha = { NULL, NULL, 10.0 };
    int pr = gf_parse(&HOST_CMD, argc - 1, argv + 1, host_arg, &ha);
    if (pr) return GF_PARSE_EXIT(pr);
    const char *table_path = ha.table, *sched_path = ha.sched;
    const double rate = ha.rate;
    if (!sched_path) {
        fprintf(stderr, "granflow-host: usage: granflow-host TABLE.gfe SCHEDULE.csv [--rate HZ] (schedule: CSV "
                "time,gamma,period)\n");
        return 2;
    }

    /* start-up: the table's block, checked once */
    size_t bytes;
    unsigned char *block = load_table(table_path, &bytes);
    if (!block) return 2;
    gf_env_table table;
    gf_fault why;
    if (gf_env_table_open(&table, block, bytes, &why) != GF_OK) {
        fprintf(stderr, "granflow-host: %s: refused: %s; accepted: an envelope table as granflow envelope writes it\n",
                table_path, why.problem ? why.problem : "bad argument");
        free(block);
        return 2;
    }
    row *rows = malloc(sizeof(row) * MAX_ROWS);
    int nrows = 0;
    if (!rows || load_schedule(sched_path, rows, &nrows)) { free(rows); free(block); return 2; }

    /* the control loop: tick k at time t0 + k / rate */
    printf("time,gamma,period,cycles_lr,cycles_lr_sigma,cycles_lr_lower,cycles_tb,cycles_tb_sigma,cycles_tb_lower,"
           "unmixed,unmixed_sigma,status\n");
    const double t0 = rows[0].t, t1 = rows[nrows - 1].t;
    int in_force = 0;
    for (long k = 0;; ++k) {
        const double t = t0 + (double)k / rate;
        if (t > t1 + 1e-9 * (1.0 + fabs(t1))) break;
        while (in_force + 1 < nrows && rows[in_force + 1].t <= t + 1e-9 * (1.0 + fabs(t))) ++in_force;
        const row *r = &rows[in_force];
        gf_env_estimate e;
        gf_status st = gf_env_query(&table, (float)r->gamma, (float)r->period, &e);
        if (st != GF_OK && st != GF_ERR_RANGE) continue;   /* not finite: cannot happen with a checked schedule */
        printf("%.6g,%.6g,%.6g,%.4g,%.3g,%u,%.4g,%.3g,%u,%.4g,%.3g,%s\n", t, r->gamma, r->period,
               (double)e.value[GF_ENV_CYCLES_LR], (double)e.sigma[GF_ENV_CYCLES_LR],
               (unsigned)(e.censored >> GF_ENV_CYCLES_LR & 1u), (double)e.value[GF_ENV_CYCLES_TB],
               (double)e.sigma[GF_ENV_CYCLES_TB], (unsigned)(e.censored >> GF_ENV_CYCLES_TB & 1u),
               (double)e.value[GF_ENV_UNMIXED], (double)e.sigma[GF_ENV_UNMIXED], e.inside ? "inside" : "outside");
    }
    free(rows);
    free(block);
    return 0;
}
