/* dispersion.csv: see dispersion_io.h. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "granflow/granflow.h"
#include "dispersion_io.h"
#include "fileutil.h"

static const char HEAD[] = "# granflow dispersion 5";
static const char HEAD4[] = "# granflow dispersion 4";   /* before the single grains' halves: read as none */
static const char HEAD3[] = "# granflow dispersion 3";   /* before the single grains: read as none */
static const char COLS[] = "lag,half,ix,iy,n,sum_dx,sum_dy,sum_dx2,sum_dy2";
const int dispersion_lags[DISP_LAGS] = { 1, 2, 4, 8 };

int dispersion_new(dispersion *d, int nx, int ny, double cx, double cy, double period)
{
    memset(d, 0, sizeof *d);
    d->nx = nx; d->ny = ny; d->cx = cx; d->cy = cy; d->period = period;
    const size_t n = (size_t)nx * ny * GF_MIX_DISP_SUMS;
    for (int l = 0; l < DISP_LAGS; ++l)
        for (int h = 0; h < DISP_KINDS; ++h)
            if (!(d->sums[l][h] = calloc(n, sizeof(double)))) { dispersion_free(d); return -1; }
    return 0;
}

void dispersion_free(dispersion *d)
{
    for (int l = 0; l < DISP_LAGS; ++l)
        for (int h = 0; h < DISP_KINDS; ++h) { free(d->sums[l][h]); d->sums[l][h] = NULL; }
}

static int same_grid(const dispersion *d, const dispersion *a)
{
    return a->nx == d->nx && a->ny == d->ny && a->cx == d->cx && a->cy == d->cy && a->period == d->period;
}

/* d's cycles gain a's, pair_r2 their mean by cycles */
static void add_cycles(dispersion *d, const dispersion *a)
{
    const long c = d->cycles + a->cycles;
    d->pair_r2 = c > 0 ? (d->pair_r2 * (double)d->cycles + a->pair_r2 * (double)a->cycles) / (double)c : 0.0;
    d->cycles = c;
}

int dispersion_add(dispersion *d, const dispersion *a)
{
    if (!same_grid(d, a)) return -1;
    const size_t n = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
    for (int l = 0; l < DISP_LAGS; ++l)
        for (int h = 0; h < DISP_KINDS; ++h)
            for (size_t k = 0; k < n; ++k) d->sums[l][h][k] += a->sums[l][h][k];
    add_cycles(d, a);
    return 0;
}

int dispersion_add_half(dispersion *d, const dispersion *a, int h)
{
    if (!same_grid(d, a) || (h != 0 && h != 1)) return -1;
    const size_t n = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
    for (int l = 0; l < DISP_LAGS; ++l)
        for (size_t k = 0; k < n; ++k) {
            d->sums[l][h][k] += a->sums[l][0][k] + a->sums[l][1][k];
            d->sums[l][DISP_SINGLE][k] += a->sums[l][DISP_SINGLE][k];
            if (h == 0) d->sums[l][DISP_SINGLE_FIRST][k] += a->sums[l][DISP_SINGLE][k];
        }
    add_cycles(d, a);
    return 0;
}

/* overlap of [a0, a1] and [b0, b1] */
static double overlap(double a0, double a1, double b0, double b1)
{
    double lo = a0 > b0 ? a0 : b0, hi = a1 < b1 ? a1 : b1;
    return hi > lo ? hi - lo : 0.0;
}

int dispersion_regrid(const dispersion *d, int nx, int ny, double cx, double cy, dispersion *out)
{
    const double W = d->nx * d->cx, H = d->ny * d->cy;
    if (nx < 1 || ny < 1 || !(cx > 0.0) || !(cy > 0.0) || fabs(nx * cx - W) > 1e-6 * W || fabs(ny * cy - H) > 1e-6 * H)
        return 1;
    if (dispersion_new(out, nx, ny, cx, cy, d->period)) return -1;
    out->cycles = d->cycles;
    out->pair_r2 = d->pair_r2;
    const double area = d->cx * d->cy;
    for (int j = 0; j < d->ny; ++j) {
        const double y0 = j * d->cy, y1 = y0 + d->cy;
        const int J0 = (int)floor(y0 / cy), J1 = (int)ceil(y1 / cy) - 1;
        for (int i = 0; i < d->nx; ++i) {
            const double x0 = i * d->cx, x1 = x0 + d->cx;
            const int I0 = (int)floor(x0 / cx), I1 = (int)ceil(x1 / cx) - 1;
            for (int J = J0 < 0 ? 0 : J0; J <= J1 && J < ny; ++J)
                for (int I = I0 < 0 ? 0 : I0; I <= I1 && I < nx; ++I) {
                    const double w = overlap(x0, x1, I * cx, (I + 1) * cx) * overlap(y0, y1, J * cy, (J + 1) * cy) / area;
                    if (w <= 0.0) continue;
                    for (int l = 0; l < DISP_LAGS; ++l)
                        for (int h = 0; h < DISP_KINDS; ++h) {
                            const double *a = d->sums[l][h] + ((size_t)j * d->nx + i) * GF_MIX_DISP_SUMS;
                            double *b = out->sums[l][h] + ((size_t)J * nx + I) * GF_MIX_DISP_SUMS;
                            for (int k = 0; k < GF_MIX_DISP_SUMS; ++k) b[k] += w * a[k];
                        }
                }
        }
    }
    return 0;
}

void dispersion_get(const dispersion *d, int l, int h, double *out)
{
    const size_t n = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
    for (size_t k = 0; k < n; ++k)
        out[k] = h < 0 ? d->sums[l][0][k] + d->sums[l][1][k] : d->sums[l][h][k];
}

int dispersion_write(const char *path, const dispersion *d, char *err, size_t errlen)
{
    char tmp[1200];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "%s: relative displacements of neighbours (a particle less its nearest neighbour at the start, "
            "over sqrt 2) over a lag of 1, 2, 4 and 8 periods (container frame), summed by the cell of the pair's "
            "start; half 0: those whose window's middle lies in the first half of the driven cycles, half 1: in the "
            "second; half 2: each grain's own displacement, the whole run; half 3: the same, the windows whose middle lies "
            "in the first half; pair_r2: the mean square distance of a particle to "
            "its nearest neighbour\n", HEAD);
    fprintf(fp, "# nx %d ny %d cx %.17g cy %.17g period %.17g cycles %ld pair_r2 %.17g\n%s\n", d->nx, d->ny, d->cx,
            d->cy, d->period, d->cycles, d->pair_r2, COLS);
    for (int l = 0; l < DISP_LAGS; ++l)
        for (int h = 0; h < DISP_KINDS; ++h)
            for (int j = 0; j < d->ny; ++j)
                for (int i = 0; i < d->nx; ++i) {
                    const double *s = d->sums[l][h] + ((size_t)j * d->nx + i) * GF_MIX_DISP_SUMS;
                    if (s[GF_MIX_DISP_N] == 0.0) continue;
                    fprintf(fp, "%d,%d,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", dispersion_lags[l], h, i, j,
                            s[GF_MIX_DISP_N], s[GF_MIX_DISP_X], s[GF_MIX_DISP_Y], s[GF_MIX_DISP_XX], s[GF_MIX_DISP_YY]);
                }
    return file_commit(fp, tmp, path, err, errlen);
}

int dispersion_read(const char *path, dispersion *d, char *err, size_t errlen)
{
    memset(d, 0, sizeof *d);
    FILE *probe = fopen(path, "rb");
    if (!probe) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return errno == ENOENT ? 1 : -1;
    }
    fclose(probe);
    char *text = NULL;
    if (file_slurp(path, &text, (size_t)1 << 30, err, errlen)) return -1;
    const char *p = text;
    char line[1024];   /* the first line is the longest, about 560 bytes */
    int ln = 0, rc = -1;
    if (text_next_line(&p, line, sizeof line) != 1 ||
        (strncmp(line, HEAD, sizeof HEAD - 1) && strncmp(line, HEAD4, sizeof HEAD4 - 1) &&
         strncmp(line, HEAD3, sizeof HEAD3 - 1))) {
        snprintf(err, errlen, "%s:1: not a dispersion file of granflow run; accepted: a first line starting '%s' "
                 "(or '%s', '%s')", path, HEAD, HEAD4, HEAD3);
        goto out;
    }
    const int kinds = !strncmp(line, HEAD, sizeof HEAD - 1) ? DISP_KINDS : !strncmp(line, HEAD4, sizeof HEAD4 - 1) ? 3 : 2;
    ln = 2;
    int nx, ny;
    double cx, cy, per;
    long cyc;
    if (text_next_line(&p, line, sizeof line) != 1 ||
        sscanf(line, "# nx %d ny %d cx %lf cy %lf period %lf cycles %ld", &nx, &ny, &cx, &cy, &per, &cyc) != 6 ||
        nx < 1 || ny < 1 || (long)nx * ny > 100000000L || !(cx > 0.0) || !(cy > 0.0) || !(per > 0.0) ||
        !isfinite(cx) || !isfinite(cy) || !isfinite(per) || cyc < 0) {
        snprintf(err, errlen, "%s:2: '%s'; accepted: '# nx N ny N cx C cy C period P cycles K [pair_r2 R]' with "
                 "N >= 1 and C, P, R > 0", path, line);
        goto out;
    }
    double r2 = 0.0;   /* a file of a run before it was recorded has none */
    const char *pr = strstr(line, " pair_r2 ");
    if (pr && (sscanf(pr, " pair_r2 %lf", &r2) != 1 || !(r2 >= 0.0) || !isfinite(r2))) {
        snprintf(err, errlen, "%s:2: pair_r2 in '%s'; accepted: a number >= 0 (the mean square distance of "
                 "neighbours)", path, line);
        goto out;
    }
    ln = 3;
    if (text_next_line(&p, line, sizeof line) != 1 || strcmp(line, COLS)) {
        snprintf(err, errlen, "%s:3: '%s'; accepted: the column line '%s'", path, line, COLS);
        goto out;
    }
    if (dispersion_new(d, nx, ny, cx, cy, per)) { snprintf(err, errlen, "%s: out of memory", path); goto out; }
    d->cycles = cyc;
    d->pair_r2 = r2;
    int r;
    while ((r = text_next_line(&p, line, sizeof line)) == 1) {
        ++ln;
        if (!line[0]) continue;
        int lag, l = -1, h, i, j, used = -1;
        double v[5];
        int got = sscanf(line, "%d,%d,%d,%d,%lf,%lf,%lf,%lf,%lf%n", &lag, &h, &i, &j, &v[0], &v[1], &v[2], &v[3],
                         &v[4], &used);
        for (int q = 0; q < DISP_LAGS; ++q)
            if (got == 9 && lag == dispersion_lags[q]) l = q;
        if (got != 9 || l < 0 || line[used] != '\0' || h < 0 || h >= kinds || i < 0 || i >= nx || j < 0 || j >= ny || !isfinite(v[0]) ||
            !isfinite(v[1]) || !isfinite(v[2]) || !isfinite(v[3]) || !isfinite(v[4]) || v[0] < 0.0 || v[3] < 0.0 ||
            v[4] < 0.0) {
            snprintf(err, errlen, "%s:%d: '%s'; accepted: lag (1, 2, 4 or 8), half (%s), ix in [0, %d), iy in "
                     "[0, %d), then five finite sums, the count and the two squares not negative", path, ln, line,
                     kinds == 2 ? "0 or 1 in a file of version 3" : kinds == 3 ? "0, 1 or 2 in a file of version 4"
                     : "0, 1, 2 or 3", nx, ny);
            goto out;
        }
        memcpy(d->sums[l][h] + ((size_t)j * nx + i) * GF_MIX_DISP_SUMS, v, sizeof v);
    }
    if (r < 0) { snprintf(err, errlen, "%s:%d: a line longer than %zu bytes", path, ln + 1, sizeof line); goto out; }
    rc = 0;
out:
    if (rc) dispersion_free(d);
    free(text);
    return rc;
}

/* dispersion_spread of one array of sums */
static double spread_of(const dispersion *d, const double *sums, int pool, double *n, double vxy[2])
{
    if (n) *n = 0.0;
    if (vxy) vxy[0] = vxy[1] = 0.0;
    if (!sums || pool < 1) return 0.0;
    double v = 0.0, m = 0.0, vx = 0.0;
    for (int J = 0; J < d->ny; J += pool)
        for (int I = 0; I < d->nx; I += pool) {
            double b[GF_MIX_DISP_SUMS] = { 0 };
            for (int j = J; j < J + pool && j < d->ny; ++j)
                for (int i = I; i < I + pool && i < d->nx; ++i) {
                    const double *s = sums + ((size_t)j * d->nx + i) * GF_MIX_DISP_SUMS;
                    for (int q = 0; q < GF_MIX_DISP_SUMS; ++q) b[q] += s[q];
                }
            const double c = b[GF_MIX_DISP_N];
            if (c < 2.0) continue;
            v += b[GF_MIX_DISP_XX] - b[GF_MIX_DISP_X] * b[GF_MIX_DISP_X] / c + b[GF_MIX_DISP_YY] -
                 b[GF_MIX_DISP_Y] * b[GF_MIX_DISP_Y] / c;
            vx += b[GF_MIX_DISP_XX] - b[GF_MIX_DISP_X] * b[GF_MIX_DISP_X] / c;
            m += c;
        }
    if (n) *n = m;
    if (vxy && m > 0.0) { vxy[0] = vx / m; vxy[1] = (v - vx) / m; }
    return m > 0.0 ? 0.5 * v / m : 0.0;
}

double dispersion_spread(const dispersion *d, int l, int k, int pool, double *n)
{
    return spread_of(d, d->sums[l][k], pool, n, NULL);
}

int dispersion_single_growth(const dispersion *d, int pool, double *growth)
{
    double n2, n8;
    const double s2 = dispersion_spread(d, 1, DISP_SINGLE, pool, &n2), s8 = dispersion_spread(d, 3, DISP_SINGLE, pool, &n8);
    const int have = n2 > 0.0 && n8 > 0.0;
    *growth = have ? (s8 - s2) / 6.0 : 0.0;
    return have;
}

int dispersion_single_growth_half(const dispersion *d, int pool, int h, double *growth)
{
    *growth = 0.0;
    if (!d->sums[1][DISP_SINGLE_FIRST] || !d->sums[3][DISP_SINGLE_FIRST]) return 0;
    const int lag[2] = { 1, 3 };   /* lag indices of 2 and 8 periods */
    double s[2], cnt[2];
    for (int q = 0; q < 2; ++q) s[q] = spread_of(d, d->sums[lag[q]][DISP_SINGLE_FIRST], pool, &cnt[q], NULL);
    /* a file without the halves (version 4) has none in the first: then neither half is there */
    if (!(cnt[0] > 0.0 && cnt[1] > 0.0)) return 0;
    if (h) {   /* the second: the whole less the first */
        const size_t n = (size_t)d->nx * d->ny * GF_MIX_DISP_SUMS;
        double *t = malloc(n * sizeof(double));
        if (!t) return -1;
        for (int q = 0; q < 2; ++q) {
            const double *w = d->sums[lag[q]][DISP_SINGLE], *f = d->sums[lag[q]][DISP_SINGLE_FIRST];
            for (size_t k = 0; k < n; ++k) t[k] = w[k] - f[k];
            s[q] = spread_of(d, t, pool, &cnt[q], NULL);
        }
        free(t);
    }
    const int have = cnt[0] > 0.0 && cnt[1] > 0.0;
    *growth = have ? (s[1] - s[0]) / 6.0 : 0.0;
    return have;
}

int dispersion_single_growth_xy(const dispersion *d, int pool, double growth[2])
{
    double a[2], b[2], n2, n8;
    spread_of(d, d->sums[1][DISP_SINGLE], pool, &n2, a);
    spread_of(d, d->sums[3][DISP_SINGLE], pool, &n8, b);
    const int have = n2 > 0.0 && n8 > 0.0;
    for (int q = 0; q < 2; ++q) growth[q] = have ? (b[q] - a[q]) / 6.0 : 0.0;
    return have;
}
