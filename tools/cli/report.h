/* granflow report: accuracy against run time, stage by stage. The cases
 * (report_cases.c) fill rows and figures; cmd_report.c prints the table and
 * writes report.csv, the SVG files and report.html. */
#ifndef GF_TOOLS_REPORT_H
#define GF_TOOLS_REPORT_H
#include <stddef.h>
#include <stdio.h>
#include "svgplot.h"

/* One measured case: an error and the wall seconds it took. */
typedef struct report_row {
    char stage[16];      /* particles, fields, hydro, mixing, online, stability */
    char kase[64];       /* what was measured */
    char param[48];      /* the setting varied, as text ("dt=tc/50") */
    double value;        /* the setting as a number */
    double error;        /* against the case's reference (relative unless the case says) */
    double seconds;      /* wall time of the case */
} report_row;

/* One figure: a plot, its file name and the paragraph shown under it. */
typedef struct report_fig {
    char name[48];       /* file stem: NAME.svg */
    char *svg;           /* the <svg> element (malloc'd) */
    char *text;          /* HTML paragraph (malloc'd) */
} report_fig;

typedef struct report {
    int quick, threads;
    const char *scenes;  /* folder of the scene files */
    report_row *rows;
    int nrows, caprows;
    report_fig figs[16];
    int nfigs;
    char notes[8][600];  /* a line per stage for the page's summary */
    int nnotes;
    double stage_s[8];   /* wall time of each stage */
} report;

/* Adds a row; 0, or -1 when out of memory. */
int report_add(report *r, const char *stage, const char *kase, const char *param, double value, double error,
               double seconds);
/* Renders the plot into a new figure with its paragraph (printf-style). */
void report_figure(report *r, const char *name, const svg_plot *p, const char *fmt, ...);
/* A line for the page's summary (printf-style). */
void report_note(report *r, const char *fmt, ...);

/* The stages; each returns 0, or -1 with err. */
int report_particles(report *r, char *err, size_t errlen);
int report_fields_mixing(report *r, char *err, size_t errlen);   /* fields, mixing and hydro against particles */
int report_hydro(report *r, char *err, size_t errlen);
int report_online(report *r, char *err, size_t errlen);
int report_stability(report *r, char *err, size_t errlen);
#endif
