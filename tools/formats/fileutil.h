/* File helpers of the tools: whole-file reads, and writes that go to a
 * temporary name first and are renamed into place, so a crash mid-write never
 * leaves a half file under the final name. */
#ifndef GF_TOOLS_FILEUTIL_H
#define GF_TOOLS_FILEUTIL_H

#include <stdio.h>
#include <stddef.h>

int file_slurp(const char *path, char **text, size_t max_bytes, char *err, size_t errlen);
/* A whole file into a malloc'd block (*data, *n bytes, and a NUL after them):
 * 0, or -1 with err. file_slurp: the same for text, refusing a NUL byte. */
int file_read_bytes(const char *path, unsigned char **data, size_t *n, size_t max_bytes, char *err, size_t errlen);
FILE *file_open_tmp(const char *path, char *tmp, size_t tmplen, char *err, size_t errlen);
int file_commit(FILE *fp, const char *tmp, const char *path, char *err, size_t errlen);
/* Makes dir and its parents; -1 with err when one cannot be made or the path
 * is not a folder. */
int file_mkdirs(const char *dir, char *err, size_t errlen);
/* Checked before any work: a file can be written at path (not a folder; a
 * probe beside it is created and removed), a folder (or, where it does not
 * exist yet, its nearest existing parent) written into; nothing is made.
 * 0, or -1 with a message naming the path, why, and what is accepted. */
int file_check_writable(const char *path, char *err, size_t errlen);
int file_check_dir_writable(const char *dir, char *err, size_t errlen);

/* Copies the next line of *p (without its newline and a trailing '\r') into
 * buf and advances *p; 1 on success, 0 at the end of the text, -1 when the
 * line does not fit (buf then holds its start). */
int text_next_line(const char **p, char *buf, size_t n);

#endif
