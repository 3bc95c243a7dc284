/*
 * Hydrodynamic stepper: the stresses of a velocity field (viscous,
 * pressure, noise) on the cells and the corners.
 */
#include "hydro_internal.h"

/* ----------------------------------------------------------------- noise */

static inline uint64_t hash64(uint64_t x)
{
    x ^= x >> 31; x *= 0x7fb5d329728ea185ull;
    x ^= x >> 27; x *= 0x81dadef4bc2dd44dull;
    x ^= x >> 33;
    return x;
}

#if GF_HAVE_NOISE
/* Two standard normal numbers for (seed, step, place, component). */
static inline void normal2(uint64_t seed, uint64_t step, uint64_t place, uint64_t comp, float *n1, float *n2)
{
    uint64_t x = hash64(seed ^ hash64(step * 0x9e3779b97f4a7c15ull + (place << 2) + comp + 1));
    float u1 = ((float)(x >> 40) + 0.5f) * 0x1.0p-24f;
    float u2 = ((float)(x & 0xffffffu) + 0.5f) * 0x1.0p-24f;
    float r = sqrtf(-2.0f * logf(u1));
    float a = 6.28318530717958648f * u2;
    *n1 = r * cosf(a);
    *n2 = r * sinf(a);
}
#endif

/* --------------------------------------------------------------- kernels */

/* The total normal stress -sigma_nn a cell presses on a wall with: the
 * cell's normal stress along the wall's normal (sxx for a side wall, szz for
 * the floor and the lid), which holds -p already when pres and not
 * otherwise (an RKL2 stage, whose pressure is frozen apart). */
static inline float pressing(const gf_hydro *h, const float *s, size_t c, int pres)
{
    return pres ? -s[c] : h->p[c] - s[c];
}

/* s bounded to [-b, b] (b >= 0; a NaN s stays NaN, for the caller's check) */
static inline float bounded(float s, float b) { return s > b ? b : (s < -b ? -b : s); }

/* The shear stress s of wall corner (i, k) bounded by the wall's Coulomb
 * friction times the mean normal stress the two cells beside the corner
 * press on the wall with (never below 0: a cell that pulls or is empty
 * gives the wall no grip). Corners off the walls, and the ends of a wall
 * (shared with the next wall, read by no moving face), are left alone. */
static inline float coulomb(const gf_hydro *h, int i, int k, float s, int pres)
{
    const int nx = h->nx, nz = h->nz, per = h->c.periodic_x;
    float mu, n;
    if (!per && (i == 0 || i == nx) && k > 0 && k < nz) {
        int ic = i == 0 ? 0 : nx - 1;
        mu = h->fric[i == 0 ? GF_HYDRO_LEFT : GF_HYDRO_RIGHT];
        n = 0.5f * (pressing(h, h->sxx, AT(h, ic, k - 1), pres) + pressing(h, h->sxx, AT(h, ic, k), pres));
    } else if ((k == 0 || (k == nz && h->c.lid)) && (per || (i > 0 && i < nx))) {
        /* the cells left and right of the corner; periodic corner 0 has
         * cell nx - 1 on its left (the stress arrays' ghosts hold no copy) */
        int kc = k == 0 ? 0 : nz - 1, il = i > 0 ? i - 1 : nx - 1;
        mu = h->fric[k == 0 ? GF_HYDRO_FLOOR : GF_HYDRO_LID];
        n = 0.5f * (pressing(h, h->szz, AT(h, il, kc), pres) + pressing(h, h->szz, AT(h, i, kc), pres));
    } else {
        return s;
    }
    if (mu <= 0.0f) return s;
    return bounded(s, mu * maxf(n, 0.0f));
}

/* Stresses of (vx, vz) into sxx, szz (cells) and sxz (corners): the viscous
 * part if visc, minus p if pres, plus noise of amplitude ns if ns > 0. */
void gf__hydro_stress(gf_hydro *h, const float *vx, const float *vz, int visc, int pres, float ns)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float idx = h->idx, idz = h->idz, kk = stress_k(h);
    const int cut = h->c.no_tension;
    const float *eta = h->eta, *zeta = h->zeta, *p = h->p, *etac = h->etac;
    float *sxx = h->sxx, *szz = h->szz, *sxz = h->sxz;
    const uint64_t seed = h->c.seed, step = (uint64_t)h->steps;
#if !GF_HAVE_NOISE
    (void)seed; (void)step; (void)ns;   /* the noise is compiled out (-Dnoise=false) */
#endif
    for (int k = 0; k < nz; ++k) {
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float a = 0.0f, b = 0.0f;
            if (visc) {
                float exx = (vx[c + 1] - vx[c]) * idx, ezz = (vz[c + P] - vz[c]) * idz;
                float e = eta[c], d = (zeta[c] - kk * e) * (exx + ezz);
                a = 2.0f * e * exx + d;
                b = 2.0f * e * ezz + d;
                if (cut) { a = minf(a, p[c]); b = minf(b, p[c]); }   /* no pull: -p + tau <= 0 */
            }
            if (pres) { a -= p[c]; b -= p[c]; }
#if GF_HAVE_NOISE
            if (ns > 0.0f) {
                float n1, n2;
                normal2(seed, step, (uint64_t)k * (uint64_t)nx + (uint64_t)i, 0, &n1, &n2);
                a += ns * n1;
                b += ns * n2;
            }
#endif
            sxx[c] = a;
            szz[c] = b;
        }
        if (h->c.periodic_x) sxx[AT(h, -1, k)] = sxx[AT(h, nx - 1, k)];
    }
    const int per = h->c.periodic_x, ilast = per ? nx - 1 : nx, fric = h->any_friction, inner = h->mu_in > 0.0f;
    const float mu_in = h->mu_in;
    for (int k = 0; k <= nz; ++k) {
        for (int i = 0; i <= ilast; ++i) {
            size_t c = AT(h, i, k);
            float s = 0.0f;
            if (visc) s = etac[c] * ((vx[c] - vx[c - P]) * idz + (vz[c] - vz[c - 1]) * idx);
            const int inside = k > 0 && k < nz && (per || (i > 0 && i < nx));   /* a corner off the walls */
            if (visc && fric) s = coulomb(h, i, k, s, pres);
            if (visc && inner && inside)   /* inside the medium: |tau_xz| <= mu p at the corner */
                s = bounded(s, mu_in * maxf(0.25f * (p[c] + p[c - 1] + p[c - P] + p[c - P - 1]), 0.0f));
#if GF_HAVE_NOISE
            if (ns > 0.0f && inside) {
                float n1, n2;
                normal2(seed, step, (uint64_t)k * (uint64_t)(nx + 1) + (uint64_t)i, 1, &n1, &n2);
                s += ns * n1;
            }
#endif
            sxz[c] = s;
        }
        if (per) sxz[AT(h, nx, k)] = sxz[AT(h, 0, k)];
    }
}
