/*
 * Fuzz target of the scene reader (tools/formats/scene_io.c, scene_parse and
 * scene_parse_hydro). Input: a scene file; after a line "%%" the rest are
 * --set assignments, one a line. Both modes (particle and hydrodynamic runs)
 * read every input. Properties checked beyond "no crash, no undefined
 * behaviour, no leak":
 *  - a rejection has a message that says where and what is accepted;
 *  - an accepted scene passes gf_scene_check, and the library plans it
 *    (gf_dem_bytes, gf_fields_dims_of, gf_dem_dt_limit) without fault;
 *  - what scene_write writes of it is read again, and written again gives
 *    the same text (the written scene is a fixed point).
 */
#include "fuzz_common.h"
#include "granflow/granflow.h"
#include "scene_io.h"

#define PATH "fuzz.ini"   /* no folder: particles.file is written as resolved */
#define MAX_SETS 16

typedef int (*parse_fn)(scene_file *, const char *, const char *, char *const *, int, char *, size_t);

/* scene_write into a string (caller frees); NULL when out of memory */
static char *written(const scene_file *sf)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *fp = open_memstream(&buf, &len);
    if (!fp) return NULL;
    scene_write(fp, sf);
    if (fclose(fp)) { free(buf); return NULL; }
    return buf;
}

static void one_mode(parse_fn parse, const char *mode, const char *text, char *const *sets, int nsets)
{
    scene_file sf;
    char err[2048] = "";
    int rc = parse(&sf, PATH, text, sets, nsets, err, sizeof err);
    FUZZ_REQUIRE(rc == 0 || rc == -1, "%s: return value %d", mode, rc);
    if (fuzz_verbose()) fprintf(stderr, "  %s: %s\n", mode, rc ? err : "accepted");
    if (rc) {
        fuzz_check_message(err, PATH);
        scene_free(&sf);
        return;
    }
    gf_fault is;
    FUZZ_REQUIRE(gf_scene_check(&sf.s, &is) == GF_OK, "%s: accepted scene fails gf_scene_check at %s", mode, is.key);
    (void)gf_dem_bytes(&sf.s);
    (void)gf_fields_bytes(&sf.s);
    (void)gf_dem_dt_limit(&sf.s);
    char *w1 = written(&sf);
    scene_free(&sf);
    if (!w1) return;
    scene_file back;
    rc = parse(&back, PATH, w1, NULL, 0, err, sizeof err);
    FUZZ_REQUIRE(rc == 0, "%s: the written scene is not read again: %s\n--- written:\n%s", mode, err, w1);
    char *w2 = written(&back);
    scene_free(&back);
    if (w2) FUZZ_REQUIRE(!strcmp(w1, w2), "%s: written twice, the texts differ\n--- first:\n%s\n--- second:\n%s", mode,
                         w1, w2);
    free(w1);
    free(w2);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size);
    if (!text) return 0;
    char *sets[MAX_SETS];
    int nsets = 0;
    char *sep = strstr(text, "\n%%\n");
    if (sep) {
        *sep = '\0';
        for (char *s = sep + 4; *s && nsets < MAX_SETS;) {
            char *nl = strchr(s, '\n');
            if (nl) *nl = '\0';
            sets[nsets++] = s;
            if (!nl) break;
            s = nl + 1;
        }
    }
    one_mode(scene_parse, "particles", text, sets, nsets);
    one_mode(scene_parse_hydro, "hydro", text, sets, nsets);
    free(text);
    return 0;
}
