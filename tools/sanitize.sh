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
# test_dem on the portable scalar body, which takes about two minutes under
# the sanitizers (the AVX2 body has the same lane width and kernels and runs
# in dem_determinism_avx2 in seconds). Measured on two shared cores: the
# default set in about 1.5 minutes after a build of 2 minutes, --all in 2.7.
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
ninja -C "$dir" >/dev/null

# halt at the first error of either sanitizer, with a stack trace
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

if [ $# -gt 0 ]; then
    exec meson test -C "$dir" --print-errorlogs "$@"
fi
if [ $all = 1 ]; then
    exec meson test -C "$dir" --print-errorlogs --timeout-multiplier 4
fi
# every test but the slow one, by name
mapfile -t names < <(meson test -C "$dir" --list 2>/dev/null | sed -n 's|^granflow:[^ ]* / ||p' |
                     grep -v -x -e dem_determinism_none)
echo "sanitize.sh: running ${#names[@]} tests under ASan+UBSan in $dir (left out: dem_determinism_none)" >&2
exec meson test -C "$dir" --print-errorlogs --timeout-multiplier 4 "${names[@]}"
