#!/usr/bin/env bash
# The packing fractions the particle starts reach (issue 24): the bulk
# packing fraction (granflow run's phi_settled: the disks' area inside
# x in [2 d, W - 2 d], y in [2 d, top - 3 d]) after settling taps-500 for
# 40 time units (dt 2e-4, as bench/taps_campaign.sh), by placement and
# settling friction, over three seeds.
# Frictionless settling from the rain estimates random close packing; the
# loosest frictional start estimates random loose packing.
#   bench/taps_packing.sh [BUILD]      prints a Markdown table
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
gf=${1:-$top/build}/tools/granflow
scene=$top/tools/scenes/taps-500.ini
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "| placement | settle_mu | seed 1 | seed 2 | seed 3 | mean |"
echo "|---|---|---|---|---|---|"
for place in "rain 0.2" "rain 0.4" "lattice -"; do
  set -- $place
  for smu in 0 0.5 1 10; do
    row="| $1${2:+ }$([ "$2" = - ] || echo "$2") | $smu |"; sum=0
    for seed in 1 2 3; do
      args=(--set particles.placement=$1 --set contact.settle_mu=$smu --set scene.seed=$seed
            --set run.cycles=1 --set run.settle_time=40 --set run.dt=2e-4 --threads 1)
      [ "$2" = - ] || args+=(--set particles.rain_fraction=$2)
      "$gf" run "$scene" "${args[@]}" --out "$tmp/o" > "$tmp/j" 2> "$tmp/e" || { cat "$tmp/e" >&2; exit 1; }
      phi=$(grep -o '"phi_settled":[0-9.]*' "$tmp/j" | cut -d: -f2)
      [ -n "$phi" ] || { echo "no phi_settled in $(cat "$tmp/j")" >&2; exit 1; }
      row="$row $phi |"; sum=$(echo "$sum + $phi" | bc -l)
    done
    printf '%s %.4f |\n' "$row" "$(echo "$sum / 3" | bc -l)"
  done
done
