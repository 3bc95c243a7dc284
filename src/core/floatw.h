/*
 * Wide-float layer: one set of inline operations over GF_W float lanes.
 *
 * Kernels are written once against these operations. The body is chosen at
 * compile time by GF_SIMD_AVX512, GF_SIMD_AVX2 or neither (portable scalar,
 * a struct of GF_W floats that any C11 compiler builds, ARM included).
 * Every operation is an IEEE single-precision operation correctly rounded in
 * all bodies (add, sub, mul, div, sqrt, compare, select), with no fused
 * multiply-add and no approximate reciprocal, so every body gives the same
 * bits lane by lane.
 */
#ifndef GF_FLOATW_H
#define GF_FLOATW_H

#include <stdint.h>
#include <math.h>

/* A kernel body written once with flags for what the instance keeps
 * (GF_VARIANT in front of it). On the SIMD bodies it is forced inline, so
 * each call with constant flags is a variant without the branches it does
 * not take. On the portable body (firmware, where code size counts more)
 * it stays one function that tests its flags: the same operations in the
 * same order, so the same bits, at a fraction of the code. */
#if defined(__GNUC__) && (defined(GF_SIMD_AVX512) || defined(GF_SIMD_AVX2))
#define GF_VARIANT static inline __attribute__((always_inline))
#elif defined(__GNUC__) && !defined(__clang__)
#define GF_VARIANT static __attribute__((noinline, noclone))
#elif defined(__GNUC__)
#define GF_VARIANT static __attribute__((noinline))
#else
#define GF_VARIANT static
#endif

#if defined(GF_SIMD_AVX512)
#include <immintrin.h>
#define GF_W 16
typedef __m512 gf_floatw;
typedef __mmask16 gf_maskw;
static inline gf_floatw gf_setw(float a) { return _mm512_set1_ps(a); }
static inline gf_floatw gf_loadw(const float *p) { return _mm512_load_ps(p); }
static inline void gf_storew(float *p, gf_floatw a) { _mm512_store_ps(p, a); }
static inline gf_floatw gf_gatherw(const float *base, const int32_t *idx)
{
    return _mm512_i32gather_ps(_mm512_load_si512((const void *)idx), base, 4);
}
static inline gf_floatw gf_addw(gf_floatw a, gf_floatw b) { return _mm512_add_ps(a, b); }
static inline gf_floatw gf_subw(gf_floatw a, gf_floatw b) { return _mm512_sub_ps(a, b); }
static inline gf_floatw gf_mulw(gf_floatw a, gf_floatw b) { return _mm512_mul_ps(a, b); }
static inline gf_floatw gf_divw(gf_floatw a, gf_floatw b) { return _mm512_div_ps(a, b); }
static inline gf_floatw gf_sqrtw(gf_floatw a) { return _mm512_sqrt_ps(a); }
static inline gf_floatw gf_absw(gf_floatw a) { return _mm512_abs_ps(a); }
static inline gf_floatw gf_maxw(gf_floatw a, gf_floatw b) { return _mm512_max_ps(a, b); }
static inline gf_floatw gf_minw(gf_floatw a, gf_floatw b) { return _mm512_min_ps(a, b); }
static inline gf_maskw gf_ltw(gf_floatw a, gf_floatw b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
static inline gf_maskw gf_gtw(gf_floatw a, gf_floatw b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
static inline gf_maskw gf_new(gf_floatw a, gf_floatw b) { return _mm512_cmp_ps_mask(a, b, _CMP_NEQ_UQ); }
static inline gf_maskw gf_andm(gf_maskw a, gf_maskw b) { return (gf_maskw)(a & b); }
static inline gf_maskw gf_andnotm(gf_maskw a, gf_maskw b) { return (gf_maskw)(~a & b); }
/* a where m, else b */
static inline gf_floatw gf_selectw(gf_maskw m, gf_floatw a, gf_floatw b) { return _mm512_mask_blend_ps(m, b, a); }
static inline int gf_anym(gf_maskw m) { return m != 0; }
static inline int gf_countm(gf_maskw m) { return __builtin_popcount((unsigned)m); }
static inline int gf_finitew(gf_floatw a)
{
    /* x - x is 0 for finite x and NaN otherwise */
    gf_floatw z = _mm512_sub_ps(a, a);
    return _mm512_cmp_ps_mask(z, z, _CMP_UNORD_Q) == 0;
}
/* Gathers from a window: indices idx[l] all within [lo, lo + 2 GF_W), lo a
 * multiple of GF_W, read as two aligned loads and one permutation (on the
 * cores measured a gather costs several times as much). The values are
 * those of gf_gatherw: only how they are fetched differs. */
#define GF_NEAR 1
typedef __m512i gf_intw;
/* rel = idx - lo; whether every rel lies in [0, 2 GF_W) */
static inline int gf_near2(const int32_t *idx, int32_t lo, gf_intw *rel)
{
    *rel = _mm512_sub_epi32(_mm512_load_si512((const void *)idx), _mm512_set1_epi32(lo));
    return _mm512_test_epi32_mask(*rel, _mm512_set1_epi32(~(2 * GF_W - 1))) == 0;
}
static inline gf_floatw gf_near2w(const float *base, int32_t lo, gf_intw rel)
{
    return _mm512_permutex2var_ps(_mm512_load_ps(base + lo), rel, _mm512_load_ps(base + lo + GF_W));
}
/* A window of 4 GF_W values from base (aligned), loaded once, read at
 * rel[l] in [0, 4 GF_W) many times: two permutations and a blend a read.
 * A lane whose rel lies outside reads some value of the window. */
typedef struct { __m512 a, b, c, e; } gf_win4w;
/* the first n (1 .. 4) vectors loaded: nothing is read past them */
static inline gf_win4w gf_win4(const float *base, int n)
{
    const __m512 a = _mm512_load_ps(base);
    gf_win4w w = { a, n > 1 ? _mm512_load_ps(base + GF_W) : a, n > 2 ? _mm512_load_ps(base + 2 * GF_W) : a,
                   n > 3 ? _mm512_load_ps(base + 3 * GF_W) : a };
    return w;
}
static inline gf_floatw gf_win4_at(const gf_win4w *w, gf_intw rel)
{
    const __m512 lo = _mm512_permutex2var_ps(w->a, rel, w->b), hi = _mm512_permutex2var_ps(w->c, rel, w->e);
    return _mm512_mask_blend_ps(_mm512_test_epi32_mask(rel, _mm512_set1_epi32(2 * GF_W)), lo, hi);
}
static inline gf_intw gf_loadiw(const int32_t *p) { return _mm512_load_si512((const void *)p); }
static inline gf_intw gf_inciw(gf_intw a) { return _mm512_add_epi32(a, _mm512_set1_epi32(1)); }
/* Four values side by side (aos[4 k .. 4 k + 3]) of GF_W slots idx: one
 * 16-byte load a slot, then a transposition in registers, instead of four
 * gathers; and the store of GF_W slots' four values from base on. */
static inline void gf_aos4_load(const float *aos, const int32_t *idx, gf_floatw *a, gf_floatw *b, gf_floatw *c,
                                gf_floatw *e)
{
    __m512 z[4];
    for (int g = 0; g < 4; ++g) {
        __m512 t = _mm512_castps128_ps512(_mm_load_ps(aos + 4 * (size_t)idx[g]));
        t = _mm512_insertf32x4(t, _mm_load_ps(aos + 4 * (size_t)idx[g + 4]), 1);
        t = _mm512_insertf32x4(t, _mm_load_ps(aos + 4 * (size_t)idx[g + 8]), 2);
        z[g] = _mm512_insertf32x4(t, _mm_load_ps(aos + 4 * (size_t)idx[g + 12]), 3);
    }
    /* 128-bit lane m of z[g] holds slot 4 m + g */
    const __m512 t0 = _mm512_unpacklo_ps(z[0], z[1]), t1 = _mm512_unpackhi_ps(z[0], z[1]);
    const __m512 t2 = _mm512_unpacklo_ps(z[2], z[3]), t3 = _mm512_unpackhi_ps(z[2], z[3]);
    *a = _mm512_shuffle_ps(t0, t2, 0x44);
    *b = _mm512_shuffle_ps(t0, t2, 0xEE);
    *c = _mm512_shuffle_ps(t1, t3, 0x44);
    *e = _mm512_shuffle_ps(t1, t3, 0xEE);
}
static inline void gf_aos4_store(float *aos, gf_floatw a, gf_floatw b, gf_floatw c, gf_floatw e)
{
    const __m512 t0 = _mm512_unpacklo_ps(a, b), t1 = _mm512_unpackhi_ps(a, b);
    const __m512 t2 = _mm512_unpacklo_ps(c, e), t3 = _mm512_unpackhi_ps(c, e);
    /* 128-bit lane m of q[g] holds slot 4 m + g */
    const __m512 q0 = _mm512_shuffle_ps(t0, t2, 0x44), q1 = _mm512_shuffle_ps(t0, t2, 0xEE);
    const __m512 q2 = _mm512_shuffle_ps(t1, t3, 0x44), q3 = _mm512_shuffle_ps(t1, t3, 0xEE);
    const __m512 r0 = _mm512_shuffle_f32x4(q0, q1, 0x44), r1 = _mm512_shuffle_f32x4(q2, q3, 0x44);
    const __m512 r2 = _mm512_shuffle_f32x4(q0, q1, 0xEE), r3 = _mm512_shuffle_f32x4(q2, q3, 0xEE);
    _mm512_store_ps(aos, _mm512_shuffle_f32x4(r0, r1, 0x88));
    _mm512_store_ps(aos + 16, _mm512_shuffle_f32x4(r0, r1, 0xDD));
    _mm512_store_ps(aos + 32, _mm512_shuffle_f32x4(r2, r3, 0x88));
    _mm512_store_ps(aos + 48, _mm512_shuffle_f32x4(r2, r3, 0xDD));
}
#define GF_SIMD_NAME "avx512"

#elif defined(GF_SIMD_AVX2)
#include <immintrin.h>
#define GF_W 8
typedef __m256 gf_floatw;
typedef __m256 gf_maskw;
static inline gf_floatw gf_setw(float a) { return _mm256_set1_ps(a); }
static inline gf_floatw gf_loadw(const float *p) { return _mm256_load_ps(p); }
static inline void gf_storew(float *p, gf_floatw a) { _mm256_store_ps(p, a); }
static inline gf_floatw gf_gatherw(const float *base, const int32_t *idx)
{
    return _mm256_i32gather_ps(base, _mm256_load_si256((const __m256i *)idx), 4);
}
static inline gf_floatw gf_addw(gf_floatw a, gf_floatw b) { return _mm256_add_ps(a, b); }
static inline gf_floatw gf_subw(gf_floatw a, gf_floatw b) { return _mm256_sub_ps(a, b); }
static inline gf_floatw gf_mulw(gf_floatw a, gf_floatw b) { return _mm256_mul_ps(a, b); }
static inline gf_floatw gf_divw(gf_floatw a, gf_floatw b) { return _mm256_div_ps(a, b); }
static inline gf_floatw gf_sqrtw(gf_floatw a) { return _mm256_sqrt_ps(a); }
static inline gf_floatw gf_absw(gf_floatw a)
{
    return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a);
}
static inline gf_floatw gf_maxw(gf_floatw a, gf_floatw b) { return _mm256_max_ps(a, b); }
static inline gf_floatw gf_minw(gf_floatw a, gf_floatw b) { return _mm256_min_ps(a, b); }
static inline gf_maskw gf_ltw(gf_floatw a, gf_floatw b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
static inline gf_maskw gf_gtw(gf_floatw a, gf_floatw b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
static inline gf_maskw gf_new(gf_floatw a, gf_floatw b) { return _mm256_cmp_ps(a, b, _CMP_NEQ_UQ); }
static inline gf_maskw gf_andm(gf_maskw a, gf_maskw b) { return _mm256_and_ps(a, b); }
static inline gf_maskw gf_andnotm(gf_maskw a, gf_maskw b) { return _mm256_andnot_ps(a, b); }
static inline gf_floatw gf_selectw(gf_maskw m, gf_floatw a, gf_floatw b) { return _mm256_blendv_ps(b, a, m); }
static inline int gf_anym(gf_maskw m) { return _mm256_movemask_ps(m) != 0; }
static inline int gf_countm(gf_maskw m) { return __builtin_popcount((unsigned)_mm256_movemask_ps(m)); }
static inline int gf_finitew(gf_floatw a)
{
    gf_floatw z = _mm256_sub_ps(a, a);
    return _mm256_movemask_ps(_mm256_cmp_ps(z, z, _CMP_UNORD_Q)) == 0;
}
#define GF_NEAR 1
typedef __m256i gf_intw;
static inline int gf_near2(const int32_t *idx, int32_t lo, gf_intw *rel)
{
    *rel = _mm256_sub_epi32(_mm256_load_si256((const __m256i *)idx), _mm256_set1_epi32(lo));
    return _mm256_testz_si256(*rel, _mm256_set1_epi32(~(2 * GF_W - 1)));
}
static inline gf_floatw gf_near2w(const float *base, int32_t lo, gf_intw rel)
{
    /* each half permuted by the low 3 bits of rel, bit 3 picks the half */
    const __m256 a = _mm256_permutevar8x32_ps(_mm256_load_ps(base + lo), rel);
    const __m256 b = _mm256_permutevar8x32_ps(_mm256_load_ps(base + lo + GF_W), rel);
    return _mm256_blendv_ps(a, b, _mm256_castsi256_ps(_mm256_slli_epi32(rel, 28)));
}
typedef struct { __m256 a, b, c, e; } gf_win4w;
static inline gf_win4w gf_win4(const float *base, int n)
{
    const __m256 a = _mm256_load_ps(base);
    gf_win4w w = { a, n > 1 ? _mm256_load_ps(base + GF_W) : a, n > 2 ? _mm256_load_ps(base + 2 * GF_W) : a,
                   n > 3 ? _mm256_load_ps(base + 3 * GF_W) : a };
    return w;
}
static inline gf_floatw gf_win4_at(const gf_win4w *w, gf_intw rel)
{
    /* the low 3 bits of rel within each part, bit 3 picks within a half, bit 4 the half */
    const __m256 b3 = _mm256_castsi256_ps(_mm256_slli_epi32(rel, 28)), b4 = _mm256_castsi256_ps(_mm256_slli_epi32(rel, 27));
    const __m256 lo = _mm256_blendv_ps(_mm256_permutevar8x32_ps(w->a, rel), _mm256_permutevar8x32_ps(w->b, rel), b3);
    const __m256 hi = _mm256_blendv_ps(_mm256_permutevar8x32_ps(w->c, rel), _mm256_permutevar8x32_ps(w->e, rel), b3);
    return _mm256_blendv_ps(lo, hi, b4);
}
static inline gf_intw gf_loadiw(const int32_t *p) { return _mm256_load_si256((const __m256i *)p); }
static inline gf_intw gf_inciw(gf_intw a) { return _mm256_add_epi32(a, _mm256_set1_epi32(1)); }
static inline void gf_aos4_load(const float *aos, const int32_t *idx, gf_floatw *a, gf_floatw *b, gf_floatw *c,
                                gf_floatw *e)
{
    __m256 z[4];
    for (int g = 0; g < 4; ++g)
        z[g] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(aos + 4 * (size_t)idx[g])),
                                    _mm_load_ps(aos + 4 * (size_t)idx[g + 4]), 1);
    const __m256 t0 = _mm256_unpacklo_ps(z[0], z[1]), t1 = _mm256_unpackhi_ps(z[0], z[1]);
    const __m256 t2 = _mm256_unpacklo_ps(z[2], z[3]), t3 = _mm256_unpackhi_ps(z[2], z[3]);
    *a = _mm256_shuffle_ps(t0, t2, 0x44);
    *b = _mm256_shuffle_ps(t0, t2, 0xEE);
    *c = _mm256_shuffle_ps(t1, t3, 0x44);
    *e = _mm256_shuffle_ps(t1, t3, 0xEE);
}
static inline void gf_aos4_store(float *aos, gf_floatw a, gf_floatw b, gf_floatw c, gf_floatw e)
{
    const __m256 t0 = _mm256_unpacklo_ps(a, b), t1 = _mm256_unpackhi_ps(a, b);
    const __m256 t2 = _mm256_unpacklo_ps(c, e), t3 = _mm256_unpackhi_ps(c, e);
    const __m256 q0 = _mm256_shuffle_ps(t0, t2, 0x44), q1 = _mm256_shuffle_ps(t0, t2, 0xEE);
    const __m256 q2 = _mm256_shuffle_ps(t1, t3, 0x44), q3 = _mm256_shuffle_ps(t1, t3, 0xEE);
    _mm256_store_ps(aos, _mm256_permute2f128_ps(q0, q1, 0x20));
    _mm256_store_ps(aos + 8, _mm256_permute2f128_ps(q2, q3, 0x20));
    _mm256_store_ps(aos + 16, _mm256_permute2f128_ps(q0, q1, 0x31));
    _mm256_store_ps(aos + 24, _mm256_permute2f128_ps(q2, q3, 0x31));
}
#define GF_SIMD_NAME "avx2"

#else
/* Portable body: GF_W scalar lanes. Same lane width as AVX2 so that padding
 * and loop structure are identical on every target. */
#define GF_W 8
typedef struct { float v[GF_W]; } gf_floatw;
typedef struct { int v[GF_W]; } gf_maskw;
#define GF_LANES(expr) do { for (int l_ = 0; l_ < GF_W; ++l_) { expr; } } while (0)
static inline gf_floatw gf_setw(float a) { gf_floatw r; GF_LANES(r.v[l_] = a); return r; }
static inline gf_floatw gf_loadw(const float *p) { gf_floatw r; GF_LANES(r.v[l_] = p[l_]); return r; }
static inline void gf_storew(float *p, gf_floatw a) { GF_LANES(p[l_] = a.v[l_]); }
static inline gf_floatw gf_gatherw(const float *base, const int32_t *idx)
{
    gf_floatw r; GF_LANES(r.v[l_] = base[idx[l_]]); return r;
}
static inline gf_floatw gf_addw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] + b.v[l_]); return a; }
static inline gf_floatw gf_subw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] - b.v[l_]); return a; }
static inline gf_floatw gf_mulw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] * b.v[l_]); return a; }
static inline gf_floatw gf_divw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] / b.v[l_]); return a; }
static inline gf_floatw gf_sqrtw(gf_floatw a) { GF_LANES(a.v[l_] = sqrtf(a.v[l_])); return a; }
static inline gf_floatw gf_absw(gf_floatw a) { GF_LANES(a.v[l_] = fabsf(a.v[l_])); return a; }
/* max/min return b when a lane compares false, as the x86 instructions do */
static inline gf_floatw gf_maxw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] > b.v[l_] ? a.v[l_] : b.v[l_]); return a; }
static inline gf_floatw gf_minw(gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = a.v[l_] < b.v[l_] ? a.v[l_] : b.v[l_]); return a; }
static inline gf_maskw gf_ltw(gf_floatw a, gf_floatw b) { gf_maskw m; GF_LANES(m.v[l_] = a.v[l_] < b.v[l_]); return m; }
static inline gf_maskw gf_gtw(gf_floatw a, gf_floatw b) { gf_maskw m; GF_LANES(m.v[l_] = a.v[l_] > b.v[l_]); return m; }
static inline gf_maskw gf_new(gf_floatw a, gf_floatw b) { gf_maskw m; GF_LANES(m.v[l_] = !(a.v[l_] == b.v[l_])); return m; }
static inline gf_maskw gf_andm(gf_maskw a, gf_maskw b) { GF_LANES(a.v[l_] = a.v[l_] & b.v[l_]); return a; }
static inline gf_maskw gf_andnotm(gf_maskw a, gf_maskw b) { GF_LANES(a.v[l_] = (!a.v[l_]) && b.v[l_]); return a; }
static inline gf_floatw gf_selectw(gf_maskw m, gf_floatw a, gf_floatw b) { GF_LANES(a.v[l_] = m.v[l_] ? a.v[l_] : b.v[l_]); return a; }
static inline int gf_anym(gf_maskw m) { int any = 0; GF_LANES(any |= m.v[l_]); return any; }
static inline int gf_countm(gf_maskw m) { int n = 0; GF_LANES(n += m.v[l_] != 0); return n; }
static inline int gf_finitew(gf_floatw a) { int ok = 1; GF_LANES(ok &= isfinite(a.v[l_]) != 0); return ok; }
/* no window gathers: the kernels fold them away and gather as they always did */
#define GF_NEAR 0
typedef struct { int32_t v[GF_W]; } gf_intw;
static inline int gf_near2(const int32_t *idx, int32_t lo, gf_intw *rel)
{
    (void)idx; (void)lo; (void)rel;
    return 0;
}
static inline gf_floatw gf_near2w(const float *base, int32_t lo, gf_intw rel)
{
    gf_floatw r; GF_LANES(r.v[l_] = base[lo + rel.v[l_]]); return r;
}
typedef struct { const float *p; int n; } gf_win4w;
static inline gf_win4w gf_win4(const float *base, int n) { gf_win4w w = { base, n }; return w; }
static inline gf_floatw gf_win4_at(const gf_win4w *w, gf_intw rel)
{
    gf_floatw r; GF_LANES(r.v[l_] = w->p[(rel.v[l_] & (4 * GF_W - 1)) % (w->n * GF_W)]); return r;
}
static inline gf_intw gf_loadiw(const int32_t *p) { gf_intw r; GF_LANES(r.v[l_] = p[l_]); return r; }
static inline gf_intw gf_inciw(gf_intw a) { GF_LANES(a.v[l_] += 1); return a; }
static inline void gf_aos4_load(const float *aos, const int32_t *idx, gf_floatw *a, gf_floatw *b, gf_floatw *c,
                                gf_floatw *e)
{
    GF_LANES(a->v[l_] = aos[4 * idx[l_]]; b->v[l_] = aos[4 * idx[l_] + 1]; c->v[l_] = aos[4 * idx[l_] + 2];
             e->v[l_] = aos[4 * idx[l_] + 3]);
}
static inline void gf_aos4_store(float *aos, gf_floatw a, gf_floatw b, gf_floatw c, gf_floatw e)
{
    GF_LANES(aos[4 * l_] = a.v[l_]; aos[4 * l_ + 1] = b.v[l_]; aos[4 * l_ + 2] = c.v[l_]; aos[4 * l_ + 3] = e.v[l_]);
}
#define GF_SIMD_NAME "none"
#endif

static inline gf_floatw gf_zerow(void) { return gf_setw(0.0f); }

#endif
