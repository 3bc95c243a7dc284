/*
 * Mixer: the checks of a flow description, the layout of the caller's
 * buffer and its size (see mix_internal.h).
 */
#include "mix_internal.h"

/* ---- checks and layout ------------------------------------------------ */

/* The sizes and scalar settings of a description, not its arrays. */
gf_status gf__mix_check_settings(const gf_mix_flow_desc *d, gf_fault *w)
{
    if (!d) return fault(w, GF_ERR_ARG, "desc", -1, "a description (NULL given, or not the one the build started with)");
    if (d->nx < 2 || d->nx > 1 << 16) return fault(w, GF_ERR_ARG, "nx", -1, "an integer in 2 .. 65536");
    if (d->ny < 2 || d->ny > 1 << 16) return fault(w, GF_ERR_ARG, "ny", -1, "an integer in 2 .. 65536");
    if (d->frames < 1 || d->frames > 1 << 16) return fault(w, GF_ERR_ARG, "frames", -1, "an integer in 1 .. 65536");
    if (!(d->cx > 0.0f) || !isfinite(d->cx)) return fault(w, GF_ERR_ARG, "cx", -1, "a finite number > 0");
    if (!(d->cy > 0.0f) || !isfinite(d->cy)) return fault(w, GF_ERR_ARG, "cy", -1, "a finite number > 0");
    if (!(d->period > 0.0f) || !isfinite(d->period)) return fault(w, GF_ERR_ARG, "period", -1, "a finite number > 0");
    if (!(d->rho_min >= 0.0f) || !isfinite(d->rho_min)) return fault(w, GF_ERR_ARG, "rho_min", -1, "a finite number >= 0");
    if (!(d->diffusivity >= 0.0f) || !isfinite(d->diffusivity)) return fault(w, GF_ERR_ARG, "diffusivity", -1, "a finite number >= 0");
    if (!GF_HAVE_NOISE && (d->diffusivity > 0.0f || d->diff))   /* compiled out (-Dnoise=false) */
        return fault(w, GF_ERR_ARG, "diffusivity", -1, "0 (this build leaves the noise out, -Dnoise=false)");
    if (!(d->sample_cell > 0.0f) || !isfinite(d->sample_cell)) return fault(w, GF_ERR_ARG, "sample_cell", -1, "a finite number > 0, at most the container's width and height");
    if (d->interp != GF_MIX_BILINEAR && d->interp != GF_MIX_CONSERVATIVE) return fault(w, GF_ERR_ARG, "interp", -1, "GF_MIX_BILINEAR or GF_MIX_CONSERVATIVE");
    if ((double)d->nx * d->ny * d->frames > 1e9) return fault(w, GF_ERR_ARG, "frames", -1, "nx ny frames <= 1e9");
    if (gf_mix_sample_cells(d->nx * d->cx, d->ny * d->cy, d->sample_cell) < 1)
        return fault(w, GF_ERR_ARG, "sample_cell", -1, "a finite number > 0, at most the container's width and height");
    return GF_OK;
}

gf_status gf_mix_check(const gf_mix_flow_desc *d, gf_fault *w)
{
    gf_status s0 = gf__mix_check_settings(d, w);
    if (s0 != GF_OK) return s0;
    if (!d->vx) return fault(w, GF_ERR_ARG, "vx", -1, "an array of nx ny frames floats (NULL given)");
    if (!d->vy) return fault(w, GF_ERR_ARG, "vy", -1, "an array of nx ny frames floats (NULL given)");
    const long n = (long)d->nx * d->ny * d->frames;
    gf_status s;
    if ((s = check_array(d->vx, n, 0, "vx", w)) != GF_OK) return s;
    if ((s = check_array(d->vy, n, 0, "vy", w)) != GF_OK) return s;
    if (d->rho && (s = check_array(d->rho, n, 1, "rho", w)) != GF_OK) return s;
    if (d->diff && (s = check_array(d->diff, (long)d->nx * d->ny, 1, "diff", w)) != GF_OK) return s;
    return fault(w, GF_OK, NULL, -1, NULL);
}

void gf__mix_layout(gf_arena *a, gf_mixer **m, const gf_mix_flow_desc *d)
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

size_t gf_mix_bytes_plan(const gf_mix_flow_desc *d)
{
    if (gf__mix_check_settings(d, NULL) != GF_OK) return 0;   /* the arrays are not read */
    gf_arena a = gf_arena_plan();
    gf_mixer *m;
    gf__mix_layout(&a, &m, d);
    return gf_arena_bytes(&a);
}

size_t gf_mix_bytes(const gf_mix_flow_desc *d)
{
    if (gf_mix_check(d, NULL) != GF_OK) return 0;
    gf_arena a = gf_arena_plan();
    gf_mixer *m;
    gf__mix_layout(&a, &m, d);
    return gf_arena_bytes(&a);
}
