/*
 * Field outputs: tables a script reads, VTK a ParaView user opens, and PNG
 * pictures a person looks at.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fields_out.h"
#include "fileutil.h"
#include "png.h"

/* Fields of every cell of frame fr (-1: the cycle average), row by row. */
static void load_frame(const gf_fields *f, int fr, gf_field_cell *cells)
{
    gf_fields_dims k = gf_fields_get_dims(f);
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) gf_fields_cell(f, fr, ix, iy, &cells[(size_t)iy * k.nx + ix]);
}

static const char CSV_HEAD[] = "ix,iy,x,y,phi,vx,vy,T,sxx,sxy,syy\n";

static void csv_rows(FILE *fp, const gf_fields_dims *k, int fr, const gf_field_cell *cells)
{
    for (int iy = 0; iy < k->ny; ++iy)
        for (int ix = 0; ix < k->nx; ++ix) {
            const gf_field_cell *c = &cells[(size_t)iy * k->nx + ix];
            if (fr >= 0) fprintf(fp, "%d,", fr);
            fprintf(fp, "%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", ix, iy, (ix + 0.5) * k->cx,
                    (iy + 0.5) * k->cy, c->phi, c->vx, c->vy, c->T, c->sxx, c->sxy, c->syy);
        }
}

/* legacy VTK, structured points with cell data */
static int write_vtk(const char *dir, const gf_fields_dims *k, int fr, const gf_field_cell *cells, char *err,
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

static double pick(const gf_field_cell *c, int q) { return q == 0 ? c->vx : q == 1 ? c->vy : q == 2 ? c->T : c->phi; }

/* 10 x 10 montage of the frames of one cycle (fewer frames: as many tiles as
 * frames). Signed fields: black = -max, mid grey = 0, white = +max; T and phi
 * from black (0) to white (max). Scale: the 99th percentile of |value|, so a
 * few wild cells do not wash the picture out. Rows of cells go up. */
static const char *const MONTAGE_NAMES[] = { "vx", "vy", "T", "phi" };

/* v: the field of every cell of every frame, NAN where the cell is empty */
static int write_montage(const char *dir, const gf_fields_dims *kp, int nshow, int q, const double *v, double *scale_out,
                         char *err, size_t errlen)
{
    gf_fields_dims k = *kp;
    const int ny_all = k.ny;
    k.ny = nshow;
    const int S = 3, gap = 2, cols = 10;
    const int tiles = k.frames, rows = (tiles + cols - 1) / cols;
    const int tw = k.nx * S + gap, th = k.ny * S + gap;
    const int W = cols * tw + gap, H = rows * th + gap;
    const size_t ncell = (size_t)tiles * k.nx * ny_all;
    double *a = malloc(sizeof(double) * ncell);
    uint8_t *pix = malloc((size_t)W * H * 3);
    if (!a || !pix) { free(a); free(pix); snprintf(err, errlen, "out of memory"); return -1; }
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
    if (!(scale > lo)) { scale = lo + 1.0; }
    scale_out[0] = scale;
    scale_out[1] = lo;
    memset(pix, 40, (size_t)W * H * 3);          /* dark frame between tiles */
    const int signed_field = q < 2;
    for (int fr = 0; fr < tiles; ++fr) {
        int ox = gap + (fr % cols) * tw, oy = gap + (fr / cols) * th;
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                double x = v[((size_t)fr * ny_all + iy) * k.nx + ix];
                uint8_t r, g, b;
                if (isnan(x)) { r = 20; g = 40; b = 90; }    /* empty: dark blue */
                else {
                    double t = signed_field ? 0.5 + 0.5 * x / scale : (x - lo) / (scale - lo);
                    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
                    r = g = b = (uint8_t)lround(255.0 * t);
                }
                for (int py = 0; py < S; ++py)
                    for (int px = 0; px < S; ++px) {
                        int X = ox + ix * S + px, Y = oy + (k.ny - 1 - iy) * S + py;
                        uint8_t *p = pix + ((size_t)Y * W + X) * 3;
                        p[0] = r; p[1] = g; p[2] = b;
                    }
            }
    }
    char path[1100];
    snprintf(path, sizeof path, "%s/montage_%s.png", dir, MONTAGE_NAMES[q]);
    int rc = png_write(path, pix, W, H, 3, err, errlen);
    free(a); free(pix);
    return rc;
}

static void put(uint8_t *pix, int W, int H, int x, int y, uint8_t r, uint8_t g, uint8_t b)
{
    if (x < 0 || y < 0 || x >= W || y >= H) return;
    uint8_t *p = pix + ((size_t)y * W + x) * 3;
    p[0] = r; p[1] = g; p[2] = b;
}

/* cycle-averaged velocity as arrows (red) over phi (grey, white = the
 * largest phi); an arrow of a cell's width is the 95th percentile of the
 * speed in the bed (phi >= 0.3), longer ones are drawn at 1.5 widths */
static int write_velocity(const char *dir, const gf_fields_dims *kp, int nshow, const gf_field_cell *avg,
                          double *speed_scale, char *err, size_t errlen)
{
    const gf_fields_dims k = *kp;
    const int S = 12, W = k.nx * S, H = nshow * S;
    uint8_t *pix = malloc((size_t)W * H * 3);
    double *sp = malloc(sizeof(double) * (size_t)k.nx * k.ny);
    if (!pix || !sp) { free(pix); free(sp); snprintf(err, errlen, "out of memory"); return -1; }
    double pmax = 0.0;
    size_t ns = 0;
    for (int iy = 0; iy < k.ny; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_field_cell c = avg[(size_t)iy * k.nx + ix];
            if (c.phi >= 0.3) sp[ns++] = hypot(c.vx, c.vy);
            if (c.phi > pmax) pmax = c.phi;
        }
    double vref = 0.0;
    if (ns) { qsort(sp, ns, sizeof(double), cmp_double); vref = sp[(ns - 1) * 95 / 100]; }
    free(sp);
    if (!(vref > 0.0)) vref = 1.0;
    if (!(pmax > 0.0)) pmax = 1.0;
    *speed_scale = vref;
    for (int iy = 0; iy < nshow; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_field_cell c = avg[(size_t)iy * k.nx + ix];
            uint8_t g = (uint8_t)lround(255.0 * (c.phi / pmax > 1.0 ? 1.0 : c.phi / pmax));
            for (int py = 0; py < S; ++py)
                for (int px = 0; px < S; ++px) put(pix, W, H, ix * S + px, (nshow - 1 - iy) * S + py, g, g, g);
        }
    for (int iy = 0; iy < nshow; ++iy)
        for (int ix = 0; ix < k.nx; ++ix) {
            const gf_field_cell c = avg[(size_t)iy * k.nx + ix];
            if (c.phi < 0.05) continue;
            double cx = (ix + 0.5) * S, cy = (nshow - 1 - iy + 0.5) * S;
            double len = S * hypot(c.vx, c.vy) / vref, ang = atan2(-c.vy, c.vx);
            if (len > 1.5 * S) len = 1.5 * S;
            double ex = cx + len * cos(ang), ey = cy + len * sin(ang);
            int steps = (int)(len * 2) + 1;
            for (int t = 0; t <= steps; ++t)
                put(pix, W, H, (int)lround(cx + (ex - cx) * t / steps), (int)lround(cy + (ey - cy) * t / steps), 220, 30, 30);
            for (int side = -1; side <= 1; side += 2) {   /* arrow head */
                double ha = ang + 3.14159265358979 + side * 0.5, hl = 0.35 * len;
                for (int t = 0; t <= 4; ++t)
                    put(pix, W, H, (int)lround(ex + hl * cos(ha) * t / 4), (int)lround(ey + hl * sin(ha) * t / 4), 220, 30, 30);
            }
            put(pix, W, H, (int)cx, (int)cy, 30, 30, 220);
        }
    char path[1100];
    snprintf(path, sizeof path, "%s/velocity.png", dir);
    int rc = png_write(path, pix, W, H, 3, err, errlen);
    free(pix);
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
                gf_field_cell c;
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
int fields_write_all(const char *dir, const gf_fields *f, char *err, size_t errlen)
{
    const gf_fields_dims k = gf_fields_get_dims(f);
    const size_t n = (size_t)k.nx * k.ny, ncell = n * k.frames;
    gf_field_cell *cells = malloc(sizeof(gf_field_cell) * n);
    double *vals = malloc(sizeof(double) * 4 * ncell);
    char path[1100], tmp[1200];
    FILE *fp = NULL;
    int rc = -1;
    if (!cells || !vals) { snprintf(err, errlen, "%s: out of memory for the field outputs", dir); goto done; }
    snprintf(path, sizeof path, "%s/fields.csv", dir);
    if (!(fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    fprintf(fp, "frame,%s", CSV_HEAD);
    for (int fr = 0; fr < k.frames; ++fr) {
        load_frame(f, fr, cells);
        csv_rows(fp, &k, fr, cells);
        if (write_vtk(dir, &k, fr, cells, err, errlen)) goto done;
        for (size_t c = 0; c < n; ++c)
            for (int q = 0; q < 4; ++q)
                vals[q * ncell + (size_t)fr * n + c] = cells[c].mass > 0.0 ? pick(&cells[c], q) : NAN;
    }
    if (file_commit(fp, tmp, path, err, errlen)) { fp = NULL; goto done; }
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
    snprintf(path, sizeof path, "%s/cycle_avg.csv", dir);
    if (!(fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen))) goto done;
    fprintf(fp, "%s", CSV_HEAD);
    csv_rows(fp, &k, -1, cells);
    if (file_commit(fp, tmp, path, err, errlen)) { fp = NULL; goto done; }
    fp = NULL;
    if (write_vtk(dir, &k, -1, cells, err, errlen)) goto done;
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
