#!/usr/bin/env bash
# meson test selfcheck (full profile): runs the self-check and compares its
# output with the committed reference, tests/selfcheck.ref (its output on
# x86-64; regenerate with `build/granflow_selfcheck > tests/selfcheck.ref`
# after a deliberate change of the physics, with the goldens of test_dem).
# Exact figures must have the same bits, the others stay within their
# tolerances (tools/selfcheck_compare.py).
#   selfcheck_check.sh SELFCHECK COMPARE.py REFERENCE SCRATCH
set -euo pipefail
exe=$1 compare=$2 ref=$3 out=$4
"$exe" > "$out"
python3 "$compare" "$ref" "$out" --names reference this-build
