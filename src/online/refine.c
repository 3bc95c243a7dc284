/*
 * Refinement of the tabulated mixing estimate in ticks of bounded work (see
 * granflow/refine.h): drive the calibrated model, record one period as
 * phase frames (sampled at the frame centres, (k + 1/2) T / F, where the
 * mixer reads them), build the mixer, then follow tracers period by period.
 *
 * Everything lives in the caller's buffer: the refiner, the model, the
 * frames (vx, vy, phi per frame and cell), the mixer, the tracers and their
 * two colourings.
 */
#include <math.h>
#include <string.h>
#include "granflow/refine.h"
#include "../core/arena.h"

#define MIX_CHUNK 2048   /* tracers advanced by one call at most */
/* bounds of the pieces, in units a cell or a tracer (see below) */
#define RECORD_UNITS 2L
#define BUILD_START_UNITS 2L
#define BUILD_FRAME_UNITS 8L
#define BUILD_FINISH_UNITS 10L
#define BUILD_TRACER_UNITS 8L   /* a tracer's seed, two colours and two indices */
#define INDEX_UNITS 4L          /* a tracer's share of the two indices after a period */

static long tracer_step_units(const gf_refiner *r);

struct gf_refiner {
    gf_refine_config c;
    gf_hydro_config model;       /* with the estimate's parameters */
    gf_hydro *h;
    float *fvx, *fvy, *fphi;     /* frames x cells */
    float *scratch;              /* cells */
    gf_mixer *mix;
    size_t mix_bytes;
    void *mix_buf;
    float *x, *y;
    uint8_t *col_lr, *col_tb;
    float diffusivity;
    int cells, steps;
    int frame;                   /* next frame to record */
    int built;                   /* the build's frames taken, frames + 1 after its finish */
    int tracer_done;             /* tracers through the present step */
    int step;                    /* the present step of the period */
    gf_refine_status st;
};

gf_refine_config gf_refine_config_defaults(const gf_hydro_config *model)
{
    gf_refine_config c;
    memset(&c, 0, sizeof c);
    if (model) c.model = *model;
    c.settle_periods = 4;
    c.frames = 20;
    c.tracers = 4000;
    c.max_periods = 400;
    c.steps_per_period = 0;
    c.lacey_target = 0.9f;
    c.sample_cell = model && model->nx > 0 ? 2.5f * (float)(model->width / model->nx) : 1.0f;
    c.rho_min = 0.05f;
    c.noise = 1;
    c.seed = 1;
    return c;
}

/* The flow description of a refiner's frames (arrays may be NULL: planning). */
static gf_mix_flow_desc flow_of(const gf_refine_config *c, const gf_hydro_config *m, const float *vx, const float *vy,
                            const float *phi, float diffusivity)
{
    gf_mix_flow_desc d;
    memset(&d, 0, sizeof d);
    d.nx = m->nx;
    d.ny = m->nz;
    d.frames = c->frames;
    d.cx = (float)(m->width / m->nx);
    d.cy = (float)(m->height / m->nz);
    d.period = (float)m->period;
    d.vx = vx; d.vy = vy; d.rho = phi;
    d.rho_min = c->rho_min;
    d.diffusivity = diffusivity;
    d.sample_cell = c->sample_cell;
    d.seed = c->seed;
    /* no projection: the model's mass update is conservative, so its flow
     * keeps the bed's density by construction (the projection is for flows
     * sampled from particles), and the build stays one short piece */
    d.project = 0;
    d.interp = GF_MIX_CONSERVATIVE;
    return d;
}

static int config_ok(const gf_refine_config *c)
{
    return c->settle_periods >= 1 && c->settle_periods <= 100000 && c->frames >= 4 && c->frames <= 1000 &&
           c->tracers >= 100 && c->tracers <= 10000000 && c->max_periods >= 1 && c->max_periods <= 1000000 &&
           c->steps_per_period >= 0 && c->steps_per_period <= 100000 && c->lacey_target > 0.0f &&
           c->lacey_target < 1.0f && isfinite(c->fill_height) && c->fill_height > 0.0f &&
           c->fill_height <= (float)c->model.height && isfinite(c->fill_phi) && c->fill_phi > 0.0f &&
           c->fill_phi < 1.0f && isfinite(c->rho_min) && c->rho_min >= 0.0f && (c->noise == 0 || c->noise == 1);
}

static void layout(gf_arena *a, gf_refiner **out, const gf_refine_config *c, size_t hydro_bytes, size_t mix_bytes)
{
    const size_t cells = (size_t)c->model.nx * c->model.nz, fc = cells * (size_t)c->frames;
    const size_t n = (size_t)c->tracers;
    gf_refiner *r = GF_TAKE(a, gf_refiner, 1);
    void *hb = gf_arena_take(a, hydro_bytes);
    float *fvx = GF_TAKE(a, float, fc), *fvy = GF_TAKE(a, float, fc), *fphi = GF_TAKE(a, float, fc);
    float *scratch = GF_TAKE(a, float, cells);
    void *mb = gf_arena_take(a, mix_bytes);
    float *x = GF_TAKE(a, float, n), *y = GF_TAKE(a, float, n);
    uint8_t *lr = GF_TAKE(a, uint8_t, n), *tb = GF_TAKE(a, uint8_t, n);
    *out = r;
    if (!r || a->overflow) return;
    r->h = hb;   /* placed by gf_hydro_init */
    r->fvx = fvx; r->fvy = fvy; r->fphi = fphi; r->scratch = scratch;
    r->mix_buf = mb; r->mix_bytes = mix_bytes;
    r->x = x; r->y = y; r->col_lr = lr; r->col_tb = tb;
}

/* The model with the setting's drive and the estimate's parameters. */
static gf_hydro_config model_of(const gf_refine_config *c, const gf_env_estimate *e)
{
    gf_hydro_config m = c->model;
    m.gamma = e->gamma;
    m.period = e->period;
    if (m.drive == GF_SCENE_DRIVE_NONE) m.drive = GF_SCENE_DRIVE_VERTICAL;
    m.p0 = e->value[GF_ENV_P0];
    m.rho_c = e->value[GF_ENV_RHO_C];
    m.c = e->value[GF_ENV_C];
    m.eta0 = m.zeta0 = e->value[GF_ENV_ETA0];
    for (int w = 0; w < 4; ++w)
        if (m.wall[w] == GF_HYDRO_NAVIER) m.slip[w] = e->value[GF_ENV_SLIP];
    return m;
}

static int estimate_ok(const gf_env_estimate *e)
{
    for (int q = 0; q < GF_ENV_NQ; ++q)
        if (!isfinite(e->value[q])) return 0;
    return isfinite(e->gamma) && isfinite(e->period) && e->period > 0.0f && e->value[GF_ENV_DIFF] >= 0.0f;
}

size_t gf_refine_bytes(const gf_refine_config *c)
{
    if (!c || !config_ok(c)) return 0;
    const size_t hb = gf_hydro_bytes(&c->model);
    const gf_mix_flow_desc d = flow_of(c, &c->model, NULL, NULL, NULL, 0.0f);
    const size_t mb = gf_mix_bytes_plan(&d);
    if (!hb || !mb) return 0;
    gf_arena a = gf_arena_plan();
    gf_refiner *r;
    layout(&a, &r, c, hb, mb);
    return gf_arena_bytes(&a);
}

gf_status gf_refine_init(gf_refiner **out, const gf_refine_config *c, const gf_env_estimate *e, void *buf,
                         size_t size)
{
    if (!out || !c || !e || !buf) return GF_ERR_ARG;
    *out = NULL;
    if (!config_ok(c) || !estimate_ok(e)) return GF_ERR_ARG;
    const gf_hydro_config m = model_of(c, e);
    if (gf_hydro_check(&m, NULL) != GF_OK) return GF_ERR_ARG;
    const size_t hb = gf_hydro_bytes(&m);
    const float diff = c->noise && GF_HAVE_NOISE ? e->value[GF_ENV_DIFF] : 0.0f;
    const gf_mix_flow_desc d = flow_of(c, &m, NULL, NULL, NULL, diff);
    const size_t mb = gf_mix_bytes_plan(&d);
    if (!hb || !mb) return GF_ERR_ARG;
    gf_arena a = gf_arena_make(buf, size);
    gf_refiner *r;
    layout(&a, &r, c, hb, mb);
    if (!r || a.overflow) return GF_ERR_CAPACITY;
    gf_hydro *h;
    gf_status st = gf_hydro_init(&h, &m, r->h, hb);
    if (st != GF_OK) return st;
    r->h = h;
    r->c = *c;
    r->model = m;
    r->diffusivity = diff;
    r->cells = m.nx * m.nz;
    r->mix = NULL;
    r->steps = 0;
    r->frame = 0;
    r->built = 0;
    r->tracer_done = 0;
    r->step = 0;
    memset(&r->st, 0, sizeof r->st);
    r->st.phase = GF_REFINE_SETTLE;
    r->st.cycles_lr = r->st.cycles_tb = -1.0f;
    {
        /* the largest piece: with this budget no tick stalls */
        const long cells = r->cells, tr = c->tracers;
        long most = (GF_HYDRO_PASSES_RKL_BEGIN > GF_HYDRO_PASSES_END ? GF_HYDRO_PASSES_RKL_BEGIN : GF_HYDRO_PASSES_END);
        most = (most + RECORD_UNITS) * cells;
        const long b = BUILD_FINISH_UNITS * cells, t = BUILD_TRACER_UNITS * tr, m = cells + tracer_step_units(r);
        if (b > most) most = b;
        if (t > most) most = t;
        if (m > most) most = m;
        if (INDEX_UNITS * tr > most) most = INDEX_UNITS * tr;
        r->st.min_budget = most;
    }
    /* the start: a flat bed */
    const double dz = m.height / m.nz;
    for (int k = 0; k < m.nz; ++k)
        for (int i = 0; i < m.nx; ++i)
            r->scratch[k * m.nx + i] = (k + 0.5) * dz < c->fill_height ? c->fill_phi : (float)m.rho_floor;
    st = gf_hydro_set_density(h, r->scratch);
    if (st != GF_OK) return st;
    *out = r;
    return GF_OK;
}

/* Time at which the present phase of the model ends (settle) or the next
 * frame is sampled (record). */
static double model_target(const gf_refiner *r)
{
    const double T = r->model.period;
    if (r->st.phase == GF_REFINE_SETTLE) return r->c.settle_periods * T;
    return r->c.settle_periods * T + (r->frame + 0.5) * T / r->c.frames;
}

/* Frame k from the model's present state: cell-centre velocity and phi. */
static void record_frame(gf_refiner *r, int k)
{
    const int nx = r->model.nx, nz = r->model.nz;
    float *vx = r->fvx + (size_t)k * r->cells, *vy = r->fvy + (size_t)k * r->cells;
    gf_hydro_copy_density(r->h, r->fphi + (size_t)k * r->cells);
    for (int iz = 0; iz < nz; ++iz)
        for (int ix = 0; ix < nx; ++ix) {
            double u, w;
            gf_hydro_cell_velocity(r->h, ix, iz, &u, &w);
            vx[iz * nx + ix] = (float)u;
            vy[iz * nx + ix] = (float)w;
        }
}

/* The model towards the target time (the end of settling or the next
 * frame), in the pieces of gf_hydro_advance_within: a pass over the cells
 * is a unit a cell, and an RKL2 super-step is cut between its stages, so
 * no piece costs more than GF_HYDRO_PASSES_RKL_BEGIN units a cell however
 * stiff the model. 1: the target was reached; 0: the budget ran out (the
 * rest goes on at the next tick); -1 with *err: the model failed. */

static int model_work(gf_refiner *r, long *left, gf_status *err)
{
    const double target = model_target(r);
    const long cells = r->cells;
    long passes = 0;
    /* a frame's record (density and cell velocities) costs RECORD_UNITS a
     * cell when the target is reached: kept back from the model's share */
    const long keep = r->st.phase == GF_REFINE_RECORD ? RECORD_UNITS : 0;
    if (*left / cells < keep) { r->st.next_work = (keep + gf_hydro_next_passes(r->h, target)) * cells; return 0; }
    gf_status st = gf_hydro_advance_within(r->h, target, *left / cells - keep, &passes);
    *left -= passes * cells;
    r->st.work_tick += passes * cells;
    r->st.next_work = (gf_hydro_next_passes(r->h, target) + keep) * cells;
    if (st == GF_ERR_BUDGET) return 0;
    if (st != GF_OK) { *err = st; return -1; }
    if (r->st.phase == GF_REFINE_SETTLE) {
        r->st.phase = GF_REFINE_RECORD;
    } else {
        record_frame(r, r->frame);
        *left -= keep * cells;
        r->st.work_tick += keep * cells;
        if (++r->frame == r->c.frames) r->st.phase = GF_REFINE_BUILD;
    }
    return 1;
}

/* Bounds of the pieces of the mixer's build (gf_mix_build_*), in units a
 * cell: the start clears the mixer's sums; a frame is copied, its empty
 * cells filled (breadth first), averaged onto the faces and added to the
 * period-mean flux, the largest speed and the seeding weights (about six
 * passes); the finish forms the divergence, the weights and the noise grids
 * (about eight). */

/* Units of one tracer step: an RK4 step of one tracer costs about five
 * model units, seven with the noise kick (measured, bench/bench_online.c:
 * the same nanoseconds per unit in every phase). */
static long tracer_step_units(const gf_refiner *r) { return r->diffusivity > 0.0f ? 7 : 5; }

/* The next piece of the build: the start, the next frame, the finish, or
 * the tracers' start (seeds, colours, indices: a few passes over the
 * tracers). */
static long build_piece_units(const gf_refiner *r)
{
    const long cells = r->cells;
    if (!r->mix) return BUILD_START_UNITS * cells;
    if (r->built < r->c.frames) return BUILD_FRAME_UNITS * cells;
    if (r->built == r->c.frames) return BUILD_FINISH_UNITS * cells;
    return BUILD_TRACER_UNITS * (long)r->c.tracers;
}

/* One piece of the build; 1 when the mixer is ready. */
static gf_status build_piece(gf_refiner *r, int *ready)
{
    const gf_mix_flow_desc d = flow_of(&r->c, &r->model, r->fvx, r->fvy, r->fphi, r->diffusivity);
    gf_status st;
    *ready = 0;
    if (!r->mix) return gf_mix_build_start(&r->mix, &d, r->mix_buf, r->mix_bytes, NULL);
    if (r->built < r->c.frames) {
        st = gf_mix_build_frame(r->mix, &d, NULL);
        if (st == GF_OK) r->built++;
        return st;
    }
    if (r->built == r->c.frames) {
        if ((st = gf_mix_build_finish(r->mix, &d, NULL)) == GF_OK) r->built++;
        return st;
    }
    /* the tracers' start */
    r->steps = r->c.steps_per_period > 0 ? r->c.steps_per_period : gf_mix_steps_per_period(r->mix);
    if (r->steps < 1) r->steps = 1;
    const int n = r->c.tracers;
    if ((st = gf_mix_seed(r->mix, r->x, r->y, n)) != GF_OK) return st;
    if ((st = gf_mix_colour_halves(r->mix, r->x, r->y, n, 0, r->col_lr)) != GF_OK) return st;
    if ((st = gf_mix_colour_halves(r->mix, r->x, r->y, n, 1, r->col_tb)) != GF_OK) return st;
    double l_lr, l_tb, s;
    if ((st = gf_mix_indices(r->mix, r->x, r->y, r->col_lr, n, &l_lr, &s)) != GF_OK) return st;
    if ((st = gf_mix_indices(r->mix, r->x, r->y, r->col_tb, n, &l_tb, &s)) != GF_OK) return st;
    r->st.lacey0_lr = r->st.lacey_lr = (float)l_lr;
    r->st.lacey0_tb = r->st.lacey_tb = (float)l_tb;
    *ready = 1;
    return GF_OK;
}

/* The indices after a completed period; reaching the target is recorded. */
static gf_status indices(gf_refiner *r)
{
    double l_lr, l_tb, s;
    gf_status st = gf_mix_indices(r->mix, r->x, r->y, r->col_lr, r->c.tracers, &l_lr, &s);
    if (st == GF_OK) st = gf_mix_indices(r->mix, r->x, r->y, r->col_tb, r->c.tracers, &l_tb, &s);
    if (st != GF_OK) return st;
    r->st.lacey_lr = (float)l_lr;
    r->st.lacey_tb = (float)l_tb;
    const int p = r->st.periods_mixed;
    if (r->st.cycles_lr < 0.0f && l_lr >= r->c.lacey_target) r->st.cycles_lr = (float)p;
    if (r->st.cycles_tb < 0.0f && l_tb >= r->c.lacey_target) r->st.cycles_tb = (float)p;
    if ((r->st.cycles_lr >= 0.0f && r->st.cycles_tb >= 0.0f) || p >= r->c.max_periods) r->st.phase = GF_REFINE_DONE;
    return GF_OK;
}

static void progress(gf_refiner *r)
{
    const double T = r->model.period, tm = gf_hydro_get_view(r->h).t;
    const double model_end = (r->c.settle_periods + 1) * T;
    /* the model's periods and the tracers' weighed as a third and two thirds */
    double f = tm / model_end / 3.0;
    if (r->st.phase >= GF_REFINE_MIX) f = 1.0 / 3.0 + 2.0 / 3.0 * r->st.periods_mixed / r->c.max_periods;
    if (r->st.phase == GF_REFINE_DONE) f = 1.0;
    r->st.progress = (float)(f > 1.0 ? 1.0 : f);
    r->st.model_time = tm;
}

gf_status gf_refine_tick(gf_refiner *r, long budget, gf_refine_status *out)
{
    if (!r || budget < 0) return GF_ERR_ARG;
    long left = budget;
    gf_status fail = GF_OK;
    r->st.work_tick = 0;
    for (;;) {
        if (r->st.phase == GF_REFINE_SETTLE || r->st.phase == GF_REFINE_RECORD) {
            int k = model_work(r, &left, &fail);
            if (k <= 0) break;
        } else if (r->st.phase == GF_REFINE_BUILD) {
            const long w = build_piece_units(r);
            r->st.next_work = w;
            if (w > left) break;
            int ready;
            if ((fail = build_piece(r, &ready)) != GF_OK) break;
            left -= w;
            r->st.work_tick += w;
            if (ready) r->st.phase = GF_REFINE_MIX;
        } else if (r->st.phase == GF_REFINE_MIX && r->step == r->steps) {
            /* the period is complete: its indices, a piece of their own */
            const long w = INDEX_UNITS * (long)r->c.tracers;
            r->st.next_work = w;
            if (w > left) break;
            r->step = 0;
            r->st.periods_mixed++;
            if ((fail = indices(r)) != GF_OK) break;
            left -= w;
            r->st.work_tick += w;
        } else if (r->st.phase == GF_REFINE_MIX) {
            /* the present step of the period for a chunk of tracers, as
             * many as fit: a piece costs their steps and the step's blends
             * of the frames (a unit a cell) */
            const int n = r->c.tracers - r->tracer_done;
            const long per = tracer_step_units(r), blend = r->cells;
            long fit = (left - blend) / per;
            int k = n < MIX_CHUNK ? n : MIX_CHUNK;
            if (fit < k) k = fit > 0 ? (int)fit : 0;
            r->st.next_work = blend + per;   /* one tracer's step */
            if (k < 1) break;
            const double t0 = (double)r->st.periods_mixed * r->model.period;
            fail = gf_mix_advect_steps(r->mix, r->x + r->tracer_done, r->y + r->tracer_done, k, &(gf_mix_steps_desc){
                    .t0 = t0, .steps = r->steps, .first = r->step, .last = r->step + 1,
                    .noise = r->diffusivity > 0.0f });
            if (fail != GF_OK) break;
            left -= blend + (long)k * per;
            r->st.work_tick += blend + (long)k * per;
            r->tracer_done += k;
            if (r->tracer_done == r->c.tracers) {
                r->tracer_done = 0;
                r->step++;   /* at steps: the indices are next */
            }
        } else {
            break;
        }
    }
    r->st.work_total += r->st.work_tick;
    progress(r);
    if (out) *out = r->st;
    if (fail != GF_OK) return fail;
    return r->st.phase == GF_REFINE_DONE ? GF_OK : GF_ERR_BUDGET;
}
