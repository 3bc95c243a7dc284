#!/usr/bin/env bash
# What a newcomer meets: a fresh clone of this repository's HEAD, then the
# README's two commands, timed, with the size of what the default run wrote.
# The README's time claims are this script's output.
#   bench/first_run.sh [WORKDIR]     (default: a new temporary folder; removed unless kept with KEEP=1)
# Prints one line per step (seconds) and exits non-zero when a step fails.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
mkdir -p "$work"
clone=$work/granflow
rm -rf "$clone"
git clone -q "$top" "$clone"
cd "$clone"
echo "first_run: $(git log -1 --format='%h %cd' --date=short) on $(nproc) cores, $(date -u +%Y-%m-%dT%H:%MZ)"
t0=$(date +%s)
tools/run.sh >"$work/run.out" 2>"$work/run.err" || { tail -20 "$work/run.err" >&2; echo "first_run: tools/run.sh failed" >&2; exit 1; }
t1=$(date +%s)
build_s=$(sed -n 's/^granflow: built in \([0-9]*\) s$/\1/p' "$work/run.err" | head -1)
echo "tools/run.sh: $((t1 - t0)) s (of which the build ${build_s:-?} s)"
out=out/vshake-2000-short
echo "default outputs: $(du -sh "$out" | cut -f1) in $(find "$out" -type f | wc -l) files; largest:"
find "$out" -type f -printf '%s %p\n' | sort -rn | head -5 | awk '{ printf "  %7.1f MB  %s\n", $1 / 1e6, $2 }'
t2=$(date +%s)
tools/test.sh >"$work/test.out" 2>"$work/test.err" || { tail -30 "$work/test.out" >&2; echo "first_run: tools/test.sh failed" >&2; exit 1; }
t3=$(date +%s)
echo "tools/test.sh: $((t3 - t2)) s; $(grep -E '^Ok:' "$work/test.out" | tr -s ' ') $(grep -E '^Fail:' "$work/test.out" | tr -s ' ')"
[ "${KEEP:-0}" = 1 ] || rm -rf "$work"
