#!/usr/bin/env bash
# Builds granflow with AddressSanitizer and UndefinedBehaviorSanitizer (plus
# float-cast-overflow, which -fsanitize=undefined leaves out in GCC) in a
# build directory of its own (build-sanitize/, or $GF_SANITIZE_DIR) and runs
# the test suites there. Undefined behaviour stops the test that hits it
# (-fno-sanitize-recover), as does any invalid memory access or leak.
#
#   tools/sanitize.sh                    every test (dem_determinism_none restricted, below)
#   tools/sanitize.sh --all              every test, dem_determinism_none in full
#   tools/sanitize.sh [meson test args]  e.g. one suite: --suite dem
#   GF_SANITIZE_TESTS="canary dem" tools/sanitize.sh
#                                        the default run restricted to the
#                                        tests named (the CI's own check,
#                                        tools/ci_selftest.sh; its logs go
#                                        to meson-logs/testlog-selected.*)
#
# dem_determinism_none, test_dem on the portable scalar body, is the only
# sanitized run of that body; by default it runs restricted, for CI time,
# with CK_RUN_CASE=variants instead of its case `determinism` (a second
# meson test call, logs in meson-logs/testlog-scalar-env.*): the golden runs of
# the three kernel variants (monodisperse; frictionless; both) on the dense,
# driven bed, which between them take every branch of the portable body's
# one flag-driven function (friction, rotation, polydispersity), without
# the general kernel's golden run and the team sizes (test_threads_same_bits,
# 600 disks, both run on the AVX2 and AVX-512 bodies here too). Measured
# under the sanitizers on two shared cores (load 4): the case `determinism`
# 411 s (test_determinism 93 s, test_threads_same_bits 229 s,
# test_determinism_variants 90 s); `variants` alone 125 s (78 s of CPU).
# Only the targets the tests need are built (no benchmarks). The build
# directory is configured once; it is reconfigured only when its options
# differ from these. Exits non-zero when a test fails.
set -euo pipefail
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
# quiet when it works; the tool's whole output when it fails
quiet() {
    local out
    out=$("$@" 2>&1) || { printf '%s\n' "$out" >&2; echo "sanitize.sh: failed in $dir: $*" >&2; exit 1; }
}
if [ ! -f "$dir/build.ninja" ]; then
    quiet meson setup "$dir" "$top" "${opts[@]}"
else
    # `meson configure` regenerates the build even with the same options:
    # only when one differs
    meson introspect "$dir" --buildoptions >"$probe/options.json"
    if ! python3 - "$probe/options.json" "${opts[@]}" <<'PY'
import json, sys
have = {o["name"]: o["value"] for o in json.load(open(sys.argv[1]))}
for a in sys.argv[2:]:
    k, v = a[2:].split("=", 1)
    h = have.get(k)
    if isinstance(h, list):
        h = " ".join(h)
    elif isinstance(h, bool):
        h = "true" if h else "false"
    if str(h) != v:
        sys.exit(1)
PY
    then
        quiet meson configure "$dir" "${opts[@]}"
    fi
fi

# halt at the first error of either sanitizer, with a stack trace
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

if [ $# -gt 0 ]; then
    quiet ninja -C "$dir"
    export CK_TIMEOUT_MULTIPLIER=8
    exec meson test -C "$dir" --print-errorlogs "$@"
fi
# the tests to run, by name (all, or those of $GF_SANITIZE_TESTS), and only
# what they need is built (not the benchmarks): meson's own list of the
# targets each test depends on
meson introspect "$dir" --tests --targets >"$probe/intro.json"
python3 - "$probe/intro.json" "$dir" "${GF_SANITIZE_TESTS:-}" >"$probe/plan" <<'PY'
import json, os, sys
path, top, only = sys.argv[1], sys.argv[2], sys.argv[3].split()
j = json.load(open(path))
tests = [t for t in j["tests"] if not only or t["name"] in only]
missing = sorted(set(only) - {t["name"] for t in j["tests"]})
if missing:
    sys.exit("sanitize.sh: GF_SANITIZE_TESTS names tests the build does not have: " + " ".join(missing))
ids = {d for t in tests for d in t["depends"]}
for t in j["targets"]:
    if t["id"] in ids:
        for f in t["filename"]:
            print("target " + os.path.relpath(f, top))
for t in tests:
    print("test " + t["name"])
PY
targets=() names=()
while IFS= read -r line; do
    case "$line" in
        "target "*) targets+=("${line#target }") ;;
        "test "*) names+=("${line#test }") ;;
    esac
done <"$probe/plan"
[ ${#names[@]} -gt 0 ] || { echo "sanitize.sh: no tests found in $dir (configure with tests enabled: the check library)" >&2; exit 2; }
# (no target named would build every target: only when there are some)
[ ${#targets[@]} -eq 0 ] || quiet ninja -C "$dir" "${targets[@]}"
# dem_determinism_none apart, restricted (header), unless --all
scalar=0
if [ $all = 0 ]; then
    rest=()
    for n in "${names[@]}"; do
        if [ "$n" = dem_determinism_none ]; then scalar=1; else rest+=("$n"); fi
    done
    names=(${rest[@]+"${rest[@]}"})
fi
echo "sanitize.sh: running ${#names[@]} tests under ASan+UBSan in $dir${GF_SANITIZE_TESTS:+ (only: $GF_SANITIZE_TESTS)}" >&2
# the suites' own Check timeouts stretch as meson's do (sanitized code runs several times slower)
export CK_TIMEOUT_MULTIPLIER=8
# (a restricted run keeps its logs apart: meson-logs/testlog-selected.*)
logbase=()
[ -z "${GF_SANITIZE_TESTS:-}" ] || logbase=(--logbase testlog-selected)
status=0
if [ ${#names[@]} -gt 0 ]; then
    meson test -C "$dir" --no-rebuild --print-errorlogs --timeout-multiplier 8 "${logbase[@]}" "${names[@]}" || status=$?
fi
if [ $scalar = 1 ]; then
    # the wrapper's env comes after meson's (the test's CK_RUN_CASE=determinism)
    echo "sanitize.sh: dem_determinism_none with CK_RUN_CASE=variants (tools/sanitize.sh --all: in full)" >&2
    rc=0
    meson test -C "$dir" --no-rebuild --print-errorlogs --timeout-multiplier 8 --logbase testlog-scalar \
        --wrapper 'env CK_RUN_CASE=variants' dem_determinism_none || rc=$?
    [ $rc = 0 ] || status=$rc
fi
[ $status = 0 ] || echo "sanitize.sh: tests failed under ASan+UBSan (exit $status; logs: $dir/meson-logs/)" >&2
exit $status
