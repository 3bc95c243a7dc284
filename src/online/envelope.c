/*
 * The envelope table: writing a block, validating it in place, and the
 * bilinear query with its uncertainty (see granflow/envelope.h).
 *
 * Interpolation in a cell [g0, g1] x [p0, p1] with t, s in [0, 1]:
 *   v = (1-t)(1-s) v00 + t (1-s) v10 + (1-t) s v01 + t s v11
 * (of log v for the quantities of the log mask). The error of linear
 * interpolation of a smooth f along one axis is t (1 - t) h^2 f'' / 2; the
 * second difference of the nodes, D2 = f(x-) - 2 f(x) + f(x+) = h^2 f'' (for
 * equal spacing, and to first order otherwise), gives the estimate
 * t (1 - t) |D2| / 2, with the largest |D2| of the cell's corners (see
 * second_diff). Both axes' estimates add: exact for a field quadratic in
 * each axis whose curvatures have one sign, an upper bound otherwise.
 * In log, the estimate is relative: |v| (exp(e) - 1).
 *
 * Finite answers: the open refuses what the query cannot answer (see the
 * ranges of granflow/envelope.h). With |v|, sigma <= M = GF_ENV_MAX, a
 * second difference is at most 4 M, its extrapolation to an end 12 M, so
 * interp_err <= 2 (1/8) 12 M = 3 M and sigma <= sqrt(10) M: finite floats.
 * In log the second differences are of logs within [log TINY, log M], but
 * exp(e) - 1 of them is not bounded by a float: that estimate, computed in
 * double (at most M e^207, finite), is capped at GF_ENV_ERR_MAX. Settings
 * are never subnormal, so a cell's width b - a > 0 is a normal float
 * (at least ulp(TINY)) even with flush-to-zero, and finite (|a|, |b| <= M).
 */
#include <math.h>
#include <string.h>
#include "granflow/envelope.h"
#include "core/fault.h"

#define ENV_MAGIC "GFENV1\0"     /* 7 characters and the NUL: 8 bytes */
#define ENV_ENDIAN 0x01020304u
#define ENV_HEADER 48u
#define ENV_NODE_BYTES (4u * (2u * GF_ENV_NQ + 1u))
#define ENV_MAX_NODES 256

static const char QTY_NAMES[GF_ENV_NQ][12] = { "p0", "rho_c", "c", "eta0", "slip",
                                                   "diffusivity", "cycles_lr", "cycles_tb", "unmixed" };

const char *gf_env_qty_name(int q) { return q >= 0 && q < GF_ENV_NQ ? QTY_NAMES[q] : "?"; }

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

size_t gf_env_table_bytes(int ng, int np)
{
    if (ng < 2 || np < 2 || ng > ENV_MAX_NODES || np > ENV_MAX_NODES) return 0;
    return ENV_HEADER + 4u * (size_t)(ng + np) + ENV_NODE_BYTES * (size_t)ng * (size_t)np + 8u;
}

/* The accepted ranges (granflow/envelope.h); NaN fails every one. */
static int gamma_ok(float x) { return fabsf(x) <= GF_ENV_MAX && (x == 0.0f || fabsf(x) >= GF_ENV_TINY); }
static int period_ok(float x) { return x >= GF_ENV_TINY && x <= GF_ENV_MAX; }
static int value_ok(float v) { return fabsf(v) <= GF_ENV_MAX; }
static int log_value_ok(float v) { return v >= GF_ENV_TINY; }   /* after value_ok */
static int sigma_ok(float s) { return s >= 0.0f && s <= GF_ENV_MAX; }
#define ENV_QTY_BITS ((1u << GF_ENV_NQ) - 1u)

static int ascending(const float *v, int n, int (*ok)(float))
{
    for (int k = 0; k < n; ++k)
        if (!ok(v[k]) || (k > 0 && !(v[k] > v[k - 1]))) return 0;
    return 1;
}

static void put_u32(unsigned char *o, uint32_t v) { memcpy(o, &v, 4); }
static void put_u64(unsigned char *o, uint64_t v) { memcpy(o, &v, 8); }
static uint32_t get_u32(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static uint64_t get_u64(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }
static float get_f(const unsigned char *p) { float v; memcpy(&v, p, 4); return v; }

gf_status gf_env_table_write(void *buf, size_t size, const gf_env_table_desc *t)
{
    if (!t) return GF_ERR_ARG;
    const int ng = t->ng, np = t->np;
    const float *gamma = t->gamma, *period = t->period;
    const gf_env_node *nodes = t->nodes;
    const uint32_t log_mask = t->log_mask;
    const uint64_t scene_id = t->scene_id;
    if (!buf || !gamma || !period || !nodes) return GF_ERR_ARG;
    const size_t total = gf_env_table_bytes(ng, np);
    if (!total) return GF_ERR_ARG;
    if (size < total) return GF_ERR_CAPACITY;
    if (!ascending(gamma, ng, gamma_ok) || !ascending(period, np, period_ok)) return GF_ERR_ARG;
    for (int k = 0; k < ng * np; ++k) {
        for (int q = 0; q < GF_ENV_NQ; ++q) {
            const float v = nodes[k].value[q], sg = nodes[k].sigma[q];
            if (!isfinite(v) || !isfinite(sg)) return GF_ERR_NANINF;
            if (!value_ok(v) || !sigma_ok(sg)) return GF_ERR_ARG;
            if ((log_mask >> q & 1u) && !log_value_ok(v)) return GF_ERR_ARG;   /* log of it */
        }
        if (nodes[k].censored & ~ENV_QTY_BITS) return GF_ERR_ARG;
    }
    unsigned char *o = buf;
    memset(o, 0, ENV_HEADER);
    memcpy(o, ENV_MAGIC, 8);
    put_u32(o + 8, GF_ENV_VERSION);
    put_u32(o + 12, ENV_ENDIAN);
    put_u64(o + 16, (uint64_t)total);
    put_u32(o + 24, (uint32_t)ng);
    put_u32(o + 28, (uint32_t)np);
    put_u32(o + 32, (uint32_t)GF_ENV_NQ);
    put_u32(o + 36, log_mask & ENV_QTY_BITS);
    put_u64(o + 40, scene_id);
    unsigned char *p = o + ENV_HEADER;
    memcpy(p, gamma, 4u * (size_t)ng); p += 4u * (size_t)ng;
    memcpy(p, period, 4u * (size_t)np); p += 4u * (size_t)np;
    for (int k = 0; k < ng * np; ++k) {
        memcpy(p, nodes[k].value, 4u * GF_ENV_NQ); p += 4u * GF_ENV_NQ;
        memcpy(p, nodes[k].sigma, 4u * GF_ENV_NQ); p += 4u * GF_ENV_NQ;
        put_u32(p, nodes[k].censored); p += 4;
    }
    put_u64(p, fnv1a(o, (size_t)(p - o)));
    return GF_OK;
}

/* A fault of the block as a whole (its header, size or checksum). */
static gf_status bad(gf_fault *f, const char *what)
{
    return gf__fault(f, GF_ERR_FORMAT, NULL, -1, -1, NULL, what);
}

/* A fault at node (g, p), quantity q (-1: not of one), said in t and in
 * the caller's fault: key "gamma" with the Gamma node's index, "period"
 * with the period node's, or the quantity's name (or "censored") with the
 * node's flat index g + ng p. */
static gf_status bad_at(gf_env_table *t, int g, int p, int q, gf_fault *f, const char *what)
{
    t->fault_g = g;
    t->fault_p = p;
    t->fault_q = q;
    const char *key = p < 0 ? "gamma" : g < 0 ? "period" : q < 0 ? "censored" : gf_env_qty_name(q);
    const long index = p < 0 ? g : g < 0 ? p : (long)g + (long)t->ng * p;
    return gf__fault(f, GF_ERR_FORMAT, key, index, -1, NULL, what);
}

/* The faults of a quantity, each starting with its name (QTY_NAMES). */
#define PER_QTY(text) { "p0: " text, "rho_c: " text, "c: " text, "eta0: " text, "slip: " text, \
                        "diffusivity: " text, "cycles_lr: " text, "cycles_tb: " text, "unmixed: " text }
static const char *const BAD_VALUE[GF_ENV_NQ] = PER_QTY("a node value not finite or beyond +-1e30");
static const char *const BAD_SIGMA[GF_ENV_NQ] = PER_QTY("a node uncertainty not finite, negative or beyond 1e30");
static const char *const BAD_LOG[GF_ENV_NQ] = PER_QTY("a log-interpolated value not positive or below 1e-30");

/* where the parts of a table are */
static const unsigned char *gamma_at(const gf_env_table *t) { return t->block + ENV_HEADER; }
static const unsigned char *period_at(const gf_env_table *t) { return gamma_at(t) + 4u * (size_t)t->ng; }
static const unsigned char *node_at(const gf_env_table *t, int g, int p)
{
    return period_at(t) + 4u * (size_t)t->np + ENV_NODE_BYTES * ((size_t)g + (size_t)t->ng * p);
}
static float node_value(const gf_env_table *t, int g, int p, int q) { return get_f(node_at(t, g, p) + 4u * q); }
static float node_sigma(const gf_env_table *t, int g, int p, int q)
{
    return get_f(node_at(t, g, p) + 4u * (GF_ENV_NQ + q));
}
static uint32_t node_censor(const gf_env_table *t, int g, int p)
{
    return get_u32(node_at(t, g, p) + 8u * GF_ENV_NQ);
}
static float gamma_node(const gf_env_table *t, int g) { return get_f(gamma_at(t) + 4u * g); }
static float period_node(const gf_env_table *t, int p) { return get_f(period_at(t) + 4u * p); }

static gf_status open_block(gf_env_table *t, const void *block, size_t size, gf_fault *why)
{
    memset(t, 0, sizeof *t);
    t->fault_g = t->fault_p = t->fault_q = -1;
    const unsigned char *b = block;
    if (size < ENV_HEADER + 8u) return bad(why, "shorter than a header");
    if (memcmp(b, ENV_MAGIC, 8) != 0) return bad(why, "not an envelope table (magic)");
    if (get_u32(b + 12) != ENV_ENDIAN) return bad(why, "written on a machine of the other byte order");
    if (get_u32(b + 8) != GF_ENV_VERSION) return bad(why, "another format version");
    const uint64_t total = get_u64(b + 16);
    if (total > size) return bad(why, "truncated: the header says more bytes than the block holds");
    if (total < size) return bad(why, "extended: the block holds more bytes than the header says");
    const uint32_t ng = get_u32(b + 24), np = get_u32(b + 28), nq = get_u32(b + 32);
    if (nq != GF_ENV_NQ) return bad(why, "another number of quantities per node");
    if (ng < 2 || np < 2 || ng > ENV_MAX_NODES || np > ENV_MAX_NODES) return bad(why, "node counts out of range");
    if (gf_env_table_bytes((int)ng, (int)np) != total) return bad(why, "size does not match the node counts");
    if (fnv1a(b, (size_t)total - 8u) != get_u64(b + total - 8u)) return bad(why, "checksum does not match");
    t->block = b;
    t->bytes = (size_t)total;
    t->ng = (int)ng;
    t->np = (int)np;
    t->version = get_u32(b + 8);
    t->log_mask = get_u32(b + 36);
    t->scene_id = get_u64(b + 40);
    t->checksum = get_u64(b + total - 8u);
    if (t->log_mask & ~ENV_QTY_BITS) return bad(why, "a log mask with bits beyond the nine quantities");
    for (int g = 0; g < t->ng; ++g) {
        const float v = gamma_node(t, g);
        if (!gamma_ok(v))
            return bad_at(t, g, -1, -1, why, "a Gamma node not finite, beyond +-1e30 or nonzero below 1e-30");
        if (g > 0 && !(v > gamma_node(t, g - 1))) return bad_at(t, g, -1, -1, why, "Gamma nodes not strictly ascending");
    }
    for (int p = 0; p < t->np; ++p) {
        const float v = period_node(t, p);
        if (!period_ok(v)) return bad_at(t, -1, p, -1, why, "a period node not finite or not within 1e-30 .. 1e30");
        if (p > 0 && !(v > period_node(t, p - 1))) return bad_at(t, -1, p, -1, why, "period nodes not strictly ascending");
    }
    for (int p = 0; p < t->np; ++p)
        for (int g = 0; g < t->ng; ++g) {
            for (int q = 0; q < GF_ENV_NQ; ++q) {
                const float v = node_value(t, g, p, q), s = node_sigma(t, g, p, q);
                if (!value_ok(v)) return bad_at(t, g, p, q, why, BAD_VALUE[q]);
                if ((t->log_mask >> q & 1u) && !log_value_ok(v)) return bad_at(t, g, p, q, why, BAD_LOG[q]);
                if (!sigma_ok(s)) return bad_at(t, g, p, q, why, BAD_SIGMA[q]);
            }
            if (node_censor(t, g, p) & ~ENV_QTY_BITS)
                return bad_at(t, g, p, -1, why, "a censor mask with bits beyond the nine quantities");
        }
    t->gamma_lo = gamma_node(t, 0);
    t->gamma_hi = gamma_node(t, t->ng - 1);
    t->period_lo = period_node(t, 0);
    t->period_hi = period_node(t, t->np - 1);
    return GF_OK;
}

gf_status gf_env_table_open(gf_env_table *t, const void *block, size_t size, gf_fault *why)
{
    gf__fault_clear(why);
    if (!t || !block) return gf__fault(why, GF_ERR_ARG, t ? "block" : "table", -1, -1, t ? "a block (NULL given)" : "a table to describe it in (NULL given)", NULL);
    gf_status st = open_block(t, block, size, why);
    /* a refused block leaves no table behind (but where its fault is):
     * gf_env_query() then refuses t (GF_ERR_ARG) instead of reading the
     * faulty nodes */
    if (st != GF_OK) {
        const int fg = t->fault_g, fp = t->fault_p, fq = t->fault_q;
        memset(t, 0, sizeof *t);
        t->fault_g = fg;
        t->fault_p = fp;
        t->fault_q = fq;
    }
    return st;
}

/* The cell [k, k + 1] holding x among n ascending nodes (x within them) and
 * the fraction along it, by bisection. */
static int cell_of(const gf_env_table *t, float (*node)(const gf_env_table *, int), int n, float x, float *frac)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (node(t, mid) <= x) lo = mid; else hi = mid;
    }
    const float a = node(t, lo), b = node(t, lo + 1);
    float f = (x - a) / (b - a);
    *frac = f < 0.0f ? 0.0f : (f > 1.0f ? 1.0f : f);
    return lo;
}

/* The quantity along one axis as the interpolation sees it (log or not). */
static double seen(const gf_env_table *t, int g, int p, int q)
{
    const double v = node_value(t, g, p, q);
    return (t->log_mask >> q & 1u) ? log(v) : v;
}

/* Second difference along Gamma (axis 0) or period (axis 1) at interior
 * node c of line l (the other axis' node). */
static double d2_at(const gf_env_table *t, int axis, int c, int l, int q)
{
    if (axis == 0) return seen(t, c - 1, l, q) - 2.0 * seen(t, c, l, q) + seen(t, c + 1, l, q);
    return seen(t, l, c - 1, q) - 2.0 * seen(t, l, c, q) + seen(t, l, c + 1, q);
}

/* The largest |second difference| at the cell's two ends along one axis,
 * on its two lines across: at an interior node its own, at an end of the
 * table the two nearest interior ones extrapolated linearly (the curvature
 * of a smooth field at its second order), so a curvature that grows
 * towards the edge or passes zero at an inner node is not missed. */
static double second_diff(const gf_env_table *t, int axis, int g, int p, int q)
{
    const int n = axis == 0 ? t->ng : t->np;
    if (n < 3) return 0.0;
    const int at = axis == 0 ? g : p, base = axis == 0 ? p : g;
    double worst = 0.0;
    for (int e = 0; e < 2; ++e) {
        const int c = at + e;
        for (int l = base; l < base + 2; ++l) {
            double d;
            if (c >= 1 && c <= n - 2) d = d2_at(t, axis, c, l, q);
            else if (n < 4) d = d2_at(t, axis, 1, l, q);
            else if (c == 0) d = 2.0 * d2_at(t, axis, 1, l, q) - d2_at(t, axis, 2, l, q);
            else d = 2.0 * d2_at(t, axis, n - 2, l, q) - d2_at(t, axis, n - 3, l, q);
            if (fabs(d) > worst) worst = fabs(d);
        }
    }
    return worst;
}

gf_status gf_env_query(const gf_env_table *t, float gamma, float period, gf_env_estimate *e)
{
    if (!t || !e || !t->block) return GF_ERR_ARG;
    memset(e, 0, sizeof *e);
    if (!isfinite(gamma) || !isfinite(period)) return GF_ERR_NANINF;
    const int inside = gamma >= t->gamma_lo && gamma <= t->gamma_hi && period >= t->period_lo && period <= t->period_hi;
    const float gc = gamma < t->gamma_lo ? t->gamma_lo : (gamma > t->gamma_hi ? t->gamma_hi : gamma);
    const float pc = period < t->period_lo ? t->period_lo : (period > t->period_hi ? t->period_hi : period);
    float tg, tp;
    const int g = cell_of(t, gamma_node, t->ng, gc, &tg);
    const int p = cell_of(t, period_node, t->np, pc, &tp);
    const double w[4] = { (1.0 - tg) * (1.0 - tp), tg * (1.0 - tp), (1.0 - tg) * tp, (double)tg * tp };
    const int cg[4] = { g, g + 1, g, g + 1 }, cp[4] = { p, p, p + 1, p + 1 };
    e->gamma = gc;
    e->period = pc;
    e->inside = inside;
    for (int k = 0; k < 4; ++k)
        if (w[k] > 0.0) e->censored |= node_censor(t, cg[k], cp[k]);
    for (int q = 0; q < GF_ENV_NQ; ++q) {
        const int lg = t->log_mask >> q & 1u;
        int exact = -1;   /* a corner of weight 1: its values, bit for bit */
        for (int k = 0; k < 4; ++k)
            if (w[k] == 1.0) exact = k;
        double v, sig = 0.0;
        if (exact >= 0) {
            v = node_value(t, cg[exact], cp[exact], q);
            sig = node_sigma(t, cg[exact], cp[exact], q);
        } else {
            double a = 0.0;
            for (int k = 0; k < 4; ++k) {
                a += w[k] * seen(t, cg[k], cp[k], q);
                sig += w[k] * node_sigma(t, cg[k], cp[k], q);
            }
            v = lg ? exp(a) : a;
        }
        double ie = 0.5 * tg * (1.0 - tg) * second_diff(t, 0, g, p, q) + 0.5 * tp * (1.0 - tp) * second_diff(t, 1, g, p, q);
        if (lg) ie = fabs(v) * expm1(ie);
        if (ie > GF_ENV_ERR_MAX) ie = GF_ENV_ERR_MAX;   /* log only: see the top */
        e->value[q] = (float)v;
        e->interp_err[q] = (float)ie;
        e->sigma[q] = (float)sqrt(sig * sig + ie * ie);
    }
    return inside ? GF_OK : GF_ERR_RANGE;
}
