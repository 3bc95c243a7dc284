/*
 * A stand-in C library for the self-check's tolerances (tools/cross.sh
 * tolerances): preloaded (LD_PRELOAD, glibc), it wraps every transcendental
 * function the library calls and moves one result in four by an ulp, up or
 * down, chosen by a hash of the argument and of GF_ULP_SEED. That is what
 * another C library may do (its functions are within an ulp, as glibc's,
 * but not the same ulp), only far more often. Exact operations (sqrt,
 * floor, ceil, fmod, fmin, fmax, nextafter, lround) are left alone: IEEE
 * fixes their results on every target.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t seed(void)
{
    static uint64_t s;
    if (!s) {
        const char *e = getenv("GF_ULP_SEED");
        s = 0x9e3779b97f4a7c15ull * (uint64_t)(e ? strtoul(e, NULL, 10) + 1 : 1);
    }
    return s;
}

/* 0: keep, 1: one ulp up, -1: one ulp down */
static int move(uint64_t bits)
{
    uint64_t b = bits ^ seed();
    b ^= b >> 31;
    b *= 0xbf58476d1ce4e5b9ull;
    b ^= b >> 29;
    b *= 0x94d049bb133111ebull;
    b ^= b >> 32;
    if ((b & 3) != 0) return 0;
    return (b & 4) ? 1 : -1;
}

static void *real(const char *name)
{
    void *f = dlsym(RTLD_NEXT, name);
    if (!f) abort();
    return f;
}

#define WRAP_F(name)                                                                       \
    float name(float x)                                                                    \
    {                                                                                      \
        static float (*f)(float);                                                          \
        if (!f) f = (float (*)(float))real(#name);                                         \
        float r = f(x);                                                                    \
        uint32_t b;                                                                        \
        memcpy(&b, &x, sizeof b);                                                          \
        int m = move(b);                                                                   \
        return m && isfinite(r) ? nextafterf(r, m > 0 ? INFINITY : -INFINITY) : r;         \
    }

#define WRAP_D(name)                                                                       \
    double name(double x)                                                                  \
    {                                                                                      \
        static double (*f)(double);                                                        \
        if (!f) f = (double (*)(double))real(#name);                                       \
        double r = f(x);                                                                   \
        uint64_t b;                                                                        \
        memcpy(&b, &x, sizeof b);                                                          \
        int m = move(b);                                                                   \
        return m && isfinite(r) ? nextafter(r, m > 0 ? INFINITY : -INFINITY) : r;          \
    }

WRAP_F(expf)
WRAP_F(logf)
WRAP_F(sinf)
WRAP_F(cosf)
WRAP_D(exp)
WRAP_D(log)
WRAP_D(log1p)
WRAP_D(expm1)
WRAP_D(sin)
WRAP_D(cos)
WRAP_D(asin)
WRAP_D(sinh)
WRAP_D(cosh)
WRAP_D(tanh)

double pow(double x, double y)
{
    static double (*f)(double, double);
    if (!f) f = (double (*)(double, double))real("pow");
    double r = f(x, y);
    uint64_t b, c;
    memcpy(&b, &x, sizeof b);
    memcpy(&c, &y, sizeof c);
    int m = move(b ^ (c * 0xff51afd7ed558ccdull));
    return m && isfinite(r) ? nextafter(r, m > 0 ? INFINITY : -INFINITY) : r;
}
