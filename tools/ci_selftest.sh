#!/usr/bin/env bash
# The CI's own check: every script .ci/run calls must fail when a test
# fails. Each is run with a deliberately failing case (GF_CI_CANARY=1) and
# must exit non-zero with the failure named in its output; the three that
# run meson test are run once more the same way without the canary and must
# exit zero (so that their failure came from the canary and nothing else):
#
#   test.sh      tools/test.sh --logbase ci-selftest canary         build/
#   sanitize.sh  GF_SANITIZE_TESTS=canary tools/sanitize.sh         build-sanitize/
#   profiles.sh  GF_PROFILES_TESTS=canary tools/profiles.sh         build-prof/*
#   cross.sh     tools/cross.sh tolerances                          build-cross/x86-64
#   fuzz.sh      tools/fuzz.sh all 1                                (a scratch directory)
#
# The failing case: for the meson test scripts, the test `canary` (top of
# tests/meson.build, in every profile), which fails when GF_CI_CANARY=1; for
# cross.sh, which compares self-check outputs, the x86-64 reference with one
# figure's last bit flipped (written apart, build-cross/selfcheck-x86-64-canary.txt);
# for fuzz.sh, a target that crashes on every input, built in a scratch
# directory. test.sh, sanitize.sh and profiles.sh go through their usual
# code (set-up, build, meson test, its status) with the test run restricted
# to the canary; cross.sh runs its cheapest step (tolerances: the x86-64
# reference and 25 runs of the self-check, no cross compiler; aarch64 takes
# twice as long, m7 longer); fuzz.sh one second per target. cross.sh and
# fuzz.sh are not run again without the canary: their CI steps, just
# before, are that run (and a second fuzz run would overwrite its logs).
#
# No build directory is reconfigured or rebuilt when the scripts have run
# before, as in .ci/run, which calls this last: the runs only check that
# their builds are current, and their logs go apart (meson's to
# meson-logs/ci-selftest.* or testlog-selected.*, the scripts' whole output
# to build-selftest/). A build directory that was not current is built as
# its script would build it, and a line says so. Run alone on a clean clone,
# it builds what the scripts build. $GF_BUILD_DIR stands for build/, as in
# tools/test.sh.
#
#   tools/ci_selftest.sh [test] [sanitize] [profiles] [cross] [fuzz]   (default: all)
#
# Prints one line per script and case; exits 1 when a script swallowed the
# failure (or failed without it).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
logs=build-selftest
mkdir -p "$logs"

which=()
for a in "$@"; do
  case $a in
    test|sanitize|profiles|cross|fuzz) which+=("$a") ;;
    -h|--help) sed -n '2,39p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "ci_selftest.sh: unknown argument $a (test, sanitize, profiles, cross, fuzz)" >&2; exit 2 ;;
  esac
done
[ ${#which[@]} -gt 0 ] || which=(test sanitize profiles cross fuzz)

t0=$(date +%s.%N)
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
bad=0

# ninja's log of every build directory: what grew was built
ninja_logs() {
  local f
  for f in "${GF_BUILD_DIR:-build}/.ninja_log" build-sanitize/.ninja_log build-prof/*/.ninja_log build-cross/*/.ninja_log build-fuzz/.ninja_log; do
    [ -f "$f" ] && echo "$f $(wc -l <"$f")"
  done
  return 0
}

# check SCRIPT CASE WANT PATTERN COUNT COMMAND...: runs COMMAND, its output to
# build-selftest/; WANT fail: it must exit non-zero, pass: zero; and its
# output must match the extended regular expression PATTERN at least COUNT
# times (the canary's own result line: the case did run)
check() {
  local script=$1 case=$2 want=$3 pattern=$4 count=$5 rc=0 n t what
  shift 5
  local log=$logs/$script-$case.log
  t=$(date +%s.%N)
  "$@" >"$log" 2>&1 || rc=$?
  n=$(grep -cE "$pattern" "$log" || true)
  if [ "$want" = fail ]; then what="fails on a failing test"; else what="passes without it"; fi
  if [ "$want" = fail ] && [ $rc = 0 ]; then
    echo "$script: $what: FAILED (exit 0: the failure was swallowed; output: $log)"
    bad=1
  elif [ "$want" = pass ] && [ $rc != 0 ]; then
    echo "$script: $what: FAILED (exit $rc; output: $log)"
    bad=1
  elif [ "$n" -lt "$count" ]; then
    echo "$script: $what: FAILED (exit $rc, but /$pattern/ in the output $n times, not $count: the case did not run as meant; output: $log)"
    bad=1
  else
    echo "$script: $what: ok (exit $rc, $(since "$t") s)"
  fi
}

before=$(ninja_logs)
for w in "${which[@]}"; do
  case $w in
    test)
      check test.sh canary fail 'canary[[:space:]]+FAIL' 1 env GF_CI_CANARY=1 tools/test.sh --logbase ci-selftest canary
      check test.sh plain pass 'canary[[:space:]]+OK' 1 env -u GF_CI_CANARY tools/test.sh --logbase ci-selftest canary ;;
    sanitize)
      check sanitize.sh canary fail 'canary[[:space:]]+FAIL' 1 env GF_CI_CANARY=1 GF_SANITIZE_TESTS=canary tools/sanitize.sh
      check sanitize.sh plain pass 'canary[[:space:]]+OK' 1 env -u GF_CI_CANARY GF_SANITIZE_TESTS=canary tools/sanitize.sh ;;
    profiles)
      # the canary in each of the three profiles
      check profiles.sh canary fail 'canary[[:space:]]+FAIL' 3 env GF_CI_CANARY=1 GF_PROFILES_TESTS=canary tools/profiles.sh
      check profiles.sh plain pass 'canary[[:space:]]+OK' 3 env -u GF_CI_CANARY GF_PROFILES_TESTS=canary tools/profiles.sh ;;
    cross)
      # the perturbed figure fails the spread of the 24 runs and the run without FMA
      check cross.sh canary fail 'GF_CI_CANARY=1: reference|FAIL: |disagrees with x86-64' 4 env GF_CI_CANARY=1 tools/cross.sh tolerances ;;
    fuzz)
      # both targets stop on the canary's crash
      check fuzz.sh canary fail 'stopped on a finding' 2 env GF_CI_CANARY=1 tools/fuzz.sh all 1 ;;
  esac
done
after=$(ninja_logs)
if [ "$before" != "$after" ]; then
  # not a failure: the scripts built what was not current, as they would in CI
  { diff <(echo "$before") <(echo "$after") || true; } |
    awk '/^>/ { d = $2; sub(/\/\.ninja_log$/, "/", d); print "ci_selftest.sh: note: built in " d " (it was not current)" }'
fi
if [ $bad != 0 ]; then
  echo "ci_selftest.sh: a CI script swallowed a failure or failed without one (lines above; outputs in $logs/) in $(since "$t0") s" >&2
  exit 1
fi
echo "ci_selftest.sh: every script fails on a failing test, in $(since "$t0") s" >&2
