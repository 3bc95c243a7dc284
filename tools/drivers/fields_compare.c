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
#include "raster.h"
#include "fileutil.h"

static double pick(const gf_fields_cell_values *c, int q) { return q == 0 ? c->vx : q == 1 ? c->vy : c->phi; }

/* The cell of a (the model) at the centre of cell (ix, iy) of b (the
 * reference): the same cell on one grid, the coarse cell holding it when the
 * model's grid is coarser, a cell of the fine grid when finer (the grids
 * cover the same container: fields_compare checks). */
static void model_cell(const gf_fields *a, const gf_fields *b, int fr, int ix, int iy, gf_fields_cell_values *m)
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
            gf_fields_cell_values m, r;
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
                gf_fields_cell_values c;
                gf_fields_cell(b, f, ix, iy, &c);
                if (c.mass > 0 && (fr != -1 || c.phi >= 0.3)) v[n++] = fabs(pick(&c, q));
            }
    double r = 1.0;
    if (n) { qsort(v, n, sizeof *v, cmp_abs); r = v[(n - 1) * (size_t)pct / 100]; }
    free(v);
    return r > 0 ? r : 1.0;
}

/* rows: how many rows from the floor to show (those the reference's bed
 * reaches). The PNG: a title, the rows named (model above reference), each
 * tile's frame and phase (the last: the cycle average, on its own scale),
 * axes in grain diameters, a grey bar for each scale; compare_Q.svg shows it
 * with the same in vector text. */
static int picture(const gf_fields *a, const gf_fields *b, int q, int rows, const char *dir, char *err, size_t errlen)
{
    static const uint8_t empty[3] = { 20, 40, 90 };
    gf_fields_dims k = gf_fields_get_dims(b);
    int S = (80 + k.nx - 1) / k.nx;
    S = S < 3 ? 3 : (S > 10 ? 10 : S);
    const int tiles = 11, tw = k.nx * S, th = rows * S, gx = 12, gavg = 26, gy = 12;
    const char *what = q == 0 ? "horizontal velocity vx" : q == 1 ? "vertical velocity vy" : "solid fraction phi";
    const char *unit = q < 2 ? "in sqrt(g d)" : "a fraction, no unit";
    char title[200], sub[400];
    snprintf(title, sizeof title, "compare_%s: %s, model (top row) against reference (bottom row)", NAMES[q], what);
    snprintf(sub, sizeof sub, "%d of the %d phase frames of a cycle (fr = frame, ph = phase) and, right, the cycle "
             "average on its own scale\nx, y in grain diameters d; grey clipped at the bars' ends; %s %s",
             tiles - 1, k.frames, NAMES[q], unit);
    const int ml = RS_AX_MARGIN_LEFT + 70, mt = rs_title_height(sub) + 14, mb = RS_AX_MARGIN_BOTTOM + 26;
    const int gw = tiles * tw + (tiles - 2) * gx + gavg, gh = 2 * th + gy;
    const int bars = 2 * 96;
    int W = ml + gw + 24 + bars, H = mt + gh + mb;
    if (H < mt + 200) H = mt + 200;
    rs_canvas cv;
    if (rs_init_titled(&cv, W, H, title, sub, err, errlen)) return -1;
    W = cv.w;   /* widened to the title: the SVG below frames the PNG at its size */
    const double s_frames = percentile(b, q, -2, 99), s_cycle = percentile(b, q, -1, 95);
    for (int t = 0; t < tiles; ++t) {
        int fr = t == tiles - 1 ? -1 : t * k.frames / (tiles - 1);
        double scale = fr < 0 ? s_cycle : s_frames;
        const int ox = ml + t * (tw + gx) + (fr < 0 ? gavg - gx : 0);
        for (int row = 0; row < 2; ++row) {
            const gf_fields *src = row ? b : a;
            const int oy = mt + row * (th + gy);
            for (int iy = 0; iy < rows; ++iy)
                for (int ix = 0; ix < k.nx; ++ix) {
                    gf_fields_cell_values c;
                    if (row) gf_fields_cell(src, fr, ix, iy, &c);
                    else model_cell(a, b, fr, ix, iy, &c);
                    uint8_t rgb[3];
                    if (c.mass <= 0) memcpy(rgb, empty, 3);
                    else rs_map_grey(q < 2 ? 0.5 + 0.5 * pick(&c, q) / scale : pick(&c, q) / scale, NULL, rgb);
                    rs_fill(&cv, ox + ix * S, oy + (rows - 1 - iy) * S, S, S, rgb);
                }
            rs_axes(&cv, ox, oy, tw, th, 0.0, k.nx * k.cx, 0.0, rows * k.cy,
                    (t == 0 ? RS_AX_LEFT : 0) | (row ? RS_AX_BOTTOM : 0) | (row && t == 0 ? RS_AX_NAMES : 0),
                    "x [d]", "y [d]");
        }
        char lab[40];
        if (fr < 0) snprintf(lab, sizeof lab, "cycle avg");
        else snprintf(lab, sizeof lab, "fr %d ph %.2f", fr, (double)fr / k.frames);
        rs_text(&cv, ox, mt - 13, lab, 1, RS_INK);
    }
    for (int row = 0; row < 2; ++row) {
        const int cy = mt + row * (th + gy) + th / 2;
        rs_text(&cv, 8, cy - 10, row ? "reference" : "model", 1, RS_INK);
        rs_text(&cv, 8, cy + 2, row ? "(bottom)" : "(top)", 1, RS_GRID);
    }
    const int bx = ml + gw + 24, by = mt + 4, bh = gh - 8 < 110 ? 110 : gh - 8;
    char name[40];
    snprintf(name, sizeof name, "frames");
    rs_colorbar(&cv, bx, by, 14, bh, q < 2 ? -s_frames : 0.0, s_frames, rs_map_grey, NULL, name);
    snprintf(name, sizeof name, "cycle avg");
    rs_colorbar(&cv, bx + 96, by, 14, bh, q < 2 ? -s_cycle : 0.0, s_cycle, rs_map_grey, NULL, name);
    const uint8_t sw[1][3] = { { empty[0], empty[1], empty[2] } };
    const char *const nm[1] = { "no grains (reference) or no material (model) in the cell" };
    rs_legend(&cv, ml, mt + gh + RS_AX_MARGIN_BOTTOM + 4, 1, sw, nm);
    rs_meta(&cv, "granflow:tile", "%d %d %d %d", ml, mt, tw, th);
    rs_meta(&cv, "granflow:rows", "model %d reference %d", mt, mt + th + gy);
    rs_meta(&cv, "granflow:colorbar", "%d %d %d %d %.6g %.6g", bx, by, 14, bh, q < 2 ? -s_frames : 0.0, s_frames);
    char path[1100];
    snprintf(path, sizeof path, "%s/compare_%s.png", dir, NAMES[q]);
    int rc = rs_write_png(&cv, path, err, errlen);
    rs_free(&cv);
    if (rc) return rc;
    /* compare_Q.svg: compare_Q.png under a title, with the rows, the tiles
     * and the grey scales' values in vector text */
    const int sl = 110, st = 64, sb = 96, SW = W + sl + 20, SH = H + st + sb;
    snprintf(path, sizeof path, "%s/compare_%s.svg", dir, NAMES[q]);
    char tmp[1200];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" width=\"%d\" "
            "height=\"%d\" font-family=\"sans-serif\" font-size=\"13\">\n<rect width=\"100%%\" height=\"100%%\" "
            "fill=\"white\"/>\n", SW, SH);
    fprintf(fp, "<text x=\"%d\" y=\"24\" font-size=\"16\">%s: the model (top row) against the reference (bottom "
            "row), %d of the %d phase frames of a cycle and the cycle average</text>\n", sl, what, tiles - 1, k.frames);
    fprintf(fp, "<image x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" xlink:href=\"compare_%s.png\" "
            "href=\"compare_%s.png\"/>\n", sl, st, W, H, NAMES[q], NAMES[q]);
    for (int t = 0; t < tiles; ++t) {
        const int fr = t == tiles - 1 ? -1 : t * k.frames / (tiles - 1);
        const int cx = sl + ml + t * (tw + gx) + (fr < 0 ? gavg - gx : 0) + tw / 2;
        if (fr < 0) fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">cycle average</text>\n", cx, st - 8);
        else fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">frame %d (phase %.2f)</text>\n", cx,
                     st - 8 - 16 * (t % 2), fr, (double)fr / k.frames);
    }
    for (int row = 0; row < 2; ++row)
        fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"end\">%s</text>\n", sl - 8,
                st + mt + row * (th + gy) + th / 2 + 5, row ? "reference" : "model");
    /* the grey scales: the frames' and the cycle average's */
    for (int b2 = 0; b2 < 2; ++b2) {
        const double sc = b2 ? s_cycle : s_frames, lo = q < 2 ? -sc : 0.0;
        const int bx2 = sl + b2 * 520, by2 = st + H + 30, bw = 300;
        fprintf(fp, "<defs><linearGradient id=\"g%d\"><stop offset=\"0\" stop-color=\"black\"/><stop offset=\"1\" "
                "stop-color=\"white\"/></linearGradient></defs>\n<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"14\" "
                "fill=\"url(#g%d)\" stroke=\"black\"/>\n", b2, bx2, by2, bw, b2);
        for (int tk = 0; tk <= 4; ++tk)
            fprintf(fp, "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">%.3g</text>\n", bx2 + bw * tk / 4, by2 + 30,
                    lo + (sc - lo) * tk / 4.0);
        fprintf(fp, "<text x=\"%d\" y=\"%d\">%s (%s)</text>\n", bx2, by2 - 6,
                b2 ? "cycle average tile" : "frame tiles", q < 2 ? "velocity, grey 0; clipped beyond" : "solid fraction");
    }
    fprintf(fp, "<rect x=\"%d\" y=\"%d\" width=\"14\" height=\"14\" fill=\"rgb(20,40,90)\"/><text x=\"%d\" "
            "y=\"%d\">no grains (reference) or no material (model) in the cell</text>\n", sl + 1040, st + H + 30,
            sl + 1060, st + H + 42);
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
