/*
 * Mixer: finite-time Lyapunov exponents, from a five-point stencil around
 * every seed renewed each period.
 */
#include "mix_internal.h"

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

gf_status gf_mix_ftle(gf_mixer *m, const float *x, const float *y, int n, const gf_mix_ftle_desc *f, float *lambda)
{
    if (!f) return GF_ERR_ARG;
    const double t0 = f->t0;
    const int periods = f->periods, steps = f->steps;
    const float delta = f->delta;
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
            gf__mix_advect_chunk(m, px, py, ns * FTLE_PTS, t0 + (double)p * m->period, 1, steps, 0, steps, 0);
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
