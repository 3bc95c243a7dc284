/* What every benchmark of bench/ shares: a monotonic clock, the CPU's name,
 * and figures printed one a line as
 *   PREFIX.FIGURE VALUE UNIT  cpu="..." simd=LEVEL */
#ifndef GF_BENCH_UTIL_H
#define GF_BENCH_UTIL_H
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "granflow/core.h"

static inline double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char cpu[128] = "unknown";

static inline void read_cpu(void)
{
    FILE *fp = fopen("/proc/cpuinfo", "r");
    char line[512];
    if (!fp) return;
    while (fgets(line, sizeof line, fp))
        if (!strncmp(line, "model name", 10)) {
            char *c = strchr(line, ':');
            if (c) snprintf(cpu, sizeof cpu, "%s", c + 2);
            cpu[strcspn(cpu, "\n")] = '\0';
            break;
        }
    fclose(fp);
}

static inline void bench_figure(const char *prefix, const char *name, double v, const char *unit)
{
    printf("%s.%s %.4g %s cpu=\"%s\" simd=%s\n", prefix, name, v, unit, cpu, gf_simd_level());
    fflush(stdout);
}
#endif
