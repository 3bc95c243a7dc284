/* INI reader for scene files: [section] headers, key = value, ; or # comments. */
#ifndef GF_TOOLS_INI_H
#define GF_TOOLS_INI_H

#include <stddef.h>

typedef struct ini_entry {
    char section[32];
    char key[48];
    char value[512];
    int line;            /* 1-based line in the file; 0 for a --set override */
    int used;            /* set by the consumer when the key is known */
} ini_entry;

typedef struct ini_file {
    char path[512];
    ini_entry *e;
    int n, cap;
    struct { char name[32]; int line; } sec[64];  /* section headers, empty ones too */
    int nsec;
} ini_file;

/* Parses text; on a malformed line writes "file:line: what" into err and
 * returns -1. */
int ini_parse(ini_file *f, const char *path, const char *text, char *err, size_t errlen);

/* Reads and parses a file. */
int ini_load(ini_file *f, const char *path, char *err, size_t errlen);

/* Applies "section.key=value" as an override (adds the key when absent). */
int ini_set(ini_file *f, const char *assignment, char *err, size_t errlen);

/* The last entry for section.key, or NULL. */
ini_entry *ini_find(ini_file *f, const char *section, const char *key);

void ini_free(ini_file *f);

#endif
