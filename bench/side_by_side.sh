#!/usr/bin/env bash
# Two builds side by side on one scene: alternating runs of their
# bench_dem_avx512 (the micro figures and the worker speeds) and of
# `granflow run SCENE --quiet --set run.cycles=1 --threads T` (process wall
# times, T = 1 and 2), so that both see the same load of a shared machine.
#   bench/side_by_side.sh BASE_BUILD_DIR NEW_BUILD_DIR [SCENE.ini] [REPEATS]
# Prints one line a figure and run: "bench TAG REPEAT FIGURE VALUE" and
# "run TAG threadsT REPEAT SECONDS" (TAG base or new), with uptime before
# and after.
set -euo pipefail
B=$1 N=$2
scene=${3:-tools/scenes/vshake-2000.ini}
reps=${4:-5}
echo "# $(date -u +%FT%TZ) $(uptime)"
for r in 1 2 3; do
  for x in "base:$B" "new:$N"; do
    tag=${x%%:*} dir=${x#*:}
    "$dir/bench/bench_dem_avx512" "$scene" 2>&1 |
      grep -E "contact_kernel|particle_pass|rebuild_ns|call_setup|threads1 |threads2 |two_instances|speedup|capacity|plan_bytes_total|pairs_per" |
      awk -v t="$tag" -v r="$r" '{print "bench", t, r, $1, $2}'
  done
done
for r in $(seq 1 "$reps"); do
  for th in 1 2; do
    for x in "base:$B" "new:$N"; do
      tag=${x%%:*} dir=${x#*:}
      s=$( { /usr/bin/time -f "%e" "$dir/tools/granflow" run "$scene" --quiet --set run.cycles=1 --threads "$th" >/dev/null; } 2>&1 | tail -1)
      echo "run $tag threads$th $r $s"
    done
  done
done
echo "# $(date -u +%FT%TZ) $(uptime)"
