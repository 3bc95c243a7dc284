/*
 * Private layout of the DEM solver. Everything lives in the caller's buffer.
 *
 * Particles are stored as structure of arrays of length np (n real particles
 * plus ghosts, padded to a multiple of GF_W). Ghosts sit far outside the
 * container with zero radius: padded pair slots point at them and never touch.
 * Slots are renumbered in cell order at every rebuild; id[] and slot[] map
 * between slots and the particle numbers the caller gave. The array pointers
 * below change at a rebuild (the buffers rotate), never their number.
 *
 * The neighbour list is a half list of pairs (i < j) with skin, sorted by i,
 * with per-pair tangential-spring history (hx, hy). It is double-buffered so
 * a rebuild carries the history of surviving pairs from the old list.
 * The incidence table gives, for every particle, its pairs in ascending pair
 * order (with a sign: + for i, - for j), at most K = scene.neighbors of them,
 * so that forces are summed per particle in a fixed order whatever the number
 * of threads or the SIMD width.
 */
#ifndef GF_DEM_INTERNAL_H
#define GF_DEM_INTERNAL_H

#include "granflow/dem.h"
#include "granflow/config.h"
#include "../core/floatw.h"
#include "../core/rng.h"
#include <stdatomic.h>

enum { GF_WALL_FLOOR = 0, GF_WALL_LEFT, GF_WALL_RIGHT, GF_WALL_LID, GF_WALLS };

typedef struct gf_pairs {
    int32_t *i, *j;        /* particle indices, i < j */
    float *meff;           /* m_i m_j / (m_i + m_j) */
    float *ri, *rj;        /* radii of i and j */
    float *hx, *hy;        /* tangential spring xi */
    int32_t *start, *stop; /* n: the pairs [start, stop) of which particle i is the first */
} gf_pairs;

/* The positions and velocities one step reads (cur) or writes (nxt). */
/* xv: the same x, y, vx, vy side by side (4 floats a slot; GF_NEAR builds,
 * NULL otherwise), derived: packed at the start of every call
 * (gf_dem_pack) and after a rebuild, and written by the step with the rest,
 * so that the contact kernel reads a second disk's four values with one
 * load. */
typedef struct gf_pstate { float *x, *y, *vx, *vy, *w, *xv; } gf_pstate;

#define GF_MAX_THREADS 64

/* Rows of a monodisperse instance's per-particle constants (gf_dem.mono_row). */
enum { GF_ROW_R, GF_ROW_M, GF_ROW_HDTM, GF_ROW_HDTI, GF_ROW_Q };

/* What each worker reports from its share of a phase (one cache line each). */
/* A float pair hi + lo (|lo| at most half an ulp of hi) holding a sum to
 * about 48 bits with float arithmetic alone (Knuth's two-sum, then
 * Dekker's fast two-sum to renormalize); exact in a double. */
typedef struct gf_ff { float hi, lo; } gf_ff;

static inline gf_ff gf_ff_norm(float s, float e)
{
    const float h = s + e;
    return (gf_ff){ h, e - (h - s) };
}

/* a + b, b a float pair too (a float: { b, 0 }) */
static inline gf_ff gf_ff_add(gf_ff a, gf_ff b)
{
    const float s = a.hi + b.hi, bb = s - a.hi;
    const float e = (a.hi - (s - bb)) + (b.hi - bb);
    return gf_ff_norm(s, e + (a.lo + b.lo));
}

static inline double gf_ff_double(gf_ff a) { return (double)a.hi + (double)a.lo; }

/* the pair nearest a double (the inverse of gf_ff_double for a normalized pair) */
static inline gf_ff gf_ff_of(double v)
{
    const float h = (float)v;
    return (gf_ff){ h, (float)(v - (double)h) };
}

typedef struct gf_worker_out {
    _Alignas(64) float max_overlap;
    float max_disp_sq;
    int contacts;
    int finite;
    int yields;      /* times the worker handed its core back at the step barrier before */
    int chained;     /* the figures' sums over chunks 0 .. chained - 1 (gf_pass_out) */
    gf_ff ke, kr, my;
} gf_worker_out;

/* The arrays a step touches (of 4 KiB and more) are kept a page apart in a
 * build that runs teams on threads, for scenes whose particle arrays are a
 * page or more (dem.c, layout; 1024 disks on): a core's hardware
 * prefetcher streams a few lines past the end of what it reads, though not
 * into the next page, and with the arrays end to end the lines past one
 * array's end (the last worker's band) are the next array's first ones
 * (worker 0's band). Worker 1's streams then pulled worker 0's lines to
 * its core every step, and worker 0's writes to them waited for them to
 * come back: two workers on vshake-2000 took 2.42 to 2.49 s where they
 * take 2.22 (one worker 2.66 s either way; bench/README.md). Each gap is
 * staggered by a line an array, so that the arrays' starts do not all fall
 * on the same cache sets. A build without threads packs the arrays. */
#ifdef GF_HAVE_PTHREADS
#define GF_DEM_GAP 4096
#else
#define GF_DEM_GAP 0
#endif

/* The hand-back score past which a team leaves its call (see step.c). */
#define GF_LEAVE_AT 400

/* Spins a worker has waited at barriers, published on a line of its own. */
typedef struct gf_wait { _Alignas(64) long spins; } gf_wait;

/* Shares of the workers, as boundaries in 1/GF_CUT_ONE of the work. */
#define GF_CUT_ONE 65536

/* Epoch barrier over C11 atomics: every worker publishes how many barriers it
 * has reached on a cache line of its own and waits until all others have
 * reached as many. No system call, no clock; one line transfer per pair of
 * workers, which halves the latency of a shared counter on two cores. */
typedef struct gf_epoch { _Alignas(64) _Atomic long v; } gf_epoch;
typedef struct gf_barrier {
    gf_epoch epoch[GF_MAX_THREADS];
    int n;
    void (*yield)(void);   /* called while waiting long; NULL: spin only */
} gf_barrier;

/* What a stepping call may change, as it was when the call began
 * (gf_dem_team_begin), so that a failed call puts it all back: the
 * per-particle state, the springs and pair forces of the live entries and
 * the figures, copied at every call; the particle order and radii, masses
 * and rebuild positions only once the call changes the layout (a rebuild or
 * a relayout), since then the live list is built again from them
 * (gf_dem_relist). */
enum { GF_UNDO_X, GF_UNDO_Y, GF_UNDO_VX, GF_UNDO_VY, GF_UNDO_W, GF_UNDO_FX, GF_UNDO_FY, GF_UNDO_TQ,
       GF_UNDO_XLO, GF_UNDO_YLO, GF_UNDO_WALL, GF_UNDO_PART = GF_UNDO_WALL + GF_WALLS };
typedef struct gf_dem_undo {
    float *part[GF_UNDO_PART];         /* np each */
    float *hx, *hy, *pfx, *pfy, *ptq;  /* cap_pairs each; entries of them in use */
    int32_t *id;                       /* np; with the five below: saved on a layout change */
    float *r, *m, *hdtm, *hdti, *x0, *y0;
    int entries;
    int layout_saved;                  /* the call changed the layout; the arrays above hold the old one */
    gf_status refused;                 /* the state at the call's start was not finite */
    long step, rebuilds, driven_steps;
    int need_rebuild, forces_valid, contacts, npairs, seg_team, cut_step;
    gf_ff ke, ke_rot, sum_ke, sum_com_y;
    float com_y;
    float max_overlap;
    int cut_frac[GF_MAX_THREADS + 1], cut_sign[GF_MAX_THREADS + 1];
    long wait_mark[GF_MAX_THREADS];
} gf_dem_undo;

struct gf_dem {
    gf_scene scene;
    int n;                 /* real particles */
    int np;                /* padded particle count (multiple of GF_W) */
    int cap_pairs;         /* pair capacity (multiple of GF_W) */

    /* particle state */
    float *x, *y, *vx, *vy, *w;
    float *r, *m, *hdtm, *hdti;  /* radius, mass, dt/(2m), dt/(2I); NULL when mono */
    float *fx, *fy, *tq;         /* w, w_alt, tq, hdti (and ptq) are NULL without spin */
    float *x0, *y0;              /* positions at the last rebuild */
    float *xlo, *ylo;            /* rounding error carried by the drift */
    float *wall_h[GF_WALLS];     /* per-particle wall spring (scalar along the wall); NULL without history */
    float *x_alt, *y_alt, *vx_alt, *vy_alt, *w_alt; /* the other buffer: a step reads one, writes the other */
    float *xv, *xv_alt;          /* x, y, vx, vy side by side, of each buffer (see gf_pstate) */
    int32_t *id;                 /* particle held by slot k (rebuilds renumber the slots) */
    int32_t *slot;               /* slot of particle p: slot[id[k]] = k */
    float *sort_x, *sort_y, *sort_r; /* rebuild: positions and radii in the new order; spares after */

    /* neighbour list, laid out for a team of seg_team workers: worker t
     * computes the entries [seg_lo[t], seg_hi[t]) and owns the particles
     * [part_lo[t], part_hi[t]); its entries are the pairs that touch its
     * particles, in the order of the whole list (pairs across a boundary are
     * held, and computed, by both workers). Entries [seg_lo[t], seg_own[t])
     * are pairs whose first particle another worker owns. */
    gf_pairs pairs[2];
    int cur;               /* which pairs[] is live */
    int npairs;            /* distinct pairs */
    int seg_team;
    int seg_lo[GF_MAX_THREADS], seg_own[GF_MAX_THREADS], seg_hi[GF_MAX_THREADS];
    int part_lo[GF_MAX_THREADS], part_hi[GF_MAX_THREADS];
    int cut_frac[GF_MAX_THREADS + 1]; /* shares of the pass and pair cost, 1/GF_CUT_ONE */
    int cut_step;                     /* how far a boundary moves at the next rebuild */
    int cut_sign[GF_MAX_THREADS + 1]; /* direction of its last move */
    long wait_mark[GF_MAX_THREADS];   /* waits of each worker at the last rebuild */
    float *pfx, *pfy, *ptq;/* per-pair force on i and torque factor */
    float *pf4;            /* the same side by side, 4 floats an entry: pfx, pfy, ptq (0 without spin), 0
                            * (GF_NEAR builds; NULL otherwise); written with them by the contact kernel, so
                            * that the pass reads an entry's three with one load */
    /* incidence, transposed for GF_W-wide gathers: slot k of particle i is
     * at [(i / GF_W) K + k] GF_W + i % GF_W, K = scene.neighbors */
    int inc_k;
    int32_t *inc_t;        /* np K: pair index */
    float *inc_sign_t;     /* np K: +1 where the particle is i, -1 where it is j */
    float *inc_cnt;        /* np: slots in use (as float, for lane compares) */
    int32_t *chunk_kmax;   /* np / GF_W: largest count in the chunk */
    /* The same sums in two runs (gf_dem_pass_plan; derived from the table,
     * never saved): a particle's slots are first the entries where it is
     * the second disk (sign -1), read through the table (from pf4), then
     * those where it is the first,
     * which are consecutive entries (the list is grouped by first disk), so
     * the first-disk entries of a chunk lie in a few aligned vectors, read
     * from a window of 4 GF_W entries instead of gathered. Same slots, same
     * order, same operations: the same bits. */
    float *inc_nj;         /* np: leading second-disk slots */
    int32_t *inc_irel;     /* np: first first-disk entry, from the chunk's window start */
    int32_t *chunk_split;  /* 4 np / GF_W: largest second-disk and first-disk counts, window start (-1: one run)
                            * and its vectors (1 .. 4);
                            * these three NULL in a build without window reads (GF_NEAR 0) */
    int32_t *chunk_cost;   /* np / GF_W + 1: prefix sum of the pass cost of the chunks */

    /* cell list */
    int ncx, ncy;
    float cell_inv;        /* 1 / cell edge */
    float grid_x0, grid_y0;
    int32_t *cell_start;   /* ncx ncy + 1 */
    int32_t *cell_idx;     /* n */
    int32_t *pcell;        /* n: cell of every particle */

    /* What the kernels of this instance carry, fixed at init from the scene
     * and the build (gf_dem_scene_spin, gf_dem_scene_mono): without spin no
     * spins, torques or dt/(2I); a monodisperse instance no per-particle or
     * per-pair radius, mass, dt/(2m) or m_eff, but the constants below, and
     * for the particle pass rows of GF_W lanes by chunk kind (gf_dem_row). */
    int spin, mono;
    float mono_r, mono_m, mono_meff, mono_hdtm, mono_hdti;
    _Alignas(64) float mono_row[3][GF_ROW_Q][GF_W];

    /* constants */
    float kn, gn, kt, gt, mu, dt, g;
    float mu_settle;       /* friction of the settling steps (mu unless the scene says) */
    float half_skin_sq, skin;
    float lid_y;           /* rest height of the lid, 0 without lid */
    float width;           /* of the container */
    float blowup_overlap;  /* diameter_min / 4: past it a run let past the dt limit has blown up */
    /* drive, in float and integers only (gf_dem_walls_at): amplitude A,
     * A omega, the phase a step advances in units of 2^-64 period, and for
     * taps the steps of a cycle and of its motion */
    float amp, amp_w;
    uint64_t phase_inc;
    long cycle_steps, motion_steps;
    long settle_steps;

    /* time and figures: written by worker 0 every step, so kept off the cache
     * lines of the read-mostly fields above (other workers read those) */
    _Alignas(64) long step;
    long rebuilds;
    int need_rebuild;
    int forces_valid;      /* f holds the forces of the current state */
    int contacts;
    /* the step's figures in float only (the step has no double arithmetic,
     * for cores whose FPU is single precision): sums as float pairs */
    gf_ff ke, ke_rot;
    float com_y;
    double total_mass;
    float inv_mass;            /* 1 / total_mass */
    gf_ff sum_ke, sum_com_y;   /* over driven steps */
    long driven_steps;
    _Alignas(64) float *chunk_sums[2]; /* by step parity, 3 per GF_W particles: ke, ke_rot, m y */

    /* workers */
    gf_barrier barrier;
    int team;                  /* workers of the current gf_dem_step_worker call */
    int team_forces_valid, team_need_rebuild, team_relayout; /* flags as the call began */
    int team_may_leave;        /* the team may end the call early when its waits outgrow its work */
    long team_left;            /* steps the last call's team left to one worker (0: none) */
    int solo_calls;            /* gf_dem_step_threads: calls still to run on one worker */
    int solo_backoff;          /* the last such count (doubled while teams keep leaving) */
    int leave_at;              /* the hand-back score past which a team leaves (GF_LEAVE_AT; tests lower it) */
    long solo_steps;           /* steps gf_dem_step_threads ran on one worker for a busy machine */
    _Alignas(64) _Atomic int fail; /* gf_status set by any worker */
    gf_worker_out wout[3][GF_MAX_THREADS]; /* by step parity; [2] for the first forces of a call */
    gf_wait waited[GF_MAX_THREADS];
    float max_overlap;
    gf_dem_undo undo;
};

/* step.c: the rest of a call whose team left early (team_left steps), on
 * one worker; a failure puts back the state of the call's start, kept by
 * the team's gf_dem_team_begin (no new copy is taken) */
gf_status gf_dem_team_carry_on(gf_dem *d, long nsteps);

/* neighbor.c: rebuild (renumbering the particles) laid out for nt workers */
gf_status gf_dem_rebuild(gf_dem *d, int nt);
/* the live list laid out again for nt workers, without renumbering */
gf_status gf_dem_relayout(gf_dem *d, int nt);
/* the live list built again at x0, y0 in the present order (see neighbor.c) */
gf_status gf_dem_relist(gf_dem *d, int nt);
/* the two runs of the particle pass from the incidence table (inc_nj,
 * inc_irel, chunk_split); a chunk whose slots are not in that form, or whose
 * first-disk entries do not fit a window, is summed in one run */
void gf_dem_pass_plan(gf_dem *d);

/* dem.c: the state at the start of a call, kept and put back (gf_dem_undo).
 * save: GF_ERR_NANINF (nothing kept, nothing changed) when a position,
 * velocity, spin, radius or stored force is not finite; layout: before a
 * rebuild or relayout (worker 0); restore: after a failed call, by worker 0
 * once every worker has stopped. */
gf_status gf_dem_undo_save(gf_dem *d);
void gf_dem_undo_layout(gf_dem *d);
void gf_dem_undo_restore(gf_dem *d);
/* current state of the particle arrays */
static inline gf_pstate gf_dem_cur(const gf_dem *d)
{
    gf_pstate s = { d->x, d->y, d->vx, d->vy, d->w, d->xv };
    return s;
}
static inline gf_pstate gf_dem_alt(const gf_dem *d)
{
    gf_pstate s = { d->x_alt, d->y_alt, d->vx_alt, d->vy_alt, d->w_alt, d->xv_alt };
    return s;
}

/* contact.c: pair forces over list entries [p0, p1), multiples of GF_W, at
 * the state cur. Returns the largest overlap seen and adds the number of
 * touching pairs. */
float gf_dem_pair_forces(gf_dem *d, const gf_pstate *cur, int p0, int p1, float mu, int *contacts);

/* Whether the pairs of a scene keep tangential springs: with friction (while
 * settling or driven), or when the general kernel is asked for; never in a
 * build without friction. */
static inline int gf_dem_scene_history(const gf_scene *s)
{
    return GF_HAVE_FRICTION && (s->mu > 0.0 || gf_scene_settle_mu(s) > 0.0 || s->general_kernel);
}

/* Whether an instance of the scene keeps spins: rotation built in and a
 * tangential law that can turn the disks (the pairs keep springs). Without
 * them every torque is zero and spins never change. */
static inline int gf_dem_scene_spin(const gf_scene *s) { return GF_HAVE_ROTATION && gf_dem_scene_history(s); }

/* Whether an instance of the scene has one radius for every particle: a
 * build without polydispersity, or equal diameters unless the general
 * kernel is asked for. */
static inline int gf_dem_scene_mono(const gf_scene *s)
{
    return !GF_HAVE_POLYDISPERSE || (s->diameter_min == s->diameter_max && !s->general_kernel);
}

/* Per-particle values of slot k whatever the instance keeps (ghosts, the
 * slots from n on, have radius and mass 0). */
/* (a build without polydispersity or spins folds the tests: the arrays are
 * never there) */
#define GF_DEM_CAN_SPIN (GF_HAVE_FRICTION && GF_HAVE_ROTATION)
static inline float gf_dem_r(const gf_dem *d, int k)
{
    return GF_HAVE_POLYDISPERSE && d->r ? d->r[k] : (k < d->n ? d->mono_r : 0.0f);
}
static inline float gf_dem_m(const gf_dem *d, int k)
{
    return GF_HAVE_POLYDISPERSE && d->m ? d->m[k] : (k < d->n ? d->mono_m : 0.0f);
}
static inline float gf_dem_w(const gf_dem *d, int k) { return GF_DEM_CAN_SPIN && d->w ? d->w[k] : 0.0f; }
static inline float gf_dem_meff(const gf_dem *d, const gf_pairs *P, int p)
{
    return GF_HAVE_POLYDISPERSE && P->meff ? P->meff[p] : d->mono_meff;
}

/* GF_W values of a per-particle array from slot base on: the array's own,
 * or for a monodisperse instance the row of constant q for the chunk's kind
 * (all real, real then ghosts, all ghosts). */
static inline const float *gf_dem_row(const gf_dem *d, const float *arr, int q, int base)
{
    if (GF_HAVE_POLYDISPERSE && arr) return arr + base;
    const int kind = base + GF_W <= d->n ? 0 : (base >= d->n ? 2 : 1);
    return d->mono_row[kind][q];
}

/* integrate.c */
typedef struct gf_wall_state {
    float floor_y, lid_y, left_x, right_x;   /* positions */
    float vx, vy;                            /* velocity of the moving walls */
    int moving_vertical;                     /* 1: floor and lid move, 0: side walls */
    float mu;                                /* the step's friction: settle_mu while settling */
} gf_wall_state;

gf_wall_state gf_dem_walls_at(const gf_dem *d, long step);

/* Sums forces of particles [a, b) (multiples of GF_W), adds walls and gravity;
 * then, if kick != 0, the closing half kick; if drift != 0 the opening half
 * kick of the next step and the drift. Reads cur; when kick or drift, writes
 * the whole new state of [a, b) to nxt; the figures go to chunk_sums[par]
 * (par -1: no figures, for a step whose figures nobody reads). */
typedef struct gf_pass_out {
    float max_overlap;       /* wall overlaps */
    float max_disp_sq;       /* largest squared displacement since the rebuild */
    int finite;
    /* a pass from slot 0 on: its chunks' figures summed as take_figures
     * (step.c) sums them, chunk by chunk in index order, over chunks
     * 0 .. chained - 1, so that worker 0 sums only the rest after the
     * barrier; chained 0 and the sums 0 otherwise */
    int chained;
    gf_ff ke, kr, my;
} gf_pass_out;

gf_pass_out gf_dem_particle_pass(gf_dem *d, const gf_pstate *cur, const gf_pstate *nxt, int a, int b,
                                 const gf_wall_state *ws, int kick, int drift, int par);

/* The current state's x, y, vx, vy side by side into xv (nothing where the
 * build keeps no xv) */
void gf_dem_pack(gf_dem *d);

/* Opening kick and drift from stored forces over [a, b), cur to nxt; returns
 * the largest squared displacement since the rebuild. */
float gf_dem_open_drift(gf_dem *d, const gf_pstate *cur, const gf_pstate *nxt, int a, int b);



#endif
