#!/usr/bin/env bash
# Tapping from a loose start (issue 24): tools/scenes/taps-loose-500.ini,
# 500 disks placed on the lattice and settled with friction settle_mu = 1
# (bulk packing fraction about 0.80, against 0.841 for frictionless
# settling; bench/taps_packing.sh), then tapped with friction MU at the
# paper's four intensities. A tap is one period (T = 1) of the floor at
# A (1 - cos 2 pi t / T), Gamma = A (2 pi / T)^2 / g, then 2 time units at
# rest; dt = 2e-4 (the contact time / 28). Seeds 2 and 3 run 10^3 taps at
# every Gamma, seed 1 10^3 at the Gammas not in LONG and 10^4 at those in
# LONG. One worker a run, JOBS runs at a time.
#   MU=0.5 LONG="1.4 2.7" bench/taps_campaign.sh OUTDIR [BUILD] [JOBS]
# A rerun keeps the runs whose CSV is complete. Writes
# OUTDIR/taps_G<Gamma>_s<seed>.csv (tap,phi: the bulk packing
# fraction after every tap) and .json (the run's summary, with phi_settled).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:?usage: MU=0.5 LONG=\"1.4 2.7\" bench/taps_campaign.sh OUTDIR [BUILD] [JOBS]}
gf=${2:-$top/build}/tools/granflow
jobs=${3:-2}
mu=${MU:-0.5}
long=${LONG-1.4 2.7}
mkdir -p "$out"
one() {   # gamma seed taps: a run whose CSV is complete is kept (rerun to resume)
  local d="$out/run_G$1_s$2" csv="$out/taps_G$1_s$2.csv"
  if [ -f "$csv" ] && [ "$(wc -l < "$csv")" -eq $(($3 + 1)) ]; then return 0; fi
  rm -rf "$d"
  if "$gf" run "$top/tools/scenes/taps-loose-500.ini" --threads 1 --set contact.mu="$mu" --set drive.gamma="$1" \
       --set scene.seed="$2" --set run.cycles="$3" --out "$d" > "$out/taps_G$1_s$2.json" 2> "$d.log"; then
    cp "$d/taps.csv" "$csv.part" && mv "$csv.part" "$csv"
    rm -rf "$d" "$d.log"
  else
    echo "taps: Gamma $1 seed $2 failed; its log: $d.log" >&2
    return 255   # xargs stops
  fi
}
export -f one; export out gf top mu
{
  for s in 2 3; do for g in 1.4 1.8 2.3 2.7; do echo "$g $s 1000"; done; done
  for g in 1.4 1.8 2.3 2.7; do case " $long " in *" $g "*) ;; *) echo "$g 1 1000";; esac; done
  for g in $long; do echo "$g 1 10000"; done
} | xargs -P "$jobs" -L 1 bash -c 'one "$@"' _
echo "taps: done in $out (mu $mu)" >&2
