#!/bin/bash
# table.sh RUNS: the models against the particle runs in RUNS (made as the
# README says), periodic state (2 driven cycles after 2 skipped).
set -o pipefail
RUNS=$1
D=$(dirname "$0")
F=tools/scenes/vshake-2000-hydro-fit.ini
FL="--set hydro.tension=none --set hydro.p0=50.03 --set hydro.rho_c=0.805 --set hydro.c=0.5547 --set hydro.eta0=1.984 --set hydro.zeta0=5.091 --set hydro.slip_length=4.063 --set hydro.rho_onset=0.7066 --set hydro.wall_friction=2.123"
PA="--set hydro.p0=0.445 --set hydro.rho_c=0.8011 --set hydro.c=0.03553 --set hydro.eta0=3.76 --set hydro.zeta0=55.11 --set hydro.slip_length=14.28"
for ref in "vs-G2-m2::" "vs-G2-s1003::" "vs-G2.5-T8:--set drive.gamma=2.5 --set drive.period=8:" "vs-G1.5-T6:--set drive.gamma=1.5 --set drive.period=6:"; do
  R=$RUNS/${ref%%:*}; X=$(echo "$ref" | cut -d: -f2)
  "$D/cmp.sh" tools/scenes/vshake-2000-hydro.ini "$R" "${ref%%:*} regression 50x80" --skip-cycles 2 $X || exit 1
  "$D/cmp.sh" $F "$R" "${ref%%:*} paper self-fit 20x32" --skip-cycles 2 --set grid.cell=2.5 $PA $X || exit 1
  "$D/cmp.sh" $F "$R" "${ref%%:*} flight 20x32" --skip-cycles 2 --set grid.cell=2.5 $FL $X || exit 1
  "$D/cmp.sh" $F "$R" "${ref%%:*} flight 10x16" --skip-cycles 2 --set grid.cell=5 $FL $X || exit 1
done
