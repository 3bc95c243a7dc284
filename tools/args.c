#include "args.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int int_arg(const char *cmd, const char *opt, const char *v, long lo, long hi, long *out)
{
    char *end;
    long t = strtol(v, &end, 10);
    if (*v == '\0' || *end || t < lo || t > hi) {
        fprintf(stderr, "granflow %s: %s '%s'; accepted: an integer in %ld .. %ld\n", cmd, opt, v, lo, hi);
        return -1;
    }
    *out = t;
    return 0;
}

int num_arg(const char *cmd, const char *opt, const char *v, double lo, double hi, double *out)
{
    char *end;
    double t = strtod(v, &end);
    if (*v == '\0' || *end || !isfinite(t) || t < lo || t > hi) {
        fprintf(stderr, "granflow %s: %s '%s'; accepted: a number in %g .. %g\n", cmd, opt, v, lo, hi);
        return -1;
    }
    *out = t;
    return 0;
}
