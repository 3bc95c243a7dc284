/*
 * Model against reference, per field q in (vx, vy, phi) and frame:
 *   e_q = sqrt(sum_c M_c (q_model - q_ref)^2) / sqrt(sum_c M_c q_ref^2)
 * weighted by the reference's mass M_c in the cell (so the dilute gas above
 * the bed, where a few grains make the mean velocity noise, counts as
 * little as it weighs); the
 * mean of e_q over the frames with samples in both, and e_q of the cycle
 * averages.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fields_compare.h"
#include "fields_out.h"
#include "png.h"
#include "fileutil.h"

static double pick(const gf_field_cell *c, int q) { return q == 0 ? c->vx : q == 1 ? c->vy : c->phi; }

/* The cell of a (the model) at the centre of cell (ix, iy) of b (the
 * reference): the same cell on one grid, the coarse cell holding it when the
 * model's grid is coarser, a cell of the fine grid when finer (the grids
 * cover the same container: fields_compare checks). */
static void model_cell(const gf_fields *a, const gf_fields *b, int fr, int ix, int iy, gf_field_cell *m)
{
    const gf_fields_dims ka = gf_fields_get_dims(a), kb = gf_fields_get_dims(b);
    int i = ix, j = iy;
    if (ka.nx != kb.nx || ka.ny != kb.ny) {
        i = (int)(((double)ix + 0.5) * kb.cx / ka.cx);
        j = (int)(((double)iy + 0.5) * kb.cy / ka.cy);
        if (i >= ka.nx) i = ka.nx - 1;
        if (j >= ka.ny) j = ka.ny - 1;
    }
    gf_fields_cell(a, fr, i, j, m);
}

static const char *NAMES[3] = { "vx", "vy", "phi" };

/* Where the error lives: each reference cell with mass in one region, the
 * first that holds of floor (the 3 rows on the floor), walls (the 3
 * columns along each side wall), surface (reference phi below 0.4: the
 * free surface, the flight gap, the gas above) and bulk (the rest). */
enum { REG_FLOOR, REG_WALLS, REG_SURFACE, REG_BULK, NREG };
static const char *REG_NAMES[NREG] = { "floor", "walls", "surface", "bulk" };

/* One pass over frame fr (-1: the cycle averages): the squared error
 * sum_c M_c (q_model - q_ref)^2 by region (rows 0-2 of sq: vx, vy, phi),
 * row 3 the reference's mass there, and den[q] = sum_c M_c q_ref^2 */
static void frame_sums(const gf_fields *a, const gf_fields *b, int fr, double sq[4][NREG], double den[3])
{
    gf_fields_dims k = gf_fields_get_dims(b);
    memset(sq, 0, sizeof(double) * 4 * NREG);
    den[0] = den[1] = den[2] = 0.0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            gf_field_cell m, r;
            model_cell(a, b, fr, ix, iy, &m);
            gf_fields_cell(b, fr, ix, iy, &r);
            if (r.mass <= 0) continue;
            const int g = iy < 3 ? REG_FLOOR : (ix < 3 || ix >= k.nx - 3) ? REG_WALLS
                        : r.phi < 0.4 ? REG_SURFACE : REG_BULK;
            for (int q = 0; q < 3; ++q) {
                double d = pick(&m, q) - pick(&r, q);
                sq[q][g] += r.mass * d * d;
                den[q] += r.mass * pick(&r, q) * pick(&r, q);
            }
            sq[3][g] += r.mass;
        }
}

/* the relative L2 error per field from frame_sums */
static void rel_l2(const double sq[4][NREG], const double den[3], double e[3])
{
    for (int q = 0; q < 3; ++q) {
        double num = 0.0;
        for (int g = 0; g < NREG; ++g) num += sq[q][g];
        e[q] = den[q] > 0 ? sqrt(num / den[q]) : NAN;
    }
}

static int cmp_abs(const void *p, const void *q)
{
    double a = *(const double *)p, b = *(const double *)q;
    return a < b ? -1 : a > b;
}

/* the pct-th percentile of |q| over the reference's frames (fr = -2: all
 * frames; -1: the cycle average, bed cells only) */
static double percentile(const gf_fields *b, int q, int fr, int pct)
{
    gf_fields_dims k = gf_fields_get_dims(b);
    int f0 = fr == -2 ? 0 : fr, f1 = fr == -2 ? k.frames - 1 : fr;
    size_t cap = (size_t)k.nx * k.ny * (size_t)(f1 - f0 + 1), n = 0;
    double *v = malloc(sizeof(double) * cap);
    if (!v) return 1.0;
    for (int f = f0; f <= f1; ++f)
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_field_cell c;
                gf_fields_cell(b, f, ix, iy, &c);
                if (c.mass > 0 && (fr != -1 || c.phi >= 0.3)) v[n++] = fabs(pick(&c, q));
            }
    double r = 1.0;
    if (n) { qsort(v, n, sizeof *v, cmp_abs); r = v[(n - 1) * (size_t)pct / 100]; }
    free(v);
    return r > 0 ? r : 1.0;
}

/* rows: how many rows from the floor to show (those the reference's bed reaches) */
static int picture(const gf_fields *a, const gf_fields *b, int q, int rows, const char *dir, char *err, size_t errlen)
{
    gf_fields_dims k = gf_fields_get_dims(b);
    const int S = 3, gap = 2, tiles = 11, W = tiles * (k.nx * S + gap) + gap, H = 2 * (rows * S + gap) + gap;
    uint8_t *pix = malloc((size_t)W * H * 3);
    if (!pix) { snprintf(err, errlen, "out of memory"); return -1; }
    memset(pix, 40, (size_t)W * H * 3);
    const double s_frames = percentile(b, q, -2, 99), s_cycle = percentile(b, q, -1, 95);
    for (int t = 0; t < tiles; ++t) {
        int fr = t == tiles - 1 ? -1 : t * k.frames / (tiles - 1);
        double scale = fr < 0 ? s_cycle : s_frames;
        for (int row = 0; row < 2; ++row) {
            const gf_fields *src = row ? b : a;
            int ox = gap + t * (k.nx * S + gap), oy = gap + row * (rows * S + gap);
            for (int iy = 0; iy < rows; ++iy)
                for (int ix = 0; ix < k.nx; ++ix) {
                    gf_field_cell c;
                    if (row) gf_fields_cell(src, fr, ix, iy, &c);
                    else model_cell(a, b, fr, ix, iy, &c);
                    uint8_t r, g, bl;
                    if (c.mass <= 0) { r = 20; g = 40; bl = 90; }
                    else {
                        double v = q < 2 ? 0.5 + 0.5 * pick(&c, q) / scale : pick(&c, q) / scale;
                        v = v < 0 ? 0 : (v > 1 ? 1 : v);
                        r = g = bl = (uint8_t)lround(255 * v);
                    }
                    for (int py = 0; py < S; ++py)
                        for (int px = 0; px < S; ++px) {
                            uint8_t *p = pix + ((size_t)(oy + (rows - 1 - iy) * S + py) * W + ox + ix * S + px) * 3;
                            p[0] = r; p[1] = g; p[2] = bl;
                        }
                }
        }
    }
    char path[1100];
    snprintf(path, sizeof path, "%s/compare_%s.png", dir, NAMES[q]);
    int rc = png_write(path, pix, W, H, 3, err, errlen);
    free(pix);
    if (rc) return rc;
    /* the same montage, labelled: compare_Q.svg shows compare_Q.png with a
     * title, the rows and tiles named and the grey scales' values */
    const int ml = 110, mt = 64, mb = 96, SW = W + ml + 20, SH = H + mt + mb;
    const char *what = q == 0 ? "horizontal velocity vx" : q == 1 ? "vertical velocity vy" : "solid fraction phi";
    snprintf(path, sizeof path, "%s/compare_%s.svg", dir, NAMES[q]);
    char tmp[1200];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" width=\"%d\" "
            "height=\"%d\" font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%%\" height=\"100%%\" "
            "fill=\"white\"/>\n", SW, SH);
    fprintf(fp, "<text x=\"%d\" y=\"24\" font-size=\"16\">%s: the model (top row) against the reference (bottom "
            "row), %d of the %d phase frames of a cycle and the cycle average</text>\n", ml, what, tiles - 1, k.frames);
    fprintf(fp, "<image x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" xlink:href=\"compare_%s.png\" "
            "href=\"compare_%s.png\"/>\n", ml, mt, W, H, NAMES[q], NAMES[q]);
    for (int t = 0; t < tiles; ++t) {
        const int fr = t == tiles - 1 ? -1 : t * k.frames / (tiles - 1), cx = ml + gap + t * (k.nx * S + gap) + k.nx * S / 2;
        if (fr < 0) fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">cycle average</text>\n", cx, mt - 8);
        else fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">frame %d (phase %.2f)</text>\n", cx, mt - 8,
                     fr, (double)fr / k.frames);
    }
    for (int row = 0; row < 2; ++row)
        fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"end\">%s</text>\n", ml - 8,
                mt + gap + row * (rows * S + gap) + rows * S / 2 + 5, row ? "reference" : "model");
    /* the grey scales: the frames' and the cycle average's */
    for (int b2 = 0; b2 < 2; ++b2) {
        const double sc = b2 ? s_cycle : s_frames, lo = q < 2 ? -sc : 0.0;
        const int bx = ml + b2 * 520, by = mt + H + 30, bw = 300;
        fprintf(fp, "<defs><linearGradient id=\"g%d\"><stop offset=\"0\" stop-color=\"black\"/><stop offset=\"1\" "
                "stop-color=\"white\"/></linearGradient></defs>\n<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"14\" "
                "fill=\"url(#g%d)\" stroke=\"black\"/>\n", b2, bx, by, bw, b2);
        for (int tk = 0; tk <= 4; ++tk)
            fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">%.3g</text>\n", bx + bw * tk / 4, by + 30,
                    lo + (sc - lo) * tk / 4.0);
        fprintf(fp, "<text x=\"%d\" y=\"%d\">%s (%s)</text>\n", bx, by - 6,
                b2 ? "cycle average tile" : "frame tiles", q < 2 ? "velocity, grey 0; clipped beyond" : "solid fraction");
    }
    fprintf(fp, "<rect x=\"%d\" y=\"%d\" width=\"14\" height=\"14\" fill=\"rgb(20,40,90)\"/><text x=\"%d\" "
            "y=\"%d\">no grains (reference) or no material (model) in the cell</text>\n", ml + 1040, mt + H + 30,
            ml + 1060, mt + H + 42);
    fprintf(fp, "</svg>\n");
    return file_commit(fp, tmp, path, err, errlen);
}

int fields_compare(const gf_fields *a, const gf_fields *b, FILE *json, const char *dir, char *err, size_t errlen)
{
    gf_fields_dims ka = gf_fields_get_dims(a), kb = gf_fields_get_dims(b);
    /* one container and one set of phase frames; the cells may differ (the
     * model read at the reference's cell centres) */
    const double wa = ka.nx * ka.cx, wb = kb.nx * kb.cx, ha = ka.ny * ka.cy, hb = kb.ny * kb.cy;
    if (ka.frames != kb.frames || fabs(wa - wb) > 1e-9 * wb || fabs(ha - hb) > 1e-9 * hb) {
        snprintf(err, errlen, "the grids differ (%d frames of %d x %d cells of %g x %g against %d of %d x %d of %g x "
                 "%g); accepted: the same container and run.frames_per_cycle (the cells may differ: [grid] cell)",
                 ka.frames, ka.nx, ka.ny, ka.cx, ka.cy, kb.frames, kb.nx, kb.ny, kb.cx, kb.cy);
        return -1;
    }
    if (gf_fields_samples(a, -1) == 0 || gf_fields_samples(b, -1) == 0) {
        snprintf(err, errlen, "no samples to compare");
        return -1;
    }
    /* each frame once: its errors, and its squared error by region added to
     * its bin of phase (bin k holds frames k F / 10 .. (k + 1) F / 10 - 1) */
    double mean[3] = { 0, 0, 0 }, tot[10][4][NREG];
    memset(tot, 0, sizeof tot);
    int used = 0;
    fprintf(json, "{\"frames\":[");
    for (int fr = 0, bin = 0; fr < kb.frames; ++fr) {
        while (bin < 9 && fr >= (bin + 1) * kb.frames / 10) ++bin;
        if (gf_fields_samples(a, fr) == 0 || gf_fields_samples(b, fr) == 0) continue;
        double sq[4][NREG], den[3], e[3];
        frame_sums(a, b, fr, sq, den);
        rel_l2(sq, den, e);
        fprintf(json, "%s{\"frame\":%d,\"vx\":%.4g,\"vy\":%.4g,\"phi\":%.4g}", used ? "," : "", fr, e[0], e[1], e[2]);
        for (int q = 0; q < 3; ++q) mean[q] += e[q];
        for (int q = 0; q < 4; ++q)
            for (int g = 0; g < NREG; ++g) tot[bin][q][g] += sq[q][g];
        used++;
    }
    /* the squared error's share by region, in 10 bins of phase */
    fprintf(json, "],\"regions\":{\"method\":\"share of the frames' summed squared error (mass-weighted) by region "
            "of the reference cell: floor = 3 rows on the floor, walls = 3 columns along each side, surface = "
            "reference phi < 0.4, bulk = the rest; mass: the region's share of the reference's mass\",\"bins\":[");
    for (int bin = 0; bin < 10; ++bin) {
        fprintf(json, "%s{\"phase\":[%.2f,%.2f]", bin ? "," : "", bin / 10.0, (bin + 1) / 10.0);
        for (int q = 0; q < 4; ++q) {
            double all = 0.0;
            for (int g = 0; g < NREG; ++g) all += tot[bin][q][g];
            fprintf(json, ",\"%s\":{", q < 3 ? NAMES[q] : "mass");
            for (int g = 0; g < NREG; ++g)
                fprintf(json, "%s\"%s\":%.3f", g ? "," : "", REG_NAMES[g], all > 0.0 ? tot[bin][q][g] / all : 0.0);
            fprintf(json, "}");
        }
        fprintf(json, "}");
    }
    fprintf(json, "]}");
    double sq[4][NREG], den[3], ec[3];
    frame_sums(a, b, -1, sq, den);
    rel_l2(sq, den, ec);
    fprintf(json, ",\"mean\":{\"vx\":%.4g,\"vy\":%.4g,\"phi\":%.4g},\"cycle_average\":{\"vx\":%.4g,\"vy\":%.4g,\"phi\":%.4g}}",
            mean[0] / used, mean[1] / used, mean[2] / used, ec[0], ec[1], ec[2]);
    if (dir) {
        const int rows = fields_rows_shown(b);
        for (int q = 0; q < 3; ++q)
            if (picture(a, b, q, rows, dir, err, errlen)) return -1;
    }
    return 0;
}
