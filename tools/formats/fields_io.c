/*
 * Accumulator files. Layout: a text header, then the sums as little-endian
 * 64-bit integers.
 *
 *   granflow-fields 1
 *   frames F nx NX ny NY cx HEX cy HEX nsums N
 *   realization SEED CYCLES SAMPLES PHI_MAX      (one line each)
 *   checksum HEX16                               (FNV-1a 64 of the sum bytes)
 *   scene BYTES
 *   <the scene file, every key resolved, BYTES bytes>
 *   data
 *   <N x 8 bytes>
 *
 * Cell edges are written as hexadecimal floats so the grid compares exactly.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fields_io.h"
#include "fileutil.h"

static const char MAGIC[] = "granflow-fields 1";

void fields_gff_path(const char *arg, char *out, size_t n)
{
    size_t l = strlen(arg);
    if (l > 4 && !strcmp(arg + l - 4, ".gff")) snprintf(out, n, "%s", arg);
    else snprintf(out, n, "%s/fields.gff", arg);
}

double fields_phi_max(const gf_fields *f)
{
    gf_fields_dims k = gf_fields_get_dims(f);
    double best = 0.0;
    for (int fr = 0; fr < k.frames; ++fr) {
        if (gf_fields_samples(f, fr) == 0) continue;
        for (int iy = 0; iy + 3 <= k.ny; ++iy)
            for (int ix = 0; ix + 3 <= k.nx; ++ix) {
                double s = 0.0;
                for (int b = 0; b < 3; ++b)
                    for (int a = 0; a < 3; ++a) {
                        gf_fields_cell_values c;
                        gf_fields_cell(f, fr, ix + a, iy + b, &c);
                        s += c.phi;
                    }
                if (s / 9.0 > best) best = s / 9.0;
            }
    }
    return best;
}

static uint64_t fnv1a(const int64_t *v, size_t n)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t q = 0; q < n; ++q) {
        uint64_t x = (uint64_t)v[q];
        for (int b = 0; b < 8; ++b) { h ^= (x >> (8 * b)) & 0xffu; h *= 1099511628211ull; }
    }
    return h;
}

static int alloc_fields(fields_file *ff, char *err, size_t errlen, const char *what)
{
    size_t fb = gf_fields_bytes(&ff->sf.s);
    ff->fbuf = fb ? malloc(fb) : NULL;
    if (!ff->fbuf || gf_fields_init(&ff->f, &ff->sf.s, ff->fbuf, fb) != GF_OK) {
        snprintf(err, errlen, "%s: cannot set up the field accumulator (%zu bytes)", what, fb);
        free(ff->fbuf);
        ff->fbuf = NULL;
        return -1;
    }
    return 0;
}

int fields_file_new(fields_file *ff, const scene_file *sf, char *err, size_t errlen)
{
    memset(ff, 0, sizeof *ff);
    ff->sf = *sf;
    memset(&ff->sf.ini, 0, sizeof ff->sf.ini);   /* the copy does not own the caller's ini */
    ff->scene_text = scene_to_text(sf);
    if (!ff->scene_text) { snprintf(err, errlen, "%s: out of memory", sf->s.name); return -1; }
    return alloc_fields(ff, err, errlen, sf->s.name);
}

void fields_file_free(fields_file *ff)
{
    free(ff->fbuf);
    free(ff->real);
    free(ff->scene_text);
    scene_free(&ff->sf);
    memset(ff, 0, sizeof *ff);
}

int fields_file_write(const char *path, const fields_file *ff, char *err, size_t errlen)
{
    char tmp[1200];
    gf_fields_dims k = gf_fields_get_dims(ff->f);
    const int64_t *sums = gf_fields_sums(ff->f);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "%s\nframes %d nx %d ny %d cx %a cy %a nsums %zu\n", MAGIC, k.frames, k.nx, k.ny, k.cx, k.cy, k.nsums);
    for (int r = 0; r < ff->nreal; ++r)
        fprintf(fp, "realization %" PRIu64 " %d %ld %a\n", ff->real[r].seed, ff->real[r].cycles,
                ff->real[r].samples, ff->real[r].phi_max);
    fprintf(fp, "checksum %016" PRIx64 "\nscene %zu\n%sdata varint\n", fnv1a(sums, k.nsums), strlen(ff->scene_text),
            ff->scene_text);
    /* each sum zigzag-mapped (0, -1, 1, -2, ... to 0, 1, 2, 3, ...) and
     * written 7 bits a byte, low first, the high bit saying more follow:
     * empty cells take a byte, a typical sum 4 to 5 (35.6 MB of raw sums of
     * vshake-2000 become about 13 MB); the sums read back exactly */
    unsigned char b[10 * 512];
    for (size_t q = 0; q < k.nsums;) {
        size_t m = 0;
        for (int c = 0; c < 512 && q < k.nsums; ++c, ++q) {
            const uint64_t v = (uint64_t)sums[q], z = (v << 1) ^ (0 - (v >> 63));
            uint64_t x = z;
            while (x >= 0x80u) { b[m++] = (unsigned char)(x | 0x80u); x >>= 7; }
            b[m++] = (unsigned char)x;
        }
        fwrite(b, 1, m, fp);
    }
    return file_commit(fp, tmp, path, err, errlen);
}

/* reads one header line into buf; -1 at the end or when it is too long */
static int header_line(FILE *fp, char *buf, size_t n)
{
    if (!fgets(buf, (int)n, fp)) return -1;
    size_t l = strlen(buf);
    if (l == 0 || buf[l - 1] != '\n') return -1;
    buf[l - 1] = '\0';
    return 0;
}

int fields_file_read(const char *path, fields_file *ff, char *err, size_t errlen)
{
    memset(ff, 0, sizeof *ff);
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        snprintf(err, errlen, "%s: cannot open: %s; accepted: an accumulator file written by granflow run, ensemble "
                 "or merge", path, strerror(errno));
        return -1;
    }
    char line[1024];
    int frames, nx, ny, cap = 0;
    double cx, cy;
    size_t nsums, scene_len;
    uint64_t sum_want = 0;
#define BAD(...) do { snprintf(err, errlen, __VA_ARGS__); goto fail; } while (0)
    if (header_line(fp, line, sizeof line) || strcmp(line, MAGIC))
        BAD("%s: not a granflow accumulator (first line is not '%s'); accepted: a .gff file written by granflow run, "
            "ensemble or merge", path, MAGIC);
    if (header_line(fp, line, sizeof line) ||
        sscanf(line, "frames %d nx %d ny %d cx %la cy %la nsums %zu", &frames, &nx, &ny, &cx, &cy, &nsums) != 6)
        BAD("%s: line 2: malformed grid line; accepted: 'frames F nx NX ny NY cx HEX cy HEX nsums N'", path);
    int lineno = 2;
    for (;;) {
        ++lineno;
        if (header_line(fp, line, sizeof line)) BAD("%s: line %d: header ends early (truncated file?)", path, lineno);
        if (!strncmp(line, "realization ", 12)) {
            if (ff->nreal == cap) {
                cap = cap ? 2 * cap : 16;
                realization *r = realloc(ff->real, sizeof *r * (size_t)cap);
                if (!r) BAD("%s: out of memory", path);
                ff->real = r;
            }
            realization *r = &ff->real[ff->nreal];
            if (sscanf(line, "realization %" SCNu64 " %d %ld %la", &r->seed, &r->cycles, &r->samples, &r->phi_max) != 4)
                BAD("%s: line %d: malformed realization record; accepted: 'realization SEED CYCLES SAMPLES PHI_MAX'",
                    path, lineno);
            ff->nreal++;
        } else if (!strncmp(line, "checksum ", 9)) {
            if (sscanf(line, "checksum %" SCNx64, &sum_want) != 1) BAD("%s: line %d: malformed checksum", path, lineno);
        } else if (!strncmp(line, "scene ", 6)) {
            if (sscanf(line, "scene %zu", &scene_len) != 1 || scene_len > (1u << 20))
                BAD("%s: line %d: malformed scene length", path, lineno);
            break;
        } else BAD("%s: line %d: unknown header line '%.60s'", path, lineno, line);
    }
    ff->scene_text = malloc(scene_len + 1);
    if (!ff->scene_text || fread(ff->scene_text, 1, scene_len, fp) != scene_len)
        BAD("%s: the embedded scene is cut short (truncated file?)", path);
    ff->scene_text[scene_len] = '\0';
    int varint = 0;
    if (header_line(fp, line, sizeof line) || !(!strcmp(line, "data") || (varint = !strcmp(line, "data varint"))))
        BAD("%s: no 'data' line after the embedded scene (damaged file?)", path);
    {
        char perr[2048];
        if (scene_parse(&ff->sf, path, ff->scene_text, NULL, 0, perr, sizeof perr))
            BAD("%s: the embedded scene does not load: %s", path, perr);
    }
    if (alloc_fields(ff, err, errlen, path)) goto fail;
    gf_fields_dims k = gf_fields_get_dims(ff->f);
    if (k.frames != frames || k.nx != nx || k.ny != ny || k.cx != cx || k.cy != cy || k.nsums != nsums)
        BAD("%s: the grid line (%d frames, %d x %d cells) does not match the embedded scene (%d frames, %d x %d)", path,
            frames, nx, ny, k.frames, k.nx, k.ny);
    {
        int64_t *sums = gf_fields_sums_mut(ff->f);
        unsigned char b[8 * 512];
        for (size_t q = 0; varint && q < nsums; ++q) {   /* the form fields_file_write writes */
            uint64_t z = 0;
            int c, s = 0;
            do {
                if ((c = fgetc(fp)) == EOF) BAD("%s: %zu of %zu sums present (truncated file?)", path, q, nsums);
                if (s > 63) BAD("%s: sum %zu is not a valid number: the sums are damaged; accepted: a file as "
                                "granflow wrote it", path, q);
                z |= (uint64_t)(c & 0x7f) << s;
                s += 7;
            } while (c & 0x80);
            sums[q] = (int64_t)((z >> 1) ^ (0 - (z & 1u)));
        }
        for (size_t q = 0; !varint && q < nsums;) {   /* raw little-endian, as earlier versions wrote */
            size_t want = nsums - q < 512 ? nsums - q : 512;
            if (fread(b, 8, want, fp) != want)
                BAD("%s: %zu of %zu sums present (truncated file?)", path, q, nsums);
            for (size_t m = 0; m < want; ++m, ++q) {
                uint64_t x = 0;
                for (int j = 0; j < 8; ++j) x |= (uint64_t)b[8 * m + j] << (8 * j);
                sums[q] = (int64_t)x;
            }
        }
        if (fgetc(fp) != EOF)
            BAD("%s: bytes after the last sum: the sums are damaged (or the file concatenated); accepted: a file as "
                "granflow wrote it", path);
        if (fnv1a(sums, nsums) != sum_want)
            BAD("%s: checksum mismatch: the sums are damaged; accepted: a file as granflow wrote it", path);
    }
    fclose(fp);
    return 0;
fail:
    fclose(fp);
    fields_file_free(ff);
    return -1;
#undef BAD
}

/* next line of a scene text that realizations must share (skipping the
 * comment, name, seed, cycles and particle file), prefixed by its section */
static int shared_line(const char **p, char *sec, char *out, size_t n)
{
    static const char *skip[] = { ";", "name =", "seed =", "cycles =", "file =" };
    char line[512];
    for (;;) {
        int r = text_next_line(p, line, sizeof line);
        if (r <= 0) { out[0] = '\0'; return 0; }
        if (line[0] == '[') { snprintf(sec, 64, "%.60s", line); continue; }
        int s = line[0] == '\0';
        for (size_t q = 0; q < sizeof skip / sizeof *skip; ++q) s |= !strncmp(line, skip[q], strlen(skip[q]));
        if (!s) { snprintf(out, n, "%.63s %.440s", sec, line); return 1; }
    }
}

/* 1 when the scene texts differ where realizations must agree; la and lb
 * then hold the first lines that differ */
static int scene_diff(const char *a, const char *b, char *la, char *lb, size_t n)
{
    char sa[64] = "", sb[64] = "";
    for (;;) {
        int ra = shared_line(&a, sa, la, n), rb = shared_line(&b, sb, lb, n);
        if (!ra && !rb) return 0;
        if (ra != rb || strcmp(la, lb)) return 1;
    }
}

int fields_file_merge(fields_file *into, const char *into_name, const fields_file *from, const char *from_name,
                      int allow_dupes, char *err, size_t errlen)
{
    char la[512], lb[512];
    if (scene_diff(into->scene_text, from->scene_text, la, lb, sizeof la)) {
        snprintf(err, errlen, "%s and %s come from different scenes: '%s' vs '%s'; accepted: accumulators of one scene "
                 "(only the seed and the number of cycles may differ)", into_name, from_name, la, lb);
        return -1;
    }
    if (!allow_dupes)
        for (int a = 0; a < into->nreal; ++a)
            for (int b = 0; b < from->nreal; ++b)
                if (into->real[a].seed == from->real[b].seed) {
                    snprintf(err, errlen, "%s and %s both hold the realization with seed %" PRIu64 ": merging it "
                             "twice would count it twice; accepted: distinct seeds (or --allow-duplicates)",
                             into_name, from_name, from->real[b].seed);
                    return -1;
                }
    gf_status st = gf_fields_merge(into->f, from->f);
    if (st != GF_OK) {
        snprintf(err, errlen, "%s and %s: the grids differ; accepted: accumulators of one scene", into_name, from_name);
        return -1;
    }
    if (from->nreal && (into->nreal == 0 || from->real[0].seed < into->real[0].seed)) {
        /* the scene of the smallest seed stands for the whole (an ensemble starts
         * from a template without realizations), so the order of merging does
         * not matter */
        char *text = strdup(from->scene_text);
        if (!text) { snprintf(err, errlen, "out of memory"); return -1; }
        free(into->scene_text);
        into->scene_text = text;
        into->sf.s.seed = from->sf.s.seed;
        into->sf.s.cycles = from->sf.s.cycles;
    }
    if (from->nreal) {
        realization *r = realloc(into->real, sizeof *r * (size_t)(into->nreal + from->nreal));
        if (!r) { snprintf(err, errlen, "out of memory"); return -1; }
        memcpy(r + into->nreal, from->real, sizeof *r * (size_t)from->nreal);
        into->real = r;
        into->nreal += from->nreal;
        /* by seed (insertion: stable for duplicates), so that any split and
         * order of merging writes the same file */
        for (int i = 1; i < into->nreal; ++i) {
            realization v = r[i];
            int j = i;
            for (; j > 0 && r[j - 1].seed > v.seed; --j) r[j] = r[j - 1];
            r[j] = v;
        }
    }
    return 0;
}
