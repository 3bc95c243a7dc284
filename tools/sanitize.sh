#!/usr/bin/env bash
# Builds granflow with AddressSanitizer and UndefinedBehaviorSanitizer (plus
# float-cast-overflow, which -fsanitize=undefined leaves out in GCC) in a
# build directory of its own (build-sanitize/, or $GF_SANITIZE_DIR) and runs
# the test suites there. Undefined behaviour stops the test that hits it
# (-fno-sanitize-recover), as does any invalid memory access or leak.
#
#   tools/sanitize.sh                    every test but dem_determinism_none
#   tools/sanitize.sh --all              every test
#   tools/sanitize.sh [meson test args]  e.g. one suite: --suite dem
#
# Left out by default, for CI time: dem_determinism_none, the golden run of
# test_dem on the portable scalar body, which alone takes two minutes under
# the sanitizers (the AVX2 body has the same lane width and kernels and runs
# in dem_determinism_avx2 in seconds). Only the targets the tests need are
# built (no benchmarks). Measured on two shared cores: 2 min 40 s from an
# empty build directory (1 min 20 s of it the tests), 1 min 20 s once built.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
dir=${GF_SANITIZE_DIR:-$top/build-sanitize}
all=0
if [ "${1-}" = --all ]; then all=1; shift; fi

command -v meson >/dev/null 2>&1 || { echo "sanitize.sh: meson not found (tools/setup.sh installs it)" >&2; exit 2; }
# the sanitizer runtimes come with gcc; check that this compiler links them
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
echo 'int main(void){return 0;}' > "$probe/p.c"
if ! ${CC:-cc} -fsanitize=address,undefined "$probe/p.c" -o "$probe/p" 2>"$probe/err"; then
    echo "sanitize.sh: ${CC:-cc} cannot link -fsanitize=address,undefined:" >&2
    cat "$probe/err" >&2
    echo "sanitize.sh: on Debian the runtimes are in libasan and libubsan (installed with gcc)" >&2
    exit 2
fi

san="-fsanitize=float-cast-overflow -fno-sanitize-recover=undefined,float-cast-overflow"
opts=(-Db_sanitize=address,undefined -Db_lundef=false -Dbuildtype=debugoptimized
      "-Dc_args=$san" "-Dc_link_args=$san")
if [ ! -f "$dir/build.ninja" ]; then
    meson setup "$dir" "$top" "${opts[@]}" >/dev/null
else
    meson configure "$dir" "${opts[@]}" >/dev/null
fi

# halt at the first error of either sanitizer, with a stack trace
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

if [ $# -gt 0 ]; then
    ninja -C "$dir" >/dev/null
    export CK_TIMEOUT_MULTIPLIER=8
    exec meson test -C "$dir" --print-errorlogs "$@"
fi
# the tests to run, by name, and only what they need is built (not the
# benchmarks): meson's own list of the targets each test depends on
skip='dem_determinism_none'
[ $all = 1 ] && skip=''
mapfile -t plan < <(meson introspect "$dir" --tests --targets | python3 -c '
import json, os, sys
skip, top = sys.argv[1], sys.argv[2]
j = json.load(sys.stdin)
tests = [t for t in j["tests"] if t["name"] != skip]
ids = {d for t in tests for d in t["depends"]}
for t in j["targets"]:
    if t["id"] in ids:
        for f in t["filename"]:
            print("target " + os.path.relpath(f, top))
for t in tests:
    print("test " + t["name"])' "$skip" "$dir")
targets=() names=()
for line in "${plan[@]}"; do
    case "$line" in
        "target "*) targets+=("${line#target }") ;;
        "test "*) names+=("${line#test }") ;;
    esac
done
[ ${#names[@]} -gt 0 ] || { echo "sanitize.sh: no tests found in $dir (configure with tests enabled: the check library)" >&2; exit 2; }
ninja -C "$dir" "${targets[@]}" >/dev/null
echo "sanitize.sh: running ${#names[@]} tests under ASan+UBSan in $dir${skip:+ (left out: $skip)}" >&2
# the suites' own Check timeouts stretch as meson's do (sanitized code runs several times slower)
export CK_TIMEOUT_MULTIPLIER=8
exec meson test -C "$dir" --no-rebuild --print-errorlogs --timeout-multiplier 8 "${names[@]}"
