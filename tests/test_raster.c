/* The pictures' raster (tools/raster.[ch]): the font, text, ticks, the axis
 * frame, the colour bar and the legend, drawn into canvases and read back
 * pixel by pixel. */
#include <check.h>
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "raster.h"

static int dots(const uint8_t *g)
{
    int n = 0;
    for (int r = 0; r < RS_GLYPH_H; ++r)
        for (int b = 0; b < 8; ++b) n += g[r] >> b & 1;
    return n;
}

static int same(const uint8_t *p, const uint8_t rgb[3]) { return p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2]; }
static const uint8_t *at(const rs_canvas *c, int x, int y) { return c->pix + ((size_t)y * c->w + x) * 3; }

/* pixels of colour rgb in the box */
static int count(const rs_canvas *c, int x, int y, int w, int h, const uint8_t rgb[3])
{
    int n = 0;
    for (int j = y; j < y + h; ++j)
        for (int i = x; i < x + w; ++i)
            if (i >= 0 && j >= 0 && i < c->w && j < c->h) n += same(at(c, i, j), rgb);
    return n;
}

START_TEST(test_font_glyphs)
{
    /* every printable glyph but the space has dots, none outside its 5
     * columns, and no two are alike */
    ck_assert_ptr_null(rs_glyph(31));
    ck_assert_ptr_null(rs_glyph(127));
    ck_assert_int_eq(dots(rs_glyph(' ')), 0);
    for (int a = 33; a <= 126; ++a) {
        const uint8_t *g = rs_glyph(a);
        ck_assert_ptr_nonnull(g);
        ck_assert_msg(dots(g) > 0, "glyph '%c' is empty", a);
        for (int r = 0; r < RS_GLYPH_H; ++r) ck_assert_msg(g[r] < 1u << RS_GLYPH_W, "glyph '%c' wider than 5", a);
        for (int b = 32; b < a; ++b)
            ck_assert_msg(memcmp(g, rs_glyph(b), RS_GLYPH_H) != 0, "glyphs '%c' and '%c' are alike", a, b);
    }
    /* capitals and digits sit on rows 0-6; only descenders reach rows 7-8 */
    for (const char *s = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789acehkmnorsuvwxz"; *s; ++s)
        ck_assert_msg(rs_glyph(*s)[7] == 0 && rs_glyph(*s)[8] == 0, "'%c' below the baseline", *s);
    for (const char *s = "gjpqy"; *s; ++s) ck_assert_msg(rs_glyph(*s)[8] != 0, "'%c' has no descender", *s);
}
END_TEST

START_TEST(test_text_draws_its_glyphs)
{
    char err[200];
    rs_canvas c;
    ck_assert_int_eq(rs_init(&c, 700, 60, RS_WHITE, err, sizeof err), 0);
    char all[96];
    for (int k = 0; k < 95; ++k) all[k] = (char)(32 + k);
    all[95] = '\0';
    int want = 0;
    for (int k = 0; k < 95; ++k) want += dots(rs_glyph(32 + k));
    /* scale 1: one pixel a dot; the width is 6 a character less the last gap */
    ck_assert_int_eq(rs_text(&c, 2, 2, all, 1, RS_BLACK), 95 * RS_ADVANCE - 1);
    ck_assert_int_eq(count(&c, 0, 0, c.w, c.h, RS_BLACK), want);
    /* each character where it belongs: 'A' at column 33 */
    const uint8_t *g = rs_glyph('A');
    for (int r = 0; r < RS_GLYPH_H; ++r)
        for (int b = 0; b < RS_GLYPH_W; ++b)
            ck_assert_int_eq(same(at(&c, 2 + 33 * RS_ADVANCE + b, 2 + r), RS_BLACK), g[r] >> (RS_GLYPH_W - 1 - b) & 1);
    /* scale 2: four pixels a dot; two lines; turned up: the same dots */
    rs_fill(&c, 0, 0, c.w, c.h, RS_WHITE);
    rs_text(&c, 0, 0, "x [d]\ny", 2, RS_BLACK);
    ck_assert_int_eq(count(&c, 0, 0, c.w, c.h, RS_BLACK),
                     4 * (dots(rs_glyph('x')) + dots(rs_glyph('[')) + dots(rs_glyph('d')) + dots(rs_glyph(']')) +
                          dots(rs_glyph('y'))));
    ck_assert_int_eq(rs_text_width("x [d]\ny", 2), 2 * (5 * RS_ADVANCE - 1));
    ck_assert_int_eq(rs_text_lines("x [d]\ny"), 2);
    rs_fill(&c, 0, 0, c.w, c.h, RS_WHITE);
    rs_text_up(&c, 0, 0, "y [d]", 1, RS_BLACK);
    ck_assert_int_eq(count(&c, 0, 0, c.w, c.h, RS_BLACK), dots(rs_glyph('y')) + dots(rs_glyph('[')) +
                                                              dots(rs_glyph('d')) + dots(rs_glyph(']')));
    ck_assert_int_eq(count(&c, RS_GLYPH_H, 0, c.w - RS_GLYPH_H, c.h, RS_BLACK), 0);   /* within its 9 columns */
    rs_free(&c);
}
END_TEST

START_TEST(test_ticks)
{
    double v[16];
    ck_assert_int_eq(rs_ticks(0.0, 20.0, 3, v, 16), 3);
    ck_assert(v[0] == 0.0 && v[1] == 10.0 && v[2] == 20.0);
    int n = rs_ticks(-1.2, 22.3, 12, v, 16);
    ck_assert_int_eq(n, 12);
    ck_assert(v[0] == -0.0 || v[0] == 0.0);
    ck_assert(fabs(v[n - 1] - 22.0) < 1e-12);
    n = rs_ticks(0.42, 0.88, 5, v, 16);
    ck_assert(n >= 2 && n <= 5);
    for (int k = 0; k < n; ++k) ck_assert(v[k] >= 0.42 && v[k] <= 0.88);
    ck_assert_int_eq(rs_ticks(1.0, 1.0, 5, v, 16), 0);
}
END_TEST

static void ramp(double t, const void *ctx, uint8_t rgb[3])
{
    (void)ctx;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    rgb[0] = (uint8_t)lround(200 * t + 20); rgb[1] = 90; rgb[2] = (uint8_t)lround(220 - 200 * t);
}

START_TEST(test_colorbar_ends_and_labels)
{
    char err[200];
    rs_canvas c;
    ck_assert_int_eq(rs_init(&c, 200, 240, RS_WHITE, err, sizeof err), 0);
    const int x = 20, y = 30, w = 14, h = 180;
    const int wt = rs_colorbar(&c, x, y, w, h, -0.5, 0.5, ramp, NULL, "vx");
    uint8_t top[3], bottom[3];
    ramp(1.0, NULL, top);
    ramp(0.0, NULL, bottom);
    for (int i = x; i < x + w; ++i) {
        ck_assert_msg(same(at(&c, i, y), top), "the bar's top is not the map's top");
        ck_assert_msg(same(at(&c, i, y + h - 1), bottom), "the bar's bottom is not the map's bottom");
    }
    /* monotone between: red rises going up */
    for (int j = y + 1; j < y + h; ++j) ck_assert(at(&c, x + 3, j)[0] <= at(&c, x + 3, j - 1)[0]);
    /* the outline, the labels at the top, middle and bottom ticks, the name above */
    ck_assert_int_eq(count(&c, x - 1, y - 1, w + 2, 1, RS_INK), w + 2);
    ck_assert(wt > w + 6 + rs_text_width("-0.5", 1) - 1);
    ck_assert(count(&c, x + w + 6, y - 4, 40, 9, RS_INK) >= dots(rs_glyph('0')) + dots(rs_glyph('5')));
    ck_assert(count(&c, x + w + 6, y + h - 5, 40, 9, RS_INK) >= dots(rs_glyph('-')) + dots(rs_glyph('5')));
    ck_assert(count(&c, x + w + 6, y + h / 2 - 4, 40, 9, RS_INK) >= dots(rs_glyph('0')));
    ck_assert_int_eq(count(&c, x - 1, y - 14, 20, 12, RS_INK), dots(rs_glyph('v')) + dots(rs_glyph('x')));
    rs_free(&c);
}
END_TEST

START_TEST(test_axes_and_legend)
{
    char err[200];
    rs_canvas c;
    ck_assert_int_eq(rs_init(&c, 320, 260, RS_WHITE, err, sizeof err), 0);
    const int x = 60, y = 20, w = 200, h = 150;
    rs_fill(&c, x, y, w, h, RS_GRID);
    rs_axes(&c, x, y, w, h, 0.0, 20.0, 0.0, 15.0, RS_AX_LEFT | RS_AX_BOTTOM | RS_AX_NAMES, "x [d]", "y [d]");
    /* the image area untouched, the frame around it */
    ck_assert_int_eq(count(&c, x, y, w, h, RS_GRID), w * h);
    ck_assert_int_eq(count(&c, x - 1, y - 1, w + 2, 1, RS_INK), w + 2);
    ck_assert_int_eq(count(&c, x - 1, y + h, w + 2, 1, RS_INK), w + 2);
    /* tick marks under the frame at x = 0, 5, ..., 20 (max 6 ticks in 200 px) and labels under them */
    ck_assert(same(at(&c, x, y + h + 2), RS_INK));
    ck_assert(same(at(&c, x + w / 2, y + h + 2), RS_INK));
    ck_assert(same(at(&c, x + w - 1, y + h + 2), RS_INK));
    const int d0 = dots(rs_glyph('0')), d1 = dots(rs_glyph('1')), d2 = dots(rs_glyph('2')), d5 = dots(rs_glyph('5'));
    /* x labels 0 5 10 15 20 under them, every dot */
    ck_assert_int_eq(count(&c, x - 10, y + h + 6, w + 20, 10, RS_INK), 3 * d0 + 2 * d1 + 2 * d5 + d2);
    /* y labels 0 5 10 15 left of the frame and its ticks, every dot; the names */
    ck_assert_int_eq(count(&c, x - RS_AX_MARGIN_LEFT + 12, y - 5, RS_AX_MARGIN_LEFT - 19, h + 10, RS_INK),
                     2 * d0 + 2 * d1 + 2 * d5);
    ck_assert_int_eq(count(&c, x - RS_AX_MARGIN_LEFT + 2, y, RS_GLYPH_H, h, RS_INK),
                     dots(rs_glyph('y')) + dots(rs_glyph('[')) + dots(rs_glyph('d')) + dots(rs_glyph(']')));
    ck_assert(count(&c, x, y + h + 18, w, 10, RS_INK) >= dots(rs_glyph('x')) + dots(rs_glyph('d')));
    /* a legend: each swatch its colour, each name beside it */
    static const uint8_t sw[2][3] = { { 25, 55, 140 }, { 245, 175, 40 } };
    const char *const nm[2] = { "even", "odd" };
    ck_assert_int_eq(rs_legend(&c, 10, 220, 2, sw, nm), 28);
    ck_assert(same(at(&c, 15, 225), sw[0]) && same(at(&c, 15, 239), sw[1]));
    ck_assert_int_eq(count(&c, 25, 220, 60, 12, RS_INK),
                     dots(rs_glyph('e')) * 2 + dots(rs_glyph('v')) + dots(rs_glyph('n')));
    rs_free(&c);
}
END_TEST

static Suite *raster_suite(void)
{
    Suite *s = suite_create("outputs.raster");
    TCase *tc = tcase_create("raster");
    tcase_add_test(tc, test_font_glyphs);
    tcase_add_test(tc, test_text_draws_its_glyphs);
    tcase_add_test(tc, test_ticks);
    tcase_add_test(tc, test_colorbar_ends_and_labels);
    tcase_add_test(tc, test_axes_and_legend);
    suite_add_tcase(s, tc);
    return s;
}

CHECK_MAIN(raster_suite)
