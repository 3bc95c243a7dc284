/*
 * The library calls no allocator, no stdio, no file or clock function: this
 * executable is linked with -Wl,--wrap for each of them (tests/meson.build,
 * nolibc_wrapped), so every call the library's objects (or this file) make
 * lands in a __wrap_ function below. The wrappers pass the call on, and while
 * the guard is armed they also record it. The tests arm the guard around
 * library calls only (Check and the test's own set-up allocate and print
 * freely) and assert that nothing was recorded. The first test proves the
 * wrappers are live: calls made from armed code are seen, so the others can
 * fail.
 *
 * tests/check_symbols.sh checks the same promise statically on the archive;
 * this test checks it on the code paths actually run, threads included.
 */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/time.h>
#include "granflow/granflow.h"
#include "builders.h"

/* ---- the guard --------------------------------------------------------- */

static atomic_int armed;
static atomic_int hits;
static const char *_Atomic first_hit;

static void note(const char *name)
{
    if (!atomic_load(&armed)) return;
    if (atomic_fetch_add(&hits, 1) == 0) atomic_store(&first_hit, name);
}

static void arm(void)
{
    atomic_store(&hits, 0);
    atomic_store(&first_hit, "(none)");
    atomic_store(&armed, 1);
}

static int disarm(void)
{
    atomic_store(&armed, 0);
    return atomic_load(&hits);
}

/* Runs a library call with the guard armed and fails the test, naming the
 * function and the call, if the call reached a wrapped function. */
#define IN_LIB(call) do { \
        arm(); \
        call; \
        int n_ = disarm(); \
        ck_assert_msg(n_ == 0, "%s called %s (%d forbidden calls)", #call, atomic_load(&first_hit), n_); \
    } while (0)

/* ---- the wrappers ------------------------------------------------------ */

#define WRAP(ret, name, params, args) \
    ret __real_##name params; \
    ret __wrap_##name params; \
    ret __wrap_##name params { note(#name); return __real_##name args; }

WRAP(void *, malloc, (size_t n), (n))
WRAP(void *, calloc, (size_t a, size_t b), (a, b))
WRAP(void *, realloc, (void *p, size_t n), (p, n))
WRAP(void *, reallocarray, (void *p, size_t a, size_t b), (p, a, b))
WRAP(void *, aligned_alloc, (size_t a, size_t n), (a, n))
WRAP(int, posix_memalign, (void **p, size_t a, size_t n), (p, a, n))
WRAP(void *, memalign, (size_t a, size_t n), (a, n))
WRAP(void *, valloc, (size_t n), (n))
WRAP(char *, strdup, (const char *s), (s))
WRAP(char *, strndup, (const char *s, size_t n), (s, n))
WRAP(FILE *, fopen, (const char *p, const char *m), (p, m))
WRAP(FILE *, freopen, (const char *p, const char *m, FILE *f), (p, m, f))
WRAP(FILE *, fdopen, (int fd, const char *m), (fd, m))
WRAP(FILE *, tmpfile, (void), ())
/* the same with 64-bit offsets (what <stdio.h> names them under _FILE_OFFSET_BITS=64) */
WRAP(FILE *, fopen64, (const char *p, const char *m), (p, m))
WRAP(FILE *, freopen64, (const char *p, const char *m, FILE *f), (p, m, f))
WRAP(FILE *, tmpfile64, (void), ())
WRAP(int, fclose, (FILE *f), (f))
WRAP(int, fflush, (FILE *f), (f))
WRAP(size_t, fread, (void *p, size_t a, size_t b, FILE *f), (p, a, b, f))
WRAP(size_t, fwrite, (const void *p, size_t a, size_t b, FILE *f), (p, a, b, f))
WRAP(int, fputs, (const char *s, FILE *f), (s, f))
WRAP(int, puts, (const char *s), (s))
WRAP(int, fputc, (int c, FILE *f), (c, f))
WRAP(int, putchar, (int c), (c))
WRAP(char *, fgets, (char *s, int n, FILE *f), (s, n, f))
WRAP(int, fgetc, (FILE *f), (f))
WRAP(int, getchar, (void), ())
WRAP(void, perror, (const char *s), (s))
WRAP(int, remove, (const char *p), (p))
WRAP(int, rename, (const char *a, const char *b), (a, b))
WRAP(int, vprintf, (const char *f, va_list ap), (f, ap))
WRAP(int, vfprintf, (FILE *s, const char *f, va_list ap), (s, f, ap))
WRAP(int, vsnprintf, (char *b, size_t n, const char *f, va_list ap), (b, n, f, ap))
WRAP(int, vsprintf, (char *b, const char *f, va_list ap), (b, f, ap))
WRAP(int, vfscanf, (FILE *s, const char *f, va_list ap), (s, f, ap))
WRAP(int, vsscanf, (const char *s, const char *f, va_list ap), (s, f, ap))
WRAP(int, close, (int fd), (fd))
WRAP(long, read, (int fd, void *p, size_t n), (fd, p, n))
WRAP(long, write, (int fd, const void *p, size_t n), (fd, p, n))
WRAP(time_t, time, (time_t *t), (t))
WRAP(clock_t, clock, (void), ())
WRAP(int, clock_gettime, (clockid_t c, struct timespec *t), (c, t))
WRAP(int, gettimeofday, (struct timeval *t, void *z), (t, z))

/* free returns nothing, abort and exit never return */
void __real_free(void *p);
void __wrap_free(void *p);
void __wrap_free(void *p) { note("free"); __real_free(p); }
_Noreturn void __real_abort(void);
_Noreturn void __wrap_abort(void);
_Noreturn void __wrap_abort(void) { note("abort"); __real_abort(); }
_Noreturn void __real_exit(int c);
_Noreturn void __wrap_exit(int c);
_Noreturn void __wrap_exit(int c) { note("exit"); __real_exit(c); }

/* variadic ones pass their arguments on through the v-forms */
#define WRAP_VA(name, vname, fixed, fixed_args, last) \
    int __wrap_##name fixed; \
    int __wrap_##name fixed { va_list ap; va_start(ap, last); note(#name); \
        int r = __real_##vname fixed_args; va_end(ap); return r; }
WRAP_VA(printf, vprintf, (const char *f, ...), (f, ap), f)
WRAP_VA(fprintf, vfprintf, (FILE *s, const char *f, ...), (s, f, ap), f)
WRAP_VA(snprintf, vsnprintf, (char *b, size_t n, const char *f, ...), (b, n, f, ap), f)
WRAP_VA(sprintf, vsprintf, (char *b, const char *f, ...), (b, f, ap), f)
WRAP_VA(fscanf, vfscanf, (FILE *s, const char *f, ...), (s, f, ap), f)
WRAP_VA(sscanf, vsscanf, (const char *s, const char *f, ...), (s, f, ap), f)
#define WRAP_OPEN(name) \
    int __real_##name(const char *p, int flags, ...); \
    int __wrap_##name(const char *p, int flags, ...); \
    int __wrap_##name(const char *p, int flags, ...) { va_list ap; va_start(ap, flags); \
        unsigned mode = va_arg(ap, unsigned); va_end(ap); note(#name); return __real_##name(p, flags, mode); }
WRAP_OPEN(open)
WRAP_OPEN(open64)

/* ---- the wrappers are live --------------------------------------------- */

static void *volatile sink;

/* Forbidden calls made from code in the same link, as a library would make
 * them: the guard must see every one. */
__attribute__((noinline)) static int offender(void)
{
    sink = malloc(16);
    free(sink);
    FILE *fp = fopen("/nonexistent/granflow", "r");
    if (fp) fclose(fp);
    char b[8];
    volatile int seven = 7;
    snprintf(b, sizeof b, "%d", seven);
    sink = (void *)(size_t)clock();
    return 5;   /* malloc, free, fopen, snprintf, clock */
}

START_TEST(test_guard_sees_calls)
{
    arm();
    int made = offender();
    int seen = disarm();
    ck_assert_int_eq(seen, made);
    ck_assert_str_eq(atomic_load(&first_hit), "malloc");
    /* disarmed, nothing is recorded */
    arm();
    (void)disarm();
    sink = malloc(8);
    free(sink);
    ck_assert_int_eq(atomic_load(&hits), 0);
}
END_TEST

/* ---- the library under the guard --------------------------------------- */

static gf_scene small_scene(void)
{
    gf_scene s = gf_scene_defaults();
    s.count = 300;
    s.width = 20.0;
    s.settle_time = 0.05;
    return s;
}

START_TEST(test_dem_and_fields)
{
    gf_scene s;
    IN_LIB(s = small_scene());
    gf_status st = GF_OK;
    size_t nb = 0, nf = 0;
    IN_LIB(st = gf_scene_check(&s, NULL));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(nb = gf_dem_bytes(&s));
    IN_LIB(nf = gf_fields_bytes(&s));
    void *bd = malloc(nb), *bf = malloc(nf), *bg = malloc(nf);
    ck_assert(bd && bf && bg);
    gf_dem *d = NULL;
    gf_fields *f = NULL, *g = NULL;
    IN_LIB(st = gf_dem_init(&d, &s, bd, nb));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_dem_init(&d, &s, bd, nb / 2));   /* a failure path */
    ck_assert_int_eq(st, GF_ERR_CAPACITY);
    IN_LIB(st = gf_dem_init(&d, &s, bd, nb));
    IN_LIB(st = gf_dem_place_lattice(d));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_fields_init(&f, &s, bf, nf));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_fields_init(&g, &s, bg, nf));
    /* settle, drive on one and on two workers, sample as a run does */
    long settle = gf_scene_settle_steps(&s);
    IN_LIB(st = gf_dem_step(d, settle + 50));
    ck_assert_int_eq(st, GF_OK);
    int added = 0;
    for (int k = 0; k < 4; ++k) {
        IN_LIB(st = gf_dem_step_threads(d, 25, TEAM));
        ck_assert_int_eq(st, GF_OK);
        IN_LIB(st = gf_fields_sample(f, d, &added));
        ck_assert_int_eq(st, GF_OK);
        ck_assert_int_eq(added, 1);
    }
    gf_dem_stats ds;
    gf_dem_view v;
    IN_LIB(ds = gf_dem_get_stats(d));
    IN_LIB(v = gf_dem_get_view(d));
    ck_assert_int_eq(ds.step, settle + 150);
    gf_fields_cell_values cell;
    double fn = 0, ft = 0;
    IN_LIB(st = gf_fields_cell(f, -1, 3, 0, &cell));
    ck_assert_int_eq(st, GF_OK);
    ck_assert(cell.mass > 0.0);
    IN_LIB(st = gf_fields_wall(f, -1, GF_FIELDS_WALL_FLOOR, 3, &fn, &ft));
    IN_LIB(st = gf_fields_merge(g, f));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(gf_fields_clear(g));
    /* particles from arrays, good and bad */
    int n = s.count;
    gf_fault bad;
    float *a = malloc(sizeof(float) * 6 * (size_t)n);
    float *x = a, *y = a + n, *vx = a + 2 * n, *vy = a + 3 * n, *w = a + 4 * n, *dia = a + 5 * n;
    for (int p = 0; p < n; ++p) {
        int k = v.slot[p];
        x[p] = v.x[k]; y[p] = v.y[k]; vx[p] = v.vx[k]; vy[p] = v.vy[k]; w[p] = gf_dem_view_w(&v, k);
        dia[p] = 2.0f * v.r[k];
    }
    IN_LIB(st = gf_dem_set_particles(d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy, .w = w,
            .d = dia, .max_overlap = 0.5f }), &bad));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_dem_step_threads(d, 30, TEAM));
    ck_assert_int_eq(st, GF_OK);
    x[7] = NAN;
    IN_LIB(st = gf_dem_set_particles(d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy, .w = w,
            .d = dia, .max_overlap = 0.5f }), &bad));
    ck_assert_int_eq(st, GF_ERR_NANINF);
    x[7] = x[8];
    y[7] = y[8];
    IN_LIB(st = gf_dem_set_particles(d, (&(gf_dem_particles_desc){ .n = n, .x = x, .y = y, .vx = vx, .vy = vy, .w = w,
            .d = dia, .max_overlap = 0.01f }), &bad));
    ck_assert_int_eq(st, GF_ERR_OVERLAP);
    /* checkpoint, a refused and a good restore, the bounded step */
    size_t nc = 0;
    IN_LIB(nc = gf_dem_checkpoint_bytes(d));
    unsigned char *ck = malloc(nc);
    ck_assert_ptr_nonnull(ck);
    IN_LIB(st = gf_dem_checkpoint(d, ck, nc));
    ck_assert_int_eq(st, GF_OK);
    ck[nc / 2] ^= 1;
    IN_LIB(st = gf_dem_restore(d, ck, nc));
    ck_assert_int_eq(st, GF_ERR_FORMAT);
    ck[nc / 2] ^= 1;
    IN_LIB(st = gf_dem_restore(d, ck, nc));
    ck_assert_int_eq(st, GF_OK);
    long done = 0;
    IN_LIB(st = gf_dem_advance(d, 20, 5L * n, &done));
    ck_assert_int_eq(st, GF_ERR_BUDGET);
    free(ck);
    const char *txt = NULL;
    for (int c = GF_OK; c <= GF_ERR_FORMAT; ++c) {
        IN_LIB(txt = gf_status_str((gf_status)c));
        IN_LIB(txt = gf_status_describe((gf_status)c));
    }
    IN_LIB(txt = gf_version());
    IN_LIB(txt = gf_simd_level());
    ck_assert_ptr_nonnull(txt);
    free(a); free(bd); free(bf); free(bg);
}
END_TEST

START_TEST(test_hydro)
{
    gf_hydro_config c;
    IN_LIB(c = gf_hydro_config_defaults());
    c.nx = 24; c.nz = 20; c.width = 24.0; c.height = 40.0;
    c.drive = GF_SCENE_DRIVE_VERTICAL;
    c.viscous_scheme = GF_HYDRO_RKL2;
    c.noise = 0.01;
    gf_status st = GF_OK;
    size_t nb = 0;
    IN_LIB(st = gf_hydro_check(&c, NULL));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(nb = gf_hydro_bytes(&c));
    void *buf = malloc(nb);
    float *rho = malloc(sizeof(float) * (size_t)c.nx * c.nz);
    float *vx = calloc((size_t)(c.nx + 1) * c.nz, sizeof(float));
    ck_assert(buf && rho && vx);
    for (int k = 0; k < c.nz; ++k)
        for (int i = 0; i < c.nx; ++i) rho[k * c.nx + i] = k < c.nz / 2 ? 0.7f : 0.0f;
    gf_hydro *h = NULL;
    IN_LIB(st = gf_hydro_init(&h, &c, buf, nb));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_hydro_set_density(h, rho));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_hydro_set_velocity(h, vx, NULL));
    ck_assert_int_eq(st, GF_OK);
    for (int k = 0; k < 5; ++k) {
        IN_LIB(st = gf_hydro_advance(h, 0.05, 100000));
        ck_assert_int_eq(st, GF_OK);
    }
    IN_LIB(st = gf_hydro_advance(h, 50.0, 1));   /* over budget: refused */
    ck_assert_int_eq(st, GF_ERR_BUDGET);
    vx[3] = INFINITY;
    IN_LIB(st = gf_hydro_set_velocity(h, vx, NULL));
    ck_assert_int_eq(st, GF_ERR_NANINF);
    double lim = 0.0, cvx = 0.0, cvz = 0.0;
    gf_hydro_stats hs;
    gf_hydro_view hv;
    IN_LIB(lim = gf_hydro_dt_limit(h, NULL, NULL, NULL));
    IN_LIB(gf_hydro_cell_velocity(h, 3, 3, &cvx, &cvz));
    IN_LIB(gf_hydro_copy_density(h, rho));
    IN_LIB(hs = gf_hydro_get_stats(h));
    IN_LIB(hv = gf_hydro_get_view(h));
    ck_assert(lim > 0.0 && hs.steps > 0 && hv.nx == c.nx);
    free(buf); free(rho); free(vx);
}
END_TEST

START_TEST(test_mix)
{
    /* a gyre with phase frames and empty cells, projected; tracers with
     * noise, indices, FTLE, Enskog diffusivity */
    enum { NX = 20, NY = 10, F = 4, N = 3000 };
    float *vx = malloc(sizeof(float) * NX * NY * F), *vy = malloc(sizeof(float) * NX * NY * F);
    float *rho = malloc(sizeof(float) * NX * NY * F);
    float *x = malloc(sizeof(float) * N), *y = malloc(sizeof(float) * N), lam[50];
    uint8_t *col = malloc(N);
    ck_assert(vx && vy && rho && x && y && col);
    for (int k = 0; k < F; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i) {
                const int c = (k * NY + j) * NX + i;
                vx[c] = 0.1f * (float)(j - NY / 2) + 0.01f * (float)k;
                vy[c] = -0.05f * (float)(i - NX / 2);
                rho[c] = j < 8 ? 0.7f : 0.0f;
            }
    gf_mix_flow_desc d;
    memset(&d, 0, sizeof d);
    d.nx = NX; d.ny = NY; d.frames = F; d.cx = 1.0f; d.cy = 1.0f; d.period = 5.0f;
    d.vx = vx; d.vy = vy; d.rho = rho; d.rho_min = 0.05f; d.sample_cell = 2.0f;
    d.diffusivity = 0.01f; d.seed = 3; d.project = 1; d.interp = GF_MIX_CONSERVATIVE;
    gf_status st = GF_OK;
    size_t nb = 0;
    IN_LIB(nb = gf_mix_bytes(&d));
    ck_assert_uint_gt(nb, 0);
    void *buf = malloc(nb);
    gf_mixer *m = NULL;
    gf_fault w;
    IN_LIB(st = gf_mix_init(&m, &d, buf, nb, &w));
    ck_assert_int_eq(st, GF_OK);
    double l = 0.0, sg = 0.0;
    float D = 0.0f;
    int steps = 0;
    IN_LIB(st = gf_mix_seed(m, x, y, N); steps = gf_mix_steps_per_period(m);
           gf_mix_colour_halves(m, x, y, N, 0, col);
           st = st != GF_OK ? st : gf_mix_advect(m, x, y, N, (&(gf_mix_advect_desc){ .t0 = 0.0, .periods = 3,
                   .steps = steps, .noise = 1 }));
           st = st != GF_OK ? st : gf_mix_indices(m, x, y, col, N, &l, &sg);
           st = st != GF_OK ? st : gf_mix_ftle(m, x, y, 50, (&(gf_mix_ftle_desc){ .t0 = 0.0, .periods = 2,
                   .steps = steps, .delta = 0.05f }), lam);
           D = gf_mix_enskog_diffusivity(0.6f, 0.01f, 1.0f));
    ck_assert_int_eq(st, GF_OK);
    ck_assert(D > 0.0f);
    /* a refused flow: a NaN, named */
    vx[5] = NAN;
    IN_LIB(st = gf_mix_check(&d, &w));
    ck_assert_int_eq(st, GF_ERR_NANINF);
    free(vx); free(vy); free(rho); free(x); free(y); free(col); free(buf);
}
END_TEST

START_TEST(test_fits)
{
    enum { N = 60 };
    double x[N], y[N], z[N], v[N], t[N], rho[N], out[N], sd[N];
    gf_status st = GF_OK;
    for (int i = 0; i < N; ++i) {
        x[i] = 10.0 * i / (N - 1);
        y[i] = 2.5 * exp(-0.7 * x[i]) + 0.3;
        t[i] = pow(10.0, 4.0 * i / (N - 1));
        rho[i] = gf_compaction_knight_rho(t[i], 0.64, 0.07, 0.3, 2.0);
    }
    /* Levenberg-Marquardt, analytic and by differences */
    xy lc = { x };
    gf_fit_problem pr = { 3, N, m_exp, 1, y, NULL, &lc };
    const double p0[3] = { 1.0, 1.0, 0.0 };
    gf_fit_result r;
    gf_fit_options o;
    IN_LIB(o = gf_fit_options_defaults());
    IN_LIB(st = gf_fit_lm(&pr, &o, p0, &r));
    ck_assert_int_eq(st, GF_OK);
    pr.analytic = 0;
    IN_LIB(st = gf_fit_lm(&pr, NULL, p0, &r));
    ck_assert_int_eq(st, GF_OK);
    double r2 = 0.0;
    IN_LIB(r2 = gf_fit_r2(y, NULL, N, r.ssr));
    ck_assert(r2 > 0.99);
    /* the roll on a 6 x 10 grid */
    for (int i = 0; i < N; ++i) {
        x[i] = -9.0 + 18.0 * (i % 6) / 5.0;
        z[i] = 1.0 + (i / 6);
        IN_LIB(v[i] = gf_fit_roll_profile(0.1, 0.4, 0.5, 10.0, x[i], z[i]));
    }
    gf_fit_roll_result rf;
    IN_LIB(st = gf_fit_roll((&(gf_fit_roll_desc){ .x = x, .z = z, .v = v, .n = N, .L = 10.0 }), NULL, &rf));
    ck_assert_int_eq(st, GF_OK);
    /* compaction laws, their fits, the onset, the reduced equation */
    gf_compaction_fit kf, lf;
    gf_compaction_onset on;
    IN_LIB(st = gf_compaction_fit_knight(t, rho, NULL, N, 0.0, NULL, &kf));
    ck_assert_int_eq(st, GF_OK);
    for (int i = 0; i < N; ++i) IN_LIB(rho[i] = gf_compaction_loglaw_rho(t[i] + 10.0, 0.64, 0.2, 0.5));
    IN_LIB(st = gf_compaction_fit_loglaw(t, rho, NULL, N, 0.0, NULL, &lf));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_compaction_find_onset(t, rho, N, &lf, 1.0, &on));
    const char *txt = NULL;
    IN_LIB(txt = gf_compaction_issue_str(kf.issue));
    IN_LIB(txt = gf_compaction_issue_describe(kf.issue));
    ck_assert_ptr_nonnull(txt);
    gf_compaction_ode_stats os;
    IN_LIB(st = gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.2,
            .method = GF_COMPACTION_QUADRATURE, .rtol = 0.0 }), N, t, out, &os));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(st = gf_compaction_ode((&(gf_compaction_ode_desc){ .delta0 = 0.1, .r = 1.0, .c = 0.2,
            .method = GF_COMPACTION_RK45, .rtol = 1e-8 }), N, t, out, &os));
    ck_assert_int_eq(st, GF_OK);
    const double rc[3] = { 0.62, 0.64, 0.66 }, cc[3] = { 0.2, 0.25, 0.3 };
    gf_compaction_ensemble_desc def;
    IN_LIB(def = gf_compaction_ensemble_desc_defaults());
    def.n_samples = 3; def.rho_c = rc; def.c = cc;
    IN_LIB(st = gf_compaction_ensemble(&def, N, t, out, sd));
    ck_assert_int_eq(st, GF_OK);
}
END_TEST

/* the calibration (fields -> laws -> hydro configuration) on a short run's
 * fields, a refused short buffer among the calls */
START_TEST(test_calib)
{
    gf_scene s = small_scene();
    size_t nb = gf_dem_bytes(&s), nf = gf_fields_bytes(&s), nc = 0;
    void *bd = malloc(nb), *bf = malloc(nf);
    ck_assert(bd && bf);
    gf_dem *d = NULL;
    gf_fields *f = NULL;
    ck_assert_int_eq(gf_dem_init(&d, &s, bd, nb), GF_OK);
    ck_assert_int_eq(gf_dem_place_lattice(d), GF_OK);
    ck_assert_int_eq(gf_fields_init(&f, &s, bf, nf), GF_OK);
    ck_assert_int_eq(gf_dem_step(d, gf_scene_settle_steps(&s)), GF_OK);
    for (int k = 0; k < 20; ++k) {
        int added = 0;
        ck_assert_int_eq(gf_dem_step(d, 50), GF_OK);
        ck_assert_int_eq(gf_fields_sample(f, d, &added), GF_OK);
    }
    gf_status st = GF_OK;
    IN_LIB(nc = gf_calib_bytes(f, -1, -1));
    ck_assert_uint_gt(nc, 0);
    void *bc = malloc(nc);
    ck_assert_ptr_nonnull(bc);
    gf_calib_result r;
    gf_hydro_config c;
    IN_LIB(st = gf_calib_fit(f, &s, -1, -1, bc, nc - 1, &r));
    ck_assert_int_eq(st, GF_ERR_CAPACITY);
    IN_LIB(st = gf_calib_fit(f, &s, -1, -1, bc, nc, &r));
    ck_assert_int_eq(st, GF_OK);
    IN_LIB(c = gf_hydro_config_defaults(); st = gf_calib_to_hydro(&r, &c));
    free(bc); free(bf); free(bd);
}
END_TEST

static Suite *nolibc_suite(void)
{
    Suite *su = suite_create("safety.nolibc");
    TCase *tc = tcase_create("guard");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_guard_sees_calls);
    tcase_add_test(tc, test_dem_and_fields);
    tcase_add_test(tc, test_hydro);
    tcase_add_test(tc, test_fits);
    tcase_add_test(tc, test_mix);
    tcase_add_test(tc, test_calib);
    suite_add_tcase(su, tc);
    return su;
}

CHECK_MAIN(nolibc_suite)
