/* SVG plots written by the tools' own code: a frame with log or linear axes
 * (decade ticks, 1-2-5 linear ticks, grid) and series of points and lines.
 * Used by granflow fit (compaction against log t) and granflow report
 * (errors against run time, stability limits against stiffness). */
#ifndef GF_TOOLS_SVGPLOT_H
#define GF_TOOLS_SVGPLOT_H
#include <stdio.h>

/* Text for an SVG or HTML element: & < > " escaped, control characters dropped. */
void svg_xml_text(FILE *fp, const char *s);

/* A tick step of about span / 6 from 1, 2, 5 x 10^k. */
double svg_nice_step(double span);

/* The plot area in pixels and the data range each axis shows; a log axis
 * shows the decades [a0, a1] (log10 of the data), a linear one [a0, a1]. */
typedef struct svg_frame {
    double x0, x1, y0, y1;   /* pixel box (y0 at the top) */
    double a0, a1, b0, b1;   /* x range, y range */
    int logx, logy;
} svg_frame;

double svg_px(const svg_frame *F, double x);
double svg_py(const svg_frame *F, double y);

/* Grid, ticks, tick labels, the frame's box and the axis labels. */
void svg_axes(FILE *fp, const svg_frame *F, const char *xlabel, const char *ylabel);

/* One series: points joined by a line (dash NULL: solid; "none": points only),
 * optional labels beside the points. Points a log axis cannot show (<= 0, or
 * not finite) are left out. */
typedef struct svg_series {
    const char *label, *color, *dash;
    const double *x, *y;
    const char *const *point_label;   /* may be NULL */
    int n;
    int marker;                       /* 0 circle, 1 square, 2 triangle, -1 none */
} svg_series;

/* A whole plot: title, axes from the series' range (decades rounded out on
 * log axes), the series, an optional vertical mark at x = vmark (0: none)
 * with its label, and a legend. Writes a complete <svg> element. */
typedef struct svg_plot {
    const char *title, *xlabel, *ylabel, *vmark_label;
    double width, height, vmark;
    int logx, logy;
    const svg_series *s;
    int ns;
} svg_plot;

void svg_plot_write(FILE *fp, const svg_plot *p);
#endif
