#!/usr/bin/env bash
# The mixing stage's cost on every SIMD level, side by side: the bench_mix
# executables of BUILD (default build/) run interleaved ROUNDS times (default
# 3); the best of each figure and its ratio to the scalar level are printed.
set -eu
B=${1:-build}/bench
R=${2:-3}
levels=()
for l in none avx2 avx512; do [ -x "$B/bench_mix_$l" ] && levels+=("$l"); done
tmp=$(mktemp)
for r in $(seq "$R"); do
  for l in "${levels[@]}"; do "$B/bench_mix_$l" | sed "s/^/$l /" >>"$tmp"; done
done
awk '$2 ~ /^mix\.ns_/ { k = $1 " " $2; if (!(k in best) || $3 < best[k]) best[k] = $3; names[$2] = 1; lv[$1] = 1 }
     END { for (n in names) { printf "%-30s", n; for (l in lv) printf "  %s %7.2f ns (x%.2f)", l, best[l " " n], best["none " n] / best[l " " n]; printf "\n" } }' "$tmp" | sort
rm -f "$tmp"
