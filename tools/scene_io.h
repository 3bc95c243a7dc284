/* Scene files <-> gf_scene, with messages that name file, line and key. */
#ifndef GF_TOOLS_SCENE_IO_H
#define GF_TOOLS_SCENE_IO_H

#include <stdio.h>
#include "granflow/scene.h"
#include "ini.h"

typedef struct scene_file {
    gf_scene s;
    char particle_file[512];   /* particles.file resolved against the scene's folder */
    ini_file ini;              /* kept for line numbers */
} scene_file;

/* Loads PATH, applies the --set overrides, checks everything.
 * Returns 0, or -1 with a message in err. */
int scene_load(scene_file *sf, const char *path, char *const *sets, int nsets,
               char *err, size_t errlen);

/* The same from text already in memory (for tests). */
int scene_parse(scene_file *sf, const char *path, const char *text, char *const *sets, int nsets,
                char *err, size_t errlen);

/* "file:line" (or "--set") of a key, for messages. */
const char *scene_where(scene_file *sf, const char *dotted_key, char *buf, size_t n);

/* Writes the scene with every key resolved. */
void scene_write(FILE *fp, const scene_file *sf);

void scene_free(scene_file *sf);

#endif
