/*
 * The bed's collective motion: a random divergence-free displacement a
 * period (gf_mix_eddies, see mix.h).
 */
#include "mix_internal.h"

#if GF_HAVE_NOISE
/* Modes along a side of extent L: those with k length <= 4, at least one. */
static int modes(float L, float length)
{
    const float k = 4.0f * L / (3.14159265f * length);
    return k >= (float)GF_MIX_EDDY_MODES ? GF_MIX_EDDY_MODES : (int)k + 1;
}
/* The field of a period's draw at (x, y): bx = b n pi / H and by = b
 * (its x and y parts' coefficients), kxm = m pi / W, formed once a period. */
typedef struct eddy_field {
    int M, N;
    float W, H;
    const float *bx, *by, *kxm;
} eddy_field;
static void eddy_at(const eddy_field *f, float x, float y, float *dx, float *dy)
{
    const float pi = 3.14159265f;
    float sx[GF_MIX_EDDY_MODES], cx[GF_MIX_EDDY_MODES], sy[GF_MIX_EDDY_MODES], cy[GF_MIX_EDDY_MODES];
    /* sin and cos of the multiples by the angle-addition recurrence */
    const float ax = pi * x / f->W, ay = pi * y / f->H;
    const float s1x = sinf(ax), c1x = cosf(ax), s1y = sinf(ay), c1y = cosf(ay);
    sx[0] = s1x; cx[0] = c1x; sy[0] = s1y; cy[0] = c1y;
    for (int i = 1; i < f->M; ++i) { sx[i] = sx[i - 1] * c1x + cx[i - 1] * s1x; cx[i] = cx[i - 1] * c1x - sx[i - 1] * s1x; }
    for (int j = 1; j < f->N; ++j) { sy[j] = sy[j - 1] * c1y + cy[j - 1] * s1y; cy[j] = cy[j - 1] * c1y - sy[j - 1] * s1y; }
    float ox = 0.0f, oy = 0.0f;
    for (int i = 0; i < f->M; ++i) {
        const float *bxi = f->bx + i * GF_MIX_EDDY_MODES, *byi = f->by + i * GF_MIX_EDDY_MODES;
        float ux = 0.0f, uy = 0.0f;
        for (int j = 0; j < f->N; ++j) {
            ux += bxi[j] * cy[j];
            uy += byi[j] * sy[j];
        }
        ox += sx[i] * ux;
        oy -= f->kxm[i] * cx[i] * uy;
    }
    *dx = ox;
    *dy = oy;
}
#endif

gf_status gf_mix_eddies(const gf_mixer *m, float *x, float *y, int n, const gf_mix_eddy_desc *e, uint64_t period)
{
    if (!e) return GF_ERR_ARG;
    gf_status st = check_points(m, x, y, n);
    if (st != GF_OK) return st;
    if (!isfinite(e->msd) || !isfinite(e->length) || !isfinite(e->height) || !isfinite(e->ratio)) return GF_ERR_NANINF;
    if (e->msd < 0.0f || !(e->length > 0.0f) || !(e->height > 0.0f) || e->ratio < 0.0f || e->ratio > 1e4f)
        return GF_ERR_ARG;
    if (e->msd == 0.0f) return GF_OK;
#if GF_HAVE_NOISE
    const float W = m->width, H = e->height < m->height ? e->height : m->height, pi = 3.14159265f;
    /* the lengths along x and y: both e->length, or for a ratio their
     * geometric mean, stretched until the y part's mean square over the x
     * part's is the ratio (bisection on the stretch; the ratio grows with it) */
    float lx = e->length, ly = e->length;
    if (e->ratio > 0.0f) {
        double lo = -4.0, hi = 4.0;
        for (int it = 0; it < 48; ++it) {
            const double s = 0.5 * (lo + hi);
            const float tx = e->length * (float)exp(-s), ty = e->length * (float)exp(s);
            const int Mi = modes(W, tx), Ni = modes(H, ty);
            double px = 0.0, py = 0.0;
            for (int i = 0; i < Mi; ++i)
                for (int j = 0; j < Ni; ++j) {
                    const double km = (i + 1) * (double)pi / W, kn = (j + 1) * (double)pi / H;
                    const double a2 = exp(-0.5 * (km * km * tx * tx + kn * kn * ty * ty)) / (km * km + kn * kn);
                    px += kn * kn * a2;
                    py += km * km * a2;
                }
            if (py > (double)e->ratio * px) hi = s; else lo = s;
        }
        lx = e->length * (float)exp(-0.5 * (lo + hi));
        ly = e->length * (float)exp(0.5 * (lo + hi));
    }
    const int M = modes(W, lx), N = modes(H, ly);
    /* a stretched spectrum is taken relative to its largest mode, which
     * keeps it from underflowing (the scale below takes any factor out) */
    float e0 = 0.0f;
    if (e->ratio > 0.0f) {
        e0 = INFINITY;
        for (int i = 0; i < M; ++i)
            for (int j = 0; j < N; ++j) {
                const float km = (float)(i + 1) * pi / W, kn = (float)(j + 1) * pi / H;
                const float q = km * km * lx * lx + kn * kn * ly * ly;
                e0 = q < e0 ? q : e0;
            }
    }
    /* psi's amplitudes: variance exp(-k^2 l^2 / 2) / k^2 (k_x^2 lx^2 +
     * k_y^2 ly^2 for a ratio), then one factor so that the box mean of
     * dx^2 + dy^2 (a quarter of k^2 b^2 a mode) is 2 msd */
    float b[GF_MIX_EDDY_MODES][GF_MIX_EDDY_MODES];
    gf_rng r = gf_rng_seed(e->seed ^ (period * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
    double tot = 0.0;
    for (int i = 0; i < M; ++i)
        for (int j = 0; j < N; ++j) {
            const float km = (float)(i + 1) * pi / W, kn = (float)(j + 1) * pi / H, k2 = km * km + kn * kn;
            const float a2 = e->ratio > 0.0f ? expf(-0.5f * (km * km * lx * lx + kn * kn * ly * ly - e0)) / k2
                                             : expf(-0.5f * k2 * e->length * e->length) / k2;
            float g, unused;
            normal_pair(&r, &g, &unused);   /* the first of the pair only */
            b[i][j] = sqrtf(a2) * g;
            tot += 0.25 * (double)k2 * (double)a2;
        }
    if (!(tot > 0.0)) return GF_OK;   /* every mode below float's range: nothing to move */
    const float f = (float)sqrt(2.0 * (double)e->msd / tot);
    float bx[GF_MIX_EDDY_MODES][GF_MIX_EDDY_MODES], kxm[GF_MIX_EDDY_MODES];
    for (int i = 0; i < M; ++i) {
        kxm[i] = (float)(i + 1) * pi / W;
        for (int j = 0; j < N; ++j) {
            b[i][j] *= f;
            bx[i][j] = b[i][j] * ((float)(j + 1) * pi / H);
        }
    }
    /* the displacement is the flow of the steady field d over a unit time,
     * by midpoint steps of at most a tenth of the length each, so that it
     * keeps areas (a single jump x + d(x) has the Jacobian 1 + det grad d) */
    const int K = (int)ceilf(10.0f * sqrtf(2.0f * e->msd) / (lx < ly ? lx : ly)) + 1;
    const float h = 1.0f / (float)K;
    const eddy_field fd = { M, N, W, H, &bx[0][0], &b[0][0], kxm };
    for (int p = 0; p < n; ++p) {
        if (y[p] >= H) continue;
        float px = x[p], py = y[p];
        for (int k = 0; k < K; ++k) {
            float ux, uy, vx, vy;
            eddy_at(&fd, px, py, &ux, &uy);
            eddy_at(&fd, px + 0.5f * h * ux, py + 0.5f * h * uy, &vx, &vy);
            px += h * vx;
            py += h * vy;
        }
        x[p] = keep_in(px, W);
        y[p] = keep_in(py, m->height);
    }
    return GF_OK;
#else
    (void)period;
    return GF_ERR_ARG;
#endif
}
