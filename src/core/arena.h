/*
 * Bump placement of arrays in a caller's buffer.
 *
 * The same layout code runs twice: once with base == NULL to count the bytes
 * (the plan query), once with the caller's buffer to place. Every block is
 * aligned to GF_ALIGN bytes. Nothing is ever freed or grown.
 */
#ifndef GF_ARENA_H
#define GF_ARENA_H

#include <stddef.h>
#include <stdint.h>
#include "granflow/core.h"

typedef struct gf_arena {
    unsigned char *base;  /* NULL while planning */
    size_t size;          /* capacity (ignored while planning) */
    size_t used;          /* bytes consumed, including alignment */
    int overflow;         /* set when a placement did not fit */
} gf_arena;

static inline gf_arena gf_arena_plan(void)
{
    gf_arena a = { NULL, 0, 0, 0 };
    return a;
}

static inline gf_arena gf_arena_make(void *buf, size_t size)
{
    /* offsets are aligned relative to base, so base itself is aligned first */
    uintptr_t p = (uintptr_t)buf;
    size_t pad = (size_t)((GF_ALIGN - (p % GF_ALIGN)) % GF_ALIGN);
    gf_arena a = { (unsigned char *)buf + pad, size > pad ? size - pad : 0, 0, pad > size };
    return a;
}

/* Reserves n bytes aligned to GF_ALIGN; NULL while planning or on overflow. */
static inline void *gf_arena_take(gf_arena *a, size_t n)
{
    size_t start = (a->used + (GF_ALIGN - 1)) & ~(size_t)(GF_ALIGN - 1);
    size_t end = start + n;
    if (end < start) { a->overflow = 1; return NULL; }
    a->used = end;
    if (!a->base) return NULL;
    if (end > a->size) { a->overflow = 1; return NULL; }
    return a->base + start;
}

/* Bytes a caller must provide for what was planned: the blocks plus the
 * slack that aligning an arbitrary base may cost. */
static inline size_t gf_arena_bytes(const gf_arena *a) { return a->used + GF_ALIGN - 1; }

#define GF_TAKE(a, type, count) ((type *)gf_arena_take((a), sizeof(type) * (size_t)(count)))

#endif
