#!/usr/bin/env bash
# The library's promise "no allocator, no stdio, no clock, no files" checked
# on the build itself: every symbol the static archives leave undefined must
# be either an ISO C <math.h> function or one of the few libc functions
# listed below. Prints what it found, one line per symbol with the objects
# that need it, and fails naming any symbol outside the list.
#
#   check_symbols.sh [--threads] [--nm NM] LIB.a [LIB.a ...]
#
# --threads   the build has the `threads` option on: gf_dem_step_threads()
#             may also call pthread_create, pthread_join and sched_yield.
set -eu

threads=0
nm=nm
libs=()
while [ $# -gt 0 ]; do
    case "$1" in
        --threads) threads=1 ;;
        --nm) nm="$2"; shift ;;
        -*) echo "check_symbols.sh: unknown option '$1' (accepted: --threads, --nm NM)" >&2; exit 2 ;;
        *) libs+=("$1") ;;
    esac
    shift
done
if [ ${#libs[@]} -eq 0 ]; then
    echo "usage: check_symbols.sh [--threads] [--nm NM] LIB.a [LIB.a ...]" >&2
    exit 2
fi
command -v "$nm" >/dev/null || { echo "check_symbols.sh: '$nm' not found (binutils' nm is needed)" >&2; exit 2; }

# libc functions the library may call, and why:
#   memcpy, memmove, memset  block copies and clears (the compiler also emits
#                            them for struct assignment and zeroing)
#   __stack_chk_fail         inserted by the compiler when the toolchain
#                            enables stack protection (no call in the source)
allowed="memcpy memmove memset __stack_chk_fail __stack_chk_guard"
#   pthread_create, pthread_join, sched_yield: only gf_dem_step_threads()
#                            (src/dem/threads.c), only with the threads option
[ "$threads" = 1 ] && allowed="$allowed pthread_create pthread_join sched_yield"

# ISO C <math.h> functions (C11 7.12), each also with the f and l suffix,
# plus sincos/sincosf, which GCC emits for a sin and a cos of one argument.
math_base="acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh
exp exp2 expm1 frexp ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln
cbrt fabs hypot pow sqrt erf erfc lgamma tgamma ceil floor nearbyint rint lrint
llrint round lround llround trunc fmod remainder remquo copysign nan nextafter
nexttoward fdim fmax fmin fma sincos"

declare -A ok_math ok_libc
for b in $math_base; do ok_math[$b]=1; ok_math[${b}f]=1; ok_math[${b}l]=1; done
for s in $allowed; do ok_libc[$s]=1; done

status=0
for lib in "${libs[@]}"; do
    [ -f "$lib" ] || { echo "check_symbols.sh: no archive '$lib'" >&2; exit 2; }
    # symbols the archive defines itself (one object calling another)
    declare -A defined=()
    while read -r sym; do defined[$sym]=1; done < <("$nm" -g --defined-only "$lib" 2>/dev/null |
        awk 'NF >= 3 { print $3 }')
    # undefined symbols with the object that needs each
    declare -A users=()
    obj=""
    while IFS= read -r line; do
        case "$line" in
            *.o:) obj="${line%:}"; obj="${obj##*/}" ;;
            *" U "*) sym="${line##* U }"
                     [ -n "${defined[$sym]+x}" ] && continue
                     users[$sym]="${users[$sym]:+${users[$sym]} }$obj" ;;
        esac
    done < <("$nm" -u "$lib")
    echo "$lib: symbols taken from outside the library"
    nmath=0 nlibc=0
    for sym in $(printf '%s\n' "${!users[@]}" | sort); do
        if [ -n "${ok_math[$sym]+x}" ]; then kind="libm"; nmath=$((nmath + 1))
        elif [ -n "${ok_libc[$sym]+x}" ]; then kind="libc (allowed)"; nlibc=$((nlibc + 1))
        else kind="NOT ALLOWED"; status=1; fi
        printf '  %-18s %-15s %s\n' "$sym" "$kind" "${users[$sym]}"
        if [ "$kind" = "NOT ALLOWED" ]; then
            echo "check_symbols.sh: $lib: '$sym' (needed by ${users[$sym]}) is neither an ISO C <math.h>" \
                 "function nor one of the allowed libc functions: $allowed" >&2
        fi
    done
    echo "  ($nmath from libm, $nlibc from libc)"
    unset defined users
done
exit $status
