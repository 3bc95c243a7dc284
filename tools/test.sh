#!/usr/bin/env bash
# Builds granflow (installing missing dependencies) and runs the test suites.
# Extra arguments go to `meson test` (e.g. one test: tools/test.sh canary).
# The build directory is build/, or $GF_BUILD_DIR. Exits with meson test's
# status: non-zero when a test fails.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/tools/setup.sh"
cd "$top"
meson test -C "${GF_BUILD_DIR:-build}" --print-errorlogs "$@"
