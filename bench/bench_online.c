/*
 * The online estimate's cost: a table query (worst case over settings
 * spread across and outside the envelope, best of rounds), and refinement
 * ticks at several budgets (the longest tick of each in thread CPU time,
 * and the ns per work unit), with the memory of each.
 *
 *   bench_online [NX NZ SCHEME]   (default 50 80 rkl2: the model of vshake-2000-hydro; e.g. 25 40 rkl2)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "bench_util.h"

/* CPU time of this thread: a tick's own cost, without the time the shared
 * machine gives to others while it runs */
static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

enum { NG = 16, NP = 16 };

int main(int argc, char **argv)
{
    read_cpu();
    const int nx = argc > 1 ? atoi(argv[1]) : 50, nz = argc > 2 ? atoi(argv[2]) : 80;
    const int rkl2 = argc > 3 ? strcmp(argv[3], "plain") != 0 : 1;
    /* a table of 16 x 16 settings, smooth values */
    float gam[NG], per[NP];
    for (int g = 0; g < NG; ++g) gam[g] = 1.0f + 0.15f * g;
    for (int p = 0; p < NP; ++p) per[p] = 4.0f + 0.5f * p;
    static gf_env_node nodes[NG * NP];
    for (int k = 0; k < NG * NP; ++k)
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            nodes[k].value[q] = 1.0f + 0.1f * (float)((k * 7 + q) % 13);
            nodes[k].sigma[q] = 0.05f;
        }
    const size_t tb = gf_env_table_bytes(NG, NP);
    void *block = malloc(tb);
    if (gf_env_table_write(block, tb, &(gf_env_table_desc){ .ng = NG, .gamma = gam, .np = NP, .period = per,
            .nodes = nodes, .log_mask = 0x1d9u, .scene_id = 7u }) != GF_OK) return 1;
    gf_env_table t;
    if (gf_env_table_open(&t, block, tb, NULL) != GF_OK) return 1;
    /* queries: 4096 settings, a quarter outside */
    enum { NQ = 4096 };
    static float qg[NQ], qp[NQ];
    unsigned s = 12345u;
    for (int k = 0; k < NQ; ++k) {
        s = s * 1103515245u + 12345u; qg[k] = 0.8f + 2.8f * (float)(s >> 8) / 16777216.0f;
        s = s * 1103515245u + 12345u; qp[k] = 3.5f + 8.5f * (float)(s >> 8) / 16777216.0f;
    }
    /* per setting the best of 20 rounds (the machine's interruptions are not
     * the query's), then the longest of those: the worst case over settings */
    static double best[NQ];
    for (int k = 0; k < NQ; ++k) best[k] = 1e30;
    double best_mean = 1e30, sink = 0.0;
    for (int round = 0; round < 20; ++round) {
        double t0 = now();
        for (int k = 0; k < NQ; ++k) {
            double a = now();
            gf_env_estimate e;
            gf_env_query(&t, qg[k], qp[k], &e);
            sink += e.value[GF_ENV_CYCLES_LR];
            double d = now() - a;
            if (d < best[k]) best[k] = d;
        }
        double mean = (now() - t0) / NQ;
        if (mean < best_mean) best_mean = mean;
    }
    double best_worst = 0.0;
    for (int k = 0; k < NQ; ++k) best_worst = best[k] > best_worst ? best[k] : best_worst;
    bench_figure("online", "query_mean_us", 1e6 * best_mean, "us");
    bench_figure("online", "query_worst_us", 1e6 * best_worst, "us (the slowest of 4096 settings, each its best of 20; clock read included)");
    bench_figure("online", "table_bytes", (double)tb, "B (16 x 16 settings)");
    /* refinement of the vshake-2000-hydro model at its calibration */
    gf_hydro_config m = gf_hydro_config_defaults();
    m.nx = nx; m.nz = nz; m.width = 50.0; m.height = 80.0;
    m.drive = GF_SCENE_DRIVE_VERTICAL; m.phase = -0.5 * 3.14159265358979323846; m.walls_in_lab = 1;
    m.eta_max = 1e4; m.cfl = 0.5; m.viscous_scheme = rkl2 ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
    for (int w = 0; w < 4; ++w) m.wall[w] = GF_HYDRO_NAVIER;
    gf_refine_config c = gf_refine_config_defaults(&m);
    c.fill_height = 39.8f; c.fill_phi = 0.8f; c.settle_periods = 1; c.frames = 20; c.tracers = 4000;
    c.max_periods = 20; c.steps_per_period = 100;
    gf_env_estimate e;
    memset(&e, 0, sizeof e);
    e.gamma = 2.0f; e.period = 7.0f; e.inside = 1;
    e.value[GF_ENV_P0] = 1.01957f; e.value[GF_ENV_RHO_C] = 0.847511f; e.value[GF_ENV_C] = 0.141786f;
    e.value[GF_ENV_ETA0] = 2.81373f; e.value[GF_ENV_SLIP] = 2.75512f; e.value[GF_ENV_DIFF] = 0.01f;
    const size_t rb = gf_refine_bytes(&c);
    void *buf = malloc(rb);
    char pre[64];
    snprintf(pre, sizeof pre, "online.refine_%dx%d_%s", nx, nz, rkl2 ? "rkl2" : "plain");
    bench_figure(pre, "bytes", (double)rb, "B");
    {
        gf_refiner *r;
        gf_refine_status st;
        if (gf_refine_init(&r, &c, &e, buf, rb) != GF_OK) return 1;
        (void)gf_refine_tick(r, 0, &st);
        bench_figure(pre, "min_budget", (double)st.min_budget, "units (the largest piece: no tick stalls)");
    }
    enum { CAP = 1 << 22 };
    double *tick_s = malloc(sizeof(double) * CAP);
    if (!tick_s) return 1;
    const long budgets[4] = { 10000, 40000, 200000, 1000000 };
    for (int b = 0; b < 4; ++b) {
        gf_refiner *r;
        if (gf_refine_init(&r, &c, &e, buf, rb) != GF_OK) return 1;
        gf_refine_status st;
        memset(&st, 0, sizeof st);
        gf_status rc;
        double worst_d = 0.0;
        double longest[GF_REFINE_DONE + 1] = { 0 }, spent = 0.0, ph_s[GF_REFINE_DONE + 1] = { 0 };
        long ph_units[GF_REFINE_DONE + 1] = { 0 };
        long ticks = 0, units = 0, stalled = 0, at_longest = 0;
        /* the model's part of the refinement and a few mixing periods */
        do {
            const gf_refine_phase before = ticks ? st.phase : GF_REFINE_SETTLE;
            double a = cpu_now();
            rc = gf_refine_tick(r, budgets[b], &st);
            double d = cpu_now() - a;
            /* a tick that built the mixer counts as the build's */
            const int ph = before <= GF_REFINE_BUILD && st.phase >= GF_REFINE_MIX ? GF_REFINE_BUILD : (int)st.phase;
            if (d > longest[ph]) longest[ph] = d;
            if (d >= longest[ph] && d >= worst_d) { worst_d = d; at_longest = ticks; }
            if (ticks < CAP) tick_s[ticks] = d;
            ph_s[ph] += d;
            ph_units[ph] += st.work_tick;
            spent += d;
            units += st.work_tick;
            ticks++;
            if (st.work_tick == 0) stalled++;
        } while (rc == GF_ERR_BUDGET && stalled < 3 && st.periods_mixed < 5 && ticks < 20000000);
        char name[96];
        double worst = 0.0;
        for (int ph = 0; ph <= GF_REFINE_DONE; ++ph) worst = longest[ph] > worst ? longest[ph] : worst;
        snprintf(name, sizeof name, "budget_%ld.longest_tick_ms", budgets[b]);
        bench_figure(pre, name, 1e3 * worst, "ms");
        {
            /* the machine is shared: the longest tick but one in a thousand */
            long n = ticks < CAP ? ticks : CAP;
            qsort(tick_s, (size_t)n, sizeof *tick_s, cmp_double);
            snprintf(name, sizeof name, "budget_%ld.p999_tick_ms", budgets[b]);
            bench_figure(pre, name, n ? 1e3 * tick_s[(long)(0.999 * (double)(n - 1))] : 0.0,
                         "ms (99.9th percentile of the ticks)");
            snprintf(name, sizeof name, "budget_%ld.longest_tick_index", budgets[b]);
            bench_figure(pre, name, (double)at_longest, "(tick number of the longest)");
        }
        snprintf(name, sizeof name, "budget_%ld.longest_model_tick_ms", budgets[b]);
        bench_figure(pre, name, 1e3 * (longest[GF_REFINE_SETTLE] > longest[GF_REFINE_RECORD] ? longest[GF_REFINE_SETTLE] : longest[GF_REFINE_RECORD]), "ms");
        snprintf(name, sizeof name, "budget_%ld.longest_mix_tick_ms", budgets[b]);
        bench_figure(pre, name, 1e3 * longest[GF_REFINE_MIX], "ms");
        snprintf(name, sizeof name, "budget_%ld.build_tick_ms", budgets[b]);
        bench_figure(pre, name, 1e3 * longest[GF_REFINE_BUILD], "ms (0: the build needs more than the budget)");
        snprintf(name, sizeof name, "budget_%ld.ticks_to_5_periods", budgets[b]);
        bench_figure(pre, name, (double)ticks, stalled >= 3 ? "ticks (stalled: the budget is below a piece)" : "ticks");
        snprintf(name, sizeof name, "budget_%ld.ns_per_unit", budgets[b]);
        bench_figure(pre, name, 1e9 * spent / (double)(units > 0 ? units : 1), "ns");
        static const char *const phn[] = { "settle", "record", "build", "mix" };
        for (int ph = 0; ph < 4; ++ph) {
            if (!ph_units[ph]) continue;
            snprintf(name, sizeof name, "budget_%ld.ns_per_unit_%s", budgets[b], phn[ph]);
            bench_figure(pre, name, 1e9 * ph_s[ph] / (double)ph_units[ph], "ns");
        }
    }
    free(tick_s);
    free(buf);
    free(block);
    return sink == 12345.0;
}
