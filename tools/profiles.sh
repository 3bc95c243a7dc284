#!/usr/bin/env bash
# Builds the reduced profiles of the library and runs the suites each holds:
#   hydro-mix       hydrodynamics and mixing only (no particles, fields, fits)
#   particles       the particle solver only, without friction, lid and noise
#   smallest        the particle solver only, and of it only what a frictionless
#                   bed of equal disks in an open box needs: no friction, rotation,
#                   polydispersity, lid or noise (with granflow-plan, whose table
#                   for scenes/smallest-400.ini the README shows)
# (the full profile is build/, which tools/test.sh runs), and prints the
# code size of every stage of every profile (size(1) on the archive's
# objects, host compiler, release). Extra arguments go to meson setup.
#   tools/profiles.sh            both profiles, their tests, the size table
#   tools/profiles.sh --sizes    only the size table of the profiles already built
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
"$top/tools/setup.sh" >/dev/null   # dependencies and build/ (the full profile)
declare -A opts=(
  [hydro-mix]="-Dparticles=false -Dfields=false -Dfit=false"
  [particles]="-Dfields=false -Dhydro=false -Dfit=false -Dmix=false -Dnoise=false -Dfriction=false -Dlid=false"
  [smallest]="-Dfields=false -Dhydro=false -Dfit=false -Dmix=false -Dnoise=false -Dfriction=false -Dlid=false -Drotation=false -Dpolydisperse=false"
)
sizes_only=0
[ "${1:-}" = --sizes ] && { sizes_only=1; shift; }
for p in hydro-mix particles smallest; do
  d=build-prof/$p
  if [ $sizes_only = 0 ]; then
    tools=false
    [ $p = smallest ] && tools=true   # granflow-plan
    [ -f "$d/build.ninja" ] || meson setup "$d" ${opts[$p]} -Dtools=$tools "$@" >/dev/null
    ninja -C "$d" >/dev/null
    echo "profiles: $p (${opts[$p]})"
    meson test -C "$d" --print-errorlogs 2>&1 | grep -E '^ *[0-9]+/[0-9]+ |^(Ok|Fail):' | sed 's/^/  /'
  fi
done
printf '%-12s %8s %8s %8s %8s %8s %8s %9s\n' profile core particles fields fit hydro mix total
for d in build build-prof/hydro-mix build-prof/particles build-prof/smallest; do
  [ -f "$d/libgranflow.a" ] || continue
  name=$([ "$d" = build ] && echo full || basename "$d")
  size "$d/libgranflow.a" | awk -v n="$name" 'NR > 1 {
      st = $6; sub(/^src_/, "", st); sub(/_.*/, "", st); if (st == "dem") st = "particles";
      t[st] += $1; tot += $1 }
    END { printf "%-12s %8d %8d %8d %8d %8d %8d %9d\n", n, t["core"], t["particles"], t["fields"], t["fit"], t["hydro"], t["mix"], tot }'
done
echo "(text bytes per stage: code and constants; x86-64 $(cc -dumpversion), the full profile with the SIMD level of build/)"
