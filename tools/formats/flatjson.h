/* A JSON document flattened into named figures: members joined with '.',
 * array elements as name[i] (e.g. fields.dissipation.pearson_T32,
 * particle_lacey_end[1]). Numbers keep the text they were written with;
 * strings are kept quoted as written; true, false and null as words. */
#ifndef GF_TOOLS_FLATJSON_H
#define GF_TOOLS_FLATJSON_H
#include <stddef.h>

typedef struct flat_figure {
    char name[160];
    char text[160];   /* the value as written: 1.25e-3, "ok", true, null */
    int is_number;
    double num;       /* when is_number */
} flat_figure;

typedef struct flat_doc {
    flat_figure *f;
    int n, cap;
} flat_doc;

/* Parses text (one JSON value; trailing white space allowed). 0, or -1 with
 * "what, at byte N" in err. */
int flat_parse(flat_doc *d, const char *text, char *err, size_t errlen);

/* Adds one figure (name and value text; a number when the text parses as
 * one). 0, or -1 when out of memory. */
int flat_add(flat_doc *d, const char *name, const char *text);

/* The figure of that name, or NULL. */
const flat_figure *flat_find(const flat_doc *d, const char *name);

void flat_free(flat_doc *d);
#endif
