#!/usr/bin/env bash
# granflow envelope end to end on a tiny scene: smoke-200 with 2 driven
# cycles, a 2 x 2 grid of drive settings, one realization each, a short
# mixing stage. Checks:
#  - the table opens, and envelope-query at a node reproduces that node's
#    row of envelope.csv exactly (the same printed digits of the same float);
#  - at the centre of the grid (2 nodes an axis: no interpolation error
#    term) a linear quantity is the mean of the four corners and a log one
#    their geometric mean, to 1e-6 relative (single precision);
#  - outside the grid the status is outside;
#  - a second invocation skips every setting and writes the same table bit
#    for bit; a setting removed is named by --assemble, recomputed by
#    --only K, and the table assembled again is the same bit for bit;
#  - granflow-host runs the example schedule: one line a tick, outside on
#    the step beyond the grid.
# Prints the wall time of the first invocation (not asserted).
#
# usage: envelope_e2e.sh GRANFLOW_BINARY GRANFLOW_HOST_BINARY SCRATCH_DIR
set -u
GF=${1:?usage: envelope_e2e.sh GRANFLOW GRANFLOW_HOST SCRATCH_DIR}
HOST=${2:?usage: envelope_e2e.sh GRANFLOW GRANFLOW_HOST SCRATCH_DIR}
T=${3:?usage: envelope_e2e.sh GRANFLOW GRANFLOW_HOST SCRATCH_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
SMOKE=$HERE/../tools/scenes/smoke-200.ini
SCHED=$HERE/../tools/examples/host_schedule_example.csv
rm -rf "$T" && mkdir -p "$T" || exit 1
D=$T/env

pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; shift; for m in "$@"; do echo "     $m"; done; }

ARGS=("$SMOKE" --gamma 1.5:2.5:2 --period 6:8:2 --realizations 1 --threads 2 --out "$D"
      --set run.cycles=2 --set run.settle_time=2
      --cycles 6 --tracers 300 --ftle-periods 2 --poincare-periods 1 --diffusivity 0.2)

t0=$(date +%s.%N)
"$GF" envelope "${ARGS[@]}" >"$T/first.out" 2>"$T/first.err"
rc=$?
t1=$(date +%s.%N)
echo "first invocation: 4 settings in $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s wall on 2 workers"
grep -o 'setting [0-9] ([^)]*) done: .*' "$T/first.err" | sed 's/^/     /'
if [ $rc -eq 0 ] && [ -s "$D/envelope.gfe" ] && [ "$(wc -l <"$D/envelope.csv")" -eq 5 ] &&
    [ "$(ls "$D"/settings/*/setting.json | wc -l)" -eq 4 ]; then
    ok "envelope: 4 settings, envelope.gfe, envelope.csv with 4 rows"
else
    bad "envelope: 4 settings, envelope.gfe, envelope.csv with 4 rows" "exit $rc" "$(cat "$T/first.err")"
    echo "$pass passed, $fail failed"
    exit 1
fi

# the value and sigma of quantity Q in the query's output / the CSV row of (g, p)
qval() { awk -v q="$2" '$1 == q { print $2, $3 }' "$1"; }
csvval() {
    awk -F, -v g="$2" -v p="$3" -v q="$4" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        $1 == g && $2 == p { print $(col[q]), $(col[q "_sigma"]) }' "$1"
}
QTY="p0 rho_c c eta0 slip diffusivity cycles_lr cycles_tb unmixed"

"$GF" envelope-query "$D/envelope.gfe" 2.5 8 >"$T/node.out" 2>&1
same=1
for q in $QTY; do
    a=$(qval "$T/node.out" $q); b=$(csvval "$D/envelope.csv" 2.5 8 $q)
    if [ -z "$a" ] || [ "$a" != "$b" ]; then same=0; echo "     $q: query '$a', csv '$b'"; fi
done
if [ $same -eq 1 ] && grep -q '^status inside' "$T/node.out"; then
    ok "envelope-query at the node (2.5, 8): inside, every value and sigma as in envelope.csv"
else
    bad "envelope-query at the node (2.5, 8) reproduces envelope.csv" "$(cat "$T/node.out")"
fi

"$GF" envelope-query "$D/envelope.gfe" 2 7 >"$T/mid.out" 2>&1
# log-interpolated unless a node is <= 0 (then linear): both from the CSV alone
mid_ok=1
for q in p0 eta0 unmixed rho_c; do
    got=$(qval "$T/mid.out" $q | cut -d' ' -f1)
    want=$(awk -F, -v q=$q -v lg=$([ $q = p0 ] || [ $q = eta0 ] && echo 1 || echo 0) '
        NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        { v = $(col[q]); s += lg ? log(v) : v; n++ } END { m = s / n; printf "%.9g", lg ? exp(m) : m }' "$D/envelope.csv")
    if ! awk -v a="$got" -v b="$want" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-6 * (b < 0 ? -b : b) + 1e-12) }'; then
        mid_ok=0; echo "     $q: query $got, from the corners $want"
    fi
done
if [ $mid_ok -eq 1 ] && grep -q '^status inside' "$T/mid.out"; then
    ok "envelope-query at the centre: the corners' mean (linear) or geometric mean (log) to 1e-6"
else
    bad "envelope-query at the centre" "$(cat "$T/mid.out")"
fi

"$GF" envelope-query "$D/envelope.gfe" 4 7 >"$T/out.out" 2>&1
if grep -q '^status outside' "$T/out.out" && grep -q 'nearest edge point, Gamma 2.5, period 7' "$T/out.out"; then
    ok "envelope-query outside the grid: status outside, clamped to the edge"
else
    bad "envelope-query outside the grid: status outside" "$(cat "$T/out.out")"
fi

# resume: nothing computed again, the same table
cp "$D/envelope.gfe" "$T/first.gfe"
cp "$D/settings/g1.5_p6/setting.json" "$T/s0.json"
"$GF" envelope "${ARGS[@]}" >"$T/second.out" 2>"$T/second.err"
rc=$?
if [ $rc -eq 0 ] && [ "$(grep -c 'computed before: skipped' "$T/second.err")" -eq 4 ] &&
    ! grep -q 'seed 7 done' "$T/second.err" && cmp -s "$T/first.gfe" "$D/envelope.gfe" &&
    cmp -s "$T/s0.json" "$D/settings/g1.5_p6/setting.json"; then
    ok "second invocation: every setting skipped, the same table bit for bit"
else
    bad "second invocation skips the settings done" "exit $rc" "$(cat "$T/second.err")"
fi

# the job-array path: a setting missing, named; computed alone; assembled
rm "$D/settings/g2.5_p6/setting.json"
"$GF" envelope "${ARGS[@]}" --assemble >"$T/asm1.out" 2>"$T/asm1.err"
rc=$?
if [ $rc -ne 0 ] && grep -q '1 of 4 settings are not computed yet: 1 (g2.5_p6)' "$T/asm1.err"; then
    ok "--assemble with a setting missing: refused, the setting named (exit $rc)"
else
    bad "--assemble with a setting missing: refused, the setting named" "exit $rc" "$(cat "$T/asm1.err")"
fi
"$GF" envelope "${ARGS[@]}" --only 1 >"$T/only.out" 2>"$T/only.err" &&
    "$GF" envelope "${ARGS[@]}" --assemble >"$T/asm2.out" 2>"$T/asm2.err"
rc=$?
if [ $rc -eq 0 ] && grep -q '"computed":1' "$T/only.out" && cmp -s "$T/first.gfe" "$D/envelope.gfe"; then
    ok "--only 1 then --assemble: the table of the single run, bit for bit"
else
    bad "--only 1 then --assemble" "exit $rc" "$(cat "$T/only.err" "$T/asm2.err")"
fi

# the host loop on the example schedule (times 0 .. 8 at 10 Hz: 81 ticks)
"$HOST" "$D/envelope.gfe" "$SCHED" --rate 10 >"$T/host.csv" 2>"$T/host.err"
rc=$?
if [ $rc -eq 0 ] && [ "$(head -1 "$T/host.csv")" = "time,gamma,period,cycles_lr,cycles_lr_sigma,cycles_lr_lower,cycles_tb,cycles_tb_sigma,cycles_tb_lower,unmixed,unmixed_sigma,status" ] &&
    [ "$(tail -n +2 "$T/host.csv" | wc -l)" -eq 81 ] &&
    [ "$(awk -F, '$2 == 3.5 && $12 == "outside"' "$T/host.csv" | wc -l)" -eq 10 ] &&
    [ "$(awk -F, 'NR > 1 && $2 != 3.5 && $12 != "inside"' "$T/host.csv" | wc -l)" -eq 0 ]; then
    ok "granflow-host: 81 ticks at 10 Hz, outside exactly on the second beyond the grid"
else
    bad "granflow-host on the example schedule" "exit $rc" "$(cat "$T/host.err")" "$(head -5 "$T/host.csv")"
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
