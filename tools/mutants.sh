#!/usr/bin/env bash
# tools/mutants.sh: mutation testing of the suite (issue 18). See --help.
set -euo pipefail
shopt -u patsub_replacement 2>/dev/null || true   # bash 5.2: & in ${x/a/b} is literal

prog=${0##*/}
here=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd)

usage() {
    cat <<EOF
Usage: $prog [OPTION]...
Mutation testing: applies each deliberate defect of the mutant list to a
scratch copy of the source tree, builds it and runs the meson tests that
should kill it. Prints a line per mutant (name, file, the tests that killed
it or SURVIVED, seconds), then "N of M mutants killed" and the wall time.

The copy is of the working tree as it is (tracked files and untracked ones
that are not ignored, uncommitted edits included), not of HEAD. It gets one
build directory (meson setup, the project's default release build), built
once; the unmutated copy must pass every chosen test first. Then for each
mutant: apply, ninja (incremental), the mutant's tests one by one with
meson test --no-rebuild, restore the file.

A mutant is killed by a test that fails, crashes or times out (meson's
timeouts times --timeout-multiplier; Check's own per-case timeouts). The
golden hashes (dem[test_determinism], dem[test_determinism_variants],
mix[test_determinism], dem_determinism_*, mix_determinism_*) and the
regression baseline (regress_quick) pin every bit of the results, so they
fail for any change whatever; a mutant that only they catch is a survivor
("golden only"), unless --count-golden. The Check cases that failed are
named: dem[test_head_on].

Options:
  -h, --help              this text
  -l, --list              print the mutants (name, file, tests, defect) and exit
      --only NAME[,NAME]  only these mutants (shell globs allowed: 'hydro_*')
      --tests T[,T]       run these tests against every mutant instead of its own
      --mutants FILE      the mutant list (default: tools/mutants.list)
      --work DIR          scratch directory (default: a new one in \$TMPDIR or /tmp);
                          created if missing, else it must be empty
  -k, --keep              keep the scratch directory (source, build, logs)
  -j, --jobs N            ninja's parallel jobs (default 1: shared machine)
      --timeout-multiplier X
                          meson test's --timeout-multiplier (default 1)
      --quick             stop a mutant's tests at the first that kills it
      --count-golden      count a failure of the golden hashes as a kill

Exit status: 0 every mutant killed; 1 a mutant survived; 2 the unmutated
copy does not build or fails a chosen test; 3 a stale mutant (its text not
exactly once in its file), a mutant that does not build, an unknown test,
a malformed list; 64 bad usage.

Example:  tools/mutants.sh                  # the whole list
          tools/mutants.sh --only 'mix_*' --keep
EOF
}

die() { local code=$1; shift; printf '%s: %s\n' "$prog" "$*" >&2; exit "$code"; }
note() { printf '%s\n' "$*"; }
now_us() { local t=${EPOCHREALTIME/./}; printf '%s' "$((10#$t))"; }
secs() { printf '%d.%d' "$(($1 / 1000000))" "$((($1 % 1000000) / 100000))"; }   # microseconds -> s.d
hms() { local s=$(($1 / 1000000)); printf '%dm%02ds' "$((s / 60))" "$((s % 60))"; }

# ---------------------------------------------------------------- options
list_file="$here/mutants.list"
only="" tests_override="" work="" keep=0 jobs=1 tmul=1 quick=0 count_golden=0 list_only=0
need() { [[ $# -ge 2 && -n $2 ]] || die 64 "option $1 needs a value (see --help)"; }
while [[ $# -gt 0 ]]; do
    case $1 in
        -h|--help) usage; exit 0 ;;
        -l|--list) list_only=1 ;;
        --only) need "$@"; only=$2; shift ;;
        --only=*) only=${1#*=} ;;
        --tests) need "$@"; tests_override=$2; shift ;;
        --tests=*) tests_override=${1#*=} ;;
        --mutants) need "$@"; list_file=$2; shift ;;
        --mutants=*) list_file=${1#*=} ;;
        --work) need "$@"; work=$2; shift ;;
        --work=*) work=${1#*=} ;;
        -k|--keep) keep=1 ;;
        -j|--jobs) need "$@"; jobs=$2; shift ;;
        -j*) jobs=${1#-j} ;;
        --jobs=*) jobs=${1#*=} ;;
        --timeout-multiplier) need "$@"; tmul=$2; shift ;;
        --timeout-multiplier=*) tmul=${1#*=} ;;
        --quick) quick=1 ;;
        --count-golden) count_golden=1 ;;
        *) die 64 "unknown argument '$1' (see --help)" ;;
    esac
    shift
done
[[ $jobs =~ ^[1-9][0-9]*$ ]] || die 64 "--jobs wants a positive integer, not '$jobs'"
[[ $tmul =~ ^[0-9]+([.][0-9]+)?$ && ! $tmul =~ ^0+([.]0*)?$ ]] || die 64 "--timeout-multiplier wants a positive number, not '$tmul'"
[[ -f $list_file ]] || die 3 "no mutant list $list_file"

# ---------------------------------------------------------------- the list
M_NAME=() M_FILE=() M_TESTS=() M_ABOUT=() M_OLD=() M_NEW=() M_LINE=()
parse_list() {
    local line key val had n=0 cur=-1
    local -A seen=()
    finish() {
        [[ $cur -ge 0 ]] || return 0
        [[ -n ${M_FILE[cur]} ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]} has no 'file'"
        [[ -n ${M_TESTS[cur]} ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]} has no 'tests'"
        [[ -n ${M_ABOUT[cur]} ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]} has no 'about'"
        [[ -n ${M_OLD[cur]} ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]} has no 'old'"
        [[ -n ${M_NEW[cur]} ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]} has no 'new'"
        [[ ${M_OLD[cur]} != "${M_NEW[cur]}" ]] || die 3 "$list_file:${M_LINE[cur]}: mutant ${M_NAME[cur]}: old and new are the same"
    }
    while IFS= read -r line || [[ -n $line ]]; do
        n=$((n + 1))
        [[ $line =~ ^[[:space:]]*(#.*)?$ ]] && continue
        [[ $line =~ ^([a-z]+)[[:space:]]+(.*[^[:space:]])[[:space:]]*$ ]] ||
            die 3 "$list_file:$n: not 'KEY VALUE': $line"
        key=${BASH_REMATCH[1]} val=${BASH_REMATCH[2]}
        case $key in
            mutant)
                finish
                [[ $val =~ ^[A-Za-z0-9_-]+$ ]] || die 3 "$list_file:$n: bad mutant name '$val'"
                [[ -z ${seen[$val]:-} ]] || die 3 "$list_file:$n: mutant $val listed twice (line ${seen[$val]})"
                seen[$val]=$n
                cur=${#M_NAME[@]}
                M_NAME[cur]=$val M_LINE[cur]=$n M_FILE[cur]="" M_TESTS[cur]="" M_ABOUT[cur]="" M_OLD[cur]="" M_NEW[cur]="" ;;
            file|tests|about|old|new)
                [[ $cur -ge 0 ]] || die 3 "$list_file:$n: '$key' before the first 'mutant'"
                case $key in
                    file) had=${M_FILE[cur]}; M_FILE[cur]=$val ;;
                    tests) had=${M_TESTS[cur]}; M_TESTS[cur]=$val ;;
                    about) had=${M_ABOUT[cur]}; M_ABOUT[cur]=$val ;;
                    old) had=${M_OLD[cur]}; M_OLD[cur]=$val ;;
                    new) had=${M_NEW[cur]}; M_NEW[cur]=$val ;;
                esac
                [[ -z $had ]] || die 3 "$list_file:$n: mutant ${M_NAME[cur]}: '$key' given twice" ;;
            *) die 3 "$list_file:$n: unknown key '$key'" ;;
        esac
    done <"$list_file"
    finish
    [[ ${#M_NAME[@]} -gt 0 ]] || die 3 "$list_file: no mutants"
}
parse_list

# the selection: indices into M_*
SEL=()
if [[ -n $only ]]; then
    IFS=',' read -r -a pats <<<"$only"
    for p in "${pats[@]}"; do
        [[ -n $p ]] || continue
        hit=0
        for i in "${!M_NAME[@]}"; do
            # shellcheck disable=SC2053   # a glob on purpose
            if [[ ${M_NAME[i]} == $p ]]; then
                hit=1
                [[ " ${SEL[*]} " == *" $i "* ]] || SEL+=("$i")
            fi
        done
        [[ $hit = 1 ]] || die 64 "--only: no mutant '$p' in $list_file (see --list)"
    done
    # in list order
    mapfile -t SEL < <(printf '%s\n' "${SEL[@]}" | sort -n)
else
    SEL=("${!M_NAME[@]}")
fi
if [[ -n $tests_override ]]; then
    for i in "${SEL[@]}"; do M_TESTS[i]=${tests_override//,/ }; done
fi

if [[ $list_only = 1 ]]; then
    printf '%-26s %-22s %-28s %s\n' mutant file tests defect
    for i in "${SEL[@]}"; do
        printf '%-26s %-22s %-28s %s\n' "${M_NAME[i]}" "${M_FILE[i]}" "${M_TESTS[i]}" "${M_ABOUT[i]}"
    done
    printf '%d mutants\n' "${#SEL[@]}"
    exit 0
fi

# ---------------------------------------------------------------- the copy
command -v meson >/dev/null || die 2 "meson not found"
command -v ninja >/dev/null || die 2 "ninja not found"
root=$(git -C "$here/.." rev-parse --show-toplevel 2>/dev/null) || die 2 "$here/.. is not in a git work tree"
t_start=$(now_us)

made_work=0
if [[ -z $work ]]; then
    work=$(mktemp -d "${TMPDIR:-/tmp}/granflow-mutants.XXXXXX")
    made_work=1
elif [[ ! -e $work ]]; then
    mkdir -p -- "$work"
    made_work=1
else
    [[ -d $work && -z $(ls -A -- "$work") ]] || die 64 "--work $work exists and is not an empty directory"
fi
work=$(cd -- "$work" && pwd)
src="$work/src" build="$work/build" logs="$work/logs"
cur_file="" cur_orig=""
# shellcheck disable=SC2317   # run by the EXIT trap
cleanup() {
    local rc=$?
    # a mutant still applied goes back (the copy is scratch, but --keep shows it)
    if [[ -n $cur_file && -f $cur_orig ]]; then cat -- "$cur_orig" >"$cur_file" || true; fi
    if [[ $keep = 1 ]]; then
        printf 'scratch copy kept: %s\n' "$work" >&2
    elif [[ $made_work = 1 ]]; then
        rm -rf -- "$work"
    else
        rm -rf -- "$src" "$build" "$logs"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
mkdir -p -- "$src" "$logs"

# tracked files and untracked ones git does not ignore, as they are now
# (a file deleted but not yet staged is left out)
(cd -- "$root" && git ls-files -z --cached --others --exclude-standard |
    while IFS= read -r -d '' f; do [[ -e $f || -L $f ]] && printf '%s\0' "$f"; done |
    tar --null -T - -cf -) | tar -xf - -C "$src"
note "granflow mutation testing: ${#SEL[@]} mutants from ${list_file#"$root"/}"
note "copy of $root (working tree) in $src"

# ---------------------------------------------------------------- texts
# read_file FILE: its exact text (trailing newlines too) in TEXT
read_file() { TEXT=$(cat -- "$1"; printf x); TEXT=${TEXT%x}; }
count_in() {   # TEXT NEEDLE: how many times NEEDLE occurs (not overlapping)
    local s=$1 n=$2 c=0
    while [[ $s == *"$n"* ]]; do s=${s#*"$n"}; c=$((c + 1)); done
    printf '%d' "$c"
}
stale=0
for i in "${SEL[@]}"; do
    f="$src/${M_FILE[i]}"
    if [[ ! -f $f ]]; then
        printf '%s: STALE mutant %s (%s:%s): no file %s\n' "$prog" "${M_NAME[i]}" "${list_file#"$root"/}" "${M_LINE[i]}" "${M_FILE[i]}" >&2
        stale=$((stale + 1)); continue
    fi
    read_file "$f"
    c=$(count_in "$TEXT" "${M_OLD[i]}")
    if [[ $c != 1 ]]; then
        printf '%s: STALE mutant %s (%s:%s): its text occurs %d times in %s, not once:\n    %s\n' "$prog" "${M_NAME[i]}" \
            "${list_file#"$root"/}" "${M_LINE[i]}" "$c" "${M_FILE[i]}" "${M_OLD[i]}" >&2
        stale=$((stale + 1))
    fi
done
[[ $stale = 0 ]] || die 3 "$stale stale mutant(s): update $list_file to the source"

# ---------------------------------------------------------------- build
note "meson setup and the first build (ninja -j $jobs) ..."
if ! meson setup -Dtests=enabled "$build" "$src" >"$logs/setup.log" 2>&1; then
    tail -n 30 "$logs/setup.log" >&2
    die 2 "meson setup of the unmutated copy failed (log: $logs/setup.log)"
fi
if ! ninja -C "$build" -j "$jobs" >"$logs/build.log" 2>&1; then
    tail -n 30 "$logs/build.log" >&2
    die 2 "the unmutated copy does not build (log: $logs/build.log)"
fi

# the tests there are, and each mutant's expanded
mapfile -t ALL_TESTS < <(meson test -C "$build" --no-rebuild --list 2>/dev/null | sed -n 's|^.* / ||p')
[[ ${#ALL_TESTS[@]} -gt 0 ]] || die 2 "meson test --list names no tests"
declare -A M_RUN=()
unknown=0
for i in "${SEL[@]}"; do
    run=()
    for p in ${M_TESTS[i]}; do
        hit=0
        for t in "${ALL_TESTS[@]}"; do
            # shellcheck disable=SC2053
            if [[ $t == $p ]]; then hit=1; [[ " ${run[*]} " == *" $t "* ]] || run+=("$t"); fi
        done
        if [[ $hit = 0 ]]; then
            printf '%s: mutant %s: no test %s in this build (meson test --list)\n' "$prog" "${M_NAME[i]}" "$p" >&2
            unknown=$((unknown + 1))
        fi
    done
    M_RUN[$i]="${run[*]}"
done
[[ $unknown = 0 ]] || die 3 "$unknown unknown test name(s)"

# ---------------------------------------------------------------- running tests
GOLDEN_TESTS=(regress_quick 'dem_determinism_*' 'mix_determinism_*')
GOLDEN_CASES=(dem:test_determinism dem:test_determinism_variants mix:test_determinism)
# shellcheck disable=SC2053   # the patterns are globs on purpose
is_golden() {   # TEST or TEST:CASE
    local p
    if [[ $1 == *:* ]]; then
        for p in "${GOLDEN_CASES[@]}"; do [[ $1 == $p ]] && return 0; done
    else
        for p in "${GOLDEN_TESTS[@]}"; do [[ $1 == $p ]] && return 0; done
    fi
    return 1
}
# run_test TEST LOG: sets R_FAIL (0/1: the test failed), R_KILL (0/1: a failure
# that kills, the golden hashes apart unless --count-golden), R_WHAT (what
# killed: TEST, TEST[case,...] or TEST(timeout)) and R_GOLD (the golden
# failures alone, same form)
run_test() {
    local t=$1 log=$2 rc=0 c kc="" gc=""
    meson test -C "$build" --no-rebuild --num-processes 1 --timeout-multiplier "$tmul" --verbose "$t" >"$log" 2>&1 || rc=$?
    R_FAIL=0 R_KILL=0 R_WHAT="" R_GOLD=""
    [[ $rc = 0 ]] && return 0
    R_FAIL=1
    if grep -Eq '^Timeout: *[1-9]' "$log"; then
        if is_golden "$t"; then R_GOLD="$t(timeout)"; else R_WHAT="$t(timeout)"; fi
    else
        # Check's failure lines: file.c:LINE:F|E:TCASE:TEST:ITER: message
        while IFS= read -r c; do
            [[ -n $c ]] || continue
            if is_golden "$t" || is_golden "$t:$c"; then
                [[ ",$gc," == *",$c,"* ]] || gc=${gc:+$gc,}$c
            else
                [[ ",$kc," == *",$c,"* ]] || kc=${kc:+$kc,}$c
            fi
        done < <(sed -nE 's/^[^ :]+\.c:[0-9]+:[FE]:[^:]+:([^:]+):.*/\1/p' "$log")
        [[ -z $kc ]] || R_WHAT="${t}[$kc]"
        [[ -z $gc ]] || R_GOLD="${t}[$gc]"
        # no Check line (a script, a crash of the runner): the test as a whole
        if [[ -z $kc && -z $gc ]]; then
            if is_golden "$t"; then R_GOLD=$t; else R_WHAT=$t; fi
        fi
    fi
    if [[ $count_golden = 1 && -n $R_GOLD ]]; then
        R_WHAT="${R_WHAT:+$R_WHAT }golden:$R_GOLD" R_GOLD=""
    fi
    [[ -z $R_WHAT ]] || R_KILL=1
    return 0
}

# the unmutated copy passes every chosen test
declare -A BASE_S=()
union=()
for i in "${SEL[@]}"; do
    for t in ${M_RUN[$i]}; do [[ " ${union[*]} " == *" $t "* ]] || union+=("$t"); done
done
note "unmutated copy against ${#union[@]} tests: ${union[*]}"
bad=()
for t in "${union[@]}"; do
    t0=$(now_us)
    run_test "$t" "$logs/unmutated.$t.log"
    BASE_S[$t]=$(( $(now_us) - t0 ))
    if [[ $R_FAIL = 1 ]]; then bad+=("$R_WHAT$R_GOLD"); note "  $t FAILS ($(secs "${BASE_S[$t]}")s)"; else note "  $t ok ($(secs "${BASE_S[$t]}")s)"; fi
done
if [[ ${#bad[@]} -gt 0 ]]; then
    for t in "${union[@]}"; do
        [[ " ${bad[*]} " == *"$t"* ]] || continue
        printf -- '--- %s, the end of its log ---\n' "$t" >&2
        tail -n 25 "$logs/unmutated.$t.log" >&2
    done
    die 2 "the unmutated copy fails ${bad[*]}: fix the tree (or the tests) before mutation testing (--keep keeps the logs)"
fi

# ---------------------------------------------------------------- the mutants
total=${#SEL[@]} killed=0 survived=0 broken=0 k=0
SURV=() BROK=()
note ""
printf '%-26s %-22s %8s  %s\n' mutant file seconds verdict
for i in "${SEL[@]}"; do
    k=$((k + 1))
    name=${M_NAME[i]} rel=${M_FILE[i]}
    f="$src/$rel" orig="$work/original"
    t0=$(now_us)
    cp -- "$f" "$orig"
    cur_file=$f cur_orig=$orig
    read_file "$f"
    printf '%s' "${TEXT/"${M_OLD[i]}"/"${M_NEW[i]}"}" >"$f"
    verdict=""
    if ! ninja -C "$build" -j "$jobs" >"$logs/$name.build.log" 2>&1; then
        verdict="BROKEN (does not build)"
        broken=$((broken + 1)); BROK+=("$name")
        grep -m 5 -E 'error|Error' "$logs/$name.build.log" | sed 's/^/    /' >&2 || true
    else
        kills=() golden=() ran=()
        for t in ${M_RUN[$i]}; do
            ran+=("$t")
            run_test "$t" "$logs/$name.$t.log"
            [[ -z $R_GOLD ]] || golden+=("$R_GOLD")
            if [[ $R_KILL = 1 ]]; then
                kills+=("$R_WHAT")
                [[ $quick = 0 ]] || break
            fi
        done
        if [[ ${#kills[@]} -gt 0 ]]; then
            verdict="killed by ${kills[*]}"
            killed=$((killed + 1))
        else
            verdict="SURVIVED ${ran[*]}"
            [[ ${#golden[@]} -eq 0 ]] || verdict+=" (golden only: ${golden[*]})"
            survived=$((survived + 1)); SURV+=("$name")
        fi
    fi
    # restore: a plain write, so the file is newer than the mutant's objects
    cat -- "$orig" >"$f"
    cmp -s -- "$orig" "$f" || die 3 "could not restore $rel"
    cur_file=""
    dt=$(( $(now_us) - t0 ))
    printf '%-26s %-22s %7ss  %s\n' "$name" "$rel" "$(secs "$dt")" "$verdict"
done

# a kept build matches its (restored) source
if [[ $keep = 1 ]]; then ninja -C "$build" -j "$jobs" >"$logs/build.restored.log" 2>&1 || true; fi
t_all=$(( $(now_us) - t_start ))
note ""
note "$killed of $total mutants killed"
[[ $survived = 0 ]] || note "survived: ${SURV[*]}"
[[ $broken = 0 ]] || note "do not build (fix the list): ${BROK[*]}"
note "total wall time $(hms "$t_all") ($(secs "$t_all") s), ninja -j $jobs, timeout multiplier $tmul"
[[ $keep = 1 ]] && note "logs: $logs"
if [[ $broken -gt 0 ]]; then exit 3; fi
if [[ $survived -gt 0 ]]; then exit 1; fi
exit 0
