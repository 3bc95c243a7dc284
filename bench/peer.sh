#!/usr/bin/env bash
# Side-by-side runs of granflow and LAMMPS (lmp) on the same scene and step
# count, one after the other, on this machine.
#
#   bench/peer.sh [--granflow PATH] [--scene vshake-2000] [--repeats N] [--seeds N]
#                 [--threads T] [--drive-steps S] [--table]
#
# --table: the speed table of the project (bench/README.md), in one run, each
# repeat interleaving: granflow one worker, LAMMPS serial, granflow --threads 2,
# LAMMPS on two MPI ranks (mpirun -np 2), then, while a busy loop keeps one
# core busy, granflow one worker and two. Wall times are of the whole process
# (start-up included), medians over the repeats; the ratios:
#   lammps serial / granflow one worker
#   lammps two ranks / granflow two workers
#   granflow two workers / one, as it is
#   granflow two workers / one, one core kept busy
#
# Timing: for each repeat, granflow then LAMMPS on the default seed; prints the
# median wall time of each and their ratio (particle-steps per second).
# Statistics: for --seeds N > 0, both codes run N different seeds and the script
# prints mean_ke and mean_com_y over the driven phase, per seed, with the mean
# and standard deviation across seeds for each code.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
gf="$top/build/tools/granflow"
scene=vshake-2000
repeats=3
seeds=0
threads=1
drive=""
table=0
while [ $# -gt 0 ]; do
  case "$1" in
    --granflow) gf=$2; shift 2 ;;
    --scene) scene=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --drive-steps) drive=$2; shift 2 ;;
    --table) table=1; shift ;;
    *) echo "peer.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
ini="$top/tools/scenes/$scene.ini"
lin="$here/peers/$scene.in"
[ -f "$ini" ] || { echo "peer.sh: no scene $ini" >&2; exit 2; }
dt=$(sed -n 's/^dt *= *\([0-9.eE+-]*\).*/\1/p' "$ini" | head -1)
settle=$(sed -n 's/^settle_time *= *\([0-9.eE+-]*\).*/\1/p' "$ini" | head -1)
period=$(sed -n 's/^period *= *\([0-9.eE+-]*\).*/\1/p' "$ini" | head -1)
settle_steps=$(awk -v a="$settle" -v b="$dt" 'BEGIN{printf "%d", a/b + 0.5}')
cycle_steps=$(awk -v a="$period" -v b="$dt" 'BEGIN{printf "%d", a/b + 0.5}')
[ -n "$drive" ] || drive=$cycle_steps
cycles=$(awk -v a="$drive" -v b="$cycle_steps" 'BEGIN{printf "%d", a/b}')
[ "$cycles" -ge 1 ] || { echo "peer.sh: --drive-steps must be at least one cycle ($cycle_steps)" >&2; exit 2; }
drive=$((cycles * cycle_steps))
n=$(sed -n 's/^count *= *\([0-9]*\).*/\1/p' "$ini" | head -1)
steps=$((settle_steps + drive))
have_lmp=0
command -v lmp >/dev/null 2>&1 && have_lmp=1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
simd=$("$gf" version | sed 's/.*simd=//')
echo "# machine: $cpu; granflow simd=$simd threads=$threads; scene $scene, $n particles, $settle_steps settle + $drive driven steps"

run_gf() { # seed -> prints "wall mean_ke mean_com_y"
  local topt=""
  [ "$threads" = 1 ] || topt="--threads $threads"
  "$gf" run "$ini" --quiet $topt --set run.cycles="$cycles" --set scene.seed="$1" |
    tail -1 | sed 's/[{}"]//g' | tr ',' '\n' |
    awk -F: '/^wall_s/{w=$2} /^mean_ke/{k=$2} /^mean_com_y/{c=$2} END{print w, k, c}'
}
run_lmp() { # seed -> prints "wall mean_ke mean_com_y" (driven phase, thermo samples after settling)
  sed -e "s/random(0,1,12345)/random(0,1,$1)/" -e "s/0.02 0.02 0.0 777/0.02 0.02 0.0 $((777 + $1))/" "$lin" > "$tmp/in.lmp"
  local t0 t1
  t0=$(date +%s.%N)
  lmp -in "$tmp/in.lmp" -var settle_steps "$settle_steps" -var drive_steps "$drive" -var thermo_every 100 \
      -log none -screen "$tmp/screen.txt" >/dev/null
  t1=$(date +%s.%N)
  awk -v s="$settle_steps" -v w="$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}')" \
      '$1 ~ /^[0-9]+$/ && NF == 5 && $1 > s {k += $4; c += $5; m++} END {print w, k/m, c/m}' "$tmp/screen.txt"
}
median() { sort -g | awk '{a[NR]=$1} END{ if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2 }'; }

wall_of() { # command... -> prints the process wall time in seconds
  local t0 t1
  t0=$(date +%s.%N)
  "$@" > /dev/null 2>&1 || { echo "peer.sh: failed: $*" >&2; exit 1; }
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.3f", b-a}'
}
if [ "$table" = 1 ]; then
  [ $have_lmp = 1 ] || { echo "peer.sh: --table needs lmp and mpirun (apt-get install lammps openmpi-bin)" >&2; exit 2; }
  cp "$lin" "$tmp/in.lmp"
  gfrun() { "$gf" run "$ini" --quiet --set run.cycles="$cycles" --threads "$1"; }
  lmp1() { lmp -in "$tmp/in.lmp" -var settle_steps "$settle_steps" -var drive_steps "$drive" -var thermo_every 1000 -log none -screen none; }
  lmp2() { mpirun --allow-run-as-root -np 2 lmp -in "$tmp/in.lmp" -var settle_steps "$settle_steps" -var drive_steps "$drive" \
             -var thermo_every 1000 -log none -screen none; }
  for f in g1 l1 g2 l2 b1 b2; do : > "$tmp/$f"; done
  for r in $(seq 1 "$repeats"); do
    a=$(wall_of gfrun 1); echo "$a" >> "$tmp/g1"
    b=$(wall_of lmp1); echo "$b" >> "$tmp/l1"
    c=$(wall_of gfrun 2); echo "$c" >> "$tmp/g2"
    e=$(wall_of lmp2); echo "$e" >> "$tmp/l2"
    sh -c 'while :; do :; done' & hog=$!
    f=$(wall_of gfrun 1); echo "$f" >> "$tmp/b1"
    g=$(wall_of gfrun 2); echo "$g" >> "$tmp/b2"
    kill $hog; wait $hog 2>/dev/null || true
    echo "repeat $r wall_s: granflow 1 worker $a, lammps serial $b, granflow 2 workers $c, lammps 2 ranks $e; one core busy: granflow 1 worker $f, 2 workers $g"
  done
  for f in g1 l1 g2 l2 b1 b2; do eval "m_$f=$(median < "$tmp/$f")"; done
  echo "median wall_s: granflow 1 worker $m_g1, lammps serial $m_l1, granflow 2 workers $m_g2, lammps 2 ranks $m_l2; one core busy: granflow 1 worker $m_b1, 2 workers $m_b2"
  awk -v g1="$m_g1" -v l1="$m_l1" -v g2="$m_g2" -v l2="$m_l2" -v b1="$m_b1" -v b2="$m_b2" 'BEGIN{
    printf "lammps serial / granflow one worker     %.2f\n", l1 / g1
    printf "lammps two ranks / granflow two workers %.2f\n", l2 / g2
    printf "granflow two workers / one              %.2f\n", g1 / g2
    printf "the same, one core kept busy            %.2f\n", b1 / b2 }'
  exit 0
fi

if [ "$repeats" -gt 0 ]; then
  : > "$tmp/gf.t"; : > "$tmp/lmp.t"
  for r in $(seq 1 "$repeats"); do
    g=$(run_gf 12345); echo "$g" | awk '{print $1}' >> "$tmp/gf.t"
    echo "repeat $r granflow wall_s $(echo "$g" | awk '{print $1}')"
    if [ $have_lmp = 1 ]; then
      l=$(run_lmp 12345); echo "$l" | awk '{print $1}' >> "$tmp/lmp.t"
      echo "repeat $r lammps   wall_s $(echo "$l" | awk '{print $1}')"
    fi
  done
  mg=$(median < "$tmp/gf.t")
  echo "granflow median wall_s $mg particle_steps_per_s $(awk -v w="$mg" -v s=$steps -v n=$n 'BEGIN{printf "%.4g", s*n/w}')"
  if [ $have_lmp = 1 ]; then
    ml=$(median < "$tmp/lmp.t")
    echo "lammps median wall_s $ml particle_steps_per_s $(awk -v w="$ml" -v s=$steps -v n=$n 'BEGIN{printf "%.4g", s*n/w}')"
    echo "speed ratio granflow/lammps $(awk -v a="$mg" -v b="$ml" 'BEGIN{printf "%.3f", b/a}')"
  else
    echo "lammps: lmp not installed (apt-get install lammps), no ratio"
  fi
fi

if [ "$seeds" -gt 0 ]; then
  for s in $(seq 1 "$seeds"); do
    seed=$((12344 + s))
    g=$(run_gf "$seed"); echo "seed $seed granflow $g" | tee -a "$tmp/gf.s"
    if [ $have_lmp = 1 ]; then l=$(run_lmp "$seed"); echo "seed $seed lammps   $l" | tee -a "$tmp/lmp.s"; fi
  done
  for code in gf lmp; do
    [ -f "$tmp/$code.s" ] || continue
    awk -v c="$code" '{k[NR]=$5; y[NR]=$6; sk+=$5; sy+=$6} END {
      mk=sk/NR; my=sy/NR; for(i=1;i<=NR;i++){vk+=(k[i]-mk)^2; vy+=(y[i]-my)^2}
      sdk = NR>1 ? sqrt(vk/(NR-1)) : 0; sdy = NR>1 ? sqrt(vy/(NR-1)) : 0
      printf "%s over %d seeds: mean_ke %.4f +- %.4f (sd)  mean_com_y %.4f +- %.4f (sd)\n", (c=="gf"?"granflow":"lammps"), NR, mk, sdk, my, sdy }' "$tmp/$code.s"
  done
fi
