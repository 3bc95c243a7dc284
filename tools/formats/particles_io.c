#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "particles_io.h"
#include "fileutil.h"

static int grow(particle_set *ps, int cap)
{
    float **a[] = { &ps->x, &ps->y, &ps->vx, &ps->vy, &ps->w, &ps->d };
    for (int q = 0; q < 6; ++q) {
        float *p = realloc(*a[q], sizeof(float) * (size_t)cap);
        if (!p) return -1;
        *a[q] = p;
    }
    int *l = realloc(ps->line, sizeof(int) * (size_t)cap);
    if (!l) return -1;
    ps->line = l;
    return 0;
}

int particles_parse(particle_set *ps, const char *path, const char *text, char *err, size_t errlen)
{
    memset(ps, 0, sizeof *ps);
    int cap = 0, line = 0;
    const char *p = text;
    int header = 0;
    char buf[512];
    int got;
    while ((got = text_next_line(&p, buf, sizeof buf)) != 0) {
        ++line;
        if (got < 0) {
            snprintf(err, errlen, "%s:%d: line too long; accepted: at most %zu characters", path, line, sizeof buf - 1);
            return -1;
        }
        if (!buf[0]) continue;
        if (!header) {
            if (strcmp(buf, "x,y,vx,vy,w,d")) {
                snprintf(err, errlen, "%s:%d: header '%s' not accepted; accepted: x,y,vx,vy,w,d", path, line, buf);
                return -1;
            }
            header = 1;
            continue;
        }
        if (ps->n == cap) {
            cap = cap ? 2 * cap : 1024;
            if (cap > GF_SCENE_MAX_PARTICLES * 2 || grow(ps, cap)) {
                snprintf(err, errlen, "%s:%d: out of memory", path, line);
                return -1;
            }
        }
        float v[6];
        char *s = buf;
        for (int c = 0; c < 6; ++c) {
            char *end;
            errno = 0;
            double d = strtod(s, &end);
            /* the bound holds for the value as stored (a float), so that what
             * particles_write prints of it (%.9g) is read again */
            float f = (float)(isfinite(d) && fabs(d) <= 1e31 ? d : 1e31);
            static const char *names[] = { "x", "y", "vx", "vy", "w", "d" };
            if (end == s || errno == ERANGE || (d != 0.0 && fabs(d) < DBL_MIN) || !(fabsf(f) <= 1e30f) ||
                (c < 5 && *end != ',') || (c == 5 && *end != '\0')) {
                snprintf(err, errlen, "%s:%d: column %d (%s) does not hold a finite number of magnitude at most "
                         "1e30%s; accepted: six comma-separated finite numbers x,y,vx,vy,w,d", path, line, c + 1,
                         names[c], (c < 5 && *end == '\0') ? " or the line has too few columns" :
                         (c == 5 && *end == ',') ? " or the line has too many columns" : "");
                return -1;
            }
            v[c] = f;
            s = end + 1;
        }
        if (!(v[5] > 0.0f)) {
            snprintf(err, errlen, "%s:%d: diameter d = %g; accepted: d > 0", path, line, v[5]);
            return -1;
        }
        ps->x[ps->n] = v[0]; ps->y[ps->n] = v[1]; ps->vx[ps->n] = v[2];
        ps->vy[ps->n] = v[3]; ps->w[ps->n] = v[4]; ps->d[ps->n] = v[5];
        ps->line[ps->n] = line;
        ps->n++;
    }
    if (!header) {
        snprintf(err, errlen, "%s: empty file; accepted: a header x,y,vx,vy,w,d and one particle a line", path);
        return -1;
    }
    return 0;
}

int particles_read(particle_set *ps, const char *path, char *err, size_t errlen)
{
    char *text = NULL;
    if (file_slurp(path, &text, 1u << 30, err, errlen)) return -1;
    int rc = particles_parse(ps, path, text, err, errlen);
    free(text);
    if (rc) particles_free(ps);
    return rc;
}

int particles_write(const char *path, const gf_dem_view *v, char *err, size_t errlen)
{
    char tmp[1100];
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, errlen);
    if (!fp) return -1;
    fprintf(fp, "x,y,vx,vy,w,d\n");
    for (int p = 0; p < v->n; ++p) {         /* in particle order, whatever the slots */
        int i = v->slot[p];
        fprintf(fp, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", v->x[i], v->y[i], v->vx[i], v->vy[i], gf_dem_view_w(v, i),
                2.0f * gf_dem_view_r(v, i));
    }
    return file_commit(fp, tmp, path, err, errlen);
}

void particles_free(particle_set *ps)
{
    free(ps->x); free(ps->y); free(ps->vx); free(ps->vy); free(ps->w); free(ps->d); free(ps->line);
    memset(ps, 0, sizeof *ps);
}
