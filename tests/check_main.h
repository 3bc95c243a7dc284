/* The one entry point of the Check suites: a test file ends with
 *
 *     CHECK_MAIN(dem_suite)
 *
 * (one or more suite constructors, each `Suite *name(void)`), and its main
 * runs them as every suite always ran: one runner, srunner_run_all with
 * CK_NORMAL output, exit status 0 when every case passed and 1
 * (EXIT_FAILURE) when any failed or erred.
 *
 * Check itself reads the environment while it runs, so what the tests, the
 * meson entries and the tools set works unchanged: CK_RUN_CASE (one case,
 * e.g. `determinism`, `variants`, `frictionless` in tests/meson.build and
 * tools/sanitize.sh), CK_RUN_SUITE, CK_INCLUDE_TAGS and CK_EXCLUDE_TAGS,
 * CK_FORK=no (run in one process, for a debugger), CK_DEFAULT_TIMEOUT and
 * CK_TIMEOUT_MULTIPLIER, and CK_LOG_FILE_NAME, CK_XML_LOG_FILE_NAME,
 * CK_TAP_LOG_FILE_NAME. No suite parses argv. The output mode is fixed at
 * CK_NORMAL (CK_VERBOSITY is read only with CK_ENV, which no suite used).
 *
 * Suite names say the area first (tests/README.md): `dem`, `dem.extreme`,
 * `fields`, `fields.convection`, `safety.naninf`, ... */
#ifndef GF_CHECK_MAIN_H
#define GF_CHECK_MAIN_H
#include <check.h>
#include <stddef.h>
#include <stdlib.h>

typedef Suite *(*check_suite_fn)(void);

/* Runs the n suites in one runner; the exit status main returns. */
static inline int check_run(const check_suite_fn *suites, size_t n)
{
    SRunner *sr = srunner_create(suites[0]());
    for (size_t i = 1; i < n; ++i) srunner_add_suite(sr, suites[i]());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

#define CHECK_MAIN(...) \
    int main(void) \
    { \
        static const check_suite_fn suites_[] = { __VA_ARGS__ }; \
        return check_run(suites_, sizeof suites_ / sizeof suites_[0]); \
    }
#endif
