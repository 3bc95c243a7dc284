/*
 * PNG writer: signature, IHDR, one IDAT holding a zlib stream of stored
 * (uncompressed) deflate blocks, IEND. CRC-32 and Adler-32 as the PNG and
 * zlib specifications define them.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "png.h"
#include "fileutil.h"

static uint32_t crc_table[256];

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

int png_write(const char *path, const uint8_t *pix, int w, int h, int channels, char *err, size_t errlen)
{
    if (w < 1 || h < 1 || (channels != 1 && channels != 3)) {
        snprintf(err, errlen, "%s: bad image size %dx%d", path, w, h);
        return -1;
    }
    crc_init();
    const size_t row = (size_t)w * channels + 1, raw_n = row * (size_t)h;
    const size_t blocks = (raw_n + 65534) / 65535;
    const size_t z_n = 2 + raw_n + 5 * blocks + 4;
    uint8_t *z = malloc(z_n);
    uint8_t *raw = malloc(raw_n);
    if (!z || !raw) { free(z); free(raw); snprintf(err, errlen, "%s: out of memory", path); return -1; }
    for (int y = 0; y < h; ++y) {
        raw[(size_t)y * row] = 0;                        /* filter: none */
        memcpy(raw + (size_t)y * row + 1, pix + (size_t)y * w * channels, (size_t)w * channels);
    }
    size_t q = 0;
    z[q++] = 0x78; z[q++] = 0x01;                        /* zlib: deflate, 32K window */
    uint32_t a = 1, b = 0;
    for (size_t off = 0; off < raw_n; off += 65535) {
        size_t n = raw_n - off < 65535 ? raw_n - off : 65535;
        z[q++] = off + n == raw_n ? 1 : 0;               /* BFINAL, BTYPE = stored */
        z[q++] = (uint8_t)n; z[q++] = (uint8_t)(n >> 8);
        z[q++] = (uint8_t)~n; z[q++] = (uint8_t)(~n >> 8);
        memcpy(z + q, raw + off, n);
        for (size_t k = 0; k < n; ++k) { a = (a + raw[off + k]) % 65521u; b = (b + a) % 65521u; }
        q += n;
    }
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
    chunk(fp, "IDAT", z, q);
    chunk(fp, "IEND", NULL, 0);
    free(z); free(raw);
    return file_commit(fp, tmp, path, err, errlen);
}
