/*
 * Per-particle pass: force summation, walls, gravity and velocity Verlet.
 *
 * One step n -> n+1 is: forces F(x_n, v_{n-1/2}) ; v_n = v_{n-1/2} + dt F/(2m)
 * (closing kick, full-step figures taken here) ; v_{n+1/2} = v_n + dt F/(2m)
 * (opening kick) ; x_{n+1} = x_n + dt v_{n+1/2}. Spins follow the same kicks
 * with dt tau / (2 I), I = m r^2 / 2. This is LAMMPS fix nve/sphere, with the
 * closing kick of one step and the opening kick of the next in one pass.
 *
 * Walls are planes with inward normal n and tangent t = z x n. With gap
 * h = distance from the centre to the plane (contact when |h| < r, normal kept
 * inward), wall velocity u and wall spring s (one scalar per particle and wall):
 *   v_n = (v - u).n,  v_t = (v - u).t - r w
 *   F_n = kn (r - h) - m gamma_n v_n
 *   s += v_t dt;  F_t = -(kt s + m gamma_t v_t), capped at mu |F_n| as for pairs
 *   force F_n n + F_t t,  torque -r F_t
 * which is LAMMPS fix wall/gran hooke/history with m_eff = m.
 */
#include <math.h>
#include "dem_internal.h"

/* sin theta, cos theta and 1 - cos theta for 0 <= theta <= pi / 4, by their
 * Taylor series to theta^9 (sin: error below theta^11 / 11! = 1.8e-9) and
 * theta^8 (1 - cos: below theta^10 / 10! = 2.5e-8) */
static inline void sincos_octant(float t, float *s, float *c, float *omc)
{
    const float t2 = t * t;
    *s = t * (1.0f - t2 * (1.0f / 6.0f - t2 * (1.0f / 120.0f - t2 * (1.0f / 5040.0f - t2 * (1.0f / 362880.0f)))));
    *omc = t2 * (0.5f - t2 * (1.0f / 24.0f - t2 * (1.0f / 720.0f - t2 * (1.0f / 40320.0f))));
    *c = 1.0f - *omc;
}

/* sin a and 1 - cos a for the angle a = 2 pi p / 2^64 of a 64-bit phase,
 * with float additions and multiplications alone (no libm: the same bits on
 * every IEEE target): the octant from the top 3 bits, the angle within it
 * from the next 24 (2^-27 of a turn, 4.7e-8 rad), its complement in the
 * odd octants so that the series always runs on [0, pi / 4]. */
static void drive_sine(uint64_t p, float *sin_a, float *omc_a)
{
    const int oct = (int)(p >> 61), q = oct >> 1;
    const uint32_t f = (uint32_t)(p >> 37) & 0xFFFFFFu;
    const float quarter_pi = 0.785398163f;
    float s, c, omc;
    if (oct & 1) {
        /* phi = pi / 2 - psi, psi = (1 - f) pi / 4 */
        float ss, cc, oo;
        sincos_octant((float)(0x1000000u - f) * 0x1p-24f * quarter_pi, &ss, &cc, &oo);
        s = cc; c = ss; omc = 1.0f - ss;
    } else {
        sincos_octant((float)f * 0x1p-24f * quarter_pi, &s, &c, &omc);
    }
    /* a = q pi / 2 + phi */
    switch (q) {
    case 0: *sin_a = s; *omc_a = omc; break;
    case 1: *sin_a = c; *omc_a = 1.0f + s; break;
    case 2: *sin_a = -s; *omc_a = 2.0f - omc; break;
    default: *sin_a = -c; *omc_a = 1.0f - s; break;
    }
}

gf_wall_state gf_dem_walls_at(const gf_dem *d, long step)
{
    gf_wall_state ws;
    float off = 0.0f, vel = 0.0f;
    if (d->amp > 0.0f && step > d->settle_steps) {
        uint64_t n = (uint64_t)(step - d->settle_steps);
        int moving = 1;
        if (d->scene.drive == GF_SCENE_DRIVE_TAPS) {
            /* one period of motion, then the rest (the floor back at 0),
             * counted in whole steps so that every cycle is
             * gf_scene_cycle_steps long */
            n %= (uint64_t)d->cycle_steps;
            moving = n < (uint64_t)d->motion_steps;
        }
        if (moving) {
            /* omega t = 2 pi p / 2^64, p the step's phase: exact in 64-bit
             * fixed point for any step (the product wraps at whole periods);
             * the wall at A (1 - cos omega t), moving at A omega sin omega t,
             * in float (error: about 1e-7 of A, whatever the step:
             * tests/test_dem.c test_drive_float) */
            float sn, omc;
            drive_sine(n * d->phase_inc, &sn, &omc);
            off = d->amp * omc;
            vel = d->amp_w * sn;
        }
    }
    ws.moving_vertical = gf_scene_drive_moves_floor(d->scene.drive);
    ws.mu = step > d->settle_steps ? d->mu : d->mu_settle;
    ws.floor_y = 0.0f;
    ws.lid_y = d->lid_y;
    ws.left_x = 0.0f;
    ws.right_x = d->width;
    ws.vx = ws.vy = 0.0f;
    if (gf_scene_drive_moves_floor(d->scene.drive)) {
        ws.floor_y = off;
        ws.lid_y = d->lid_y + off;
        ws.vy = vel;
    } else if (d->scene.drive == GF_SCENE_DRIVE_HORIZONTAL) {
        ws.left_x = off;
        ws.right_x = d->width + off;
        ws.vx = vel;
    }
    return ws;
}

/* x + dt v with the rounding error carried in lo (Fast2Sum, |x| >= |dt v|
 * in practice): a particle moving steadily at x = 50 would otherwise gain a
 * systematic error of up to ulp(x) / (2 dt v), 1.7 % of its displacement. */
static inline gf_floatw drift_comp(gf_floatw x, gf_floatw inc, float *lo_p)
{
    gf_floatw s = gf_addw(x, inc);
    gf_floatw lo = gf_addw(gf_loadw(lo_p), gf_subw(inc, gf_subw(s, x)));
    gf_floatw t = gf_addw(s, lo);
    gf_storew(lo_p, gf_subw(lo, gf_subw(t, s)));
    return t;
}

typedef struct wall_consts {
    gf_floatw kn, gn, kt, gt, mu, dt, zero, one;
    int friction;
} wall_consts;

/* One wall for GF_W particles: gap h, normal and tangential relative
 * velocities (before the spin term); returns F_n, F_t and updates the spring. */
static inline void wall_law(const wall_consts *c, gf_floatw h, gf_floatw vn, gf_floatw vtl,
                            gf_floatw r, gf_floatw w, gf_floatw m, float *spring,
                            gf_floatw *Fn, gf_floatw *Ft, gf_floatw *maxov)
{
    gf_maskw touch = gf_andm(gf_ltw(h, r), gf_gtw(h, gf_subw(c->zero, r)));
    if (!gf_anym(touch)) {
        *Fn = c->zero;
        *Ft = c->zero;
        if (spring) gf_storew(spring, c->zero);
        return;
    }
    gf_floatw fn = gf_subw(gf_mulw(c->kn, gf_subw(r, h)), gf_mulw(gf_mulw(m, c->gn), vn));
    gf_floatw ft = c->zero;
    *maxov = gf_maxw(gf_selectw(touch, gf_subw(r, h), c->zero), *maxov);
    if (c->friction) {
        gf_floatw vt = gf_subw(vtl, gf_mulw(r, w));
        gf_floatw s = gf_addw(gf_loadw(spring), gf_mulw(vt, c->dt));
        gf_floatw mgt = gf_mulw(m, c->gt);
        ft = gf_subw(c->zero, gf_addw(gf_mulw(c->kt, s), gf_mulw(mgt, vt)));
        gf_floatw fs = gf_absw(ft);
        gf_floatw cap = gf_mulw(c->mu, gf_absw(fn));
        gf_maskw slip = gf_gtw(fs, cap);
        if (gf_anym(slip)) {
            gf_floatw ratio = gf_divw(cap, gf_selectw(slip, fs, c->one));
            gf_floatw a = gf_divw(gf_mulw(mgt, vt), c->kt);
            gf_floatw ss = gf_subw(gf_mulw(ratio, gf_addw(s, a)), a);
            gf_maskw had = gf_andm(slip, gf_new(s, c->zero));
            gf_maskw none = gf_andnotm(had, slip);
            s = gf_selectw(had, ss, s);
            ft = gf_selectw(had, gf_mulw(ft, ratio), gf_selectw(none, c->zero, ft));
        }
        gf_storew(spring, gf_selectw(touch, s, c->zero));
    }
    *Fn = gf_selectw(touch, fn, c->zero);
    *Ft = gf_selectw(touch, ft, c->zero);
}

/* The wall spring of wall q for the chunk at base; NULL where the instance
 * keeps none (no tangential law). */
static inline float *wall_spring(const gf_dem *d, int q, int base) { return d->wall_h[q] ? d->wall_h[q] + base : NULL; }

/* The pass, instantiated with and without spins (without: no torque sums,
 * no spin kicks or stores, rotational energy 0); a monodisperse instance
 * reads its radius, mass and dt/(2m) from constant rows (gf_dem_row). */
GF_VARIANT gf_pass_out particle_pass(gf_dem *d, const gf_pstate *cur, const gf_pstate *nxt, int a, int b,
                                   const gf_wall_state *ws, int kick, int drift, int par, const int with_spin)
{
    const int spin = GF_DEM_CAN_SPIN && with_spin;   /* folded in a build that cannot spin */
    wall_consts c;
    c.kn = gf_setw(d->kn); c.gn = gf_setw(d->gn); c.kt = gf_setw(d->kt); c.gt = gf_setw(d->gt);
    c.mu = gf_setw(ws->mu); c.dt = gf_setw(d->dt); c.zero = gf_zerow(); c.one = gf_setw(1.0f);
    c.friction = GF_HAVE_FRICTION && ws->mu > 0.0f;
    const gf_floatw g = gf_setw(d->g), dt = gf_setw(d->dt);
    const gf_floatw floor_y = gf_setw(ws->floor_y), lid_y = gf_setw(ws->lid_y);
    const gf_floatw left_x = gf_setw(ws->left_x), right_x = gf_setw(ws->right_x);
    /* only the driven walls move: floor and lid (vertical) or the side walls (horizontal) */
    const gf_floatw zero = gf_zerow();
    const gf_floatw side_ux = ws->moving_vertical ? zero : gf_setw(ws->vx);
    const gf_floatw flat_uy = ws->moving_vertical ? gf_setw(ws->vy) : zero;
    const int has_lid = GF_HAVE_LID && d->lid_y > 0.0f;
    const float *pfx = d->pfx, *pfy = d->pfy, *ptq = d->ptq;
    gf_pass_out out = { 0.0f, 0.0f, 1, 0, { 0.0f, 0.0f }, { 0.0f, 0.0f }, { 0.0f, 0.0f } };
    const int figs = par >= 0, chain = a == 0 && figs;
    gf_ff cke = out.ke, ckr = out.kr, cmy = out.my;
    gf_floatw maxov = gf_zerow(), maxdisp = gf_zerow(), fin = gf_zerow();

    for (int base = a; base < b; base += GF_W) {
        /* pair forces of GF_W particles at once, slot by slot in ascending
         * pair order; lanes past their count keep their sum (select, so even
         * the sign of a zero matches a one-particle-at-a-time sum) */
        gf_floatw fx = gf_zerow(), fy = gf_zerow(), tq = gf_zerow();
        const int32_t *split = GF_NEAR ? d->chunk_split + 4 * (base / GF_W) : NULL;
        if (GF_NEAR && split[2] >= 0) {
            /* two runs (see gf_dem_pass_plan): the second-disk slots (from
             * pf4), then the first-disk entries, consecutive, from a
             * window; the sign of those is +1 */
            const gf_floatw rr = gf_loadw(gf_dem_row(d, d->r, GF_ROW_R, base)), nj = gf_loadw(d->inc_nj + base);
            const int32_t *it = d->inc_t + (size_t)base * d->inc_k;
            const float *sg = d->inc_sign_t + (size_t)base * d->inc_k;
            const int kj = split[0], ki = split[1];
            for (int k = 0; k < kj; ++k) {
                gf_maskw m = gf_ltw(gf_setw((float)k), nj);
                gf_floatw s = gf_loadw(sg + k * GF_W);
                const int32_t *ix = it + k * GF_W;
                gf_floatw gx, gy, gt, g0;
                if (d->pf4) {
                    /* an entry's pfx, pfy, ptq with one load (pf4) */
                    gf_aos4_load(d->pf4, ix, &gx, &gy, &gt, &g0);
                } else {
                    gx = gf_gatherw(pfx, ix);
                    gy = gf_gatherw(pfy, ix);
                    gt = spin ? gf_gatherw(ptq, ix) : gf_zerow();
                }
                fx = gf_selectw(m, gf_addw(fx, gf_mulw(s, gx)), fx);
                fy = gf_selectw(m, gf_addw(fy, gf_mulw(s, gy)), fy);
                if (spin) tq = gf_selectw(m, gf_addw(tq, gf_mulw(rr, gt)), tq);
            }
            if (ki > 0) {
                const gf_floatw n1 = gf_subw(gf_loadw(d->inc_cnt + base), nj), one = gf_setw(1.0f);
                const gf_win4w wx = gf_win4(pfx + split[2], split[3]), wy = gf_win4(pfy + split[2], split[3]);
                const gf_win4w wt = gf_win4(spin ? ptq + split[2] : pfx + split[2], split[3]);
                gf_intw rel = gf_loadiw(d->inc_irel + base);
                for (int k = 0; k < ki; ++k) {
                    gf_maskw m = gf_ltw(gf_setw((float)k), n1);
                    fx = gf_selectw(m, gf_addw(fx, gf_mulw(one, gf_win4_at(&wx, rel))), fx);
                    fy = gf_selectw(m, gf_addw(fy, gf_mulw(one, gf_win4_at(&wy, rel))), fy);
                    if (spin) tq = gf_selectw(m, gf_addw(tq, gf_mulw(rr, gf_win4_at(&wt, rel))), tq);
                    rel = gf_inciw(rel);
                }
            }
        } else {
            const gf_floatw rr = gf_loadw(gf_dem_row(d, d->r, GF_ROW_R, base)), cnt = gf_loadw(d->inc_cnt + base);
            const int32_t *it = d->inc_t + (size_t)base * d->inc_k;
            const float *sg = d->inc_sign_t + (size_t)base * d->inc_k;
            const int kmax = d->chunk_kmax[base / GF_W];
            for (int k = 0; k < kmax; ++k) {
                gf_maskw m = gf_ltw(gf_setw((float)k), cnt);
                gf_floatw s = gf_loadw(sg + k * GF_W);
                const int32_t *ix = it + k * GF_W;
                fx = gf_selectw(m, gf_addw(fx, gf_mulw(s, gf_gatherw(pfx, ix))), fx);
                fy = gf_selectw(m, gf_addw(fy, gf_mulw(s, gf_gatherw(pfy, ix))), fy);
                if (spin) tq = gf_selectw(m, gf_addw(tq, gf_mulw(rr, gf_gatherw(ptq, ix))), tq);
            }
        }
        gf_floatw x = gf_loadw(cur->x + base), y = gf_loadw(cur->y + base);
        gf_floatw vx = gf_loadw(cur->vx + base), vy = gf_loadw(cur->vy + base);
        gf_floatw w = spin ? gf_loadw(cur->w + base) : gf_zerow();
        gf_floatw r = gf_loadw(gf_dem_row(d, d->r, GF_ROW_R, base)), m = gf_loadw(gf_dem_row(d, d->m, GF_ROW_M, base));
        gf_floatw Fn, Ft;

        /* gravity */
        fy = gf_subw(fy, gf_mulw(m, g));
        /* left wall: n = +x, t = +y */
        wall_law(&c, gf_subw(x, left_x), gf_subw(vx, side_ux), vy, r, w, m,
                 wall_spring(d, GF_WALL_LEFT, base), &Fn, &Ft, &maxov);
        fx = gf_addw(fx, Fn); fy = gf_addw(fy, Ft); tq = gf_subw(tq, gf_mulw(r, Ft));
        /* right wall: n = -x, t = -y */
        wall_law(&c, gf_subw(right_x, x), gf_subw(side_ux, vx), gf_subw(zero, vy), r, w, m,
                 wall_spring(d, GF_WALL_RIGHT, base), &Fn, &Ft, &maxov);
        fx = gf_subw(fx, Fn); fy = gf_subw(fy, Ft); tq = gf_subw(tq, gf_mulw(r, Ft));
        /* floor: n = +y, t = -x */
        wall_law(&c, gf_subw(y, floor_y), gf_subw(vy, flat_uy), gf_subw(zero, vx), r, w, m,
                 wall_spring(d, GF_WALL_FLOOR, base), &Fn, &Ft, &maxov);
        fy = gf_addw(fy, Fn); fx = gf_subw(fx, Ft); tq = gf_subw(tq, gf_mulw(r, Ft));
        if (has_lid) {
            /* lid: n = -y, t = +x */
            wall_law(&c, gf_subw(lid_y, y), gf_subw(flat_uy, vy), vx, r, w, m,
                     wall_spring(d, GF_WALL_LID, base), &Fn, &Ft, &maxov);
            fy = gf_subw(fy, Fn); fx = gf_addw(fx, Ft); tq = gf_subw(tq, gf_mulw(r, Ft));
        }
        gf_storew(d->fx + base, fx);
        gf_storew(d->fy + base, fy);
        if (spin) gf_storew(d->tq + base, tq);

        gf_floatw hm = gf_loadw(gf_dem_row(d, d->hdtm, GF_ROW_HDTM, base));
        gf_floatw hi = spin ? gf_loadw(gf_dem_row(d, d->hdti, GF_ROW_HDTI, base)) : gf_zerow();
        if (kick) {
            vx = gf_addw(vx, gf_mulw(hm, fx));
            vy = gf_addw(vy, gf_mulw(hm, fy));
            if (spin) w = gf_addw(w, gf_mulw(hi, tq));
        }
        if (figs) {
            /* full-step figures, summed in float per chunk in lane order; the
             * chunks are added in index order later (as float pairs), so the
             * thread count never changes bits */
            _Alignas(64) float ke[GF_W], kr[GF_W], my[GF_W];
            gf_storew(ke, gf_mulw(m, gf_addw(gf_mulw(vx, vx), gf_mulw(vy, vy))));
            if (spin) gf_storew(kr, gf_mulw(gf_mulw(m, gf_mulw(r, r)), gf_mulw(w, w)));
            else gf_storew(kr, gf_zerow());
            gf_storew(my, gf_mulw(m, y));
            float ske = 0.0f, skr = 0.0f, smy = 0.0f;
            for (int l = 0; l < GF_W; ++l) {
                ske += 0.5f * ke[l];
                skr += 0.25f * kr[l];
                smy += my[l];
            }
            float *cp = d->chunk_sums[par] + 3 * (base / GF_W);
            cp[0] = ske; cp[1] = skr; cp[2] = smy;
            if (chain) {
                cke = gf_ff_add(cke, (gf_ff){ ske, 0.0f });
                ckr = gf_ff_add(ckr, (gf_ff){ skr, 0.0f });
                cmy = gf_ff_add(cmy, (gf_ff){ smy, 0.0f });
            }
        }
        if (drift) {
            vx = gf_addw(vx, gf_mulw(hm, fx));
            vy = gf_addw(vy, gf_mulw(hm, fy));
            if (spin) w = gf_addw(w, gf_mulw(hi, tq));
            x = drift_comp(x, gf_mulw(dt, vx), d->xlo + base);
            y = drift_comp(y, gf_mulw(dt, vy), d->ylo + base);
            gf_floatw ddx = gf_subw(x, gf_loadw(d->x0 + base));
            gf_floatw ddy = gf_subw(y, gf_loadw(d->y0 + base));
            maxdisp = gf_maxw(gf_addw(gf_mulw(ddx, ddx), gf_mulw(ddy, ddy)), maxdisp);
        }
        if (kick || drift) {
            gf_storew(nxt->x + base, x);
            gf_storew(nxt->y + base, y);
            gf_storew(nxt->vx + base, vx);
            gf_storew(nxt->vy + base, vy);
            if (spin) gf_storew(nxt->w + base, w);
            if (GF_NEAR && nxt->xv) gf_aos4_store(nxt->xv + 4 * (size_t)base, x, y, vx, vy);   /* xv with the rest */
        }
        /* non-finite detection: 0 * x is NaN for inf and NaN */
        fin = gf_addw(fin, gf_mulw(gf_zerow(), gf_addw(gf_addw(x, y), gf_addw(gf_addw(vx, vy), w))));
    }
    _Alignas(64) float t1[GF_W], t2[GF_W];
    gf_storew(t1, maxov);
    gf_storew(t2, maxdisp);
    for (int l = 0; l < GF_W; ++l) {
        if (t1[l] > out.max_overlap) out.max_overlap = t1[l];
        if (t2[l] > out.max_disp_sq) out.max_disp_sq = t2[l];
    }
    out.finite = gf_finitew(fin);
    if (chain) {
        out.chained = b / GF_W;
        out.ke = cke; out.kr = ckr; out.my = cmy;
    }
    return out;
}

gf_pass_out gf_dem_particle_pass(gf_dem *d, const gf_pstate *cur, const gf_pstate *nxt, int a, int b,
                                 const gf_wall_state *ws, int kick, int drift, int par)
{
    if (GF_DEM_CAN_SPIN && d->spin) return particle_pass(d, cur, nxt, a, b, ws, kick, drift, par, 1);
    return particle_pass(d, cur, nxt, a, b, ws, kick, drift, par, 0);
}

float gf_dem_open_drift(gf_dem *d, const gf_pstate *cur, const gf_pstate *nxt, int a, int b)
{
    const gf_floatw dt = gf_setw(d->dt);
    gf_floatw maxdisp = gf_zerow();
    for (int base = a; base < b; base += GF_W) {
        gf_floatw hm = gf_loadw(gf_dem_row(d, d->hdtm, GF_ROW_HDTM, base));
        gf_floatw vx = gf_addw(gf_loadw(cur->vx + base), gf_mulw(hm, gf_loadw(d->fx + base)));
        gf_floatw vy = gf_addw(gf_loadw(cur->vy + base), gf_mulw(hm, gf_loadw(d->fy + base)));
        if (GF_DEM_CAN_SPIN && d->w) {
            gf_floatw hi = gf_loadw(gf_dem_row(d, d->hdti, GF_ROW_HDTI, base));
            gf_storew(nxt->w + base, gf_addw(gf_loadw(cur->w + base), gf_mulw(hi, gf_loadw(d->tq + base))));
        }
        gf_floatw x = drift_comp(gf_loadw(cur->x + base), gf_mulw(dt, vx), d->xlo + base);
        gf_floatw y = drift_comp(gf_loadw(cur->y + base), gf_mulw(dt, vy), d->ylo + base);
        gf_storew(nxt->vx + base, vx);
        gf_storew(nxt->vy + base, vy);
        gf_storew(nxt->x + base, x);
        gf_storew(nxt->y + base, y);
        if (GF_NEAR && nxt->xv) gf_aos4_store(nxt->xv + 4 * (size_t)base, x, y, vx, vy);
        gf_floatw ddx = gf_subw(x, gf_loadw(d->x0 + base));
        gf_floatw ddy = gf_subw(y, gf_loadw(d->y0 + base));
        maxdisp = gf_maxw(gf_addw(gf_mulw(ddx, ddx), gf_mulw(ddy, ddy)), maxdisp);
    }
    _Alignas(64) float t[GF_W];
    gf_storew(t, maxdisp);
    float best = 0.0f;
    for (int l = 0; l < GF_W; ++l) best = t[l] > best ? t[l] : best;
    return best;
}

void gf_dem_pack(gf_dem *d)
{
    if (!GF_NEAR || !d->xv) return;
    for (int base = 0; base < d->np; base += GF_W)
        gf_aos4_store(d->xv + 4 * (size_t)base, gf_loadw(d->x + base), gf_loadw(d->y + base), gf_loadw(d->vx + base),
                      gf_loadw(d->vy + base));
}
