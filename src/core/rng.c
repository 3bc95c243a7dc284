#include <math.h>
#include "rng.h"

double gf_rng_normal(gf_rng *r)
{
    double u1 = gf_rng_uniform(r);
    double u2 = gf_rng_uniform(r);
    if (u1 < 1e-300) u1 = 1e-300;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}
