/*
 * Mixer: the build, frame by frame (gf_mix_build_start, _frame, _finish,
 * gf_mix_init): velocities copied, empty cells filled, averaged onto the
 * faces; then the period-mean parts, the seeding weights and the noise
 * grids. And the figures of a built mixer.
 */
#include "mix_internal.h"

/* ---- set-up ------------------------------------------------------------- */

/* Fills the empty cells of one frame (mark 0) of the cell arrays u, v
 * (nx x ny) with the mean of their filled 4-neighbours, layer by layer; a
 * layer reads only cells filled before it. */
static void fill_frame(float *u, float *v, uint16_t *mark, int nx, int ny, int32_t *queue)
{
    const int n = nx * ny;
    int any = 0;
    for (int i = 0; i < n; ++i) any |= mark[i];
    if (!any) {
        for (int i = 0; i < n; ++i) u[i] = v[i] = 0.0f;
        return;
    }
    /* breadth first: layer L holds the empty cells next to layer L - 1
     * (layer 1: the filled cells), in queue[lo, hi); each takes the mean of
     * its neighbours of the layers before, which are final by then */
    static const int di[4] = { -1, 1, 0, 0 }, dj[4] = { 0, 0, -1, 1 };
    int hi = 0;
    for (int c = 0; c < n; ++c)
        if (mark[c]) queue[hi++] = c;
    int lo = 0;
    for (int layer = 2; layer < nx + ny + 3 && layer < 65535 && lo < hi; ++layer) {
        const int end = hi;
        for (int q = lo; q < end; ++q) {
            const int c = queue[q], i = c % nx, j = c / nx;
            for (int e = 0; e < 4; ++e) {
                const int a = i + di[e], b = j + dj[e];
                if (a < 0 || a >= nx || b < 0 || b >= ny || mark[b * nx + a]) continue;
                mark[b * nx + a] = (uint16_t)layer;
                queue[hi++] = b * nx + a;
            }
        }
        lo = end;
        for (int q = lo; q < hi; ++q) {
            const int c = queue[q], i = c % nx, j = c / nx;
            float su = 0.0f, sv = 0.0f;
            int k = 0;
            for (int e = 0; e < 4; ++e) {
                const int a = i + di[e], b = j + dj[e];
                if (a < 0 || a >= nx || b < 0 || b >= ny) continue;
                const int mk = mark[b * nx + a];
                if (mk == 0 || mk >= layer) continue;
                su += u[b * nx + a];
                sv += v[b * nx + a];
                ++k;
            }
            u[c] = su / (float)k;   /* k >= 1: c was reached from the layer before */
            v[c] = sv / (float)k;
        }
    }
}

/* Faces of frame k from its filled cell velocities uc, vc and densities:
 * the mass-weighted mean of the two cells (the plain mean where both are
 * empty), 0 on the walls, ghost rows / columns along the walls repeated. */
static void faces_of(gf_mixer *m, const gf_mix_flow_desc *d, int k, const float *uc, const float *vc)
{
    const int nx = m->nx, ny = m->ny, su = nx + 1, sv = nx + 2;
    const long off = (long)k * nx * ny;
    float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            float val = 0.0f;
            if (i > 0 && i < nx) {
                const int l = j * nx + i - 1, r = l + 1;
                const float rl = flux_rho(d, off + l), rr = flux_rho(d, off + r);
                val = rl + rr > 0.0f ? (rl * uc[l] + rr * uc[r]) / (rl + rr) : 0.5f * (uc[l] + uc[r]);
            }
            u[(j + 1) * su + i] = val;
        }
    for (int i = 0; i <= nx; ++i) { u[i] = u[su + i]; u[(ny + 1) * su + i] = u[ny * su + i]; }
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i < nx; ++i) {
            float val = 0.0f;
            if (j > 0 && j < ny) {
                const int b = (j - 1) * nx + i, t = b + nx;
                const float rb = flux_rho(d, off + b), rt = flux_rho(d, off + t);
                val = rb + rt > 0.0f ? (rb * vc[b] + rt * vc[t]) / (rb + rt) : 0.5f * (vc[b] + vc[t]);
            }
            v[j * sv + i + 1] = val;
        }
    for (int j = 0; j <= ny; ++j) { v[j * sv] = v[j * sv + 1]; v[j * sv + nx + 1] = v[j * sv + nx]; }
}

/* Ghost layer of a padded grid: odd (negated) across the walls normal to
 * the component, even along the others. */
static void ghosts(float *g, int nx, int ny, int odd_x, int odd_y)
{
    const int pxs = nx + 2;
    const float sx = odd_x ? -1.0f : 1.0f, sy = odd_y ? -1.0f : 1.0f;
    for (int j = 1; j <= ny; ++j) {
        g[j * pxs] = sx * g[j * pxs + 1];
        g[j * pxs + nx + 1] = sx * g[j * pxs + nx];
    }
    for (int i = 0; i < pxs; ++i) {
        g[i] = sy * g[pxs + i];
        g[(ny + 1) * pxs + i] = sy * g[ny * pxs + i];
    }
}

static gf_status check_frame(const gf_mix_flow_desc *d, int k, gf_fault *w)
{
    const long cells = (long)d->nx * d->ny, off = (long)k * cells;
    const float *arr[3] = { d->vx, d->vy, d->rho };
    static const char *const name[3] = { "vx", "vy", "rho" };
    for (int q = 0; q < 3; ++q) {
        if (!arr[q]) continue;
        gf_status s = check_array(arr[q] + off, cells, q == 2, name[q], w);
        if (s != GF_OK) { if (w) w->index += off; return s; }
    }
    return GF_OK;
}

gf_status gf_mix_build_start(gf_mixer **out, const gf_mix_flow_desc *d, void *buf, size_t size, gf_fault *where)
{
    if (!out || !buf) return fault(where, GF_ERR_ARG, out ? "buf" : "out", -1, out ? "a buffer (NULL given)" : "a place for the mixer (NULL given)");
    *out = NULL;
    gf_status s = gf__mix_check_settings(d, where);
    if (s != GF_OK) return s;
    if (!d->vx) return fault(where, GF_ERR_ARG, "vx", -1, "an array of nx ny frames floats (NULL given)");
    if (!d->vy) return fault(where, GF_ERR_ARG, "vy", -1, "an array of nx ny frames floats (NULL given)");
    if (d->diff && (s = check_array(d->diff, (long)d->nx * d->ny, 1, "diff", where)) != GF_OK) return s;
    gf_arena a = gf_arena_make(buf, size);
    gf_mixer *m;
    gf__mix_layout(&a, &m, d);
    if (a.overflow || !m) return fault(where, GF_ERR_CAPACITY, "size", -1, "a buffer of gf_mix_bytes() bytes");
    const int nx = d->nx, ny = d->ny;
    m->nx = nx; m->ny = ny; m->frames = d->frames; m->px = nx + 2; m->py = ny + 2;
    m->cx = d->cx; m->cy = d->cy; m->icx = 1.0f / d->cx; m->icy = 1.0f / d->cy;
    m->width = nx * d->cx; m->height = ny * d->cy; m->period = d->period;
    m->sample = d->sample_cell;
    m->conservative = d->interp == GF_MIX_CONSERVATIVE;
    m->blended = NAN;
    m->rng = gf_rng_seed(d->seed);
    m->umax = m->max_u = m->max_v = 0.0f;
    m->built = 0;
    gf__mix_flux_zero(m, m->mfu, m->mfv, m->mru, m->mrv);
    for (long c = 0; c < (long)nx * ny; ++c) m->wcum[c] = 0.0;
    *out = m;
    return fault(where, GF_OK, NULL, -1, NULL);
}

/* Frame k: velocities copied, empty cells filled, averaged onto the faces;
 * its share of the period-mean flux, of the largest speed and of the
 * density weights. The fill's marks (a 16-bit layer number per cell), the
 * cell arrays and the fill's queue borrow the noise grids and bu, free
 * until the finish. */
gf_status gf_mix_build_frame(gf_mixer *m, const gf_mix_flow_desc *d, gf_fault *where)
{
    if (!m || !d || d->nx != m->nx || d->ny != m->ny || d->frames != m->frames || m->built >= m->frames)
        return fault(where, GF_ERR_ARG, m && m->built >= m->frames ? "frames" : "desc", -1,
                     m && m->built >= m->frames ? "no frame beyond the description's frames" : "a mixer being built and its description");
    const int k = m->built, nx = m->nx, ny = m->ny;
    gf_status s = check_frame(d, k, where);
    if (s != GF_OK) return s;
    const size_t cells = (size_t)nx * ny;
    const long off = (long)k * (long)cells;
    uint16_t *mark = (uint16_t *)(void *)m->drx;   /* pad floats >= 2 cells bytes */
    float *uc = m->sig, *vc = m->dry;
    for (size_t c = 0; c < cells; ++c) {
        const int filled = flux_rho(d, off + (long)c) > 0.0f;
        mark[c] = (uint16_t)filled;
        uc[c] = filled ? d->vx[off + (long)c] : 0.0f;
        vc[c] = filled ? d->vy[off + (long)c] : 0.0f;
    }
    fill_frame(uc, vc, mark, nx, ny, (int32_t *)(void *)m->bu);   /* bu: nu >= cells floats */
    faces_of(m, d, k, uc, vc);
    gf__mix_flux_frame(m, d, k, m->mfu, m->mfv, m->mru, m->mrv);
    const float *u = m->u + (size_t)k * m->nu, *v = m->v + (size_t)k * m->nv;
    for (size_t c = 0; c < m->nu; ++c) m->max_u = fabsf(u[c]) > m->max_u ? fabsf(u[c]) : m->max_u;
    for (size_t c = 0; c < m->nv; ++c) m->max_v = fabsf(v[c]) > m->max_v ? fabsf(v[c]) : m->max_v;
    for (size_t c = 0; c < cells; ++c) {
        float q = rho_at(d, off + (long)c);
        if (q >= d->rho_min) m->wcum[c] += q;
    }
    m->built = k + 1;
    return fault(where, GF_OK, NULL, -1, NULL);
}
/* The period-mean parts: the mean flux's divergence (and the projection
 * when asked), the largest speed, the seeding weights and the noise. */
gf_status gf_mix_build_finish(gf_mixer *m, const gf_mix_flow_desc *d, gf_fault *where)
{
    if (!m || !d || d->nx != m->nx || d->ny != m->ny || d->frames != m->frames || m->built != m->frames)
        return fault(where, GF_ERR_ARG, m && m->built != m->frames ? "frames" : "desc", -1,
                     m && m->built != m->frames ? "every frame built before the finish" : "a mixer being built and its description");
    const int nx = m->nx, ny = m->ny, pxs = nx + 2;
    const size_t pad = (size_t)pxs * (ny + 2), cells = (size_t)nx * ny;
    gf__mix_flux_scale(m, m->mfu, m->mfv, m->mru, m->mrv);
    m->proj_iters = 0;
    m->div_before = m->div_after = gf__mix_flux_divergence_norm(m, m->mfu, m->mfv);
    if (d->project) {
        m->proj_iters = gf__mix_project_flow(m, d);
        m->div_after = gf__mix_mean_flux_divergence(m, d);   /* the largest speeds: set by the projection */
    }
    m->umax = sqrtf(m->max_u * m->max_u + m->max_v * m->max_v);

    /* frame-averaged density of the filled cells (summed frame by frame):
     * seeding weights */
    double tot = 0.0;
    for (size_t c = 0; c < cells; ++c) {
        tot += m->wcum[c] / d->frames;
        m->wcum[c] = tot;
    }

    /* noise: sig = sqrt(2 D), drift = grad(rho D) / rho, limited to 2 D / cell */
    float *rd = m->bu, *dd = m->bv;    /* rho and D per interior cell, scratch */
    m->noise = 0;
    for (size_t c = 0; c < cells; ++c) {
        rd[c] = (float)((c ? m->wcum[c] - m->wcum[c - 1] : m->wcum[0]));
        dd[c] = d->diff ? d->diff[c] : d->diffusivity;
        if (dd[c] > 0.0f) m->noise = 1;
    }
    memset(m->drx, 0, pad * sizeof(float));
    memset(m->dry, 0, pad * sizeof(float));
    memset(m->sig, 0, pad * sizeof(float));
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const int c = j * nx + i;
            const float D = dd[c], r = rd[c];
            m->sig[(j + 1) * pxs + i + 1] = sqrtf(2.0f * D);
            if (!(r > 0.0f) || !(D > 0.0f)) continue;
            const int il = i > 0 ? i - 1 : i, ir = i < nx - 1 ? i + 1 : i;
            const int jb = j > 0 ? j - 1 : j, jt = j < ny - 1 ? j + 1 : j;
            float gx = (ir > il) ? (rd[j * nx + ir] * dd[j * nx + ir] - rd[j * nx + il] * dd[j * nx + il])
                                       / ((float)(ir - il) * d->cx * r) : 0.0f;
            float gy = (jt > jb) ? (rd[jt * nx + i] * dd[jt * nx + i] - rd[jb * nx + i] * dd[jb * nx + i])
                                       / ((float)(jt - jb) * d->cy * r) : 0.0f;
            const float lx = 2.0f * D / d->cx, ly = 2.0f * D / d->cy;
            m->drx[(j + 1) * pxs + i + 1] = gx > lx ? lx : (gx < -lx ? -lx : gx);
            m->dry[(j + 1) * pxs + i + 1] = gy > ly ? ly : (gy < -ly ? -ly : gy);
        }
    ghosts(m->drx, nx, ny, 0, 0);
    ghosts(m->dry, nx, ny, 0, 0);
    ghosts(m->sig, nx, ny, 0, 0);
    m->built = m->frames + 1;
    return fault(where, GF_OK, NULL, -1, NULL);
}

gf_status gf_mix_init(gf_mixer **out, const gf_mix_flow_desc *d, void *buf, size_t size, gf_fault *where)
{
    if (!out || !buf) return fault(where, GF_ERR_ARG, out ? "buf" : "out", -1, out ? "a buffer (NULL given)" : "a place for the mixer (NULL given)");
    *out = NULL;
    gf_mixer *m = NULL;
    gf_status s = gf_mix_check(d, where);   /* every array before anything is placed */
    if (s == GF_OK) s = gf_mix_build_start(&m, d, buf, size, where);
    for (int k = 0; s == GF_OK && k < d->frames; ++k) s = gf_mix_build_frame(m, d, where);
    if (s == GF_OK) s = gf_mix_build_finish(m, d, where);
    if (s == GF_OK) *out = m;
    return s;
}

void gf_mix_extent(const gf_mixer *m, float *width, float *height)
{
    if (width) *width = m ? m->width : 0.0f;
    if (height) *height = m ? m->height : 0.0f;
}

float gf_mix_max_speed(const gf_mixer *m) { return m ? m->umax : 0.0f; }

int gf_mix_steps_per_period(const gf_mixer *m)
{
    if (!m) return 0;
    double c = m->cx < m->cy ? m->cx : m->cy;
    double s = ceil(m->umax * (double)m->period / (0.25 * c));
    if (s < 4) s = 4;
    if (s > 1e6) s = 1e6;
    return (int)s;
}
