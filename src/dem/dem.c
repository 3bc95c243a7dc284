/*
 * DEM solver: memory plan, placement, and the time loop.
 */
#include <math.h>
#include <string.h>
#include "dem_internal.h"
#include "../core/arena.h"
#include "../core/finite.h"
#include "../core/fault.h"

static const double GF_PI = 3.14159265358979323846;

typedef struct dem_dims {
    int n, np, cap_pairs, ncx, ncy, inc_k;
    int history;            /* pairs and walls keep tangential springs (friction or the general kernel) */
    int spin;               /* spins and torques (gf_dem_scene_spin) */
    int mono;               /* one radius for all (gf_dem_scene_mono) */
    double cell, y_top;
} dem_dims;

static int round_up(int v, int m) { return (v + m - 1) / m * m; }

/* A cell or site count from a non-negative real ratio, as an int in
 * [1, hi]: converting a value beyond int (a tiny cell, a huge drive
 * amplitude) would be undefined. */
static int count_of(double v, int hi) { return !(v >= 1.0) ? 1 : (v >= (double)hi ? hi : (int)v); }

/* The rain's column: disks of the mean area at rain_fraction, band by band
 * (a band is diameter_max tall); the top of its last full band. */
static double rain_mean_area(const gf_scene *s)
{
    const double a = s->diameter_min, b = s->diameter_max;
    return 0.25 * GF_PI * (a * a + a * b + b * b) / 3.0;
}
static int rain_band_quota(const gf_scene *s)
{
    return count_of(s->rain_fraction * s->width * s->diameter_max / rain_mean_area(s), s->count);
}
static double rain_top(const gf_scene *s)
{
    return ceil((double)s->count / rain_band_quota(s)) * s->diameter_max;
}

/* Columns of the scene's lattice (at least one, at most the particles). */
static int lattice_columns(const gf_scene *s) { return count_of(floor(s->width / s->lattice_spacing), s->count); }

static dem_dims dims_of(const gf_scene *s)
{
    dem_dims k;
    k.n = s->count;
    k.np = round_up(s->count + 2, GF_W);
    k.inc_k = s->neighbors;
    k.history = gf_dem_scene_history(s);
    k.spin = gf_dem_scene_spin(s);
    k.mono = gf_dem_scene_mono(s);
    k.cap_pairs = round_up((int)(((long)s->count * s->neighbors + 1) / 2), GF_W) + GF_W;
    double A = gf_scene_amplitude(s);
    k.cell = s->diameter_max + s->skin;
    double xr = s->width + (s->drive == GF_SCENE_DRIVE_HORIZONTAL ? 2.0 * A : 0.0);
    double top;
    if (s->height > 0.0) {
        top = s->height;
    } else {
        /* open top: an estimate of the bed height; particles above it are
         * clamped into the top row, which costs speed, never correctness */
        top = (double)s->count * s->diameter_max * s->diameter_max / s->width;
        if (s->placement == GF_SCENE_PLACE_LATTICE) {
            int cols = lattice_columns(s);
            double rows = ceil((double)s->count / cols);
            if (rows * s->lattice_spacing > top) top = rows * s->lattice_spacing;
        } else if (s->placement == GF_SCENE_PLACE_RAIN && rain_top(s) > top) {
            top = rain_top(s);
        }
        top = 1.1 * top + 4.0 * s->diameter_max;
    }
    top += (gf_scene_drive_moves_floor(s->drive) ? 2.0 * A : 0.0);
    k.y_top = top;
    /* at most 2^16 cells across and 2^24 in all: beyond, positions are
     * clamped into the border cells (correct, only slower) */
    k.ncx = count_of(ceil(xr / k.cell), 1 << 16);
    k.ncy = count_of(ceil(top / k.cell), (1 << 24) / k.ncx);
    return k;
}

/* The arrays a step touches, placed apart (GF_DEM_GAP, dem_internal.h)
 * when *q >= 0: keep 0 leaves one out (NULL); every array counts for the
 * stagger, kept or not, so that leaving one out saves its bytes and its gap
 * and moves no other array's stagger. */
static void *take_apart(gf_arena *a, int keep, size_t bytes, int *q)
{
    const int k = *q >= 0 ? (*q)++ : -1;
    if (!keep) return NULL;
#if GF_DEM_GAP
    if (k >= 0 && bytes >= GF_DEM_GAP) (void)gf_arena_take(a, GF_DEM_GAP + GF_ALIGN * (size_t)(k % 7));
#else
    (void)k;
#endif
    return gf_arena_take(a, bytes);
}
#define GF_TAKE_APART(a, keep, type, count) ((type *)take_apart((a), (keep), sizeof(type) * (size_t)(count), &apart))

/* One layout for both planning (a.base == NULL) and placing. What the
 * scene does not need is left out (NULL): the springs and wall springs
 * without history, the spins and torques without spin, the per-particle and
 * per-pair radii and masses of a monodisperse scene, and their undo copies. */
static void layout(gf_arena *a, gf_dem *d, const dem_dims *k)
{
    const int np = k->np, P = k->cap_pairs, nc = k->ncx * k->ncy;
    const int S = k->spin, R = !k->mono, H = k->history;
    /* arrays taken apart so far (the stagger); -1: packed, in a build
     * without threads or a scene whose particle arrays are under a page
     * (a few hundred disks, too few for a team to pay) */
#if GF_DEM_GAP
    int apart = sizeof(float) * (size_t)np >= GF_DEM_GAP ? 0 : -1;
#else
    int apart = -1;
#endif
    struct { float **p; int keep; } pf[] = {
        { &d->x, 1 }, { &d->y, 1 }, { &d->vx, 1 }, { &d->vy, 1 }, { &d->w, S }, { &d->r, R }, { &d->m, R },
        { &d->hdtm, R }, { &d->hdti, R && S }, { &d->fx, 1 }, { &d->fy, 1 }, { &d->tq, S }, { &d->x0, 1 },
        { &d->y0, 1 }, { &d->xlo, 1 }, { &d->ylo, 1 }, { &d->wall_h[0], H }, { &d->wall_h[1], H },
        { &d->wall_h[2], H }, { &d->wall_h[3], H }, { &d->sort_x, 1 }, { &d->sort_y, 1 }, { &d->sort_r, R },
        { &d->x_alt, 1 }, { &d->y_alt, 1 }, { &d->vx_alt, 1 }, { &d->vy_alt, 1 }, { &d->w_alt, S } };
    for (size_t q = 0; q < sizeof pf / sizeof pf[0]; ++q) *pf[q].p = GF_TAKE_APART(a, pf[q].keep, float, np);
    for (int b = 0; b < 2; ++b) {
        d->pairs[b].i = GF_TAKE_APART(a, 1, int32_t, P);
        d->pairs[b].j = GF_TAKE_APART(a, 1, int32_t, P);
        d->pairs[b].meff = GF_TAKE_APART(a, R, float, P);
        d->pairs[b].ri = GF_TAKE_APART(a, R, float, P);
        d->pairs[b].rj = GF_TAKE_APART(a, R, float, P);
        d->pairs[b].hx = GF_TAKE_APART(a, H, float, P);
        d->pairs[b].hy = GF_TAKE_APART(a, H, float, P);
        d->pairs[b].start = GF_TAKE_APART(a, 1, int32_t, np);
        d->pairs[b].stop = GF_TAKE_APART(a, 1, int32_t, np);
    }
    d->pfx = GF_TAKE_APART(a, 1, float, P);
    d->pfy = GF_TAKE_APART(a, 1, float, P);
    d->ptq = GF_TAKE_APART(a, S, float, P);
    d->pf4 = GF_TAKE_APART(a, GF_NEAR, float, 4 * (size_t)P);
    d->xv = GF_TAKE_APART(a, GF_NEAR, float, 4 * (size_t)np);
    d->xv_alt = GF_TAKE_APART(a, GF_NEAR, float, 4 * (size_t)np);
    d->inc_t = GF_TAKE_APART(a, 1, int32_t, (size_t)np * k->inc_k);
    d->inc_sign_t = GF_TAKE_APART(a, 1, float, (size_t)np * k->inc_k);
    d->inc_cnt = GF_TAKE_APART(a, 1, float, np);
    d->chunk_kmax = GF_TAKE_APART(a, 1, int32_t, np / GF_W);
    /* the pass's two runs, xv and pf4: builds with window reads only */
    d->inc_nj = GF_TAKE_APART(a, GF_NEAR, float, np);
    d->inc_irel = GF_TAKE_APART(a, GF_NEAR, int32_t, np);
    d->chunk_split = GF_TAKE_APART(a, GF_NEAR, int32_t, 4 * (np / GF_W));
    d->chunk_cost = GF_TAKE_APART(a, 1, int32_t, np / GF_W + 1);
    d->id = GF_TAKE_APART(a, 1, int32_t, np);
    d->slot = GF_TAKE_APART(a, 1, int32_t, np);
    d->cell_start = GF_TAKE_APART(a, 1, int32_t, nc + 1);
    d->cell_idx = GF_TAKE_APART(a, 1, int32_t, np);
    d->pcell = GF_TAKE_APART(a, 1, int32_t, np);
    d->chunk_sums[0] = GF_TAKE_APART(a, 1, float, 3 * (np / GF_W));
    d->chunk_sums[1] = GF_TAKE_APART(a, 1, float, 3 * (np / GF_W));
    gf_dem_undo *u = &d->undo;
    for (int q = 0; q < GF_UNDO_PART; ++q) {
        int keep = q == GF_UNDO_W || q == GF_UNDO_TQ ? S : (q >= GF_UNDO_WALL ? H : 1);
        u->part[q] = keep ? GF_TAKE(a, float, np) : NULL;
    }
    u->pfx = GF_TAKE(a, float, P);
    u->pfy = GF_TAKE(a, float, P);
    u->ptq = S ? GF_TAKE(a, float, P) : NULL;
    u->hx = H ? GF_TAKE(a, float, P) : NULL;
    u->hy = H ? GF_TAKE(a, float, P) : NULL;
    u->id = GF_TAKE(a, int32_t, np);
    struct { float **p; int keep; } ul[] = { { &u->r, R }, { &u->m, R }, { &u->hdtm, R }, { &u->hdti, R && S },
                                             { &u->x0, 1 }, { &u->y0, 1 } };
    for (size_t q = 0; q < sizeof ul / sizeof ul[0]; ++q) *ul[q].p = ul[q].keep ? GF_TAKE(a, float, np) : NULL;
}

size_t gf_dem_bytes(const gf_scene *s)
{
    if (gf_scene_check(s, NULL) != GF_OK) return 0;
    dem_dims k = dims_of(s);
    gf_arena a = gf_arena_plan();
    gf_dem tmp;
    (void)gf_arena_take(&a, sizeof(gf_dem));
    layout(&a, &tmp, &k);
    return gf_arena_bytes(&a);
}

/* t_0 / 10, t_0 = pi / omega_0 the undamped contact time of the lightest
 * pair (the stiffest mode: kn, or 3 kt for the tangential spring of two disks
 * that also roll), and at most 0.5 / gamma for the explicit dashpot. Not the
 * single-spring bound 2 / omega_0: a light disk held by several contacts has
 * modes above omega_0, and a settled bed of the smoke scene at 0.9 x 2 / omega_0
 * explodes (tests/test_extreme.c). */
double gf_dem_dt_limit(const gf_scene *s)
{
    double rmin = 0.5 * s->diameter_min;
    double mmin = s->areal_density * GF_PI * rmin * rmin;
    double meff = 0.5 * mmin;
    double k = s->kn, g = s->gamma_n;
    const int fric = s->mu > 0.0 || gf_scene_settle_mu(s) > 0.0;
    if (fric && 3.0 * s->kt > k) k = 3.0 * s->kt; /* tangential mode with rolling */
    if (fric && 3.0 * s->gamma_t > g) g = 3.0 * s->gamma_t;
    double lim = 0.1 * GF_PI / sqrt(k / meff);
    return g > 0.0 && 0.5 / g < lim ? 0.5 / g : lim;
}

double gf_dem_contact_time(double kn, double gamma_n, double m1, double m2)
{
    double meff = m2 > 0.0 ? m1 * m2 / (m1 + m2) : m1;
    double w2 = kn / meff - 0.25 * gamma_n * gamma_n;
    return w2 > 0.0 ? GF_PI / sqrt(w2) : INFINITY;
}

double gf_dem_contact_restitution(double kn, double gamma_n, double m1, double m2)
{
    double tc = gf_dem_contact_time(kn, gamma_n, m1, m2);
    return isfinite(tc) ? exp(-0.5 * gamma_n * tc) : 0.0;
}

static void reset_ids(gf_dem *d)
{
    for (int k = 0; k < d->np; ++k) d->id[k] = d->slot[k] = k;
}

/* Ghosts: zero radius and mass, far apart (the arrays start at zero, and
 * the arrays an instance leaves out need nothing). */
static void set_ghosts(gf_dem *d)
{
    for (int i = d->n; i < d->np; ++i) {
        d->x[i] = -1.0e6f * (float)(1 + i - d->n);
        d->y[i] = -1.0e6f * (float)(1 + i - d->n);
        d->vx[i] = d->vy[i] = 0.0f;
        d->fx[i] = d->fy[i] = 0.0f;
        d->x0[i] = d->x[i];
        d->y0[i] = d->y[i];
        d->x_alt[i] = d->x[i]; d->y_alt[i] = d->y[i];
        d->vx_alt[i] = d->vy_alt[i] = 0.0f;
    }
}

/* Radius, mass, dt/(2m) and dt/(2I) of a disk of this diameter. */
typedef struct disk_consts { float r, m, hdtm, hdti; } disk_consts;
static disk_consts disk_of(const gf_scene *s, float diameter)
{
    double r = 0.5 * diameter;
    double m = s->areal_density * GF_PI * r * r;
    disk_consts c = { (float)r, (float)m, (float)(0.5 * s->dt / m), (float)(0.5 * s->dt / (0.5 * m * r * r)) };
    return c;
}

/* The constants of a monodisperse instance: those set_mass gives every disk
 * of the general kernel, so both give the same bits; rows of GF_W lanes for
 * chunks of real particles, of the last real ones and ghosts, of ghosts. */
static void set_mono(gf_dem *d)
{
    disk_consts c = disk_of(&d->scene, (float)d->scene.diameter_min);
    d->mono_r = c.r;
    d->mono_m = c.m;
    d->mono_meff = c.m * c.m / (c.m + c.m);   /* m_i m_j / (m_i + m_j) as the pair list forms it */
    d->mono_hdtm = c.hdtm;
    d->mono_hdti = c.hdti;
    const int last = d->n / GF_W * GF_W;     /* first slot of the chunk that holds ghosts */
    for (int kind = 0; kind < 3; ++kind)
        for (int l = 0; l < GF_W; ++l) {
            int real = kind == 0 || (kind == 1 && last + l < d->n);
            d->mono_row[kind][GF_ROW_R][l] = real ? c.r : 0.0f;
            d->mono_row[kind][GF_ROW_M][l] = real ? c.m : 0.0f;
            d->mono_row[kind][GF_ROW_HDTM][l] = real ? c.hdtm : 0.0f;
            d->mono_row[kind][GF_ROW_HDTI][l] = real ? c.hdti : 0.0f;
        }
}

static void clear_lists(gf_dem *d)
{
    for (int b = 0; b < 2; ++b) {
        memset(d->pairs[b].start, 0, sizeof(int32_t) * (size_t)d->np);
        memset(d->pairs[b].stop, 0, sizeof(int32_t) * (size_t)d->np);
    }
    d->npairs = 0;
    d->seg_team = 1;
    d->seg_lo[0] = d->seg_own[0] = d->seg_hi[0] = 0;
    d->part_lo[0] = 0;
    d->part_hi[0] = d->np;
    if (d->chunk_split)
        for (int c = 0; c < d->np / GF_W; ++c) d->chunk_split[4 * c + 2] = -1;
}

gf_status gf_dem_init(gf_dem **out, const gf_scene *s, void *buf, size_t size)
{
    if (!out || !s || !buf) return GF_ERR_ARG;
    *out = NULL;
    if (gf_scene_check(s, NULL) != GF_OK) return GF_ERR_ARG;
    if (s->dt > gf_dem_dt_limit(s) && !s->allow_unstable_dt) return GF_ERR_UNSTABLE;
    dem_dims k = dims_of(s);
    gf_arena a = gf_arena_make(buf, size);
    gf_dem *d = GF_TAKE(&a, gf_dem, 1);
    if (!d) return GF_ERR_CAPACITY;
    memset(d, 0, sizeof *d);
    d->leave_at = GF_LEAVE_AT;
    layout(&a, d, &k);
    if (a.overflow) return GF_ERR_CAPACITY;
    /* every array starts at zero: an instance stepped before its particles
     * are placed holds finite values (disks of radius 0 at the origin) */
    unsigned char *arrays = (unsigned char *)(d + 1);
    memset(arrays, 0, (size_t)(a.base + a.used - arrays));

    d->scene = *s;
    d->n = k.n;
    d->np = k.np;
    d->spin = k.spin;
    d->mono = k.mono;
    d->cap_pairs = k.cap_pairs;
    d->inc_k = k.inc_k;
    for (int c = 0; c <= k.np / GF_W; ++c) d->chunk_cost[c] = c; /* uniform until the first rebuild */
    d->ncx = k.ncx;
    d->ncy = k.ncy;
    d->cell_inv = (float)(1.0 / k.cell);
    d->grid_x0 = 0.0f;
    d->grid_y0 = 0.0f;
    d->kn = (float)s->kn; d->gn = (float)s->gamma_n;
    d->kt = (float)s->kt; d->gt = (float)s->gamma_t;
    d->mu = (float)s->mu; d->mu_settle = (float)gf_scene_settle_mu(s); d->dt = (float)s->dt; d->g = (float)s->g;
    d->half_skin_sq = (float)(0.25 * s->skin * s->skin);
    d->skin = (float)s->skin;
    d->lid_y = (float)s->height;
    d->width = (float)s->width;
    d->blowup_overlap = 0.25f * (float)s->diameter_min;
    {
        /* the drive: the phase of a step exactly in 64-bit fixed point (a
         * wrapping product gives the phase of any step), the sines in float */
        const double amp = gf_scene_amplitude(s), omega = 2.0 * GF_PI / s->period;
        const double inc = (double)d->dt / s->period;   /* periods a step, < 1 */
        d->amp = (float)amp;
        d->amp_w = (float)(amp * omega);
        d->phase_inc = inc > 0.0 && inc < 1.0 ? (uint64_t)ldexp(inc, 64) : 0;
        d->cycle_steps = gf_scene_cycle_steps(s);
        d->motion_steps = lround(s->period / s->dt);
    }
    d->settle_steps = gf_scene_settle_steps(s);

    set_mono(d);
    set_ghosts(d);
    clear_lists(d);
    d->cut_frac[0] = 0;
    d->cut_frac[1] = GF_CUT_ONE;
    d->cut_step = GF_CUT_ONE / 64;
    reset_ids(d);
    d->need_rebuild = 1;
    d->forces_valid = 0;
    *out = d;
    return GF_OK;
}

/* a monodisperse instance keeps no per-particle values: nothing to set */
static void set_mass(gf_dem *d, int i, float diameter)
{
    if (d->mono) return;
    disk_consts c = disk_of(&d->scene, diameter);
    d->r[i] = c.r;
    d->m[i] = c.m;
    d->hdtm[i] = c.hdtm;
    if (d->hdti) d->hdti[i] = c.hdti;
}

static void reset_dynamics(gf_dem *d)
{
    memset(d->xlo, 0, sizeof(float) * (size_t)d->np);
    memset(d->ylo, 0, sizeof(float) * (size_t)d->np);
    for (int q = 0; q < GF_WALLS; ++q)
        if (d->wall_h[q]) memset(d->wall_h[q], 0, sizeof(float) * (size_t)d->np);
    clear_lists(d);
    d->need_rebuild = 1;
    d->forces_valid = 0;
    d->step = 0;
    d->max_overlap = 0.0f;
    d->sum_ke = d->sum_com_y = (gf_ff){ 0.0f, 0.0f };
    d->driven_steps = 0;
    d->total_mass = 0.0;
    for (int i = 0; i < d->n; ++i) d->total_mass += gf_dem_m(d, i);
    d->inv_mass = d->total_mass > 0.0 ? (float)(1.0 / d->total_mass) : 0.0f;
}

gf_status gf_dem_place_lattice(gf_dem *d)
{
    if (!d || d->scene.placement != GF_SCENE_PLACE_LATTICE) return GF_ERR_ARG;
    const gf_scene *s = &d->scene;
    const double sp = s->lattice_spacing, j = s->lattice_jitter;
    if (!(s->width >= sp)) return GF_ERR_ARG;
    int cols = lattice_columns(s);
    int rows = (d->n + cols - 1) / cols;
    double top = (rows - 0.5) * sp + j + 0.5 * s->diameter_max;
    if (s->height > 0.0 && top > s->height) return GF_ERR_ARG;
    gf_rng rng = gf_rng_seed(s->seed);
    reset_ids(d);
    for (int i = 0; i < d->n; ++i) {
        int cx = i % cols, cy = i / cols;
        double dia = s->diameter_min + (s->diameter_max - s->diameter_min) * gf_rng_uniform(&rng);
        double jx = j * (2.0 * gf_rng_uniform(&rng) - 1.0);
        double jy = j * (2.0 * gf_rng_uniform(&rng) - 1.0);
        d->x[i] = (float)((cx + 0.5) * sp + jx);
        d->y[i] = (float)((cy + 0.5) * sp + jy);
        d->vx[i] = d->vy[i] = 0.0f;
        if (d->w) d->w[i] = 0.0f;
        set_mass(d, i, (float)dia);
    }
    reset_dynamics(d);
    return GF_OK;
}

/* Random sequential addition band by band: a disk of band b can touch only
 * disks of bands b - 1 and b (the bands above are still empty), so each try
 * checks the disks placed since band b - 1 began. A band takes its quota or
 * as many as 64 tries a disk allow, then the next band opens. */
gf_status gf_dem_place_rain(gf_dem *d)
{
    if (!d || d->scene.placement != GF_SCENE_PLACE_RAIN) return GF_ERR_ARG;
    const gf_scene *s = &d->scene;
    const double W = s->width, hb = s->diameter_max;
    const int quota = rain_band_quota(s);
    gf_rng rng = gf_rng_seed(s->seed);
    reset_ids(d);
    int band_prev = 0, band_cur = 0, in_band = 0;
    double yb = 0.0;
    for (int i = 0; i < d->n; ++i) {
        const double dia = s->diameter_min + (s->diameter_max - s->diameter_min) * gf_rng_uniform(&rng);
        const double r = 0.5 * dia;
        for (;;) {
            int placed = 0;
            for (int t = 0; t < 64 && in_band < quota && !placed; ++t) {
                /* the check sees the float positions the disks keep */
                const double y0 = yb > r ? yb : r;
                const double x = (float)(r + (W - 2.0 * r) * gf_rng_uniform(&rng));
                const double y = (float)(y0 + (yb + hb - y0) * gf_rng_uniform(&rng));
                int free = 1;
                for (int j = band_prev; j < i && free; ++j) {
                    double dx = x - d->x[j], dy = y - d->y[j], rr = r + (double)gf_dem_r(d, j);
                    free = dx * dx + dy * dy >= rr * rr;
                }
                if (free) {
                    d->x[i] = (float)x;
                    d->y[i] = (float)y;
                    placed = 1;
                }
            }
            if (placed) break;
            band_prev = band_cur;   /* the band is full: the next one opens */
            band_cur = i;
            in_band = 0;
            yb += hb;
        }
        ++in_band;
        d->vx[i] = d->vy[i] = 0.0f;
        if (d->w) d->w[i] = 0.0f;
        set_mass(d, i, (float)dia);
        if (s->height > 0.0 && d->y[i] + r > s->height) return GF_ERR_ARG;
    }
    reset_dynamics(d);
    return GF_OK;
}

gf_status gf_dem_set_particles(gf_dem *d, const gf_dem_particles_desc *in, gf_fault *fault)
{
    gf__fault_clear(fault);
    if (!in) return gf__fault(fault, GF_ERR_ARG, "particles", -1, -1, "a description of the particles (NULL given)", NULL);
    const int n = in->n;
    const float *x = in->x, *y = in->y, *vx = in->vx, *vy = in->vy, *w = in->w, *dia = in->d;
    const float max_overlap = in->max_overlap;
    if (!d || !x || !y || !vx || !vy || !dia) {
        const char *key = !d ? "dem" : !x ? "x" : !y ? "y" : !vx ? "vx" : !vy ? "vy" : "d";
        return gf__fault(fault, GF_ERR_ARG, key, -1, -1, "an array of n floats (NULL given)", NULL);
    }
    if (n != d->n) return gf__fault(fault, GF_ERR_ARG, "n", -1, -1, "the scene's particle count", NULL);
    const gf_scene *s = &d->scene;
    for (int i = 0; i < n; ++i) {
        float wi = w ? w[i] : 0.0f;
        if (!isfinite(x[i]) || !isfinite(y[i]) || !isfinite(vx[i]) || !isfinite(vy[i]) ||
            !isfinite(wi) || !isfinite(dia[i])) {
            const char *key = !isfinite(x[i]) ? "x" : !isfinite(y[i]) ? "y" : !isfinite(vx[i]) ? "vx"
                            : !isfinite(vy[i]) ? "vy" : !isfinite(wi) ? "w" : "d";
            return gf__fault(fault, GF_ERR_NANINF, key, i, -1, "finite values", NULL);
        }
        /* an instance without spin (no friction, or no rotation built in)
         * cannot hold one: it would be lost */
        if (wi != 0.0f && !d->w)
            return gf__fault(fault, GF_ERR_ARG, "w", i, -1, "spin 0 (this instance keeps no spins)", NULL);
        float r = 0.5f * dia[i];
        /* diameters within the scene's range keep the cell list valid */
        if (!(dia[i] >= (float)s->diameter_min * (1.0f - 1e-6f)) || !(dia[i] <= (float)s->diameter_max * (1.0f + 1e-6f)))
            return gf__fault(fault, GF_ERR_ARG, "d", i, -1, "diameters in [diameter_min, diameter_max]", NULL);
        if (x[i] - r < -max_overlap || x[i] + r > (float)s->width + max_overlap)
            return gf__fault(fault, GF_ERR_ARG, "x", i, -1, "disks within [0, width], max_overlap allowed", NULL);
        if (y[i] - r < -max_overlap || (s->height > 0.0 && y[i] + r > (float)s->height + max_overlap))
            return gf__fault(fault, GF_ERR_ARG, "y", i, -1, "disks above the floor (and below the lid), max_overlap allowed", NULL);
    }
    /* overlap check through the solver's own cell list (cells >= d_max + skin);
     * the rebuild renumbers the slots, id[] gives back the caller's numbers.
     * Until the particles are accepted the old ones are kept (the old state
     * need not be finite: these replace it). */
    (void)gf_dem_undo_save(d);
    gf_dem_undo_layout(d);
    reset_ids(d);
    for (int i = 0; i < n; ++i) {
        d->x[i] = x[i]; d->y[i] = y[i];
        if (d->r) { d->r[i] = 0.5f * dia[i]; d->m[i] = 1.0f; }
    }
    clear_lists(d);
    gf_status st = gf_dem_rebuild(d, 1);
    if (st != GF_OK) {
        gf_dem_undo_restore(d);
        return st == GF_ERR_CAPACITY ? gf__fault(fault, st, "neighbors", -1, -1,
                                                 "at most the scene's solver.neighbors neighbours a particle", NULL)
                                     : st;
    }
    const gf_pairs *P = &d->pairs[d->cur];
    for (int p = 0; p < d->npairs; ++p) {
        int i = P->i[p], j = P->j[p];
        float dx = d->x[i] - d->x[j], dy = d->y[i] - d->y[j];
        float ov = gf_dem_r(d, i) + gf_dem_r(d, j) - sqrtf(dx * dx + dy * dy);
        if (ov > max_overlap) {
            int a = d->id[i], b = d->id[j];
            gf_dem_undo_restore(d);
            return gf__fault(fault, GF_ERR_OVERLAP, "max_overlap", a < b ? a : b, a < b ? b : a,
                             "pairs overlapping by at most max_overlap", NULL);
        }
    }
    for (int i = 0; i < n; ++i) {
        int k = d->slot[i];
        d->vx[k] = vx[i]; d->vy[k] = vy[i];
        if (d->w) d->w[k] = w ? w[i] : 0.0f;
        set_mass(d, k, dia[i]);
    }
    reset_dynamics(d);
    return GF_OK;
}

gf_dem_view gf_dem_get_view(const gf_dem *d)
{
    gf_dem_view v;
    v.n = d->n;
    v.x = d->x; v.y = d->y; v.vx = d->vx; v.vy = d->vy; v.w = d->w;
    v.r = d->r; v.m = d->m; v.fx = d->fx; v.fy = d->fy;
    v.radius = d->mono ? d->mono_r : 0.0f;
    v.mass = d->mono ? d->mono_m : 0.0f;
    v.id = d->id; v.slot = d->slot;
    return v;
}

gf_dem_stats gf_dem_get_stats(const gf_dem *d)
{
    gf_dem_stats st;
    gf_wall_state ws = gf_dem_walls_at(d, d->step);
    st.step = d->step;
    st.time = (double)d->step * d->scene.dt;
    st.drive_time = d->step > d->settle_steps ? (double)(d->step - d->settle_steps) * d->scene.dt : 0.0;
    st.ke = gf_ff_double(d->ke);
    st.ke_rot = gf_ff_double(d->ke_rot);
    st.com_y = d->com_y;
    st.max_overlap = d->max_overlap;
    st.wall_y = ws.floor_y;
    st.wall_x = ws.left_x;
    st.rebuilds = d->rebuilds;
    st.pairs = d->npairs;
    st.contacts = d->contacts;
    st.driven_steps = d->driven_steps;
    st.mean_ke_driven = d->driven_steps ? gf_ff_double(d->sum_ke) / d->driven_steps : 0.0;
    st.mean_com_y_driven = d->driven_steps ? gf_ff_double(d->sum_com_y) / d->driven_steps : 0.0;
    st.solo_steps = d->solo_steps;
    return st;
}

void gf_dem_reset_max_overlap(gf_dem *d) { d->max_overlap = 0.0f; }

/* ---------------------------------------------------------------- undo */


static void undo_arrays(gf_dem *d, float *a[GF_UNDO_PART])
{
    float *p[GF_UNDO_PART] = { d->x, d->y, d->vx, d->vy, d->w, d->fx, d->fy, d->tq, d->xlo, d->ylo };
    for (int q = 0; q < GF_WALLS; ++q) p[GF_UNDO_WALL + q] = d->wall_h[q];
    memcpy(a, p, sizeof p);
}

gf_status gf_dem_undo_save(gf_dem *d)
{
    gf_dem_undo *u = &d->undo;
    float *a[GF_UNDO_PART];
    undo_arrays(d, a);
    /* positions, velocities, spins and radii are checked; the stored forces
     * too when the next step uses them */
    const int checked = d->forces_valid ? GF_UNDO_XLO : GF_UNDO_FX;
    int ok = !d->r || gf_all_finite(d->r, (size_t)d->np);
    for (int q = 0; q < GF_UNDO_PART; ++q)
        if (a[q]) ok &= gf_copy_finite(u->part[q], a[q], (size_t)d->np) | (q >= checked);
    const gf_pairs *P = &d->pairs[d->cur];
    const int e = d->seg_hi[d->seg_team - 1];
    const size_t b = sizeof(float) * (size_t)e;
    if (P->hx) { memcpy(u->hx, P->hx, b); memcpy(u->hy, P->hy, b); }
    memcpy(u->pfx, d->pfx, b); memcpy(u->pfy, d->pfy, b);
    if (d->ptq) memcpy(u->ptq, d->ptq, b);
    u->entries = e;
    u->layout_saved = 0;
    u->step = d->step; u->rebuilds = d->rebuilds; u->driven_steps = d->driven_steps;
    u->need_rebuild = d->need_rebuild; u->forces_valid = d->forces_valid; u->contacts = d->contacts;
    u->npairs = d->npairs; u->seg_team = d->seg_team; u->cut_step = d->cut_step;
    u->ke = d->ke; u->ke_rot = d->ke_rot; u->com_y = d->com_y; u->sum_ke = d->sum_ke; u->sum_com_y = d->sum_com_y;
    u->max_overlap = d->max_overlap;
    memcpy(u->cut_frac, d->cut_frac, sizeof u->cut_frac);
    memcpy(u->cut_sign, d->cut_sign, sizeof u->cut_sign);
    memcpy(u->wait_mark, d->wait_mark, sizeof u->wait_mark);
    return ok ? GF_OK : GF_ERR_NANINF;
}

void gf_dem_undo_layout(gf_dem *d)
{
    gf_dem_undo *u = &d->undo;
    if (u->layout_saved) return;
    const size_t b = sizeof(float) * (size_t)d->np;
    memcpy(u->id, d->id, sizeof(int32_t) * (size_t)d->np);
    if (d->r) { memcpy(u->r, d->r, b); memcpy(u->m, d->m, b); memcpy(u->hdtm, d->hdtm, b); }
    if (d->hdti) memcpy(u->hdti, d->hdti, b);
    memcpy(u->x0, d->x0, b); memcpy(u->y0, d->y0, b);
    u->layout_saved = 1;
}

void gf_dem_undo_restore(gf_dem *d)
{
    gf_dem_undo *u = &d->undo;
    if (u->layout_saved) {
        const size_t b = sizeof(float) * (size_t)d->np;
        memcpy(d->id, u->id, sizeof(int32_t) * (size_t)d->np);
        for (int k = 0; k < d->np; ++k) d->slot[d->id[k]] = k;
        if (d->r) { memcpy(d->r, u->r, b); memcpy(d->m, u->m, b); memcpy(d->hdtm, u->hdtm, b); }
        if (d->hdti) memcpy(d->hdti, u->hdti, b);
        memcpy(d->x0, u->x0, b); memcpy(d->y0, u->y0, b);
        memcpy(d->cut_frac, u->cut_frac, sizeof u->cut_frac);
        memcpy(d->cut_sign, u->cut_sign, sizeof u->cut_sign);
        memcpy(d->wait_mark, u->wait_mark, sizeof u->wait_mark);
        d->cut_step = u->cut_step;
        if (u->need_rebuild) {
            clear_lists(d);   /* the lists were empty, waiting for a rebuild */
        } else if (gf_dem_relist(d, u->seg_team) != GF_OK || d->npairs != u->npairs ||
                   d->seg_hi[d->seg_team - 1] != u->entries) {
            /* not expected (see gf_dem_relist): the particles are put back
             * and the next call rebuilds the list from them */
            clear_lists(d);
            u->need_rebuild = 1;
            u->forces_valid = 0;
            u->npairs = 0;
            u->entries = 0;
        }
        u->layout_saved = 0;
    }
    float *a[GF_UNDO_PART];
    undo_arrays(d, a);
    for (int q = 0; q < GF_UNDO_PART; ++q)
        if (a[q]) memcpy(a[q], u->part[q], sizeof(float) * (size_t)d->np);
    gf_pairs *P = &d->pairs[d->cur];
    const size_t b = sizeof(float) * (size_t)u->entries;
    if (P->hx) { memcpy(P->hx, u->hx, b); memcpy(P->hy, u->hy, b); }
    memcpy(d->pfx, u->pfx, b); memcpy(d->pfy, u->pfy, b);
    if (d->ptq) memcpy(d->ptq, u->ptq, b);
    d->step = u->step; d->rebuilds = u->rebuilds; d->driven_steps = u->driven_steps;
    d->need_rebuild = u->need_rebuild; d->forces_valid = u->forces_valid; d->contacts = u->contacts;
    d->npairs = u->npairs;
    d->ke = u->ke; d->ke_rot = u->ke_rot; d->com_y = u->com_y; d->sum_ke = u->sum_ke; d->sum_com_y = u->sum_com_y;
    d->max_overlap = u->max_overlap;
}
