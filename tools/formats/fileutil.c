#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "fileutil.h"

int file_read_bytes(const char *path, unsigned char **data, size_t *len, size_t max_bytes, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        snprintf(err, errlen, "%s: cannot open: %s; accepted: an existing, readable file", path,
                 strerror(errno));
        return -1;
    }
    size_t cap = 1 << 16, n = 0, got;
    unsigned char *t = malloc(cap);
    if (!t) { fclose(fp); snprintf(err, errlen, "%s: out of memory", path); return -1; }
    while ((got = fread(t + n, 1, cap - 1 - n, fp)) > 0) {
        n += got;
        if (n + 1 >= cap) {
            if (cap >= max_bytes) {
                free(t); fclose(fp);
                snprintf(err, errlen, "%s: larger than %zu bytes", path, max_bytes);
                return -1;
            }
            unsigned char *u = realloc(t, cap * 2);
            if (!u) { free(t); fclose(fp); snprintf(err, errlen, "%s: out of memory", path); return -1; }
            t = u;
            cap *= 2;
        }
    }
    int bad = ferror(fp);
    fclose(fp);
    if (bad) { free(t); snprintf(err, errlen, "%s: read error", path); return -1; }
    t[n] = '\0';
    *data = t;
    *len = n;
    return 0;
}

int file_slurp(const char *path, char **text, size_t max_bytes, char *err, size_t errlen)
{
    unsigned char *t;
    size_t n;
    if (file_read_bytes(path, &t, &n, max_bytes, err, errlen)) return -1;
    if (strlen((const char *)t) != n) {
        free(t);
        snprintf(err, errlen, "%s: contains a NUL byte; accepted: a text file", path);
        return -1;
    }
    *text = (char *)t;
    return 0;
}

/* The folder holding path: "." for a bare name, "/" for one at the root
 * (out may be path itself). */
static void parent_of(const char *path, char *out, size_t n)
{
    if (out != path) snprintf(out, n, "%s", path);
    char *slash = strrchr(out, '/');
    if (!slash) snprintf(out, n, ".");
    else if (slash == out) out[1] = '\0';
    else *slash = '\0';
}

FILE *file_open_tmp(const char *path, char *tmp, size_t tmplen, char *err, size_t errlen)
{
    snprintf(tmp, tmplen, "%s.tmp.%ld", path, (long)getpid());
    FILE *fp = fopen(tmp, "wb");
    if (!fp && errno == ENOENT) {   /* its folder not made yet: make it, as the path checks promise */
        char dir[1024], e2[1200];
        parent_of(path, dir, sizeof dir);
        if (file_mkdirs(dir, e2, sizeof e2) == 0) fp = fopen(tmp, "wb");
    }
    if (!fp)
        snprintf(err, errlen, "%s: cannot write (through the temporary %s): %s; accepted: a path in an existing, "
                 "writable folder", path, tmp, strerror(errno));
    return fp;
}

int file_commit(FILE *fp, const char *tmp, const char *path, char *err, size_t errlen)
{
    int bad = fflush(fp) != 0 || ferror(fp);
    if (fsync(fileno(fp)) != 0) bad = 1;
    if (fclose(fp) != 0) bad = 1;
    if (bad) {
        snprintf(err, errlen, "%s: write failed (through the temporary %s): %s", path, tmp, strerror(errno));
        remove(tmp);
        return -1;
    }
    if (rename(tmp, path) != 0) {
        snprintf(err, errlen, "%s: cannot rename into place: %s", path, strerror(errno));
        remove(tmp);
        return -1;
    }
    return 0;
}

int file_mkdirs(const char *dir, char *err, size_t errlen)
{
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; ++p) {
        if (*p != '/') continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
            snprintf(err, errlen, "%s: cannot create folder: %s", buf, strerror(errno));
            return -1;
        }
        *p = '/';
    }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
        snprintf(err, errlen, "%s: cannot create folder: %s", buf, strerror(errno));
        return -1;
    }
    struct stat sb;
    if (stat(buf, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
        snprintf(err, errlen, "%s: exists and is not a folder; accepted: a folder, or a path where one can be "
                 "made", buf);
        return -1;
    }
    return 0;
}

/* Creates and removes a probe file at probe (exclusive create: nothing of
 * the user's is touched); 0, or -1 with errno set. */
static int probe_write(const char *probe)
{
    FILE *fp = fopen(probe, "wx");
    if (!fp) return -1;
    int bad = fputc('p', fp) == EOF;
    if (fclose(fp) != 0) bad = 1;
    int e = errno;
    remove(probe);
    errno = e;
    return bad ? -1 : 0;
}

int file_check_writable(const char *path, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        snprintf(err, errlen, "%s: is a folder; accepted: a file path whose folder is writable or can be made", path);
        return -1;
    }
    /* its folder, or where that does not exist yet the nearest parent that
     * does (the writers make the folders on the way) */
    char dir[1024];
    parent_of(path, dir, sizeof dir);
    if (stat(dir, &sb) != 0) {
        if (file_check_dir_writable(dir, err, errlen)) {
            char why[1100];
            snprintf(why, sizeof why, "%s", err);
            snprintf(err, errlen, "%s: cannot be written (its folder %s)", path, why);
            return -1;
        }
        return 0;
    }
    char probe[1200];
    snprintf(probe, sizeof probe, "%s.probe.%ld", path, (long)getpid());
    if (!S_ISDIR(sb.st_mode) || probe_write(probe)) {
        snprintf(err, errlen, "%s: cannot be written: %s; accepted: a file path whose folder is writable or can be "
                 "made", path, S_ISDIR(sb.st_mode) ? strerror(errno) : "its folder is a file");
        return -1;
    }
    return 0;
}

int file_check_dir_writable(const char *dir, char *err, size_t errlen)
{
    /* the folder, or the nearest of its parents that exists (nothing is made) */
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", dir);
    struct stat sb;
    while (stat(buf, &sb) != 0) parent_of(buf, buf, sizeof buf);
    if (!S_ISDIR(sb.st_mode)) {
        snprintf(err, errlen, "%s: %s%s is not a folder; accepted: a folder, or a path where one can be made", dir,
                 strcmp(buf, dir) ? "its part " : "", strcmp(buf, dir) ? buf : "exists and");
        return -1;
    }
    char probe[1200];
    snprintf(probe, sizeof probe, "%s/.granflow-probe.%ld", buf, (long)getpid());
    if (probe_write(probe)) {
        snprintf(err, errlen, "%s: cannot write into %s: %s; accepted: a writable folder", dir,
                 strcmp(buf, dir) ? buf : "this folder", strerror(errno));
        return -1;
    }
    return 0;
}
int text_next_line(const char **p, char *buf, size_t n)
{
    const char *s = *p;
    if (!*s) return 0;
    const char *eol = strchr(s, '\n');
    size_t len = eol ? (size_t)(eol - s) : strlen(s);
    *p = eol ? eol + 1 : s + len;
    size_t keep = len < n ? len : n - 1;
    memcpy(buf, s, keep);
    buf[keep] = '\0';
    if (len >= n) return -1;
    if (keep && buf[keep - 1] == '\r') buf[keep - 1] = '\0';
    return 1;
}
