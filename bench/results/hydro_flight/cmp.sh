#!/bin/bash
# cmp.sh SCENE PARTICLE_RUN LABEL [granflow hydro options...]: the model of
# SCENE for 2 driven cycles against the particle fields of PARTICLE_RUN; one
# line: frames (mean over the 100 phase frames) and cycle averages of the
# relative L2 of vx, vy, phi, and the model's seconds per driven cycle.
# GRANFLOW names the program (default build/tools/granflow).
set -o pipefail
S=$1; R=$2; L=$3; shift 3
out=$(${GRANFLOW:-build/tools/granflow} hydro "$S" --set run.cycles=2 --quiet --compare "$R" "$@" 2>&1 | tail -1) || true
echo "$out" | python3 -c "
import json,sys
t=sys.stdin.read()
try: d=json.loads(t)
except Exception: print('$L', 'FAILED', t[:300]); sys.exit(1)
c=d.get('compare',{}); m=c.get('mean',{}); a=c.get('cycle_average',{})
print('%-40s frames %.3f %.3f %.3f  avg %.3f %.3f %.3f  s/cyc %.3f rho_clamp %s eta_clamp %s %s'%('$L',m.get('vx',0),m.get('vy',0),m.get('phi',0),a.get('vx',0),a.get('vy',0),a.get('phi',0),d.get('model_s_per_cycle',0),d.get('clamped_rho_max'),d.get('clamped_eta_max'),d.get('status')))
"
