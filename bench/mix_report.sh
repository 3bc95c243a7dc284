#!/usr/bin/env bash
# The mixing report of the README: vshake-2000 against hshake-2000.
#
#   bench/mix_report.sh OUT [VS_ENS HS_ENS VS_RUN HS_RUN VS_HYDRO]
#
# Inputs (made under OUT when not given; about 25 minutes on two cores):
#   VS_ENS, HS_ENS   granflow ensemble SCENE --realizations 2 (2 x 100 cycles)
#   VS_RUN, HS_RUN   granflow run SCENE --out DIR (100 cycles, with the
#                    particles' own mixing, particle_mixing.csv)
#   VS_HYDRO         granflow hydro tools/scenes/vshake-2000-hydro.ini --out DIR
# Then, into OUT (about 25 minutes on one core):
#   nonoise/         compare-mixers of the ensembles, no noise, 500 cycles
#   enskog/          the same with the Enskog diffusivity
#   fit_vs, fit_hs   --fit-diffusivity against the particles over 100 cycles
#   calibrated_vs, calibrated_hs   the ensembles with the fitted factor, 1000 cycles
#   hydro_D, ens_D   the continuum model against the particles' fields, both
#                    with the calibrated vshake diffusivity as one uniform D
# and prints the table.
set -eu
G=${GRANFLOW:-build/tools/granflow}
O=${1:?usage: mix_report.sh OUT [VS_ENS HS_ENS VS_RUN HS_RUN VS_HYDRO]}
mkdir -p "$O"
VS_ENS=${2:-$O/vs-ens}; HS_ENS=${3:-$O/hs-ens}
VS_RUN=${4:-$O/vs-run}; HS_RUN=${5:-$O/hs-run}; VS_HYDRO=${6:-$O/vs-hydro}
[ -f "$VS_ENS/fields.gff" ] || "$G" ensemble tools/scenes/vshake-2000.ini --realizations 2 --threads 2 --out "$VS_ENS"
[ -f "$HS_ENS/fields.gff" ] || "$G" ensemble tools/scenes/hshake-2000.ini --realizations 2 --threads 2 --out "$HS_ENS"
[ -f "$VS_RUN/particle_mixing.csv" ] || "$G" run tools/scenes/vshake-2000.ini --threads 2 --quiet --out "$VS_RUN" >/dev/null
[ -f "$HS_RUN/particle_mixing.csv" ] || "$G" run tools/scenes/hshake-2000.ini --threads 2 --quiet --out "$HS_RUN" >/dev/null
[ -f "$VS_HYDRO/fields.gff" ] || "$G" hydro tools/scenes/vshake-2000-hydro.ini --quiet --out "$VS_HYDRO" >/dev/null

"$G" compare-mixers "$VS_ENS" "$HS_ENS" --cycles 500 --quiet --out "$O/nonoise" >"$O/nonoise.txt"
"$G" compare-mixers "$VS_ENS" "$HS_ENS" --cycles 500 --diffusivity enskog --quiet --out "$O/enskog" >"$O/enskog.txt"
"$G" mix "$VS_RUN" --cycles 100 --fit-diffusivity --out "$O/fit_vs" >"$O/fit_vs.txt"
"$G" mix "$HS_RUN" --cycles 100 --fit-diffusivity --out "$O/fit_hs" >"$O/fit_hs.txt"
fvs=$(sed -n 's/^fit: the particles mix as tracers with \([0-9.]*\) times.*/\1/p' "$O/fit_vs.txt")
fhs=$(sed -n 's/^fit: the particles mix as tracers with \([0-9.]*\) times.*/\1/p' "$O/fit_hs.txt")
"$G" mix "$VS_ENS" --cycles 1000 --diffusivity "enskog:$fvs" --out "$O/calibrated_vs" >"$O/calibrated_vs.txt"
"$G" mix "$HS_ENS" --cycles 1000 --diffusivity "enskog:$fhs" --out "$O/calibrated_hs" >"$O/calibrated_hs.txt"
dvs=$(sed -n 's/.*"diffusivity_mean": \([0-9.e+-]*\),.*/\1/p' "$O/calibrated_vs/summary.json")
"$G" mix "$VS_HYDRO" --cycles 500 --diffusivity "$dvs" --out "$O/hydro_D" >"$O/hydro_D.txt"
"$G" mix "$VS_ENS" --cycles 500 --diffusivity "$dvs" --out "$O/ens_D" >"$O/ens_D.txt"

echo "== no noise (500 cycles)"; cat "$O/nonoise.txt"
echo "== Enskog diffusivity (500 cycles)"; cat "$O/enskog.txt"
echo "== fitted against the particles (100 cycles)"; grep -h "^fit: the\|against the particles" "$O/fit_vs.txt" "$O/fit_hs.txt"
echo "== calibrated (1000 cycles)"; grep -h "cycles to Lacey" "$O/calibrated_vs.txt" "$O/calibrated_hs.txt"
echo "== continuum model against the particles' fields, D = $dvs (500 cycles)"; grep -h "cycles to Lacey" "$O/hydro_D.txt" "$O/ens_D.txt"
