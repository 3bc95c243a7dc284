/*
 * Fuzz target of the particle CSV reader (tools/formats/particles_io.c,
 * particles_parse). Properties checked beyond "no crash, no undefined
 * behaviour, no leak":
 *  - a rejection has a message that says where and what is accepted;
 *  - an accepted file gives finite values with d > 0 and line numbers that
 *    ascend;
 *  - the set written as particles_write writes it (%.9g) is read again with
 *    the same bits.
 */
#include <math.h>
#include "fuzz_common.h"
#include "particles_io.h"

#define PATH "fuzz.csv"

static int same_bits(float a, float b) { return !memcmp(&a, &b, sizeof a); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size);
    if (!text) return 0;
    particle_set ps;
    char err[2048] = "";
    int rc = particles_parse(&ps, PATH, text, err, sizeof err);
    free(text);
    FUZZ_REQUIRE(rc == 0 || rc == -1, "return value %d", rc);
    if (fuzz_verbose()) fprintf(stderr, "  %s\n", rc ? err : "accepted");
    if (rc) {
        fuzz_check_message(err, PATH);
        particles_free(&ps);
        return 0;
    }
    FUZZ_REQUIRE(ps.n >= 0, "n = %d", ps.n);
    size_t cap = 32 + (size_t)ps.n * 6 * 20;
    char *csv = malloc(cap);
    if (!csv) { particles_free(&ps); return 0; }
    size_t len = (size_t)snprintf(csv, cap, "x,y,vx,vy,w,d\n");
    for (int i = 0; i < ps.n; ++i) {
        const float v[6] = { ps.x[i], ps.y[i], ps.vx[i], ps.vy[i], ps.w[i], ps.d[i] };
        for (int c = 0; c < 6; ++c) FUZZ_REQUIRE(isfinite(v[c]), "particle %d column %d not finite", i, c);
        FUZZ_REQUIRE(v[5] > 0.0f, "particle %d: d = %g", i, v[5]);
        FUZZ_REQUIRE(ps.line[i] >= 2 && (i == 0 || ps.line[i] > ps.line[i - 1]), "particle %d on line %d", i,
                     ps.line[i]);
        len += (size_t)snprintf(csv + len, cap - len, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", v[0], v[1], v[2], v[3], v[4],
                                v[5]);
        FUZZ_REQUIRE(len < cap, "round-trip buffer too small");
    }
    particle_set back;
    rc = particles_parse(&back, PATH, csv, err, sizeof err);
    FUZZ_REQUIRE(rc == 0, "the written set is not read again: %s", err);
    FUZZ_REQUIRE(back.n == ps.n, "%d particles written, %d read", ps.n, back.n);
    for (int i = 0; i < ps.n; ++i)
        FUZZ_REQUIRE(same_bits(back.x[i], ps.x[i]) && same_bits(back.y[i], ps.y[i]) && same_bits(back.vx[i], ps.vx[i]) &&
                     same_bits(back.vy[i], ps.vy[i]) && same_bits(back.w[i], ps.w[i]) && same_bits(back.d[i], ps.d[i]),
                     "particle %d changed in the round trip", i);
    particles_free(&back);
    particles_free(&ps);
    free(csv);
    return 0;
}
