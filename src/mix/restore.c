/*
 * Mixer: the tracers' density kept over periods (gf_mix_restore_density).
 * The projection makes the period-mean mass flux divergence-free; the
 * tracers follow the frames, and the map of a period (a Lagrangian mean)
 * may still gather or thin them. Probes measure the gain, a steady
 * potential flow takes it off.
 */
#include "mix_internal.h"

typedef struct restore_work {
    float *px, *py, *pw;        /* probes: position and weight */
    float *dep0, *dep, *gain;   /* cloud-in-cell deposits at the start and after, the gain a period */
    float *phi, *p, *aq;        /* the potential and the solver's vectors */
    float *ru, *rv;             /* face densities (floored by the solver) */
} restore_work;

static void restore_layout(gf_arena *a, restore_work *w, int nx, int ny, int lattice)
{
    const size_t cells = (size_t)nx * ny, probes = cells * (size_t)lattice * (size_t)lattice;
    w->px = GF_TAKE(a, float, probes);
    w->py = GF_TAKE(a, float, probes);
    w->pw = GF_TAKE(a, float, probes);
    w->dep0 = GF_TAKE(a, float, cells);
    w->dep = GF_TAKE(a, float, cells);
    w->gain = GF_TAKE(a, float, cells);
    w->phi = GF_TAKE(a, float, cells);
    w->p = GF_TAKE(a, float, cells);
    w->aq = GF_TAKE(a, float, cells);
    w->ru = GF_TAKE(a, float, (size_t)(nx + 1) * ny);
    w->rv = GF_TAKE(a, float, (size_t)nx * (ny + 1));
}

static int lattice_ok(int l) { return l >= 1 && l <= 16; }

size_t gf_mix_restore_bytes(const gf_mixer *m, const gf_mix_restore_desc *r)
{
    if (!ready(m) || !r || !lattice_ok(r->lattice)) return 0;
    gf_arena a = gf_arena_plan();
    restore_work w;
    restore_layout(&a, &w, m->nx, m->ny, r->lattice);
    return gf_arena_bytes(&a);
}

/* Probes on a lattice x lattice lattice in every cell of rho > 0, each
 * weighing its share of the cell's rho; returns how many. */
static int place_probes(const gf_mixer *m, const float *rho, int lattice, const restore_work *w)
{
    int n = 0;
    const float q = 1.0f / (float)lattice, wq = q * q;
    for (int j = 0; j < m->ny; ++j)
        for (int i = 0; i < m->nx; ++i) {
            const float r = rho[j * m->nx + i];
            if (!(r > 0.0f)) continue;
            for (int b = 0; b < lattice; ++b)
                for (int a = 0; a < lattice; ++a) {
                    w->px[n] = ((float)i + ((float)a + 0.5f) * q) * m->cx;
                    w->py[n] = ((float)j + ((float)b + 0.5f) * q) * m->cy;
                    w->pw[n] = r * wq;
                    ++n;
                }
        }
    return n;
}

/* Cloud-in-cell deposit of the probes onto the cell centres (a probe
 * between the outer centres and a wall gives all of its weight to the
 * outer cells). */
static void deposit(const gf_mixer *m, const restore_work *w, int n, float *out)
{
    const int nx = m->nx, ny = m->ny;
    for (int c = 0; c < nx * ny; ++c) out[c] = 0.0f;
    for (int k = 0; k < n; ++k) {
        float gx = w->px[k] * m->icx - 0.5f, gy = w->py[k] * m->icy - 0.5f;
        gx = gx < 0.0f ? 0.0f : (gx > (float)(nx - 1) ? (float)(nx - 1) : gx);
        gy = gy < 0.0f ? 0.0f : (gy > (float)(ny - 1) ? (float)(ny - 1) : gy);
        int i = (int)gx, j = (int)gy;
        i = i > nx - 2 ? nx - 2 : i;
        j = j > ny - 2 ? ny - 2 : j;
        const float fx = gx - (float)i, fy = gy - (float)j, q = w->pw[k];
        out[j * nx + i] += q * (1.0f - fx) * (1.0f - fy);
        out[j * nx + i + 1] += q * fx * (1.0f - fy);
        out[(j + 1) * nx + i] += q * (1.0f - fx) * fy;
        out[(j + 1) * nx + i + 1] += q * fx * fy;
    }
}

/* Carries fresh probes over the periods (no noise) and forms their gain a
 * period; returns its rms over the cells of rho > 0 relative to their mean rho. */
static float measure_gain(gf_mixer *m, const gf_mix_restore_desc *r, const restore_work *w)
{
    const int n = place_probes(m, r->rho, r->lattice, w);
    deposit(m, w, n, w->dep0);
    (void)gf_mix_advect(m, w->px, w->py, n, &(gf_mix_advect_desc){ .t0 = 0.0, .periods = r->periods,
                                                                   .steps = r->steps, .noise = 0 });
    deposit(m, w, n, w->dep);
    const int cells = m->nx * m->ny;
    double s2 = 0.0, sr = 0.0;
    int filled = 0;
    for (int c = 0; c < cells; ++c) {
        w->gain[c] = (w->dep[c] - w->dep0[c]) / (float)r->periods;
        if (!(r->rho[c] > 0.0f)) continue;
        s2 += (double)w->gain[c] * w->gain[c];
        sr += r->rho[c];
        ++filled;
    }
    return filled && sr > 0.0 ? (float)(sqrt(s2 / filled) / (sr / filled)) : 0.0f;
}

gf_status gf_mix_restore_density(gf_mixer *m, const gf_mix_restore_desc *r, void *work, size_t size,
                                 gf_mix_restore_report *rep, gf_fault *where)
{
    if (rep) *rep = (gf_mix_restore_report){ 0.0f, 0.0f, 0, 0 };
    if (!ready(m)) return fault(where, GF_ERR_ARG, "mixer", -1, "a built mixer (gf_mix_init or gf_mix_build_finish)");
    if (!r) return fault(where, GF_ERR_ARG, "desc", -1, "a description (NULL given)");
    if (!r->rho) return fault(where, GF_ERR_ARG, "rho", -1, "an array of nx ny floats (NULL given)");
    if (!lattice_ok(r->lattice)) return fault(where, GF_ERR_ARG, "lattice", -1, "an integer in 1 .. 16");
    if (r->periods < 1 || r->periods > 1000) return fault(where, GF_ERR_ARG, "periods", -1, "an integer in 1 .. 1000");
    if (r->rounds < 0 || r->rounds > 100) return fault(where, GF_ERR_ARG, "rounds", -1, "an integer in 0 .. 100");
    if (r->steps < 1 || r->steps > 1000000) return fault(where, GF_ERR_ARG, "steps", -1, "an integer in 1 .. 1000000");
    const int nx = m->nx, ny = m->ny, cells = nx * ny;
    gf_status s = check_array(r->rho, cells, 1, "rho", where);
    if (s != GF_OK) return s;
    double tot = 0.0;
    for (int c = 0; c < cells; ++c) tot += r->rho[c];
    if (!(tot > 0.0)) return fault(where, GF_ERR_ARG, "rho", -1, "a density > 0 in some cell");
    if (!work) return fault(where, GF_ERR_ARG, "work", -1, "a buffer of gf_mix_restore_bytes() bytes (NULL given)");
    gf_arena a = gf_arena_make(work, size);
    restore_work w;
    restore_layout(&a, &w, nx, ny, r->lattice);
    if (a.overflow || !w.rv) return fault(where, GF_ERR_CAPACITY, "size", -1, "a buffer of gf_mix_restore_bytes() bytes");

    float g = measure_gain(m, r, &w);
    gf_mix_restore_report out = { g, g, 0, 0 };
    const float ip = 1.0f / m->period;
    for (int round = 0; round < r->rounds && g > 0.0f; ++round) {
        /* div(rho_f grad psi) = gain / period: the added flux carries the gain off */
        for (int c = 0; c < cells; ++c) w.gain[c] *= ip;
        memcpy(w.ru, m->mru, sizeof(float) * (size_t)(nx + 1) * ny);
        memcpy(w.rv, m->mrv, sizeof(float) * (size_t)nx * (ny + 1));
        out.iterations += gf__mix_solve_potential(m, w.ru, w.rv, w.gain, w.phi, w.p, w.aq);
        gf__mix_add_gradient(m, w.phi, 1.0f);
        const float g1 = measure_gain(m, r, &w);
        if (!(g1 < g)) {                      /* no better: taken back */
            gf__mix_add_gradient(m, w.phi, -1.0f);
            break;
        }
        g = g1;
        out.rounds = round + 1;
    }
    out.gain_after = g;
    if (rep) *rep = out;
    return fault(where, GF_OK, NULL, -1, NULL);
}
