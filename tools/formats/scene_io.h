/* Scene files <-> gf_scene, with messages that name file, line and key. */
#ifndef GF_TOOLS_SCENE_IO_H
#define GF_TOOLS_SCENE_IO_H

#include <stdio.h>
#include "granflow/scene.h"
#include "ini.h"

/* [hydro]: the continuum model (SCENES.md), as written; granflow hydro
 * turns it into the library's configuration. */
typedef enum { HYDRO_NO_SLIP, HYDRO_FREE_SLIP, HYDRO_NAVIER } hydro_wall_bc;
typedef enum { HYDRO_PLAIN, HYDRO_RKL2 } hydro_scheme;
typedef struct hydro_keys {
    int present;               /* the file has a [hydro] section */
    double material_density, p0, rho_c, c, eta0, zeta0;
    double domain_height, fill_phi, fill_height, rho_floor, rho_max_ratio, eta_max;
    int wall_bc;               /* hydro_wall_bc */
    double slip_length, noise;
    int advection;
    /* granflow's own keys */
    int scheme;                /* hydro_scheme: plain explicit or Runge-Kutta-Legendre for the viscous terms */
    int stress_2d;             /* 1: the 2D deviatoric stress (zeta - eta) div v; 0: the paper's (zeta - 2/3 eta) */
    double cfl;                /* fraction of the stability limit a step takes */
    double tick;               /* control tick the model is advanced by (0: period / (5 frames_per_cycle)) */
    long max_substeps;         /* work budget per tick */
    int walls_in_lab;          /* the walls the drive does not move stay in the lab (as the particle walls) */
    double wall_friction;      /* Coulomb friction of the walls (gf_hydro_config.friction); 0: none */
    double internal_friction;  /* Coulomb friction inside the medium (gf_hydro_config.internal_friction); 0: none */
    double rho_onset;          /* density where the pressure sets in (gf_hydro_config.rho_onset); 0: none */
    int no_tension;            /* 1: the normal stresses never pull (gf_hydro_config.no_tension) */
    int empty_inviscid;        /* 1: empty cells carry no viscous stress (gf_hydro_config.empty_inviscid) */
} hydro_keys;

typedef struct scene_file {
    gf_scene s;
    hydro_keys hydro;
    int hydro_mode;            /* loading for granflow hydro */
    char particle_file[512];   /* particles.file resolved against the scene's folder */
    ini_file ini;              /* kept for line numbers */
} scene_file;

/* Loads PATH, applies the --set overrides, checks everything.
 * Returns 0, or -1 with a message in err. */
int scene_load(scene_file *sf, const char *path, char *const *sets, int nsets,
               char *err, size_t errlen);

/* For a hydrodynamic run: [particles] and [contact] may be left out (their
 * defaults stand) and [hydro] is required. */
int scene_load_hydro(scene_file *sf, const char *path, char *const *sets, int nsets, char *err, size_t errlen);

/* The same from text already in memory (for tests). */
int scene_parse(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                char *err, size_t errlen);
int scene_parse_hydro(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                      char *err, size_t errlen);

/* "file:line" (or "--set") of a key, for messages. */
const char *scene_where(scene_file *sf, const char *dotted_key, char *buf, size_t n);

/* Writes the scene with every key resolved. */
void scene_write(FILE *fp, const scene_file *sf);

/* The scene as scene_write() writes it, in a malloc'd string (NULL when out
 * of memory). */
char *scene_to_text(const scene_file *sf);

void scene_free(scene_file *sf);

#endif
