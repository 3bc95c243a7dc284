#!/usr/bin/env bash
# Fuzzes the scene reader and the particle CSV reader with libFuzzer (clang),
# under AddressSanitizer and UndefinedBehaviorSanitizer, in a build directory
# of its own (build-fuzz/, or $GF_FUZZ_DIR).
#
#   tools/fuzz.sh [--merge] [TARGET] [SECONDS]
#     TARGET   scene, particles or all (default all)
#     SECONDS  per target (default 180)
#     --merge  afterwards, add the new inputs that reach new code to
#              tests/fuzz/corpus/TARGET/ (libFuzzer's -merge=1)
#
# Seeds: tests/fuzz/corpus/TARGET/ (and scenes/ for the scene target). New
# inputs go to build-fuzz/corpus-TARGET/, crashing ones to
# build-fuzz/artifacts/ (replay one with build/tests/fuzz/fuzz_TARGET_corpus
# FILE; once fixed, add it to tests/fuzz/corpus/TARGET/). The last lines of
# each run are libFuzzer's final figures: executions per second, edges
# covered (cov), features (ft), corpus size.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
dir=${GF_FUZZ_DIR:-$top/build-fuzz}
merge=0
if [ "${1-}" = --merge ]; then merge=1; shift; fi
target=${1:-all}
secs=${2:-180}
case "$target" in
    scene|particles) targets=("$target") ;;
    all) targets=(scene particles) ;;
    *) echo "fuzz.sh: unknown target '$target'; accepted: scene, particles or all" >&2; exit 2 ;;
esac
case "$secs" in
    ''|*[!0-9]*) echo "fuzz.sh: SECONDS '$secs' is not accepted; accepted: a whole number of seconds" >&2; exit 2 ;;
esac

CC=${FUZZ_CC:-clang}
command -v "$CC" >/dev/null || { echo "fuzz.sh: $CC not found; libFuzzer needs clang (apt-get install clang)" >&2; exit 2; }
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' >"$probe/p.c"
if ! "$CC" -fsanitize=fuzzer,address,undefined "$probe/p.c" -o "$probe/p" 2>"$probe/err"; then
    echo "fuzz.sh: $CC cannot link -fsanitize=fuzzer,address,undefined:" >&2
    cat "$probe/err" >&2
    echo "fuzz.sh: on Debian the runtime is in libclang-rt-dev (or libclang-common-N-dev for clang N)" >&2
    exit 2
fi

if [ ! -f "$dir/build.ninja" ]; then
    CC="$CC" meson setup "$dir" "$top" -Dfuzz=true -Dsimd=none -Dbuildtype=debugoptimized \
        -Db_sanitize=address,undefined -Db_lundef=false \
        -Dc_args="-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined" >/dev/null
fi
ninja -C "$dir" $(for t in "${targets[@]}"; do echo "tests/fuzz/fuzz_$t"; done) >/dev/null

mkdir -p "$dir/artifacts"
status=0
for t in "${targets[@]}"; do
    seeds=("$top/tests/fuzz/corpus/$t")
    [ "$t" = scene ] && seeds+=("$top/scenes")
    work="$dir/corpus-$t"
    mkdir -p "$work"
    echo "fuzz.sh: $t for ${secs}s (seeds: ${seeds[*]})" >&2
    set +e
    "$dir/tests/fuzz/fuzz_$t" "$work" "${seeds[@]}" -max_total_time="$secs" -print_final_stats=1 \
        -dict="$top/tests/fuzz/$t.dict" -artifact_prefix="$dir/artifacts/$t-" -max_len=8192 \
        >"$dir/fuzz-$t.log" 2>&1
    rc=$?
    set -e
    grep -E '^#[0-9]+[[:space:]]+DONE|^stat::|^Done|ERROR|SUMMARY|artifact' "$dir/fuzz-$t.log" || true
    [ $rc -eq 0 ] || { echo "fuzz.sh: $t stopped on a finding (exit $rc); log: $dir/fuzz-$t.log" >&2; status=1; }
    if [ $merge = 1 ]; then
        "$dir/tests/fuzz/fuzz_$t" -merge=1 "$top/tests/fuzz/corpus/$t" "$work" >"$dir/merge-$t.log" 2>&1
        echo "fuzz.sh: $t corpus now $(ls "$top/tests/fuzz/corpus/$t" | wc -l) files" >&2
    fi
done
exit $status
