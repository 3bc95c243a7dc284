/*
 * The particles' own dispersion over one period (see granflow/mix.h,
 * gf_mix_dispersion_add and gf_mix_dispersion_field).
 */
#include <math.h>
#include <string.h>
#include "granflow/mix.h"

static int grid_ok(int nx, int ny, float cx, float cy)
{
    return nx >= 1 && ny >= 1 && (long)nx * ny <= 100000000L && cx > 0.0f && cy > 0.0f && isfinite(cx) &&
           isfinite(cy);
}

gf_status gf_mix_dispersion_add(const gf_mix_moves_desc *mv, double *sums)
{
    if (!mv) return GF_ERR_ARG;
    const int nx = mv->nx, ny = mv->ny, n = mv->n;
    const float cx = mv->cx, cy = mv->cy;
    const float *x0 = mv->x0, *y0 = mv->y0, *x1 = mv->x1, *y1 = mv->y1;
    if (!grid_ok(nx, ny, cx, cy) || n < 0 || !sums || (n > 0 && (!x0 || !y0 || !x1 || !y1))) return GF_ERR_ARG;
    for (int k = 0; k < n; ++k)
        if (!isfinite(x0[k]) || !isfinite(y0[k]) || !isfinite(x1[k]) || !isfinite(y1[k])) return GF_ERR_NANINF;
    const double icx = 1.0 / cx, icy = 1.0 / cy;
    for (int k = 0; k < n; ++k) {
        const double gx = x0[k] * icx, gy = y0[k] * icy;
        const int i = gx < 0.0 ? 0 : (gx >= nx ? nx - 1 : (int)gx);
        const int j = gy < 0.0 ? 0 : (gy >= ny ? ny - 1 : (int)gy);
        const double dx = (double)x1[k] - x0[k], dy = (double)y1[k] - y0[k];
        double *s = sums + ((size_t)j * nx + i) * GF_MIX_DISP_SUMS;
        s[GF_MIX_DISP_N] += 1.0;
        s[GF_MIX_DISP_X] += dx;
        s[GF_MIX_DISP_Y] += dy;
        s[GF_MIX_DISP_XX] += dx * dx;
        s[GF_MIX_DISP_YY] += dy * dy;
    }
    return GF_OK;
}

/* mean displacement of a cell along axis a (0: x, 1: y); 0 for a cell of
 * fewer than two samples, *ok 0 then */
static double mean_of(const double *s, int a, int *ok)
{
    *ok = s[GF_MIX_DISP_N] >= 2.0;
    return *ok ? s[a ? GF_MIX_DISP_Y : GF_MIX_DISP_X] / s[GF_MIX_DISP_N] : 0.0;
}

/* derivative of the cell means along one direction, per cell: central
 * where both neighbours hold samples, one-sided where one does, else 0 */
static double slope(const double *sums, int nx, int ny, int i, int j, int di, int dj, int a)
{
    int oc, op, om;
    const double mc = mean_of(sums + ((size_t)j * nx + i) * GF_MIX_DISP_SUMS, a, &oc);
    double mp = 0.0, mm = 0.0;
    op = om = 0;
    if (i + di < nx && j + dj < ny) mp = mean_of(sums + ((size_t)(j + dj) * nx + i + di) * GF_MIX_DISP_SUMS, a, &op);
    if (i - di >= 0 && j - dj >= 0) mm = mean_of(sums + ((size_t)(j - dj) * nx + i - di) * GF_MIX_DISP_SUMS, a, &om);
    if (op && om) return 0.5 * (mp - mm);
    if (op && oc) return mp - mc;
    if (om && oc) return mc - mm;
    return 0.0;
}

/* Cell (i, j): its displacement variance per axis about its mean (v) and
 * the spread of the mean displacement across it (b: a linear field over a
 * cell of unit width has variance g^2 / 12 per direction, g the slopes of
 * the cell means); returns the degrees of freedom, samples - 1 (0 for a
 * cell of fewer than two samples, v and b then untouched). */
static double cell_variance(const double *sums, int nx, int ny, int i, int j, double v[2], double b[2])
{
    const double *s = sums + ((size_t)j * nx + i) * GF_MIX_DISP_SUMS;
    const double N = s[GF_MIX_DISP_N];
    if (N < 2.0) return 0.0;
    const double mx = s[GF_MIX_DISP_X] / N, my = s[GF_MIX_DISP_Y] / N;
    v[0] = fmax(0.0, (s[GF_MIX_DISP_XX] - N * mx * mx) / (N - 1.0));
    v[1] = fmax(0.0, (s[GF_MIX_DISP_YY] - N * my * my) / (N - 1.0));
    const double gxx = slope(sums, nx, ny, i, j, 1, 0, 0), gxy = slope(sums, nx, ny, i, j, 0, 1, 0);
    const double gyx = slope(sums, nx, ny, i, j, 1, 0, 1), gyy = slope(sums, nx, ny, i, j, 0, 1, 1);
    b[0] = (gxx * gxx + gxy * gxy) / 12.0;
    b[1] = (gyx * gyx + gyy * gyy) / 12.0;
    return N - 1.0;
}

/* The variances of a block of cells [i0, i1] x [j0, j1] summed with the
 * weight of their degrees of freedom: the grains' (g), the share of the
 * mean flow's spread taken off (b, the g^2 / 12 of cell_variance, only
 * without flow sums), and the flow's pairs' own (f, with flow sums). */
typedef struct block { double dof, vx, vy, raw, bias, fdof, fx, fy; } block;

static void block_add(const double *sums, const double *flow, int nx, int ny, int i0, int i1, int j0, int j1,
                      block *a)
{
    memset(a, 0, sizeof *a);
    for (int j = j0 < 0 ? 0 : j0; j <= j1 && j < ny; ++j)
        for (int i = i0 < 0 ? 0 : i0; i <= i1 && i < nx; ++i) {
            double v[2], bb[2];
            const double dof = cell_variance(sums, nx, ny, i, j, v, bb);
            if (dof > 0.0) {
                if (flow) bb[0] = bb[1] = 0.0;
                a->dof += dof;
                a->vx += dof * fmax(0.0, v[0] - bb[0]);
                a->vy += dof * fmax(0.0, v[1] - bb[1]);
                a->raw += dof * (v[0] + v[1]);
                a->bias += dof * (fmin(v[0], bb[0]) + fmin(v[1], bb[1]));
            }
            if (!flow) continue;
            const double fd = cell_variance(flow, nx, ny, i, j, v, bb);
            if (fd == 0.0) continue;
            a->fdof += fd;
            a->fx += fd * v[0];
            a->fy += fd * v[1];
        }
}

/* the block's D per axis: the grains' mean variance less the flow's, over
 * 2 period; 0 where the flow's is larger */
static void block_d(const block *a, double i2p, double *Dx, double *Dy)
{
    const double fx = a->fdof > 0.0 ? a->fx / a->fdof : 0.0, fy = a->fdof > 0.0 ? a->fy / a->fdof : 0.0;
    *Dx = fmax(0.0, a->vx / a->dof - fx) * i2p;
    *Dy = fmax(0.0, a->vy / a->dof - fy) * i2p;
}

static gf_status sums_ok(const double *s, size_t cells)
{
    for (size_t c = 0; c < cells * GF_MIX_DISP_SUMS; ++c)
        if (!isfinite(s[c])) return GF_ERR_NANINF;
    for (size_t c = 0; c < cells; ++c)
        if (s[c * GF_MIX_DISP_SUMS + GF_MIX_DISP_N] < 0.0 || s[c * GF_MIX_DISP_SUMS + GF_MIX_DISP_XX] < 0.0 ||
            s[c * GF_MIX_DISP_SUMS + GF_MIX_DISP_YY] < 0.0)
            return GF_ERR_ARG;
    return GF_OK;
}

gf_status gf_mix_dispersion_field(const gf_mix_dispersion_desc *d, float *diff, float *dx_out, float *dy_out,
                                  gf_mix_dispersion_stats *st)
{
    if (!d) return GF_ERR_ARG;
    const int nx = d->nx, ny = d->ny, pool = d->pool;
    const float cx = d->cx, cy = d->cy, period = d->period;
    const double *sums = d->sums, *flow_sums = d->flow_sums;
    const double min_dof = d->min_dof;
    if (!grid_ok(nx, ny, cx, cy) || !(period > 0.0f) || !isfinite(period) || !sums || !diff || pool < 0 ||
        pool > 64 || !(min_dof >= 0.0) || !isfinite(min_dof))
        return GF_ERR_ARG;
    const size_t cells = (size_t)nx * ny;
    gf_status rc = sums_ok(sums, cells);
    if (rc == GF_OK && flow_sums) rc = sums_ok(flow_sums, cells);
    if (rc != GF_OK) return rc;
    const double i2p = 1.0 / (2.0 * (double)period);
    /* the whole grid, then each cell's (2 pool + 1)^2 block; a block with
     * fewer degrees of freedom than min_dof takes the whole grid's value */
    block g;
    block_add(sums, flow_sums, nx, ny, 0, nx - 1, 0, ny - 1, &g);
    double gdx = 0.0, gdy = 0.0;
    if (g.dof > 0.0) block_d(&g, i2p, &gdx, &gdy);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            block a;
            block_add(sums, flow_sums, nx, ny, i - pool, i + pool, j - pool, j + pool, &a);
            double Dx = gdx, Dy = gdy;
            if (a.dof >= min_dof && a.dof > 0.0) block_d(&a, i2p, &Dx, &Dy);
            const size_t c = (size_t)j * nx + i;
            diff[c] = (float)(0.5 * (Dx + Dy));
            if (dx_out) dx_out[c] = (float)Dx;
            if (dy_out) dy_out[c] = (float)Dy;
        }
    if (st) {
        memset(st, 0, sizeof *st);
        double n = 0.0;
        for (size_t c = 0; c < cells; ++c) n += sums[c * GF_MIX_DISP_SUMS + GF_MIX_DISP_N];
        st->samples = n;
        st->dof = g.dof;
        st->dx = gdx;
        st->dy = gdy;
        const double fx = g.fdof > 0.0 ? g.fx / g.fdof : 0.0, fy = g.fdof > 0.0 ? g.fy / g.fdof : 0.0;
        const double off = flow_sums ? fmin(g.vx / fmax(g.dof, 1.0), fx) + fmin(g.vy / fmax(g.dof, 1.0), fy)
                                     : g.bias / fmax(g.dof, 1.0);
        st->bias_share = g.raw > 0.0 ? off * g.dof / g.raw : 0.0;
        st->flow_dx = fx * i2p;
        st->flow_dy = fy * i2p;
        if (g.dof > 0.0) {
            /* the raw variances per axis, nothing taken off */
            double rx = 0.0, ry = 0.0;
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    double v[2], bb[2];
                    const double d = cell_variance(sums, nx, ny, i, j, v, bb);
                    if (d > 0.0) { rx += d * v[0]; ry += d * v[1]; }
                }
            st->raw_dx = rx / g.dof * i2p;
            st->raw_dy = ry / g.dof * i2p;
        }
    }
    return GF_OK;
}
