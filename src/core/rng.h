/*
 * Random numbers: a deterministic 64-bit generator.
 * splitmix64 expands the scene seed into the state of xoshiro256**, which
 * then draws every number of a run. The state is a plain struct the caller
 * owns (no globals), so it checkpoints as bytes.
 */
#ifndef GF_RNG_H
#define GF_RNG_H

#include <stdint.h>

typedef struct gf_rng { uint64_t s[4]; } gf_rng;

static inline uint64_t gf_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static inline gf_rng gf_rng_seed(uint64_t seed)
{
    gf_rng r;
    for (int i = 0; i < 4; ++i) r.s[i] = gf_splitmix64(&seed);
    return r;
}

static inline uint64_t gf_rotl64(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static inline uint64_t gf_rng_next(gf_rng *r)
{
    uint64_t *s = r->s;
    uint64_t out = gf_rotl64(s[1] * 5, 7) * 9;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3];
    s[2] ^= t; s[3] = gf_rotl64(s[3], 45);
    return out;
}

/* Uniform double in [0, 1) with 53 random bits. */
static inline double gf_rng_uniform(gf_rng *r)
{
    return (double)(gf_rng_next(r) >> 11) * 0x1.0p-53;
}

/* Standard normal draw (Box-Muller, one value per two uniforms). */
double gf_rng_normal(gf_rng *r);

#endif
