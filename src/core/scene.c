/*
 * Scene defaults and checks. The accepted ranges live here, once; the tools
 * add the file and line to the key this reports.
 */
#include <math.h>
#include <string.h>
#include "granflow/scene.h"
#include "granflow/config.h"
#include "core/fault.h"

static const double GF_PI = 3.14159265358979323846;

gf_scene gf_scene_defaults(void)
{
    gf_scene s;
    memset(&s, 0, sizeof s);
    strcpy(s.name, "scene");
    s.dimension = 2;
    s.seed = 7;
    s.count = 200;
    s.diameter_min = 0.8;
    s.diameter_max = 1.2;
    s.areal_density = 4.0 / GF_PI;
    s.placement = GF_SCENE_PLACE_LATTICE;
    s.lattice_spacing = 1.25;
    s.lattice_jitter = 0.02;
    s.rain_fraction = 0.2;
    s.kn = 1.0e5;
    s.gamma_n = 63.4;
    s.kt = 2.0 / 7.0 * 1.0e5;
    s.gamma_t = 31.7;
    s.mu = 0.5;
    s.settle_mu = -1.0;
    s.width = 20.0;
    s.height = 0.0;
    s.drive = GF_SCENE_DRIVE_VERTICAL;
    s.gamma = 2.0;
    s.period = 7.0;
    s.tap_rest = 0.0;
    s.g = 1.0;
    s.dt = 1.4e-4;
    s.settle_time = 5.0;
    s.cycles = 2;
    s.frames_per_cycle = 10;
    s.cell = 1.0;
    s.skin = 0.2;
    s.neighbors = 12;
    return s;
}

double gf_scene_amplitude(const gf_scene *s)
{
    if (s->drive == GF_SCENE_DRIVE_NONE) return 0.0;
    double w = 2.0 * GF_PI / s->period;
    return s->gamma * s->g / (w * w);
}

double gf_scene_settle_mu(const gf_scene *s) { return s->settle_mu == -1.0 ? s->mu : s->settle_mu; }

long gf_scene_settle_steps(const gf_scene *s) { return lround(s->settle_time / s->dt); }

int gf_scene_drive_moves_floor(gf_scene_drive m) { return m == GF_SCENE_DRIVE_VERTICAL || m == GF_SCENE_DRIVE_TAPS; }

double gf_scene_cycle_time(const gf_scene *s) { return s->period + (s->drive == GF_SCENE_DRIVE_TAPS ? s->tap_rest : 0.0); }

long gf_scene_cycle_steps(const gf_scene *s) { return lround(gf_scene_cycle_time(s) / s->dt); }

#define REJECT(k, a) return gf__fault(fault, GF_ERR_ARG, (k), -1, -1, (a), NULL)
#define NUM_OK(v) (isfinite(v))

gf_status gf_scene_check(const gf_scene *s, gf_fault *fault)
{
    gf__fault_clear(fault);
    if (!s) REJECT("scene", "a scene (NULL given)");
    if (s->name[0] == '\0') REJECT("scene.name", "a non-empty identifier");
    if (s->dimension != 2) REJECT("scene.dimension", "2 (disks; 3 is reserved and not implemented)");
    if (s->count < 1 || s->count > GF_SCENE_MAX_PARTICLES) REJECT("particles.count", "an integer in 1 .. 10000000");
    if (!NUM_OK(s->diameter_min) || !(s->diameter_min > 0.0) || s->diameter_min > 100.0)
        REJECT("particles.diameter_min", "a number in (0, 100]");
    if (!NUM_OK(s->diameter_max) || s->diameter_max < s->diameter_min || s->diameter_max > 100.0)
        REJECT("particles.diameter_max", "a number in [diameter_min, 100]");
    if (!GF_HAVE_POLYDISPERSE && s->diameter_max != s->diameter_min)
        REJECT("particles.diameter_max", "equal to particles.diameter_min (this build leaves polydispersity out, -Dpolydisperse=false)");
    if (!NUM_OK(s->areal_density) || !(s->areal_density > 0.0) || s->areal_density > 1e6)
        REJECT("particles.areal_density", "a number in (0, 1e6]");
    if (s->placement != GF_SCENE_PLACE_LATTICE && s->placement != GF_SCENE_PLACE_FILE &&
        s->placement != GF_SCENE_PLACE_RAIN)
        REJECT("particles.placement", "lattice, rain or file");
    if (s->placement == GF_SCENE_PLACE_RAIN &&
        (!NUM_OK(s->rain_fraction) || !(s->rain_fraction >= 0.01) || !(s->rain_fraction <= 0.5)))
        REJECT("particles.rain_fraction", "a number in [0.01, 0.5]");
    if (s->placement == GF_SCENE_PLACE_LATTICE) {
        if (!NUM_OK(s->lattice_spacing) || !(s->lattice_spacing > s->diameter_max) ||
            !(s->lattice_spacing <= s->width))
            REJECT("particles.lattice_spacing", "a number in (diameter_max, container.width]");
        if (!NUM_OK(s->lattice_jitter) || s->lattice_jitter < 0.0 ||
            !(2.0 * s->lattice_jitter + s->diameter_max < s->lattice_spacing))
            REJECT("particles.lattice_jitter", "a number >= 0 with 2 jitter + diameter_max < lattice_spacing");
    }
    if (!NUM_OK(s->kn) || !(s->kn > 0.0) || s->kn > 1e12) REJECT("contact.kn", "a number in (0, 1e12]");
    if (!NUM_OK(s->gamma_n) || s->gamma_n < 0.0 || s->gamma_n > 1e9) REJECT("contact.gamma_n", "a number in [0, 1e9]");
    if (!NUM_OK(s->mu) || s->mu < 0.0 || s->mu > 100.0) REJECT("contact.mu", "a number in [0, 100]");
    if (!GF_HAVE_FRICTION && s->mu != 0.0)
        REJECT("contact.mu", "0: this build leaves friction out (-Dfriction=false)");
    if (s->settle_mu != -1.0 && (!NUM_OK(s->settle_mu) || s->settle_mu < 0.0 || s->settle_mu > 100.0))
        REJECT("contact.settle_mu", "a number in [0, 100], or -1 for contact.mu");
    if (!GF_HAVE_FRICTION && gf_scene_settle_mu(s) != 0.0)
        REJECT("contact.settle_mu", "0 or -1: this build leaves friction out (-Dfriction=false)");
    if (s->general_kernel != 0 && s->general_kernel != 1) REJECT("solver.general_kernel", "0 or 1");
    if (!NUM_OK(s->kt) || s->kt < 0.0 || s->kt > 1e12 || ((s->mu > 0.0 || gf_scene_settle_mu(s) > 0.0) && !(s->kt > 0.0)))
        REJECT("contact.kt", "a number in [0, 1e12], > 0 when mu or settle_mu > 0");
    if (!NUM_OK(s->gamma_t) || s->gamma_t < 0.0 || s->gamma_t > 1e9) REJECT("contact.gamma_t", "a number in [0, 1e9]");
    if (!NUM_OK(s->width) || !(s->width >= 2.0 * s->diameter_max) || s->width > 1e6)
        REJECT("container.width", "a number in [2 diameter_max, 1e6]");
    if (!NUM_OK(s->height) || s->height < 0.0 || s->height > 1e6 ||
        (s->height > 0.0 && s->height < 2.0 * s->diameter_max))
        REJECT("container.height", "0 (open top) or a number in [2 diameter_max, 1e6]");
    if (!GF_HAVE_LID && s->height != 0.0)
        REJECT("container.height", "0 (open top): this build leaves the lid out (-Dlid=false)");
    if (s->drive != GF_SCENE_DRIVE_NONE && s->drive != GF_SCENE_DRIVE_VERTICAL && s->drive != GF_SCENE_DRIVE_HORIZONTAL &&
        s->drive != GF_SCENE_DRIVE_TAPS)
        REJECT("drive.mode", "vertical, horizontal, taps or none");
    if (!NUM_OK(s->tap_rest) || s->tap_rest < 0.0 || s->tap_rest > 1e6) REJECT("drive.tap_rest", "a number in [0, 1e6]");
    if (!NUM_OK(s->gamma) || s->gamma < 0.0 || s->gamma > 1000.0) REJECT("drive.gamma", "a number in [0, 1000]");
    if (!NUM_OK(s->period) || !(s->period > 0.0) || s->period > 1e6) REJECT("drive.period", "a number in (0, 1e6]");
    if (!NUM_OK(s->g) || s->g < 0.0 || s->g > 1e3) REJECT("gravity.g", "a number in [0, 1000]");
    if (!NUM_OK(s->dt) || !(s->dt > 0.0) || s->dt > 1.0) REJECT("run.dt", "a number in (0, 1]");
    if (!NUM_OK(s->settle_time) || s->settle_time < 0.0 || s->settle_time / s->dt > 1e12)
        REJECT("run.settle_time", "a number >= 0 with settle_time / dt <= 1e12");
    if (s->allow_unstable_dt != 0 && s->allow_unstable_dt != 1) REJECT("run.allow_unstable_dt", "false or true");
    if (s->cycles < 0 || s->cycles > 100000000) REJECT("run.cycles", "an integer in 0 .. 100000000");
    if (gf_scene_cycle_steps(s) < 1) REJECT("drive.period", "a number >= dt (at least one step per cycle)");
    if (s->frames_per_cycle < 1 || s->frames_per_cycle > gf_scene_cycle_steps(s) || s->frames_per_cycle > 100000)
        REJECT("run.frames_per_cycle", "an integer in 1 .. min(100000, steps per cycle)");
    if (!NUM_OK(s->cell) || s->cell < 0.25 * s->diameter_min || s->cell > s->width)
        REJECT("grid.cell", "a number in [diameter_min / 4, width]");
    if (!NUM_OK(s->skin) || s->skin < 0.0 || s->skin > 10.0) REJECT("solver.skin", "a number in [0, 10]");
    if (s->neighbors < 4 || s->neighbors > 1024) REJECT("solver.neighbors", "an integer in 4 .. 1024");
    return GF_OK;
}
