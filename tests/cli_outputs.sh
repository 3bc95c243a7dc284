#!/usr/bin/env bash
# Outputs of `granflow run` that cannot be written, and interruption.
#
# A bad output path (an existing file as --out, a folder or an unreachable
# path as --dump, --checkpoint or --trajectory) is refused before any step:
# exit 2 at once, the message names the option and the user's path (never a
# temporary name), and nothing is created. SIGINT and SIGTERM stop a run at
# the end of the driven cycle in progress: exit 128 + the signal, a message,
# the outputs written with "status":"interrupted", a checkpoint when
# --checkpoint-every is set; resumed from it, the run ends with the same
# fields and grains' mixing as one that ran through.
#
# usage: cli_outputs.sh GRANFLOW_BINARY SCRATCH_DIR
set -u
GF=${1:?usage: cli_outputs.sh GRANFLOW_BINARY SCRATCH_DIR}
T=${2:?usage: cli_outputs.sh GRANFLOW_BINARY SCRATCH_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
SMOKE=$HERE/../tools/scenes/smoke-200.ini
rm -rf "$T" && mkdir -p "$T" || exit 1
T=$(cd "$T" && pwd)
pass=0 fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; shift; for m in "$@"; do echo "     $m"; done; }

# bad_path NAME "SUBSTR"... -- ARGS: exit 2 within a few seconds (no stepping:
# 2000 cycles of smoke-200 would take minutes), every SUBSTR in stderr, no
# temporary name in it
bad_path() {
    local name=$1; shift
    local want=()
    while [ "$1" != "--" ]; do want+=("$1"); shift; done
    shift
    local t0=$SECONDS rc err
    "$GF" run "$SMOKE" --set run.cycles=2000 --quiet "$@" >"$T/out.txt" 2>"$T/err.txt"
    rc=$?
    err=$(cat "$T/err.txt")
    if [ $rc -ne 2 ]; then bad "$name" "exit $rc, expected 2" "stderr: $err"; return; fi
    if [ $((SECONDS - t0)) -gt 20 ]; then bad "$name" "refused only after $((SECONDS - t0)) s"; return; fi
    if [[ "$err" == *".tmp."* || "$err" == *".probe."* ]]; then bad "$name" "names a temporary file: $err"; return; fi
    for w in "${want[@]}"; do
        if [[ "$err" != *"$w"* ]]; then bad "$name" "stderr lacks: $w" "stderr: $err"; return; fi
    done
    ok "$name: $err"
}

echo "a file the user keeps" >"$T/keep.txt"
bad_path "--out is an existing file" "--out $T/keep.txt" "not a folder" "accepted" -- --out "$T/keep.txt"
if [ "$(cat "$T/keep.txt")" = "a file the user keeps" ]; then ok "the existing file is untouched"
else bad "the existing file is untouched" "it changed"; fi
bad_path "--dump under a file" "--dump $T/keep.txt/no/f.csv" "cannot be written" "accepted" -- \
    --dump "$T/keep.txt/no/f.csv"
bad_path "--dump is a folder" "--dump $T" "is a folder" "accepted" -- --dump "$T"
bad_path "--checkpoint in /proc" "--checkpoint /proc/granflow-x/c.gfc" "cannot be written" -- \
    --checkpoint-every 1 --checkpoint /proc/granflow-x/c.gfc
bad_path "--trajectory under a file" "--trajectory $T/keep.txt/t.xyz" "cannot be written" -- \
    --trajectory "$T/keep.txt/t.xyz" --every 100000
if [ -z "$(ls "$T" | grep -v -e keep.txt -e out.txt -e err.txt)" ]; then
    ok "a refused run creates nothing"
else bad "a refused run creates nothing" "found: $(ls "$T")"; fi

# every command checks its output paths as it reads its options
# other_cmd NAME "SUBSTR" -- ARGS: exit 2 at once, SUBSTR in stderr, nothing made
other_cmd() {
    local name=$1 want=$2; shift 3
    local rc err
    timeout 20 "$GF" "$@" >"$T/out.txt" 2>"$T/err.txt"
    rc=$?
    err=$(cat "$T/err.txt")
    if [ $rc -eq 2 ] && [[ "$err" == *"$want"* ]] && [[ "$err" == *"accepted"* ]]; then ok "$name: $err"
    else bad "$name" "exit $rc" "stderr: $err"; fi
}
other_cmd "mix --out an existing file" "--out $T/keep.txt: exists and is not a folder" -- mix "$T" --out "$T/keep.txt"
other_cmd "ensemble --out=unreachable" "--out $T/keep.txt/sub" -- \
    ensemble "$SMOKE" --realizations 1 --out="$T/keep.txt/sub"
other_cmd "hydro --out an existing file" "--out $T/keep.txt" -- hydro "$HERE/../tools/scenes/vshake-2000-hydro.ini" --out "$T/keep.txt"
other_cmd "merge -o a folder" "-o $T: is a folder" -- merge "$T/a.gff" -o "$T"
other_cmd "calibrate -o under a file" "-o $T/keep.txt/m.ini: cannot be written" -- calibrate "$T" -o "$T/keep.txt/m.ini"
other_cmd "fit --plot in /proc" "--plot /proc/none/p.svg: cannot be written" -- \
    fit knight "$T/t.csv" --plot /proc/none/p.svg
other_cmd "regress --junit under a file" "--junit $T/keep.txt/j.xml: cannot be written" -- \
    regress "$HERE/regress/quick.manifest" --junit "$T/keep.txt/j.xml"
other_cmd "report --out an existing file" "--out $T/keep.txt" -- report --quick --out "$T/keep.txt"
other_cmd "envelope --out an existing file" "--out $T/keep.txt" -- \
    envelope "$SMOKE" --gamma 1:2:2 --period 6:7:2 --out "$T/keep.txt"
if [ "$(cat "$T/keep.txt")" = "a file the user keeps" ] && [ ! -e "$T/none" ]; then ok "the refusals touched nothing"
else bad "the refusals touched nothing" "$(ls "$T")"; fi

# a file in a folder that does not exist yet is fine: the folders are made
# (the default run writes --dump DIR/final.csv beside --out DIR)
if "$GF" run "$SMOKE" --set run.cycles=1 --set run.settle_time=1 --quiet --out "$T/newout" --dump "$T/newout/final.csv" \
       >/dev/null 2>"$T/new.err" && "$GF" run "$SMOKE" --set run.cycles=1 --set run.settle_time=1 --quiet \
       --dump "$T/made/on/the/way.csv" >/dev/null 2>>"$T/new.err" && [ -s "$T/newout/final.csv" ] &&
   [ -s "$T/made/on/the/way.csv" ]; then ok "a --dump into a folder not made yet: made, written"
else bad "a --dump into a folder not made yet: made, written" "$(cat "$T/new.err")"; fi

# the reference: 40 cycles straight through
"$GF" run "$SMOKE" --set run.cycles=40 --quiet --out "$T/through" >"$T/through.json" 2>"$T/through.err" ||
    bad "the run straight through" "$(cat "$T/through.err")"

# the default outputs are light: no tables or VTK unless asked
if [ -s "$T/through/fields.gff" ] && [ -s "$T/through/montage_vx.png" ] && [ ! -e "$T/through/fields.csv" ] &&
   [ ! -e "$T/through/cycle_avg.csv" ] && [ -z "$(find "$T/through" -name '*.vtk')" ]; then
    ok "default outputs: fields.gff and pictures, no CSV or VTK"
else bad "default outputs: fields.gff and pictures, no CSV or VTK" "$(ls "$T/through")"; fi

for sig in INT TERM; do
    d=$T/int_$sig
    "$GF" run "$SMOKE" --set run.cycles=40 --out "$d" --checkpoint-every 1000 >"$T/$sig.json" 2>"$T/$sig.err" &
    pid=$!
    # the signal once driving has begun (the progress line says "driven";
    # 40 cycles take about five seconds here, many times that under the
    # sanitizers); the first regular checkpoint (cycle 1000) is never
    # reached, so the interruption writes it
    for _ in $(seq 1 600); do
        grep -q "driven, cycle" "$T/$sig.err" 2>/dev/null && break
        kill -0 $pid 2>/dev/null || break
        sleep 0.1
    done
    kill -$sig $pid
    wait $pid
    rc=$?
    want=130; [ $sig = TERM ] && want=143
    err=$(cat "$T/$sig.err")
    if [ $rc -ne $want ]; then bad "SIG$sig: exit $want" "exit $rc" "stderr: $err"; continue; fi
    ok "SIG$sig: exit $rc"
    if [[ "$err" == *"interrupted by SIG$sig"* && "$err" == *"--resume"* ]]; then ok "SIG$sig: the message: $err"
    else bad "SIG$sig: the message says so and how to go on" "stderr: $err"; fi
    if grep -q '"status":"interrupted"' "$d/summary.json" && grep -q '"status":"interrupted"' "$T/$sig.json"; then
        ok "SIG$sig: summary.json and the JSON line say interrupted"
    else bad "SIG$sig: the outputs are marked incomplete" "$(tail -c 200 "$T/$sig.json")"; fi
    if [ -s "$d/checkpoint.gfc" ]; then ok "SIG$sig: a checkpoint where it stopped"
    else bad "SIG$sig: a checkpoint where it stopped" "none in $d"; continue; fi
    "$GF" run "$SMOKE" --set run.cycles=40 --out "$d" --quiet --resume "$d/checkpoint.gfc" >"$T/$sig.resumed.json" \
        2>"$T/$sig.resumed.err" || { bad "SIG$sig: resumed" "$(cat "$T/$sig.resumed.err")"; continue; }
    if cmp -s "$d/fields.gff" "$T/through/fields.gff" && cmp -s "$d/particle_mixing.csv" "$T/through/particle_mixing.csv"
    then ok "SIG$sig: resumed, the same fields.gff and particle_mixing.csv as straight through"
    else bad "SIG$sig: resumed, the same outputs as straight through" "fields.gff or particle_mixing.csv differ"; fi
done

# an ensemble on two threads (realizations finish in any order) and a merge
# of the same realizations in reverse order write the same file as one
# thread: the same sums, realization lines by seed, the smallest seed's scene
E=("$SMOKE" --realizations 3 --seed 500 --set run.cycles=1 --set run.settle_time=1 --quiet)
if "$GF" ensemble "${E[@]}" --threads 2 --out "$T/ens2" >/dev/null 2>"$T/ens.err" &&
   "$GF" ensemble "${E[@]}" --threads 1 --out "$T/ens1" >/dev/null 2>>"$T/ens.err" &&
   "$GF" merge "$T"/ens1/realizations/seed_502.gff "$T"/ens1/realizations/seed_501.gff \
       "$T"/ens1/realizations/seed_500.gff -o "$T/rev.gff" >/dev/null 2>>"$T/ens.err"; then
    if cmp -s "$T/ens1/fields.gff" "$T/ens2/fields.gff" && cmp -s "$T/ens1/fields.gff" "$T/rev.gff"; then
        ok "ensemble on 1 and 2 threads and a reversed merge: the same fields.gff"
    else bad "ensemble on 1 and 2 threads and a reversed merge: the same fields.gff" \
        "$(cmp "$T/ens1/fields.gff" "$T/ens2/fields.gff"; cmp "$T/ens1/fields.gff" "$T/rev.gff")"; fi
else bad "ensemble and merge ran" "$(cat "$T/ens.err")"; fi

# fields.gff keeps its sums 7 bits a byte ("data varint"); a file of the
# raw form of earlier versions ("data", 8 bytes a sum) still reads, to the
# same sums
if command -v python3 >/dev/null && [ -s "$T/ens1/fields.gff" ]; then
    python3 - "$T/ens1/fields.gff" "$T/raw.gff" <<'PY'
import struct, sys
b = open(sys.argv[1], 'rb').read()
i = b.index(b'\ndata varint\n')
vals, z, s = [], 0, 0
for c in b[i + len(b'\ndata varint\n'):]:
    z |= (c & 0x7f) << s
    s += 7
    if not c & 0x80:
        vals.append((z >> 1) ^ -(z & 1))
        z, s = 0, 0
open(sys.argv[2], 'wb').write(b[:i] + b'\ndata\n' + struct.pack('<%dq' % len(vals), *vals))
PY
    if "$GF" merge "$T/raw.gff" -o "$T/from_raw.gff" >/dev/null 2>"$T/raw.err" && cmp -s "$T/from_raw.gff" "$T/ens1/fields.gff" &&
       [ "$(stat -c %s "$T/ens1/fields.gff")" -lt "$(stat -c %s "$T/raw.gff")" ]; then
        ok "an accumulator of the raw form reads to the same sums; the varint form is smaller ($(stat -c %s "$T/ens1/fields.gff") against $(stat -c %s "$T/raw.gff") bytes)"
    else bad "an accumulator of the raw form reads to the same sums" "$(cat "$T/raw.err")"; fi
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
