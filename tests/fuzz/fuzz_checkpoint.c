/*
 * Fuzz target of the DEM checkpoint reader (gf_dem_restore,
 * src/dem/checkpoint.c): a checkpoint block restored into an instance of a
 * fixed small scene (16 disks of diameters 0.8 .. 1 with friction and
 * spins, a closed box of 6 x 12, shaken vertically). The block's last 8
 * bytes are replaced by the FNV-1a checksum of the bytes before them, so
 * that mutations reach past the checksum. An input is either
 *  - a block: it starts with the magic "GFDEMCK\0" (a block of a build of
 *    another SIMD width is refused with GF_ERR_ARG: its layout differs); or
 *  - edits of this build's own checkpoint, so that one corpus reaches every
 *    build: byte 0 picks the state (placed; 300 steps on, falling; 7000,
 *    landed; 20000, shaken), then records: a little-endian
 *    word WHERE and a byte CODE. WHERE below 2^31 is a byte offset (modulo
 *    the size); else field K = WHERE & 0xfffff (modulo its length) of array
 *    A = (WHERE >> 20) & 0x7ff of the block's layout (F_* below). CODE
 *    below 16 writes the float SPECIAL[CODE] (at a byte offset rounded down
 *    to 4), 16 .. 47 the int32 CODE - 20, 255 the little-endian word of the
 *    4 bytes that follow it in the record, others XOR the byte there.
 * GF_FUZZ_WRITE_SEEDS=DIR: the first input also writes the seeds of
 * tests/fuzz/corpus/checkpoint/ into DIR (see its README.md).
 * Properties checked beyond "no crash, no undefined behaviour":
 *  - restore answers GF_OK, GF_ERR_FORMAT or GF_ERR_ARG, and
 *    gf_dem_checkpoint_check agrees with it;
 *  - a refusal leaves the state as it was, bit for bit (its checkpoint);
 *  - an accepted state is one gf_dem_set_particles could give, as the
 *    public view shows it: the first n slots hold the n particles, every
 *    value finite, radii within the scene's diameters and masses those of
 *    the radii, centres within the walls at the state's step, no speed (or
 *    spin's surface speed) above r_min sqrt(kn / m_max), finite figures, a
 *    step count a run reaches (below 2^62);
 *  - its checkpoint restores again to the same checkpoint, and holds the
 *    block's own scalars (counters, figures, bands), bit for bit: restore
 *    rounds nothing it accepts;
 *  - from it a few steps (1, 1, 1, 20) each either keep every particle
 *    finite and inside the box (within a diameter of its walls, which move
 *    with the drive), or return a status, and then the step count and
 *    every particle's position, velocity and spin are those before the
 *    call, bit for bit. (Not the whole checkpoint: a failed call whose
 *    neighbour list cannot be built again as it was, as when a block holds
 *    a list that is not the one of its rebuild positions, puts the
 *    particles back and leaves the list to the next call's rebuild; see
 *    gf_dem_undo_restore.)
 */
#include <float.h>
#include <math.h>
#include "fuzz_common.h"
#include "granflow/granflow.h"

#define NBASE 4
static const long BASE_STEPS[NBASE] = { 0, 300, 7000, 20000 };
static const float SPECIAL[16] = { NAN, INFINITY, -INFINITY, FLT_MAX, -FLT_MAX, 1e30f, -1e30f, 0.0f, -0.0f, 1e-40f,
                                   -1.0f, 1e6f, 100.0f, 0.5f, 2.0f, -50.0f };
static const double PI = 3.14159265358979323846;

static gf_scene the_scene(void)
{
    gf_scene s = gf_scene_defaults();
    s.count = 16;
    s.diameter_min = 0.8;
    s.diameter_max = 1.0;
    s.width = 6.0;
    s.height = 12.0;
    s.settle_time = 1.0;   /* driven from step 7143 on */
    s.period = 0.5;
    return s;
}

/* The block of this scene as src/dem/checkpoint.c lays it out (sections():
 * disks of two sizes with friction keep every array): a header of 32
 * bytes, the scalars (2936), then the arrays in this order, of np =
 * round_up(n + 2, GF_W) particles (GF_W 16 with AVX-512, else 8), e live
 * list entries (the int32 at 44 of the scalars) and K = 12 incidence slots
 * a particle. An edit that names a field reaches the same one in every
 * build; if the layout changes, the seeds' edits land elsewhere (the
 * regression test then tests less, it does not fail). */
enum { HEADER = 32, SCALARS = 2936, K = 12 };
enum { F_SCALARS, F_X, F_Y, F_VX, F_VY, F_W, F_R, F_M, F_HDTM, F_HDTI, F_FX, F_FY, F_TQ, F_X0, F_Y0, F_XLO, F_YLO,
       F_WALL0, F_WALL1, F_WALL2, F_WALL3, F_INC_CNT, F_ID, F_PI, F_PJ, F_MEFF, F_RI, F_RJ, F_PFX, F_PFY, F_PTQ, F_HX,
       F_HY, F_START, F_STOP, F_INC_T, F_INC_SIGN, F_KMAX, F_COST, F_COUNT };

static gf_scene scene;
static gf_dem *dem;
static unsigned char *base[NBASE];
static size_t base_bytes[NBASE];

/* Byte offset of field k of array a in a block of this build whose live
 * list has e entries; (size_t)-1 for an empty array or beyond the block. */
static size_t field_at(int a, uint32_t k, int32_t e, size_t size)
{
    const int w = !strcmp(gf_simd_level(), "avx512") ? 16 : 8;
    const size_t np = (size_t)((scene.count + 2 + w - 1) / w * w), ne = e > 0 ? (size_t)e : 0u;
    size_t off = HEADER + SCALARS, len = 0;
    for (int q = F_X; q <= a; ++q) {
        off += 4u * len;
        len = q <= F_ID || q == F_START || q == F_STOP ? np
            : (q <= F_HY ? ne : (q <= F_INC_SIGN ? np * K : (q == F_KMAX ? np / (size_t)w : np / (size_t)w + 1u)));
    }
    if (a == F_SCALARS) { off = HEADER; len = SCALARS / 4; }
    if (len == 0) return (size_t)-1;
    off += 4u * (k % len);
    return off + 4u <= size ? off : (size_t)-1;
}

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

static unsigned char *snapshot(size_t *n)
{
    *n = gf_dem_checkpoint_bytes(dem);
    unsigned char *b = malloc(*n);
    FUZZ_REQUIRE(b != NULL, "out of memory");
    FUZZ_REQUIRE(gf_dem_checkpoint(dem, b, *n) == GF_OK, "checkpoint refused");
    return b;
}

static void write_file(const char *dir, const char *name, const void *p, size_t n)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "wb");
    FUZZ_REQUIRE(fp && fwrite(p, 1, n, fp) == n && !fclose(fp), "cannot write %s", path);
}

/* A seed of edits: base state, then (array, field, code, word) records
 * (the word for code 255). */
typedef struct edit { int array, field, code; uint32_t word; } edit;
static void write_edits(const char *dir, const char *name, int which, const edit *ed, int nedits)
{
    unsigned char b[128];
    size_t n = 0;
    b[n++] = (unsigned char)which;
    for (int k = 0; k < nedits; ++k) {
        const uint32_t where = 0x80000000u | (uint32_t)ed[k].array << 20 | (uint32_t)ed[k].field;
        memcpy(b + n, &where, 4);   /* little-endian, as the target reads it */
        b[n + 4] = (unsigned char)ed[k].code;
        n += 5;
        if (ed[k].code == 255) { memcpy(b + n, &ed[k].word, 4); n += 4; }
    }
    write_file(dir, name, b, n);
}

static uint32_t word_of(float v) { uint32_t u; memcpy(&u, &v, 4); return u; }

/* The seeds: each base state as it is, this build's block of the 300-step
 * state, and edits each of which one check of restore refuses (words of
 * the scalars: 0, 1 the step, 7 forces_valid, 12 cut_step, 15 ke's high
 * half; the ghosts' slots from 16 on; base 1 holds no pairs, base 2 a
 * few). */
static void write_seeds(const char *dir)
{
    /* slot 0's particle and the first ghost (slot g0) swap slots: the ids
     * stay a permutation */
    const int g0 = scene.count;
    int32_t e2, id0;
    memcpy(&e2, base[2] + HEADER + 44, 4);
    memcpy(&id0, base[2] + field_at(F_ID, 0, e2, base_bytes[2]), 4);
    /* a disk of radius 0.6, beyond the scene's 0.5, with the mass, dt/(2m)
     * and dt/(2I) placement would give it (dem.c, disk_of) */
    const double r6 = (double)0.6f, m6 = scene.areal_density * PI * r6 * r6;
    const float mm = (float)m6, hm = (float)(0.5 * scene.dt / m6), hi = (float)(0.5 * scene.dt / (0.5 * m6 * r6 * r6));
    const struct { const char *name; int which, n; edit e[4]; } seeds[] = {
        { "placed", 0, 0, { { 0 } } },
        { "steps-300", 1, 0, { { 0 } } },
        { "steps-7000", 2, 0, { { 0 } } },
        { "steps-20000", 3, 0, { { 0 } } },
        { "edit-x-nan", 1, 1, { { F_X, 3, 0, 0 } } },
        { "edit-y-1e30", 1, 1, { { F_Y, 3, 5, 0 } } },
        { "edit-vx-1e6", 2, 1, { { F_VX, 2, 11, 0 } } },
        { "edit-w-1e6", 2, 1, { { F_W, 9, 11, 0 } } },
        { "edit-r-2", 2, 1, { { F_R, 4, 14, 0 } } },
        { "edit-r-0.6-consistent", 1, 4, { { F_R, 4, 255, word_of(0.6f) }, { F_M, 4, 255, word_of(mm) },
                                          { F_HDTM, 4, 255, word_of(hm) }, { F_HDTI, 4, 255, word_of(hi) } } },
        { "edit-m-2", 1, 1, { { F_M, 4, 14, 0 } } },
        { "edit-hdtm-1e6", 2, 1, { { F_HDTM, 5, 11, 0 } } },
        { "edit-hdti-1e6", 2, 1, { { F_HDTI, 5, 11, 0 } } },
        { "edit-fx-1e30", 2, 1, { { F_FX, 6, 5, 0 } } },
        { "edit-forces-stale-fx-nan", 2, 2, { { F_SCALARS, 7, 20, 0 }, { F_FX, 6, 0, 0 } } },
        { "edit-tq-1e30", 2, 1, { { F_TQ, 6, 5, 0 } } },
        { "edit-xlo-100", 2, 1, { { F_XLO, 7, 12, 0 } } },
        { "edit-id-swap", 2, 2, { { F_ID, 0, 20 + g0, 0 }, { F_ID, g0, 20 + id0, 0 } } },
        { "edit-ghost-x", 2, 1, { { F_X, g0, 14, 0 } } },
        { "edit-pair-ri-1e6", 2, 1, { { F_RI, 0, 11, 0 } } },
        { "edit-pair-meff-1e6", 2, 1, { { F_MEFF, 0, 11, 0 } } },
        { "edit-pair-j-ghost", 2, 1, { { F_PJ, 0, 20 + g0, 0 } } },
        { "edit-pair-j-huge", 2, 1, { { F_PJ, 0, 255, 0x7fffffffu } } },
        { "edit-ke-nan", 1, 1, { { F_SCALARS, 15, 19, 0 } } },   /* high half 0xffffffff */
        /* ke = 1e300: finite, but beyond the float pair the step holds it in */
        { "edit-ke-beyond-float", 1, 2, { { F_SCALARS, 14, 255, 0x8800759Cu }, { F_SCALARS, 15, 255, 0x7E37E43Cu } } },
        /* ke = -0 (a pair gives +0 back) and ke = 1 + 2^-25 + 2^-52 (more
         * bits than a float pair holds): refused */
        { "edit-ke-minus-zero", 1, 2, { { F_SCALARS, 14, 255, 0 }, { F_SCALARS, 15, 255, 0x80000000u } } },
        { "edit-ke-beyond-pair", 1, 2, { { F_SCALARS, 14, 255, 0x08000001u }, { F_SCALARS, 15, 255, 0x3ff00000u } } },
        /* the scalars' padding (words 13 and 27), which the writer zeroes */
        { "edit-pad0", 2, 1, { { F_SCALARS, 13, 21, 0 } } },
        { "edit-pad1", 2, 1, { { F_SCALARS, 27, 21, 0 } } },
        { "edit-step-huge", 1, 2, { { F_SCALARS, 0, 255, 0xfffffff0u }, { F_SCALARS, 1, 255, 0x7fffffffu } } },
        { "edit-cut-step", 2, 1, { { F_SCALARS, 12, 16, 0 } } },
    };
    for (size_t k = 0; k < sizeof seeds / sizeof seeds[0]; ++k)
        write_edits(dir, seeds[k].name, seeds[k].which, seeds[k].e, seeds[k].n);
    char name[64];
    snprintf(name, sizeof name, "block-%s-300", gf_simd_level());
    write_file(dir, name, base[1], base_bytes[1]);
}

static void setup(void)
{
    if (dem) return;
    scene = the_scene();
    const size_t n = gf_dem_bytes(&scene);
    void *buf = malloc(n);
    FUZZ_REQUIRE(buf && gf_dem_init(&dem, &scene, buf, n) == GF_OK, "the scene is refused");
    FUZZ_REQUIRE(gf_dem_place_lattice(dem) == GF_OK, "the lattice does not fit");
    long done = 0;
    for (int k = 0; k < NBASE; ++k) {
        FUZZ_REQUIRE(gf_dem_step(dem, BASE_STEPS[k] - done) == GF_OK, "the base run fails");
        done = BASE_STEPS[k];
        base[k] = snapshot(&base_bytes[k]);
    }
    const char *dir = getenv("GF_FUZZ_WRITE_SEEDS");
    if (dir) write_seeds(dir);
}

/* -1 when the state's checkpoint is a, bit for bit; else the first offset
 * that differs (the size when the sizes differ) */
static long differs(const unsigned char *a, size_t na)
{
    size_t nb;
    unsigned char *b = snapshot(&nb);
    long at = -1;
    if (na != nb) at = (long)nb;
    else
        for (size_t i = 0; i < na && at < 0; ++i)
            if (a[i] != b[i]) at = (long)i;
    free(b);
    return at;
}

/* The step count and every particle's position, velocity and spin, in
 * particle order (caller frees). */
static float *particles(size_t *n)
{
    const gf_dem_view v = gf_dem_get_view(dem);
    *n = 5u * (size_t)v.n + 2u;
    float *a = malloc(sizeof(float) * *n);
    FUZZ_REQUIRE(a != NULL, "out of memory");
    for (int p = 0; p < v.n; ++p) {
        const int k = v.slot[p];
        const float q[5] = { v.x[k], v.y[k], v.vx[k], v.vy[k], gf_dem_view_w(&v, k) };
        memcpy(a + 5 * p, q, sizeof q);
    }
    const int64_t step = gf_dem_get_stats(dem).step;
    memcpy(a + 5u * (size_t)v.n, &step, sizeof step);
    return a;
}

/* An accepted state is one gf_dem_set_particles could give (see the top). */
static void placeable(void)
{
    const gf_dem_view v = gf_dem_get_view(dem);
    const gf_dem_stats st = gf_dem_get_stats(dem);
    const double rmin = 0.5 * scene.diameter_min, rmax = 0.5 * scene.diameter_max;
    const double vmax = rmin * sqrt(scene.kn / (scene.areal_density * PI * rmax * rmax)) * (1.0 + 1e-6);
    FUZZ_REQUIRE(st.step >= 0 && st.step < (1L << 62) && isfinite(st.ke) && isfinite(st.ke_rot) && isfinite(st.com_y) &&
                 isfinite(st.max_overlap) && isfinite(st.mean_ke_driven) && isfinite(st.mean_com_y_driven),
                 "restored figures: step %ld, ke %g, ke_rot %g, com_y %g, max_overlap %g", st.step, st.ke, st.ke_rot,
                 st.com_y, st.max_overlap);
    for (int k = 0; k < v.n; ++k) {
        const float r = gf_dem_view_r(&v, k), m = gf_dem_view_m(&v, k), w = gf_dem_view_w(&v, k);
        FUZZ_REQUIRE(v.id[k] >= 0 && v.id[k] < v.n && v.slot[v.id[k]] == k, "restored slot %d holds particle %d", k,
                     v.id[k]);
        FUZZ_REQUIRE(isfinite(v.x[k]) && isfinite(v.y[k]) && isfinite(v.vx[k]) && isfinite(v.vy[k]) && isfinite(w) &&
                     isfinite(v.fx[k]) && isfinite(v.fy[k]), "restored slot %d: not finite", k);
        FUZZ_REQUIRE(r >= rmin * (1.0 - 1e-6) && r <= rmax * (1.0 + 1e-6), "restored slot %d: radius %g", k, r);
        FUZZ_REQUIRE(fabs(m - scene.areal_density * PI * (double)r * r) <= 1e-6 * m, "restored slot %d: mass %g of radius %g",
                     k, m, r);
        FUZZ_REQUIRE(v.x[k] >= st.wall_x && v.x[k] <= st.wall_x + scene.width && v.y[k] >= st.wall_y &&
                     v.y[k] <= st.wall_y + scene.height, "restored slot %d at %g, %g: beyond the walls", k, v.x[k],
                     v.y[k]);
        FUZZ_REQUIRE(hypot(v.vx[k], v.vy[k]) <= vmax && fabs((double)w * r) <= vmax,
                     "restored slot %d: velocity %g, %g, spin %g, above %g", k, v.vx[k], v.vy[k], w, vmax);
    }
}

/* Every particle finite and within a diameter of the walls (lab frame). */
static void inside_box(const char *when)
{
    const gf_dem_view v = gf_dem_get_view(dem);
    const gf_dem_stats st = gf_dem_get_stats(dem);
    const double tol = scene.diameter_max, x0 = st.wall_x, y0 = st.wall_y;
    for (int k = 0; k < v.n; ++k) {
        FUZZ_REQUIRE(isfinite(v.x[k]) && isfinite(v.y[k]) && isfinite(v.vx[k]) && isfinite(v.vy[k]) &&
                     isfinite(gf_dem_view_w(&v, k)), "%s: slot %d at %g, %g, velocity %g, %g", when, k, v.x[k],
                     v.y[k], v.vx[k], v.vy[k]);
        FUZZ_REQUIRE(v.x[k] >= x0 - tol && v.x[k] <= x0 + scene.width + tol && v.y[k] >= y0 - tol &&
                     v.y[k] <= y0 + scene.height + tol, "%s: slot %d at %g, %g, outside the box (walls at x %g, y %g)",
                     when, k, v.x[k], v.y[k], x0, y0);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    setup();
    unsigned char *b;
    size_t n;
    int which = 1;
    if (size >= 8 && !memcmp(data, "GFDEMCK\0", 8)) {
        n = size;
        b = malloc(n);
        if (!b) return 0;
        memcpy(b, data, n);
    } else {
        which = size ? data[0] % NBASE : 0;
        n = base_bytes[which];
        b = malloc(n);
        if (!b) return 0;
        memcpy(b, base[which], n);
        int32_t e;
        memcpy(&e, base[which] + HEADER + 44, 4);
        for (size_t r = 1; r + 5 <= size; r += 5) {
            uint32_t where, word = 0;
            memcpy(&where, data + r, 4);   /* little-endian machines: the corpus' byte order */
            const uint8_t code = data[r + 4];
            if (code == 255) {
                if (r + 9 > size) break;
                memcpy(&word, data + r + 5, 4);
                r += 4;
            }
            size_t off = where >> 31 ? field_at((int)(where >> 20 & 0x7ffu) % F_COUNT, where & 0xfffffu, e, n)
                                     : where % n;
            if (off == (size_t)-1) continue;
            if ((code < 48 || code == 255) && (where >> 31) == 0) off &= ~(size_t)3;
            if (code == 255) {
                if (off + 4 <= n) memcpy(b + off, &word, 4);
            } else if (code < 16) {
                if (off + 4 <= n) memcpy(b + off, &SPECIAL[code], 4);
            } else if (code < 48) {
                const int32_t v = (int32_t)code - 20;
                if (off + 4 <= n) memcpy(b + off, &v, 4);
            } else {
                b[off] ^= code;
            }
        }
    }
    if (n >= 16) {
        const uint64_t h = fnv1a(b, n - 8);
        memcpy(b + n - 8, &h, 8);
    }
    /* the state before: one of the base states */
    FUZZ_REQUIRE(gf_dem_restore(dem, base[which], base_bytes[which]) == GF_OK, "a base state is refused");
    const gf_status chk = gf_dem_checkpoint_check(dem, b, n);
    const gf_status st = gf_dem_restore(dem, b, n);
    if (fuzz_verbose()) fprintf(stderr, "  restore (base %d, %zu bytes): %s\n", which, n, gf_status_str(st));
    FUZZ_REQUIRE(st == GF_OK || st == GF_ERR_FORMAT || st == GF_ERR_ARG, "restore: %s", gf_status_str(st));
    FUZZ_REQUIRE(chk == st || (chk == GF_OK && st == GF_ERR_FORMAT), "check %s, restore %s", gf_status_str(chk),
                 gf_status_str(st));
    if (st != GF_OK) {
        const long at = differs(base[which], base_bytes[which]);
        FUZZ_REQUIRE(at < 0, "a refused restore changed the state (%s): byte %ld of its checkpoint", gf_status_str(st), at);
        free(b);
        return 0;
    }
    placeable();
    /* what it holds now restores to itself, and its scalars are the
     * block's, bit for bit (a figure restore accepted but rounded would
     * differ) */
    size_t n1;
    unsigned char *c1 = snapshot(&n1);
    if (n1 >= HEADER + SCALARS && n >= HEADER + SCALARS)
        for (size_t i = HEADER; i < HEADER + SCALARS; ++i)
            FUZZ_REQUIRE(c1[i] == b[i], "an accepted block's scalars come back changed: byte %zu", i);
    FUZZ_REQUIRE(gf_dem_restore(dem, c1, n1) == GF_OK, "the checkpoint of a restored state is refused");
    const long at = differs(c1, n1);
    FUZZ_REQUIRE(at < 0, "the checkpoint of a restored state restores to another: byte %ld", at);
    free(c1);
    const long calls[] = { 1, 1, 1, 20 };
    for (size_t k = 0; k < sizeof calls / sizeof calls[0]; ++k) {
        size_t nb;
        float *before = particles(&nb);
        const gf_status s = gf_dem_step(dem, calls[k]);
        char when[64];
        snprintf(when, sizeof when, "step call %zu (%s)", k, gf_status_str(s));
        if (fuzz_verbose()) fprintf(stderr, "  %s\n", when);
        if (s == GF_OK) {
            inside_box(when);
        } else {
            size_t na;
            float *after = particles(&na);
            FUZZ_REQUIRE(na == nb && !memcmp(before, after, sizeof(float) * na), "%s: a failed step moved the particles",
                         when);
            free(after);
            free(before);
            break;
        }
        free(before);
    }
    free(b);
    return 0;
}
