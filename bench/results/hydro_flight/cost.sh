#!/bin/bash
# one-core cost of a driven cycle, particles against the models, interleaved
set -o pipefail
cd "$(dirname "$0")/../../.."
G=build/tools/granflow
for rep in 1 2; do
  $G run tools/scenes/vshake-2000.ini --set run.cycles=3 --threads 1 --quiet | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('particles vshake-2000, 1 thread: stepping s/cycle %.3f' % d['stepping_s_per_cycle'])"
  $G hydro tools/scenes/vshake-2000-hydro-flight.ini --skip-cycles 2 --set run.cycles=2 --quiet | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('model flight 20x32: s/cycle %.3f' % d['model_s_per_cycle'])"
  $G hydro tools/scenes/vshake-2000-hydro-flight.ini --skip-cycles 2 --set run.cycles=2 --set grid.cell=5 --quiet | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('model flight 10x16: s/cycle %.3f' % d['model_s_per_cycle'])"
  $G hydro tools/scenes/vshake-2000-hydro-fit.ini --skip-cycles 2 --set run.cycles=2 --set grid.cell=2.5 --set hydro.p0=0.445 --set hydro.rho_c=0.8011 --set hydro.c=0.03553 --set hydro.eta0=3.76 --set hydro.zeta0=55.11 --set hydro.slip_length=14.28 --quiet | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('model paper self-fit 20x32: s/cycle %.3f' % d['model_s_per_cycle'])"
  $G hydro tools/scenes/vshake-2000-hydro.ini --skip-cycles 1 --set run.cycles=1 --quiet | python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('model regression 50x80: s/cycle %.3f' % d['model_s_per_cycle'])"
done
