/* The dense, driven bed of the determinism checks (tests/test_dem.c,
 * tests/test_checkpoint.c and the cross-target self-check): a bed that has
 * fallen from the lattice and come to rest, then is shaken sideways, so that
 * most disks touch and many contacts slide. Free fall from the lattice (what
 * the checks ran before) touches almost nothing, and a contact or friction
 * defect in a SIMD body would pass them.
 *
 * The default 200 disks in a box 20 wide: 8 time units of settling (57 143
 * steps; the kinetic energy falls to about 1e-3 of a disk's m g d and every
 * disk but a few rattlers touches, 2.9 contacts a disk), then horizontal
 * shaking at Gamma = 1, period 2 (14 286 steps a cycle): the side walls
 * push the bed faster than the floor's friction can carry it, and 15-25 %
 * of the contacts slide. Public API only: the self-check builds it for
 * targets that see no internal header. */
#ifndef GF_TEST_BED_H
#define GF_TEST_BED_H
#include "granflow/granflow.h"

static inline gf_scene dense_bed_scene(void)
{
    gf_scene s = gf_scene_defaults();
    s.settle_time = 8.0;
    s.drive = GF_SCENE_DRIVE_HORIZONTAL;
    s.gamma = 1.0;
    s.period = 2.0;
    s.cycles = 1;
#if !GF_HAVE_FRICTION
    s.mu = 0.0; s.kt = 0.0; s.gamma_t = 0.0;   /* a build without friction takes frictionless scenes only */
#endif
#if !GF_HAVE_POLYDISPERSE
    s.diameter_min = s.diameter_max = 1.0;      /* nor one without polydispersity several diameters */
#endif
    return s;
}

/* Steps to the end of the first driven cycle. */
static inline long dense_bed_steps(const gf_scene *s) { return gf_scene_settle_steps(s) + gf_scene_cycle_steps(s); }
#endif
