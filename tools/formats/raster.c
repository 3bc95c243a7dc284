/*
 * The raster of the pictures: canvas, font, text, lines, axes, colour bar,
 * legend (raster.h).
 *
 * The font is this project's own: glyphs of 5 x 9 dots drawn for these
 * pictures, capitals and digits on rows 0-6 (the baseline under row 6),
 * lower case with an x-height of 5 rows, descenders (g j p q y , ;) on rows
 * 7 and 8. A row is a byte, bit 4 the left column. Characters advance 6
 * dots, lines 11.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "png.h"
#include "raster.h"

const uint8_t RS_BLACK[3] = { 0, 0, 0 }, RS_WHITE[3] = { 255, 255, 255 }, RS_PAPER[3] = { 250, 250, 247 },
              RS_INK[3] = { 25, 25, 30 }, RS_GRID[3] = { 120, 120, 125 };

static const uint8_t FONT[95][RS_GLYPH_H] = {
    { 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00 }, /*   */
    { 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04, 0x00, 0x00 }, /* ! */
    { 0x0a, 0x0a, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00 }, /* " */
    { 0x0a, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x0a, 0x00, 0x00 }, /* # */
    { 0x04, 0x0f, 0x14, 0x0e, 0x05, 0x1e, 0x04, 0x00, 0x00 }, /* $ */
    { 0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03, 0x00, 0x00 }, /* % */
    { 0x0c, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0d, 0x00, 0x00 }, /* & */
    { 0x04, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00 }, /* ' */
    { 0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02, 0x00, 0x00 }, /* ( */
    { 0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08, 0x00, 0x00 }, /* ) */
    { 0x00, 0x04, 0x15, 0x0e, 0x15, 0x04, 0x00, 0x00, 0x00 }, /* asterisk */
    { 0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00, 0x00, 0x00 }, /* + */
    { 0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x04, 0x08 }, /* , */
    { 0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00, 0x00 }, /* - */
    { 0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c, 0x00, 0x00 }, /* . */
    { 0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00, 0x00, 0x00 }, /* slash */
    { 0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e, 0x00, 0x00 }, /* 0 */
    { 0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00 }, /* 1 */
    { 0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00 }, /* 2 */
    { 0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e, 0x00, 0x00 }, /* 3 */
    { 0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02, 0x00, 0x00 }, /* 4 */
    { 0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e, 0x00, 0x00 }, /* 5 */
    { 0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e, 0x00, 0x00 }, /* 6 */
    { 0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08, 0x00, 0x00 }, /* 7 */
    { 0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e, 0x00, 0x00 }, /* 8 */
    { 0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c, 0x00, 0x00 }, /* 9 */
    { 0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00, 0x00, 0x00 }, /* : */
    { 0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x04, 0x08, 0x00 }, /* ; */
    { 0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02, 0x00, 0x00 }, /* < */
    { 0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00, 0x00, 0x00 }, /* = */
    { 0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08, 0x00, 0x00 }, /* > */
    { 0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04, 0x00, 0x00 }, /* ? */
    { 0x0e, 0x11, 0x17, 0x15, 0x17, 0x10, 0x0f, 0x00, 0x00 }, /* @ */
    { 0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00 }, /* A */
    { 0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e, 0x00, 0x00 }, /* B */
    { 0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00 }, /* C */
    { 0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c, 0x00, 0x00 }, /* D */
    { 0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f, 0x00, 0x00 }, /* E */
    { 0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00 }, /* F */
    { 0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f, 0x00, 0x00 }, /* G */
    { 0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11, 0x00, 0x00 }, /* H */
    { 0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00 }, /* I */
    { 0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c, 0x00, 0x00 }, /* J */
    { 0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11, 0x00, 0x00 }, /* K */
    { 0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f, 0x00, 0x00 }, /* L */
    { 0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11, 0x00, 0x00 }, /* M */
    { 0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x00, 0x00 }, /* N */
    { 0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00 }, /* O */
    { 0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10, 0x00, 0x00 }, /* P */
    { 0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d, 0x00, 0x00 }, /* Q */
    { 0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11, 0x00, 0x00 }, /* R */
    { 0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e, 0x00, 0x00 }, /* S */
    { 0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00 }, /* T */
    { 0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00 }, /* U */
    { 0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00 }, /* V */
    { 0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a, 0x00, 0x00 }, /* W */
    { 0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11, 0x00, 0x00 }, /* X */
    { 0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04, 0x00, 0x00 }, /* Y */
    { 0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f, 0x00, 0x00 }, /* Z */
    { 0x0e, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0e, 0x00, 0x00 }, /* [ */
    { 0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00, 0x00, 0x00 }, /* backslash */
    { 0x0e, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0e, 0x00, 0x00 }, /* ] */
    { 0x04, 0x0a, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00 }, /* ^ */
    { 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f, 0x00 }, /* _ */
    { 0x08, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00 }, /* ` */
    { 0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f, 0x00, 0x00 }, /* a */
    { 0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e, 0x00, 0x00 }, /* b */
    { 0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e, 0x00, 0x00 }, /* c */
    { 0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f, 0x00, 0x00 }, /* d */
    { 0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e, 0x00, 0x00 }, /* e */
    { 0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08, 0x00, 0x00 }, /* f */
    { 0x00, 0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x11, 0x0e }, /* g */
    { 0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00 }, /* h */
    { 0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00 }, /* i */
    { 0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c }, /* j */
    { 0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12, 0x00, 0x00 }, /* k */
    { 0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e, 0x00, 0x00 }, /* l */
    { 0x00, 0x00, 0x1a, 0x15, 0x15, 0x15, 0x15, 0x00, 0x00 }, /* m */
    { 0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00, 0x00 }, /* n */
    { 0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e, 0x00, 0x00 }, /* o */
    { 0x00, 0x00, 0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10 }, /* p */
    { 0x00, 0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x01, 0x01 }, /* q */
    { 0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10, 0x00, 0x00 }, /* r */
    { 0x00, 0x00, 0x0f, 0x10, 0x0e, 0x01, 0x1e, 0x00, 0x00 }, /* s */
    { 0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06, 0x00, 0x00 }, /* t */
    { 0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d, 0x00, 0x00 }, /* u */
    { 0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04, 0x00, 0x00 }, /* v */
    { 0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a, 0x00, 0x00 }, /* w */
    { 0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x00, 0x00 }, /* x */
    { 0x00, 0x00, 0x11, 0x11, 0x11, 0x0f, 0x01, 0x11, 0x0e }, /* y */
    { 0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f, 0x00, 0x00 }, /* z */
    { 0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02, 0x00, 0x00 }, /* { */
    { 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00 }, /* | */
    { 0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08, 0x00, 0x00 }, /* } */
    { 0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00, 0x00, 0x00 }, /* ~ */
};

const uint8_t *rs_glyph(int ch) { return ch >= 32 && ch <= 126 ? FONT[ch - 32] : NULL; }

int rs_init(rs_canvas *c, int w, int h, const uint8_t bg[3], char *err, size_t errlen)
{
    memset(c, 0, sizeof *c);
    if (w < 1 || h < 1 || w > 20000 || h > 20000) {
        snprintf(err, errlen, "picture of %d x %d pixels: accepted 1 .. 20000 a side", w, h);
        return -1;
    }
    c->pix = malloc((size_t)w * h * 3);
    if (!c->pix) { snprintf(err, errlen, "out of memory for a picture of %d x %d pixels", w, h); return -1; }
    c->w = w;
    c->h = h;
    for (size_t k = 0; k < (size_t)w * h; ++k) memcpy(c->pix + 3 * k, bg, 3);
    return 0;
}

int rs_title_width(const char *title, const char *sub)
{
    const int a = rs_text_width(title, 2), b = sub ? rs_text_width(sub, 1) : 0;
    return 16 + (a > b ? a : b);
}

int rs_init_titled(rs_canvas *c, int w, int h, const char *title, const char *sub, char *err, size_t errlen)
{
    const int tw = rs_title_width(title, sub);
    if (rs_init(c, w < tw ? tw : w, h, RS_PAPER, err, errlen)) return -1;
    rs_title(c, title, sub);
    return 0;
}

int rs_title_height(const char *sub) { return 30 + (sub ? rs_text_lines(sub) * RS_LINE : 0) + 4; }

int rs_title(rs_canvas *c, const char *title, const char *sub)
{
    rs_text(c, 8, 6, title, 2, RS_INK);
    if (sub) rs_text(c, 8, 30, sub, 1, RS_INK);
    rs_meta(c, "Title", "%s", title);
    return rs_title_height(sub);
}

void rs_free(rs_canvas *c)
{
    free(c->pix);
    c->pix = NULL;
}

void rs_px(rs_canvas *c, int x, int y, const uint8_t rgb[3])
{
    if (x < 0 || y < 0 || x >= c->w || y >= c->h) return;
    memcpy(c->pix + ((size_t)y * c->w + x) * 3, rgb, 3);
}

void rs_fill(rs_canvas *c, int x, int y, int w, int h, const uint8_t rgb[3])
{
    int x0 = x < 0 ? 0 : x, y0 = y < 0 ? 0 : y, x1 = x + w > c->w ? c->w : x + w, y1 = y + h > c->h ? c->h : y + h;
    for (int j = y0; j < y1; ++j)
        for (int i = x0; i < x1; ++i) memcpy(c->pix + ((size_t)j * c->w + i) * 3, rgb, 3);
}

void rs_box(rs_canvas *c, int x, int y, int w, int h, const uint8_t rgb[3])
{
    rs_fill(c, x, y, w, 1, rgb);
    rs_fill(c, x, y + h - 1, w, 1, rgb);
    rs_fill(c, x, y, 1, h, rgb);
    rs_fill(c, x + w - 1, y, 1, h, rgb);
}

void rs_line(rs_canvas *c, int x0, int y0, int x1, int y1, const uint8_t rgb[3])
{
    const int dx = abs(x1 - x0), dy = -abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int e = dx + dy;
    for (;;) {
        rs_px(c, x0, y0, rgb);
        if (x0 == x1 && y0 == y1) break;
        const int e2 = 2 * e;
        if (e2 >= dy) { e += dy; x0 += sx; }
        if (e2 <= dx) { e += dx; y0 += sy; }
    }
}

void rs_arrow(rs_canvas *c, double x0, double y0, double x1, double y1, double head, const uint8_t rgb[3])
{
    const double len = hypot(x1 - x0, y1 - y0), ang = atan2(y1 - y0, x1 - x0);
    const int steps = (int)(2 * len) + 1;
    for (int t = 0; t <= steps; ++t)
        rs_fill(c, (int)lround(x0 + (x1 - x0) * t / steps), (int)lround(y0 + (y1 - y0) * t / steps), 2, 2, rgb);
    for (int side = -1; side <= 1; side += 2) {
        const double ha = ang + 3.14159265358979 + side * 0.5;
        rs_line(c, (int)lround(x1), (int)lround(y1), (int)lround(x1 + head * cos(ha)), (int)lround(y1 + head * sin(ha)), rgb);
    }
}

int rs_text_width(const char *s, int scale)
{
    int best = 0, n = 0;
    for (;; ++s) {
        if (*s == '\n' || *s == '\0') {
            const int w = n ? (n * RS_ADVANCE - 1) * scale : 0;
            if (w > best) best = w;
            n = 0;
            if (!*s) break;
        } else ++n;
    }
    return best;
}

int rs_text_lines(const char *s)
{
    int n = 1;
    for (; *s; ++s) n += *s == '\n';
    return n;
}

/* glyph dot (gx, gy) of character k of s: set or not */
static int dot_of(int ch, int gx, int gy)
{
    const uint8_t *g = rs_glyph(ch);
    if (!g) g = rs_glyph('?');
    return gx < RS_GLYPH_W && (g[gy] >> (RS_GLYPH_W - 1 - gx) & 1);
}

int rs_text(rs_canvas *c, int x, int y, const char *s, int scale, const uint8_t rgb[3])
{
    for (int k = 0, col = 0, line = 0; s[k]; ++k, ++col) {
        if (s[k] == '\n') { col = -1; ++line; continue; }
        for (int gy = 0; gy < RS_GLYPH_H; ++gy)
            for (int gx = 0; gx < RS_GLYPH_W; ++gx)
                if (dot_of((unsigned char)s[k], gx, gy))
                    rs_fill(c, x + (col * RS_ADVANCE + gx) * scale, y + (line * RS_LINE + gy) * scale, scale, scale,
                            rgb);
    }
    return rs_text_width(s, scale);
}

void rs_text_up(rs_canvas *c, int x, int y, const char *s, int scale, const uint8_t rgb[3])
{
    const int L = rs_text_width(s, scale);
    for (int k = 0; s[k]; ++k)
        for (int gy = 0; gy < RS_GLYPH_H; ++gy)
            for (int gx = 0; gx < RS_GLYPH_W; ++gx)
                if (dot_of((unsigned char)s[k], gx, gy)) {
                    const int u = (k * RS_ADVANCE + gx) * scale, v = gy * scale;
                    rs_fill(c, x + v, y + L - u - scale, scale, scale, rgb);
                }
}

void rs_text_at(rs_canvas *c, int x, int y, int align, const char *s, int scale, const uint8_t rgb[3])
{
    const int w = rs_text_width(s, scale);
    rs_text(c, align < 0 ? x : align == 0 ? x - w / 2 : x - w, y, s, scale, rgb);
}

int rs_ticks(double lo, double hi, int max_ticks, double *v, int cap)
{
    if (!(hi > lo) || max_ticks < 1 || !isfinite(lo) || !isfinite(hi)) return 0;
    static const double mult[3] = { 1.0, 2.0, 5.0 };
    double step = 0.0;
    const double p = pow(10.0, floor(log10((hi - lo) / max_ticks)));
    for (int e = 0; e < 3 && step == 0.0; ++e)
        for (int m = 0; m < 3; ++m) {
            const double s = mult[m] * p * pow(10.0, e);
            if (floor(hi / s + 1e-9) - ceil(lo / s - 1e-9) + 1 <= max_ticks) { step = s; break; }
        }
    if (step == 0.0) return 0;
    int n = 0;
    for (double k = ceil(lo / step - 1e-9); k <= floor(hi / step + 1e-9) && n < cap; ++k) {
        double t = k * step;
        if (fabs(t) < 1e-12 * step) t = 0.0;
        v[n++] = t;
    }
    return n;
}

/* a tick value with as many decimals as its step needs */
static void tick_label(double v, double step, char *out, size_t n)
{
    int dec = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (dec > 6) dec = 6;
    snprintf(out, n, "%.*f", dec, v);
    if (!strcmp(out, "-0")) snprintf(out, n, "0");
}

void rs_axes(rs_canvas *c, int x, int y, int w, int h, double x0, double x1, double y0, double y1, int flags,
             const char *xname, const char *yname)
{
    rs_box(c, x - 1, y - 1, w + 2, h + 2, RS_INK);
    double v[32];
    char lab[32];
    int n = rs_ticks(x0, x1, w / 30 > 1 ? w / 30 : 2, v, 32);
    for (int k = 0; k < n; ++k) {
        int px = x + (int)lround((v[k] - x0) / (x1 - x0) * w);
        if (px > x + w - 1) px = x + w - 1;
        rs_fill(c, px, y + h + 1, 1, 4, RS_INK);
        if (flags & RS_AX_BOTTOM) {
            tick_label(v[k], n > 1 ? v[1] - v[0] : 1.0, lab, sizeof lab);
            rs_text_at(c, px, y + h + 7, 0, lab, 1, RS_INK);
        }
    }
    if ((flags & RS_AX_NAMES) && xname) rs_text_at(c, x + w / 2, y + h + 19, 0, xname, 1, RS_INK);
    n = rs_ticks(y0, y1, h / 25 > 1 ? h / 25 : 2, v, 32);
    for (int k = 0; k < n; ++k) {
        int py = y + h - 1 - (int)lround((v[k] - y0) / (y1 - y0) * h);
        if (py < y) py = y;
        rs_fill(c, x - 5, py, 4, 1, RS_INK);
        if (flags & RS_AX_LEFT) {
            tick_label(v[k], n > 1 ? v[1] - v[0] : 1.0, lab, sizeof lab);
            rs_text_at(c, x - 8, py - 3, 1, lab, 1, RS_INK);
        }
    }
    if ((flags & RS_AX_NAMES) && yname) {
        const int L = rs_text_width(yname, 1);
        rs_text_up(c, x - RS_AX_MARGIN_LEFT + 2, y + h / 2 - L / 2, yname, 1, RS_INK);
    }
}

int rs_colorbar(rs_canvas *c, int x, int y, int w, int h, double lo, double hi, rs_map map, const void *ctx,
                const char *name)
{
    for (int r = 0; r < h; ++r) {
        uint8_t rgb[3];
        map(h > 1 ? 1.0 - (double)r / (h - 1) : 1.0, ctx, rgb);
        rs_fill(c, x, y + r, w, 1, rgb);
    }
    rs_box(c, x - 1, y - 1, w + 2, h + 2, RS_INK);
    int wl = 0;
    for (int k = 0; k <= 4; ++k) {
        const double t = k / 4.0;
        const int py = y + (int)lround((1.0 - t) * (h - 1));
        char lab[32];
        snprintf(lab, sizeof lab, "%.3g", lo + t * (hi - lo));
        rs_fill(c, x + w + 1, py, 3, 1, RS_INK);
        const int tw = rs_text(c, x + w + 6, py - 3, lab, 1, RS_INK);
        if (tw > wl) wl = tw;
    }
    if (name) rs_text(c, x - 1, y - 14, name, 1, RS_INK);
    return w + 6 + wl;
}

int rs_legend(rs_canvas *c, int x, int y, int n, const uint8_t (*colour)[3], const char *const *name)
{
    for (int k = 0; k < n; ++k) {
        rs_fill(c, x, y + 14 * k, 10, 10, colour[k]);
        rs_box(c, x, y + 14 * k, 10, 10, RS_INK);
        rs_text(c, x + 15, y + 14 * k + 1, name[k], 1, RS_INK);
    }
    return 14 * n;
}

void rs_meta(rs_canvas *c, const char *key, const char *fmt, ...)
{
    if (c->nmeta >= RS_META) return;
    snprintf(c->meta_key[c->nmeta], sizeof c->meta_key[0], "%s", key);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->meta_val[c->nmeta], sizeof c->meta_val[0], fmt, ap);
    va_end(ap);
    c->nmeta++;
}

int rs_write_png(const rs_canvas *c, const char *path, char *err, size_t errlen)
{
    const char *k[RS_META], *v[RS_META];
    for (int q = 0; q < c->nmeta; ++q) { k[q] = c->meta_key[q]; v[q] = c->meta_val[q]; }
    return png_write_text(path, c->pix, c->w, c->h, 3, c->nmeta, k, v, err, errlen);
}

void rs_map_grey(double t, const void *ctx, uint8_t rgb[3])
{
    (void)ctx;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    rgb[0] = rgb[1] = rgb[2] = (uint8_t)lround(255.0 * t);
}
