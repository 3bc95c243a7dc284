#!/usr/bin/env bash
# Builds the reduced profiles of the library and runs the suites each holds:
#   hydro-mix       hydrodynamics and mixing only (no particles, fields, fits)
#   particles       the particle solver only, without friction, lid and noise
#   smallest        the particle solver only, and of it only what a frictionless
#                   bed of equal disks in an open box needs: no friction, rotation,
#                   polydispersity, lid or noise (with granflow-plan, whose table
#                   for tools/scenes/smallest-400.ini tools/README.md shows)
# (the full profile is build/, or $GF_BUILD_DIR, which tools/test.sh runs),
# and prints the code size of every stage of every profile (size(1) on the
# archive's objects, host compiler, release). Extra arguments go to meson
# setup. Each profile's build and test output: build-prof/PROFILE.*.log.
#   tools/profiles.sh            the three profiles, their tests, the size table
#   tools/profiles.sh --sizes    only the size table of the profiles already built
#   GF_PROFILES_TESTS="canary" tools/profiles.sh
#                                only the named tests (meson test names or
#                                --suite S) in each profile (e.g. the CI's
#                                own check, tools/ci_selftest.sh; logs
#                                apart: build-prof/PROFILE.test-selected.log,
#                                meson-logs/testlog-selected.*)
# Exits non-zero when a build or a test of any profile fails (after running
# the tests of every profile: each prints its result lines, then the failing
# profiles are named).
set -euo pipefail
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
read -r -a only <<< "${GF_PROFILES_TESTS:-}"
failed=()
mkdir -p build-prof
for p in hydro-mix particles smallest; do
  d=build-prof/$p
  if [ $sizes_only = 0 ]; then
    tools=false
    [ $p = smallest ] && tools=true   # granflow-plan
    if [ ! -f "$d/build.ninja" ]; then
      meson setup "$d" ${opts[$p]} -Dtools=$tools "$@" >"$d.setup.log" 2>&1 ||
        { cat "$d.setup.log" >&2; echo "profiles: meson setup of $p failed ($d)" >&2; exit 1; }
    fi
    ninja -C "$d" >"$d.build.log" 2>&1 ||
      { cat "$d.build.log" >&2; echo "profiles: the build of $p failed ($d)" >&2; exit 1; }
    echo "profiles: $p (${opts[$p]})"
    # meson test's own status decides, not the filter's (the log keeps the
    # whole output, the failing tests' errors included)
    rc=0 log=$d.test.log
    if [ ${#only[@]} -eq 0 ]; then
      meson test -C "$d" --print-errorlogs >"$log" 2>&1 || rc=$?
    else
      log=$d.test-selected.log
      meson test -C "$d" --print-errorlogs --logbase testlog-selected "${only[@]}" >"$log" 2>&1 || rc=$?
    fi
    grep -E '^ *[0-9]+/[0-9]+ |^(Ok|Fail):' "$log" | sed 's/^/  /' || true
    if [ $rc != 0 ]; then
      cat "$log" >&2
      echo "profiles: $p: meson test failed (exit $rc; output above and in $log)" >&2
      failed+=("$p")
    fi
  fi
done
printf '%-12s %8s %8s %8s %8s %8s %8s %9s\n' profile core particles fields fit hydro mix total
full=${GF_BUILD_DIR:-build}
for d in "$full" build-prof/hydro-mix build-prof/particles build-prof/smallest; do
  [ -f "$d/libgranflow.a" ] || continue
  name=$([ "$d" = "$full" ] && echo full || basename "$d")
  size "$d/libgranflow.a" | awk -v n="$name" 'NR > 1 {
      st = $6; sub(/^src_/, "", st); sub(/_.*/, "", st); if (st == "dem") st = "particles";
      t[st] += $1; tot += $1 }
    END { printf "%-12s %8d %8d %8d %8d %8d %8d %9d\n", n, t["core"], t["particles"], t["fields"], t["fit"], t["hydro"], t["mix"], tot }'
done
echo "(text bytes per stage: code and constants; x86-64 $(cc -dumpversion), the full profile with the SIMD level of build/)"
if [ ${#failed[@]} -gt 0 ]; then
  echo "profiles: tests failed in ${failed[*]}" >&2
  exit 1
fi
