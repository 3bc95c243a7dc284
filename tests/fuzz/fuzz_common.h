/* What the fuzz targets of tests/fuzz/ share: the input as a string, the
 * rules every rejection message follows, and how a broken property stops the
 * run (abort, which libFuzzer and the corpus runner both report). */
#ifndef GF_FUZZ_COMMON_H
#define GF_FUZZ_COMMON_H
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* A property of the reader does not hold: say which and stop. */
#define FUZZ_REQUIRE(cond, ...) do { if (!(cond)) { \
        fprintf(stderr, "fuzz: %s:%d: property '%s' broken: ", __FILE__, __LINE__, #cond); \
        fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); abort(); } } while (0)

/* The input with a terminating NUL (the readers take text); NULL when out
 * of memory. Embedded NULs end the text early, as they would in a file read
 * by file_slurp. */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
    char *t = malloc(size + 1);
    if (!t) return NULL;
    memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

/* GF_FUZZ_VERBOSE set: the targets say what became of each input (for
 * looking at a corpus, not while fuzzing). */
static inline int fuzz_verbose(void)
{
    static int v = -1;
    if (v < 0) v = getenv("GF_FUZZ_VERBOSE") != NULL;
    return v;
}

/* A rejection says where (starting with the file's name, or "--set" for an
 * override) and what is accepted. */
static inline void fuzz_check_message(const char *err, const char *path)
{
    FUZZ_REQUIRE(err[0] != '\0', "a rejection without a message");
    if (strstr(err, "out of memory")) return;
    FUZZ_REQUIRE(!strncmp(err, path, strlen(path)) || !strncmp(err, "--set", 5),
                 "the message does not start with the file or --set: %s", err);
    FUZZ_REQUIRE(strstr(err, "accepted") != NULL, "the message does not say what is accepted: %s", err);
}
#endif
