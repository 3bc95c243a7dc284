/* The particles' own mixing in a driven run: see particle_mix.h. */
#include "particle_mix.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/mix.h"
#include "fileutil.h"
#include <stdio.h>

int particle_mix_init(particle_mix *pm, const gf_scene *s)
{
    memset(pm, 0, sizeof *pm);
    const gf_fields_dims k = gf_fields_dims_of(s);
    pm->s = s;
    pm->width = (float)s->width;
    pm->height = (float)(k.ny * k.cy);
    pm->sample = (float)(2.5 * 0.5 * (s->diameter_min + s->diameter_max));
    return dispersion_new(&pm->disp, k.nx, k.ny, k.cx, k.cy, gf_scene_cycle_time(s));
}


static int cmp_float(const void *a, const void *b)
{
    float p = *(const float *)a, q = *(const float *)b;
    return p < q ? -1 : p > q;
}

int pmix_alloc(particle_mix *pm, int n)
{
    pm->x = malloc(sizeof(float) * n); pm->y = malloc(sizeof(float) * n);
    pm->lr_id = malloc(n); pm->tb_id = malloc(n); pm->lr = malloc(n); pm->tb = malloc(n);
    pm->counts = malloc(sizeof(int) * 2 * (size_t)gf_mix_sample_cells(pm->width, pm->height, pm->sample));
    pm->hx = calloc(8 * (size_t)n, sizeof(float)); pm->hy = calloc(8 * (size_t)n, sizeof(float));
    pm->x0 = malloc(sizeof(float) * n); pm->y0 = malloc(sizeof(float) * n);
    pm->x1 = malloc(sizeof(float) * n); pm->y1 = malloc(sizeof(float) * n);
    pm->cxi = malloc(sizeof(float) * n); pm->cyi = malloc(sizeof(float) * n);
    pm->nnh = calloc(8 * (size_t)n, sizeof(int));
    if (!pm->x || !pm->y || !pm->lr_id || !pm->tb_id || !pm->lr || !pm->tb || !pm->counts || !pm->hx ||
        !pm->hy || !pm->x0 || !pm->y0 || !pm->x1 || !pm->y1 || !pm->cxi || !pm->cyi || !pm->nnh ||
        !pm->disp.sums[0][0]) { pm->failed = 1; return -1; }
    return 0;
}

/* Room for cycles entries of Lacey indices. */
int pmix_reserve(particle_mix *pm, long cycles)
{
    if (cycles <= pm->cap) return 0;
    long cap = pm->cap ? 2 * pm->cap : 256;
    if (cap < cycles) cap = cycles;
    double *p = realloc(pm->lacey, sizeof(double) * 2 * (size_t)cap);
    if (!p) { pm->failed = 1; return -1; }
    pm->lacey = p;
    pm->cap = cap;
    return 0;
}

/* nn[id] = the id of the particle whose centre is nearest to particle id's
 * (x, y by id, in the container's frame), by a grid of cells of side h (the
 * largest diameter: a nearest neighbour in a packing is nearer than that,
 * and a lone particle further away keeps itself, which adds nothing). */
static int nearest_ids(const float *x, const float *y, int n, double h, int *nn)
{
    float xmin = x[0], xmax = x[0], ymin = y[0], ymax = y[0];
    for (int i = 1; i < n; ++i) {
        xmin = fminf(xmin, x[i]); xmax = fmaxf(xmax, x[i]);
        ymin = fminf(ymin, y[i]); ymax = fmaxf(ymax, y[i]);
    }
    const int gx = (int)((xmax - xmin) / h) + 1, gy = (int)((ymax - ymin) / h) + 1;
    if ((double)gx * gy > 1e8) return -1;
    int *head = malloc(sizeof(int) * (size_t)gx * gy), *next = malloc(sizeof(int) * (size_t)n);
    if (!head || !next) { free(head); free(next); return -1; }
    for (long c = 0; c < (long)gx * gy; ++c) head[c] = -1;
    for (int i = 0; i < n; ++i) {
        const int a = (int)((x[i] - xmin) / h), b = (int)((y[i] - ymin) / h);
        next[i] = head[(long)b * gx + a];
        head[(long)b * gx + a] = i;
    }
    for (int i = 0; i < n; ++i) {
        const int a = (int)((x[i] - xmin) / h), b = (int)((y[i] - ymin) / h);
        double best = 1e300;
        nn[i] = i;
        for (int bb = b - 1; bb <= b + 1; ++bb)
            for (int aa = a - 1; aa <= a + 1; ++aa) {
                if (aa < 0 || bb < 0 || aa >= gx || bb >= gy) continue;
                for (int j = head[(long)bb * gx + aa]; j >= 0; j = next[j]) {
                    if (j == i) continue;
                    const double dx = x[j] - x[i], dy = y[j] - y[i], r2 = dx * dx + dy * dy;
                    if (r2 < best) { best = r2; nn[i] = j; }
                }
            }
    }
    free(head); free(next);
    return 0;
}

void particle_mix_on_cycle(void *ctx, const gf_dem *dem, long cycle)
{
    particle_mix *pm = ctx;
    if (pm->failed) return;
    gf_dem_view v = gf_dem_get_view(dem);
    gf_dem_stats ds = gf_dem_get_stats(dem);
    const int n = v.n;
    if (!pm->x && pmix_alloc(pm, n)) return;
    for (int k = 0; k < n; ++k) {
        pm->x[k] = (float)(v.x[k] - ds.wall_x);
        pm->y[k] = (float)(v.y[k] - ds.wall_y);
    }
    if (cycle == 0) {
        float *ys = malloc(sizeof(float) * n);
        if (!ys) { pm->failed = 1; return; }
        memcpy(ys, pm->y, sizeof(float) * n);
        qsort(ys, (size_t)n, sizeof(float), cmp_float);
        const float med = ys[n / 2];
        free(ys);
        for (int k = 0; k < n; ++k) {
            pm->lr_id[v.id[k]] = pm->x[k] >= 0.5f * pm->width;
            pm->tb_id[v.id[k]] = pm->y[k] >= med;
        }
    }
    for (int k = 0; k < n; ++k) { pm->lr[k] = pm->lr_id[v.id[k]]; pm->tb[k] = pm->tb_id[v.id[k]]; }
    /* the relative dispersion of neighbours: for each particle i and the
     * particle j nearest to it L cycles ago, the difference of their
     * displacements over the L cycles, over sqrt 2 (so that its variance is
     * one particle's when the two move independently), from the pair's
     * midpoint then. Motion the two share (the bed sloshing as a block, a
     * wave) cancels: what is left is what separates neighbours, i.e. mixes. */
    dispersion *d = &pm->disp;
    for (int k = 0; k < n; ++k) { pm->cxi[v.id[k]] = pm->x[k]; pm->cyi[v.id[k]] = pm->y[k]; }
    for (int l = 0; l < DISP_LAGS; ++l) {
        const int L = dispersion_lags[l];
        if (pm->have < L) continue;
        const int half = 2 * cycle - L > pm->s->cycles;   /* by the window's middle */
        const size_t r = (size_t)((cycle - L) & 7) * n;
        const float *hx = pm->hx + r, *hy = pm->hy + r;
        const int *nn = pm->nnh + r;
        for (int i = 0; i < n; ++i) {
            const int j = nn[i];
            pm->x0[i] = 0.5f * (hx[i] + hx[j]);
            pm->y0[i] = 0.5f * (hy[i] + hy[j]);
            pm->x1[i] = pm->x0[i] + 0.70710678f * ((pm->cxi[i] - hx[i]) - (pm->cxi[j] - hx[j]));
            pm->y1[i] = pm->y0[i] + 0.70710678f * ((pm->cyi[i] - hy[i]) - (pm->cyi[j] - hy[j]));
        }
        gf_mix_dispersion_add(&(gf_mix_moves_desc){ .nx = d->nx, .ny = d->ny, .cx = (float)d->cx, .cy = (float)d->cy,
                .x0 = pm->x0, .y0 = pm->y0, .x1 = pm->x1, .y1 = pm->y1, .n = n }, d->sums[l][half]);
        /* each grain's own displacement over the lag, from its start */
        gf_mix_dispersion_add(&(gf_mix_moves_desc){ .nx = d->nx, .ny = d->ny, .cx = (float)d->cx, .cy = (float)d->cy,
                .x0 = hx, .y0 = hy, .x1 = pm->cxi, .y1 = pm->cyi, .n = n }, d->sums[l][DISP_SINGLE]);
        if (!half)   /* and by the half, as the pairs are */
            gf_mix_dispersion_add(&(gf_mix_moves_desc){ .nx = d->nx, .ny = d->ny, .cx = (float)d->cx, .cy = (float)d->cy,
                    .x0 = hx, .y0 = hy, .x1 = pm->cxi, .y1 = pm->cyi, .n = n }, d->sums[l][DISP_SINGLE_FIRST]);
    }
    if (pm->have > 0) d->cycles++;
    const size_t r = (size_t)(cycle & 7) * n;
    memcpy(pm->hx + r, pm->cxi, sizeof(float) * n);
    memcpy(pm->hy + r, pm->cyi, sizeof(float) * n);
    if (nearest_ids(pm->cxi, pm->cyi, n, pm->s->diameter_max, pm->nnh + r)) { pm->failed = 1; return; }
    if (pm->have < 8) pm->have++;
    if (pmix_reserve(pm, pm->n + 1)) return;
    double *l = pm->lacey + 2 * pm->n;
    if (gf_mix_indices_counted(&(gf_mix_sample_desc){ .x = pm->x, .y = pm->y, .colour = pm->lr, .n = n,
            .width = pm->width, .height = pm->height, .sample = pm->sample }, pm->counts, &l[0], NULL)
        || gf_mix_indices_counted(&(gf_mix_sample_desc){ .x = pm->x, .y = pm->y, .colour = pm->tb, .n = n,
                .width = pm->width, .height = pm->height, .sample = pm->sample }, pm->counts, &l[1], NULL))
        l[0] = l[1] = NAN;
    pm->n++;
}

/* The mean square distance of a particle to its nearest neighbour at the
 * last cycle end (what the pairs of the dispersion are apart; a resumed run
 * has the same, its neighbours and positions are in the checkpoint). */
double particle_mix_pair_r2(const particle_mix *pm)
{
    if (pm->have < 1 || pm->n < 1 || !pm->hx) return 0.0;
    const int n = pm->s->count;
    const size_t r = (size_t)((pm->n - 1) & 7) * n;
    double s = 0.0;
    long k = 0;
    for (int i = 0; i < n; ++i) {
        const int j = pm->nnh[r + i];
        if (j == i) continue;
        const double dx = pm->hx[r + j] - pm->hx[r + i], dy = pm->hy[r + j] - pm->hy[r + i];
        s += dx * dx + dy * dy;
        ++k;
    }
    return k ? s / k : 0.0;
}

void particle_mix_free(particle_mix *pm)
{
    free(pm->x); free(pm->y); free(pm->lr_id); free(pm->tb_id); free(pm->lr); free(pm->tb); free(pm->counts);
    free(pm->lacey);
    free(pm->hx); free(pm->hy); free(pm->x0); free(pm->y0); free(pm->x1); free(pm->y1); free(pm->cxi);
    free(pm->cyi); free(pm->nnh);
    dispersion_free(&pm->disp);
}

int particle_mix_first(const particle_mix *pm, int which, double level)
{
    for (long c = 0; c < pm->n; ++c)
        if (pm->lacey[2 * c + which] >= level) return (int)c;
    return -1;
}

/* ------------------------------------------------------------ checkpoints */

/* What a checkpoint of granflow run holds (parts of the .gfc file): the
 * resolved scene text, the run's position (steps done, field samples), the
 * DEM state (gf_dem_checkpoint), the field sums, the particles' colours and
 * Lacey indices so far, and the taps' packing fractions so far. */

int particle_mix_write_curve(const particle_mix *pm, const char *path, char *err, size_t errlen)
{
    char tmp[1200];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "cycle,lacey_lr,lacey_tb\n");
    for (long q = 0; q < pm->n; ++q) fprintf(fp, "%ld,%.6f,%.6f\n", q, pm->lacey[2 * q], pm->lacey[2 * q + 1]);
    return file_commit(fp, tmp, path, err, errlen);
}

long particle_mix_read_curve(const char *path, double **lacey)
{
    *lacey = NULL;
    FILE *fp = fopen(path, "r");
    if (!fp) return 0;
    char line[256];
    long n = 0, cap = 0;
    if (!fgets(line, sizeof line, fp) || strncmp(line, "cycle,lacey_lr,lacey_tb", 23)) { fclose(fp); return 0; }
    while (fgets(line, sizeof line, fp)) {
        long c;
        double a, b;
        if (sscanf(line, "%ld,%lf,%lf", &c, &a, &b) != 3 || c != n) break;
        if (n == cap) {
            cap = cap ? 2 * cap : 256;
            double *q = realloc(*lacey, sizeof(double) * 2 * (size_t)cap);
            if (!q) break;
            *lacey = q;
        }
        (*lacey)[2 * n] = a;
        (*lacey)[2 * n + 1] = b;
        n++;
    }
    fclose(fp);
    return n;
}
