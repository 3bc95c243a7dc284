/*
 * Pair contact forces: linear spring-dashpot with tangential spring history,
 * written once over the wide-float layer (GF_W pairs a lane).
 *
 * For a pair i, j with d = x_i - x_j, r = |d|, R = r_i + r_j (contact: r < R):
 *   v   = v_i - v_j,  v.d = vnnr,  v_n = d vnnr / r^2,  v_t = v - v_n
 *   wr  = (r_i w_i + r_j w_j) / r,  v_tr = v_t - wr (-d_y, d_x)
 *   F_n = d [kn (R - r) / r - m_eff gamma_n vnnr / r^2]          (= d ccel)
 *   (1/r^2 is formed as (1/r)^2 and 1/kt once: one division a pair fewer
 *   than LAMMPS, the same in every SIMD body)
 *   xi += v_tr dt;  xi -= (xi.d / r^2) d
 *   F_t = -(kt xi + m_eff gamma_t v_tr); if |F_t| > mu |ccel r|:
 *      xi = s (xi + m_eff gamma_t v_tr / kt) - m_eff gamma_t v_tr / kt,
 *      F_t *= s,  s = mu |ccel r| / |F_t|    (F_t = 0 when |xi| was 0)
 *   force on i: F_n + F_t (on j the opposite); torque factor -(d x F_t)/r,
 *   multiplied by r_i for i and by r_j for j when forces are summed.
 * This is the operation order of LAMMPS gran/hooke/history, in single
 * precision. Pairs not in contact get zero force and lose their history.
 *
 * The body is instantiated for what the instance keeps: the tangential path
 * only where pairs keep springs, the spin terms (wr and the torque) only
 * with spin, and for a monodisperse instance R and m_eff as constants
 * instead of per-pair loads. A variant computes what it keeps in the same
 * order as the full kernel, so the results are the same bits.
 */
#include "dem_internal.h"

GF_VARIANT float pair_forces(gf_dem *d, const gf_pstate *cur, int p0, int p1, float mu_now, int *contacts,
                      const int with_friction, const int with_spin, const int with_mono)
{
    /* what a build leaves out folds here, whether or not the body is inlined */
    const int friction = GF_HAVE_FRICTION && with_friction, spin = GF_DEM_CAN_SPIN && with_spin;
    const int mono = !GF_HAVE_POLYDISPERSE || with_mono;
    gf_pairs *P = &d->pairs[d->cur];
    const gf_floatw kn = gf_setw(d->kn), gn = gf_setw(d->gn);
    const gf_floatw kt = gf_setw(d->kt), gt = gf_setw(d->gt);
    const gf_floatw ikt = gf_setw(d->kt > 0.0f ? 1.0f / d->kt : 0.0f);
    const gf_floatw mu = gf_setw(mu_now), dt = gf_setw(d->dt);
    const gf_floatw zero = gf_zerow(), one = gf_setw(1.0f);
    const gf_floatw mono_r = gf_setw(d->mono_r), mono_meff = gf_setw(d->mono_meff);
    gf_floatw maxov = zero;
    int touching = 0;
    const float *X = cur->x, *Y = cur->y, *VX = cur->vx, *VY = cur->vy, *WS = cur->w, *XV = cur->xv;
    float *const PF4 = d->pf4;

    const int32_t ilast = d->np - 2 * GF_W;   /* the last window start within the particle arrays */

    for (int p = p0; p < p1; p += GF_W) {
        const int32_t *ii = P->i + p, *jj = P->j + p;
        /* the list is grouped by first particle, so the first particles of
         * GF_W entries are a few consecutive slots: read from a window of
         * 2 GF_W slots where they all fit (the same values as a gather) */
        const int32_t ilo = ii[0] & ~(int32_t)(GF_W - 1);
        gf_intw irel;
        const int inear = GF_NEAR && ilo <= ilast && gf_near2(ii, ilo, &irel);
#define GATHER_I(A) (inear ? gf_near2w(A, ilo, irel) : gf_gatherw(A, ii))
        /* the second disks are spread over a row of cells: their x, y, vx,
         * vy with one load each from xv where the build keeps it */
        gf_floatw xj, yj, vxj, vyj;
        if (GF_NEAR && XV) {
            gf_aos4_load(XV, jj, &xj, &yj, &vxj, &vyj);
        } else {
            xj = gf_gatherw(X, jj);
            yj = gf_gatherw(Y, jj);
        }
        gf_floatw dx = gf_subw(GATHER_I(X), xj);
        gf_floatw dy = gf_subw(GATHER_I(Y), yj);
        /* radii are fixed per pair: plain loads from the pair list, not gathers */
        gf_floatw ri = mono ? mono_r : gf_loadw(P->ri + p), rj = mono ? mono_r : gf_loadw(P->rj + p);
        gf_floatw rsq = gf_addw(gf_mulw(dx, dx), gf_mulw(dy, dy));
        gf_floatw radsum = gf_addw(ri, rj);
        gf_maskw touch = gf_ltw(rsq, gf_mulw(radsum, radsum));

        if (!gf_anym(touch)) {
            gf_storew(d->pfx + p, zero);
            gf_storew(d->pfy + p, zero);
            if (spin) gf_storew(d->ptq + p, zero);
            if (GF_NEAR && PF4) gf_aos4_store(PF4 + 4 * (size_t)p, zero, zero, zero, zero);
            if (friction) {
                gf_storew(P->hx + p, zero);
                gf_storew(P->hy + p, zero);
            }
            continue;
        }
        /* lanes out of contact compute with r = 1 to stay finite, then are zeroed */
        rsq = gf_selectw(touch, rsq, one);
        gf_floatw r = gf_sqrtw(rsq);
        gf_floatw rinv = gf_divw(one, r);
        gf_floatw rsqinv = gf_mulw(rinv, rinv);
        gf_floatw meff = mono ? mono_meff : gf_loadw(P->meff + p);

        if (!(GF_NEAR && XV)) {
            vxj = gf_gatherw(VX, jj);
            vyj = gf_gatherw(VY, jj);
        }
        gf_floatw vrx = gf_subw(GATHER_I(VX), vxj);
        gf_floatw vry = gf_subw(GATHER_I(VY), vyj);
        gf_floatw vnnr = gf_addw(gf_mulw(vrx, dx), gf_mulw(vry, dy));
        gf_floatw damp = gf_mulw(gf_mulw(gf_mulw(meff, gn), vnnr), rsqinv);
        gf_floatw ccel = gf_subw(gf_mulw(gf_mulw(kn, gf_subw(radsum, r)), rinv), damp);
        gf_floatw fx = gf_mulw(dx, ccel), fy = gf_mulw(dy, ccel);
        gf_floatw tq = zero;
        maxov = gf_maxw(gf_selectw(touch, gf_subw(radsum, r), zero), maxov);

        if (friction) {
            gf_floatw vnx = gf_mulw(gf_mulw(dx, vnnr), rsqinv);
            gf_floatw vny = gf_mulw(gf_mulw(dy, vnnr), rsqinv);
            gf_floatw vtx = gf_subw(vrx, vnx), vty = gf_subw(vry, vny);
            gf_floatw vtrx = vtx, vtry = vty;
            if (spin) {
                gf_floatw wi = GATHER_I(WS), wj = gf_gatherw(WS, jj);
                gf_floatw wr = gf_mulw(gf_addw(gf_mulw(ri, wi), gf_mulw(rj, wj)), rinv);
                /* v_tr = v_t - (dz wr2 - dy wr3, dx wr3 - dz wr1): in 2D +dy wr, -dx wr */
                vtrx = gf_addw(vtx, gf_mulw(dy, wr));
                vtry = gf_subw(vty, gf_mulw(dx, wr));
            }
            gf_floatw hx = gf_addw(gf_loadw(P->hx + p), gf_mulw(vtrx, dt));
            gf_floatw hy = gf_addw(gf_loadw(P->hy + p), gf_mulw(vtry, dt));
            /* |xi| != 0 is tested on |xi|^2: the same condition without a sqrt */
            gf_floatw shrsq = gf_addw(gf_mulw(hx, hx), gf_mulw(hy, hy));
            gf_floatw rsht = gf_mulw(gf_addw(gf_mulw(hx, dx), gf_mulw(hy, dy)), rsqinv);
            hx = gf_subw(hx, gf_mulw(rsht, dx));
            hy = gf_subw(hy, gf_mulw(rsht, dy));
            gf_floatw mgt = gf_mulw(meff, gt);
            gf_floatw fs1 = gf_subw(zero, gf_addw(gf_mulw(kt, hx), gf_mulw(mgt, vtrx)));
            gf_floatw fs2 = gf_subw(zero, gf_addw(gf_mulw(kt, hy), gf_mulw(mgt, vtry)));
            gf_floatw fs = gf_sqrtw(gf_addw(gf_mulw(fs1, fs1), gf_mulw(fs2, fs2)));
            gf_floatw fn = gf_mulw(mu, gf_absw(gf_mulw(ccel, r)));
            gf_maskw slip = gf_gtw(fs, fn);
            if (gf_anym(slip)) {
                gf_floatw ratio = gf_divw(fn, gf_selectw(slip, fs, one));
                gf_floatw ax = gf_mulw(gf_mulw(mgt, vtrx), ikt);
                gf_floatw ay = gf_mulw(gf_mulw(mgt, vtry), ikt);
                gf_floatw shx = gf_subw(gf_mulw(ratio, gf_addw(hx, ax)), ax);
                gf_floatw shy = gf_subw(gf_mulw(ratio, gf_addw(hy, ay)), ay);
                gf_maskw had = gf_andm(slip, gf_new(shrsq, zero));
                /* slipping with zero spring: LAMMPS keeps xi and drops F_t */
                gf_maskw none = gf_andnotm(had, slip);
                hx = gf_selectw(had, shx, hx);
                hy = gf_selectw(had, shy, hy);
                fs1 = gf_selectw(had, gf_mulw(fs1, ratio), gf_selectw(none, zero, fs1));
                fs2 = gf_selectw(had, gf_mulw(fs2, ratio), gf_selectw(none, zero, fs2));
            }
            fx = gf_addw(fx, fs1);
            fy = gf_addw(fy, fs2);
            /* torque on i is -r_i tor3, tor3 = (dx fs2 - dy fs1) / r */
            if (spin) tq = gf_subw(zero, gf_mulw(rinv, gf_subw(gf_mulw(dx, fs2), gf_mulw(dy, fs1))));
            gf_storew(P->hx + p, gf_selectw(touch, hx, zero));
            gf_storew(P->hy + p, gf_selectw(touch, hy, zero));
        }
        fx = gf_selectw(touch, fx, zero);
        fy = gf_selectw(touch, fy, zero);
        tq = spin ? gf_selectw(touch, tq, zero) : zero;
        gf_storew(d->pfx + p, fx);
        gf_storew(d->pfy + p, fy);
        if (spin) gf_storew(d->ptq + p, tq);
        if (GF_NEAR && PF4) gf_aos4_store(PF4 + 4 * (size_t)p, fx, fy, tq, zero);
        touching += gf_countm(touch);
#undef GATHER_I
    }
    _Alignas(64) float m[GF_W];
    float best = 0.0f;
    gf_storew(m, maxov);
    for (int l = 0; l < GF_W; ++l) best = m[l] > best ? m[l] : best;
    *contacts += touching;
    return best;
}

/* The variants a build can need: the tangential path where the pairs keep
 * springs (friction, or the general kernel asked for a frictionless scene,
 * whose tangential forces then come out zero: the Coulomb bound mu |F_n| is
 * 0), spins where the instance keeps them, constants for one radius. A
 * build without friction, rotation or polydispersity folds the variants it
 * cannot reach. */
float gf_dem_pair_forces(gf_dem *d, const gf_pstate *cur, int p0, int p1, float mu, int *contacts)
{
    const int friction = GF_HAVE_FRICTION && d->pairs[d->cur].hx != NULL;
    const int spin = GF_DEM_CAN_SPIN && d->spin, mono = !GF_HAVE_POLYDISPERSE || d->mono;
    if (friction) {
        if (spin) return mono ? pair_forces(d, cur, p0, p1, mu, contacts, 1, 1, 1) : pair_forces(d, cur, p0, p1, mu, contacts, 1, 1, 0);
        return mono ? pair_forces(d, cur, p0, p1, mu, contacts, 1, 0, 1) : pair_forces(d, cur, p0, p1, mu, contacts, 1, 0, 0);
    }
    return mono ? pair_forces(d, cur, p0, p1, mu, contacts, 0, 0, 1) : pair_forces(d, cur, p0, p1, mu, contacts, 0, 0, 0);
}
