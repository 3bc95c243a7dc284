/*
 * Diagnostics of the phase-resolved fields. Regions (cell centres):
 *   bed    cycle-averaged solid fraction >= BED_PHI
 *   walls  bed cells within two mean diameters of a side wall
 *   floor  bed cells within two mean diameters of the floor (or lid), not near a side wall
 *   bulk   bed cells farther than two mean diameters from every wall
 * fluctuation ratio of a region: sqrt(sum M 2T / sum M |u|^2) over its
 *   (frame, cell)s, M the cell's mass, u its phase-resolved mean velocity in
 *   the container's frame, 2T the fluctuational velocity squared;
 * dissipation against T^(3/2): Pearson correlation of the dissipated power
 *   per area D with T^(3/2) over the bed's (frame, cell)s, also with
 *   phi^2 T^(3/2) (the dilute kinetic-theory form, without the pair
 *   correlation), and the slope of log D against log T;
 * density at the side walls against phase: the mean solid fraction of the
 *   column next to each wall and of the central third, over the bed's rows;
 * maximum density per realization (fields_phi_max): its histogram over the
 *   realizations, mean and standard deviation (the width is the spread the
 *   paper calls non-local noise);
 * roll fit: gf_fit_roll over the bed's cells (unit weights), x from the
 *   centre, z from the floor (cell centres), v the cycle-averaged v_z.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fields_diag.h"

static const double BED_PHI = 0.3;

typedef struct grid_view {
    gf_fields_dims k;
    int frames;
    gf_fields_cell_values *cyc;   /* cycle average per cell */
} grid_view;

static int load(grid_view *g, const gf_fields *f)
{
    g->k = gf_fields_get_dims(f);
    g->cyc = malloc(sizeof *g->cyc * (size_t)g->k.nx * g->k.ny);
    if (!g->cyc) return -1;
    for (int iy = 0; iy < g->k.ny; ++iy)
        for (int ix = 0; ix < g->k.nx; ++ix) gf_fields_cell(f, -1, ix, iy, &g->cyc[(size_t)iy * g->k.nx + ix]);
    return 0;
}

static double mean_diameter(const gf_scene *s) { return 0.5 * (s->diameter_min + s->diameter_max); }

/* distance of a cell centre from the nearest side wall */
static double side_dist(const gf_fields_dims *k, int ix)
{
    double x = (ix + 0.5) * k->cx, w = k->nx * k->cx;
    return x < w - x ? x : w - x;
}

convection_check fields_convection(const gf_fields *f, const gf_scene *s)
{
    convection_check c;
    memset(&c, 0, sizeof c);
    grid_view g;
    if (load(&g, f)) return c;
    const double near = 2.0 * mean_diameter(s), w = g.k.nx * g.k.cx;
    for (int iy = 0; iy < g.k.ny; ++iy)
        for (int ix = 0; ix < g.k.nx; ++ix) {
            const gf_fields_cell_values *q = &g.cyc[(size_t)iy * g.k.nx + ix];
            if (q->phi < BED_PHI) continue;
            double x = (ix + 0.5) * g.k.cx;
            if (x > w / 3.0 && x < 2.0 * w / 3.0) { c.vz_center += q->vy; c.cells_center++; }
            if (side_dist(&g.k, ix) < near) { c.vz_walls += q->vy; c.cells_walls++; }
        }
    if (c.cells_center) c.vz_center /= c.cells_center;
    if (c.cells_walls) c.vz_walls /= c.cells_walls;
    free(g.cyc);
    return c;
}

static void json_num(FILE *fp, double v)
{
    if (isfinite(v)) fprintf(fp, "%.6g", v);
    else fprintf(fp, "null");
}

static double pearson(double n, double sx, double sy, double sxx, double syy, double sxy)
{
    double vx = n * sxx - sx * sx, vy = n * syy - sy * sy;
    return vx > 0 && vy > 0 ? (n * sxy - sx * sy) / sqrt(vx * vy) : NAN;
}

/* summary.json's fields: the fluctuations near the walls and in the bulk,
 * and the dissipation against T^(3/2) over the bed's (frame, cell)s. */
static void json_fluctuations(FILE *fp, const gf_fields *f, const gf_scene *s, const grid_view *g, double near)
{
    const gf_fields_dims k = g->k;
    double fl[3] = { 0, 0, 0 }, mn[3] = { 0, 0, 0 };   /* [0] bulk, [1] side walls, [2] floor (or lid) */
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, sz = 0, szz = 0, syz = 0;
    double ln = 0, lx = 0, ly = 0, lxx = 0, lxy = 0;
    for (int fr = 0; fr < k.frames; ++fr) {
        if (gf_fields_samples(f, fr) == 0) continue;
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                if (g->cyc[(size_t)iy * k.nx + ix].phi < BED_PHI) continue;
                gf_fields_cell_values c;
                gf_fields_cell(f, fr, ix, iy, &c);
                if (c.mass <= 0.0) continue;
                double y = (iy + 0.5) * k.cy, dwall = side_dist(&k, ix);
                double dfloor = y, dlid = s->height > 0 ? s->height - y : 1e30;
                int region = dwall < near ? 1 : (dfloor > near && dlid > near ? 0 : 2);
                if (region >= 0) {
                    fl[region] += c.mass * 2.0 * c.T;
                    mn[region] += c.mass * (c.vx * c.vx + c.vy * c.vy);
                }
                double t32 = pow(c.T, 1.5), z = c.phi * c.phi * t32;
                n += 1; sx += t32; sy += c.diss; sxx += t32 * t32; syy += c.diss * c.diss; sxy += t32 * c.diss;
                sz += z; szz += z * z; syz += z * c.diss;
                if (c.T > 0 && c.diss > 0) {
                    double a = log(c.T), b = log(c.diss);
                    ln += 1; lx += a; ly += b; lxx += a * a; lxy += a * b;
                }
            }
    }
    fprintf(fp, ",\n \"fluctuation_ratio\":{\"bulk\":");
    json_num(fp, mn[0] > 0 ? sqrt(fl[0] / mn[0]) : NAN);
    fprintf(fp, ",\"walls\":");
    json_num(fp, mn[1] > 0 ? sqrt(fl[1] / mn[1]) : NAN);
    fprintf(fp, ",\"floor\":");
    json_num(fp, mn[2] > 0 ? sqrt(fl[2] / mn[2]) : NAN);
    fprintf(fp, ",\"wall_band\":%.4g}", near);
    fprintf(fp, ",\n \"dissipation\":{\"cells\":%.0f,\"pearson_T32\":", n);
    json_num(fp, pearson(n, sx, sy, sxx, syy, sxy));
    fprintf(fp, ",\"pearson_phi2_T32\":");
    json_num(fp, pearson(n, sz, sy, szz, syy, syz));
    double den = ln * lxx - lx * lx;
    fprintf(fp, ",\"loglog_slope_T\":");
    json_num(fp, den > 0 ? (ln * lxy - lx * ly) / den : NAN);
    fprintf(fp, "}");
}

/* summary.json's fields: the density next to the side walls (and in the
 * middle third), by phase, over the rows of the bed. */
static void json_wall_density(FILE *fp, const gf_fields *f, const grid_view *g, double w)
{
    const gf_fields_dims k = g->k;
    int *rows = calloc((size_t)k.ny, sizeof *rows);
    if (rows) {
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                double x = (ix + 0.5) * k.cx;
                if (x > w / 3.0 && x < 2.0 * w / 3.0 && g->cyc[(size_t)iy * k.nx + ix].phi >= BED_PHI) rows[iy] = 1;
            }
        const char *names[3] = { "left", "right", "center" };
        fprintf(fp, ",\n \"wall_density_by_frame\":{");
        for (int which = 0; which < 3; ++which) {
            fprintf(fp, "%s\"%s\":[", which ? ",\n  " : "", names[which]);
            for (int fr = 0; fr < k.frames; ++fr) {
                double sum = 0.0;
                int m = 0;
                for (int iy = 0; iy < k.ny; ++iy) {
                    if (!rows[iy]) continue;
                    int a = which == 0 ? 0 : which == 1 ? k.nx - 1 : 0, b = which == 2 ? k.nx : a + 1;
                    for (int ix = a; ix < b; ++ix) {
                        double x = (ix + 0.5) * k.cx;
                        if (which == 2 && !(x > w / 3.0 && x < 2.0 * w / 3.0)) continue;
                        gf_fields_cell_values c;
                        gf_fields_cell(f, fr, ix, iy, &c);
                        sum += c.phi;
                        m++;
                    }
                }
                if (fr) fputc(',', fp);
                json_num(fp, m ? sum / m : NAN);
            }
            fputc(']', fp);
        }
        fputc('}', fp);
        free(rows);
    }
}

/* summary.json's fields: the maximum density over realizations. */
static void json_phi_max(FILE *fp, const fields_file *ff)
{
    fprintf(fp, ",\n \"phi_max\":{\"realizations\":%d", ff->nreal);
    if (ff->nreal > 0) {
        double lo = 1e30, hi = -1e30, m = 0, v = 0;
        for (int r = 0; r < ff->nreal; ++r) {
            double p = ff->real[r].phi_max;
            lo = p < lo ? p : lo; hi = p > hi ? p : hi; m += p;
        }
        m /= ff->nreal;
        for (int r = 0; r < ff->nreal; ++r) v += (ff->real[r].phi_max - m) * (ff->real[r].phi_max - m);
        double sd = ff->nreal > 1 ? sqrt(v / (ff->nreal - 1)) : 0.0;
        enum { BINS = 10 };
        int count[BINS] = { 0 };
        double width = hi > lo ? (hi - lo) / BINS : 0.0;
        for (int r = 0; r < ff->nreal; ++r) {
            int b = width > 0 ? (int)((ff->real[r].phi_max - lo) / width) : 0;
            count[b >= BINS ? BINS - 1 : b]++;
        }
        fprintf(fp, ",\"mean\":%.6g,\"std\":%.4g,\"min\":%.6g,\"max\":%.6g,\"bin_lo\":%.6g,\"bin_width\":%.4g,\"counts\":[",
                m, sd, lo, hi, lo, width);
        for (int b = 0; b < BINS; ++b) fprintf(fp, "%s%d", b ? "," : "", count[b]);
        fprintf(fp, "],\"values\":[");
        for (int r = 0; r < ff->nreal && r < 1000; ++r) fprintf(fp, "%s%.6g", r ? "," : "", ff->real[r].phi_max);
        fprintf(fp, "]");
    }
    fprintf(fp, "}");
}

/* summary.json's fields: the analytic roll profile fitted to the
 * cycle-averaged vertical velocity of the bed's cells. */
static void json_roll_fit(FILE *fp, const grid_view *g, double w)
{
    const gf_fields_dims k = g->k;
    size_t nc = (size_t)k.nx * k.ny, m = 0;
    double *px = malloc(sizeof(double) * 3 * nc);
    if (px) {
        double *pz = px + nc, *pv = pz + nc;
        for (int iy = 0; iy < k.ny; ++iy)
            for (int ix = 0; ix < k.nx; ++ix) {
                const gf_fields_cell_values *c = &g->cyc[(size_t)iy * k.nx + ix];
                if (c->phi < BED_PHI) continue;
                px[m] = (ix + 0.5) * k.cx - 0.5 * w;
                pz[m] = (iy + 0.5) * k.cy;
                pv[m] = c->vy;
                m++;
            }
        gf_fit_roll_result rf;
        gf_status st = gf_fit_roll(&(gf_fit_roll_desc){ .x = px, .z = pz, .v = pv, .n = (long)m,
                .L = 0.5 * w }, NULL, &rf);
        fprintf(fp, ",\n \"roll_fit\":{\"status\":\"%s\",\"cells\":%zu,\"v0\":", gf_status_str(st), m);
        json_num(fp, rf.v0);
        fprintf(fp, ",\"k\":"); json_num(fp, rf.k);
        fprintf(fp, ",\"l_z\":"); json_num(fp, rf.lz);
        fprintf(fp, ",\"se_v0\":"); json_num(fp, rf.se_v0);
        fprintf(fp, ",\"se_k\":"); json_num(fp, rf.se_k);
        fprintf(fp, ",\"se_l_z\":"); json_num(fp, rf.se_lz);
        fprintf(fp, ",\"kL\":"); json_num(fp, rf.k * 0.5 * w);
        fprintf(fp, ",\"R2\":"); json_num(fp, rf.r2);
        fprintf(fp, ",\"rms\":"); json_num(fp, rf.rms);
        fprintf(fp, "}");
        free(px);
    }
}

void fields_summary_json(FILE *fp, const fields_file *ff)
{
    const gf_fields *f = ff->f;
    const gf_scene *s = &ff->sf.s;
    grid_view g;
    if (load(&g, f)) { fprintf(fp, "null"); return; }
    const gf_fields_dims k = g.k;
    const double near = 2.0 * mean_diameter(s);
    const double w = k.nx * k.cx;
    fprintf(fp, "{\"samples\":%ld,\"frames\":%d,\"nx\":%d,\"ny\":%d,\"cell_x\":%.6g,\"cell_y\":%.6g,"
            "\"realizations\":%d,\"bed_phi\":%.3g", gf_fields_samples(f, -1), k.frames, k.nx, k.ny, k.cx, k.cy,
            ff->nreal, BED_PHI);

    json_fluctuations(fp, f, s, &g, near);
    json_wall_density(fp, f, &g, w);
    json_phi_max(fp, ff);
    json_roll_fit(fp, &g, w);

    convection_check cc = fields_convection(f, s);
    fprintf(fp, ",\n \"convection\":{\"vz_center\":%.5g,\"vz_walls\":%.5g,\"cells_center\":%d,\"cells_walls\":%d,"
            "\"up_center_down_walls\":%s}", cc.vz_center, cc.vz_walls, cc.cells_center, cc.cells_walls,
            cc.vz_center > 0 && cc.vz_walls < 0 ? "true" : "false");
    fprintf(fp, "}");
    free(g.cyc);
}
