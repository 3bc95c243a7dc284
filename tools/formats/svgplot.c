/* SVG plots of the tools (svgplot.h). */
#include "svgplot.h"
#include <math.h>
#include <string.h>

void svg_xml_text(FILE *fp, const char *s)
{
    for (; *s; ++s) {
        if (*s == '&') fputs("&amp;", fp);
        else if (*s == '<') fputs("&lt;", fp);
        else if (*s == '>') fputs("&gt;", fp);
        else if (*s == '"') fputs("&quot;", fp);
        else if ((unsigned char)*s >= 0x20 || *s == '\t') fputc(*s, fp);
    }
}

double svg_nice_step(double span)
{
    double raw = span / 6.0, mag = pow(10.0, floor(log10(raw))), f = raw / mag;
    return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

static double axis_pos(double v, int logv, double a0, double a1) { return ((logv ? log10(v) : v) - a0) / (a1 - a0); }

double svg_px(const svg_frame *F, double x) { return F->x0 + axis_pos(x, F->logx, F->a0, F->a1) * (F->x1 - F->x0); }
double svg_py(const svg_frame *F, double y) { return F->y1 - axis_pos(y, F->logy, F->b0, F->b1) * (F->y1 - F->y0); }

/* tick values of one axis in data units: decades (major) and 2..9 (minor) on
 * a log axis, 1-2-5 steps on a linear one; calls emit(value, major) */
typedef void (*tick_fn)(FILE *fp, const svg_frame *F, double v, int major, int pass);

static void each_tick(FILE *fp, const svg_frame *F, int logv, double a0, double a1, tick_fn emit, int pass)
{
    if (logv) {
        for (double d = ceil(a0 - 1e-9); d <= a1 + 1e-9; d += 1.0) {
            emit(fp, F, pow(10.0, d), 1, pass);
            if (d < a1 - 1e-9)
                for (int m = 2; m <= 9; ++m) emit(fp, F, m * pow(10.0, d), 0, pass);
        }
    } else {
        double st = svg_nice_step(a1 - a0);
        for (double v = ceil(a0 / st) * st; v <= a1 + 1e-9 * st; v += st) emit(fp, F, fabs(v) < 1e-9 * st ? 0.0 : v, 1, pass);
    }
}

static void tick_label(FILE *fp, double v, int logv)
{
    if (logv) fprintf(fp, "10<tspan dy=\"-6\" font-size=\"9\">%d</tspan>", (int)floor(log10(v) + 0.5));
    else fprintf(fp, "%.4g", v);
}

/* pass 0: grid, 1: tick marks, 2: labels */
static void x_tick(FILE *fp, const svg_frame *F, double v, int major, int pass)
{
    double x = svg_px(F, v);
    if (pass == 0 && major) fprintf(fp, "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\"/>\n", x, F->y0, x, F->y1);
    if (pass == 1) fprintf(fp, "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\"/>\n", x, F->y1, x, F->y1 + (major ? 6 : 3));
    if (pass == 2 && major) {
        fprintf(fp, "<text x=\"%.2f\" y=\"%g\">", x, F->y1 + 22);
        tick_label(fp, v, F->logx);
        fprintf(fp, "</text>\n");
    }
}

static void y_tick(FILE *fp, const svg_frame *F, double v, int major, int pass)
{
    double y = svg_py(F, v);
    if (pass == 0 && major) fprintf(fp, "<line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\"/>\n", F->x0, y, F->x1, y);
    if (pass == 1) fprintf(fp, "<line x1=\"%g\" y1=\"%.2f\" x2=\"%g\" y2=\"%.2f\"/>\n", F->x0 - (major ? 6 : 3), y, F->x0, y);
    if (pass == 2 && major) {
        fprintf(fp, "<text x=\"%g\" y=\"%.2f\">", F->x0 - 9, y + 4);
        tick_label(fp, v, F->logy);
        fprintf(fp, "</text>\n");
    }
}

void svg_axes(FILE *fp, const svg_frame *F, const char *xlabel, const char *ylabel)
{
    fprintf(fp, "<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n");
    each_tick(fp, F, F->logx, F->a0, F->a1, x_tick, 0);
    each_tick(fp, F, F->logy, F->b0, F->b1, y_tick, 0);
    fprintf(fp, "</g>\n<g stroke=\"black\" stroke-width=\"1\">\n");
    each_tick(fp, F, F->logx, F->a0, F->a1, x_tick, 1);
    each_tick(fp, F, F->logy, F->b0, F->b1, y_tick, 1);
    fprintf(fp, "</g>\n<g text-anchor=\"middle\">\n");
    each_tick(fp, F, F->logx, F->a0, F->a1, x_tick, 2);
    fprintf(fp, "</g>\n<g text-anchor=\"end\">\n");
    each_tick(fp, F, F->logy, F->b0, F->b1, y_tick, 2);
    fprintf(fp, "</g>\n");
    fprintf(fp, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" stroke=\"black\"/>\n", F->x0, F->y0,
            F->x1 - F->x0, F->y1 - F->y0);
    fprintf(fp, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">", 0.5 * (F->x0 + F->x1), F->y1 + 44);
    svg_xml_text(fp, xlabel);
    fprintf(fp, "</text>\n<text transform=\"translate(%g %g) rotate(-90)\" text-anchor=\"middle\">", F->x0 - 58,
            0.5 * (F->y0 + F->y1));
    svg_xml_text(fp, ylabel);
    fprintf(fp, "</text>\n");
}

static int shown(double v, int logv) { return isfinite(v) && (!logv || v > 0.0); }

static void marker(FILE *fp, int kind, double x, double y, const char *color)
{
    if (kind == 0) fprintf(fp, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"3.5\" fill=\"%s\"/>\n", x, y, color);
    else if (kind == 1)
        fprintf(fp, "<rect x=\"%.2f\" y=\"%.2f\" width=\"7\" height=\"7\" fill=\"%s\"/>\n", x - 3.5, y - 3.5, color);
    else if (kind == 2)
        fprintf(fp, "<path d=\"M%.2f %.2fl4 7h-8z\" fill=\"%s\"/>\n", x, y - 4.5, color);
}

void svg_plot_write(FILE *fp, const svg_plot *p)
{
    const double W = p->width > 0 ? p->width : 640, H = p->height > 0 ? p->height : 440;
    svg_frame F = { 86.0, W - 24.0, 40.0, H - 64.0, 0, 0, 0, 0, p->logx, p->logy };
    double lo[2] = { INFINITY, INFINITY }, hi[2] = { -INFINITY, -INFINITY };
    for (int k = 0; k < p->ns; ++k)
        for (int i = 0; i < p->s[k].n; ++i) {
            double x = p->s[k].x[i], y = p->s[k].y[i];
            if (!shown(x, p->logx) || !shown(y, p->logy)) continue;
            double vx = p->logx ? log10(x) : x, vy = p->logy ? log10(y) : y;
            lo[0] = fmin(lo[0], vx); hi[0] = fmax(hi[0], vx);
            lo[1] = fmin(lo[1], vy); hi[1] = fmax(hi[1], vy);
        }
    if (p->vmark > 0.0 && shown(p->vmark, p->logx)) {
        double v = p->logx ? log10(p->vmark) : p->vmark;
        lo[0] = fmin(lo[0], v); hi[0] = fmax(hi[0], v);
    }
    for (int a = 0; a < 2; ++a) {
        int lg = a ? p->logy : p->logx;
        if (!isfinite(lo[a])) { lo[a] = 0.0; hi[a] = 1.0; }
        if (lg) {
            /* whole decades, at least one, a little room at the ends */
            lo[a] = floor(lo[a] - 0.05); hi[a] = ceil(hi[a] + 0.05);
            if (hi[a] - lo[a] < 1.0) hi[a] = lo[a] + 1.0;
        } else {
            double span = hi[a] - lo[a] > 0 ? hi[a] - lo[a] : fmax(fabs(hi[a]), 1.0);
            lo[a] -= 0.06 * span; hi[a] += 0.06 * span;
        }
    }
    F.a0 = lo[0]; F.a1 = hi[0]; F.b0 = lo[1]; F.b1 = hi[1];
    static int clip_id = 0;   /* several plots in one page need distinct ids */
    ++clip_id;
    fprintf(fp, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" viewBox=\"0 0 %g %g\" "
            "font-family=\"Helvetica, Arial, sans-serif\" font-size=\"12\">\n", W, H, W, H);
    fprintf(fp, "<rect width=\"%g\" height=\"%g\" fill=\"white\"/>\n", W, H);
    fprintf(fp, "<defs><clipPath id=\"area%d\"><rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\"/></clipPath></defs>\n",
            clip_id, F.x0, F.y0, F.x1 - F.x0, F.y1 - F.y0);
    fprintf(fp, "<text x=\"%g\" y=\"24\" font-size=\"14\" text-anchor=\"middle\">", 0.5 * (F.x0 + F.x1));
    svg_xml_text(fp, p->title ? p->title : "");
    fprintf(fp, "</text>\n");
    svg_axes(fp, &F, p->xlabel ? p->xlabel : "", p->ylabel ? p->ylabel : "");
    if (p->vmark > 0.0 && shown(p->vmark, p->logx)) {
        double x = svg_px(&F, p->vmark);
        fprintf(fp, "<line x1=\"%.2f\" y1=\"%g\" x2=\"%.2f\" y2=\"%g\" stroke=\"#b22\" stroke-width=\"1.5\" "
                "stroke-dasharray=\"6 4\"/>\n<text x=\"%.2f\" y=\"%g\" fill=\"#b22\" font-size=\"11\" "
                "text-anchor=\"end\">", x, F.y0, x, F.y1, x - 4, F.y1 - 8);
        svg_xml_text(fp, p->vmark_label ? p->vmark_label : "");
        fprintf(fp, "</text>\n");
    }
    fprintf(fp, "<g clip-path=\"url(#area%d)\">\n", clip_id);
    for (int k = 0; k < p->ns; ++k) {
        const svg_series *s = &p->s[k];
        if (!(s->dash && !strcmp(s->dash, "none"))) {
            fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.6\"%s%s%s points=\"", s->color,
                    s->dash ? " stroke-dasharray=\"" : "", s->dash ? s->dash : "", s->dash ? "\"" : "");
            for (int i = 0; i < s->n; ++i)
                if (shown(s->x[i], p->logx) && shown(s->y[i], p->logy))
                    fprintf(fp, "%.2f,%.2f ", svg_px(&F, s->x[i]), svg_py(&F, s->y[i]));
            fprintf(fp, "\"/>\n");
        }
    }
    fprintf(fp, "</g>\n");
    /* markers and point labels are not clipped: the range holds them */
    for (int k = 0; k < p->ns; ++k) {
        const svg_series *s = &p->s[k];
        for (int i = 0; i < s->n; ++i) {
            if (!shown(s->x[i], p->logx) || !shown(s->y[i], p->logy)) continue;
            double x = svg_px(&F, s->x[i]), y = svg_py(&F, s->y[i]);
            marker(fp, s->marker, x, y, s->color);
            if (s->point_label && s->point_label[i]) {
                /* to the left of the point where the label would leave the frame */
                const int left = x + 5.4 * (double)strlen(s->point_label[i]) + 5 > F.x1;
                fprintf(fp, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"9\" fill=\"%s\"%s>", left ? x - 5 : x + 5,
                        y - 5, s->color, left ? " text-anchor=\"end\"" : "");
                svg_xml_text(fp, s->point_label[i]);
                fprintf(fp, "</text>\n");
            }
        }
    }
    /* legend in the upper right corner */
    double lw = 0.0;
    for (int k = 0; k < p->ns; ++k) lw = fmax(lw, 6.4 * (double)strlen(p->s[k].label ? p->s[k].label : ""));
    lw += 44.0;
    const double lh = 18.0 * p->ns + 8;
    /* the corner whose box covers the fewest points and labels (upper right first) */
    double lx = F.x1 - lw - 8, ly = F.y0 + 8;
    int best = -1;
    for (int corner = 0; corner < 4; ++corner) {
        double cx = corner % 2 ? F.x0 + 8 : F.x1 - lw - 8, cy = corner < 2 ? F.y0 + 8 : F.y1 - lh - 8;
        int cover = 0;
        for (int k = 0; k < p->ns; ++k)
            for (int i = 0; i < p->s[k].n; ++i) {
                if (!shown(p->s[k].x[i], p->logx) || !shown(p->s[k].y[i], p->logy)) continue;
                double x = svg_px(&F, p->s[k].x[i]), y = svg_py(&F, p->s[k].y[i]);
                double reach = p->s[k].point_label ? 60.0 : 6.0;   /* a label runs to the right */
                if (x + reach > cx && x - 6 < cx + lw && y + 6 > cy && y - 14 < cy + lh) cover++;
            }
        if (best < 0 || cover < best) { best = cover; lx = cx; ly = cy; }
    }
    fprintf(fp, "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999\"/>\n",
            lx, ly, lw, lh);
    for (int k = 0; k < p->ns; ++k) {
        const svg_series *s = &p->s[k];
        double yy = ly + 17 + 18.0 * k;
        if (!(s->dash && !strcmp(s->dash, "none")))
            fprintf(fp, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-width=\"1.6\"%s%s%s/>\n", lx + 6,
                    yy - 4, lx + 30, yy - 4, s->color, s->dash ? " stroke-dasharray=\"" : "", s->dash ? s->dash : "",
                    s->dash ? "\"" : "");
        marker(fp, s->marker, lx + 18, yy - 4, s->color);
        fprintf(fp, "<text x=\"%g\" y=\"%g\">", lx + 36, yy);
        svg_xml_text(fp, s->label ? s->label : "");
        fprintf(fp, "</text>\n");
    }
    fprintf(fp, "</svg>\n");
}
