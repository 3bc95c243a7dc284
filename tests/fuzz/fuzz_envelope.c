/*
 * Fuzz target of the envelope table reader (gf_env_table_open and
 * gf_env_query, src/online/envelope.c), the block a controller loads.
 * Input: a table block. Its last 8 bytes are replaced by the FNV-1a
 * checksum of the bytes before them (inputs of 56 bytes or more, a header
 * and a checksum), so that mutations reach past the checksum to the node
 * counts, the settings and the nodes. Properties checked beyond "no crash,
 * no undefined behaviour":
 *  - open answers GF_OK or GF_ERR_FORMAT; a refusal has a reason, a fault
 *    place within the table's counts, and leaves a table gf_env_query
 *    refuses (GF_ERR_ARG);
 *  - an accepted table is written again by gf_env_table_write, byte for
 *    byte, from the nodes read out of it (the writer and the reader accept
 *    the same ranges);
 *  - every query of an accepted table (at every node, between nodes,
 *    one float beyond the edges, far outside, at +-FLT_MAX) answers
 *    GF_OK inside and GF_ERR_RANGE outside, with finite values, sigmas and
 *    interpolation errors, sigma >= interp_err >= 0, values within the
 *    range of the quantity's nodes, and at a node the node's values.
 */
#include <float.h>
#include <math.h>
#include "fuzz_common.h"
#include "granflow/granflow.h"

#define HEADER 48u
#define NODE_BYTES (4u * (2u * GF_ENV_NQ + 1u))
#define MAXN 256

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

typedef struct ctx {
    const gf_env_table *t;
    const unsigned char *b;
    float lo[GF_ENV_NQ], hi[GF_ENV_NQ];
} ctx;

static const unsigned char *node(const ctx *c, int g, int p)
{
    return c->b + HEADER + 4u * (size_t)(c->t->ng + c->t->np) + NODE_BYTES * ((size_t)g + (size_t)c->t->ng * p);
}

static void query(const ctx *c, float g, float p)
{
    gf_env_estimate e;
    gf_status st = gf_env_query(c->t, g, p, &e);
    FUZZ_REQUIRE((st == GF_OK && e.inside) || (st == GF_ERR_RANGE && !e.inside), "query %.9g, %.9g: %s, inside %d",
                 g, p, gf_status_str(st), e.inside);
    FUZZ_REQUIRE(e.gamma >= c->t->gamma_lo && e.gamma <= c->t->gamma_hi && e.period >= c->t->period_lo &&
                 e.period <= c->t->period_hi, "query %.9g, %.9g: clamped to %.9g, %.9g", g, p, e.gamma, e.period);
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        FUZZ_REQUIRE(isfinite(e.value[q]) && isfinite(e.sigma[q]) && isfinite(e.interp_err[q]),
                     "query %.9g, %.9g: %s value %g sigma %g interp_err %g", g, p, gf_env_qty_name(q), e.value[q],
                     e.sigma[q], e.interp_err[q]);
        FUZZ_REQUIRE(e.interp_err[q] >= 0.0f && e.sigma[q] >= e.interp_err[q] && e.interp_err[q] <= GF_ENV_ERR_MAX,
                     "query %.9g, %.9g: %s sigma %g interp_err %g", g, p, gf_env_qty_name(q), e.sigma[q],
                     e.interp_err[q]);
        const float slack = 1e-6f * fmaxf(fabsf(c->lo[q]), fabsf(c->hi[q]));
        FUZZ_REQUIRE(e.value[q] >= c->lo[q] - slack && e.value[q] <= c->hi[q] + slack,
                     "query %.9g, %.9g: %s value %.9g beyond the nodes' %.9g .. %.9g", g, p, gf_env_qty_name(q),
                     e.value[q], c->lo[q], c->hi[q]);
    }
}

static void write_table(const char *dir, const char *name, int ng, const float *gam, int np, const float *per,
                        const gf_env_node *nodes, uint32_t log_mask)
{
    const size_t n = gf_env_table_bytes(ng, np);
    unsigned char *b = malloc(n);
    FUZZ_REQUIRE(b && gf_env_table_write(b, n, (&(gf_env_table_desc){ .ng = ng, .gamma = gam, .np = np, .period = per,
            .nodes = nodes, .log_mask = log_mask, .scene_id = 0x5eedull })) == GF_OK,
                 "seed %s refused", name);
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "wb");
    FUZZ_REQUIRE(fp && fwrite(b, 1, n, fp) == n && !fclose(fp), "cannot write %s", path);
    free(b);
}

/* The seeds: a 2 x 2 table, a 3 x 4 one of the envelope tool's kind (its
 * log mask, censored cycles), a 4 x 3 one at the edges of the accepted
 * ranges, a smooth 5 x 5 one. */
static void write_seeds(const char *dir)
{
    enum { M = 25 };
    gf_env_node nodes[M];
    const uint32_t tool_mask = 1u << GF_ENV_P0 | 1u << GF_ENV_ETA0 | 1u << GF_ENV_DIFF | 1u << GF_ENV_CYCLES_LR |
                               1u << GF_ENV_CYCLES_TB;
    for (int k = 0; k < M; ++k) {
        for (int q = 0; q < GF_ENV_NQ; ++q) { nodes[k].value[q] = 1.0f + 0.25f * (float)(k + q); nodes[k].sigma[q] = 0.1f; }
        nodes[k].censored = 0;
    }
    const float g2[] = { 1.5f, 2.5f }, p2[] = { 6.0f, 8.0f };
    write_table(dir, "table-2x2", 2, g2, 2, p2, nodes, 0u);
    nodes[2].censored = 1u << GF_ENV_CYCLES_LR | 1u << GF_ENV_CYCLES_TB;
    nodes[7].censored = 1u << GF_ENV_CYCLES_TB;
    const float g3[] = { 1.5f, 2.0f, 2.5f }, p4[] = { 5.0f, 6.0f, 7.0f, 8.0f };
    write_table(dir, "table-3x4-tool-mask", 3, g3, 4, p4, nodes, tool_mask);
    for (int k = 0; k < 12; ++k) {
        const int odd = (k % 4 + k / 4) & 1;
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            nodes[k].value[q] = (tool_mask >> q & 1u) ? (odd ? GF_ENV_MAX : GF_ENV_TINY) : (odd ? GF_ENV_MAX : -GF_ENV_MAX);
            nodes[k].sigma[q] = odd ? GF_ENV_MAX : 0.0f;
        }
        nodes[k].censored = 0x1ffu;
    }
    const float g4[] = { -GF_ENV_MAX, 0.0f, GF_ENV_TINY, nextafterf(GF_ENV_TINY, 1.0f) }, p3[] = { GF_ENV_TINY, 1.0f, GF_ENV_MAX };
    write_table(dir, "table-4x3-range-edges", 4, g4, 3, p3, nodes, tool_mask);
    for (int k = 0; k < M; ++k) {
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            nodes[k].value[q] = 2.0f + sinf(0.9f * (float)(k % 5) + 0.1f * (float)q) * cosf(0.2f * (float)(k / 5));
            nodes[k].sigma[q] = 0.01f * (float)(1 + q);
        }
        nodes[k].censored = k == 4 ? 1u << GF_ENV_CYCLES_LR : 0u;
    }
    const float g5[] = { 1.0f, 1.5f, 2.0f, 2.5f, 3.0f }, p5[] = { 4.0f, 6.0f, 8.0f, 10.0f, 12.0f };
    write_table(dir, "table-5x5-smooth", 5, g5, 5, p5, nodes, tool_mask);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int seeds_written;
    if (!seeds_written) {
        seeds_written = 1;
        const char *dir = getenv("GF_FUZZ_WRITE_SEEDS");
        if (dir) write_seeds(dir);
    }
    unsigned char *b = malloc(size ? size : 1);
    if (!b) return 0;
    memcpy(b, data, size);
    if (size >= HEADER + 8u) {
        const uint64_t h = fnv1a(b, size - 8u);
        memcpy(b + size - 8u, &h, 8);
    }
    gf_env_table t;
    gf_fault f;
    gf_status st = gf_env_table_open(&t, b, size, &f);
    const char *why = f.problem;
    if (fuzz_verbose()) fprintf(stderr, "  open: %s%s%s\n", gf_status_str(st), why ? ": " : "", why ? why : "");
    FUZZ_REQUIRE(st == GF_OK || st == GF_ERR_FORMAT, "open: %s", gf_status_str(st));
    if (st != GF_OK) {
        FUZZ_REQUIRE(why && why[0], "a refusal without a reason");
        FUZZ_REQUIRE((f.key == NULL) == (t.fault_g < 0 && t.fault_p < 0) && f.index >= -1, "a fault's key without its node");
        FUZZ_REQUIRE(t.block == NULL && t.ng == 0, "a refused table is not cleared");
        FUZZ_REQUIRE(t.fault_g >= -1 && t.fault_g < MAXN && t.fault_p >= -1 && t.fault_p < MAXN && t.fault_q >= -1 &&
                     t.fault_q < GF_ENV_NQ, "fault at (%d, %d, %d)", t.fault_g, t.fault_p, t.fault_q);
        gf_env_estimate e;
        FUZZ_REQUIRE(gf_env_query(&t, 1.0f, 1.0f, &e) == GF_ERR_ARG, "a refused table is queried");
        free(b);
        return 0;
    }
    FUZZ_REQUIRE(why == NULL && f.key == NULL && f.index == -1 && t.fault_g == -1 && t.fault_p == -1 && t.fault_q == -1, "accepted with a fault");
    FUZZ_REQUIRE(t.ng >= 2 && t.ng <= MAXN && t.np >= 2 && t.np <= MAXN && t.bytes == size, "counts %d x %d", t.ng,
                 t.np);
    ctx c = { &t, b, { 0 }, { 0 } };
    /* the writer writes the same bytes from what the block holds */
    const int ng = t.ng, np = t.np;
    float *gam = malloc(sizeof(float) * (size_t)ng), *per = malloc(sizeof(float) * (size_t)np);
    gf_env_node *nodes = malloc(sizeof(gf_env_node) * (size_t)ng * (size_t)np);
    unsigned char *w = malloc(size);
    if (!gam || !per || !nodes || !w) { free(gam); free(per); free(nodes); free(w); free(b); return 0; }
    memcpy(gam, b + HEADER, 4u * (size_t)ng);
    memcpy(per, b + HEADER + 4u * (size_t)ng, 4u * (size_t)np);
    for (int q = 0; q < GF_ENV_NQ; ++q) { c.lo[q] = INFINITY; c.hi[q] = -INFINITY; }
    for (int p = 0; p < np; ++p)
        for (int g = 0; g < ng; ++g) {
            gf_env_node *o = &nodes[g + ng * p];
            const unsigned char *at = node(&c, g, p);
            memcpy(o->value, at, 4u * GF_ENV_NQ);
            memcpy(o->sigma, at + 4u * GF_ENV_NQ, 4u * GF_ENV_NQ);
            memcpy(&o->censored, at + 8u * GF_ENV_NQ, 4);
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                c.lo[q] = fminf(c.lo[q], o->value[q]);
                c.hi[q] = fmaxf(c.hi[q], o->value[q]);
            }
        }
    st = gf_env_table_write(w, size, (&(gf_env_table_desc){ .ng = ng, .gamma = gam, .np = np, .period = per,
            .nodes = nodes, .log_mask = t.log_mask, .scene_id = t.scene_id }));
    FUZZ_REQUIRE(st == GF_OK, "the writer refuses an accepted table: %s", gf_status_str(st));
    FUZZ_REQUIRE(!memcmp(w, b, size), "the writer writes other bytes");
    /* at every node, the node's values; between the nodes and around */
    for (int p = 0; p < np; ++p)
        for (int g = 0; g < ng; ++g) {
            gf_env_estimate e;
            FUZZ_REQUIRE(gf_env_query(&t, gam[g], per[p], &e) == GF_OK, "node %d, %d not inside", g, p);
            for (int q = 0; q < GF_ENV_NQ; ++q)
                FUZZ_REQUIRE(!memcmp(&e.value[q], &nodes[g + ng * p].value[q], 4) && e.interp_err[q] == 0.0f,
                             "node %d, %d: %s %.9g, not the node's %.9g", g, p, gf_env_qty_name(q), e.value[q],
                             nodes[g + ng * p].value[q]);
            query(&c, gam[g], per[p]);
            if (g + 1 < ng && p + 1 < np) {
                query(&c, (float)(0.5 * gam[g] + 0.5 * gam[g + 1]), (float)(0.5 * per[p] + 0.5 * per[p + 1]));
                query(&c, nextafterf(gam[g], INFINITY), nextafterf(per[p + 1], -INFINITY));
                query(&c, (float)(gam[g] + 0.1 * ((double)gam[g + 1] - gam[g])), per[p]);
            }
        }
    const float gx[] = { -FLT_MAX, nextafterf(gam[0], -INFINITY), nextafterf(gam[ng - 1], INFINITY), FLT_MAX, 0.0f };
    const float px[] = { -FLT_MAX, 0.0f, nextafterf(per[0], -INFINITY), nextafterf(per[np - 1], INFINITY), FLT_MAX };
    for (size_t i = 0; i < sizeof gx / sizeof gx[0]; ++i)
        for (size_t j = 0; j < sizeof px / sizeof px[0]; ++j) query(&c, gx[i], px[j]);
    gf_env_estimate e;
    FUZZ_REQUIRE(gf_env_query(&t, NAN, per[0], &e) == GF_ERR_NANINF, "a NaN setting answered");
    free(gam); free(per); free(nodes); free(w); free(b);
    return 0;
}
