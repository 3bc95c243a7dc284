/*
 * The hydrodynamic model's configuration from a scene's keys (hydro_config.h):
 * apart from the commands, since granflow plan needs it in every profile
 * that holds the hydrodynamic stage.
 */
#include <math.h>
#include "hydro_config.h"

static const double PI = 3.14159265358979323846;

/* the library's configuration from the scene's keys */
gf_hydro_config hydro_config(const scene_file *sf, int driven)
{
    const gf_scene *s = &sf->s;
    const hydro_keys *h = &sf->hydro;
    gf_hydro_config c = gf_hydro_config_defaults();
    c.nx = (int)floor(s->width / s->cell + 0.5);
    if (c.nx < 2) c.nx = 2;
    c.width = s->width;
    /* rows of one cell edge up to the domain's top, as a particle run's
     * fields grid has them (the domain ends on a whole cell) */
    c.nz = (int)ceil(h->domain_height / s->cell - 1e-9);
    if (c.nz < 2) c.nz = 2;
    c.height = c.nz * s->cell;
    c.p0 = h->p0; c.rho_c = h->rho_c; c.c = h->c; c.eta0 = h->eta0; c.zeta0 = h->zeta0;
    c.rho_s = h->material_density;
    c.g = s->g;
    c.drive = driven ? s->drive : GF_SCENE_DRIVE_NONE;
    c.gamma = s->gamma;
    c.period = s->period;
    c.phase = -0.5 * PI;   /* the particle walls: offset A (1 - cos w t), acceleration A w^2 cos w t */
    static const gf_hydro_wall bc[3] = { GF_HYDRO_NOSLIP, GF_HYDRO_FREESLIP, GF_HYDRO_NAVIER };
    for (int w = 0; w < 4; ++w) { c.wall[w] = bc[h->wall_bc]; c.slip[w] = h->slip_length; c.friction[w] = h->wall_friction; }
    c.lid = s->height > 0.0;
    c.walls_in_lab = h->walls_in_lab;
    c.advection = h->advection;
    c.viscous_scheme = h->scheme == HYDRO_RKL2 ? GF_HYDRO_RKL2 : GF_HYDRO_PLAIN;
    c.stress = h->stress_2d ? GF_HYDRO_STRESS_2D : GF_HYDRO_STRESS_PAPER;
    c.no_tension = h->no_tension;
    c.rho_onset = h->rho_onset;
    c.internal_friction = h->internal_friction;
    c.empty_inviscid = h->empty_inviscid;
    c.cfl = h->cfl;
    c.rho_max_frac = h->rho_max_ratio;
    c.eta_max = h->eta_max > 0.0 ? h->eta_max : GF_HYDRO_BIG;
    c.rho_floor = h->rho_floor;
    c.noise = h->noise;
    c.seed = s->seed;
    return c;
}

