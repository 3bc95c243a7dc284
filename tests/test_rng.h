/* A seeded generator the tests own (xorshift64* with Box-Muller), so their
 * noise is the same on every machine, and a relative comparison. */
#ifndef GF_TEST_RNG_H
#define GF_TEST_RNG_H
#include <math.h>
#include <stdint.h>

typedef struct trng { uint64_t s; } trng;

static inline double tr_unif(trng *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return ((double)((r->s * 0x2545F4914F6CDD1Dull) >> 11) + 0.5) / 9007199254740992.0;
}

static inline double tr_gauss(trng *r)
{
    return sqrt(-2.0 * log(tr_unif(r))) * cos(2.0 * 3.14159265358979323846 * tr_unif(r));
}

static inline int close_rel(double a, double b, double tol) { return fabs(a - b) <= tol * fabs(b); }
#endif
