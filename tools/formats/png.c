/*
 * PNG writer: signature, IHDR, one IDAT holding a zlib stream, IEND. The
 * deflate stream is one block with the fixed Huffman codes of RFC 1951 and
 * greedy LZ77 matches found through a hash of three bytes (a few candidates
 * each): the pictures are blocks of flat colour, which this shrinks about a
 * hundredfold. CRC-32 and Adler-32 as the PNG and zlib specifications define
 * them.
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "png.h"
#include "fileutil.h"

/* filled once, before any use, even when pictures are written from several
 * threads at a time (granflow envelope --threads) */
static uint32_t crc_table[256];
static pthread_once_t crc_once = PTHREAD_ONCE_INIT;

static void crc_init(void)
{
    for (uint32_t n = 0; n < 256; ++n) {
        uint32_t c = n;
        for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc(uint32_t c, const uint8_t *p, size_t n)
{
    c = ~c;
    for (size_t k = 0; k < n; ++k) c = crc_table[(c ^ p[k]) & 0xff] ^ (c >> 8);
    return ~c;
}

static void be32(uint8_t *p, uint32_t v) { p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v; }

static void chunk(FILE *fp, const char *type, const uint8_t *data, size_t n)
{
    uint8_t hdr[8];
    be32(hdr, (uint32_t)n);
    memcpy(hdr + 4, type, 4);
    fwrite(hdr, 1, 8, fp);
    if (n) fwrite(data, 1, n, fp);
    uint32_t c = crc(0, hdr + 4, 4);
    c = crc(c, data, n);
    uint8_t t[4];
    be32(t, c);
    fwrite(t, 1, 4, fp);
}

/* LSB-first bit writer into a buffer sized for the worst case */
typedef struct bits { uint8_t *p; size_t n; uint32_t acc; int fill; } bits;

static void put(bits *b, uint32_t v, int n)
{
    b->acc |= v << b->fill;
    b->fill += n;
    while (b->fill >= 8) { b->p[b->n++] = (uint8_t)b->acc; b->acc >>= 8; b->fill -= 8; }
}

/* a Huffman code of n bits, sent most significant bit first */
static void put_code(bits *b, uint32_t code, int n)
{
    uint32_t r = 0;
    for (int k = 0; k < n; ++k) r |= ((code >> k) & 1u) << (n - 1 - k);
    put(b, r, n);
}

static void put_lit(bits *b, int v)
{
    if (v < 144) put_code(b, 0x30u + (uint32_t)v, 8);
    else if (v < 256) put_code(b, 0x190u + (uint32_t)(v - 144), 9);
    else if (v < 280) put_code(b, (uint32_t)(v - 256), 7);
    else put_code(b, 0xc0u + (uint32_t)(v - 280), 8);
}

static const uint16_t LEN_BASE[29] = { 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83,
                                       99, 115, 131, 163, 195, 227, 258 };
static const uint8_t LEN_EXTRA[29] = { 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0 };
static const uint16_t DIST_BASE[30] = { 1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769,
                                        1025, 1537, 2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577 };
static const uint8_t DIST_EXTRA[30] = { 0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11,
                                        12, 12, 13, 13 };

static void put_match(bits *b, int len, int dist)
{
    int c = 28;
    while (LEN_BASE[c] > len) --c;
    put_lit(b, 257 + c);
    if (LEN_EXTRA[c]) put(b, (uint32_t)(len - LEN_BASE[c]), LEN_EXTRA[c]);
    int e = 29;
    while (DIST_BASE[e] > dist) --e;
    put_code(b, (uint32_t)e, 5);
    if (DIST_EXTRA[e]) put(b, (uint32_t)(dist - DIST_BASE[e]), DIST_EXTRA[e]);
}

enum { HASH_BITS = 15, WINDOW = 32768, CHAIN = 8 };

/* one fixed-Huffman block over in[0, n); out must hold n + n / 8 + 64 bytes */
static size_t deflate_fixed(const uint8_t *in, size_t n, uint8_t *out, int32_t *head, int32_t *prev)
{
    bits b = { out, 0, 0, 0 };
    put(&b, 1, 1);   /* BFINAL */
    put(&b, 1, 2);   /* BTYPE = fixed Huffman */
    for (size_t k = 0; k < (1u << HASH_BITS); ++k) head[k] = -1;
    size_t i = 0;
    while (i < n) {
        int best = 0, dist = 0;
        if (i + 3 <= n) {
            uint32_t h = ((uint32_t)in[i] << 10 ^ (uint32_t)in[i + 1] << 5 ^ in[i + 2]) & ((1u << HASH_BITS) - 1);
            int32_t c = head[h];
            for (int t = 0; t < CHAIN && c >= 0 && i - (size_t)c <= WINDOW; ++t, c = prev[c % WINDOW]) {
                size_t lim = n - i < 258 ? n - i : 258, l = 0;
                while (l < lim && in[c + l] == in[i + l]) ++l;
                if ((int)l > best) { best = (int)l; dist = (int)(i - (size_t)c); if (l == lim) break; }
            }
            prev[i % WINDOW] = head[h];
            head[h] = (int32_t)i;
        }
        if (best >= 3) {
            put_match(&b, best, dist);
            /* the matched bytes enter the hash too, so later runs find them */
            for (size_t j = i + 1; j < i + (size_t)best && j + 3 <= n; ++j) {
                uint32_t h = ((uint32_t)in[j] << 10 ^ (uint32_t)in[j + 1] << 5 ^ in[j + 2]) & ((1u << HASH_BITS) - 1);
                prev[j % WINDOW] = head[h];
                head[h] = (int32_t)j;
            }
            i += (size_t)best;
        } else put_lit(&b, in[i++]);
    }
    put_lit(&b, 256);
    if (b.fill) put(&b, 0, 8 - b.fill);
    return b.n;
}

int png_write(const char *path, const uint8_t *pix, int w, int h, int channels, char *err, size_t errlen)
{
    return png_write_text(path, pix, w, h, channels, 0, NULL, NULL, err, errlen);
}

int png_write_text(const char *path, const uint8_t *pix, int w, int h, int channels, int ntext,
                   const char *const *key, const char *const *val, char *err, size_t errlen)
{
    if (w < 1 || h < 1 || (channels != 1 && channels != 3)) {
        snprintf(err, errlen, "%s: bad image size %dx%d", path, w, h);
        return -1;
    }
    pthread_once(&crc_once, crc_init);
    const size_t row = (size_t)w * channels + 1, raw_n = row * (size_t)h;
    const size_t z_n = 2 + raw_n + raw_n / 8 + 64 + 4;
    uint8_t *z = malloc(z_n);
    uint8_t *raw = malloc(raw_n);
    int32_t *head = malloc(sizeof(int32_t) << HASH_BITS), *prev = malloc(sizeof(int32_t) * WINDOW);
    if (!z || !raw || !head || !prev) {
        free(z); free(raw); free(head); free(prev);
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    for (int y = 0; y < h; ++y) {
        raw[(size_t)y * row] = 0;                        /* filter: none */
        memcpy(raw + (size_t)y * row + 1, pix + (size_t)y * w * channels, (size_t)w * channels);
    }
    size_t q = 0;
    z[q++] = 0x78; z[q++] = 0x01;                        /* zlib: deflate, 32K window */
    q += deflate_fixed(raw, raw_n, z + q, head, prev);
    free(head); free(prev);
    uint32_t a = 1, b = 0;
    for (size_t k = 0; k < raw_n; ++k) { a = (a + raw[k]) % 65521u; b = (b + a) % 65521u; }
    be32(z + q, (b << 16) | a);
    q += 4;
    char tmp[1200];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) { free(z); free(raw); return -1; }
    static const uint8_t sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
    fwrite(sig, 1, 8, fp);
    uint8_t ihdr[13];
    be32(ihdr, (uint32_t)w);
    be32(ihdr + 4, (uint32_t)h);
    ihdr[8] = 8; ihdr[9] = channels == 3 ? 2 : 0; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0;
    chunk(fp, "IHDR", ihdr, 13);
    for (int k = 0; k < ntext; ++k) {
        /* tEXt: keyword, a zero byte, the text (no terminator) */
        const size_t kl = strlen(key[k]), vl = strlen(val[k]);
        uint8_t *t = kl >= 1 && kl <= 79 ? malloc(kl + 1 + vl) : NULL;
        if (!t) continue;
        memcpy(t, key[k], kl);
        t[kl] = 0;
        memcpy(t + kl + 1, val[k], vl);
        chunk(fp, "tEXt", t, kl + 1 + vl);
        free(t);
    }
    chunk(fp, "IDAT", z, q);
    chunk(fp, "IEND", NULL, 0);
    free(z); free(raw);
    return file_commit(fp, tmp, path, err, errlen);
}
