/*
 * Finiteness of float arrays, tested on the exponent bits (all ones: an
 * infinity or a NaN), in loops the compiler vectorises.
 */
#ifndef GF_FINITE_H
#define GF_FINITE_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* Copies n floats; 1 when every one is finite. */
static inline int gf_copy_finite(float *dst, const float *src, size_t n)
{
    uint32_t bad = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t u;
        memcpy(&u, &src[i], sizeof u);
        bad |= (u & 0x7f800000u) == 0x7f800000u;
        dst[i] = src[i];
    }
    return !bad;
}

/* 1 when every one of n floats is finite. */
static inline int gf_all_finite(const float *a, size_t n)
{
    uint32_t bad = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t u;
        memcpy(&u, &a[i], sizeof u);
        bad |= (u & 0x7f800000u) == 0x7f800000u;
    }
    return !bad;
}
#endif
