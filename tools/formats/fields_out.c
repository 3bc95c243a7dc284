/*
 * Field outputs: tables a script reads, VTK a ParaView user opens, and PNG
 * pictures a person looks at.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fields_out.h"
#include "fields_diag.h"
#include "fileutil.h"
#include "raster.h"

/* Fields of every cell of frame fr (-1: the cycle average), row by row. */
static void load_frame(const gf_fields *f, int fr, gf_fields_cell_values *cells)
{
    gf_fields_dims k = gf_fields_get_dims(f);
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) gf_fields_cell(f, fr, ix, iy, &cells[(size_t)iy * k.nx + ix]);
}

static const char CSV_HEAD[] = "ix,iy,x,y,phi,vx,vy,T,sxx,sxy,syy\n";

static void csv_rows(FILE *fp, const gf_fields_dims *k, int fr, const gf_fields_cell_values *cells)
{
    for (int iy = 0; iy < k->ny; ++iy)
        for (int ix = 0; ix < k->nx; ++ix) {
            const gf_fields_cell_values *c = &cells[(size_t)iy * k->nx + ix];
            if (fr >= 0) fprintf(fp, "%d,", fr);
            fprintf(fp, "%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", ix, iy, (ix + 0.5) * k->cx,
                    (iy + 0.5) * k->cy, c->phi, c->vx, c->vy, c->T, c->sxx, c->sxy, c->syy);
        }
}

/* legacy VTK, structured points with cell data */
static int write_vtk(const char *dir, const gf_fields_dims *k, int fr, const gf_fields_cell_values *cells, char *err,
                     size_t errlen)
{
    char path[1100], tmp[1200];
    if (fr < 0) snprintf(path, sizeof path, "%s/cycle_avg.vtk", dir);
    else snprintf(path, sizeof path, "%s/fields_%03d.vtk", dir, fr);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    const size_t n = (size_t)k->nx * k->ny;
    fprintf(fp, "# vtk DataFile Version 3.0\ngranflow fields, %s %d\nASCII\nDATASET STRUCTURED_POINTS\n",
            fr < 0 ? "cycle average" : "frame", fr < 0 ? 0 : fr);
    fprintf(fp, "DIMENSIONS %d %d 2\nORIGIN 0 0 0\nSPACING %.9g %.9g %.9g\nCELL_DATA %zu\n", k->nx + 1, k->ny + 1,
            k->cx, k->cy, k->cx, n);
    fprintf(fp, "SCALARS phi double 1\nLOOKUP_TABLE default\n");
    for (size_t c = 0; c < n; ++c) fprintf(fp, "%.6g\n", cells[c].phi);
    fprintf(fp, "SCALARS T double 1\nLOOKUP_TABLE default\n");
    for (size_t c = 0; c < n; ++c) fprintf(fp, "%.6g\n", cells[c].T);
    fprintf(fp, "VECTORS velocity double\n");
    for (size_t c = 0; c < n; ++c) fprintf(fp, "%.6g %.6g 0\n", cells[c].vx, cells[c].vy);
    fprintf(fp, "TENSORS stress double\n");
    for (size_t c = 0; c < n; ++c)
        fprintf(fp, "%.6g %.6g 0\n%.6g %.6g 0\n0 0 0\n", cells[c].sxx, cells[c].sxy, cells[c].sxy, cells[c].syy);
    return file_commit(fp, tmp, path, err, errlen);
}

static int cmp_double(const void *p, const void *q)
{
    double a = *(const double *)p, b = *(const double *)q;
    return a < b ? -1 : (a > b ? 1 : 0);
}

static double pick(const gf_fields_cell_values *c, int q) { return q == 0 ? c->vx : q == 1 ? c->vy : q == 2 ? c->T : c->phi; }

/* 10 x 10 montage of the frames of one cycle (fewer frames: as many tiles as
 * frames). Signed fields: black = -max, mid grey = 0, white = +max; T and phi
 * from black (0) to white (max). Scale: the 99th percentile of |value|, so a
 * few wild cells do not wash the picture out. Rows of cells go up. Each
 * picture has a title, every tile its frame and phase and axes in grain
 * diameters (lengths are in mean diameters), and a grey bar with the values
 * of black and white. */
static const char *const MONTAGE_NAMES[] = { "vx", "vy", "T", "phi" };
static const char *const MONTAGE_WHAT[] = { "horizontal velocity vx", "vertical velocity vy",
                                            "granular temperature T", "solid fraction phi" };
static const char *const MONTAGE_BAR[] = { "vx [sqrt(g d)]", "vy [sqrt(g d)]", "T [g d]", "phi" };

static const uint8_t EMPTY_RGB[3] = { 20, 40, 90 };   /* a cell no grain entered: dark blue */

/* pixels a cell: 3, or more so a tile is at least 100 pixels wide */
static int cell_pixels(int nx)
{
    int S = (100 + nx - 1) / nx;
    return S < 3 ? 3 : (S > 12 ? 12 : S);
}

/* v: the field of every cell of every frame, NAN where the cell is empty */
static int write_montage(const char *dir, const gf_fields_dims *kp, int nshow, int q, const double *v, double *scale_out,
                         char *err, size_t errlen)
{
    gf_fields_dims k = *kp;
    const int ny_all = k.ny;
    k.ny = nshow;
    const int S = cell_pixels(k.nx), cols = k.frames < 10 ? k.frames : 10;
    const int tiles = k.frames, rows = (tiles + cols - 1) / cols;
    const int tw = k.nx * S, th = k.ny * S, gx = 16, gy = 24;
    const size_t ncell = (size_t)tiles * k.nx * ny_all;
    double *a = malloc(sizeof(double) * ncell);
    if (!a) { snprintf(err, errlen, "out of memory"); return -1; }
    size_t nz = 0;
    for (size_t c = 0; c < ncell; ++c)
        if (!isnan(v[c])) a[nz++] = fabs(v[c]);
    double scale = 0.0, lo = 0.0;
    if (nz) {                                    /* the 99th percentile of |value| */
        qsort(a, nz, sizeof(double), cmp_double);
        scale = a[(nz - 1) * 99 / 100];
        /* phi: black at the 20th percentile, so the bed's density waves show
         * instead of a white block (the dilute surface goes black) */
        if (q == 3) lo = a[(nz - 1) * 20 / 100];
    }
    free(a);
    if (!(scale > lo)) { scale = lo + 1.0; }
    scale_out[0] = scale;
    scale_out[1] = lo;
    const int signed_field = q < 2;
    char title[160], sub[400];
    snprintf(title, sizeof title, "montage_%s: %s", MONTAGE_NAMES[q], MONTAGE_WHAT[q]);
    snprintf(sub, sizeof sub, "the %d phase frames of one drive cycle (fr = frame, ph = phase), left to right, top to "
             "bottom\nx, y in grain diameters d; grey clipped at the bar's ends%s", k.frames,
             q == 3 ? " (black: phi's 20th percentile)" : " (the 99th percentile of the magnitude)");
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 14, mr = 130, mb = RS_AX_MARGIN_BOTTOM + 8;
    const int gw = cols * tw + (cols - 1) * gx, gh = rows * th + (rows - 1) * gy;
    int W = ml + gw + mr, H = mt + gh + mb;
    if (H < mt + 190) H = mt + 190;
    rs_canvas c;
    if (rs_init_titled(&c, W, H, title, sub, err, errlen)) return -1;
    for (int fr = 0; fr < tiles; ++fr) {
        const int col = fr % cols, row = fr / cols;
        const int ox = ml + col * (tw + gx), oy = mt + row * (th + gy);
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                double x = v[((size_t)fr * ny_all + iy) * k.nx + ix];
                uint8_t rgb[3];
                if (isnan(x)) memcpy(rgb, EMPTY_RGB, 3);
                else rs_map_grey(signed_field ? 0.5 + 0.5 * x / scale : (x - lo) / (scale - lo), NULL, rgb);
                rs_fill(&c, ox + ix * S, oy + (k.ny - 1 - iy) * S, S, S, rgb);
            }
        const int last_row = row == rows - 1 || fr + cols >= tiles;
        rs_axes(&c, ox, oy, tw, th, 0.0, k.nx * k.cx, 0.0, k.ny * k.cy,
                (col == 0 ? RS_AX_LEFT : 0) | (last_row ? RS_AX_BOTTOM : 0) |
                (fr == (rows - 1) * cols ? RS_AX_NAMES : 0), "x [d]", "y [d]");
        char lab[40];
        snprintf(lab, sizeof lab, "fr %d ph %.2f", fr, (double)fr / k.frames);
        rs_text(&c, ox, oy - 13, lab, 1, RS_INK);
    }
    const int bx = ml + gw + 24, by = mt + 4, bh = gh - 8 < 120 ? 120 : (gh - 8 > 260 ? 260 : gh - 8);
    rs_colorbar(&c, bx, by, 14, bh, signed_field ? -scale : lo, scale, rs_map_grey, NULL, MONTAGE_BAR[q]);
    const uint8_t sw[1][3] = { { EMPTY_RGB[0], EMPTY_RGB[1], EMPTY_RGB[2] } };
    const char *const nm[1] = { "no grains" };
    rs_legend(&c, bx, by + bh + 14, 1, sw, nm);
    rs_meta(&c, "granflow:tile", "%d %d %d %d", ml, mt, tw, th);
    rs_meta(&c, "granflow:tiles", "%d %d %d %d %d", tiles, cols, tw + gx, th + gy, S);
    rs_meta(&c, "granflow:colorbar", "%d %d %d %d %.6g %.6g", bx, by, 14, bh, signed_field ? -scale : lo, scale);
    char path[1100];
    snprintf(path, sizeof path, "%s/montage_%s.png", dir, MONTAGE_NAMES[q]);
    int rc = rs_write_png(&c, path, err, errlen);
    rs_free(&c);
    return rc;
}

/* cycle-averaged velocity as arrows (red) over phi (grey, white = the
 * largest phi); an arrow of a cell's width is the 95th percentile of the
 * speed in the bed (phi >= 0.3), longer ones are drawn at 1.5 widths */
static int write_velocity(const char *dir, const gf_fields_dims *kp, int nshow, const gf_fields_cell_values *avg,
                          double *speed_scale, char *err, size_t errlen)
{
    const gf_fields_dims k = *kp;
    const int S = 12, pw = k.nx * S, ph = nshow * S;
    double *sp = malloc(sizeof(double) * (size_t)k.nx * k.ny);
    if (!sp) { snprintf(err, errlen, "out of memory"); return -1; }
    double pmax = 0.0;
    size_t ns = 0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_fields_cell_values c = avg[(size_t)iy * k.nx + ix];
            if (c.phi >= 0.3) sp[ns++] = hypot(c.vx, c.vy);
            if (c.phi > pmax) pmax = c.phi;
        }
    double vref = 0.0;
    if (ns) { qsort(sp, ns, sizeof(double), cmp_double); vref = sp[(ns - 1) * 95 / 100]; }
    free(sp);
    if (!(vref > 0.0)) vref = 1.0;
    if (!(pmax > 0.0)) pmax = 1.0;
    *speed_scale = vref;
    const char *title = "velocity: the cycle-averaged velocity over phi";
    const char *sub = "red arrows: velocity (blue dot: the cell's centre), grey: solid fraction phi\n"
                      "x, y in grain diameters d";
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 6, mr = 250, mb = RS_AX_MARGIN_BOTTOM + 8;
    int W = ml + pw + mr, H = mt + ph + mb;
    if (H < mt + 200) H = mt + 200;
    rs_canvas cv;
    if (rs_init_titled(&cv, W, H, title, sub, err, errlen)) return -1;
    const int ox = ml, oy = mt;
    for (int iy = 0; iy < nshow; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_fields_cell_values c = avg[(size_t)iy * k.nx + ix];
            uint8_t g[3];
            rs_map_grey(c.phi / pmax, NULL, g);
            rs_fill(&cv, ox + ix * S, oy + (nshow - 1 - iy) * S, S, S, g);
        }
    static const uint8_t red[3] = { 220, 30, 30 }, blue[3] = { 30, 30, 220 };
    for (int iy = 0; iy < nshow; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_fields_cell_values c = avg[(size_t)iy * k.nx + ix];
            if (c.phi < 0.05) continue;
            double cx = ox + (ix + 0.5) * S, cy = oy + (nshow - 1 - iy + 0.5) * S;
            double len = S * hypot(c.vx, c.vy) / vref, ang = atan2(-c.vy, c.vx);
            if (len > 1.5 * S) len = 1.5 * S;
            double ex = cx + len * cos(ang), ey = cy + len * sin(ang);
            int steps = (int)(len * 2) + 1;
            for (int t = 0; t <= steps; ++t)
                rs_px(&cv, (int)lround(cx + (ex - cx) * t / steps), (int)lround(cy + (ey - cy) * t / steps), red);
            for (int side = -1; side <= 1; side += 2) {   /* arrow head */
                double ha = ang + 3.14159265358979 + side * 0.5, hl = 0.35 * len;
                for (int t = 0; t <= 4; ++t)
                    rs_px(&cv, (int)lround(ex + hl * cos(ha) * t / 4), (int)lround(ey + hl * sin(ha) * t / 4), red);
            }
            rs_px(&cv, (int)cx, (int)cy, blue);
        }
    rs_axes(&cv, ox, oy, pw, ph, 0.0, k.nx * k.cx, 0.0, nshow * k.cy, RS_AX_LEFT | RS_AX_BOTTOM | RS_AX_NAMES,
            "x [d]", "y [d]");
    const int bx = ox + pw + 24, by = oy + 14, bh = ph - 20 < 120 ? 120 : (ph - 20 > 240 ? 240 : ph - 20);
    rs_colorbar(&cv, bx, by, 14, bh, 0.0, pmax, rs_map_grey, NULL, "phi");
    /* the arrow's key: one cell long */
    const int kx = bx + 80, ky = by + 8;
    rs_fill(&cv, kx - 2, ky - 2, S + 24, S + 4, (const uint8_t[3]){ 200, 200, 200 });
    for (int t = 0; t <= 2 * S; ++t) rs_px(&cv, kx + t / 2, ky + S / 2, red);
    for (int side = -1; side <= 1; side += 2)
        for (int t = 0; t <= 4; ++t)
            rs_px(&cv, (int)lround(kx + S - 0.35 * S * cos(0.5) * t / 4),
                  (int)lround(ky + S / 2 + side * 0.35 * S * sin(0.5) * t / 4), red);
    char lab[120];
    snprintf(lab, sizeof lab, "one cell (%.3g d):\n%.3g sqrt(g d)\n(95th percentile\nof the bed's speed;\n"
             "capped at 1.5 cells)", k.cx, vref);
    rs_text(&cv, kx, ky + S + 6, lab, 1, RS_INK);
    rs_meta(&cv, "granflow:area", "%d %d %d %d", ox, oy, pw, ph);
    rs_meta(&cv, "granflow:colorbar", "%d %d %d %d %.6g %.6g", bx, by, 14, bh, 0.0, pmax);
    char path[1100];
    snprintf(path, sizeof path, "%s/velocity.png", dir);
    int rc = rs_write_png(&cv, path, err, errlen);
    rs_free(&cv);
    return rc;
}

/* rows the pictures show: up to two above the highest row any frame fills
 * to a solid fraction of 0.02 (an open top leaves the upper grid empty) */
int fields_rows_shown(const gf_fields *f)
{
    const gf_fields_dims k = gf_fields_get_dims(f);
    int top = 0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int fr = 0; fr < k.frames && top <= iy; ++fr) {
            double a = 0.0;
            for (int ix = 0; ix < k.nx; ++ix) {
                gf_fields_cell_values c;
                gf_fields_cell(f, fr, ix, iy, &c);
                a += c.phi;
            }
            if (a / k.nx >= 0.02) top = iy + 1;
        }
    top += 2;
    return top < 1 ? 1 : (top > k.ny ? k.ny : top);
}

/* Every frame is formed once and goes to fields.csv, its VTK file and the
 * montages' tables; the cycle average to cycle_avg.csv, cycle_avg.vtk and
 * velocity.png. */
const gf_opt FIELD_FORMAT_OPTS[] = {
    { .name = "--csv", .type = GF_FLAG, .key = FIELDS_OPT_CSV,
      .help = "the fields as tables too: fields.csv (every frame and cell) and cycle_avg.csv (25 MB for vshake-2000)" },
    { .name = "--vtk", .type = GF_FLAG, .key = FIELDS_OPT_VTK,
      .help = "the fields for ParaView too: fields_FRAME.vtk and cycle_avg.vtk (26 MB for vshake-2000)" },
    { .name = NULL }
};

int fields_write_all(const char *dir, const gf_fields *f, int formats, char *err, size_t errlen)
{
    const gf_fields_dims k = gf_fields_get_dims(f);
    const size_t n = (size_t)k.nx * k.ny, ncell = n * k.frames;
    gf_fields_cell_values *cells = malloc(sizeof(gf_fields_cell_values) * n);
    double *vals = malloc(sizeof(double) * 4 * ncell);
    char path[1100], tmp[1200];
    FILE *fp = NULL;
    int rc = -1;
    if (!cells || !vals) { snprintf(err, errlen, "%s: out of memory for the field outputs", dir); goto done; }
    snprintf(path, sizeof path, "%s/fields.csv", dir);
    if ((formats & FIELDS_CSV) && !(fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    if (fp) fprintf(fp, "frame,%s", CSV_HEAD);
    for (int fr = 0; fr < k.frames; ++fr) {
        load_frame(f, fr, cells);
        if (fp) csv_rows(fp, &k, fr, cells);
        if ((formats & FIELDS_VTK) && write_vtk(dir, &k, fr, cells, err, errlen)) goto done;
        for (size_t c = 0; c < n; ++c)
            for (int q = 0; q < 4; ++q)
                vals[q * ncell + (size_t)fr * n + c] = cells[c].mass > 0.0 ? pick(&cells[c], q) : NAN;
    }
    if (fp && file_commit(fp, tmp, path, err, errlen)) { fp = NULL; goto done; }
    fp = NULL;
    const int nshow = fields_rows_shown(f);
    double scales[5], lows[5];
    for (int q = 0; q < 4; ++q) {
        double sl[2];
        if (write_montage(dir, &k, nshow, q, vals + q * ncell, sl, err, errlen)) goto done;
        scales[q] = sl[0];
        lows[q] = sl[1];
    }
    load_frame(f, -1, cells);
    if (formats & FIELDS_CSV) {
        snprintf(path, sizeof path, "%s/cycle_avg.csv", dir);
        if (!(fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
        fprintf(fp, "%s", CSV_HEAD);
        csv_rows(fp, &k, -1, cells);
        if (file_commit(fp, tmp, path, err, errlen)) { fp = NULL; goto done; }
        fp = NULL;
    }
    if ((formats & FIELDS_VTK) && write_vtk(dir, &k, -1, cells, err, errlen)) goto done;
    if (write_velocity(dir, &k, nshow, cells, &scales[4], err, errlen)) goto done;
    /* what the grey levels and arrows of the pictures mean */
    snprintf(path, sizeof path, "%s/pictures.json", dir);
    if (!(fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    fprintf(fp, "{\"rows_shown\":%d,\"rows\":%d,\"tiles\":\"frames of one cycle, left to right, top to bottom\",\n"
            " \"montage_vx\":{\"black\":%.5g,\"grey\":0,\"white\":%.5g},\n"
            " \"montage_vy\":{\"black\":%.5g,\"grey\":0,\"white\":%.5g},\n"
            " \"montage_T\":{\"black\":0,\"white\":%.5g},\n \"montage_phi\":{\"black\":%.5g,\"white\":%.5g},\n"
            " \"empty_cells\":\"dark blue\",\n"
            " \"velocity\":{\"arrow_of_one_cell\":%.5g,\"longest_arrow_cells\":1.5,\"grey\":\"phi, white = largest\"}}\n",
            nshow, k.ny, -scales[0], scales[0], -scales[1], scales[1], scales[2], lows[3], scales[3], scales[4]);
    if (file_commit(fp, tmp, path, err, errlen)) { fp = NULL; goto done; }
    fp = NULL;
    rc = 0;
done:
    if (fp) { fclose(fp); remove(tmp); }   /* a file left half written */
    free(cells);
    free(vals);
    return rc;
}

/* Writes DIR/scene.ini, DIR/fields.gff, the field outputs and DIR/summary.json
 * (run figures in run_json, an object's members without braces). */
int write_run_outputs(const char *dir, const fields_file *ff, const char *run_json, int formats, char *err,
                      size_t errlen)
{
    char path[1100], tmp[1200];
    int rc = 0;
    snprintf(path, sizeof path, "%s/scene.ini", dir);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp || fputs(ff->scene_text, fp) < 0 || file_commit(fp, tmp, path, err, errlen)) return -1;
    if (gf_fields_samples(ff->f, -1) > 0) {
        snprintf(path, sizeof path, "%s/fields.gff", dir);
        if (fields_file_write(path, ff, err, errlen)) return -1;
        if (fields_write_all(dir, ff->f, formats, err, errlen)) return -1;
    }
    snprintf(path, sizeof path, "%s/summary.json", dir);
    fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "{%s", run_json);
    if (gf_fields_samples(ff->f, -1) > 0) {
        fprintf(fp, ",\n\"fields\":");
        fields_summary_json(fp, ff);
    }
    fprintf(fp, "}\n");
    if (file_commit(fp, tmp, path, err, errlen)) rc = -1;
    return rc;
}
