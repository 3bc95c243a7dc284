/* Checkpoint files of granflow run (.gfc): named binary parts (the DEM
 * state, the field sums, the run's position, the scene text, ...), written
 * through a temporary name and renamed, with a checksum over the whole file
 * so a damaged or truncated file is refused before anything is used.
 *
 *   granflow-checkpoint 1
 *   part NAME BYTES\n<BYTES bytes>\n      (one each)
 *   checksum HEX16\n                      (FNV-1a 64 of every byte before this line)
 */
#ifndef GF_TOOLS_CHECKPOINT_IO_H
#define GF_TOOLS_CHECKPOINT_IO_H
#include <stddef.h>

typedef struct ck_part { const char *name; const void *data; size_t bytes; } ck_part;

/* Writes the parts to path (temporary name, then rename). 0, or -1 with err. */
int ckfile_write(const char *path, const ck_part *parts, int nparts, char *err, size_t errlen);

typedef struct ckfile {
    unsigned char *data;   /* the whole file */
    size_t size;
    ck_part part[16];
    int nparts;
    char path[512];
} ckfile;

/* Reads path and checks its first line, the parts' sizes and the checksum.
 * 0, or -1 with err naming the file and what is wrong. */
int ckfile_read(const char *path, ckfile *f, char *err, size_t errlen);

/* The part called name, or NULL (bytes set to 0). */
const void *ckfile_find(const ckfile *f, const char *name, size_t *bytes);

void ckfile_free(ckfile *f);

/* Compares two scene texts (as scene_write gives them) line by line, comment
 * lines aside. 0 when equal; else 1 with the dotted key of the first line that
 * differs in key, and the two lines (trimmed to fit) in a and b. */
int scene_text_diff(const char *x, const char *y, char *key, size_t keylen, char *a, char *b, size_t linelen);
#endif
