/* A small RGB raster for the pictures the tool writes: a canvas, a bitmap
 * font of its own (5 x 9 cells, printable ASCII), text, lines and boxes, an
 * axis frame with tick labels around an image area, a vertical colour bar
 * with labelled values and a legend of colour swatches. PNG through png.c,
 * with the layout of the picture in tEXt chunks (so tests and scripts find
 * the data area without knowing the margins). */
#ifndef GF_TOOLS_RASTER_H
#define GF_TOOLS_RASTER_H
#include <stddef.h>
#include <stdint.h>

enum {
    RS_GLYPH_W = 5, RS_GLYPH_H = 9,   /* a glyph's cell; rows 7 and 8 hold descenders */
    RS_ADVANCE = 6, RS_LINE = 11,     /* pixels from one character, one text line to the next (scale 1) */
    RS_META = 8                       /* tEXt entries a canvas can carry */
};

typedef struct rs_canvas {
    uint8_t *pix;                    /* RGB, rows top to bottom */
    int w, h;
    int nmeta;
    char meta_key[RS_META][32];
    char meta_val[RS_META][256];
} rs_canvas;

/* a colour map: t in [0, 1] to RGB */
typedef void (*rs_map)(double t, const void *ctx, uint8_t rgb[3]);

extern const uint8_t RS_BLACK[3], RS_WHITE[3], RS_PAPER[3], RS_INK[3], RS_GRID[3];

/* 0, or -1 (out of memory, bad size) with a message in err */
int rs_init(rs_canvas *c, int w, int h, const uint8_t bg[3], char *err, size_t errlen);
void rs_free(rs_canvas *c);

/* A title (scale 2) and, when sub is not NULL, lines under it (scale 1) at
 * the top left; also the PNG's Title entry. Returns the height taken, the
 * same as rs_title_height; rs_title_width: the width they need. */
int rs_title(rs_canvas *c, const char *title, const char *sub);
int rs_title_height(const char *sub);
int rs_title_width(const char *title, const char *sub);
/* A picture on paper of w x h pixels, widened to its title's width, with
 * the title drawn: 0, or -1 with a message in err (see rs_init). */
int rs_init_titled(rs_canvas *c, int w, int h, const char *title, const char *sub, char *err, size_t errlen);

/* the 9 rows of a printable ASCII glyph (bit 4 the left column); NULL otherwise */
const uint8_t *rs_glyph(int ch);

void rs_px(rs_canvas *c, int x, int y, const uint8_t rgb[3]);
void rs_fill(rs_canvas *c, int x, int y, int w, int h, const uint8_t rgb[3]);
void rs_box(rs_canvas *c, int x, int y, int w, int h, const uint8_t rgb[3]);   /* a one-pixel outline */
void rs_line(rs_canvas *c, int x0, int y0, int x1, int y1, const uint8_t rgb[3]);
/* a line of width 2 ending in an arrow head of length head pixels */
void rs_arrow(rs_canvas *c, double x0, double y0, double x1, double y1, double head, const uint8_t rgb[3]);

/* text with its top left corner at (x, y), glyphs scale x scale pixels a
 * dot; returns the width drawn. Characters outside printable ASCII are drawn
 * as '?'. */
int rs_text(rs_canvas *c, int x, int y, const char *s, int scale, const uint8_t rgb[3]);
int rs_text_width(const char *s, int scale);   /* the widest line ('\n' starts a line) */
int rs_text_lines(const char *s);
/* text turned a quarter turn anticlockwise (reads bottom to top), its
 * bounding box's top left at (x, y) */
void rs_text_up(rs_canvas *c, int x, int y, const char *s, int scale, const uint8_t rgb[3]);
/* anchored: align -1 left at x, 0 centred on x, 1 right at x */
void rs_text_at(rs_canvas *c, int x, int y, int align, const char *s, int scale, const uint8_t rgb[3]);

/* Tick values for [lo, hi]: at most max_ticks multiples of 1, 2 or 5 x 10^k
 * inside the range; returns how many (into v). */
int rs_ticks(double lo, double hi, int max_ticks, double *v, int cap);

/* The frame around the image area at (x, y), w x h pixels, that shows data
 * x from x0 (left) to x1 and y from y0 (bottom) to y1 (top): outline, tick
 * marks outside the frame on the left and bottom sides, tick labels on the left side when
 * RS_AX_LEFT and under the bottom when RS_AX_BOTTOM, axis names (xname under
 * the bottom labels, yname turned up left of the left labels) when given. */
enum { RS_AX_LEFT = 1, RS_AX_BOTTOM = 2, RS_AX_NAMES = 4 };
void rs_axes(rs_canvas *c, int x, int y, int w, int h, double x0, double x1, double y0, double y1, int flags,
             const char *xname, const char *yname);
/* pixels the labels of rs_axes take left of and under the frame */
enum { RS_AX_MARGIN_LEFT = 50, RS_AX_MARGIN_BOTTOM = 30 };

/* A vertical colour bar at (x, y), w x h pixels: map(1) at the top (hi),
 * map(0) at the bottom (lo), an outline, ticks and values (%.3g) at five
 * evenly spaced levels right of it, name above it. Returns the width taken
 * with its labels. */
int rs_colorbar(rs_canvas *c, int x, int y, int w, int h, double lo, double hi, rs_map map, const void *ctx,
                const char *name);

/* A legend: a swatch and a name a line, from (x, y) down. Returns the height
 * taken. */
int rs_legend(rs_canvas *c, int x, int y, int n, const uint8_t (*colour)[3], const char *const *name);

/* a key/value tEXt entry for the PNG (keys: PNG's Latin-1 keywords) */
void rs_meta(rs_canvas *c, const char *key, const char *fmt, ...);

/* PNG with the tEXt entries; 0, or -1 with err */
int rs_write_png(const rs_canvas *c, const char *path, char *err, size_t errlen);

/* grey ramp black (0) to white (1), the montages' map */
void rs_map_grey(double t, const void *ctx, uint8_t rgb[3]);
#endif
