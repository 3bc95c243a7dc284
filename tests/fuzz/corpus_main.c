/*
 * Runs a fuzz target over corpus files, without libFuzzer: the regression
 * test of tests/fuzz/ (built with any compiler) and the way to replay a
 * crashing input.
 *
 *   fuzz_X_corpus PATH...   each PATH a file or a folder of files (not recursive)
 *
 * Exits 1 when no input was found (a corpus that went missing must not pass
 * quietly); a broken property aborts inside the target.
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { fprintf(stderr, "fuzz corpus: cannot open %s\n", path); return -1; }
    size_t cap = 1 << 16, len = 0;
    uint8_t *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + len, 1, cap - len, fp)) > 0) {
        len += got;
        if (len == cap) {
            uint8_t *b = realloc(buf, cap *= 2);
            if (!b) { free(buf); buf = NULL; }
            buf = b;
        }
    }
    fclose(fp);
    if (getenv("GF_FUZZ_VERBOSE")) fprintf(stderr, "%s\n", path);
    if (!buf) { fprintf(stderr, "fuzz corpus: out of memory reading %s\n", path); return -1; }
    LLVMFuzzerTestOneInput(buf, len);
    free(buf);
    return 0;
}

static int by_name(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

int main(int argc, char **argv)
{
    long inputs = 0;
    int bad = 0;
    for (int a = 1; a < argc; ++a) {
        struct stat st;
        if (stat(argv[a], &st)) { fprintf(stderr, "fuzz corpus: no such file or folder: %s\n", argv[a]); return 1; }
        if (!S_ISDIR(st.st_mode)) {
            bad |= run_file(argv[a]);
            inputs++;
            continue;
        }
        DIR *d = opendir(argv[a]);
        if (!d) { fprintf(stderr, "fuzz corpus: cannot read folder %s\n", argv[a]); return 1; }
        char **names = NULL;
        size_t n = 0;
        for (struct dirent *e; (e = readdir(d));) {
            if (e->d_name[0] == '.') continue;
            char **nn = realloc(names, sizeof *names * (n + 1));
            if (!nn) return 1;
            names = nn;
            size_t l = strlen(argv[a]) + strlen(e->d_name) + 2;
            names[n] = malloc(l);
            if (!names[n]) return 1;
            snprintf(names[n++], l, "%s/%s", argv[a], e->d_name);
        }
        closedir(d);
        qsort(names, n, sizeof *names, by_name);
        for (size_t i = 0; i < n; ++i) {
            bad |= run_file(names[i]);
            inputs++;
            free(names[i]);
        }
        free(names);
    }
    printf("fuzz corpus: %ld inputs run\n", inputs);
    if (inputs == 0) { fprintf(stderr, "fuzz corpus: no inputs found in the given paths\n"); return 1; }
    return bad ? 1 : 0;
}
