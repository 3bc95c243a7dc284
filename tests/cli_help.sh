#!/usr/bin/env bash
# The command line of every command: --help and -h (exit 0, on stdout, the
# same text as `granflow help CMD`), every option the help lists taken by
# the parser and every option the parser should take listed in the help,
# --opt=VALUE the same as --opt VALUE, a value left out said to be missing,
# unknown commands and options refused with a pointer to the help, and
# --version. The commands come from `granflow --help`, checked against the
# ones tools/cli/granflow.c dispatches.
#
# usage: cli_help.sh GRANFLOW_BINARY SCRATCH_DIR
set -u

GF=${1:?usage: cli_help.sh GRANFLOW_BINARY SCRATCH_DIR}
T=${2:?usage: cli_help.sh GRANFLOW_BINARY SCRATCH_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=$HERE/..
SMOKE=$SRC/tools/scenes/smoke-200.ini
BIN=$(dirname "$GF")

mkdir -p "$T" || exit 1
T=$(cd "$T" && pwd)

pass=0
fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; shift; for m in "$@"; do echo "     $m"; done; }

# run PROGRAM ARGS...: rc in RC, stdout in OUT, stderr in ERR
run() {
    "$@" >"$T/out.txt" 2>"$T/err.txt"
    RC=$?
    OUT=$(cat "$T/out.txt")
    ERR=$(cat "$T/err.txt")
}

# The options every form of every command takes: the contract the help and
# the parser are both held to (a new option goes here too).
MIX="--cycles --tracers --diffusivity --dispersion --dispersion-pool --dispersion-lag --dispersion-flow-pairs --flow
     --steps --sample-cell --rho-min --bands --ftle-periods --poincare-periods --seed --interp --no-project --collective --collective-isotropic --collective-length --restore-density --restore-periods --restore-lattice --confine"
FORMATS="--csv --vtk"   # the field outputs' tables and VTK, on request
declare -A WANT=(
    [run]="--set --dump --out --threads --samples-per-frame --checkpoint-every --checkpoint --resume --stop-after
           --quiet --trajectory --every --from --to --max-trajectory-mb --snapshot-png --snapshot-phases
           --snapshot-cycles --snapshot-colour --snapshot-width $FORMATS"
    [ensemble]="--realizations --threads --seed --out --resume --samples-per-frame --set --quiet $FORMATS"
    [merge]="-o --out --allow-duplicates $FORMATS"
    [calibrate]="--frames -o"
    [hydro]="--set --out --compare --skip-cycles --quiet $FORMATS"
    [compare]="--out"
    [fit knight]="--from --plot"
    [fit loglaw]="--from --plot --knight"
    [fit onset]="--from --percent --plot"
    [fit column]="--rho-c --c --rate --phi0 --taps --tap-time --height --cell --eta-cap --out"
    [mix]="--out --fit-diffusivity --quiet $MIX"
    [compare-mixers]="--out --threads --set --quiet $MIX"
    [envelope]="--gamma --period --realizations --threads --out --only --assemble --set --quiet $MIX"
    [envelope-query]=""
    [report]="--quick --out --scenes --threads --only"
    [plan]="--set --tracers"
    [regress]="--update --junit --work --baseline --quiet --verbose"
    [version]=""
    [help]=""
    [granflow-host]="--rate"
    [granflow-plan]="--set --tracers"
)

# ---- the command list
run "$GF" --help
if [ $RC -eq 0 ] && [ -n "$OUT" ] && [ -z "$ERR" ]; then ok "granflow --help: exit 0, on stdout"
else bad "granflow --help: exit 0, on stdout" "exit $RC" "stderr: $ERR"; fi
TOP=$OUT
mapfile -t CMDS < <(printf '%s\n' "$TOP" | sed -n '/^commands:/,$s/^  \([a-z][a-z-]*\)  .*/\1/p')
if [ ${#CMDS[@]} -ge 10 ]; then ok "granflow --help lists ${#CMDS[@]} commands: ${CMDS[*]}"
else bad "granflow --help lists the commands" "$TOP"; fi
mapfile -t DISPATCHED < <(sed -n 's/^ *{ "\([a-z-]*\)", cmd_[a-z_]*,.*/\1/p' "$SRC/tools/cli/granflow.c")
missing=""
for c in "${DISPATCHED[@]}"; do [[ " ${CMDS[*]} " == *" $c "* ]] || missing+=" $c"; done
if [ ${#DISPATCHED[@]} -ge 10 ] && [ -z "$missing" ]; then
    ok "every command tools/cli/granflow.c dispatches (${#DISPATCHED[@]}) is in granflow --help"
else
    bad "every command tools/cli/granflow.c dispatches is in granflow --help" "dispatched: ${DISPATCHED[*]}" "missing:$missing"
fi
for form in -h help; do
    run "$GF" $form
    if [ $RC -eq 0 ] && [ "$OUT" = "$TOP" ]; then ok "granflow $form is granflow --help"
    else bad "granflow $form is granflow --help" "exit $RC" "$OUT"; fi
done
run "$GF"
if [ $RC -eq 2 ] && [[ "$ERR" == *"usage: granflow COMMAND"* ]]; then ok "granflow alone: the usage on stderr, exit 2"
else bad "granflow alone: the usage on stderr, exit 2" "exit $RC" "$ERR"; fi
run "$GF" no-such-command
if [ $RC -eq 2 ] && [[ "$ERR" == *"unknown command 'no-such-command'"* ]] && [[ "$ERR" == *"granflow --help"* ]]; then
    ok "an unknown command: exit 2, named, pointing to granflow --help"
else
    bad "an unknown command: exit 2, named, pointing to granflow --help" "exit $RC" "$ERR"
fi
run "$GF" help no-such-command
if [ $RC -eq 2 ] && [[ "$ERR" == *"unknown command 'no-such-command'"* ]]; then ok "help of an unknown command: exit 2"
else bad "help of an unknown command: exit 2" "exit $RC" "$ERR"; fi

# ---- version
run "$GF" --version
V1=$OUT
if [ $RC -eq 0 ] && [[ "$OUT" =~ ^granflow\ [^\ ]+\ simd=[^\ ]+$ ]]; then ok "granflow --version: $OUT"
else bad "granflow --version: exit 0, version and SIMD level" "exit $RC" "$OUT" "$ERR"; fi
run "$GF" version
if [ $RC -eq 0 ] && [ "$OUT" = "$V1" ]; then ok "granflow version is granflow --version"
else bad "granflow version is granflow --version" "exit $RC" "$OUT"; fi

# ---- every form of every command: its help and its options
# the forms: a command, or the subcommands its help shows (granflow fit knight ...)
FORMS=()
for c in "${CMDS[@]}"; do
    run "$GF" "$c" --help
    mapfile -t subs < <(printf '%s\n' "$OUT" | sed -n "s/^usage: granflow $c \([a-z][a-z-]*\) .*/\1/p")
    if [ ${#subs[@]} -gt 0 ]; then
        ok "granflow $c --help shows its forms: ${subs[*]}"
        for s in "${subs[@]}"; do FORMS+=("$c $s"); done
    else
        FORMS+=("$c")
    fi
    if [ $RC -ne 0 ] || [ -z "$OUT" ] || [ -n "$ERR" ]; then bad "granflow $c --help: exit 0, on stdout" "exit $RC" "$ERR"; fi
done

# check_form LABEL PROGRAM [WORDS...]: the help and options of one form
check_form() {
    local label=$1; shift
    local -a cmd=("$@")
    run "${cmd[@]}" --help
    local help=$OUT
    if [ $RC -eq 0 ] && [ -z "$ERR" ] && [[ "$help" == "usage: "* ]] && [[ "$help" == *"-h, --help"* ]]; then
        ok "$label --help: exit 0, a usage line on stdout"
    else
        bad "$label --help: exit 0, a usage line on stdout" "exit $RC" "stderr: $ERR"; return
    fi
    run "${cmd[@]}" -h
    if [ $RC -eq 0 ] && [ "$OUT" = "$help" ]; then ok "$label -h is $label --help"
    else bad "$label -h is $label --help" "exit $RC" "$ERR"; fi
    if [[ ${cmd[0]} == "$GF" ]]; then
        run "$GF" help "${cmd[@]:1}"
        if [ $RC -eq 0 ] && [ "$OUT" = "$help" ]; then ok "granflow help ${cmd[*]:1} is $label --help"
        else bad "granflow help ${cmd[*]:1} is $label --help" "exit $RC" "$ERR"; fi
    fi
    # the options the help lists: NAME, and its METAVAR when it takes a value
    local -a names=() metas=()
    local line name meta
    while IFS= read -r line; do
        [[ $line =~ ^\ \ (-[A-Za-z0-9-]+)(\ ([^\ ]+))?\ \ +[^\ ] ]] || continue
        names+=("${BASH_REMATCH[1]}")
        metas+=("${BASH_REMATCH[3]}")
        if [ -n "${BASH_REMATCH[3]}" ] && [[ $line != *"accepted: "* ]]; then
            bad "$label --help: ${BASH_REMATCH[1]} says what it accepts" "$line"
        fi
    done < <(printf '%s\n' "$help" | sed -n '/^options:/,$p')
    local key=${label#granflow }
    if [ -z "${WANT[$key]+set}" ]; then bad "$label: in this test's list of options" "add WANT[$key]"; return; fi
    local w missing="" extra="" want
    want=" $(echo ${WANT[$key]}) "
    for w in $want; do [[ " ${names[*]} " == *" $w "* ]] || missing+=" $w"; done
    for w in "${names[@]}"; do [[ "$want" == *" $w "* ]] || extra+=" $w"; done
    if [ -z "$missing" ] && [ -z "$extra" ]; then ok "$label --help lists its ${#names[@]} options"
    else bad "$label --help lists its options" "missing:$missing" "not in this test's list:$extra"; fi
    local i v
    for i in "${!names[@]}"; do
        name=${names[i]} meta=${metas[i]}
        if [ -z "$meta" ]; then
            # a flag: taken (the help follows), and refused with a value
            run "${cmd[@]}" "$name" --help
            if [ $RC -eq 0 ] && [ "$OUT" = "$help" ]; then ok "$label $name: taken"
            else bad "$label $name: taken" "exit $RC" "$ERR"; fi
            run "${cmd[@]}" "$name=1"
            if [ $RC -eq 2 ] && [[ "$ERR" == *"$name takes no value"* ]]; then ok "$label $name=1: takes no value"
            else bad "$label $name=1: refused, takes no value" "exit $RC" "$ERR"; fi
            continue
        fi
        if [[ $name != --* ]]; then
            # a short name (-o FILE): no =VALUE form
            run "${cmd[@]}" "$name" x --help
            if [ $RC -eq 0 ] && [ "$OUT" = "$help" ]; then ok "$label $name x: taken"
            else bad "$label $name x: taken" "exit $RC" "$ERR"; fi
            run "${cmd[@]}" "$name"
            if [ $RC -eq 2 ] && [[ "$ERR" == *"$name needs a value"* ]]; then ok "$label $name without its value: $ERR"
            else bad "$label $name without its value: said to be missing" "exit $RC" "$ERR"; fi
            continue
        fi
        # a value: the same with = as with a blank (exit, stdout, stderr), never unknown
        for v in 1 x; do
            run "${cmd[@]}" "$name" "$v" --help
            local rc1=$RC out1=$OUT err1=$ERR
            run "${cmd[@]}" "$name=$v" --help
            if [ $RC -eq $rc1 ] && [ "$OUT" = "$out1" ] && [ "$ERR" = "$err1" ] && [[ "$ERR" != *"unknown option"* ]] &&
                { [ $RC -eq 0 ] || [ $RC -eq 2 ]; }; then
                ok "$label $name=$v is $name $v (exit $RC)"
            else
                bad "$label $name=$v is $name $v" "with a blank: exit $rc1: $err1" "with =: exit $RC: $ERR"
            fi
        done
        # left out: at the end, empty after =, or followed by another option
        for form in end empty next; do
            case $form in
                end) run "${cmd[@]}" "$name" ;;
                empty) run "${cmd[@]}" "$name=" ;;
                next) run "${cmd[@]}" "$name" --help ;;
            esac
            if [ $RC -eq 2 ] && [[ "$ERR" == *"$name needs a value"* ]] && [[ "$ERR" == *"accepted: "* ]] &&
                [[ "$ERR" != *"unknown option"* ]]; then
                ok "$label $name without its value ($form): $ERR"
            else
                bad "$label $name without its value ($form): said to be missing" "exit $RC" "$ERR"
            fi
        done
    done
    run "${cmd[@]}" --no-such-option
    if [ $RC -eq 2 ] && [[ "$ERR" == *"unknown option '--no-such-option'"* ]] && [[ "$ERR" == *"--help"* ]]; then
        ok "$label --no-such-option: exit 2, named, pointing to the help"
    else
        bad "$label --no-such-option: exit 2, named, pointing to the help" "exit $RC" "$ERR"
    fi
}

for f in "${FORMS[@]}"; do
    # shellcheck disable=SC2086   # the form's words
    check_form "granflow $f" "$GF" $f
done
for p in granflow-host granflow-plan; do
    if [ -x "$BIN/$p" ]; then check_form "$p" "$BIN/$p"; fi
done

# ---- --opt=VALUE does what --opt VALUE does, positional words anywhere, --set accumulates
plan_out() { "$GF" plan "$@" 2>&1; echo "exit $?"; }
a=$(plan_out "$SMOKE" --tracers 100)
b=$(plan_out "$SMOKE" --tracers=100)
c=$(plan_out --tracers 100 "$SMOKE")
d=$(plan_out --tracers=100 -- "$SMOKE")
z=$(plan_out "$SMOKE")
if [[ "$a" == *"exit 0" ]] && [[ "$a" == *"100 tracers"* ]] && [ "$a" = "$b" ] && [ "$a" = "$c" ] && [ "$a" = "$d" ] &&
    [ "$a" != "$z" ]; then
    ok "plan SCENE --tracers=100 is --tracers 100 (and with the scene first, last or after --)"
else
    bad "plan SCENE --tracers=100 is --tracers 100" "$a" "$b" "$c" "$d"
fi
one=$(plan_out "$SMOKE" --set particles.count=150)
two=$(plan_out "$SMOKE" --set=particles.count=150 --set container.width=30)
wid=$(plan_out "$SMOKE" --set container.width=30)
if [[ "$one" == *"150 disks"* ]] && [[ "$two" == *"150 disks"* ]] && [ "$two" != "$one" ] && [ "$two" != "$wid" ]; then
    ok "repeated --set (one with =) all apply"
else
    bad "repeated --set (one with =) all apply" "$one" "$two"
fi
figs() { "$GF" run "$@" | grep -o '"\(steps\|mean_ke\|mean_com_y\|max_overlap\|field_samples\)":[^,]*'; }
r1=$(figs "$SMOKE" --quiet --set run.settle_time=0.05 --set run.cycles=0 --threads 1)
r2=$(figs --quiet "--set=run.settle_time=0.05" "$SMOKE" --set=run.cycles=0 --threads=1)
if [ -n "$r1" ] && [ "$r1" = "$r2" ]; then ok "run with --opt=VALUE and the scene between options: the same figures"
else bad "run with --opt=VALUE: the same figures" "$r1" "$r2"; fi
run "$GF" envelope-query "$T/no-such.gfe" -1.5 7
if [ $RC -eq 2 ] && [[ "$ERR" == *"$T/no-such.gfe"* ]] && [[ "$ERR" != *"unknown option"* ]]; then
    ok "envelope-query takes a negative GAMMA as the number it is"
else
    bad "envelope-query takes a negative GAMMA as the number it is" "exit $RC" "$ERR"
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
