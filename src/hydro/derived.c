/*
 * Hydrodynamic stepper: what the state implies, worked out before every
 * sub-step: p, eta, zeta, the corner viscosities, the face masses, the
 * eigenvalue bounds of the stability limits and the clamp counters.
 */
#include "hydro_internal.h"

/* ------------------------------------------------------- derived fields */

/* From rho and v: p, eta, zeta (with ghosts), corner viscosities, face
 * inverse masses, the stability bounds and the counters. NANINF if any state
 * value is not finite. */
gf_status gf__hydro_prepare(gf_hydro *h)
{
    const int nx = h->nx, nz = h->nz, P = h->P;
    const float p0 = h->p0, inv_rc = h->inv_rc, umax = h->umax, cexp = h->cexp, ivl = h->iv_onset;
    const float le = h->log_eta0, lz = h->log_zeta0, cap = h->log_cap, emax = (float)h->c.eta_max;
    const int one_exp = h->one_exp;
    float *rho = h->rho, *p = h->p, *eta = h->eta, *zeta = h->zeta, *dp = h->sxz, *ie = h->sxx;
    int bad = 0;
    long ncr = 0, nce = 0, nem = 0;
    float top = 0.0f;
    gf__hydro_ghost_cells(h, rho);
    for (int k = 0; k < nz; ++k) {
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float r = rho[c];
            bad |= !(fabsf(r) <= FLT_MAX);
            nem += r < h->rho_floor;
            float u = r * inv_rc;
            u = u > 0.0f ? u : 0.0f;
            if (u > umax) { u = umax; ncr++; }
            float iv = 1.0f / (1.0f - u);
            int on = iv >= ivl;   /* always without an onset (ivl = 0) */
            p[c] = on ? p0 * (iv - ivl) : 0.0f;
            dp[c] = on ? p0 * inv_rc * iv * iv : 0.0f;
            float x = cexp * iv;
            int ce, cz;
            if (one_exp) {   /* eta0 e^x <= eta_max iff x <= th_eta; e^x_top is finite */
                float e = expf(minf(x, h->x_top));
                ce = x > h->th_eta;
                cz = x > h->th_zeta;
                eta[c] = ce ? emax : h->eta0f * e;
                zeta[c] = cz ? emax : h->zeta0f * e;
            } else {         /* in the log domain, so e^x alone cannot overflow */
                float ye = x + le, yz = x + lz;
                ce = ye > cap;
                cz = yz > cap;
                eta[c] = ce ? emax : expf(ye);
                zeta[c] = cz ? emax : expf(yz);
            }
            nce += ce | cz;
            if (h->c.empty_inviscid && r < h->rho_floor) eta[c] = zeta[c] = 0.0f;   /* a stress-free surface */
        }
        if (k == nz - 1)
            for (int i = 0; i < nx; ++i) top = maxf(top, rho[AT(h, i, k)]);
    }
    gf__hydro_ghost_cells(h, p);
    gf__hydro_ghost_cells(h, eta);
    gf__hydro_ghost_cells(h, zeta);
    for (size_t j = 0; j < h->N; ++j) ie[j] = 1.0f / eta[j];   /* inf where eta = 0: eta_c = 0 */
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            h->etac[c] = 4.0f / (ie[c - P - 1] + ie[c - P] + ie[c - 1] + ie[c]);
        }
    /* l = max(2 eta, 2 zeta + (2 - 2 k) eta): the largest eigenvalue of the
     * dissipation 2 eta (x^2 + y^2) + (zeta - k eta)(x + y)^2 */
    const float rs = h->rho_s, fl = h->rho_floor, idx2 = h->idx2, idz2 = h->idz2,
                lk = 2.0f - 2.0f * stress_k(h);
    float lamv = 0.0f;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i <= nx; ++i) {
            size_t c = AT(h, i, k);
            if (i < h->ix0 || i >= h->ix1) { h->mx[c] = 0.0f; continue; }
            float rf = 0.5f * (rho[c - 1] + rho[c]);
            float m = 1.0f / (rs * maxf(rf, fl));
            float ll = maxf(2.0f * eta[c - 1], 2.0f * zeta[c - 1] + lk * eta[c - 1]);
            float lr = maxf(2.0f * eta[c], 2.0f * zeta[c] + lk * eta[c]);
            float b = (2.0f * (ll + lr) * idx2 + 4.0f * (h->etac[c] + h->etac[c + P]) * idz2) * m;
            lamv = maxf(lamv, b);
            h->mx[c] = m;
        }
    if (h->c.periodic_x)
        for (int k = 0; k < nz; ++k) h->mx[AT(h, nx, k)] = h->mx[AT(h, 0, k)];
    for (int k = 0; k <= nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            if (k == 0 || k == nz) { h->mz[c] = 0.0f; continue; }
            float rf = 0.5f * (rho[c - P] + rho[c]);
            float m = 1.0f / (rs * maxf(rf, fl));
            float lb = maxf(2.0f * eta[c - P], 2.0f * zeta[c - P] + lk * eta[c - P]);
            float lt = maxf(2.0f * eta[c], 2.0f * zeta[c] + lk * eta[c]);
            float b = (2.0f * (lb + lt) * idz2 + 4.0f * (h->etac[c] + h->etac[c + 1]) * idx2) * m;
            lamv = maxf(lamv, b);
            h->mz[c] = m;
        }
    float lamac = 0.0f, radv = 0.0f, rpack = 0.0f;
    const float rcf = (float)h->c.rho_c, mxf = (float)h->c.rho_max_frac;
    const float *vx = h->vx, *vz = h->vz, *mx = h->mx, *mz = h->mz;
    for (int k = 0; k < nz; ++k)
        for (int i = 0; i < nx; ++i) {
            size_t c = AT(h, i, k);
            float w = (maxf(rho[c - 1], rho[c]) * mx[c] + maxf(rho[c], rho[c + 1]) * mx[c + 1]) * idx2 +
                      (maxf(rho[c - P], rho[c]) * mz[c] + maxf(rho[c], rho[c + P]) * mz[c + P]) * idz2;
            lamac = maxf(lamac, 2.0f * dp[c] * w);
            float r = (fabsf(vx[c]) + fabsf(vx[c + 1])) * h->idx + (fabsf(vz[c]) + fabsf(vz[c + P])) * h->idz;
            bad |= !(r <= FLT_MAX);
            radv = maxf(radv, r);
            /* compaction: rho grows at rho (-div v); near rho_c the gap
             * rho_c - rho, not rho, sets how far a step may go */
            float cmp = -((vx[c + 1] - vx[c]) * h->idx + (vz[c + P] - vz[c]) * h->idz);
            float gap = rcf * mxf - rho[c];   /* beyond the bound p and eta no longer change */
            if (cmp > 0.0f && rho[c] >= fl && gap > 0.0f) rpack = maxf(rpack, rho[c] * cmp / gap);
        }
    h->lam_v = lamv;
    h->lam_ac = lamac;
    h->r_adv = radv;
    h->r_pack = rpack;
    h->n_clamp_rho = ncr;
    h->n_clamp_eta = nce;
    h->n_empty = nem;
    h->top_rho = top;
    return bad ? GF_ERR_NANINF : GF_OK;
}
