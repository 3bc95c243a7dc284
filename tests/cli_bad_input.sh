#!/usr/bin/env bash
# Bad input to `granflow run`: every case must exit nonzero and say on stderr
# which file (and line) is wrong and what is accepted. Plus one positive
# round trip: --dump from the smoke scene, then placement = file from the dump.
#
# usage: cli_bad_input.sh GRANFLOW_BINARY SCRATCH_DIR
set -u

GF=${1:?usage: cli_bad_input.sh GRANFLOW_BINARY SCRATCH_DIR}
T=${2:?usage: cli_bad_input.sh GRANFLOW_BINARY SCRATCH_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
SMOKE=$HERE/../tools/scenes/smoke-200.ini

mkdir -p "$T" || exit 1
T=$(cd "$T" && pwd)

pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; shift; for m in "$@"; do echo "     $m"; done; }

# expect_fail NAME "SUBSTR"... -- ARGS...: runs $GF ARGS, wants exit != 0 and
# every SUBSTR in stderr.
expect_fail() {
    local name=$1; shift
    local want=()
    while [ $# -gt 0 ] && [ "$1" != "--" ]; do want+=("$1"); shift; done
    shift
    local out=$T/stdout.txt errf=$T/stderr.txt rc
    "$GF" "$@" >"$out" 2>"$errf"
    rc=$?
    local err
    err=$(cat "$errf")
    if [ $rc -eq 0 ]; then bad "$name" "exit 0, expected nonzero" "stderr: $err"; return; fi
    if [ $rc -ge 128 ]; then bad "$name" "killed by signal (exit $rc)" "stderr: $err"; return; fi
    for w in "${want[@]}"; do
        if [[ "$err" != *"$w"* ]]; then bad "$name" "stderr lacks: $w" "stderr: $err"; return; fi
    done
    ok "$name (exit $rc): $err"
}

# A small scene with placement = file; $1 = scene path, $2 = CSV name, $3 = count.
write_file_scene() {
    cat >"$1" <<EOF
; two disks read from a CSV
[scene]
name = cli-bad
dimension = 2
seed = 1

[particles]
count = $3
diameter_min = 0.8
diameter_max = 1.2
areal_density = 1.2732395447351628
placement = file
file = $2

[contact]
model = hooke_history
kn = 1.0e5
gamma_n = 63.4
kt = 28571.428571428572
gamma_t = 31.7
mu = 0.5

[container]
width = 10
height = 0

[drive]
mode = vertical
gamma = 2.0
period = 7.0

[gravity]
g = 1.0

[run]
dt = 1.4e-4
settle_time = 0.01
cycles = 0
frames_per_cycle = 10

[grid]
cell = 1.0
EOF
}

# --- the scene file itself ---
expect_fail "missing scene file" "$T/no-such-scene.ini" "cannot open" -- run "$T/no-such-scene.ini"
# GAP: the message for a missing file names the file and the reason but not "accepted".
if [[ "$(cat "$T/stderr.txt")" != *accepted* ]]; then
    echo "     GAP: no \"accepted\" in: $(cat "$T/stderr.txt")"
fi

expect_fail "unknown option" "'--bogus'" "accepted: --set section.key=value" -- \
    run "$SMOKE" --bogus
expect_fail "option without its value" "--dump needs a value" "accepted" -- run "$SMOKE" --dump
expect_fail "two scenes" "second scene" "accepted: one SCENE.ini" -- run "$SMOKE" "$SMOKE"

write_file_scene "$T/typo.ini" typo.csv 2
sed -i 's/^kn = 1.0e5$/kn = 1.0e5x/' "$T/typo.ini"
expect_fail "scene value does not parse" "$T/typo.ini:17:" "contact.kn" "accepted" -- run "$T/typo.ini"

# --- particle CSVs ---
write_file_scene "$T/overlap.ini" overlap.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n2.5,0.6,0,0,0,1\n' >"$T/overlap.csv"
expect_fail "overlapping particles" "$T/overlap.csv" "particles 0 and 1" "data lines 2 and 3" \
    "overlap" "accepted" -- run "$T/overlap.ini"

write_file_scene "$T/outside.ini" outside.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n50,0.6,0,0,0,1\n' >"$T/outside.csv"
expect_fail "particle outside the container" "$T/outside.csv:3:" "particle 1" "inside the container" \
    "accepted" -- run "$T/outside.ini"

write_file_scene "$T/bigd.ini" bigd.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n5,1.5,0,0,0,3\n' >"$T/bigd.csv"
expect_fail "particle diameter above diameter_max" "$T/bigd.csv:3:" "particle 1" "accepted" -- run "$T/bigd.ini"

write_file_scene "$T/spin.ini" spin.csv 2
sed -i 's/^mu = 0.5$/mu = 0/' "$T/spin.ini"
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n5,0.6,0,0,0.75,1\n' >"$T/spin.csv"
expect_fail "a spin for a frictionless scene (which keeps none)" "$T/spin.csv:3:" "particle 1" "spin 0.75" \
    "keeps no spins" "accepted: spin 0" -- run "$T/spin.ini"

write_file_scene "$T/count.ini" count.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n4,0.6,0,0,0,1\n6,0.6,0,0,0,1\n' >"$T/count.csv"
expect_fail "particle count mismatch" "$T/count.ini:13:" "$T/count.csv" "holds 3 particles" \
    "particles.count = 2" "accepted" -- run "$T/count.ini"

write_file_scene "$T/csvbad.ini" csvbad.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n4,0.6,0,0,0\n' >"$T/csvbad.csv"
expect_fail "particle CSV with too few columns" "$T/csvbad.csv:3:" "too few columns" "accepted" -- \
    run "$T/csvbad.ini"

write_file_scene "$T/nocsv.ini" nocsv.csv 2
expect_fail "particle CSV missing" "$T/nocsv.csv" "cannot open" -- run "$T/nocsv.ini"

# --- time step above the stability limit ---
write_file_scene "$T/dt.ini" dt.csv 2
printf 'x,y,vx,vy,w,d\n2,0.6,0,0,0,1\n4,0.6,0,0,0,1\n' >"$T/dt.csv"
expect_fail "dt above the stability limit (--set)" "--set run.dt" "run.dt = 0.5" "stability limit" \
    "accepted: dt <=" -- run "$T/dt.ini" --set run.dt=0.5
sed -i 's/^dt = 1.4e-4$/dt = 0.5/' "$T/dt.ini"
expect_fail "dt above the stability limit (file)" "$T/dt.ini:36:" "stability limit" "accepted: dt <=" -- \
    run "$T/dt.ini"
# the limit is t_0 / 10 of the lightest pair (two d = 0.8 disks: 5.62e-4):
# just above it refused, just below it run
sed -i 's/^dt = 0.5$/dt = 1.4e-4/' "$T/dt.ini"
expect_fail "dt just above the stability limit" "--set run.dt" "stability limit 0.000562" "t_0 / 10" \
    "accepted: dt <= 0.000562" -- run "$T/dt.ini" --set run.dt=5.7e-4
if "$GF" run "$T/dt.ini" --set run.dt=5.6e-4 --quiet >"$T/dt_ok.json" 2>"$T/dt_ok.err"; then
    ok "dt just below the stability limit runs"
else
    bad "dt just below the stability limit runs" "$(cat "$T/dt_ok.err")"
fi

# --- contact capacity: a disk of diameter 2 ringed by 18 of diameter 0.4 ---
write_file_scene "$T/ring.ini" ring.csv 19
awk 'BEGIN { print "x,y,vx,vy,w,d"; print "10,2.401,0,0,0,2";
             for (k = 0; k < 18; k++) { a = 2 * 3.14159265358979 * k / 18;
                 printf "%.7f,%.7f,0,0,0,0.4\n", 10 + 1.1995 * cos(a), 2.401 + 1.1995 * sin(a) } }' >"$T/ring.csv"
RING_SETS=(--set particles.diameter_min=0.4 --set particles.diameter_max=2.0 --set container.width=20)
expect_fail "more neighbours than solver.neighbors" "--set solver.neighbors" "more than solver.neighbors = 12" \
    "accepted: a larger solver.neighbors" -- run "$T/ring.ini" "${RING_SETS[@]}" --set solver.neighbors=12
if "$GF" run "$T/ring.ini" "${RING_SETS[@]}" --set solver.neighbors=24 --quiet >"$T/ring_ok.json" 2>"$T/ring_ok.err"; then
    ok "the ring with solver.neighbors = 24 runs"
else
    bad "the ring with solver.neighbors = 24 runs" "$(cat "$T/ring_ok.err")"
fi
expect_fail "--set out of range" "--set run.cycles" "accepted" -- run "$SMOKE" --set run.cycles=-1
expect_fail "--set malformed" "--set" "run.cycles" -- run "$SMOKE" --set run.cycles

# --- positive round trip: lattice -> --dump -> placement = file ---
roundtrip() {
    local name=$1; shift
    local rc last
    "$GF" "$@" >"$T/stdout.txt" 2>"$T/stderr.txt"
    rc=$?
    last=$(tail -n 1 "$T/stdout.txt")
    if [ $rc -ne 0 ]; then bad "$name" "exit $rc" "stderr: $(cat "$T/stderr.txt")"; return 1; fi
    if [[ "$last" != "{"*'"status":"ok"'*"}" ]]; then bad "$name" "last stdout line: $last"; return 1; fi
    ok "$name: $last"
}
if [ ! -r "$SMOKE" ]; then
    bad "smoke scene readable" "$SMOKE"
else
    rm -f "$T/dump.csv"
    if roundtrip "smoke-200 shortened with --dump" run "$SMOKE" --quiet --set run.settle_time=0.05 \
        --set run.cycles=0 --dump "$T/dump.csv"; then
        n=$(($(grep -c . "$T/dump.csv") - 1))
        if [ "$(head -n 1 "$T/dump.csv")" = "x,y,vx,vy,w,d" ] && [ "$n" -eq 200 ]; then
            ok "dump holds a header and 200 particles"
        else
            bad "dump holds a header and 200 particles" "header: $(head -n 1 "$T/dump.csv"), lines: $n"
        fi
        sed 's/^placement = lattice$/placement = file\nfile = dump.csv/' "$SMOKE" >"$T/from-dump.ini"
        if grep -q '^file = dump.csv$' "$T/from-dump.ini"; then
            roundtrip "smoke-200 from its dump (placement = file)" run "$T/from-dump.ini" --quiet \
                --set run.settle_time=0.05 --set run.cycles=0
        else
            bad "rewrite smoke-200 to placement = file" "no 'placement = lattice' line in $SMOKE"
        fi
    fi
fi

# --- insisting on a dt above the limit: a settled bed blows up, and says so ---
if "$GF" run "$SMOKE" --quiet --set drive.mode=none --set run.settle_time=8 --set run.cycles=0 \
    --dump "$T/settled.csv" >/dev/null 2>"$T/settled.err"; then
    sed 's/^placement = lattice$/placement = file\nfile = settled.csv/' "$SMOKE" >"$T/settled.ini"
    expect_fail "a blow-up with run.allow_unstable_dt" "--set run.allow_unstable_dt" "blew up" \
        "accepted: dt <= 0.000562" -- run "$T/settled.ini" --set drive.mode=none --set run.settle_time=1 \
        --set run.cycles=0 --set run.dt=3.4e-3 --set run.allow_unstable_dt=true
else
    bad "settle smoke-200 for the blow-up case" "$(cat "$T/settled.err")"
fi

# --- the field grid ---
expect_fail "grid finer than allowed" "grid.cell" "accepted: a number in [diameter_min / 4, width]" -- \
    run "$SMOKE" --set grid.cell=0.1
expect_fail "zero frames per cycle" "run.frames_per_cycle" "accepted: an integer in 1" -- \
    run "$SMOKE" --set run.frames_per_cycle=0
expect_fail "samples per frame not a number" "--samples-per-frame" "accepted: an integer in 1 .. 1000" -- \
    run "$SMOKE" --samples-per-frame 0

# --- ensembles and accumulator files ---
expect_fail "ensemble without --realizations" "--realizations N is required" -- ensemble "$SMOKE"
expect_fail "ensemble of zero realizations" "--realizations '0'" "accepted: an integer in 1" -- \
    ensemble "$SMOKE" --realizations 0
expect_fail "ensemble of an undriven scene" "needs a driven scene" "accepted" -- \
    ensemble "$SMOKE" --realizations 2 --set drive.mode=none --out "$T/ens-none"
E=$T/ens
rm -rf "$E"
if "$GF" ensemble "$SMOKE" --realizations 3 --threads 2 --quiet --set run.settle_time=1 --set run.cycles=1 \
    --out "$E" >"$T/ens.json" 2>"$T/ens.err"; then
    ok "ensemble of 3 realizations, 2 at a time"
    # merging the realizations' files in another order gives the same sums (same checksum)
    if "$GF" merge "$E/realizations/seed_9.gff" "$E/realizations/seed_7.gff" "$E/realizations/seed_8.gff" \
        -o "$T/merged.gff" >/dev/null 2>"$T/merge.err" &&
        [ "$(grep -a '^checksum' "$T/merged.gff")" = "$(grep -a '^checksum' "$E/fields.gff")" ]; then
        ok "merge of the realizations equals the ensemble's accumulator"
    else
        bad "merge of the realizations equals the ensemble's accumulator" "$(cat "$T/merge.err")"
    fi
    cp "$T/merged.gff" "$T/keep.gff"
    expect_fail "merge of a realization twice" "seed 7" "count it twice" "accepted: distinct seeds" -- \
        merge "$E/fields.gff" "$E/realizations/seed_7.gff" -o "$T/merged.gff"
    if cmp -s "$T/merged.gff" "$T/keep.gff"; then ok "a failed merge leaves its output file as it was"
    else bad "a failed merge leaves its output file as it was"; fi
    expect_fail "merge of a file that is not an accumulator" "$SMOKE" "not a granflow accumulator" "accepted" -- \
        merge "$SMOKE" -o "$T/x.gff"
    head -c 3000 "$E/fields.gff" >"$T/cut.gff"
    expect_fail "merge of a truncated accumulator" "$T/cut.gff" "truncated" -- merge "$T/cut.gff" -o "$T/x.gff"
    cp "$E/fields.gff" "$T/flip.gff"
    size=$(stat -c %s "$T/flip.gff")
    printf '\x55' | dd of="$T/flip.gff" bs=1 seek=$((size - 100)) conv=notrunc 2>/dev/null
    expect_fail "merge of an accumulator with a damaged sum" "$T/flip.gff" "the sums are damaged" -- \
        merge "$T/flip.gff" -o "$T/x.gff"
    "$GF" ensemble "$SMOKE" --realizations 1 --seed 100 --quiet --set run.settle_time=1 --set run.cycles=1 \
        --set contact.mu=0.3 --out "$T/ens-mu" >/dev/null 2>&1
    expect_fail "merge of accumulators of different scenes" "different scenes" "[contact] mu = 0.5" "[contact] mu = 0.3" \
        "accepted: accumulators of one scene" -- merge "$E/fields.gff" "$T/ens-mu/fields.gff" -o "$T/x.gff"
    expect_fail "merge with nothing to write" "nothing to write" -- merge "$E/fields.gff"
    "$GF" ensemble "$SMOKE" --realizations 1 --quiet --set run.settle_time=1 --set run.cycles=1 \
        --set grid.cell=2 --out "$T/ens-gridded" >/dev/null 2>&1
    # compare: a run against itself is exact; against another seed finite; grids must match
    if "$GF" compare "$E/fields.gff" "$E/fields.gff" >"$T/cmp.json" 2>"$T/cmp.err" &&
        grep -q '"mean":{"vx":0,"vy":0,"phi":0}' "$T/cmp.json" &&
        python3 - "$T/cmp.json" <<'PY'
import json, sys
r = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])['l2']['regions']['bins']
ok = len(r) == 10 and all(abs(sum(b['mass'].values()) - 1) < 2e-3 and not any(b['vy'].values()) for b in r)
sys.exit(0 if ok else 1)
PY
    then
        ok "compare of an accumulator with itself gives zero errors (in every region; the regions' mass shares sum to 1)"
    else
        bad "compare of an accumulator with itself gives zero errors" "$(cat "$T/cmp.json" "$T/cmp.err")"
    fi
    # its pictures: a montage per field and the same, labelled (title, rows, tiles, grey scales with values)
    if "$GF" compare "$E/fields.gff" "$E/fields.gff" --out "$T/cmp-out" >/dev/null 2>"$T/cmp.err" &&
        [ -s "$T/cmp-out/compare_vy.png" ] && grep -q 'href="compare_vy.png"' "$T/cmp-out/compare_vy.svg" &&
        grep -q '>reference</text>' "$T/cmp-out/compare_vy.svg" && grep -q '>cycle average</text>' "$T/cmp-out/compare_phi.svg" &&
        grep -q 'frame tiles (velocity' "$T/cmp-out/compare_vx.svg"; then
        ok "compare writes its montages labelled (compare_*.svg beside compare_*.png)"
    else
        bad "compare writes its montages labelled" "$(cat "$T/cmp.err"; ls "$T/cmp-out")"
    fi
    # a model on cells twice the reference's is read at the reference's cell centres
    if "$GF" compare "$T/ens-gridded/fields.gff" "$E/fields.gff" >"$T/cmp2.json" 2>"$T/cmp.err" &&
        python3 - "$T/cmp2.json" <<'PY'
import json, math, sys
m = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])['l2']['mean']
sys.exit(0 if all(math.isfinite(v) and 0 < v < 10 for v in m.values()) else 1)
PY
    then
        ok "compare of a model on coarser cells against the reference's (finite, nonzero errors)"
    else
        bad "compare of a model on coarser cells" "$(cat "$T/cmp2.json" "$T/cmp.err")"
    fi
    "$GF" ensemble "$SMOKE" --realizations 1 --quiet --set run.settle_time=1 --set run.cycles=1 \
        --set run.frames_per_cycle=5 --out "$T/ens-frames" >/dev/null 2>&1
    expect_fail "compare of different phase frames" "the grids differ" \
        "accepted: the same container and run.frames_per_cycle" -- compare "$E/fields.gff" "$T/ens-frames/fields.gff"
    expect_fail "compare with one input" "two inputs needed" -- compare "$E/fields.gff"

else
    bad "ensemble of 3 realizations, 2 at a time" "$(cat "$T/ens.err")"
fi

# --- the hydrodynamic model ---
H=$T/hydro.ini
{ cat "$SMOKE"; printf '\n[hydro]\np0 = 1\nrho_c = 0.85\nc = 0.15\neta0 = 2\nfill_phi = 0.8\nfill_height = 8\ndomain_height = 22\neta_max = 1e4\n'; } >"$H"
expect_fail "hydro without a [hydro] section" "no [hydro] section" "accepted" -- hydro "$SMOKE"
sed 's/^rho_c = 0.85$/rho_c = 2/' "$H" >"$T/hydro-rc.ini"
expect_fail "hydro with rho_c out of range" "$T/hydro-rc.ini:" "hydro.rho_c = 2 is out of range" \
    "accepted: a number in (0, 1]" -- hydro "$T/hydro-rc.ini"
sed '/^p0 = 1$/d' "$H" >"$T/hydro-nop0.ini"
expect_fail "hydro without p0" "missing key 'p0' in [hydro]" "accepted" -- hydro "$T/hydro-nop0.ini"
expect_fail "hydro with an unknown [hydro] key" "unknown key 'viscosity' in [hydro]" "accepted: material_density" -- \
    hydro "$H" --set hydro.viscosity=3
expect_fail "hydro with an unknown stress form" "hydro.stress" "accepted: paper (zeta - 2/3 eta, the reference) or 2d" \
    -- hydro "$H" --set hydro.stress=3d
expect_fail "hydro with an unknown tension" "hydro.tension" "accepted: viscous (the paper's" -- \
    hydro "$H" --set hydro.tension=some
expect_fail "hydro with the pressure's onset above rho_c" "hydro.rho_onset = 0.9 is out of range" \
    "accepted: 0 (the paper's pressure law) or a number in (0, rho_c)" -- hydro "$H" --set hydro.rho_onset=0.9
expect_fail "hydro with a negative wall friction" "hydro.wall_friction = -1 is out of range" \
    "accepted: 0 (none) or a number in (0, 1e6]" -- hydro "$H" --set hydro.wall_friction=-1
expect_fail "hydro with a negative internal friction" "hydro.internal_friction = -0.5 is out of range" \
    "accepted: 0 (none) or a number in (0, 1e6]" -- hydro "$H" --set hydro.internal_friction=-0.5
expect_fail "hydro with empty_inviscid not a boolean" "hydro.empty_inviscid" "accepted: false (the paper's" -- \
    hydro "$H" --set hydro.empty_inviscid=2
expect_fail "hydro skipping a negative number of cycles" "--skip-cycles" "accepted: an integer in 0 .. 100000" -- \
    hydro "$H" --skip-cycles -1
expect_fail "hydro over its work budget" "GF_ERR_BUDGET" "accepted: a larger hydro.max_substeps" -- \
    hydro "$H" --quiet --set run.settle_time=0.1 --set hydro.max_substeps=1 --set hydro.tick=1
if "$GF" hydro "$H" --quiet --set run.settle_time=1 --set run.cycles=1 --out "$T/hydro-out" >"$T/hydro.json" 2>"$T/hydro.err" &&
    [ -s "$T/hydro-out/fields.gff" ] && [ ! -e "$T/hydro-out/fields.csv" ] && [ -s "$T/hydro-out/velocity.png" ] && grep -q '"status":"ok"' "$T/hydro.json" &&
    "$GF" hydro "$H" --quiet --set run.settle_time=1 --set run.cycles=1 --set hydro.stress=2d --out "$T/hydro-2d" \
        >/dev/null 2>>"$T/hydro.err" && grep -q '^stress = 2d$' "$T/hydro-2d/scene.ini" &&
    "$GF" hydro "$H" --quiet --set run.settle_time=1 --set run.cycles=1 --skip-cycles 1 --set hydro.tension=none \
        --set hydro.rho_onset=0.7 --set hydro.wall_friction=0.5 --set hydro.empty_inviscid=true --out "$T/hydro-flight" \
        >"$T/hydro-flight.json" 2>>"$T/hydro.err" && grep -q '^tension = none$' "$T/hydro-flight/scene.ini" &&
    grep -q '^rho_onset = 0.7$' "$T/hydro-flight/scene.ini" && grep -q '^wall_friction = 0.5$' "$T/hydro-flight/scene.ini" &&
    grep -q '^empty_inviscid = true$' "$T/hydro-flight/scene.ini" && grep -q '"status":"ok"' "$T/hydro-flight.json"; then
    ok "hydro run of one cycle writes the particle run's outputs"
else
    bad "hydro run of one cycle writes the particle run's outputs" "$(cat "$T/hydro.err")"
fi
expect_fail "calibrate without a directory" "no directory given" -- calibrate
expect_fail "calibrate of a directory without fields" "$T/nothing/fields.gff" "cannot open" -- calibrate "$T/nothing"
expect_fail "calibrate of frames out of range" "--frames '50'" "accepted: A or A-B with 0 <= A <= B < 10" -- \
    calibrate "$T/hydro-out" --frames 50

# --- plan ---
expect_fail "run with a general_kernel that is neither 0 nor 1" "solver.general_kernel = 2 is out of range" \
    "accepted: 0 or 1" -- run "$SMOKE" --set solver.general_kernel=2
expect_fail "plan without a scene" "no scene given" "usage: granflow plan" -- plan
expect_fail "plan with bad tracers" "--tracers 'x'" "accepted: an integer in 0" -- plan "$SMOKE" --tracers x
expect_fail "plan of a missing scene" "$T/none.ini" -- plan "$T/none.ini"
if "$GF" plan "$SMOKE" >"$T/plan.txt" 2>&1 && grep -q "^  particles .* [1-9][0-9]* *[1-9][0-9]* " "$T/plan.txt" &&
    grep -q "^  total" "$T/plan.txt"; then
    ok "plan prints the bytes and the code size of every stage"
else
    bad "plan prints the bytes and the code size of every stage" "$(cat "$T/plan.txt")"
fi

# --- mixing ---
expect_fail "mix without fields" "no fields given" "usage: granflow mix DIR" -- mix
expect_fail "mix of a directory without fields" "$T/nothing/fields.gff" "cannot open" -- mix "$T/nothing"
expect_fail "mix of zero cycles" "--cycles '0'" "accepted: an integer in 1 .. 1000000" -- mix "$T/hydro-out" --cycles 0
expect_fail "mix with a negative diffusivity" "--diffusivity '-1'" "accepted: a number >= 0" -- \
    mix "$T/hydro-out" --diffusivity -1
expect_fail "mix with a bad Enskog factor" "--diffusivity enskog:F 'x'" "accepted: a number in 0" -- \
    mix "$T/hydro-out" --diffusivity enskog:x
expect_fail "mix with an unknown flow" "--flow 'mean'" "accepted: frames" -- mix "$T/hydro-out" --flow mean
expect_fail "mix with too few tracers" "--tracers '10'" "accepted: an integer in 100" -- mix "$T/hydro-out" --tracers 10
expect_fail "mix with an unknown option" "unknown option '--noise'" "accepted: --out DIR" -- mix "$T/hydro-out" --noise 1
rm -rf "$T/mix-x"
expect_fail "mix with Enskog noise on a continuum run" "needs a granular temperature" "accepted there: --diffusivity D" -- \
    mix "$T/hydro-out" --diffusivity enskog --out "$T/mix-x"
[ ! -e "$T/mix-x" ] && ok "a refused mix writes no directory" || bad "a refused mix writes no directory"
head -c 2000 "$T/hydro-out/fields.gff" >"$T/cut-mix.gff"
expect_fail "mix of a truncated accumulator" "$T/cut-mix.gff" "truncated" -- mix "$T/cut-mix.gff"
if "$GF" mix "$T/hydro-out" --cycles 3 --tracers 500 --diffusivity 0.01 --ftle-periods 3 --poincare-periods 3 \
    --quiet --out "$T/mix-h" >/dev/null 2>"$T/mix.err" && [ "$(wc -l <"$T/mix-h/mixing.csv")" -eq 5 ] &&
    [ -s "$T/mix-h/bands.png" ] && grep -q '"flow": "frames"' "$T/mix-h/summary.json"; then
    ok "mix of a continuum run's fields with uniform noise"
else
    bad "mix of a continuum run's fields with uniform noise" "$(cat "$T/mix.err")"
fi
# the grains' dispersion: a driven run writes it and its first half; mix reads
# it by default, states the halves' spread, and refuses a bad file by line
if "$GF" run "$SMOKE" --quiet --set run.settle_time=1 --set run.cycles=6 --out "$T/disp" >/dev/null 2>"$T/disp.err" &&
    [ -s "$T/disp/dispersion.csv" ] && [ -s "$T/disp/fields-first.gff" ] &&
    "$GF" mix "$T/disp" --cycles 3 --tracers 500 --ftle-periods 2 --poincare-periods 2 --out "$T/disp-mix" \
        >"$T/disp-mix.txt" 2>>"$T/disp.err" &&
    grep -q '"diffusivity": "measured"' "$T/disp-mix/summary.json" &&
    grep -q '"sigma_lacey_rms_left_right"' "$T/disp-mix/summary.json" &&
    grep -q '"flow_dx"' "$T/disp-mix/summary.json" &&
    awk 'NR == 2 { for (i = 1; i < NF; ++i) if ($i == "pair_r2") r = $(i + 1) } END { exit !(r > 0.5 && r < 4) }' \
        "$T/disp/dispersion.csv" &&
    grep -q "uncertainty (the two halves of the 6 particle cycles)" "$T/disp-mix.txt" &&
    [ "$(wc -l <"$T/disp-mix/mixing_halves.csv")" -eq 5 ]; then
    ok "a driven run's dispersion and halves, mixed by default with their spread"
else
    bad "a driven run's dispersion and halves, mixed by default with their spread" "$(cat "$T/disp.err")"
fi
# an ensemble of 3 realizations: beside its fields the grains' mean curve,
# the dispersions summed by halves (the first realization, the other two)
# and the first half's fields; mix states its error from the 3
# realizations, each mixed alone with its own grains' dispersion (group 1
# the same curve as seed 41 mixed as an ensemble of one; without the
# collective motion, whose shape the groups take from the whole, and the
# flow pairs, which the whole integrates over all lags): sigma = sd / sqrt 3
# of the Lacey curves
R=$T/ens-groups
rm -rf "$R"
if "$GF" ensemble "$SMOKE" --realizations 3 --seed 40 --quiet --set run.settle_time=1 --set run.cycles=4 \
        --out "$R" >/dev/null 2>"$T/ensg.err" &&
    [ "$(grep -a '^checksum' "$R/fields-first.gff")" = "$(grep -a '^checksum' "$R/realizations/seed_40.gff")" ] &&
    "$GF" mix "$R" --cycles 4 --tracers 500 --ftle-periods 2 --poincare-periods 1 --collective 0 \
        --dispersion-flow-pairs 0 --out "$R/mix" \
        >"$T/ensg.txt" 2>>"$T/ensg.err" &&
    grep -q "uncertainty (3 groups of the 3 realizations of the 12 particle cycles)" "$T/ensg.txt" &&
    "$GF" ensemble "$SMOKE" --realizations 1 --seed 41 --quiet --set run.settle_time=1 --set run.cycles=4 \
        --out "$R-41" >/dev/null 2>>"$T/ensg.err" &&
    "$GF" mix "$R-41" --cycles 4 --tracers 500 --ftle-periods 2 --poincare-periods 1 --collective 0 \
        --dispersion-flow-pairs 0 --out "$R-41/mix" \
        >"$T/ensg1.txt" 2>>"$T/ensg.err" &&
    grep -q "uncertainty: unknown" "$T/ensg1.txt" &&
    python3 - "$R" "$R-41" >>"$T/ensg.err" 2>&1 <<'PY'
import csv, json, math, sys
d = sys.argv[1]
seeds = (40, 41, 42)
def curve(p):
    return [(float(r['lacey_lr']), float(r['lacey_tb'])) for r in csv.DictReader(open(p))]
def sums(p):
    out = {}
    for r in csv.DictReader(l for l in open(p) if not l.startswith('#')):
        k = (r['lag'], int(r['half']), r['ix'], r['iy'])
        out[k] = [float(r[c]) for c in ('n', 'sum_dx', 'sum_dy', 'sum_dx2', 'sum_dy2')]
    return out
# the grains' mean curve
cs = [curve('%s/realizations/seed_%d_particle_mixing.csv' % (d, s)) for s in seeds]
m = curve(d + '/particle_mixing.csv')
assert len(m) == len(cs[0]) == 5, len(m)
for c in range(len(m)):
    for w in (0, 1):
        want = sum(x[c][w] for x in cs) / 3
        assert abs(m[c][w] - want) < 2e-6, (c, w, m[c][w], want)
# the dispersion by groups
rs = [sums('%s/realizations/seed_%d_dispersion.csv' % (d, s)) for s in seeds]
tot = sums(d + '/dispersion.csv')
want = {}
def add(k, v):
    a = want.setdefault(k, [0.0] * 5)
    for i in range(5): a[i] += v[i]
for g, r in enumerate(rs):
    for (lag, h, ix, iy), v in r.items():
        if h in (0, 1): add((lag, 0 if g == 0 else 1, ix, iy), v)
        if h == 2:
            add((lag, 2, ix, iy), v)
            if g == 0: add((lag, 3, ix, iy), v)
assert any(k[1] == 1 for k in want) and any(k[1] == 3 for k in want)
for k in set(want) | set(tot):
    a, b = want.get(k, [0.0] * 5), tot.get(k, [0.0] * 5)
    for i in range(5):
        assert abs(a[i] - b[i]) <= 1e-9 * (1 + abs(a[i])), (k, i, a[i], b[i])
# the error stated from the 3 realizations' curves, each mixed alone
s = json.load(open(d + '/mix/summary.json'))['uncertainty']
assert s['method'].startswith('3 groups of the ensemble'), s['method']
assert s['degrees_of_freedom'] == 2, s['degrees_of_freedom']
h = list(csv.DictReader(open(d + '/mix/mixing_groups.csv')))
one = list(csv.DictReader(open(sys.argv[2] + '/mix/mixing.csv')))
assert len(h) == len(one) == 5
for r, q in zip(h, one):
    for nm in ('lr', 'tb'):
        assert abs(float(r['lacey_%s_1' % nm]) - float(q['lacey_%s' % nm])) < 2e-6, (nm, r, q)
for w, nm in ((0, 'lr'), (1, 'tb')):
    e2 = 0.0
    for r in h:
        v = [float(r['lacey_%s_%d' % (nm, g)]) for g in range(3)]
        m = sum(v) / 3
        e2 += sum((x - m) ** 2 for x in v) / 2 / 3
    e = math.sqrt(e2 / len(h))
    got = s['sigma_lacey_rms_%s' % ('left_right' if w == 0 else 'top_bottom')]
    assert e > 1e-3 and abs(got - e) < 1e-4 + 1e-3 * e, (nm, got, e)
PY
then
    ok "ensemble: the grains' mean, the dispersions by halves, the first half's fields; mix's error from the realizations"
else
    bad "ensemble: the grains' mean, the dispersions by halves, the first half's fields; mix's error from the realizations" \
        "$(cat "$T/ensg.err" "$T/ensg.txt" 2>/dev/null | tail -20)"
fi
# a realization's file missing: the error from the ensemble's two halves of realizations instead, named so
rm -rf "$R-missing" && cp -r "$R" "$R-missing" && rm -f "$R-missing/realizations/seed_42.gff"
if "$GF" mix "$R-missing" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 --out "$R-missing/mix" \
        >"$T/ensm.txt" 2>"$T/ensm.err" &&
    grep -q "uncertainty (two halves of the realizations, 1 and 2, of the 12 particle cycles)" "$T/ensm.txt" &&
    grep -q '"method": "two halves of the ensemble.s realizations, each mixed alone' "$R-missing/mix/summary.json"; then
    ok "ensemble with a realization's file missing: its error from the two halves of the realizations"
else
    bad "ensemble with a realization's file missing: its error from the two halves of the realizations" \
        "$(cat "$T/ensm.err" "$T/ensm.txt")"
fi
# one realization: no halves, and a stale first half of an earlier ensemble in DIR is removed
if "$GF" ensemble "$SMOKE" --realizations 1 --seed 40 --quiet --set run.settle_time=1 --set run.cycles=4 \
        --out "$R" >/dev/null 2>"$T/ensg1.err" && [ ! -e "$R/fields-first.gff" ] &&
    python3 -c 'import sys; a, b = (open(p).read().replace("-0.000000", "0.000000") for p in sys.argv[1:]); sys.exit(a != b)' \
        "$R/particle_mixing.csv" "$R/realizations/seed_40_particle_mixing.csv"; then
    ok "ensemble of one realization: no first half, its grains' curve as the ensemble's"
else
    bad "ensemble of one realization: no first half" "$(cat "$T/ensg1.err"; ls "$R")"
fi
# the tracers' departure from the run's own grains: smoke-200's top/bottom
# runs 0.096 rms off its grains over the 6 cycles (0.10 before the drive
# was evaluated in float), and the estimate says it is not to be trusted
if "$GF" mix "$T/disp" --cycles 6 --dispersion-lag auto --tracers 500 --ftle-periods 2 --poincare-periods 2 --out "$T/disp-mix6" \
        >"$T/disp-mix6.txt" 2>>"$T/disp.err" &&
    grep -q '"verdict": "departs from its own grains"' "$T/disp-mix6/summary.json" &&
    grep -q "not to be trusted at this drive: the tracers depart from the run's own grains by 0\.[0-9]* rms" "$T/disp-mix6.txt" &&
    grep -q '"verdict": "within 0.05' "$T/disp-mix/summary.json" &&
    python3 - "$T/disp-mix6/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
c = s['dispersion_lag_choice']['rms']
best = min(c, key=lambda q: q['left_right'] + q['top_bottom'])['lag']
sys.exit(0 if s['dispersion_lag'] == best and len(c) >= 3 else 1)
PY
then
    ok "an estimate that departs from its run's own grains says so; auto chose the lag that follows them best"
else
    bad "an estimate that departs from its run's own grains says so" "$(cat "$T/disp-mix6.txt" "$T/disp.err")"
fi
rm -rf "$T/disp-bad"; mkdir -p "$T/disp-bad"
cp "$T/disp/fields.gff" "$T/disp-bad/"
expect_fail "mix --diffusivity measured without a dispersion" "$T/disp-bad/dispersion.csv: no such file" \
    "accepted: --dispersion RUN_DIR" -- mix "$T/disp-bad" --diffusivity measured --out "$T/disp-bad/m"
sed '5s/^\([0-9]*\),\([0-9]*\),\([0-9]*\),\([0-9]*\),[^,]*,/\1,\2,\3,\4,-3,/' "$T/disp/dispersion.csv" >"$T/disp-bad/dispersion.csv"
expect_fail "mix of a dispersion with a negative count" "$T/disp-bad/dispersion.csv:5:" \
    "accepted: lag (1, 2, 4 or 8)" -- mix "$T/disp-bad" --out "$T/disp-bad/m"
sed '2s/nx [0-9]*/nx 700/' "$T/disp/dispersion.csv" >"$T/disp-bad/dispersion.csv"
expect_fail "mix of a dispersion on another grid" "a dispersion on 700 x" "accepted: the dispersion of a run of the same" \
    -- mix "$T/disp-bad" --out "$T/disp-bad/m"
sed '2s/pair_r2 [^ ]*/pair_r2 -1/' "$T/disp/dispersion.csv" >"$T/disp-bad/dispersion.csv"
expect_fail "mix of a dispersion with a negative pair distance" "$T/disp-bad/dispersion.csv:2: pair_r2" \
    "accepted: a number >= 0" -- mix "$T/disp-bad" --out "$T/disp-bad/m"
expect_fail "mix with a negative count of flow pairs" "--dispersion-flow-pairs" -- \
    mix "$T/disp" --dispersion-flow-pairs -5
# a model on coarser cells (2 x 2 grains) takes the grains' dispersion measured on the particles' cells:
# shared out by the cells' overlaps, every sample counted once (the samples of each lag as the run's own)
if "$GF" hydro "$H" --quiet --set run.settle_time=1 --set run.cycles=1 --set grid.cell=2 --out "$T/hydro-coarse" \
        >/dev/null 2>"$T/coarse.err" &&
    "$GF" mix "$T/hydro-coarse" --dispersion "$T/disp" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 \
        --out "$T/coarse-mix" --quiet >/dev/null 2>>"$T/coarse.err" &&
    python3 - "$T/coarse-mix/summary.json" "$T/disp-mix/summary.json" >>"$T/coarse.err" 2>&1 <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
la, lb = a["dispersion_by_lag"], b["dispersion_by_lag"]
assert len(la) == len(lb) == 4, (la, lb)
for x, y in zip(la, lb):
    assert x["lag"] == y["lag"] and abs(x["samples"] - y["samples"]) <= 1e-6 * y["samples"], (x, y)
    assert y["samples"] == 0 or (x["dx"] > 0 and x["dy"] > 0), x
PY
then
    ok "a model on coarser cells mixes with the grains' dispersion, every sample counted once"
else
    bad "a model on coarser cells mixes with the grains' dispersion" "$(cat "$T/coarse.err")"
fi
# the bed's collective motion: a run of 9 cycles or more has the single grains' spread at lags 2 and 8;
# mix gives the tracers F times its growth beyond their own (0 when theirs is larger), and a file of
# version 3 (no single grains) mixes without it, or is refused when --collective asks for it
if "$GF" run "$SMOKE" --quiet --set run.settle_time=1 --set run.cycles=10 --out "$T/coll" >/dev/null 2>"$T/coll.err" &&
    grep -q '^# granflow dispersion 5' "$T/coll/dispersion.csv" && grep -q '^8,2,' "$T/coll/dispersion.csv" &&
    grep -q '^8,3,' "$T/coll/dispersion.csv" &&
    "$GF" mix "$T/coll" --cycles 3 --tracers 500 --ftle-periods 2 --poincare-periods 2 --out "$T/coll-m" --quiet \
        >/dev/null 2>>"$T/coll.err" &&
    "$GF" mix "$T/coll" --collective 3 --collective-length 2 --cycles 3 --tracers 500 --ftle-periods 2 \
        --poincare-periods 2 --out "$T/coll-m3" --quiet >/dev/null 2>>"$T/coll.err" &&
    python3 - "$T/coll-m/summary.json" "$T/coll-m3/summary.json" "$T/coll/dispersion.csv" >>"$T/coll.err" 2>&1 <<'PY'
import json, sys
# the grains' spread growth again from dispersion.csv: each grain's displacement (half 2) about the mean of
# its start block of 2 x 2 cells (two mean diameters of smoke-200), per component, (lag 8 - lag 2) / 6
# kind 2: the whole run; kind 3: the windows whose middle lies in the first half; the second half: 2 less 3
cells = {}
for line in open(sys.argv[3]):
    if line[0] == '#' or line.startswith('lag'):
        continue
    lag, half, ix, iy, n, sx, sy, sxx, syy = line.split(',')
    if half not in ('2', '3') or lag not in ('2', '8'):
        continue
    cells.setdefault((lag, half, int(ix), int(iy)), [float(v) for v in (n, sx, sy, sxx, syy)])
def growth_of(kind):
    blk = {}
    for (lag, half, ix, iy), s in cells.items():
        if half != '2':
            continue
        f = cells.get((lag, '3', ix, iy), [0.0] * 5)
        s = s if kind == 'whole' else f if kind == 'first' else [a - b for a, b in zip(s, f)]
        b = blk.setdefault((lag, ix // 2, iy // 2), [0.0] * 5)
        for k in range(5):
            b[k] += s[k]
    spread = {}
    for lag in ('2', '8'):
        v = m = 0.0
        for (l, _, _), b in blk.items():
            if l == lag and b[0] >= 2:
                v += b[3] - b[1] ** 2 / b[0] + b[4] - b[2] ** 2 / b[0]
                m += b[0]
        spread[lag] = 0.5 * v / m
    count = {lag: round(sum(b[0] for (l, _, _), b in blk.items() if l == lag)) for lag in ('2', '8')}
    return (spread['8'] - spread['2']) / 6, count
def growth_xy():
    blk = {}
    for (lag, half, ix, iy), s in cells.items():
        if half == '2':
            b = blk.setdefault((lag, ix // 2, iy // 2), [0.0] * 5)
            for k in range(5):
                b[k] += s[k]
    g = []
    for c in (1, 2):
        sp = {}
        for lag in ('2', '8'):
            v = m = 0.0
            for (l, _, _), b in blk.items():
                if l == lag and b[0] >= 2:
                    v += b[2 + c] - b[c] ** 2 / b[0]
                    m += b[0]
            sp[lag] = v / m
        g.append((sp['8'] - sp['2']) / 6)
    return g
gxy = growth_xy()
growth, count = growth_of('whole')
assert abs(0.5 * (gxy[0] + gxy[1]) - growth) <= 1e-9 * abs(growth), (gxy, growth)
# every grain once a window: cycle ends 0 .. 10, so 9 windows of 2 cycles and 3 of 8; a window's middle
# (2 c - L) / 2 in the first half (2 c - L <= 10): ends 2 .. 6 of lag 2 and 8, 9 of lag 8
assert count == {'2': 9 * 200, '8': 3 * 200}, count
assert growth > 0, growth
halves = [growth_of('first'), growth_of('second')]
assert halves[0][1] == {'2': 5 * 200, '8': 2 * 200} and halves[1][1] == {'2': 4 * 200, '8': 1 * 200}, halves
for path, f, l in ((sys.argv[1], 0.25, 7.0), (sys.argv[2], 3.0, 2.0)):
    c = json.load(open(path))["collective"]
    assert c["factor"] == f and abs(c["length"] - l) < 1e-6 and c["height"] > 0, c
    assert abs(c["grains_growth"] - growth) <= 1e-4 * abs(growth), (c, growth)
    assert c["particle_cycles"] == 10 and c["settled"] is False, c
    want = f * max(0.0, c["grains_growth"] - c["tracers_growth"])
    assert abs(c["msd"] - want) <= 1e-4 * max(want, 1e-3), (c, want)
    # its shape: the y part's excess over the x part's, within 0.01 .. 100
    for q in range(2):
        assert abs(c["grains_growth_xy"][q] - gxy[q]) <= 1e-4 * abs(gxy[q]), (c, gxy)
    ex = [c["grains_growth_xy"][q] - c["tracers_growth_xy"][q] for q in range(2)]
    want = (min(100.0, max(0.01, ex[1] / ex[0])) if ex[0] > 0 and ex[1] > 0 else 100.0 if ex[1] > 0
            else 0.01 if ex[0] > 0 else 0.0)
    assert abs(c["ratio"] - want) <= 1e-4 * max(want, 1e-3), (c, want)
    # the estimate's halves: each given its own grains' growth beyond its own flow's tracers'
    for h in range(2):
        g = c["grains_growth_halves"][h]
        assert abs(g - halves[h][0]) <= 1e-4 * abs(halves[h][0]), (c, halves)
        want = f * max(0.0, g - c["tracers_growth_halves"][h])
        assert abs(c["msd_halves"][h] - want) <= 1e-4 * max(want, 1e-3), (c, want)
PY
then
    ok "a run of 10 cycles gives the collective spread, whole and by halves; mix's eddies (and each half's) are F times its growth beyond the tracers'"
else
    bad "a run of 10 cycles gives the collective spread" "$(cat "$T/coll.err")"
fi
# under horizontal shaking too the default has the collective motion; --collective 0 leaves it out, and
# --collective-isotropic gives it equal parts along x and y (ratio 0)
if "$GF" run "$SMOKE" --quiet --set run.settle_time=1 --set run.cycles=10 --set drive.mode=horizontal --out "$T/collh" \
        >/dev/null 2>"$T/coll.err" &&
    "$GF" mix "$T/collh" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 --out "$T/collh-m" --quiet \
        >/dev/null 2>>"$T/coll.err" &&
    "$GF" mix "$T/collh" --collective 0 --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 \
        --out "$T/collh-m2" --quiet >/dev/null 2>>"$T/coll.err" &&
    "$GF" mix "$T/collh" --collective-isotropic --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 \
        --out "$T/collh-m3" --quiet >/dev/null 2>>"$T/coll.err" &&
    grep -q '"collective": { "factor": 0.25,' "$T/collh-m/summary.json" &&
    grep -q '"collective": { "factor": 0,' "$T/collh-m2/summary.json" &&
    grep -Eq '"ratio": 0[,} ]' "$T/collh-m3/summary.json" && ! grep -Eq '"ratio": 0[,} ]' "$T/collh-m/summary.json"; then
    ok "a horizontal drive mixes with the collective motion by default, shaped by the grains; --collective 0 and --collective-isotropic"
else
    bad "a horizontal drive mixes with the collective motion by default" "$(cat "$T/coll.err")"
fi
# the shape with both excesses positive: the single grains' displacements doubled (their sums by 2, the
# squares by 4) make the grains' growth 4 times larger along both axes
rm -rf "$T/collh4"; mkdir -p "$T/collh4"
cp "$T/collh/fields.gff" "$T/collh4/"
awk -F, -v OFS=, '($2 == 2 || $2 == 3) && NR > 3 { $6 *= 2; $7 *= 2; $8 *= 4; $9 *= 4; $6 = sprintf("%.17g", $6) } { print }' \
    "$T/collh/dispersion.csv" >"$T/collh4/dispersion.csv"
if "$GF" mix "$T/collh4" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 --out "$T/collh4-m" --quiet \
        >/dev/null 2>"$T/coll.err" &&
    python3 -c '
import json, sys
c = json.load(open(sys.argv[1]))["collective"]
ex = [c["grains_growth_xy"][q] - c["tracers_growth_xy"][q] for q in range(2)]
assert ex[0] > 0 and ex[1] > 0, c
want = min(100.0, max(0.01, ex[1] / ex[0]))
assert abs(c["ratio"] - want) <= 1e-4 * want and abs(want - 1) > 0.05, (c, want)
' "$T/collh4-m/summary.json" 2>>"$T/coll.err"; then
    ok "the collective motion's shape is the grains' excess along y over that along x"
else
    bad "the collective motion's shape is the grains' excess along y over that along x" "$(cat "$T/coll.err")"
fi
rm -rf "$T/coll3"; mkdir -p "$T/coll3"
cp "$T/coll/fields.gff" "$T/coll3/"
sed '1s/dispersion 5/dispersion 3/' "$T/coll/dispersion.csv" | awk -F, '($2 != 2 && $2 != 3) || NR <= 3' >"$T/coll3/dispersion.csv"
if "$GF" mix "$T/coll3" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 --out "$T/coll3-m" --quiet \
        >/dev/null 2>"$T/coll.err" && grep -q '"collective": { "factor": 0,' "$T/coll3-m/summary.json"; then
    ok "a dispersion of version 3 (no single grains) mixes without the collective motion"
else
    bad "a dispersion of version 3 mixes without the collective motion" "$(cat "$T/coll.err")"
fi
expect_fail "mix --collective with a dispersion of version 3" "needs the single grains' sums of dispersion.csv" \
    "accepted: --collective 0" -- mix "$T/coll3" --collective 0.5 --out "$T/coll3/m"
sed '1s/dispersion 5/dispersion 3/' "$T/coll/dispersion.csv" | awk -F, '$2 != 3 || NR <= 3' >"$T/coll3/dispersion.csv"
expect_fail "a dispersion of version 3 with single grains' rows" "$T/coll3/dispersion.csv:" \
    "half (0 or 1 in a file of version 3)" -- mix "$T/coll3" --out "$T/coll3/m"
# version 4: the single grains of the whole run, no halves; each half of the estimate gets the run's msd
rm -rf "$T/coll4"; mkdir -p "$T/coll4"
cp "$T/coll/fields.gff" "$T/coll/fields-first.gff" "$T/coll4/"
sed '1s/dispersion 5/dispersion 4/' "$T/coll/dispersion.csv" | awk -F, '$2 != 3 || NR <= 3' >"$T/coll4/dispersion.csv"
if "$GF" mix "$T/coll4" --cycles 2 --tracers 500 --ftle-periods 2 --poincare-periods 1 --out "$T/coll4-m" --quiet \
        >/dev/null 2>"$T/coll.err" &&
    python3 -c '
import json, sys
c = json.load(open(sys.argv[1]))["collective"]
assert c["factor"] == 0.25 and c["grains_growth_halves"] == [None, None] and c["msd_halves"] == [c["msd"], c["msd"]], c
' "$T/coll4-m/summary.json" 2>>"$T/coll.err"; then
    ok "a dispersion of version 4 (no single grains' halves) gives both halves the run's collective motion"
else
    bad "a dispersion of version 4 gives both halves the run's collective motion" "$(cat "$T/coll.err")"
fi
sed '1s/dispersion 5/dispersion 4/' "$T/coll/dispersion.csv" >"$T/coll4/dispersion.csv"
expect_fail "a dispersion of version 4 with the single grains' halves" "$T/coll4/dispersion.csv:" \
    "half (0, 1 or 2 in a file of version 4)" -- mix "$T/coll4" --out "$T/coll4/m"
expect_fail "mix with a negative collective factor" "--collective" -- mix "$T/coll" --collective -1
expect_fail "mix with a collective length of 0" "--collective-length" -- mix "$T/coll" --collective-length 0
# the density restore: rounds kept at most those asked, the gain a period no larger after them, none by default
if "$GF" mix "$T/coll" --restore-density 2 --cycles 3 --tracers 500 --ftle-periods 2 --poincare-periods 2 \
        --out "$T/coll-r" --quiet >/dev/null 2>"$T/coll-r.err" &&
    python3 - "$T/coll-r/summary.json" "$T/coll-m/summary.json" >>"$T/coll-r.err" 2>&1 <<'PY'
import json, sys
r, d = (json.load(open(p))["restore_density"] for p in sys.argv[1:3])
assert r["rounds_asked"] == 2 and 0 <= r["rounds"] <= 2, r
assert r["gain_before"] > 0 and r["gain_after"] <= r["gain_before"], r
assert r["rounds"] == 0 or r["gain_after"] < r["gain_before"], r
assert d == {"rounds_asked": 0, "rounds": 0, "gain_before": 0, "gain_after": 0, "iterations": 0}, d
c = json.load(open(sys.argv[2]))["confine"]
assert c["against"] == "bed" and 0 <= c["fraction_a_period"] < 0.2, c
print(r, c)
PY
then
    ok "mix --restore-density 2: $(tail -n 1 "$T/coll-r.err")"
else
    bad "mix --restore-density 2" "$(cat "$T/coll-r.err")"
fi
expect_fail "mix with a confinement it does not know" "--confine" "accepted: bed (the cells of the cycle-averaged bed), phase0" -- \
    mix "$T/coll" --confine=inside --out "$T/coll3/m"
expect_fail "mix with a density restore of 101 rounds" "--restore-density" "0 .. 100" -- mix "$T/coll" \
    --restore-density 101 --out "$T/coll3/m"
expect_fail "mix with a density restore of no number" "--restore-density" -- mix "$T/coll" --restore-density=x \
    --out "$T/coll3/m"
[ ! -e "$T/coll3/m" ] && ok "a refused collective setting writes nothing" || bad "a refused collective setting writes nothing"
expect_fail "mix with a dispersion lag it does not measure" "--dispersion-lag 3" "accepted: auto, 1, 2, 4 or 8" -- \
    mix "$T/disp" --dispersion-lag 3
[ ! -e "$T/disp-bad/m" ] && ok "a refused dispersion writes nothing" || bad "a refused dispersion writes nothing"
expect_fail "compare-mixers without mixers" "no mixers given" -- compare-mixers
expect_fail "compare-mixers of a file that is no mixer" "'$SMOKE.csv' is neither a scene" -- \
    compare-mixers "$SMOKE.csv" --out "$T/cm"
if "$GF" compare-mixers "$T/hydro-out" "$T/mix-h/../hydro-out" --cycles 2 --tracers 400 --ftle-periods 2 \
    --poincare-periods 2 --quiet --out "$T/cm" >"$T/cm.txt" 2>"$T/cm.err" && grep -q "^   1  " "$T/cm.txt" &&
    grep -q "^   2  " "$T/cm.txt"; then
    ok "compare-mixers ranks two sets of fields"
else
    bad "compare-mixers ranks two sets of fields" "$(cat "$T/cm.txt" "$T/cm.err")"
fi

# the fields of one and of two workers are the same bits (the same checksum of the sums)
"$GF" run "$SMOKE" --quiet --threads 1 --set run.settle_time=1 --set run.cycles=1 --out "$T/thr1" >/dev/null 2>&1
"$GF" run "$SMOKE" --quiet --threads 2 --set run.settle_time=1 --set run.cycles=1 --out "$T/thr2" >/dev/null 2>&1
if [ -s "$T/thr1/fields.gff" ] && [ "$(grep -a '^checksum' "$T/thr1/fields.gff")" = "$(grep -a '^checksum' "$T/thr2/fields.gff")" ]; then
    ok "fields of one and two workers are the same bits"
else
    bad "fields of one and two workers are the same bits"
fi

# taps: one row of tap,phi per tap, the bulk packing in a physical range
if "$GF" run "$SMOKE" --quiet --set drive.mode=taps --set drive.period=1 --set drive.tap_rest=2 \
    --set run.settle_time=5 --set run.cycles=4 --out "$T/taps" >/dev/null 2>"$T/taps.err" &&
    [ "$(head -n 1 "$T/taps/taps.csv")" = "tap,phi" ] && [ "$(($(wc -l <"$T/taps/taps.csv") - 1))" -eq 4 ] &&
    awk -F, 'NR > 1 && ($2 < 0.6 || $2 > 0.9) { bad = 1 } END { exit bad }' "$T/taps/taps.csv"; then
    ok "taps write taps.csv: 4 taps, bulk packing in [0.6, 0.9]"
else
    bad "taps write taps.csv: 4 taps, bulk packing in [0.6, 0.9]" "$(cat "$T/taps.err" "$T/taps/taps.csv" 2>/dev/null)"
fi
expect_fail "taps with a negative rest" "drive.tap_rest" "accepted: a number in [0, 1e6]" -- \
    run "$SMOKE" --set drive.mode=taps --set drive.tap_rest=-1

# --- compaction fits: granflow fit knight|loglaw FILE.csv ---
# fit_bad NAME "SUBSTR"... -- ARGS: like expect_fail, but bad input must exit with status 2 exactly.
# exit2_of BINARY NAME "SUBSTR"... -- ARGS: the same for another program.
fit_bad() { exit2_of "$GF" "$@"; }
exit2_of() {
    local bin=$1 name=$2; shift 2
    local want=()
    while [ $# -gt 0 ] && [ "$1" != "--" ]; do want+=("$1"); shift; done
    shift
    local rc err
    "$bin" "$@" >"$T/stdout.txt" 2>"$T/stderr.txt"
    rc=$?
    err=$(cat "$T/stderr.txt")
    if [ $rc -ne 2 ]; then bad "$name" "exit $rc, expected 2" "stderr: $err"; return; fi
    for w in "${want[@]}"; do
        if [[ "$err" != *"$w"* ]]; then bad "$name" "stderr lacks: $w" "stderr: $err"; return; fi
    done
    ok "$name (exit 2): $err"
}
# Knight's law with rho_c 0.64, A 0.07, B 0.3, tau 2 on 60 log-spaced taps 1..1e4, a third column ignored
awk 'BEGIN { OFS = ","; print "t,rho,run"; srand(5)
             for (i = 0; i < 60; i++) { t = 10 ^ (4 * i / 59); r = 0.64 - 0.07 / (1 + 0.3 * log(1 + t / 2))
                                        print t, r + 0.0005 * (rand() - 0.5), "a" } }' >"$T/knight.csv"
fit_bad "fit: missing file" "$T/no-such.csv" "cannot open" "accepted" -- fit knight "$T/no-such.csv"
printf '1,0.60\n2,0.61\n3,0.62\n' >"$T/nohead.csv"
fit_bad "fit: missing header" "$T/nohead.csv:1:" "no header" "accepted: a first line 't,rho'" -- fit knight "$T/nohead.csv"
printf 't,rho\n1,0.60\n2,0.61\n4,O.62\n' >"$T/badval.csv"
fit_bad "fit: bad value with its line" "$T/badval.csv:4:" "rho = 'O.62'" "accepted: a finite decimal number" -- \
    fit loglaw "$T/badval.csv"
printf 't,rho\n1,0.60\n2,0.61\n4,0.62\n8,0.625\n' >"$T/few.csv"
fit_bad "fit: too few points" "$T/few.csv" "4 data points" "needs at least 5" "accepted: at least 5" -- \
    fit knight "$T/few.csv"
fit_bad "fit: --from beyond the data" "--from 1e+06 is beyond the data" "$T/knight.csv is 10000 (line 61)" \
    "accepted: --from T with T <= 10000" -- fit loglaw "$T/knight.csv" --from 1e6
fit_bad "fit: unknown option" "unknown option '--bogus'" "accepted: --from T, --plot FILE.svg, --knight" -- \
    fit loglaw "$T/knight.csv" --bogus
fit_bad "fit: unknown law" "unknown law 'kinght'" "accepted: knight, loglaw" -- fit kinght "$T/knight.csv"
fit_bad "fit: --from not a number" "--from 'soon'" "accepted: a number of taps >= 0" -- \
    fit knight "$T/knight.csv" --from soon
# positive: both laws, the JSON's status and the SVG
rm -f "$T/knight.svg" "$T/loglaw.svg"
if "$GF" fit knight "$T/knight.csv" --plot "$T/knight.svg" >"$T/knight.json" 2>"$T/knight.err" &&
    grep -q '^{.*"law":"knight".*"status":"ok".*}$' "$T/knight.json" && [ "$(wc -l <"$T/knight.json")" -eq 1 ] &&
    [ -s "$T/knight.svg" ] && grep -q '</svg>' "$T/knight.svg"; then
    ok "fit knight of a synthetic curve: status ok, one JSON line, SVG written"
else
    bad "fit knight of a synthetic curve: status ok, one JSON line, SVG written" "$(cat "$T/knight.json" "$T/knight.err")"
fi
if "$GF" fit loglaw "$T/knight.csv" --from 100 --knight --plot "$T/loglaw.svg" >"$T/loglaw.json" 2>"$T/loglaw.err" &&
    grep -q '"knight":{.*"status":"ok"' "$T/loglaw.json" && grep -q '"mapping":{"c":' "$T/loglaw.json" &&
    [ -s "$T/loglaw.svg" ]; then
    ok "fit loglaw --knight: both fits and the mapping, SVG written"
else
    bad "fit loglaw --knight: both fits and the mapping, SVG written" "$(cat "$T/loglaw.json" "$T/loglaw.err")"
fi
if command -v python3 >/dev/null 2>&1; then
    if python3 -c 'import json, sys, xml.dom.minidom
for f in sys.argv[1:3]: json.load(open(f))
for f in sys.argv[3:]: xml.dom.minidom.parse(f)' "$T/knight.json" "$T/loglaw.json" "$T/knight.svg" "$T/loglaw.svg" \
        2>"$T/parse.err"; then
        ok "fit: the JSON and the SVG files parse"
    else
        bad "fit: the JSON and the SVG files parse" "$(cat "$T/parse.err")"
    fi
fi

# fit onset: two synthetic Knight curves; the late-time law holds from some tap on, for each Gamma
for g in 1 2; do
    awk -v B=$((g)) 'BEGIN { print "t,rho"; for (i = 0; i < 60; i++) { t = exp(log(10000) * i / 59); printf "%.9g,%.12g\n", t, 0.64 - 0.07 / (1 + 0.3 * B * log(1 + t / 2)) } }' >"$T/onset_$g.csv"
done
if "$GF" fit onset 1=$T/onset_1.csv 2=$T/onset_2.csv --from 1000 --percent 0.5 --plot "$T/onset.svg" >"$T/onset.json" 2>"$T/onset.err" &&
    [ "$(grep -o '"onset_status":"GF_OK"' "$T/onset.json" | wc -l)" -eq 2 ] && [ -s "$T/onset.svg" ]; then
    ok "fit onset of two curves: both onsets found, SVG written"
else
    bad "fit onset of two curves: both onsets found, SVG written" "$(cat "$T/onset.json" "$T/onset.err")"
fi
expect_fail "fit onset with a curve lacking its Gamma" "accepted: GAMMA=FILE.csv" -- fit onset "$T/onset_1.csv"
expect_fail "fit onset with a bad percentage" "--percent '0'" "accepted: a percentage > 0" -- \
    fit onset 1=$T/onset_1.csv --percent 0

# fit column: the 1D hydrodynamic column. Against the reduced equation it is
# set by, cell by cell (d delta/dt = -r (rho/phi0) (S/S_mid) exp(-c/delta)
# for each bulk cell of weight S above it, integrated here by awk): the bulk's
# gain after 1 and 5 taps within 5 % and 3 % (measured: -3.0 % and -0.8 %;
# the column's weight moves down as it compacts, the awk cells keep theirs);
# it never passes rho_c, and a rate 10 times larger is denser at every tap
ode_gain() {   # taps: the reduced equation's bulk gain
    awk -v T="$1" 'BEGIN { H = 20; r = 0.02; c = 0.05; rc = 0.85; p0 = 0.75; n = 0; s = 0
        for (i = 0; i < H; i++) { z = i + 0.5; if (z < 2 || z > H - 3) continue
            d = 1 - p0 / rc; S = p0 * (H - z); Sm = p0 * H / 2; N = 20000; h = T / N
            for (k = 0; k < N; k++) d -= h * r * ((1 - d) * rc / p0) * (S / Sm) * exp(-c / d)
            s += rc * (1 - d); n++ }
        printf "%.8f\n", s / n - p0 }'
}
if "$GF" fit column --rho-c 0.85 --c 0.05 --rate 0.02 --phi0 0.75 --taps 5 --height 20 --out "$T/col1.csv" 2>"$T/col.err" &&
    "$GF" fit column --rho-c 0.85 --c 0.05 --rate=0.2 --phi0=0.75 --taps 5 --height 20 >"$T/col10.csv" 2>>"$T/col.err" &&
    awk -F, -v g1="$(ode_gain 1)" -v g5="$(ode_gain 5)" 'NR == FNR { if (FNR > 1) a[$1] = $2; next }
         FNR > 1 { if (!(a[$1] < $2) || !(a[$1] > 0.75) || !($2 < 0.85)) bad = 1 }
         END { e1 = (a[1] - 0.75) / g1 - 1; e5 = (a[5] - 0.75) / g5 - 1
               if (e1 < -0.05 || e1 > 0.05 || e5 < -0.03 || e5 > 0.03) bad = 1
               printf "gain after 1 tap %.5f (reduced equation %.5f), after 5 %.5f (%.5f)\n", a[1] - 0.75, g1, a[5] - 0.75, g5 > "/dev/stderr"
               exit bad }' "$T/col1.csv" "$T/col10.csv" 2>>"$T/col.err"; then
    ok "fit column: follows its reduced equation (1 tap within 5 %, 5 within 3 %), below rho_c, faster at a larger rate"
else
    bad "fit column: follows its reduced equation, below rho_c, faster at a larger rate" "$(cat "$T/col.err")"
fi
expect_fail "fit column without --rate" "--rate is required" -- fit column --rho-c 0.85 --c 0.05 --phi0 0.7
expect_fail "fit column with phi0 at rho_c" "--phi0 0.85 is not below --rho-c 0.85" "accepted: a start looser" -- \
    fit column --rho-c 0.85 --c 0.05 --rate 1 --phi0 0.85
expect_fail "fit column with no taps" "--taps" "accepted" -- fit column --rho-c 0.85 --c 0.05 --rate 1 --phi0 0.7 --taps 0
expect_fail "fit column with a bed of 3 cells" "accepted: at least 6 cells" -- \
    fit column --rho-c 0.85 --c 0.05 --rate 1 --phi0 0.7 --height 6 --cell 2

# ---- checkpoints: a run stopped after cycle 1 and resumed ends with the bits
# of one that ran through (fields.gff checksum, particle_mixing.csv, figures)
CK="--quiet --set run.settle_time=1 --set run.cycles=3"
rm -rf "$T"/ck_* "$T"/tk_* "$T"/ck1.gfc   # a scratch directory of an earlier run
"$GF" run "$SMOKE" $CK --out "$T/ck_full" >/dev/null 2>"$T/ck.err"
"$GF" run "$SMOKE" $CK --out "$T/ck_part" --checkpoint-every 1 --stop-after 1 >/dev/null 2>>"$T/ck.err"
stopped_outputs=$(ls "$T/ck_part" | tr '\n' ' ')
cp "$T/ck_part/checkpoint.gfc" "$T/ck1.gfc"
# resumed on two workers: the team changes the layout of the work, not the bits
"$GF" run "$SMOKE" $CK --out "$T/ck_part" --checkpoint-every 1 --threads 2 --resume "$T/ck1.gfc" >/dev/null 2>>"$T/ck.err"
figures() { grep -o '"\(steps\|mean_ke\|mean_com_y\|max_overlap\|rebuilds\|field_samples\|particle_lacey_end\)":[^,]*' "$1"; }
if [ "$stopped_outputs" = "checkpoint.gfc " ] && [ -s "$T/ck_full/fields.gff" ] &&
    [ "$(grep -a '^checksum' "$T/ck_full/fields.gff")" = "$(grep -a '^checksum' "$T/ck_part/fields.gff")" ] &&
    cmp -s "$T/ck_full/particle_mixing.csv" "$T/ck_part/particle_mixing.csv" &&
    cmp -s "$T/ck_full/dispersion.csv" "$T/ck_part/dispersion.csv" &&
    [ "$(grep -a '^checksum' "$T/ck_full/fields-first.gff")" = "$(grep -a '^checksum' "$T/ck_part/fields-first.gff")" ] &&
    [ "$(figures "$T/ck_full/summary.json")" = "$(figures "$T/ck_part/summary.json")" ]; then
    ok "run stopped after cycle 1 of 3 and resumed on two workers: fields.gff and fields-first.gff checksums, particle_mixing.csv, dispersion.csv and figures of the run through"
else
    bad "run stopped after cycle 1 of 3 and resumed: same bits as the run through" "$stopped_outputs" "$(cat "$T/ck.err")"
fi
# a run killed (SIGKILL) as soon as its first checkpoint is under the name, whenever
# that lands, resumes from the checkpoint it left to the bits of the run through
"$GF" run "$SMOKE" $CK --out "$T/ck_kill" --checkpoint-every 1 --checkpoint "$T/ck_kill.gfc" >/dev/null 2>&1 &
kpid=$!
for _ in $(seq 1 400); do [ -e "$T/ck_kill.gfc" ] && break; kill -0 $kpid 2>/dev/null || break; sleep 0.01; done
kill -9 $kpid 2>/dev/null
wait $kpid 2>/dev/null
"$GF" run "$SMOKE" $CK --out "$T/ck_kill2" --resume "$T/ck_kill.gfc" >/dev/null 2>"$T/ck_kill.err"
if [ -s "$T/ck_kill2/fields.gff" ] &&
    [ "$(grep -a '^checksum' "$T/ck_full/fields.gff")" = "$(grep -a '^checksum' "$T/ck_kill2/fields.gff")" ] &&
    cmp -s "$T/ck_full/particle_mixing.csv" "$T/ck_kill2/particle_mixing.csv"; then
    ok "a killed run resumed from the checkpoint it left: the bits of the run through"
else
    bad "a killed run resumed from the checkpoint it left: the bits of the run through" "$(cat "$T/ck_kill.err")"
fi
# the same for taps, whose packing fractions so far travel in the checkpoint
TK="--quiet --set drive.mode=taps --set drive.period=1 --set drive.tap_rest=2 --set run.settle_time=1 --set run.cycles=3"
"$GF" run "$SMOKE" $TK --out "$T/tk_full" >/dev/null 2>"$T/tk.err"
"$GF" run "$SMOKE" $TK --out "$T/tk_part" --checkpoint-every 2 --stop-after 2 >/dev/null 2>>"$T/tk.err"
"$GF" run "$SMOKE" $TK --out "$T/tk_part" --resume "$T/tk_part/checkpoint.gfc" >/dev/null 2>>"$T/tk.err"
if [ -s "$T/tk_full/taps.csv" ] && cmp -s "$T/tk_full/taps.csv" "$T/tk_part/taps.csv" &&
    [ "$(grep -a '^checksum' "$T/tk_full/fields.gff")" = "$(grep -a '^checksum' "$T/tk_part/fields.gff")" ]; then
    ok "taps stopped after tap 2 of 3 and resumed: taps.csv and fields.gff of the run through"
else
    bad "taps stopped after tap 2 of 3 and resumed" "$(cat "$T/tk.err")"
fi
# bad checkpoints and options: refused with a message, the checkpoint file kept as it was
cp "$T/ck1.gfc" "$T/ck_keep.gfc"
sz=$(stat -c %s "$T/ck1.gfc")
cp "$T/ck1.gfc" "$T/ck_flip.gfc"
printf '\125' | dd of="$T/ck_flip.gfc" bs=1 seek=$((sz / 2)) conv=notrunc 2>/dev/null
head -c $((sz - 1000)) "$T/ck1.gfc" >"$T/ck_trunc.gfc"
expect_fail "resume from a damaged checkpoint" "$T/ck_flip.gfc" "checksum mismatch" "accepted" -- \
    run "$SMOKE" $CK --out "$T/ck_bad" --resume "$T/ck_flip.gfc"
expect_fail "resume from a truncated checkpoint" "$T/ck_trunc.gfc" "truncated" "accepted" -- \
    run "$SMOKE" $CK --out "$T/ck_bad" --resume "$T/ck_trunc.gfc"
expect_fail "resume from a checkpoint of another scene" "$T/ck1.gfc" "another scene" "drive.gamma" \
    "checkpoint: 'gamma = 2'" "this run: 'gamma = 2.5'" "accepted" -- \
    run "$SMOKE" $CK --set drive.gamma=2.5 --out "$T/ck_bad" --resume "$T/ck1.gfc"
expect_fail "resume from a checkpoint of a longer run" "another scene" "run.cycles" -- \
    run "$SMOKE" $CK --set run.cycles=2 --out "$T/ck_bad" --resume "$T/ck1.gfc"
expect_fail "resume from a file that is not a checkpoint" "$SMOKE" "not a granflow checkpoint" "accepted" -- \
    run "$SMOKE" $CK --out "$T/ck_bad" --resume "$SMOKE"
expect_fail "resume from a missing checkpoint" "$T/no-such.gfc" "cannot open" -- \
    run "$SMOKE" $CK --out "$T/ck_bad" --resume "$T/no-such.gfc"
expect_fail "resume with fields from a run without --out" "holds field sums" "accepted: resume with --out" -- \
    run "$SMOKE" $CK --resume "$T/ck1.gfc"
expect_fail "--checkpoint-every 0" "--checkpoint-every" "accepted" -- run "$SMOKE" $CK --out "$T/ck_bad" --checkpoint-every 0
expect_fail "--checkpoint-every without a place" "--checkpoint-every" "accepted: --out DIR" -- \
    run "$SMOKE" $CK --checkpoint-every 1
expect_fail "--stop-after without --checkpoint-every" "--stop-after" "accepted: --checkpoint-every" -- \
    run "$SMOKE" $CK --out "$T/ck_bad" --stop-after 1
if cmp -s "$T/ck1.gfc" "$T/ck_keep.gfc" && [ ! -e "$T/ck_bad/fields.gff" ]; then
    ok "refused resumes leave the checkpoint as it was and write no outputs"
else
    bad "refused resumes leave the checkpoint as it was and write no outputs"
fi
# a checkpoint path that cannot be written (under a file) is refused before the first step
# (tests/cli_outputs.sh has the other output paths and interruption)
"$GF" run "$SMOKE" --quiet --set run.settle_time=1 --set run.cycles=1 --out "$T/ck_nodir" --checkpoint-every 1 \
    --checkpoint "$T/ck_nodir.err/ck.gfc" >/dev/null 2>"$T/ck_nodir.err"
rc=$?
if [ $rc -eq 2 ] && grep -q "ck_nodir.err/ck.gfc" "$T/ck_nodir.err" && grep -q "accepted" "$T/ck_nodir.err" &&
    [ ! -e "$T/ck_nodir/fields.gff" ]; then
    ok "an unwritable checkpoint path: refused before the run, exit 2, nothing written"
else
    bad "an unwritable checkpoint path: refused before the run, exit 2, nothing written" "exit $rc" "$(cat "$T/ck_nodir.err")"
fi

# ---- granflow envelope, envelope-query and granflow-host: bad grids, tables, schedules
HOST=$(dirname "$GF")/granflow-host
rm -rf "$T/env"   # the scratch directory of an earlier run
EA=("$SMOKE" --realizations 1 --out "$T/env" --set run.cycles=1 --set run.settle_time=1 --cycles 2 --tracers 100
    --ftle-periods 2 --poincare-periods 1)
expect_fail "envelope: --gamma not A:B:N" "--gamma '1:2'" "not of the form A:B:N" "accepted: A:B:N" -- \
    envelope "${EA[@]}" --gamma 1:2 --period 6:8:2
expect_fail "envelope: --gamma with N < 2" "--gamma '1:2:1'" "N = 1 nodes" "integer N in 2 .. 256" -- \
    envelope "${EA[@]}" --gamma 1:2:1 --period 6:8:2
expect_fail "envelope: --gamma with N not an integer" "N = 2.5 nodes" "accepted: A:B:N" -- \
    envelope "${EA[@]}" --gamma 1:2:2.5 --period 6:8:2
expect_fail "envelope: --gamma with A >= B" "--gamma '2:1:3'" "A = 2 is not below B = 1" "accepted: A:B:N" -- \
    envelope "${EA[@]}" --gamma 2:1:3 --period 6:8:2
expect_fail "envelope: --period with A = B" "--period '7:7:2'" "is not below B" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 7:7:2
expect_fail "envelope: --gamma not a number" "--gamma 'x:2:3'" "A = 'x' is not a number" "accepted: A:B:N" -- \
    envelope "${EA[@]}" --gamma x:2:3 --period 6:8:2
expect_fail "envelope: --period with N not a number" "N = 'three' is not a number" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 6:8:three
expect_fail "envelope: --period starting at 0" "--period '0:8:2'" "accepted: A > 0" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 0:8:2
expect_fail "envelope: a setting the scene refuses" "setting 0 (g1.5_p1e-05)" "drive.period" -- \
    envelope "${EA[@]}" --gamma 1.5:2:2 --period 0.00001:8:2
expect_fail "envelope: --set drive.gamma" "--set drive.gamma=2" "accepted: --gamma A:B:N" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 6:8:2 --set drive.gamma=2
expect_fail "envelope: --only beyond the grid" "--only 4" "accepted: 0 .. 3" "Gamma fastest" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 6:8:2 --only 4
expect_fail "envelope: --only with --assemble" "--only and --assemble together" -- \
    envelope "${EA[@]}" --gamma 1:2:2 --period 6:8:2 --only 1 --assemble
expect_fail "envelope: no --period" "--period P:Q:M is required" -- envelope "${EA[@]}" --gamma 1:2:2
expect_fail "envelope: --assemble before anything is computed" "4 of 4 settings are not computed yet" \
    "0 (g1.5_p6), 1 (g2.5_p6), 2 (g1.5_p8), 3 (g2.5_p8)" "--only K" -- \
    envelope "${EA[@]}" --gamma 1.5:2.5:2 --period 6:8:2 --assemble
# a real table to damage
if "$GF" envelope "${EA[@]}" --gamma 1.5:2.5:2 --period 6:8:2 --quiet >"$T/env.out" 2>"$T/env.err" &&
    [ -s "$T/env/envelope.gfe" ] && [ "$(ls "$T"/env/settings/*/dispersion.csv | wc -l)" -eq 4 ] &&
    [ "$(ls "$T"/env/settings/*/realizations/seed_*_dispersion.csv | wc -l)" -eq 4 ] &&
    [ "$(ls "$T"/env/settings/*/realizations/seed_*_particle_mixing.csv "$T"/env/settings/*/particle_mixing.csv |
        wc -l)" -eq 8 ] && grep -q '"particles": {' "$T"/env/settings/g1.5_p6/mix/summary.json &&
    [ "$(grep -l '"diffusivity": "measured"' "$T"/env/settings/*/mix/summary.json \
        "$T"/env/settings/*/realizations/seed_*_mix/summary.json | wc -l)" -eq 8 ]; then
    ok "envelope of a 2 x 2 grid for the table cases, each setting and realization mixed with its grains' dispersion"
else
    bad "envelope of a 2 x 2 grid for the table cases" "$(cat "$T/env.err"; ls -R "$T/env/settings" | head -30)"
fi
expect_fail "envelope: --dispersion of one run for every setting" "every setting measures its own" \
    "accepted: --diffusivity measured" -- envelope "${EA[@]}" --gamma 1.5:2.5:2 --period 6:8:2 --dispersion "$T/disp"
expect_fail "envelope: a setting of another scene" "was computed for another scene or other options" \
    "accepted: the scene, --set" -- envelope "${EA[@]}" --gamma 1.5:2.5:2 --period 6:8:2 --set contact.mu=0.4
G=$T/env/envelope.gfe
gsz=$(stat -c %s "$G")
cp "$G" "$T/flip.gfe"
printf '\125' | dd of="$T/flip.gfe" bs=1 seek=$((gsz / 2)) conv=notrunc 2>/dev/null
head -c $((gsz - 10)) "$G" >"$T/trunc.gfe"
cp "$G" "$T/vers.gfe"
printf '\007' | dd of="$T/vers.gfe" bs=1 seek=8 conv=notrunc 2>/dev/null
expect_fail "envelope-query: missing table" "$T/no-such.gfe" "cannot open" "accepted" -- \
    envelope-query "$T/no-such.gfe" 2 7
expect_fail "envelope-query: a byte flipped" "$T/flip.gfe" "checksum does not match" "accepted: an envelope table" -- \
    envelope-query "$T/flip.gfe" 2 7
expect_fail "envelope-query: truncated" "$T/trunc.gfe" "truncated" -- envelope-query "$T/trunc.gfe" 2 7
expect_fail "envelope-query: another version" "$T/vers.gfe" "another format version" "(version 1)" -- \
    envelope-query "$T/vers.gfe" 2 7
expect_fail "envelope-query: not a table" "$SMOKE" "not an envelope table (magic)" -- envelope-query "$SMOKE" 2 7
expect_fail "envelope-query: Gamma not a number" "GAMMA 'two'" "accepted: a finite number" -- envelope-query "$G" two 7
expect_fail "envelope-query: a missing argument" "usage: granflow envelope-query TABLE.gfe GAMMA PERIOD" -- \
    envelope-query "$G" 2
# granflow-host: the same table faults, and schedules with a bad line
host_fail() { exit2_of "$HOST" "$@"; }
printf 'time,gamma,period\n0,2,7\n1,2.2\n' >"$T/sched_short.csv"
printf 'time,gamma,period\n0,2,7\n1,2.x,7\n' >"$T/sched_nan.csv"
printf 'time,gamma,period\n0,2,7\n1,2.2,7\n1,2.4,7\n' >"$T/sched_time.csv"
printf 't,g,p\n0,2,7\n' >"$T/sched_head.csv"
host_fail "host: a schedule line with two fields" "$T/sched_short.csv:3:" "'1,2.2'" \
    "accepted: three finite numbers time,gamma,period" -- "$G" "$T/sched_short.csv"
host_fail "host: a schedule line with a bad number" "$T/sched_nan.csv:3:" "'1,2.x,7'" -- "$G" "$T/sched_nan.csv"
host_fail "host: schedule times not ascending" "$T/sched_time.csv:4:" "accepted: ascending times" -- \
    "$G" "$T/sched_time.csv"
host_fail "host: a schedule without its header" "$T/sched_head.csv:1:" "accepted: a first line 'time,gamma,period'" -- \
    "$G" "$T/sched_head.csv"
host_fail "host: a missing schedule" "$T/no-such.csv" "cannot open" -- "$G" "$T/no-such.csv"
host_fail "host: a damaged table" "$T/flip.gfe" "checksum does not match" -- "$T/flip.gfe" "$HERE/../tools/examples/host_schedule_example.csv"
host_fail "host: a truncated table" "$T/trunc.gfe" "truncated" -- "$T/trunc.gfe" "$HERE/../tools/examples/host_schedule_example.csv"
host_fail "host: a missing table" "$T/no-such.gfe" "cannot open" -- "$T/no-such.gfe" "$HERE/../tools/examples/host_schedule_example.csv"
host_fail "host: --rate 0" "--rate '0'" "accepted: control ticks a second" -- "$G" "$HERE/../tools/examples/host_schedule_example.csv" --rate 0
# granflow report: every bad option is refused before any case runs
expect_fail "report: unknown option" "granflow report" "'--bogus'" "accepted: --quick, --out DIR" -- report --bogus
expect_fail "report: a scene given" "unexpected argument" "takes no scene" "accepted" -- report "$SMOKE"
expect_fail "report: --out without its value" "--out needs a value" "accepted: a directory" -- report --out
expect_fail "report: --threads 0" "--threads" "accepted" -- report --threads 0 --out "$T/rep_bad"
expect_fail "report: --threads not a number" "--threads" "accepted" -- report --threads two --out "$T/rep_bad"
expect_fail "report: --only not a stage" "--only 'bogus'" "accepted: particles, fields" -- report --only bogus
expect_fail "report: --scenes without the scenes" "--scenes $T" "smoke-200.ini" "accepted" -- \
    report --scenes "$T" --out "$T/rep_bad"
echo x >"$T/rep_file"
expect_fail "report: --out is a file" "--out $T/rep_file/sub" "is not a folder" "accepted: a folder" -- \
    report --only stability --out "$T/rep_file/sub"
if [ ! -e "$T/rep_bad" ]; then ok "report: refused options write nothing"; else bad "report: refused options write nothing"; fi
# --- particle output: trajectories and snapshots ---
VS=$HERE/../tools/scenes/vshake-2000.ini
expect_fail "trajectory of an unknown format" "--trajectory '$T/t.dcd'" "unknown format" "accepted: a name ending in .xyz" -- \
    run "$SMOKE" --trajectory "$T/t.dcd" --every 100
expect_fail "trajectory without --every" "without --every" "accepted: --every N" -- run "$SMOKE" --trajectory "$T/t.xyz"
expect_fail "--every without --trajectory" "go with --trajectory" "accepted" -- run "$SMOKE" --every 100
expect_fail "--every 0" "--every '0'" "accepted: an integer in 1" -- run "$SMOKE" --trajectory "$T/t.xyz" --every 0
expect_fail "--from after --to" "--from 9 is after --to 3" "accepted: from <= to" -- \
    run "$SMOKE" --trajectory "$T/t.xyz" --every 100 --from 9 --to 3
expect_fail "a window past the run" "would hold no frame" "accepted" -- \
    run "$SMOKE" --trajectory "$T/t.xyz" --every 100 --from 1000 --to 2000
expect_fail "an absurd trajectory (every step of vshake-2000)" "would write about" "2000 particles" \
    "accepted: at most --max-trajectory-mb 1024" "larger --every" -- run "$VS" --trajectory "$T/t.xyz" --every 1
expect_fail "too many VTK files" "would write about" "one file each" "100000 files" -- \
    run "$VS" --trajectory "$T/t.vtk" --every 10 --max-trajectory-mb 1e7
expect_fail "snapshot cycles past the run" "--snapshot-cycles 1-5 passes the run's last driven cycle 2" \
    "accepted: cycles in 1 .. 2" -- run "$SMOKE" --snapshot-png "$T/snaps" --snapshot-cycles 1-5
expect_fail "snapshot cycles malformed" "--snapshot-cycles '3-1'" "accepted: a driven cycle N" -- \
    run "$SMOKE" --snapshot-png "$T/snaps" --snapshot-cycles 3-1
expect_fail "snapshot phase out of range" "--snapshot-phases '0,1.5'" "in [0, 1]" -- \
    run "$SMOKE" --snapshot-png "$T/snaps" --snapshot-phases 0,1.5
expect_fail "snapshot colouring unknown" "--snapshot-colour 'heat'" "accepted: speed" -- \
    run "$SMOKE" --snapshot-png "$T/snaps" --snapshot-colour heat
expect_fail "--snapshot-phases without --snapshot-png" "go with --snapshot-png DIR" "accepted" -- \
    run "$SMOKE" --snapshot-phases 0.5
expect_fail "snapshots of an undriven scene" "needs driven cycles" "drive.mode = none" -- \
    run "$SMOKE" --set drive.mode=none --snapshot-png "$T/snaps"
expect_fail "tag colouring of a resumed run" "--snapshot-colour tag takes the halves when driving starts" \
    "accepted: speed colouring with --resume" -- run "$SMOKE" $CK --out "$T/ck_tag" --resume "$T/ck1.gfc" \
    --snapshot-png "$T/snaps" --snapshot-colour tag
if [ ! -e "$T/t.xyz" ] && [ ! -e "$T/snaps" ] && [ ! -e "$T/ck_tag" ]; then
    ok "refused particle output writes nothing"
else
    bad "refused particle output writes nothing" "$(ls -d "$T"/t.xyz "$T"/snaps "$T"/ck_tag 2>&1)"
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
