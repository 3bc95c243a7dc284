#!/usr/bin/env bash
# Builds granflow and runs the default scene: the reference vertical shaker
# (tools/scenes/vshake-2000.ini) shortened to 24 driven cycles (about a minute on
# two cores), then the mixing stage on its fields (100 cycles of tracers with
# the grains' own measured dispersion and collective motion as noise, the
# mixer's default, beside the particles' own 24: the fewest cycles whose
# collective motion settles), with the estimate's spread from the run's halves.
#   tools/run.sh                 default scene, results in out/vshake-2000-short/
#   tools/run.sh SCENE.ini ...   any scene, with granflow run's options
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/tools/setup.sh"
cd "$top"
if [ $# -gt 0 ]; then
  exec build/tools/granflow run "$@"
fi
out=out/vshake-2000-short
threads=$(nproc 2>/dev/null || echo 1)
[ "$threads" -le 2 ] || threads=2
echo "granflow: running tools/scenes/vshake-2000.ini for 24 cycles on $threads threads (the full scene has 100)" >&2
build/tools/granflow run tools/scenes/vshake-2000.ini --set run.cycles=24 --threads "$threads" --out "$out" --dump "$out/final.csv"
build/tools/granflow mix "$out" --cycles 100
echo "granflow: results in $out/ (summary.json, scene.ini, final.csv; fields: fields.gff, montage_*.png, velocity.png (--csv, --vtk: tables, VTK);" >&2
echo "          particle_mixing.csv; mixing: mix/mixing.csv, mix/summary.json, mix/*.png, mix/mixing.svg)." >&2
echo "granflow: the full scene: build/tools/granflow run tools/scenes/vshake-2000.ini --out out/vshake-2000" >&2
