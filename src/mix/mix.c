/*
 * Tracers through a gridded, time-periodic flow (see granflow/mix.h).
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
#include <math.h>
#include <string.h>
#include "granflow/mix.h"
#include "granflow/config.h"
#include "core/arena.h"
#include "core/rng.h"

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

/* ---- checks and layout ------------------------------------------------ */

static gf_status fault(gf_mix_fault *w, gf_status s, const char *array, const char *key, long index)
{
    if (w) { w->array = array; w->key = key; w->index = index; }
    return s;
}

static gf_status check_array(const float *a, long n, int nonneg, const char *name, gf_mix_fault *w)
{
    for (long i = 0; i < n; ++i) {
        if (!isfinite(a[i])) return fault(w, GF_ERR_NANINF, name, NULL, i);
        if (nonneg && a[i] < 0.0f) return fault(w, GF_ERR_ARG, name, NULL, i);
    }
    return GF_OK;
}

/* The sizes and scalar settings of a description, not its arrays. */
static gf_status gf_mix_check_settings(const gf_flow_desc *d, gf_mix_fault *w)
{
    if (!d) return fault(w, GF_ERR_ARG, NULL, "desc", -1);
    if (d->nx < 2 || d->nx > 1 << 16) return fault(w, GF_ERR_ARG, NULL, "nx", -1);
    if (d->ny < 2 || d->ny > 1 << 16) return fault(w, GF_ERR_ARG, NULL, "ny", -1);
    if (d->frames < 1 || d->frames > 1 << 16) return fault(w, GF_ERR_ARG, NULL, "frames", -1);
    if (!(d->cx > 0.0f) || !isfinite(d->cx)) return fault(w, GF_ERR_ARG, NULL, "cx", -1);
    if (!(d->cy > 0.0f) || !isfinite(d->cy)) return fault(w, GF_ERR_ARG, NULL, "cy", -1);
    if (!(d->period > 0.0f) || !isfinite(d->period)) return fault(w, GF_ERR_ARG, NULL, "period", -1);
    if (!(d->rho_min >= 0.0f) || !isfinite(d->rho_min)) return fault(w, GF_ERR_ARG, NULL, "rho_min", -1);
    if (!(d->diffusivity >= 0.0f) || !isfinite(d->diffusivity)) return fault(w, GF_ERR_ARG, NULL, "diffusivity", -1);
    if (!GF_HAVE_NOISE && (d->diffusivity > 0.0f || d->diff))   /* compiled out (-Dnoise=false) */
        return fault(w, GF_ERR_ARG, NULL, "diffusivity", -1);
    if (!(d->sample_cell > 0.0f) || !isfinite(d->sample_cell)) return fault(w, GF_ERR_ARG, NULL, "sample_cell", -1);
    if (d->interp != GF_MIX_BILINEAR && d->interp != GF_MIX_CONSERVATIVE) return fault(w, GF_ERR_ARG, NULL, "interp", -1);
    if ((double)d->nx * d->ny * d->frames > 1e9) return fault(w, GF_ERR_ARG, NULL, "frames", -1);
    if (gf_mix_sample_cells(d->nx * d->cx, d->ny * d->cy, d->sample_cell) < 1)
        return fault(w, GF_ERR_ARG, NULL, "sample_cell", -1);
    return GF_OK;
}

gf_status gf_mix_check(const gf_flow_desc *d, gf_mix_fault *w)
{
    gf_status s0 = gf_mix_check_settings(d, w);
    if (s0 != GF_OK) return s0;
    if (!d->vx) return fault(w, GF_ERR_ARG, "vx", NULL, -1);
    if (!d->vy) return fault(w, GF_ERR_ARG, "vy", NULL, -1);
    const long n = (long)d->nx * d->ny * d->frames;
    gf_status s;
    if ((s = check_array(d->vx, n, 0, "vx", w)) != GF_OK) return s;
    if ((s = check_array(d->vy, n, 0, "vy", w)) != GF_OK) return s;
    if (d->rho && (s = check_array(d->rho, n, 1, "rho", w)) != GF_OK) return s;
    if (d->diff && (s = check_array(d->diff, (long)d->nx * d->ny, 1, "diff", w)) != GF_OK) return s;
    if (w) { w->array = NULL; w->key = NULL; w->index = -1; }
    return GF_OK;
}


static void layout(gf_arena *a, gf_mixer **m, const gf_flow_desc *d)
{
    const size_t pad = (size_t)(d->nx + 2) * (d->ny + 2);
    const size_t nu = (size_t)(d->nx + 1) * (d->ny + 2), nv = (size_t)(d->nx + 2) * (d->ny + 1);
    const size_t cells = (size_t)d->nx * d->ny;
    const long ncell = gf_mix_sample_cells(d->nx * d->cx, d->ny * d->cy, d->sample_cell);
    gf_mixer *mm = GF_TAKE(a, gf_mixer, 1);
    float *u = GF_TAKE(a, float, nu * d->frames);
    float *v = GF_TAKE(a, float, nv * d->frames);
    float *bu = GF_TAKE(a, float, nu);
    float *bv = GF_TAKE(a, float, nv);
    float *drx = GF_TAKE(a, float, pad);
    float *dry = GF_TAKE(a, float, pad);
    float *sig = GF_TAKE(a, float, pad);
    double *wcum = GF_TAKE(a, double, cells);
    const size_t fxs = (size_t)(d->nx + 1) * d->ny, fys = (size_t)d->nx * (d->ny + 1);
    float *mfu = GF_TAKE(a, float, fxs), *mru = GF_TAKE(a, float, fxs);
    float *mfv = GF_TAKE(a, float, fys), *mrv = GF_TAKE(a, float, fys);
    int *counts = GF_TAKE(a, int, (size_t)2 * (ncell > 0 ? ncell : 1));
    float *work = GF_TAKE(a, float, (size_t)6 * CHUNK);
    float *ftle = GF_TAKE(a, float, (size_t)(CHUNK / FTLE_PTS) * FTLE_FLOATS);
    if (!mm) { *m = NULL; return; }
    mm->u = u; mm->v = v; mm->bu = bu; mm->bv = bv; mm->drx = drx; mm->dry = dry; mm->sig = sig;
    mm->wcum = wcum; mm->mfu = mfu; mm->mfv = mfv; mm->mru = mru; mm->mrv = mrv; mm->counts = counts; mm->work = work; mm->ftle = ftle;
    mm->nu = nu; mm->nv = nv;
    *m = mm;
}

size_t gf_mix_bytes_plan(const gf_flow_desc *d)
{
    if (gf_mix_check_settings(d, NULL) != GF_OK) return 0;   /* the arrays are not read */
    gf_arena a = gf_arena_plan();
    gf_mixer *m;
    layout(&a, &m, d);
    return gf_arena_bytes(&a);
}

size_t gf_mix_bytes(const gf_flow_desc *d)
{
    if (gf_mix_check(d, NULL) != GF_OK) return 0;
    gf_arena a = gf_arena_plan();
    gf_mixer *m;
    layout(&a, &m, d);
    return gf_arena_bytes(&a);
}

/* ---- set-up ------------------------------------------------------------- */

static inline float rho_at(const gf_flow_desc *d, long i) { return d->rho ? d->rho[i] : 1.0f; }

/* Density of frame k's cell c as the flux sees it: 0 in an empty cell. */
static inline float flux_rho(const gf_flow_desc *d, long i)
{
    float r = rho_at(d, i);
    return r >= d->rho_min && r > 0.0f ? r : 0.0f;
}

/* Fills the empty cells of one frame (mark 0) of the cell arrays u, v
 * (nx x ny) with the mean of their filled 4-neighbours, layer by layer; a
 * layer reads only cells filled before it. */
static void fill_frame(float *u, float *v, uint16_t *mark, int nx, int ny, int32_t *queue)
{
    const int n = nx * ny;
    int any = 0;
    for (int i = 0; i < n; ++i) any |= mark[i];
    if (!any) {
        for (int i = 0; i < n; ++i) u[i] = v[i] = 0.0f;
        return;
    }
    /* breadth first: layer L holds the empty cells next to layer L - 1
     * (layer 1: the filled cells), in queue[lo, hi); each takes the mean of
     * its neighbours of the layers before, which are final by then */
    static const int di[4] = { -1, 1, 0, 0 }, dj[4] = { 0, 0, -1, 1 };
    int hi = 0;
    for (int c = 0; c < n; ++c)
        if (mark[c]) queue[hi++] = c;
    int lo = 0;
    for (int layer = 2; layer < nx + ny + 3 && layer < 65535 && lo < hi; ++layer) {
        const int end = hi;
        for (int q = lo; q < end; ++q) {
            const int c = queue[q], i = c % nx, j = c / nx;
            for (int e = 0; e < 4; ++e) {
                const int a = i + di[e], b = j + dj[e];
                if (a < 0 || a >= nx || b < 0 || b >= ny || mark[b * nx + a]) continue;
                mark[b * nx + a] = (uint16_t)layer;
                queue[hi++] = b * nx + a;
            }
        }
        lo = end;
        for (int q = lo; q < hi; ++q) {
            const int c = queue[q], i = c % nx, j = c / nx;
            float su = 0.0f, sv = 0.0f;
            int k = 0;
            for (int e = 0; e < 4; ++e) {
                const int a = i + di[e], b = j + dj[e];
                if (a < 0 || a >= nx || b < 0 || b >= ny) continue;
                const int mk = mark[b * nx + a];
                if (mk == 0 || mk >= layer) continue;
                su += u[b * nx + a];
                sv += v[b * nx + a];
                ++k;
            }
            u[c] = su / (float)k;   /* k >= 1: c was reached from the layer before */
            v[c] = sv / (float)k;
        }
    }
}

/* Faces of frame k from its filled cell velocities uc, vc and densities:
 * the mass-weighted mean of the two cells (the plain mean where both are
 * empty), 0 on the walls, ghost rows / columns along the walls repeated. */
static void faces_of(gf_mixer *m, const gf_flow_desc *d, int k, const float *uc, const float *vc)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    const long off = (long)k * nx * ny;
    float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            float val = 0.0f;
            if (i > 0 && i < nx) {
                const int l = j * nx + i - 1, r = l + 1;
                const float rl = flux_rho(d, off + l), rr = flux_rho(d, off + r);
                val = rl + rr > 0.0f ? (rl * uc[l] + rr * uc[r]) / (rl + rr) : 0.5f * (uc[l] + uc[r]);
            }
            u[(j + 1) * su + i] = val;
        }
    for (int i = 0; i <= nx; ++i) { u[i] = u[su + i]; u[(ny + 1) * su + i] = u[ny * su + i]; }
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i < nx; ++i) {
            float val = 0.0f;
            if (j > 0 && j < ny) {
                const int b = (j - 1) * nx + i, t = b + nx;
                const float rb = flux_rho(d, off + b), rt = flux_rho(d, off + t);
                val = rb + rt > 0.0f ? (rb * vc[b] + rt * vc[t]) / (rb + rt) : 0.5f * (vc[b] + vc[t]);
            }
            v[j * sv + i + 1] = val;
        }
    for (int j = 0; j <= ny; ++j) { v[j * sv] = v[j * sv + 1]; v[j * sv + nx + 1] = v[j * sv + nx]; }
}

/* Ghost layer of a padded grid: odd (negated) across the walls normal to
 * the component, even along the others. */
static void ghosts(float *g, int nx, int ny, int odd_x, int odd_y)
{
    const int pxs = nx + 2;
    const float sx = odd_x ? -1.0f : 1.0f, sy = odd_y ? -1.0f : 1.0f;
    for (int j = 1; j <= ny; ++j) {
        g[j * pxs] = sx * g[j * pxs + 1];
        g[j * pxs + nx + 1] = sx * g[j * pxs + nx];
    }
    for (int i = 0; i < pxs; ++i) {
        g[i] = sy * g[pxs + i];
        g[(ny + 1) * pxs + i] = sy * g[ny * pxs + i];
    }
}

/* ---- mass-consistent mean flow ------------------------------------------ */

/* Period-mean mass flux through every face (fu: x-faces as u, fv: y-faces
 * as v, plain (nx + 1) x ny and nx x (ny + 1) arrays) and the face
 * densities (ru, rv), from the face velocities and the cells' densities. */
/* Adds frame k's mass flux and face densities to fu, fv, ru, rv. */
static void flux_frame(const gf_mixer *m, const gf_flow_desc *d, int k, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    const size_t cells = (size_t)nx * ny;
    const float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    const long off = (long)(k * cells);
    for (int j = 0; j < ny; ++j)
        for (int i = 1; i < nx; ++i) {
            const float r = 0.5f * (flux_rho(d, off + j * nx + i - 1) + flux_rho(d, off + j * nx + i));
            ru[j * su + i] += r;
            fu[j * su + i] += r * u[(j + 1) * su + i];
        }
    for (int j = 1; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const float r = 0.5f * (flux_rho(d, off + (j - 1) * nx + i) + flux_rho(d, off + j * nx + i));
            rv[j * nx + i] += r;
            fv[j * nx + i] += r * v[j * sv + i + 1];
        }
}

static void flux_zero(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny;
    for (int q = 0; q < (nx + 1) * ny; ++q) fu[q] = ru[q] = 0.0f;
    for (int q = 0; q < nx * (ny + 1); ++q) fv[q] = rv[q] = 0.0f;
}

static void flux_scale(const gf_mixer *m, float *fu, float *fv, float *ru, float *rv)
{
    const int nx = m->nx, ny = m->ny;
    const float f = 1.0f / (float)m->frames;
    for (int q = 0; q < (nx + 1) * ny; ++q) { fu[q] *= f; ru[q] *= f; }
    for (int q = 0; q < nx * (ny + 1); ++q) { fv[q] *= f; rv[q] *= f; }
}

static void mean_flux(const gf_mixer *m, const gf_flow_desc *d, float *fu, float *fv, float *ru, float *rv)
{
    flux_zero(m, fu, fv, ru, rv);
    for (int k = 0; k < m->frames; ++k) flux_frame(m, d, k, fu, fv, ru, rv);
    flux_scale(m, fu, fv, ru, rv);
}

/* Divergence of face fluxes fu, fv per cell into out. */
static void divergence(const gf_mixer *m, const float *fu, const float *fv, float *out)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            out[j * nx + i] = (fu[j * su + i + 1] - fu[j * su + i]) / m->cx + (fv[(j + 1) * nx + i] - fv[j * nx + i]) / m->cy;
}

/* rms divergence of the period-mean mass flux, relative to the mean |flux|
 * over a cell: 0 for a flow that keeps the tracers' density. The noise
 * grids serve as scratch (called before they are set). */
static float flux_divergence_norm(gf_mixer *m, const float *fu, const float *fv)
{
    const int nx = m->nx, ny = m->ny;
    float *dv = m->bv;
    divergence(m, fu, fv, dv);
    double s2 = 0.0, f = 0.0;
    for (int q = 0; q < nx * ny; ++q) s2 += (double)dv[q] * dv[q];
    for (int q = 0; q < (nx + 1) * ny; ++q) f += fabs((double)fu[q]);
    for (int q = 0; q < nx * (ny + 1); ++q) f += fabs((double)fv[q]);
    const double h = m->cx < m->cy ? m->cx : m->cy, faces = (double)(nx + 1) * ny + (double)nx * (ny + 1);
    return f > 0.0 ? (float)(sqrt(s2 / (nx * ny)) / (f / faces / h)) : 0.0f;
}

static float mean_flux_divergence(gf_mixer *m, const gf_flow_desc *d)
{
    float *fu = m->sig, *fv = m->drx, *ru = m->dry, *rv = m->bu;
    mean_flux(m, d, fu, fv, ru, rv);
    return flux_divergence_norm(m, fu, fv);
}

/* A potential phi per cell with div(rho_f grad phi) = div <rho u> (rho_f
 * the faces' period-mean density, at least 1e-3 of its largest value so
 * that empty regions stay coupled; no flux through the walls), by conjugate
 * gradients with a diagonal preconditioner; grad phi on every face is then
 * taken off every frame's face velocity, and the period-mean flux keeps a
 * divergence only next to faces below the 1e-3 floor. Returns the
 * iterations. */
static int project_flow(gf_mixer *m, const gf_flow_desc *d)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    const size_t cells = (size_t)nx * ny;
    /* scratch: face fluxes and densities first, then the solver's vectors */
    float *ru = m->sig, *rv = m->drx, *fu = m->dry, *fv = m->bu, *r = m->bv;
    mean_flux(m, d, fu, fv, ru, rv);
    divergence(m, fu, fv, r);
    float *phi = fu, *p = fv;
    float rmax = 0.0f;
    for (int k = 0; k < (nx + 1) * ny; ++k) rmax = ru[k] > rmax ? ru[k] : rmax;
    for (int k = 0; k < nx * (ny + 1); ++k) rmax = rv[k] > rmax ? rv[k] : rmax;
    const float eps = rmax > 0.0f ? 1e-3f * rmax : 1.0f;
    for (int k = 0; k < (nx + 1) * ny; ++k) ru[k] = ru[k] > eps ? ru[k] : eps;
    for (int k = 0; k < nx * (ny + 1); ++k) rv[k] = rv[k] > eps ? rv[k] : eps;
    const float ix2 = 1.0f / (m->cx * m->cx), iy2 = 1.0f / (m->cy * m->cy);
    /* A phi = -div(rho_f grad phi) (the wall faces carry none), b = -div F with its mean removed */
#define AW(i, j) ((i) > 0 ? ru[(j) * su + (i)] * ix2 : 0.0f)
#define AE(i, j) ((i) < nx - 1 ? ru[(j) * su + (i) + 1] * ix2 : 0.0f)
#define AS(i, j) ((j) > 0 ? rv[(j) * nx + (i)] * iy2 : 0.0f)
#define AN(i, j) ((j) < ny - 1 ? rv[((j) + 1) * nx + (i)] * iy2 : 0.0f)
    double mean = 0.0;
    for (size_t c = 0; c < cells; ++c) mean += r[c];
    mean /= (double)cells;
    double rr0 = 0.0;
    for (size_t c = 0; c < cells; ++c) {
        r[c] = -(r[c] - (float)mean);
        phi[c] = 0.0f;
        rr0 += (double)r[c] * r[c];
    }
    if (!(rr0 > 0.0)) return 0;
    /* one more vector (A p, then z): the build's period-mean flux, whose
     * divergence is taken before the projection (not the seeding weights:
     * gf_mix_build_frame has summed them into wcum already) */
    float *aq = m->mfu;
    double rz = 0.0;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const int c = j * nx + i;
            p[c] = r[c] / (AW(i, j) + AE(i, j) + AS(i, j) + AN(i, j));
            rz += (double)r[c] * p[c];
        }
    int it = 0;
    const int max_it = 4 * (int)cells;
    for (; it < max_it; ++it) {
        double pq = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int c = j * nx + i;
                float a = 0.0f;
                if (i > 0) a += AW(i, j) * (p[c] - p[c - 1]);
                if (i < nx - 1) a += AE(i, j) * (p[c] - p[c + 1]);
                if (j > 0) a += AS(i, j) * (p[c] - p[c - nx]);
                if (j < ny - 1) a += AN(i, j) * (p[c] - p[c + nx]);
                aq[c] = a;
                pq += (double)p[c] * a;
            }
        if (!(pq > 0.0)) break;
        const float alpha = (float)(rz / pq);
        double rr = 0.0;
        for (size_t c = 0; c < cells; ++c) {
            phi[c] += alpha * p[c];
            r[c] -= alpha * aq[c];
            rr += (double)r[c] * r[c];
        }
        if (rr <= 1e-12 * rr0) { ++it; break; }
        double rz1 = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int c = j * nx + i;
                aq[c] = r[c] / (AW(i, j) + AE(i, j) + AS(i, j) + AN(i, j));   /* z */
                rz1 += (double)r[c] * aq[c];
            }
        const float beta = (float)(rz1 / rz);
        rz = rz1;
        for (size_t c = 0; c < cells; ++c) p[c] = aq[c] + beta * p[c];
    }
#undef AW
#undef AE
#undef AS
#undef AN
    for (int k = 0; k < m->frames; ++k) {
        float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
        for (int j = 0; j < ny; ++j)
            for (int i = 1; i < nx; ++i) u[(j + 1) * su + i] -= (phi[j * nx + i] - phi[j * nx + i - 1]) / m->cx;
        for (int i = 0; i <= nx; ++i) { u[i] = u[su + i]; u[(ny + 1) * su + i] = u[ny * su + i]; }
        for (int j = 1; j < ny; ++j)
            for (int i = 0; i < nx; ++i) v[j * sv + i + 1] -= (phi[j * nx + i] - phi[(j - 1) * nx + i]) / m->cy;
        for (int j = 0; j <= ny; ++j) { v[j * sv] = v[j * sv + 1]; v[j * sv + nx + 1] = v[j * sv + nx]; }
    }
    return it;
}

void gf_mix_projection(const gf_mixer *m, int *iterations, float *div_before, float *div_after)
{
    if (iterations) *iterations = m ? m->proj_iters : 0;
    if (div_before) *div_before = m ? m->div_before : 0.0f;
    if (div_after) *div_after = m ? m->div_after : 0.0f;
}

static gf_status check_frame(const gf_flow_desc *d, int k, gf_mix_fault *w)
{
    const long cells = (long)d->nx * d->ny, off = (long)k * cells;
    const float *arr[3] = { d->vx, d->vy, d->rho };
    static const char *const name[3] = { "vx", "vy", "rho" };
    for (int q = 0; q < 3; ++q) {
        if (!arr[q]) continue;
        gf_status s = check_array(arr[q] + off, cells, q == 2, name[q], w);
        if (s != GF_OK) { if (w) w->index += off; return s; }
    }
    return GF_OK;
}

gf_status gf_mix_build_start(gf_mixer **out, const gf_flow_desc *d, void *buf, size_t size, gf_mix_fault *where)
{
    if (!out || !buf) return fault(where, GF_ERR_ARG, NULL, out ? "buf" : "out", -1);
    *out = NULL;
    gf_status s = gf_mix_check_settings(d, where);
    if (s != GF_OK) return s;
    if (!d->vx) return fault(where, GF_ERR_ARG, "vx", NULL, -1);
    if (!d->vy) return fault(where, GF_ERR_ARG, "vy", NULL, -1);
    if (d->diff && (s = check_array(d->diff, (long)d->nx * d->ny, 1, "diff", where)) != GF_OK) return s;
    gf_arena a = gf_arena_make(buf, size);
    gf_mixer *m;
    layout(&a, &m, d);
    if (a.overflow || !m) return fault(where, GF_ERR_CAPACITY, NULL, "size", -1);
    const int nx = d->nx, ny = d->ny;
    m->nx = nx; m->ny = ny; m->frames = d->frames; m->px = nx + 2; m->py = ny + 2;
    m->cx = d->cx; m->cy = d->cy; m->icx = 1.0f / d->cx; m->icy = 1.0f / d->cy;
    m->width = nx * d->cx; m->height = ny * d->cy; m->period = d->period;
    m->sample = d->sample_cell;
    m->conservative = d->interp == GF_MIX_CONSERVATIVE;
    m->blended = NAN;
    m->rng = gf_rng_seed(d->seed);
    m->umax = m->max_u = m->max_v = 0.0f;
    m->built = 0;
    flux_zero(m, m->mfu, m->mfv, m->mru, m->mrv);
    for (long c = 0; c < (long)nx * ny; ++c) m->wcum[c] = 0.0;
    *out = m;
    return fault(where, GF_OK, NULL, NULL, -1);
}

/* Frame k: velocities copied, empty cells filled, averaged onto the faces;
 * its share of the period-mean flux, of the largest speed and of the
 * density weights. The fill's marks (a 16-bit layer number per cell), the
 * cell arrays and the fill's queue borrow the noise grids and bu, free
 * until the finish. */
gf_status gf_mix_build_frame(gf_mixer *m, const gf_flow_desc *d, gf_mix_fault *where)
{
    if (!m || !d || d->nx != m->nx || d->ny != m->ny || d->frames != m->frames || m->built >= m->frames)
        return fault(where, GF_ERR_ARG, NULL, m && m->built >= m->frames ? "frames" : "desc", -1);
    const int k = m->built, nx = m->nx, ny = m->ny;
    gf_status s = check_frame(d, k, where);
    if (s != GF_OK) return s;
    const size_t cells = (size_t)nx * ny;
    const long off = (long)k * (long)cells;
    uint16_t *mark = (uint16_t *)(void *)m->drx;   /* pad floats >= 2 cells bytes */
    float *uc = m->sig, *vc = m->dry;
    for (size_t c = 0; c < cells; ++c) {
        const int filled = flux_rho(d, off + (long)c) > 0.0f;
        mark[c] = (uint16_t)filled;
        uc[c] = filled ? d->vx[off + (long)c] : 0.0f;
        vc[c] = filled ? d->vy[off + (long)c] : 0.0f;
    }
    fill_frame(uc, vc, mark, nx, ny, (int32_t *)(void *)m->bu);   /* bu: nu >= cells floats */
    faces_of(m, d, k, uc, vc);
    flux_frame(m, d, k, m->mfu, m->mfv, m->mru, m->mrv);
    const float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    for (size_t c = 0; c < m->nu; ++c) m->max_u = fabsf(u[c]) > m->max_u ? fabsf(u[c]) : m->max_u;
    for (size_t c = 0; c < m->nv; ++c) m->max_v = fabsf(v[c]) > m->max_v ? fabsf(v[c]) : m->max_v;
    for (size_t c = 0; c < cells; ++c) {
        float q = rho_at(d, off + (long)c);
        if (q >= d->rho_min) m->wcum[c] += q;
    }
    m->built = k + 1;
    return fault(where, GF_OK, NULL, NULL, -1);
}
/* The period-mean parts: the mean flux's divergence (and the projection
 * when asked), the largest speed, the seeding weights and the noise. */
gf_status gf_mix_build_finish(gf_mixer *m, const gf_flow_desc *d, gf_mix_fault *where)
{
    if (!m || !d || d->nx != m->nx || d->ny != m->ny || d->frames != m->frames || m->built != m->frames)
        return fault(where, GF_ERR_ARG, NULL, m && m->built != m->frames ? "frames" : "desc", -1);
    const int nx = m->nx, ny = m->ny, pxs = nx + 2;
    const size_t pad = (size_t)pxs * (ny + 2), cells = (size_t)nx * ny;
    flux_scale(m, m->mfu, m->mfv, m->mru, m->mrv);
    m->proj_iters = 0;
    m->div_before = m->div_after = flux_divergence_norm(m, m->mfu, m->mfv);
    if (d->project) {
        m->proj_iters = project_flow(m, d);
        m->div_after = mean_flux_divergence(m, d);
        float umax = 0.0f, vmax = 0.0f;
        for (size_t c = 0; c < m->nu * d->frames; ++c) umax = fabsf(m->u[c]) > umax ? fabsf(m->u[c]) : umax;
        for (size_t c = 0; c < m->nv * d->frames; ++c) vmax = fabsf(m->v[c]) > vmax ? fabsf(m->v[c]) : vmax;
        m->max_u = umax;
        m->max_v = vmax;
    }
    m->umax = sqrtf(m->max_u * m->max_u + m->max_v * m->max_v);

    /* frame-averaged density of the filled cells (summed frame by frame):
     * seeding weights */
    double tot = 0.0;
    for (size_t c = 0; c < cells; ++c) {
        tot += m->wcum[c] / d->frames;
        m->wcum[c] = tot;
    }

    /* noise: sig = sqrt(2 D), drift = grad(rho D) / rho, limited to 2 D / cell */
    float *rd = m->bu, *dd = m->bv;    /* rho and D per interior cell, scratch */
    m->noise = 0;
    for (size_t c = 0; c < cells; ++c) {
        rd[c] = (float)((c ? m->wcum[c] - m->wcum[c - 1] : m->wcum[0]));
        dd[c] = d->diff ? d->diff[c] : d->diffusivity;
        if (dd[c] > 0.0f) m->noise = 1;
    }
    memset(m->drx, 0, pad * sizeof(float));
    memset(m->dry, 0, pad * sizeof(float));
    memset(m->sig, 0, pad * sizeof(float));
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const int c = j * nx + i;
            const float D = dd[c], r = rd[c];
            m->sig[(j + 1) * pxs + i + 1] = sqrtf(2.0f * D);
            if (!(r > 0.0f) || !(D > 0.0f)) continue;
            const int il = i > 0 ? i - 1 : i, ir = i < nx - 1 ? i + 1 : i;
            const int jb = j > 0 ? j - 1 : j, jt = j < ny - 1 ? j + 1 : j;
            float gx = (ir > il) ? (rd[j * nx + ir] * dd[j * nx + ir] - rd[j * nx + il] * dd[j * nx + il])
                                       / ((float)(ir - il) * d->cx * r) : 0.0f;
            float gy = (jt > jb) ? (rd[jt * nx + i] * dd[jt * nx + i] - rd[jb * nx + i] * dd[jb * nx + i])
                                       / ((float)(jt - jb) * d->cy * r) : 0.0f;
            const float lx = 2.0f * D / d->cx, ly = 2.0f * D / d->cy;
            m->drx[(j + 1) * pxs + i + 1] = gx > lx ? lx : (gx < -lx ? -lx : gx);
            m->dry[(j + 1) * pxs + i + 1] = gy > ly ? ly : (gy < -ly ? -ly : gy);
        }
    ghosts(m->drx, nx, ny, 0, 0);
    ghosts(m->dry, nx, ny, 0, 0);
    ghosts(m->sig, nx, ny, 0, 0);
    m->built = m->frames + 1;
    return fault(where, GF_OK, NULL, NULL, -1);
}

gf_status gf_mix_init(gf_mixer **out, const gf_flow_desc *d, void *buf, size_t size, gf_mix_fault *where)
{
    if (!out || !buf) return fault(where, GF_ERR_ARG, NULL, out ? "buf" : "out", -1);
    *out = NULL;
    gf_mixer *m = NULL;
    gf_status s = gf_mix_check(d, where);   /* every array before anything is placed */
    if (s == GF_OK) s = gf_mix_build_start(&m, d, buf, size, where);
    for (int k = 0; s == GF_OK && k < d->frames; ++k) s = gf_mix_build_frame(m, d, where);
    if (s == GF_OK) s = gf_mix_build_finish(m, d, where);
    if (s == GF_OK) *out = m;
    return s;
}

void gf_mix_extent(const gf_mixer *m, float *width, float *height)
{
    if (width) *width = m ? m->width : 0.0f;
    if (height) *height = m ? m->height : 0.0f;
}

float gf_mix_max_speed(const gf_mixer *m) { return m ? m->umax : 0.0f; }

int gf_mix_steps_per_period(const gf_mixer *m)
{
    if (!m) return 0;
    double c = m->cx < m->cy ? m->cx : m->cy;
    double s = ceil(m->umax * (double)m->period / (0.25 * c));
    if (s < 4) s = 4;
    if (s > 1e6) s = 1e6;
    return (int)s;
}

float gf_mix_enskog_diffusivity(float phi, float T, float diameter)
{
    if (!(phi > 0.0f) || !(T > 0.0f) || !(diameter > 0.0f) || phi >= 1.0f) return 0.0f;
    /* Enskog self-diffusion of hard disks, D = sigma sqrt(pi T) / (8 phi chi),
     * with the contact value chi = (1 - 7 phi / 16) / (1 - phi)^2 */
    float chi = (1.0f - 7.0f * phi / 16.0f) / ((1.0f - phi) * (1.0f - phi));
    return diameter * sqrtf(3.14159265f * T) / (8.0f * phi * chi);
}

/* ---- interpolation ------------------------------------------------------ */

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

/* out[k] = padded grid g at (x[k], y[k]), bilinear between its nodes and
 * clamped into the container; written so that the compiler gathers (nothing
 * it stores can alias what it reads). */
static void interp_block(grid_geom q, const float *restrict g, const float *restrict x, const float *restrict y,
                         float *restrict out, int n)
{
    for (int k = 0; k < n; ++k) {
        float gx = x[k] * q.icx + q.ox, gy = y[k] * q.icy + q.oy;
        gx = gx < q.lox ? q.lox : (gx > q.hix ? q.hix : gx);
        gy = gy < q.loy ? q.loy : (gy > q.hiy ? q.hiy : gy);
        int i = (int)gx, j = (int)gy;
        i = i > q.imax ? q.imax : i;
        j = j > q.jmax ? q.jmax : j;
        const float fx = (gx - (float)i) * q.tx, fy = (gy - (float)j) * q.ty;
        const int c = j * q.px + i;
        const float lo = g[c] + fx * (g[c + 1] - g[c]);
        const float hi = g[c + q.px] + fx * (g[c + q.px + 1] - g[c + q.px]);
        out[k] = lo + fy * (hi - lo);
    }
}

/* Frames around time t and the weight of the later one. */
static void phase_of(const gf_mixer *m, double t, int *k0, int *k1, float *a)
{
    if (m->frames == 1) { *k0 = *k1 = 0; *a = 0.0f; return; }
    double s = t / m->period * m->frames - 0.5;
    double fl = floor(s);
    long k = (long)fmod(fl, (double)m->frames);
    if (k < 0) k += m->frames;
    *k0 = (int)k;
    *k1 = (int)((k + 1) % m->frames);
    *a = (float)(s - fl);
}

void gf_mix_velocity(const gf_mixer *m, float x, float y, double t, float *vx, float *vy)
{
    int k0, k1;
    float a;
    phase_of(m, t, &k0, &k1, &a);
    const float *u0 = m->u + k0 * m->nu, *u1 = m->u + k1 * m->nu, *v0 = m->v + k0 * m->nv, *v1 = m->v + k1 * m->nv;
    const grid_geom qu = geom_of(m, 1), qv = geom_of(m, 2);
    float ua, ub, va, vb;
    interp_block(qu, u0, &x, &y, &ua, 1);
    interp_block(qu, u1, &x, &y, &ub, 1);
    interp_block(qv, v0, &x, &y, &va, 1);
    interp_block(qv, v1, &x, &y, &vb, 1);
    *vx = ua + a * (ub - ua);
    *vy = va + a * (vb - va);
}

/* Grids of the flow at time t: a frame itself, or the blend of two into
 * bu, bv (kept while t keeps its phase). */
static void flow_at(gf_mixer *m, double t, const float **gu, const float **gv)
{
    int k0, k1;
    float a;
    phase_of(m, t, &k0, &k1, &a);
    if (m->frames == 1 || a == 0.0f) { *gu = m->u + k0 * m->nu; *gv = m->v + k0 * m->nv; return; }
    double ph = fmod(t / m->period, 1.0);
    if (!(ph == m->blended)) {
        const float *u0 = m->u + k0 * m->nu, *u1 = m->u + k1 * m->nu, *v0 = m->v + k0 * m->nv, *v1 = m->v + k1 * m->nv;
        float *restrict bu = m->bu, *restrict bv = m->bv;
        for (size_t c = 0; c < m->nu; ++c) bu[c] = u0[c] + a * (u1[c] - u0[c]);
        for (size_t c = 0; c < m->nv; ++c) bv[c] = v0[c] + a * (v1[c] - v0[c]);
        m->blended = ph;
    }
    *gu = m->bu;
    *gv = m->bv;
}

/* ---- stepping ----------------------------------------------------------- */

static inline float keep_in(float x, float w)
{
    x = x < 0.0f ? -x : x;           /* reflect once, then clamp */
    x = x > w ? 2.0f * w - x : x;
    return x < 0.0f ? 0.0f : (x > w ? w : x);
}

/* One RK4 step of n <= CHUNK points from t over h. */
static void rk4_step(gf_mixer *m, float *restrict x, float *restrict y, int n, double t, float h)
{
    float *restrict sx = m->work, *restrict sy = sx + CHUNK;
    float *restrict kx = sy + CHUNK, *restrict ky = kx + CHUNK;
    float *restrict ax = ky + CHUNK, *restrict ay = ax + CHUNK;
    static const float cstage[4] = { 0.0f, 0.5f, 0.5f, 1.0f };
    static const float wstage[4] = { 1.0f, 2.0f, 2.0f, 1.0f };
    const float w = m->width, hh = m->height;
    const grid_geom qu = geom_of(m, 1), qv = geom_of(m, 2);
    for (int s = 0; s < 4; ++s) {
        const float *gu, *gv;
        flow_at(m, t + (double)cstage[s] * h, &gu, &gv);
        const float c = cstage[s] * h, ws = wstage[s];
        if (s == 0) {
            for (int i = 0; i < n; ++i) { sx[i] = x[i]; sy[i] = y[i]; }
        } else {
            for (int i = 0; i < n; ++i) {
                sx[i] = x[i] + c * kx[i];
                sy[i] = y[i] + c * ky[i];
            }
        }
        interp_block(qu, gu, sx, sy, kx, n);
        interp_block(qv, gv, sx, sy, ky, n);
        if (s == 0) {
            for (int i = 0; i < n; ++i) { ax[i] = kx[i]; ay[i] = ky[i]; }
        } else {
            for (int i = 0; i < n; ++i) { ax[i] += ws * kx[i]; ay[i] += ws * ky[i]; }
        }
    }
    const float h6 = h / 6.0f;
    for (int i = 0; i < n; ++i) {
        x[i] = keep_in(x[i] + h6 * ax[i], w);
        y[i] = keep_in(y[i] + h6 * ay[i], hh);
    }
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

static void noise_step(gf_mixer *m, float *restrict x, float *restrict y, int n, float h)
{
    float *restrict gx = m->work, *restrict gy = gx + CHUNK;
    float *restrict s = gy + CHUNK, *restrict dx = s + CHUNK, *restrict dy = dx + CHUNK;
    const float sh = sqrtf(h), w = m->width, hh = m->height;
    const grid_geom q = geom_of(m, 0);
    for (int i = 0; i < n; ++i) normal_pair(&m->rng, &gx[i], &gy[i]);
    interp_block(q, m->sig, x, y, s, n);
    interp_block(q, m->drx, x, y, dx, n);
    interp_block(q, m->dry, x, y, dy, n);
    for (int i = 0; i < n; ++i) {
        x[i] = keep_in(x[i] + dx[i] * h + s[i] * sh * gx[i], w);
        y[i] = keep_in(y[i] + dy[i] * h + s[i] * sh * gy[i], hh);
    }
}
#endif

/* a mixer whose build is not finished is refused as no mixer */
static int ready(const gf_mixer *m) { return m && m->built == m->frames + 1; }

static gf_status check_points(const gf_mixer *m, const float *x, const float *y, int n)
{
    if (!ready(m) || n < 0 || (n > 0 && (!x || !y))) return GF_ERR_ARG;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(y[i])) return GF_ERR_NANINF;
    return GF_OK;
}

/* Advances n <= CHUNK points from t0 over periods of steps each; with
 * periods = 1, steps s0 <= s < s1 of the period only. */
static void advect_chunk(gf_mixer *m, float *x, float *y, int n, double t0, int periods, int steps, int s0, int s1,
                         int noise)
{
    const double h = (double)m->period / steps;
    for (int p = 0; p < periods; ++p)
        for (int s = s0; s < s1; ++s) {
            const double t = t0 + (double)p * m->period + s * h;
            rk4_step(m, x, y, n, t, (float)h);
#if GF_HAVE_NOISE
            if (noise) noise_step(m, x, y, n, (float)h);
#else
            (void)noise;
#endif
        }
}

gf_status gf_mix_advect(gf_mixer *m, float *x, float *y, int n, double t0, int periods, int steps, int noise)
{
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (steps < 1 || periods < 0 || !isfinite(t0)) return GF_ERR_ARG;
    noise = noise && m->noise;
    /* keep_in first, so a start on or outside a wall is taken in */
    for (int i = 0; i < n; ++i) { x[i] = keep_in(x[i], m->width); y[i] = keep_in(y[i], m->height); }
    for (int c = 0; c < n; c += CHUNK) {
        int k = n - c < CHUNK ? n - c : CHUNK;
        advect_chunk(m, x + c, y + c, k, t0, periods, steps, 0, steps, noise);
    }
    return GF_OK;
}

gf_status gf_mix_advect_steps(gf_mixer *m, float *x, float *y, int n, double t0, int steps, int first, int last,
                              int noise)
{
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (steps < 1 || first < 0 || last < first || last > steps || !isfinite(t0)) return GF_ERR_ARG;
    noise = noise && m->noise;
    if (first == 0)
        for (int i = 0; i < n; ++i) { x[i] = keep_in(x[i], m->width); y[i] = keep_in(y[i], m->height); }
    for (int c = 0; c < n; c += CHUNK) {
        int k = n - c < CHUNK ? n - c : CHUNK;
        advect_chunk(m, x + c, y + c, k, t0, 1, steps, first, last, noise);
    }
    return GF_OK;
}

/* ---- seeding and colours ------------------------------------------------ */

gf_status gf_mix_seed(gf_mixer *m, float *x, float *y, int n)
{
    if (!ready(m) || n < 0 || (n > 0 && (!x || !y))) return GF_ERR_ARG;
    const size_t cells = (size_t)m->nx * m->ny;
    const double tot = m->wcum[cells - 1];
    if (!(tot > 0.0)) return GF_ERR_ARG;
    size_t c = 0;
    for (int k = 0; k < n; ++k) {
        double q = (k + 0.5) / n * tot;
        while (c + 1 < cells && m->wcum[c] <= q) ++c;
        const int i = (int)(c % (size_t)m->nx), j = (int)(c / (size_t)m->nx);
        x[k] = ((float)i + (float)gf_rng_uniform(&m->rng)) * m->cx;
        y[k] = ((float)j + (float)gf_rng_uniform(&m->rng)) * m->cy;
    }
    return GF_OK;
}

/* Height below which a fraction q of the tracers lie (bisection on counts). */
static float quantile_y(const gf_mixer *m, const float *y, int n, double q)
{
    float lo = 0.0f, hi = m->height;
    const double want = q * n;
    for (int it = 0; it < 40; ++it) {
        float mid = 0.5f * (lo + hi);
        long below = 0;
        for (int i = 0; i < n; ++i) below += y[i] < mid;
        if ((double)below < want) lo = mid; else hi = mid;
    }
    return 0.5f * (lo + hi);
}

gf_status gf_mix_colour_halves(const gf_mixer *m, const float *x, const float *y, int n, int axis, uint8_t *colour)
{
    return gf_mix_colour_bands(m, x, y, n, axis, 2, colour);
}

gf_status gf_mix_colour_bands(const gf_mixer *m, const float *x, const float *y, int n, int axis, int bands,
                              uint8_t *colour)
{
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (!colour || (axis != 0 && axis != 1) || bands < 2 || bands > 255) return GF_ERR_ARG;
    if (axis == 0) {
        for (int i = 0; i < n; ++i) {
            int b = (int)(x[i] / m->width * bands);
            colour[i] = (uint8_t)(b < 0 ? 0 : (b >= bands ? bands - 1 : b));
        }
        return GF_OK;
    }
    for (int i = 0; i < n; ++i) colour[i] = 0;
    for (int b = 1; b < bands; ++b) {
        const float cut = quantile_y(m, y, n, (double)b / bands);
        for (int i = 0; i < n; ++i)
            if (y[i] >= cut) colour[i] = (uint8_t)b;
    }
    return GF_OK;
}

/* ---- indices ------------------------------------------------------------ */

long gf_mix_sample_cells(float width, float height, float sample)
{
    if (!(width > 0.0f) || !(height > 0.0f) || !(sample > 0.0f) || !isfinite(width) || !isfinite(height)) return 0;
    double a = ceil((double)width / sample - 1e-6), b = ceil((double)height / sample - 1e-6);
    if (a < 1) a = 1;
    if (b < 1) b = 1;
    return a * b > 1e8 ? 0 : (long)(a * b);
}

gf_status gf_mix_indices_counted(const float *x, const float *y, const uint8_t *colour, int n, float width,
                                 float height, float sample, int *counts, double *lacey, double *segregation)
{
    const long ncell = gf_mix_sample_cells(width, height, sample);
    if (!x || !y || !colour || !counts || n < 2 || ncell < 1) return GF_ERR_ARG;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(y[i])) return GF_ERR_NANINF;
    const int scx = (int)ceil((double)width / sample - 1e-6) > 0 ? (int)ceil((double)width / sample - 1e-6) : 1;
    const int scy = (int)(ncell / scx);
    memset(counts, 0, (size_t)2 * ncell * sizeof(int));
    long ones = 0;
    const float is = 1.0f / sample;
    for (int i = 0; i < n; ++i) {
        int a = (int)(x[i] * is), b = (int)(y[i] * is);
        a = x[i] < 0.0f ? 0 : (a >= scx ? scx - 1 : a);
        b = y[i] < 0.0f ? 0 : (b >= scy ? scy - 1 : b);
        const long c = (long)b * scx + a;
        counts[2 * c] += 1;
        counts[2 * c + 1] += colour[i] != 0;
        ones += colour[i] != 0;
    }
    if (ones == 0 || ones == n) return GF_ERR_ARG;
    const double p = (double)ones / n;
    double s2 = 0.0;
    long occupied = 0;
    for (long c = 0; c < ncell; ++c) {
        const int k = counts[2 * c];
        if (!k) continue;
        ++occupied;
        const double ci = (double)counts[2 * c + 1] / k;
        s2 += k * (ci - p) * (ci - p);
    }
    s2 /= n;
    const double s0 = p * (1.0 - p), sr = s0 * (double)occupied / n;
    if (lacey) *lacey = s0 > sr ? (s0 - s2) / (s0 - sr) : 0.0;
    if (segregation) *segregation = s2 / s0;
    return GF_OK;
}

gf_status gf_mix_indices(gf_mixer *m, const float *x, const float *y, const uint8_t *colour, int n,
                         double *lacey, double *segregation)
{
    if (!ready(m)) return GF_ERR_ARG;
    return gf_mix_indices_counted(x, y, colour, n, m->width, m->height, m->sample, m->counts, lacey, segregation);
}

/* ---- finite-time Lyapunov exponents ------------------------------------ */

double gf_mix_ftle_threshold(int periods)
{
    return periods > 1 ? 2.0 * log((double)periods) / periods : INFINITY;
}

/* Places the four neighbours of each seed around its centre (point 0),
 * shifted inwards where a wall is nearer than delta. */
static void place_stencil(const gf_mixer *m, float *px, float *py, int ns, float delta)
{
    for (int s = 0; s < ns; ++s) {
        float *X = px + FTLE_PTS * s, *Y = py + FTLE_PTS * s;
        float xc = X[0], yc = Y[0];
        xc = xc < delta ? delta : (xc > m->width - delta ? m->width - delta : xc);
        yc = yc < delta ? delta : (yc > m->height - delta ? m->height - delta : yc);
        X[1] = xc + delta; Y[1] = Y[0];
        X[2] = xc - delta; Y[2] = Y[0];
        X[3] = X[0]; Y[3] = yc + delta;
        X[4] = X[0]; Y[4] = yc - delta;
    }
}

gf_status gf_mix_ftle(gf_mixer *m, const float *x, const float *y, int n, double t0, int periods, int steps,
                      float delta, float *lambda)
{
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    const float dmax = 0.5f * (m->width < m->height ? m->width : m->height);
    if (!lambda || periods < 1 || steps < 1 || !(delta > 0.0f) || !(delta < dmax) || !isfinite(t0)) return GF_ERR_ARG;
    /* the exponents of the smooth (bilinear) read of the same faces: the
     * conservative read jumps along faces, and a stencil straddling a jump
     * would take it for stretching */
    const int conservative = m->conservative;
    m->conservative = 0;
    m->blended = NAN;
    const int per = CHUNK / FTLE_PTS;
    float *px = m->ftle, *py = px + per * FTLE_PTS;
    float *mat = py + per * FTLE_PTS, *ex = mat + 4 * per, *ey = ex + per;
    double *lsum = (double *)(void *)(ey + per);   /* at 16 per floats from an aligned base */
    for (int c0 = 0; c0 < n; c0 += per) {
        const int ns = n - c0 < per ? n - c0 : per;
        for (int s = 0; s < ns; ++s) {
            px[FTLE_PTS * s] = keep_in(x[c0 + s], m->width);
            py[FTLE_PTS * s] = keep_in(y[c0 + s], m->height);
            mat[4 * s] = 1.0f; mat[4 * s + 1] = 0.0f; mat[4 * s + 2] = 0.0f; mat[4 * s + 3] = 1.0f;
            lsum[s] = 0.0;
        }
        for (int p = 0; p < periods; ++p) {
            place_stencil(m, px, py, ns, delta);
            for (int s = 0; s < ns; ++s) {
                ex[s] = px[FTLE_PTS * s + 1] - px[FTLE_PTS * s + 2];
                ey[s] = py[FTLE_PTS * s + 3] - py[FTLE_PTS * s + 4];
            }
            advect_chunk(m, px, py, ns * FTLE_PTS, t0 + (double)p * m->period, 1, steps, 0, steps, 0);
            for (int s = 0; s < ns; ++s) {
                const float *X = px + FTLE_PTS * s, *Y = py + FTLE_PTS * s;
                const float j00 = (X[1] - X[2]) / ex[s], j10 = (Y[1] - Y[2]) / ex[s];
                const float j01 = (X[3] - X[4]) / ey[s], j11 = (Y[3] - Y[4]) / ey[s];
                float *M = mat + 4 * s;
                const float a = j00 * M[0] + j01 * M[2], b = j00 * M[1] + j01 * M[3];
                const float c = j10 * M[0] + j11 * M[2], d = j10 * M[1] + j11 * M[3];
                float sc = fabsf(a);
                sc = fabsf(b) > sc ? fabsf(b) : sc;
                sc = fabsf(c) > sc ? fabsf(c) : sc;
                sc = fabsf(d) > sc ? fabsf(d) : sc;
                if (!(sc > 0.0f) || !isfinite(sc)) sc = 1.0f;
                M[0] = a / sc; M[1] = b / sc; M[2] = c / sc; M[3] = d / sc;
                lsum[s] += log((double)sc);
            }
        }
        for (int s = 0; s < ns; ++s) {
            const float *M = mat + 4 * s;
            /* largest singular value of M: sqrt of the largest eigenvalue of M^T M */
            const double a = (double)M[0] * M[0] + (double)M[2] * M[2];
            const double b = (double)M[0] * M[1] + (double)M[2] * M[3];
            const double d = (double)M[1] * M[1] + (double)M[3] * M[3];
            const double tr = 0.5 * (a + d), disc = sqrt(0.25 * (a - d) * (a - d) + b * b);
            const double ev = tr + disc;
            lambda[c0 + s] = (float)((0.5 * log(ev > 1e-300 ? ev : 1e-300) + lsum[s]) / periods);
        }
    }
    m->conservative = conservative;
    return GF_OK;
}
