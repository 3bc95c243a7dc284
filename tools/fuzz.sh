#!/usr/bin/env bash
# Fuzzes the scene reader, the particle CSV reader, the envelope table
# (gf_env_table_open, checksum fixed up) and the DEM checkpoint (gf_dem_restore,
# checksum fixed up) with libFuzzer (clang),
# under AddressSanitizer and UndefinedBehaviorSanitizer, in a build directory
# of its own (build-fuzz/, or $GF_FUZZ_DIR).
#
#   tools/fuzz.sh [--merge] [TARGET] [SECONDS]
#     TARGET   scene, particles, envelope, checkpoint or all (default all)
#     SECONDS  per target (default 180)
#     --merge  afterwards, add the new inputs that reach new code to
#              tests/fuzz/corpus/TARGET/ (libFuzzer's -merge=1)
#
# Seeds: tests/fuzz/corpus/TARGET/ (and tools/scenes/ for the scene target). New
# inputs go to build-fuzz/corpus-TARGET/, crashing ones to
# build-fuzz/artifacts/ (replay one with build/tests/fuzz/fuzz_TARGET_corpus
# FILE; once fixed, add it to tests/fuzz/corpus/TARGET/). The last lines of
# each run are libFuzzer's final figures: executions per second, edges
# covered (cov), features (ft), corpus size.
#
# Installs clang and libFuzzer's runtime with apt-get (Debian: clang,
# libclang-rt-dev) when the compiler cannot link -fsanitize=fuzzer. Every
# target runs its time; the script exits 1 when any of them stopped on a
# finding (a crash, a sanitizer report, a leak, an input slower than 25 s,
# running out of memory), 2 on bad arguments or no fuzzing compiler.
# GF_CI_CANARY=1 (the CI's own check, tools/ci_selftest.sh): the targets
# are replaced by one that crashes on every input, built in a scratch
# directory (build-fuzz/ is not touched), which must make the script fail.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
dir=${GF_FUZZ_DIR:-$top/build-fuzz}
merge=0
if [ "${1-}" = --merge ]; then merge=1; shift; fi
target=${1:-all}
secs=${2:-180}
case "$target" in
    scene|particles|envelope|checkpoint) targets=("$target") ;;
    all) targets=(scene particles envelope checkpoint) ;;
    *) echo "fuzz.sh: unknown target '$target'; accepted: scene, particles, envelope, checkpoint or all" >&2; exit 2 ;;
esac
case "$secs" in
    ''|*[!0-9]*) echo "fuzz.sh: SECONDS '$secs' is not accepted; accepted: a whole number of seconds" >&2; exit 2 ;;
esac

CC=${FUZZ_CC:-clang}
canary=${GF_CI_CANARY:-0}
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' >"$probe/p.c"
links() { command -v "$CC" >/dev/null 2>&1 && "$CC" -fsanitize=fuzzer,address,undefined "$probe/p.c" -o "$probe/p" 2>"$probe/err"; }
if ! links && [ "$CC" = clang ]; then
    # clang, and libFuzzer's runtime where Debian packages it apart
    # (libclang-rt-dev, bookworm on; before, clang's own dependencies hold it)
    pkgs=(clang)
    apt-cache show libclang-rt-dev >/dev/null 2>&1 && pkgs+=(libclang-rt-dev)
    echo "fuzz.sh: installing ${pkgs[*]} with apt-get" >&2
    sudo=""
    [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
fi
command -v "$CC" >/dev/null || { echo "fuzz.sh: $CC not found; libFuzzer needs clang (apt-get install clang)" >&2; exit 2; }
if ! links; then
    echo "fuzz.sh: $CC cannot link -fsanitize=fuzzer,address,undefined:" >&2
    cat "$probe/err" >&2
    echo "fuzz.sh: on Debian the runtime is in libclang-rt-dev (or libclang-common-N-dev for clang N)" >&2
    exit 2
fi

# quiet when it works; the tool's whole output when it fails
quiet() {
    local out
    out=$("$@" 2>&1) || { printf '%s\n' "$out" >&2; echo "fuzz.sh: failed in $dir: $*" >&2; exit 1; }
}
if [ "$canary" = 1 ]; then
    printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; if (n > 0) __builtin_trap(); return 0; }\n' >"$probe/canary.c"
    "$CC" -fsanitize=fuzzer,address,undefined "$probe/canary.c" -o "$probe/canary"
    echo "fuzz.sh: GF_CI_CANARY=1: fuzzing a target that crashes on every input instead (in $probe, removed at the end)" >&2
else
    if [ ! -f "$dir/build.ninja" ]; then
        quiet env CC="$CC" meson setup "$dir" "$top" -Dfuzz=true -Dsimd=none -Dbuildtype=debugoptimized \
            -Db_sanitize=address,undefined -Db_lundef=false \
            -Dc_args="-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined"
    fi
    quiet ninja -C "$dir" $(for t in "${targets[@]}"; do echo "tests/fuzz/fuzz_$t"; done)
    mkdir -p "$dir/artifacts"
fi

status=0
failed=()
for t in "${targets[@]}"; do
    seeds=("$top/tests/fuzz/corpus/$t")
    [ "$t" = scene ] && seeds+=("$top/tools/scenes")
    if [ "$canary" = 1 ]; then
        bin=$probe/canary work=$probe/corpus-$t log=$probe/fuzz-$t.log art=$probe/$t-
    else
        bin=$dir/tests/fuzz/fuzz_$t work=$dir/corpus-$t log=$dir/fuzz-$t.log art=$dir/artifacts/$t-
    fi
    mkdir -p "$work"
    echo "fuzz.sh: $t for ${secs}s (seeds: ${seeds[*]})" >&2
    rc=0
    "$bin" "$work" "${seeds[@]}" -max_total_time="$secs" -timeout=25 -print_final_stats=1 \
        -dict="$top/tests/fuzz/$t.dict" -artifact_prefix="$art" -max_len=8192 >"$log" 2>&1 || rc=$?
    grep -E '^#[0-9]+[[:space:]]+DONE|^stat::|^Done|ERROR|SUMMARY|artifact' "$log" || true
    if [ $rc -ne 0 ]; then
        echo "fuzz.sh: $t stopped on a finding (exit $rc); log: $log, the input: ${art}*" >&2
        status=1
        failed+=("$t")
    fi
    if [ $merge = 1 ] && [ "$canary" != 1 ]; then
        "$bin" -merge=1 "$top/tests/fuzz/corpus/$t" "$work" >"$dir/merge-$t.log" 2>&1 ||
            { echo "fuzz.sh: merging the new inputs of $t failed; log: $dir/merge-$t.log" >&2; status=1; }
        echo "fuzz.sh: $t corpus now $(ls "$top/tests/fuzz/corpus/$t" | wc -l) files" >&2
    fi
done
[ $status = 0 ] || echo "fuzz.sh: findings in ${failed[*]}" >&2
exit $status
