/**
 * @file granflow.h
 * @brief Umbrella header of the granflow library: the headers of the stages
 * this build holds (granflow/config.h).
 *
 * The chain, particles -> fields -> calibration -> continuum model, each
 * stage in a buffer of the size it asks for (statuses unchecked here;
 * tools/examples/chain.c is the same with every check):
 *
 *   gf_scene s = gf_scene_defaults();                 // smoke-200: 200 disks, shaken
 *   size_t nd = gf_dem_bytes(&s), nf = gf_fields_bytes(&s);
 *   gf_dem *d; gf_fields *f; int added;
 *   gf_dem_init(&d, &s, malloc(nd), nd); gf_dem_place_lattice(d); gf_fields_init(&f, &s, malloc(nf), nf);
 *   gf_dem_step(d, gf_scene_settle_steps(&s));
 *   for (int k = 0; k < 50 * s.cycles; ++k) {         // 5 samples a frame of 10
 *       gf_dem_step(d, gf_scene_cycle_steps(&s) / 50); gf_fields_sample(f, d, &added);
 *   }
 *   size_t nc = gf_calib_bytes(f, -1, -1); gf_calib_result r;   // -1, -1: the cycle average
 *   gf_calib_fit(f, &s, -1, -1, malloc(nc), nc, &r);  // p0, rho_c, c, eta0, slip length
 *   gf_fields_dims k = gf_fields_get_dims(f); gf_hydro_config c = gf_hydro_config_defaults();
 *   c.nx = k.nx; c.nz = k.ny; c.width = k.nx * k.cx; c.height = r.domain_height; c.drive = s.drive;
 *   gf_calib_to_hydro(&r, &c);                        // the fitted laws, the walls' slip
 *   size_t nh = gf_hydro_bytes(&c); gf_hydro *h; gf_hydro_init(&h, &c, malloc(nh), nh);
 *   // rho[]: r.fill_phi up to r.fill_height;  gf_hydro_set_density(h, rho); gf_hydro_advance(h, 0.1, 100000);
 *   // mixer: a gf_mix_flow_desc of the frames' vx, vy, phi (gf_fields_cell), gf_mix_bytes, gf_mix_init,
 *   //        gf_mix_seed, gf_mix_colour_halves, gf_mix_advect, gf_mix_indices (the Lacey index)
 *   // envelope: gf_env_table_write of such figures over drive settings; in the controller
 *   //        gf_env_table_open on the block and gf_env_query(&t, gamma, period, &estimate)
 */
#ifndef GRANFLOW_H
#define GRANFLOW_H
#include "granflow/config.h"
#include "core.h"
#include "scene.h"
#if GF_HAVE_PARTICLES
#include "dem.h"
#endif
#if GF_HAVE_FIELDS
#include "fields.h"
#endif
#if GF_HAVE_FIT
#include "fit.h"
#include "compaction.h"
#endif
#if GF_HAVE_HYDRO
#include "hydro.h"
#endif
#if GF_HAVE_MIX
#include "mix.h"
#endif
#if GF_HAVE_ONLINE
#include "envelope.h"
#include "refine.h"
#endif
#if GF_HAVE_FIELDS && GF_HAVE_FIT && GF_HAVE_HYDRO
#include "calib.h"
#endif
#endif
