#!/usr/bin/env bash
# Builds granflow (installing missing dependencies) and runs the test suites.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/tools/setup.sh"
cd "$top"
meson test -C build --print-errorlogs "$@"
