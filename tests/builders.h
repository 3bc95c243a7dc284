/* The builders the Check suites share, one of each: what two or more test
 * files used to define for themselves (tests/README.md). Each stage's come
 * with that stage (granflow/config.h). The particle solver in its own buffer
 * is test_solver.h, the driven bed of the determinism checks test_bed.h, the
 * tests' own random numbers test_rng.h. */
#ifndef GF_TEST_BUILDERS_H
#define GF_TEST_BUILDERS_H
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"

static const double PI = 3.14159265358979323846;

/* the largest team gf_dem_step_threads runs with: 2 with the threads
 * option (tests/meson.build passes GF_TEST_THREADS), else 1 */
#ifdef GF_TEST_THREADS
#define TEAM 2
#else
#define TEAM 1
#endif

/* FNV-1a, 64 bits, over n bytes from h (FNV1A_BASIS to start): the
 * checksum of the checkpoint and envelope blocks, and the tests' state
 * hashes. */
#define FNV1A_BASIS 1469598103934665603ull
static inline uint64_t fnv1a(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    return h;
}

/* ---- particles ---------------------------------------------------------- */

/* A disk's mass: areal density times its area. */
static inline double mass_of(const gf_scene *s, double d) { return s->areal_density * PI * 0.25 * d * d; }

/* An empty frictionless box, `box` wide and as high (open at the top in a
 * build without the lid), without gravity or drive, for collisions, with
 * diameters in [dmin, dmax] (equal: the monodisperse kernel); the contact
 * law and dt are the default scene's until the caller sets them. */
static inline gf_scene free_scene(int count, double box, double dmin, double dmax)
{
    gf_scene s = gf_scene_defaults();
    s.count = count;
    s.diameter_min = dmin;
    s.diameter_max = dmax;
    s.placement = GF_SCENE_PLACE_FILE;
    s.kt = 0.0; s.gamma_t = 0.0; s.mu = 0.0;
    s.width = box; s.height = GF_HAVE_LID ? box : 0.0;
    s.drive = GF_SCENE_DRIVE_NONE;
    s.g = 0.0;
    s.settle_time = 0.0;
    return s;
}

/* Overlap crossings by linear interpolation between steps: with delta_k the
 * overlap after step k, the contact starts and ends where delta crosses 0;
 * peak is the largest overlap sampled. Start from { 0 }. */
typedef struct crossing { double t_in, t_out, prev, peak; int have_in, have_out; long k; } crossing;

static inline void crossing_feed(crossing *c, double delta, double dt)
{
    if (c->k > 0) {
        if (!c->have_in && c->prev <= 0.0 && delta > 0.0) {
            c->t_in = dt * ((double)c->k - 1.0 + c->prev / (c->prev - delta));
            c->have_in = 1;
        } else if (c->have_in && !c->have_out && c->prev > 0.0 && delta <= 0.0) {
            c->t_out = dt * ((double)c->k - 1.0 + c->prev / (c->prev - delta));
            c->have_out = 1;
        }
    }
    if (delta > c->peak) c->peak = delta;
    c->prev = delta;
    c->k++;
}

#if GF_HAVE_PARTICLES
/* A hash of the particle state in particle order, independent of the slot
 * numbering: x, y, vx, vy and the spin (0 where none is kept), with
 * `forces` also fx and fy; each float's word xor-ed in, then the FNV prime.
 * The golden hashes of tests/meson.build are of particle_hash(d, 0). */
static inline uint64_t particle_hash(const gf_dem *d, int forces)
{
    gf_dem_view v = gf_dem_get_view(d);
    uint64_t h = FNV1A_BASIS;
    const float *arr[] = { v.x, v.y, v.vx, v.vy, v.w, v.fx, v.fy };
    const int na = forces ? 7 : 5;
    for (int a = 0; a < na; ++a)
        for (int p = 0; p < v.n; ++p) {
            uint32_t b;
            const float val = arr[a] ? arr[a][v.slot[p]] : 0.0f;   /* no spins kept: 0 */
            memcpy(&b, &val, 4);
            h = (h ^ b) * 1099511628211ull;
        }
    return h;
}
#endif

/* ---- hydrodynamics ------------------------------------------------------ */

#if GF_HAVE_HYDRO
/* A hydrodynamic stepper in a buffer of its own, with its configuration. */
typedef struct hydro_rig { gf_hydro *h; void *buf; gf_hydro_config c; } hydro_rig;

static inline hydro_rig make_hydro(const gf_hydro_config *c)
{
    hydro_rig r;
    size_t n = gf_hydro_bytes(c);
    ck_assert_uint_gt(n, 0);
    r.buf = malloc(n);
    r.c = *c;
    ck_assert_int_eq(gf_hydro_init(&r.h, c, r.buf, n), GF_OK);
    return r;
}

static inline void drop_hydro(hydro_rig *r) { free(r->buf); }
#endif

/* ---- mixing ------------------------------------------------------------- */

#if GF_HAVE_MIX
/* A gridded flow owned by a test: its frames, the optional density (rho,
 * freed with the rest) and, once init_flow has run, the mixer. */
typedef struct flow {
    gf_mix_flow_desc d;
    float *vx, *vy, *rho;
    gf_mixer *m;
    void *buf;
} flow;

typedef void (*field_fn)(double x, double y, double t, const void *ctx, double *u, double *v);

/* The velocity field f sampled at the cell centres of an nx x ny grid over
 * w x h, frame k at t = (k + 1/2) / frames of the period (one frame: t = 0);
 * sample cell w / 20, seed 99, no noise. The caller changes what it needs
 * in .d, then init_flow. */
static inline flow make_flow(int nx, int ny, int frames, double w, double h, double period, field_fn f,
                             const void *ctx)
{
    flow fl;
    memset(&fl, 0, sizeof fl);
    const size_t n = (size_t)nx * ny * frames;
    fl.vx = malloc(n * sizeof(float));
    fl.vy = malloc(n * sizeof(float));
    for (int k = 0; k < frames; ++k) {
        double t = (frames == 1 ? 0.0 : (k + 0.5) / frames) * period;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                double u, v;
                f((i + 0.5) * w / nx, (j + 0.5) * h / ny, t, ctx, &u, &v);
                fl.vx[((size_t)k * ny + j) * nx + i] = (float)u;
                fl.vy[((size_t)k * ny + j) * nx + i] = (float)v;
            }
    }
    fl.d.nx = nx; fl.d.ny = ny; fl.d.frames = frames;
    fl.d.cx = (float)(w / nx); fl.d.cy = (float)(h / ny);
    fl.d.period = (float)period;
    fl.d.vx = fl.vx; fl.d.vy = fl.vy;
    fl.d.sample_cell = (float)(w / 20);
    fl.d.seed = 99;
    return fl;
}

/* The mixer of fl.d, in a buffer of its own. */
static inline void init_flow(flow *fl)
{
    size_t bytes = gf_mix_bytes(&fl->d);
    ck_assert_uint_gt(bytes, 0);
    fl->buf = malloc(bytes);
    gf_fault w;
    ck_assert_int_eq(gf_mix_init(&fl->m, &fl->d, fl->buf, bytes, &w), GF_OK);
}

static inline void drop_flow(flow *fl)
{
    free(fl->vx); free(fl->vy); free(fl->rho); free(fl->buf);
}
#endif

/* ---- fits --------------------------------------------------------------- */

#if GF_HAVE_FIT
/* The abscissae of a fit's model. */
typedef struct xy { const double *x; } xy;

/* a exp(-b x) + c, with its Jacobian when d is given */
static inline double m_exp(void *ctx, long i, const double *p, double *d)
{
    double x = ((const xy *)ctx)->x[i], e = exp(-p[1] * x);
    if (d) { d[0] = e; d[1] = -p[0] * x * e; d[2] = 1.0; }
    return p[0] * e + p[2];
}
#endif
#endif
