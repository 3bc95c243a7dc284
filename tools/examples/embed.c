/*
 * embed.c: a program that uses the installed library, as the README's
 * "Library" section shows it. It is built outside the project, against an
 * installed tree, with nothing but pkg-config:
 *
 *     cc -std=c11 -pedantic embed.c $(pkg-config --cflags --libs granflow) -o embed
 *
 * (tests/install_check.sh does exactly that on a staged install). It drops
 * 48 disks into a small open box and lets them fall for 2000 steps,
 * undriven, then prints its figures and checks them: every call succeeded,
 * the bed fell (its centre of mass is lower), no disk left the box, the
 * energies are finite and, as nothing touches yet, the kinetic energy is the
 * potential energy lost (within 0.2 %). Exit 0 and the line "embed: ok" when all
 * holds, 1 otherwise.
 */
#include <granflow/granflow.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#if GF_HAVE_PARTICLES
static int call(gf_status st, const char *what)
{
    if (st == GF_OK) return 1;
    fprintf(stderr, "embed: %s: %s (%s)\n", what, gf_status_str(st), gf_status_describe(st));
    return 0;
}

/* centre of mass height of the view (lab frame) and the total mass */
static double com_height(const gf_dem_view *v, double *mass)
{
    double my = 0.0, m = 0.0;
    for (int k = 0; k < v->n; ++k) {
        my += (double)gf_dem_view_m(v, k) * v->y[k];
        m += gf_dem_view_m(v, k);
    }
    *mass = m;
    return m > 0.0 ? my / m : 0.0;
}
#endif

int main(void)
{
    printf("embed: granflow %s (SIMD %s)\n", gf_version(), gf_simd_level());
    gf_scene s = gf_scene_defaults();
    s.count = 48;
    s.diameter_min = s.diameter_max = 1.0; /* a tenth of a diameter above the floor: no disk lands */
    s.width = 10.0;
    s.drive = GF_SCENE_DRIVE_NONE;
#if !GF_HAVE_FRICTION
    s.mu = 0.0; /* a build without friction takes frictionless scenes only */
    s.kt = 0.0;
    s.gamma_t = 0.0;
#endif
    gf_fault issue;
    if (gf_scene_check(&s, &issue) != GF_OK) {
        fprintf(stderr, "embed: scene rejected at %s (%s)\n", issue.key, issue.accepted);
        return 1;
    }
#if GF_HAVE_PARTICLES
    size_t bytes = gf_dem_bytes(&s);
    if (bytes == 0) { fprintf(stderr, "embed: gf_dem_bytes refused the scene\n"); return 1; }
    void *buf = malloc(bytes);
    if (!buf) { fprintf(stderr, "embed: no %zu bytes\n", bytes); return 1; }
    gf_dem *dem = NULL;
    int ok = call(gf_dem_init(&dem, &s, buf, bytes), "gf_dem_init") && call(gf_dem_place_lattice(dem), "gf_dem_place_lattice");
    double y0 = 0.0, y1 = 0.0, mass = 0.0;
    gf_dem_stats st = { 0 };
    int outside = 0;
    const long steps = 2000;
    if (ok) {
        gf_dem_view v = gf_dem_get_view(dem);
        y0 = com_height(&v, &mass);
        ok = call(gf_dem_step(dem, steps), "gf_dem_step");
    }
    if (ok) {
        gf_dem_view v = gf_dem_get_view(dem);
        y1 = com_height(&v, &mass);
        for (int k = 0; k < v.n; ++k) {
            float r = gf_dem_view_r(&v, k);
            if (!(v.x[k] >= 0.0f && v.x[k] <= (float)s.width && v.y[k] >= -r)) outside++;
        }
        st = gf_dem_get_stats(dem);
        printf("embed: %d disks in %zu bytes; %ld steps, com_y %.4f -> %.4f, ke %.4g, contacts %d\n", v.n, bytes,
               st.step, y0, y1, st.ke, st.contacts);
        if (v.n != s.count) { fprintf(stderr, "embed: %d disks, not %d\n", v.n, s.count); ok = 0; }
        if (st.step != steps) { fprintf(stderr, "embed: %ld steps, not %ld\n", st.step, steps); ok = 0; }
        if (!(y1 < y0)) { fprintf(stderr, "embed: the bed did not fall (com_y %g -> %g)\n", y0, y1); ok = 0; }
        if (outside) { fprintf(stderr, "embed: %d disks outside the box\n", outside); ok = 0; }
        if (!isfinite(st.ke) || !isfinite(st.ke_rot)) { fprintf(stderr, "embed: energies not finite\n"); ok = 0; }
        /* nothing touches yet: the bed falls freely, its kinetic energy is
         * the potential energy it lost, M g (y0 - y1) */
        double lost = mass * s.g * (y0 - y1);
        printf("embed: M g dy %.4g, ke / (M g dy) %.4f\n", lost, st.ke / lost);
        if (!(fabs(st.ke - lost) <= 0.002 * lost)) {
            fprintf(stderr, "embed: ke %g is not the lost potential energy %g\n", st.ke, lost);
            ok = 0;
        }
    }
    free(buf);
    if (!ok) return 1;
#else
    /* a profile without the particle stage: the scene's own figures */
    printf("embed: no particle stage; %ld settling steps, %ld steps a cycle\n", gf_scene_settle_steps(&s),
           gf_scene_cycle_steps(&s));
    if (gf_scene_settle_steps(&s) <= 0) return 1;
#endif
    printf("embed: ok\n");
    return 0;
}
