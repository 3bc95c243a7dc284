/*
 * Private layout of the mixer (see granflow/mix.h), shared by the files of
 * src/mix/: plan.c (checks, sizes, layout), build.c (the frames onto the
 * faces, the fill of empty cells, the finish), project.c (the period-mean
 * mass flux and its projection), interp.c (reads of the grids in space and
 * time), advect.c (RK4 and the noise), seed.c (seeding and colours),
 * indices.c (Lacey and segregation indices), ftle.c (finite-time
 * Lyapunov exponents) and restore.c (the tracers' density kept over
 * periods).
 *
 * Storage, all in the caller's buffer:
 *   u, v       frames staggered grids: u on the x-faces of the cells,
 *              (nx + 1) x (ny + 2), v on the y-faces, (nx + 2) x (ny + 1);
 *              the faces on the walls hold 0 and a ghost row (column)
 *              repeats the last one along the walls (free slip). A face
 *              takes the mass-weighted mean of its two cells, so the mass
 *              flux through it is the mean of theirs.
 *   bu, bv     one such pair: the flow blended to the current stage's
 *              phase, so a stage costs four reads per component per tracer
 *   drx, dry   padded noise drift grad(rho D) / rho (even ghosts)
 *   sig        padded sqrt(2 D) (even ghosts)
 *   wcum       cumulative frame-averaged rho of the filled cells (seeding)
 *   counts     per sample cell: tracers and tracers of colour 1
 *   work       the Runge-Kutta registers of one chunk of tracers
 * Tracers are moved a chunk at a time, every step of the chunk against one
 * blended grid, in loops over tracers without branches (the compiler turns
 * the reads into gathers).
 */
#ifndef GF_MIX_INTERNAL_H
#define GF_MIX_INTERNAL_H

#include <math.h>
#include <string.h>
#include "granflow/mix.h"
#include "granflow/config.h"
#include "core/arena.h"
#include "core/rng.h"
#include "core/fault.h"

#define CHUNK 2048
#define FTLE_PTS 5
/* per FTLE seed: its points (2 FTLE_PTS), the Jacobian product (4), the
 * stencil widths (2) and the product's log scale (a double: 2) */
#define FTLE_FLOATS (2 * FTLE_PTS + 8)

struct gf_mixer {
    int nx, ny, frames, px, py;     /* px, py: padded cell-centred sizes (nx + 2, ny + 2) */
    size_t nu, nv;                  /* floats per frame of u and v */
    float cx, cy, icx, icy, width, height, period;
    float sample, umax;
    int noise;                      /* any D > 0 */
    int conservative;               /* face values constant along their faces */
    float *u, *v, *bu, *bv, *drx, *dry, *sig;
    double *wcum;
    float *mfu, *mfv, *mru, *mrv;   /* the period-mean flux and face densities, summed frame by frame */
    int built;                      /* frames taken by gf_mix_build_frame; frames + 1: finished */
    float max_u, max_v;             /* the largest |u| and |v| of the frames so far */
    int *counts;
    float *work;                    /* 6 CHUNK: stage position, slope, sum */
    float *ftle;                    /* FTLE_FLOATS per seed of a chunk */
    double blended;                 /* phase of bu, bv (NAN: none) */
    int proj_iters;                 /* conjugate-gradient iterations of the projection */
    float div_before, div_after;    /* relative divergence of the mean mass flux */
    gf_rng rng;
};

/* ---- checks ------------------------------------------------------------- */

/* Fills the caller's fault: the array or setting, the element, what is accepted. */
static inline gf_status fault(gf_fault *w, gf_status s, const char *key, long index, const char *accepted)
{
    return gf__fault(w, s, key, index, -1, accepted, NULL);
}

static inline gf_status check_array(const float *a, long n, int nonneg, const char *name, gf_fault *w)
{
    for (long i = 0; i < n; ++i) {
        if (!isfinite(a[i])) return fault(w, GF_ERR_NANINF, name, i, nonneg ? "finite values >= 0" : "finite values");
        if (nonneg && a[i] < 0.0f) return fault(w, GF_ERR_ARG, name, i, "finite values >= 0");
    }
    return GF_OK;
}

/* The sizes and scalar settings of a description, not its arrays (plan.c). */
gf_status gf__mix_check_settings(const gf_mix_flow_desc *d, gf_fault *w);
/* The one layout of the buffer, planned or placed (plan.c). */
void gf__mix_layout(gf_arena *a, gf_mixer **m, const gf_mix_flow_desc *d);

/* a mixer whose build is not finished is refused as no mixer */
static inline int ready(const gf_mixer *m) { return m && m->built == m->frames + 1; }

static inline gf_status check_points(const gf_mixer *m, const float *x, const float *y, int n)
{
    if (!ready(m) || n < 0 || (n > 0 && (!x || !y))) return GF_ERR_ARG;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(y[i])) return GF_ERR_NANINF;
    return GF_OK;
}

/* ---- the build's densities ---------------------------------------------- */

static inline float rho_at(const gf_mix_flow_desc *d, long i) { return d->rho ? d->rho[i] : 1.0f; }

/* Density of frame k's cell c as the flux sees it: 0 in an empty cell. */
static inline float flux_rho(const gf_mix_flow_desc *d, long i)
{
    float r = rho_at(d, i);
    return r >= d->rho_min && r > 0.0f ? r : 0.0f;
}

/* ---- mass-consistent mean flow (project.c) ------------------------------ */

/* Adds frame k's mass flux and face densities to fu, fv, ru, rv. */
void gf__mix_flux_frame(const gf_mixer *m, const gf_mix_flow_desc *d, int k, float *fu, float *fv, float *ru, float *rv);
void gf__mix_flux_zero(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv);
void gf__mix_flux_scale(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv);
/* rms divergence of a period-mean mass flux relative to its mean |flux|. */
float gf__mix_flux_divergence_norm(gf_mixer *m, const float *fu, const float *fv);
/* The same of the period-mean flux of the present frames. */
float gf__mix_mean_flux_divergence(gf_mixer *m, const gf_mix_flow_desc *d);
/* Takes the gradient of a potential off every frame; returns the iterations. */
int gf__mix_project_flow(gf_mixer *m, const gf_mix_flow_desc *d);
/* phi with div(ru, rv grad phi) = t - mean t (ru, rv floored in place, t
 * overwritten, p and aq scratch); returns the iterations. */
int gf__mix_solve_potential(const gf_mixer *m, float *ru, float *rv, float *t, float *phi, float *p, float *aq);
/* Adds s grad phi to every frame's faces; the largest speeds anew (max_u, max_v, umax). */
void gf__mix_add_gradient(gf_mixer *m, const float *phi, float s);

/* ---- interpolation (interp.c) ------------------------------------------- */

/* The grid geometry the interpolation reads, by value, for loops over tracers. */
/* Where a padded grid's values sit, by value for the loops over tracers:
 * grid coordinate g = x / cell + o, clamped to [lo, hi], base index
 * floor(g) at most imax; px values a row. */
typedef struct grid_geom { float icx, icy, ox, oy, lox, hix, loy, hiy, tx, ty; int imax, jmax, px; } grid_geom;

/* kind 0: cell centres (noise grids), 1: x-faces (u), 2: y-faces (v). The
 * conservative interpolation keeps a face value constant along its face
 * (tx or ty 0: the index is the cell's, the weight across it is dropped). */
static inline grid_geom geom_of(const gf_mixer *m, int kind)
{
    const float nx = (float)m->nx, ny = (float)m->ny;
    grid_geom g = { m->icx, m->icy, 0.5f, 0.5f, 0.5f, nx + 0.5f, 0.5f, ny + 0.5f, 1.0f, 1.0f, m->nx, m->ny, m->nx + 2 };
    if (kind == 1) {
        g.ox = 0.0f; g.lox = 0.0f; g.hix = nx; g.imax = m->nx - 1; g.px = m->nx + 1;
        if (m->conservative) { g.oy = 1.0f; g.loy = 1.0f; g.hiy = ny + 0.999f; g.ty = 0.0f; }
    }
    if (kind == 2) {
        g.oy = 0.0f; g.loy = 0.0f; g.hiy = ny; g.jmax = m->ny - 1;
        if (m->conservative) { g.ox = 1.0f; g.lox = 1.0f; g.hix = nx + 0.999f; g.tx = 0.0f; }
    }
    return g;
}

/* out[k] = padded grid g at (x[k], y[k]), bilinear and clamped. */
void gf__mix_interp_block(grid_geom q, const float *restrict g, const float *restrict x, const float *restrict y,
                          float *restrict out, int n);
/* Grids of the flow at time t (a frame, or the blend of two in bu, bv). */
void gf__mix_flow_at(gf_mixer *m, double t, const float **gu, const float **gv);

/* ---- stepping (advect.c) ------------------------------------------------ */

static inline float keep_in(float x, float w)
{
    x = x < 0.0f ? -x : x;           /* reflect once, then clamp */
    x = x > w ? 2.0f * w - x : x;
    return x < 0.0f ? 0.0f : (x > w ? w : x);
}

#if GF_HAVE_NOISE
/* Two standard normal draws (Marsaglia's polar method, float): a point
 * uniform in the unit disk from 24-bit coordinates of one 64-bit number,
 * redrawn outside it (a fifth of the time); no sine or cosine. */
static inline void normal_pair(gf_rng *r, float *a, float *b)
{
    float u, v, s;
    do {
        uint64_t z = gf_rng_next(r);
        u = (float)(int32_t)((uint32_t)(z >> 40) - 0x800000u) * 0x1.0p-23f;   /* [-1, 1) */
        v = (float)(int32_t)((uint32_t)((z >> 16) & 0xFFFFFFu) - 0x800000u) * 0x1.0p-23f;
        s = u * u + v * v;
    } while (s >= 1.0f || s == 0.0f);
    const float f = sqrtf(-2.0f * logf(s) / s);
    *a = u * f;
    *b = v * f;
}
#endif

/* Advances n <= CHUNK points from t0 over periods of steps each; with
 * periods = 1, steps s0 <= s < s1 of the period only. */
void gf__mix_advect_chunk(gf_mixer *m, float *x, float *y, int n, double t0, int periods, int steps, int s0, int s1,
                          int noise);

#endif
