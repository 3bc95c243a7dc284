/*
 * Phase-resolved coarse-grained fields (see include/granflow/fields.h).
 *
 * Layout of the sums, all int64 in units of 2^-24: for every frame, one
 * sample counter (in whole samples), then nx ny cells of GF_FIELDS_SUM_COUNT sums,
 * then 2 wall_cells sums (normal, tangential force).
 */
#include <math.h>
#include <string.h>
#include "granflow/fields.h"
#include "../dem/dem_internal.h"
#include "../core/arena.h"

static const double GF_PI = 3.14159265358979323846;
static const double FIX = 16777216.0; /* 2^24 */

struct gf_fields {
    gf_fields_dims k;
    double width, height;   /* extent of the grid */
    double period;
    int drive;
    size_t frame_len;       /* integers per frame */
    int64_t *sums;
};

gf_fields_dims gf_fields_dims_of(const gf_scene *s)
{
    gf_fields_dims k;
    memset(&k, 0, sizeof k);
    k.frames = s->drive == GF_SCENE_DRIVE_NONE ? 1 : s->frames_per_cycle;
    /* cells from real ratios, as ints in [1, 2^20] (a larger value would
     * not convert; such a grid would not fit in memory anyway) */
    const double cmax = 1048576.0;
    double nxd = floor(s->width / s->cell + 0.5);
    k.nx = !(nxd >= 1.0) ? 1 : (nxd > cmax ? (int)cmax : (int)nxd);
    k.cx = s->width / k.nx;
    k.cy = s->cell;
    double h = s->height;
    if (h <= 0.0) {
        double dm = 0.5 * (s->diameter_min + s->diameter_max);
        h = 2.0 * s->count * 0.25 * GF_PI * dm * dm / (0.82 * s->width) + 2.0 * s->diameter_max;
    }
    double nyd = ceil(h / k.cy);
    k.ny = !(nyd >= 1.0) ? 1 : (nyd > cmax ? (int)cmax : (int)nyd);
    k.wall_cells = 2 * k.nx + 2 * k.ny;
    k.nsums = (size_t)k.frames * (1 + (size_t)k.nx * k.ny * GF_FIELDS_SUM_COUNT + 2 * (size_t)k.wall_cells);
    return k;
}

size_t gf_fields_bytes(const gf_scene *s)
{
    if (!s || gf_scene_check(s, NULL) != GF_OK) return 0;
    gf_fields_dims k = gf_fields_dims_of(s);
    gf_arena a = gf_arena_plan();
    (void)gf_arena_take(&a, sizeof(gf_fields));
    (void)gf_arena_take(&a, sizeof(int64_t) * k.nsums);
    return gf_arena_bytes(&a);
}

gf_status gf_fields_init(gf_fields **out, const gf_scene *s, void *buf, size_t size)
{
    if (!out || !s || !buf) return GF_ERR_ARG;
    *out = NULL;
    if (gf_scene_check(s, NULL) != GF_OK) return GF_ERR_ARG;
    gf_fields_dims k = gf_fields_dims_of(s);
    gf_arena a = gf_arena_make(buf, size);
    gf_fields *f = GF_TAKE(&a, gf_fields, 1);
    int64_t *sums = GF_TAKE(&a, int64_t, k.nsums);
    if (!f || !sums || a.overflow) return GF_ERR_CAPACITY;
    f->k = k;
    f->width = k.nx * k.cx;
    f->height = k.ny * k.cy;
    f->period = gf_scene_cycle_time(s);
    f->drive = (int)s->drive;
    f->frame_len = 1 + (size_t)k.nx * k.ny * GF_FIELDS_SUM_COUNT + 2 * (size_t)k.wall_cells;
    f->sums = sums;
    gf_fields_clear(f);
    *out = f;
    return GF_OK;
}

void gf_fields_clear(gf_fields *f)
{
    if (f) memset(f->sums, 0, sizeof(int64_t) * f->k.nsums);
}

gf_fields_dims gf_fields_get_dims(const gf_fields *f) { return f->k; }
const int64_t *gf_fields_sums(const gf_fields *f) { return f->sums; }
int64_t *gf_fields_sums_mut(gf_fields *f) { return f->sums; }

/* Area of the part of a disk of radius r centred at the origin with X < u
 * and Y < v. With s(X) = sqrt(r^2 - X^2), the strip at X contributes
 * clamp(v, -s, s) + s, integrated through S(X) = (X s + r^2 asin(X / r)) / 2. */
static double prim(double X, double r)
{
    double q = X / r;
    q = q < -1.0 ? -1.0 : (q > 1.0 ? 1.0 : q);
    double s = r * r - X * X;
    return 0.5 * (X * (s > 0.0 ? sqrt(s) : 0.0) + r * r * asin(q));
}

static double quadrant(double u, double v, double r)
{
    if (u <= -r || v <= -r) return 0.0;
    if (u > r) u = r;
    if (v >= r) return 2.0 * (prim(u, r) - prim(-r, r));
    double a = sqrt(r * r - v * v);   /* |X| < a: the strip is cut at Y = v */
    double area = 0.0;
    if (v >= 0.0) {
        double e = u < -a ? u : -a;   /* whole strips left of -a */
        area += 2.0 * (prim(e, r) - prim(-r, r));
    }
    if (u > -a) {
        double e = u < a ? u : a;
        area += v * (e + a) + prim(e, r) - prim(-a, r);
    }
    if (v >= 0.0 && u > a) area += 2.0 * (prim(u, r) - prim(a, r));
    return area;
}

double gf_fields_disk_rect_area(double x0, double y0, double r, double xa, double xb, double ya, double yb)
{
    if (!(r > 0.0) || !(xb > xa) || !(yb > ya)) return 0.0;
    xa -= x0; xb -= x0; ya -= y0; yb -= y0;
    double A = quadrant(xb, yb, r) - quadrant(xa, yb, r) - quadrant(xb, ya, r) + quadrant(xa, ya, r);
    return A > 0.0 ? A : 0.0;
}

/* to fixed point, rounding half away from zero (inline: llround is a call);
 * beyond +-2^62 units (about 2.7e11, a particle at a wild speed) it
 * saturates, since converting a larger value to int64_t is undefined */
static inline int64_t fix(double v)
{
    const double lim = 4611686018427387904.0;   /* 2^62 */
    double q = v * FIX;
    q = q < -lim ? -lim : (q > lim ? lim : q);
    return (int64_t)(q < 0.0 ? q - 0.5 : q + 0.5);
}

static int frame_of(const gf_fields *f, const gf_dem *d)
{
    if (f->k.frames == 1) return 0;
    double t = (double)(d->step - d->settle_steps) * d->scene.dt;
    double ph = fmod(t / f->period, 1.0);
    int fr = (int)floor(ph * f->k.frames);
    return fr < 0 ? 0 : (fr >= f->k.frames ? f->k.frames - 1 : fr);
}

static inline int cell_index(double v, double c)
{
    double q = floor(v / c);
    return q < -1.0 ? -1 : (q > 1e9 ? 1000000000 : (int)q);
}

/* adds to one cell's sums a share: area A, mass m moving at (vx, vy) */
static inline void add_share(int64_t *c, double A, double m, double vx, double vy)
{
    c[GF_FIELDS_SUM_AREA] += fix(A);
    c[GF_FIELDS_SUM_MASS] += fix(m);
    c[GF_FIELDS_SUM_PX] += fix(m * vx);
    c[GF_FIELDS_SUM_PY] += fix(m * vy);
    c[GF_FIELDS_SUM_KXX] += fix(m * vx * vx);
    c[GF_FIELDS_SUM_KXY] += fix(m * vx * vy);
    c[GF_FIELDS_SUM_KYY] += fix(m * vy * vy);
}

/* Areas of the disk (x, y, r) in the cells [ix0, ix0 + mu) x [iy0, iy0 + mv)
 * of edges cx, cy: every cell is the inclusion-exclusion of the areas below
 * and left of its four corners, and neighbouring cells share corners, so a
 * disk over m x m cells costs (m + 1)^2 corner areas instead of 4 m^2. */
enum { SPAN_MAX = 12 };
static void disk_cell_areas(double x, double y, double r, int ix0, int iy0, int mu, int mv, double cx, double cy,
                            double *area)
{
    double Q[(SPAN_MAX + 1) * (SPAN_MAX + 1)];
    for (int b = 0; b <= mv; ++b) {
        const double v = (iy0 + b) * cy - y;
        for (int a = 0; a <= mu; ++a) Q[b * (mu + 1) + a] = quadrant((ix0 + a) * cx - x, v, r);
    }
    for (int b = 0; b < mv; ++b)
        for (int a = 0; a < mu; ++a) {
            const double *q = Q + b * (mu + 1) + a;
            double A = q[mu + 2] - q[mu + 1] - q[1] + q[0];
            area[b * mu + a] = A > 0.0 ? A : 0.0;
        }
}

/* Power dissipated in a contact: the normal dashpot m_eff gamma_n v_n^2 and,
 * tangentially, the dashpot m_eff gamma_t |v_t|^2 while the contact sticks or
 * the friction power |F_t . v_t| while it slides (|F_t| at the Coulomb bound). */
static double contact_dissipation(const gf_dem *d, double meff, double fn, double ftx, double fty, double vn,
                                  double vtx, double vty)
{
    double P = meff * d->gn * vn * vn;
    if (d->mu > 0.0f) {
        double ft = sqrt(ftx * ftx + fty * fty);
        if (ft >= d->mu * fabs(fn) * (1.0 - 1e-5)) P += fabs(ftx * vtx + fty * vty);
        else P += meff * d->gt * (vtx * vtx + vty * vty);
    }
    return P;
}

/* wall force of a particle as the wall law gives it at the current state
 * (the spring as stored after the step's update); *diss gets its dissipation */
static void wall_force(const gf_dem *d, double h, double vn, double vt_lin, double r, double w, double m, double spring,
                       double *fn, double *ft, double *diss)
{
    *fn = *ft = *diss = 0.0;
    if (!(h < r && h > -r)) return;
    *fn = d->kn * (r - h) - m * d->gn * vn;
    double vt = vt_lin - r * w;
    if (d->mu > 0.0f) {
        double t = -(d->kt * spring + m * d->gt * vt);
        double cap = d->mu * fabs(*fn);
        if (fabs(t) > cap) t = t > 0 ? cap : -cap;
        *ft = t;
    }
    *diss = contact_dissipation(d, m, *fn, *ft, 0.0, vn, vt, 0.0);
}

gf_status gf_fields_sample(gf_fields *f, const gf_dem *d, int *added)
{
    if (added) *added = 0;
    if (!f || !d) return GF_ERR_ARG;
    if (d->scene.drive != GF_SCENE_DRIVE_NONE && d->step <= d->settle_steps) return GF_OK;
    const int fr = frame_of(f, d);
    int64_t *base = f->sums + (size_t)fr * f->frame_len;
    int64_t *cells = base + 1;
    int64_t *walls = cells + (size_t)f->k.nx * f->k.ny * GF_FIELDS_SUM_COUNT;
    const gf_wall_state ws = gf_dem_walls_at(d, d->step);
    const double ox = ws.left_x, oy = ws.floor_y;
    const double cx = f->k.cx, cy = f->k.cy;
    const int nx = f->k.nx, ny = f->k.ny;
    /* velocities in the container's frame (only the driven walls move) */
    const double ux = ws.moving_vertical ? 0.0 : ws.vx, uy = ws.moving_vertical ? ws.vy : 0.0;

    /* everything the sums are formed from, before any is added: a value
     * that is not finite adds nothing */
    for (int i = 0; i < d->n; ++i) {
        int ok = isfinite(d->x[i]) && isfinite(d->y[i]) && isfinite(d->vx[i]) && isfinite(d->vy[i]) &&
                 isfinite(gf_dem_w(d, i)) && isfinite(gf_dem_r(d, i)) && isfinite(gf_dem_m(d, i));
        for (int q = 0; q < GF_WALLS; ++q) ok = ok && (!d->wall_h[q] || isfinite(d->wall_h[q][i]));
        if (!ok) return GF_ERR_NANINF;
    }
    for (int t = 0; t < d->seg_team; ++t)
        for (int p = d->seg_own[t]; p < d->seg_hi[t]; ++p)
            if (!isfinite(d->pfx[p]) || !isfinite(d->pfy[p])) return GF_ERR_NANINF;
    for (int i = 0; i < d->n; ++i) {
        const double x = d->x[i] - ox, y = d->y[i] - oy, r = gf_dem_r(d, i), m = gf_dem_m(d, i);
        const double vx = d->vx[i] - ux, vy = d->vy[i] - uy;
        const double mpa = m / (GF_PI * r * r);   /* mass per area */
        int ix0 = cell_index(x - r, cx), ix1 = cell_index(x + r, cx);
        int iy0 = cell_index(y - r, cy), iy1 = cell_index(y + r, cy);
        if (ix0 < 0) ix0 = 0;
        if (iy0 < 0) iy0 = 0;
        if (ix1 >= nx) ix1 = nx - 1;
        if (iy1 >= ny) iy1 = ny - 1;
        int mu = ix1 - ix0 + 1;
        const int mv = iy1 - iy0 + 1;
        double area[SPAN_MAX * SPAN_MAX];
        if (mu > 0 && mv > 0 && mu <= SPAN_MAX && mv <= SPAN_MAX)
            disk_cell_areas(x, y, r, ix0, iy0, mu, mv, cx, cy, area);
        else if (mu > 0 && mv > 0) {
            /* a disk over more than SPAN_MAX cells: cell by cell (slow, exact) */
            for (int iy = iy0; iy <= iy1; ++iy)
                for (int ix = ix0; ix <= ix1; ++ix) {
                    double a = gf_fields_disk_rect_area(x, y, r, ix * cx, (ix + 1) * cx, iy * cy, (iy + 1) * cy);
                    if (a > 0.0) add_share(cells + ((size_t)iy * nx + ix) * GF_FIELDS_SUM_COUNT, a, mpa * a, vx, vy);
                }
            mu = 0;
        }
        for (int b = 0; b < mv && mu > 0; ++b)
            for (int a = 0; a < mu; ++a) {
                const double A = area[b * mu + a];
                if (A <= 0.0) continue;
                add_share(cells + ((size_t)(iy0 + b) * nx + ix0 + a) * GF_FIELDS_SUM_COUNT, A, mpa * A, vx, vy);
            }
        /* walls: floor and lid cells along x, side cells along y; a wall
         * contact dissipates in the particle's cell */
        double fn, ft, P, diss = 0.0;
        const double w = gf_dem_w(d, i);
        /* wall springs: none without a tangential law (then mu = 0 and they are not read) */
        double sp[GF_WALLS];
        for (int q = 0; q < GF_WALLS; ++q) sp[q] = d->wall_h[q] ? d->wall_h[q][i] : 0.0;
        int kx = cell_index(x, cx), ky = cell_index(y, cy);
        kx = kx < 0 ? 0 : (kx >= nx ? nx - 1 : kx);
        ky = ky < 0 ? 0 : (ky >= ny ? ny - 1 : ky);
        wall_force(d, d->y[i] - ws.floor_y, d->vy[i] - uy, -(double)d->vx[i], r, w, m, sp[GF_WALL_FLOOR], &fn, &ft, &P);
        if (fn != 0.0 || ft != 0.0) { walls[2 * kx] += fix(fn); walls[2 * kx + 1] += fix(ft); diss += P; }
        if (d->lid_y > 0.0f) {
            wall_force(d, ws.lid_y - d->y[i], uy - d->vy[i], d->vx[i], r, w, m, sp[GF_WALL_LID], &fn, &ft, &P);
            if (fn != 0.0 || ft != 0.0) { walls[2 * (nx + kx)] += fix(fn); walls[2 * (nx + kx) + 1] += fix(ft); diss += P; }
        }
        wall_force(d, d->x[i] - ws.left_x, d->vx[i] - ux, d->vy[i], r, w, m, sp[GF_WALL_LEFT], &fn, &ft, &P);
        if (fn != 0.0 || ft != 0.0) {
            walls[2 * (2 * nx + ky)] += fix(fn);
            walls[2 * (2 * nx + ky) + 1] += fix(ft);
            diss += P;
        }
        wall_force(d, ws.right_x - d->x[i], ux - d->vx[i], -(double)d->vy[i], r, w, m, sp[GF_WALL_RIGHT], &fn, &ft, &P);
        if (fn != 0.0 || ft != 0.0) {
            walls[2 * (2 * nx + ny + ky)] += fix(fn);
            walls[2 * (2 * nx + ny + ky) + 1] += fix(ft);
            diss += P;
        }
        if (diss > 0.0 && ky < ny && y >= 0.0 && y < ny * cy)
            cells[((size_t)ky * nx + kx) * GF_FIELDS_SUM_COUNT + GF_FIELDS_SUM_DISS] += fix(diss);
    }
    /* contacts of the live list: each worker's own entries hold every pair once */
    const gf_pairs *P = &d->pairs[d->cur];
    for (int t = 0; t < d->seg_team; ++t)
        for (int p = d->seg_own[t]; p < d->seg_hi[t]; ++p) {
            int i = P->i[p], j = P->j[p];
            if (i >= d->n) continue;
            double fx = d->pfx[p], fy = d->pfy[p];
            if (fx == 0.0 && fy == 0.0) continue;
            double lx = (double)d->x[i] - d->x[j], ly = (double)d->y[i] - d->y[j];
            double l = sqrt(lx * lx + ly * ly);
            if (!(l > 0.0)) continue;
            const double ri = gf_dem_r(d, i), rj = gf_dem_r(d, j);   /* as the pair list holds them */
            double s = rj / (ri + rj);   /* contact point from j towards i */
            double px = d->x[j] - ox + s * lx, py = d->y[j] - oy + s * ly;
            int ix = cell_index(px, cx), iy = cell_index(py, cy);
            if (ix < 0 || ix >= nx || iy < 0 || iy >= ny) continue;
            int64_t *c = cells + ((size_t)iy * nx + ix) * GF_FIELDS_SUM_COUNT;
            c[GF_FIELDS_SUM_CXX] += fix(fx * lx);
            c[GF_FIELDS_SUM_CXY] += fix(0.5 * (fx * ly + fy * lx));
            c[GF_FIELDS_SUM_CYY] += fix(fy * ly);
            /* relative velocity of the contact point, split as the contact law does */
            const double nxu = lx / l, nyu = ly / l;
            const double vrx = (double)d->vx[i] - d->vx[j], vry = (double)d->vy[i] - d->vy[j];
            const double vn = vrx * nxu + vry * nyu;
            const double wr = ri * gf_dem_w(d, i) + rj * gf_dem_w(d, j);
            const double vtx = vrx - vn * nxu + nyu * wr, vty = vry - vn * nyu - nxu * wr;
            const double fn = fx * nxu + fy * nyu;
            c[GF_FIELDS_SUM_DISS] += fix(contact_dissipation(d, gf_dem_meff(d, P, p), fn, fx - fn * nxu, fy - fn * nyu, vn, vtx, vty));
        }
    base[0] += 1;
    if (added) *added = 1;
    return GF_OK;
}

gf_status gf_fields_add_cells(gf_fields *f, int frame, const gf_fields_cells_desc *c)
{
    if (!c) return GF_ERR_ARG;
    const double rho_s = c->rho_s;
    const float *phi = c->phi, *vx = c->vx, *vz = c->vz, *sxx = c->sxx, *sxy = c->sxy, *syy = c->syy;
    if (!f || !phi || !vx || !vz || frame < 0 || frame >= f->k.frames || !(rho_s > 0.0)) return GF_ERR_ARG;
    const size_t n = (size_t)f->k.nx * f->k.ny;
    for (size_t c = 0; c < n; ++c)
        if (!isfinite(phi[c]) || !isfinite(vx[c]) || !isfinite(vz[c]) || (sxx && !isfinite(sxx[c])) ||
            (sxy && !isfinite(sxy[c])) || (syy && !isfinite(syy[c])))
            return GF_ERR_NANINF;
    int64_t *base = f->sums + (size_t)frame * f->frame_len;
    int64_t *cells = base + 1;
    const double A = f->k.cx * f->k.cy;
    for (size_t c = 0; c < n; ++c) {
        int64_t *q = cells + c * GF_FIELDS_SUM_COUNT;
        add_share(q, phi[c] * A, rho_s * phi[c] * A, vx[c], vz[c]);
        if (sxx) q[GF_FIELDS_SUM_CXX] += fix(sxx[c] * A);
        if (sxy) q[GF_FIELDS_SUM_CXY] += fix(sxy[c] * A);
        if (syy) q[GF_FIELDS_SUM_CYY] += fix(syy[c] * A);
    }
    base[0] += 1;
    return GF_OK;
}

gf_status gf_fields_merge(gf_fields *into, const gf_fields *from)
{
    if (!into || !from) return GF_ERR_ARG;
    if (into->k.frames != from->k.frames || into->k.nx != from->k.nx || into->k.ny != from->k.ny ||
        into->k.cx != from->k.cx || into->k.cy != from->k.cy)
        return GF_ERR_ARG;
    for (size_t q = 0; q < into->k.nsums; ++q) into->sums[q] += from->sums[q];
    return GF_OK;
}

long gf_fields_samples(const gf_fields *f, int frame)
{
    if (!f || frame < -1 || frame >= f->k.frames) return 0;
    long n = 0;
    for (int fr = 0; fr < f->k.frames; ++fr)
        if (frame == -1 || fr == frame) n += (long)f->sums[(size_t)fr * f->frame_len];
    return n;
}

gf_status gf_fields_cell(const gf_fields *f, int frame, int ix, int iy, gf_fields_cell_values *out)
{
    if (!f || !out || frame < -1 || frame >= f->k.frames || ix < 0 || ix >= f->k.nx || iy < 0 || iy >= f->k.ny)
        return GF_ERR_ARG;
    double s[GF_FIELDS_SUM_COUNT] = { 0 };
    long n = 0;
    for (int fr = 0; fr < f->k.frames; ++fr) {
        if (frame != -1 && fr != frame) continue;
        const int64_t *b = f->sums + (size_t)fr * f->frame_len;
        n += (long)b[0];
        const int64_t *c = b + 1 + ((size_t)iy * f->k.nx + ix) * GF_FIELDS_SUM_COUNT;
        for (int q = 0; q < GF_FIELDS_SUM_COUNT; ++q) s[q] += (double)c[q] / FIX;
    }
    memset(out, 0, sizeof *out);
    if (n == 0) return GF_OK;
    const double A = f->k.cx * f->k.cy;
    out->phi = s[GF_FIELDS_SUM_AREA] / (n * A);
    out->mass = s[GF_FIELDS_SUM_MASS] / n;
    out->sxx = s[GF_FIELDS_SUM_CXX] / (n * A);
    out->sxy = s[GF_FIELDS_SUM_CXY] / (n * A);
    out->syy = s[GF_FIELDS_SUM_CYY] / (n * A);
    out->diss = s[GF_FIELDS_SUM_DISS] / (n * A);
    if (s[GF_FIELDS_SUM_MASS] > 0.0) {
        const double M = s[GF_FIELDS_SUM_MASS];
        out->vx = s[GF_FIELDS_SUM_PX] / M;
        out->vy = s[GF_FIELDS_SUM_PY] / M;
        double kxx = s[GF_FIELDS_SUM_KXX] - M * out->vx * out->vx;
        double kxy = s[GF_FIELDS_SUM_KXY] - M * out->vx * out->vy;
        double kyy = s[GF_FIELDS_SUM_KYY] - M * out->vy * out->vy;
        out->T = 0.5 * (kxx + kyy) / M;
        if (out->T < 0.0) out->T = 0.0;   /* rounding of an exactly uniform flow */
        out->sxx += kxx / (n * A);
        out->sxy += kxy / (n * A);
        out->syy += kyy / (n * A);
    }
    return GF_OK;
}

gf_status gf_fields_wall(const gf_fields *f, int frame, int wall, int k, double *fn, double *ft)
{
    if (!f || !fn || !ft || frame < -1 || frame >= f->k.frames || wall < 0 || wall >= GF_FIELDS_WALL_COUNT || k < 0)
        return GF_ERR_ARG;
    const int len = wall < GF_FIELDS_WALL_LEFT ? f->k.nx : f->k.ny;
    if (k >= len) return GF_ERR_ARG;
    const int off = wall == GF_FIELDS_WALL_FLOOR ? 0 : wall == GF_FIELDS_WALL_LID ? f->k.nx : wall == GF_FIELDS_WALL_LEFT ? 2 * f->k.nx
                                                                                               : 2 * f->k.nx + f->k.ny;
    double a = 0.0, b = 0.0;
    long n = 0;
    for (int fr = 0; fr < f->k.frames; ++fr) {
        if (frame != -1 && fr != frame) continue;
        const int64_t *base = f->sums + (size_t)fr * f->frame_len;
        n += (long)base[0];
        const int64_t *w = base + 1 + (size_t)f->k.nx * f->k.ny * GF_FIELDS_SUM_COUNT;
        a += (double)w[2 * (off + k)] / FIX;
        b += (double)w[2 * (off + k) + 1] / FIX;
    }
    *fn = n ? a / n : 0.0;
    *ft = n ? b / n : 0.0;
    return GF_OK;
}
