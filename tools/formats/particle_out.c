/*
 * Particle output of granflow run.
 *
 * Trajectory frames are taken at every step count that is a multiple of
 * --every inside the window [--from, --to] of run time (step x dt, settling
 * included). Rows are in particle order (particle p is slot[p]), so row k of
 * every frame is the same disk: viewers follow it from frame to frame.
 *
 *   extended XYZ (.xyz, .extxyz; OVITO, ASE): per frame a count line, a
 *   comment line of key=value pairs (Lattice, Properties, Time, Step, the
 *   walls' offsets), then "A x y 0 vx vy 0 w r" rows;
 *   legacy VTK (.vtk; ParaView): one POLYDATA file per frame, STEM_NNNNNN.vtk,
 *   points with vertices, radius, spin and velocity as point data;
 *   VTK XML (.vtp; ParaView): the same as STEM_NNNNNN.vtp, and STEM.pvd, the
 *   collection of the frames with their times.
 *
 * Snapshots are PNG pictures at phases p of driven cycles c (1-based): the
 * state at step settle + (c - 1 + p) x steps_per_cycle, disks drawn to scale
 * in the lab frame with the walls where they are at that step.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "args.h"
#include "fileutil.h"
#include "particle_out.h"
#include "raster.h"

const char particle_out_usage[] =
    "--trajectory FILE.xyz|FILE.vtk|FILE.vtp --every N [--from T] [--to T] [--max-trajectory-mb M], "
    "--snapshot-png DIR [--snapshot-phases P,P,...] [--snapshot-cycles A[-B]|all] [--snapshot-colour speed|tag] "
    "[--snapshot-width PX]";

void particle_out_defaults(particle_out_opts *o)
{
    memset(o, 0, sizeof *o);
    o->max_mb = 1024.0;
    o->width_px = 800;
    o->nphases = 4;
    for (int k = 0; k < 4; ++k) o->phases[k] = 0.25 * k;
}

static int parse_phases(particle_out_opts *o, const char *v)
{
    const char *p = v;
    o->nphases = 0;
    while (*p) {
        char *end;
        double t = strtod(p, &end);
        if (end == p || !(t >= 0.0 && t <= 1.0) || (*end && *end != ',') || o->nphases == PO_MAX_PHASES) {
            fprintf(stderr, "granflow run: --snapshot-phases '%s'; accepted: up to %d comma-separated phases of the "
                    "drive cycle in [0, 1], e.g. 0,0.25,0.5,0.75\n", v, PO_MAX_PHASES);
            return -1;
        }
        o->phases[o->nphases++] = t;
        p = *end ? end + 1 : end;
    }
    if (!o->nphases) {
        fprintf(stderr, "granflow run: --snapshot-phases is empty; accepted: phases in [0, 1], e.g. 0,0.5\n");
        return -1;
    }
    return 0;
}

static int parse_cycles(particle_out_opts *o, const char *v)
{
    o->have_cycles = 1;
    if (!strcmp(v, "all")) { o->cyc_lo = 1; o->cyc_hi = -1; return 0; }
    char *end;
    errno = 0;
    long a = strtol(v, &end, 10), b = a;
    if (end != v && *end == '-') {
        const char *q = end + 1;
        b = strtol(q, &end, 10);
        if (end == q) end = (char *)v;   /* "3-" */
    }
    if (end == v || *end || errno || a < 1 || b < a) {
        fprintf(stderr, "granflow run: --snapshot-cycles '%s'; accepted: a driven cycle N, a range A-B with "
                "1 <= A <= B, or all\n", v);
        return -1;
    }
    o->cyc_lo = a;
    o->cyc_hi = b;
    return 0;
}

int particle_out_arg(particle_out_opts *o, int argc, char **argv, int *i)
{
    const char *s = argv[*i];
    if (*i + 1 >= argc) return 0;
    const char *v = argv[*i + 1];
    long t;
    if (!strcmp(s, "--trajectory")) o->traj = v;
    else if (!strcmp(s, "--every")) {
        if (int_arg("run", s, v, 1, 1000000000, &t)) return -1;
        o->every = t;
    } else if (!strcmp(s, "--from")) {
        if (num_arg("run", s, v, 0.0, 1e12, &o->from)) return -1;
        o->have_from = 1;
    } else if (!strcmp(s, "--to")) {
        if (num_arg("run", s, v, 0.0, 1e12, &o->to)) return -1;
        o->have_to = 1;
    } else if (!strcmp(s, "--max-trajectory-mb")) {
        if (num_arg("run", s, v, 1e-3, 1e7, &o->max_mb)) return -1;
    } else if (!strcmp(s, "--snapshot-png")) o->png_dir = v;
    else if (!strcmp(s, "--snapshot-phases")) {
        if (parse_phases(o, v)) return -1;
    } else if (!strcmp(s, "--snapshot-cycles")) {
        if (parse_cycles(o, v)) return -1;
    } else if (!strcmp(s, "--snapshot-colour") || !strcmp(s, "--snapshot-color")) {
        if (!strcmp(v, "speed")) o->tag = 0;
        else if (!strcmp(v, "tag")) o->tag = 1;
        else {
            fprintf(stderr, "granflow run: %s '%s'; accepted: speed (speed relative to the mean velocity of the disks) "
                    "or tag (left and right halves when driving starts)\n", s, v);
            return -1;
        }
    } else if (!strcmp(s, "--snapshot-width")) {
        if (int_arg("run", s, v, 64, 8000, &t)) return -1;
        o->width_px = (int)t;
    } else return 0;
    if (!strncmp(s, "--snapshot-", 11) && strcmp(s, "--snapshot-png")) o->png_opts = 1;
    *i += 1;
    return 1;
}

int particle_out_wanted(const particle_out_opts *o)
{
    return o->traj || o->png_dir || o->every || o->have_from || o->have_to || o->png_opts;
}

/* ----------------------------------------------------------------- state */

enum { FMT_XYZ, FMT_VTK, FMT_VTP };

struct particle_out {
    particle_out_opts o;
    const gf_scene *s;
    int fmt;
    long first, last;        /* trajectory window in steps */
    FILE *fp;                /* XYZ: the open file (temporary name) */
    char tmp[1200], stem[1100];
    double *times;           /* VTP: the time of every frame, for the .pvd collection */
    long ntimes;
    long frames;
    struct snap *snaps;      /* snapshot steps, ascending, distinct */
    long nsnap, next_snap, pictures;
    long tag_step;           /* -1 without tag colouring */
    uint8_t *tag_id;         /* by particle id: 1 right half */
    double view_x0, view_y0, view_x1, view_y1, vscale;
    char err[1200];
    int failed;
};

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && !strcmp(s + a - b, suffix);
}

static void fail(particle_out *po, const char *what)
{
    if (!po->failed) snprintf(po->err, sizeof po->err, "%s", what);
    po->failed = 1;
}

/* The height the pictures and the XYZ cell show: the lid, or with an open
 * top 0.72 of the field grid (which holds twice the packed bed). */
static double shown_height(const gf_scene *s)
{
    if (s->height > 0) return s->height;
    gf_fields_dims k = gf_fields_dims_of(s);
    return 0.72 * k.ny * k.cy;
}

static int begin_trajectory(particle_out *po, long start, long total, char *err, size_t errlen)
{
    const particle_out_opts *o = &po->o;
    const gf_scene *s = po->s;
    if (!o->every) {
        snprintf(err, errlen, "granflow run: --trajectory %s without --every; accepted: --every N (a frame every N "
                 "steps; a cycle of this scene is %ld steps)", o->traj, gf_scene_cycle_steps(s));
        return -1;
    }
    if (ends_with(o->traj, ".xyz") || ends_with(o->traj, ".extxyz")) po->fmt = FMT_XYZ;
    else if (ends_with(o->traj, ".vtk")) po->fmt = FMT_VTK;
    else if (ends_with(o->traj, ".vtp")) po->fmt = FMT_VTP;
    else {
        snprintf(err, errlen, "granflow run: --trajectory '%s': unknown format; accepted: a name ending in .xyz or "
                 ".extxyz (extended XYZ, one file), .vtk (legacy VTK polydata, one file per frame: "
                 "NAME_000000.vtk, ...) or .vtp (VTK XML polydata, one file per frame and NAME.pvd)", o->traj);
        return -1;
    }
    const double tend = total * s->dt;
    double from = o->have_from ? o->from : 0.0, to = o->have_to ? o->to : tend;
    if (to < from) {
        snprintf(err, errlen, "granflow run: --from %g is after --to %g; accepted: from <= to (run time, settling "
                 "included, 0 .. %g for this run)", from, to, tend);
        return -1;
    }
    long a = (long)ceil(from / s->dt - 1e-9), b = (long)floor(to / s->dt + 1e-9);
    if (a < start) a = start;
    if (b > total) b = total;
    a = (a + o->every - 1) / o->every * o->every;
    b = b / o->every * o->every;
    long nframes = b >= a ? (b - a) / o->every + 1 : 0;
    if (nframes == 0) {
        snprintf(err, errlen, "granflow run: --trajectory %s would hold no frame: no multiple of --every %ld steps "
                 "in the window [%g, %g] of run time (the run covers steps %ld .. %ld, time %g .. %g); accepted: a "
                 "window inside the run with at least one multiple of N", o->traj, o->every, from, to, start, total,
                 start * s->dt, tend);
        return -1;
    }
    /* rows of about 9 numbers; the estimate errs on the large side */
    const double row = po->fmt == FMT_VTP ? 120.0 : po->fmt == FMT_XYZ ? 110.0 : 100.0;
    const double mb = (double)nframes * (s->count * row + 300.0) / 1e6;
    const int series = po->fmt != FMT_XYZ;
    if (mb > o->max_mb || (series && nframes > 100000)) {
        snprintf(err, errlen, "granflow run: --trajectory %s would write about %.0f MB (%ld frames of %d particles%s); "
                 "accepted: at most --max-trajectory-mb %g MB%s: take a larger --every or a narrower --from/--to",
                 o->traj, mb, nframes, s->count, series ? ", one file each" : "", o->max_mb,
                 series ? " and 100000 files" : "");
        return -1;
    }
    po->first = a;
    po->last = b;
    if (po->fmt != FMT_XYZ) {
        size_t l = strlen(o->traj) - 4;
        if (l >= sizeof po->stem) { snprintf(err, errlen, "granflow run: --trajectory name too long"); return -1; }
        memcpy(po->stem, o->traj, l);
        po->stem[l] = '\0';
        if (po->fmt == FMT_VTP && !(po->times = malloc(sizeof(double) * (size_t)nframes))) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
    }
    return 0;
}

typedef struct snap { long step, cycle; double phase; } snap;

static int cmp_snap(const void *a, const void *b)
{
    long p = ((const snap *)a)->step, q = ((const snap *)b)->step;
    return p < q ? -1 : p > q;
}

static int begin_snapshots(particle_out *po, long start, long total, char *err, size_t errlen)
{
    const particle_out_opts *o = &po->o;
    const gf_scene *s = po->s;
    if (s->drive == GF_SCENE_DRIVE_NONE || s->cycles < 1) {
        snprintf(err, errlen, "granflow run: --snapshot-png needs driven cycles (phases of the drive cycle); this "
                 "run has %s; accepted: a scene with drive.mode other than none and run.cycles >= 1",
                 s->drive == GF_SCENE_DRIVE_NONE ? "drive.mode = none" : "run.cycles = 0");
        return -1;
    }
    long lo = o->have_cycles ? o->cyc_lo : s->cycles, hi = o->have_cycles ? o->cyc_hi : s->cycles;
    if (hi < 0) hi = s->cycles;
    if (hi > s->cycles) {
        snprintf(err, errlen, "granflow run: --snapshot-cycles %ld-%ld passes the run's last driven cycle %d; "
                 "accepted: cycles in 1 .. %d (run.cycles)", lo, hi, s->cycles, s->cycles);
        return -1;
    }
    const long n = (hi - lo + 1) * o->nphases;
    if (n > 2000) {
        snprintf(err, errlen, "granflow run: --snapshot-png would draw %ld pictures (%ld cycles x %d phases); "
                 "accepted: at most 2000: fewer --snapshot-cycles or --snapshot-phases", n, hi - lo + 1, o->nphases);
        return -1;
    }
    const long settle = gf_scene_settle_steps(s), per = gf_scene_cycle_steps(s);
    po->snaps = malloc(sizeof(snap) * (size_t)n);
    if (!po->snaps) { snprintf(err, errlen, "out of memory"); return -1; }
    long u = 0;
    for (long c = lo; c <= hi; ++c)
        for (int q = 0; q < o->nphases; ++q) {
            long st = settle + (c - 1) * per + lround(o->phases[q] * per);
            if (st >= start && st <= total) po->snaps[u++] = (snap){ st, c, o->phases[q] };
        }
    qsort(po->snaps, (size_t)u, sizeof(snap), cmp_snap);
    long m = 0;   /* phase 1 of a cycle is phase 0 of the next: one picture */
    for (long k = 0; k < u; ++k)
        if (!m || po->snaps[k].step != po->snaps[m - 1].step) po->snaps[m++] = po->snaps[k];
    u = m;
    po->nsnap = u;
    if (!u) {
        snprintf(err, errlen, "granflow run: no snapshot falls in this run (a resumed run starts at step %ld); "
                 "accepted: --snapshot-cycles after the start", start);
        return -1;
    }
    if (o->tag) {
        if (start > settle) {
            snprintf(err, errlen, "granflow run: --snapshot-colour tag takes the halves when driving starts (step "
                     "%ld), before this resumed run (step %ld); accepted: speed colouring with --resume", settle,
                     start);
            return -1;
        }
        po->tag_step = settle;
        po->tag_id = calloc((size_t)s->count, 1);
        if (!po->tag_id) { snprintf(err, errlen, "out of memory"); return -1; }
    }
    /* a fixed view for every picture: the container over its whole stroke */
    const double A = gf_scene_amplitude(s), pad = 0.04 * s->width + s->diameter_max;
    const int horiz = s->drive == GF_SCENE_DRIVE_HORIZONTAL;
    po->view_x0 = -pad;
    po->view_x1 = s->width + (horiz ? 2 * A : 0.0) + pad;
    po->view_y0 = -pad;
    po->view_y1 = shown_height(s) + (horiz ? 0.0 : 2 * A) + pad;
    /* speeds relative to the bed's mean velocity, over a quarter of the
     * walls' peak speed A 2 pi / T */
    po->vscale = A > 0 ? 0.25 * A * 2.0 * 3.14159265358979 / s->period : 1.0;
    return 0;
}

particle_out *particle_out_begin(const particle_out_opts *o, const gf_scene *s, long start, char *err,
                                 size_t errlen)
{
    particle_out *po = calloc(1, sizeof *po);
    if (!po) { snprintf(err, errlen, "out of memory"); return NULL; }
    po->o = *o;
    po->s = s;
    po->tag_step = -1;
    po->first = po->last = -1;
    const long total = gf_scene_settle_steps(s) + gf_scene_cycle_steps(s) * (long)s->cycles;
    if (!o->traj && (o->every || o->have_from || o->have_to)) {
        snprintf(err, errlen, "granflow run: --every, --from and --to go with --trajectory FILE; accepted: "
                 "--trajectory FILE.xyz|FILE.vtk|FILE.vtp --every N [--from T] [--to T]");
        free(po);
        return NULL;
    }
    if (!o->png_dir && o->png_opts) {
        snprintf(err, errlen, "granflow run: --snapshot-phases, --snapshot-cycles, --snapshot-colour and "
                 "--snapshot-width go with --snapshot-png DIR; accepted: --snapshot-png DIR [those options]");
        free(po);
        return NULL;
    }
    if ((o->traj && begin_trajectory(po, start, total, err, errlen)) ||
        (o->png_dir && begin_snapshots(po, start, total, err, errlen))) {
        particle_out_end(po, NULL, NULL, NULL, 0);
        return NULL;
    }
    return po;
}

int particle_out_open(particle_out *po, char *err, size_t errlen)
{
    if (po->o.traj && po->fmt == FMT_XYZ) {
        po->fp = file_open_tmp(po->o.traj, po->tmp, sizeof po->tmp, err, errlen);
        if (!po->fp) return -1;
    }
    if (po->o.png_dir && file_mkdirs(po->o.png_dir, err, errlen)) return -1;
    return 0;
}

long particle_out_next(void *ctx, long done)
{
    particle_out *po = ctx;
    long best = -1;
    if (po->first >= 0 && done < po->last) {
        long e = po->o.every, t = done < po->first ? po->first : (done / e + 1) * e;
        best = t;
    }
    while (po->next_snap < po->nsnap && po->snaps[po->next_snap].step <= done) po->next_snap++;
    if (po->next_snap < po->nsnap && (best < 0 || po->snaps[po->next_snap].step < best)) best = po->snaps[po->next_snap].step;
    if (po->tag_step > done && (best < 0 || po->tag_step < best)) best = po->tag_step;
    return best;
}

/* ------------------------------------------------------------ trajectory */

static void xyz_frame(particle_out *po, const gf_dem *dem)
{
    const gf_scene *s = po->s;
    gf_dem_view v = gf_dem_get_view(dem);
    gf_dem_stats ds = gf_dem_get_stats(dem);
    FILE *fp = po->fp;
    fprintf(fp, "%d\nLattice=\"%.9g 0 0 0 %.9g 0 0 0 1\" Properties=species:S:1:pos:R:3:velo:R:3:spin:R:1:radius:R:1 "
            "Time=%.9g Step=%ld wall_x=%.9g wall_y=%.9g pbc=\"F F F\"\n", v.n, s->width, shown_height(s), ds.time,
            ds.step, ds.wall_x, ds.wall_y);
    for (int p = 0; p < v.n; ++p) {
        int i = v.slot[p];
        fprintf(fp, "A %.9g %.9g 0 %.7g %.7g 0 %.7g %.7g\n", v.x[i], v.y[i], v.vx[i], v.vy[i], gf_dem_view_w(&v, i),
                gf_dem_view_r(&v, i));
    }
    if (ferror(fp)) fail(po, "cannot write the trajectory (disk full?)");
}

static void vtk_frame(particle_out *po, const gf_dem *dem)
{
    char path[1200], tmp[1300], err[1200];
    snprintf(path, sizeof path, "%s_%06ld.vtk", po->stem, po->frames);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
    if (!fp) { fail(po, err); return; }
    gf_dem_view v = gf_dem_get_view(dem);
    gf_dem_stats ds = gf_dem_get_stats(dem);
    fprintf(fp, "# vtk DataFile Version 3.0\ngranflow %s particles step %ld time %.9g\nASCII\nDATASET POLYDATA\n"
            "FIELD FieldData 1\nTIME 1 1 double\n%.9g\nPOINTS %d float\n", po->s->name, ds.step, ds.time, ds.time, v.n);
    for (int p = 0; p < v.n; ++p) fprintf(fp, "%.9g %.9g 0\n", v.x[v.slot[p]], v.y[v.slot[p]]);
    fprintf(fp, "VERTICES %d %d\n", v.n, 2 * v.n);
    for (int p = 0; p < v.n; ++p) fprintf(fp, "1 %d\n", p);
    fprintf(fp, "POINT_DATA %d\nSCALARS radius float 1\nLOOKUP_TABLE default\n", v.n);
    for (int p = 0; p < v.n; ++p) fprintf(fp, "%.7g\n", gf_dem_view_r(&v, v.slot[p]));
    fprintf(fp, "SCALARS spin float 1\nLOOKUP_TABLE default\n");
    for (int p = 0; p < v.n; ++p) fprintf(fp, "%.7g\n", gf_dem_view_w(&v, v.slot[p]));
    fprintf(fp, "VECTORS velocity float\n");
    for (int p = 0; p < v.n; ++p) fprintf(fp, "%.7g %.7g 0\n", v.vx[v.slot[p]], v.vy[v.slot[p]]);
    if (file_commit(fp, tmp, path, err, sizeof err)) fail(po, err);
}

/* VTK XML polydata, ASCII: the same points and arrays as the legacy file. */
static void vtp_frame(particle_out *po, const gf_dem *dem)
{
    char path[1200], tmp[1300], err[1200];
    snprintf(path, sizeof path, "%s_%06ld.vtp", po->stem, po->frames);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
    if (!fp) { fail(po, err); return; }
    gf_dem_view v = gf_dem_get_view(dem);
    gf_dem_stats ds = gf_dem_get_stats(dem);
    const int n = v.n;
    fprintf(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
            "<PolyData>\n<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
            "format=\"ascii\">%.9g</DataArray></FieldData>\n<Piece NumberOfPoints=\"%d\" NumberOfVerts=\"%d\" "
            "NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
            "<PointData Scalars=\"radius\" Vectors=\"velocity\">\n"
            "<DataArray type=\"Float32\" Name=\"radius\" format=\"ascii\">\n", ds.time, n, n);
    for (int p = 0; p < n; ++p) fprintf(fp, "%.7g\n", gf_dem_view_r(&v, v.slot[p]));
    fprintf(fp, "</DataArray>\n<DataArray type=\"Float32\" Name=\"spin\" format=\"ascii\">\n");
    for (int p = 0; p < n; ++p) fprintf(fp, "%.7g\n", gf_dem_view_w(&v, v.slot[p]));
    fprintf(fp, "</DataArray>\n<DataArray type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for (int p = 0; p < n; ++p) fprintf(fp, "%.7g %.7g 0\n", v.vx[v.slot[p]], v.vy[v.slot[p]]);
    fprintf(fp, "</DataArray>\n</PointData>\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" "
            "format=\"ascii\">\n");
    for (int p = 0; p < n; ++p) fprintf(fp, "%.9g %.9g 0\n", v.x[v.slot[p]], v.y[v.slot[p]]);
    fprintf(fp, "</DataArray>\n</Points>\n<Verts>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n");
    for (int p = 0; p < n; ++p) fprintf(fp, "%d\n", p);
    fprintf(fp, "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n");
    for (int p = 0; p < n; ++p) fprintf(fp, "%d\n", p + 1);
    fprintf(fp, "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    if (file_commit(fp, tmp, path, err, sizeof err)) { fail(po, err); return; }
    po->times[po->ntimes++] = ds.time;
}

/* NAME.pvd: the frames as one time series with their times (ParaView). */
static void write_pvd(particle_out *po)
{
    char path[1200], tmp[1300], err[1200];
    snprintf(path, sizeof path, "%s.pvd", po->stem);
    FILE *fp = file_open_tmp(path, tmp, sizeof tmp, err, sizeof err);
    if (!fp) { fail(po, err); return; }
    const char *base = strrchr(po->stem, '/');
    base = base ? base + 1 : po->stem;
    fprintf(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
    for (long k = 0; k < po->ntimes; ++k)
        fprintf(fp, "<DataSet timestep=\"%.9g\" part=\"0\" file=\"%s_%06ld.vtp\"/>\n", po->times[k], base, k);
    fprintf(fp, "</Collection>\n</VTKFile>\n");
    if (file_commit(fp, tmp, path, err, sizeof err)) fail(po, err);
}

/* ------------------------------------------------------------- pictures */

/* speed colours: dark violet (still) through red and orange to pale yellow
 * (the floor's peak speed and above) */
static void speed_colour(double t, uint8_t c[3])
{
    static const double stop[5][3] = { { 20, 12, 60 }, { 100, 30, 120 }, { 200, 60, 80 }, { 245, 145, 30 },
                                       { 250, 240, 150 } };
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double u = t * 4.0;
    int k = u >= 4.0 ? 3 : (int)u;
    double f = u - k;
    for (int q = 0; q < 3; ++q) c[q] = (uint8_t)lround(stop[k][q] + f * (stop[k + 1][q] - stop[k][q]));
}

static void speed_map(double t, const void *ctx, uint8_t rgb[3])
{
    (void)ctx;
    speed_colour(t, rgb);
}

static void blend(uint8_t *p, const uint8_t c[3], double a)
{
    for (int q = 0; q < 3; ++q) p[q] = (uint8_t)lround(p[q] + a * (c[q] - p[q]));
}

/* A filled disk of radius R pixels at (cx, cy), with a darker rim and a
 * one-pixel soft edge. */
static void disk(uint8_t *pix, int W, int H, double cx, double cy, double R, const uint8_t c[3])
{
    uint8_t rim[3] = { (uint8_t)(c[0] * 0.55), (uint8_t)(c[1] * 0.55), (uint8_t)(c[2] * 0.55) };
    int x0 = (int)floor(cx - R - 1), x1 = (int)ceil(cx + R + 1), y0 = (int)floor(cy - R - 1), y1 = (int)ceil(cy + R + 1);
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > W - 1) x1 = W - 1;
    if (y1 > H - 1) y1 = H - 1;
    const double rw = R > 4 ? 1.0 : 0.5;
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            double d = hypot(x + 0.5 - cx, y + 0.5 - cy);
            double a = R - d + 0.5;
            if (a <= 0) continue;
            uint8_t *p = pix + ((size_t)y * W + x) * 3;
            blend(p, d > R - rw ? rim : c, a > 1 ? 1 : a);
        }
}

static void rect(uint8_t *pix, int W, int H, int x0, int y0, int x1, int y1, uint8_t v)
{
    if (x0 > x1) { int t = x0; x0 = x1; x1 = t; }
    if (y0 > y1) { int t = y0; y0 = y1; y1 = t; }
    for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < H; ++y)
        for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < W; ++x) {
            uint8_t *p = pix + ((size_t)y * W + x) * 3;
            p[0] = p[1] = p[2] = v;
        }
}

/* The disks' mean velocity (the bed moving as a whole, with or against the
 * floor): pictures colour each disk by its speed relative to it, the
 * convection rolls and the agitated layers. */
static void mean_velocity(const gf_dem_view *v, double *vx, double *vy)
{
    double m = 0, px = 0, py = 0;
    for (int i = 0; i < v->n; ++i) {
        double mi = gf_dem_view_m(v, i);
        m += mi; px += mi * v->vx[i]; py += mi * v->vy[i];
    }
    *vx = m > 0 ? px / m : 0.0;
    *vy = m > 0 ? py / m : 0.0;
}

/* The scene (W x H pixels) framed: a title, axes in grain diameters, the
 * colour bar of the speeds or the legend of the tags. */
static int framed(const particle_out *po, long step, double time, const struct snap *sn, const uint8_t *scene, int W,
                  int H, char *err, size_t errlen)
{
    const gf_scene *s = po->s;
    const double d = 0.5 * (s->diameter_min + s->diameter_max), vu = s->g > 0 ? sqrt(s->g * d) : 1.0;
    char title[200], sub[400];
    snprintf(title, sizeof title, "%s: cycle %ld, phase %.3f", s->name, sn->cycle, sn->phase);
    snprintf(sub, sizeof sub, "step %ld, t = %.4g; %d disks to scale in the lab frame, the walls where the drive has "
             "them\nx, y in grain diameters d; colour: %s", step, time, s->count,
             po->tag_id ? "the half of the container each disk was in when driving started"
                        : "speed relative to the disks' mean velocity");
    const int ml = RS_AX_MARGIN_LEFT + 8, mt = rs_title_height(sub) + 6, mr = 190, mb = RS_AX_MARGIN_BOTTOM + 8;
    int CW = ml + W + mr, CH = mt + H + mb;
    const int bh = H - 40 < 120 ? 120 : (H - 40 > 260 ? 260 : H - 40);
    if (CH < mt + 14 + bh + 8 + 3 * RS_LINE + 6) CH = mt + 14 + bh + 8 + 3 * RS_LINE + 6;
    rs_canvas c;
    if (rs_init_titled(&c, CW, CH, title, sub, err, errlen)) return -1;
    for (int y = 0; y < H; ++y) memcpy(c.pix + ((size_t)(mt + y) * c.w + ml) * 3, scene + (size_t)y * W * 3, (size_t)W * 3);
    rs_axes(&c, ml, mt, W, H, po->view_x0 / d, po->view_x1 / d, po->view_y0 / d, po->view_y1 / d,
            RS_AX_LEFT | RS_AX_BOTTOM | RS_AX_NAMES, "x [d]", "y [d]");
    const int bx = ml + W + 24, by = mt + 14;
    if (po->tag_id) {
        static const uint8_t sw[2][3] = { { 235, 125, 30 }, { 40, 105, 200 } };
        const char *const nm[2] = { "left half at the start\nof driving", "right half" };
        rs_legend(&c, bx, by, 1, sw, nm);
        rs_legend(&c, bx, by + 28, 1, sw + 1, nm + 1);
    } else {
        rs_colorbar(&c, bx, by, 14, bh, 0.0, po->vscale / vu, speed_map, NULL, s->g > 0 ? "|v - <v>| [sqrt(g d)]" : "|v - <v>|");
        rs_text(&c, bx, by + bh + 8, "top: that speed\nand faster (a quarter\nof the floor's peak)", 1, RS_INK);
        rs_meta(&c, "granflow:colorbar", "%d %d %d %d %.6g %.6g", bx, by, 14, bh, 0.0, po->vscale / vu);
    }
    rs_meta(&c, "granflow:area", "%d %d %d %d", ml, mt, W, H);
    char path[1200];
    snprintf(path, sizeof path, "%s/snap_c%04ld_p%04ld.png", po->o.png_dir, sn->cycle, lround(sn->phase * 1000));
    const int rc = rs_write_png(&c, path, err, errlen);
    rs_free(&c);
    return rc;
}

static void picture(particle_out *po, const gf_dem *dem, const struct snap *sn)
{
    const gf_scene *s = po->s;
    const double sx = po->o.width_px / (po->view_x1 - po->view_x0);
    const int W = po->o.width_px, H = (int)lround((po->view_y1 - po->view_y0) * sx);
    uint8_t *pix = malloc((size_t)W * H * 3);
    if (!pix) { fail(po, "out of memory for a snapshot"); return; }
    memset(pix, 246, (size_t)W * H * 3);
    gf_dem_view v = gf_dem_get_view(dem);
    gf_dem_stats ds = gf_dem_get_stats(dem);
    double wvx, wvy;
    mean_velocity(&v, &wvx, &wvy);
#define PX(X) (((X) - po->view_x0) * sx)
#define PY(Y) (H - ((Y) - po->view_y0) * sx)
    /* walls: floor, side walls, lid, where the drive has them at this step */
    const double top = shown_height(s) + ds.wall_y, t = 0.25 * s->diameter_min * sx + 1.0;
    const int th = (int)ceil(t);
    const double xl = ds.wall_x, xr = ds.wall_x + s->width, yf = ds.wall_y;
    rect(pix, W, H, (int)PX(xl) - th, (int)PY(yf), (int)PX(xr) + th, (int)PY(yf) + th, 30);        /* floor */
    rect(pix, W, H, (int)PX(xl) - th, (int)PY(top), (int)PX(xl), (int)PY(yf) + th, 30);            /* left */
    rect(pix, W, H, (int)PX(xr), (int)PY(top), (int)PX(xr) + th, (int)PY(yf) + th, 30);            /* right */
    if (s->height > 0) rect(pix, W, H, (int)PX(xl) - th, (int)PY(top) - th, (int)PX(xr) + th, (int)PY(top), 30);
    for (int p = 0; p < v.n; ++p) {
        int i = v.slot[p];
        uint8_t c[3];
        if (po->tag_id) {
            static const uint8_t left[3] = { 235, 125, 30 }, right[3] = { 40, 105, 200 };
            memcpy(c, po->tag_id[p] ? right : left, 3);
        } else
            speed_colour(hypot(v.vx[i] - wvx, v.vy[i] - wvy) / po->vscale, c);
        disk(pix, W, H, PX(v.x[i]), PY(v.y[i]), gf_dem_view_r(&v, i) * sx, c);
    }
#undef PX
#undef PY
    char err[1200];
    if (framed(po, ds.step, ds.time, sn, pix, W, H, err, sizeof err)) fail(po, err);
    else po->pictures++;
    free(pix);
}

void particle_out_watch(void *ctx, const gf_dem *dem, long done)
{
    particle_out *po = ctx;
    if (po->failed) return;
    if (done == po->tag_step) {
        gf_dem_view v = gf_dem_get_view(dem);
        gf_dem_stats ds = gf_dem_get_stats(dem);
        for (int p = 0; p < v.n; ++p) po->tag_id[p] = v.x[v.slot[p]] - ds.wall_x >= 0.5 * po->s->width;
    }
    if (po->first >= 0 && done >= po->first && done <= po->last && done % po->o.every == 0) {
        if (po->fmt == FMT_XYZ) xyz_frame(po, dem);
        else if (po->fmt == FMT_VTK) vtk_frame(po, dem);
        else vtp_frame(po, dem);
        po->frames++;
    }
    for (long k = po->next_snap; k < po->nsnap && po->snaps[k].step <= done; ++k)
        if (po->snaps[k].step == done) picture(po, dem, &po->snaps[k]);
}

int particle_out_end(particle_out *po, long *frames, long *pictures, char *err, size_t errlen)
{
    if (!po) return 0;
    int rc = 0;
    if (po->fp) {
        char e[1200];
        if (po->failed) { fclose(po->fp); remove(po->tmp); }
        else if (file_commit(po->fp, po->tmp, po->o.traj, e, sizeof e)) fail(po, e);
    }
    if (po->fmt == FMT_VTP && po->ntimes && !po->failed) write_pvd(po);
    if (po->failed) {
        rc = -1;
        if (err) snprintf(err, errlen, "%s", po->err);
    }
    if (frames) *frames = po->frames;
    if (pictures) *pictures = po->pictures;
    free(po->snaps); free(po->tag_id); free(po->times);
    free(po);
    return rc;
}
