#!/usr/bin/env bash
# meson test headers (issue 22): every public header stands alone, as C and
# as C++. For each include/granflow/*.h (found by globbing, at least 10 of
# them, granflow.h among them) and the build's generated config.h, a
# translation unit that includes that header and nothing else (twice, for
# its include guard) is compiled with
#   $GF_CC  -std=c11   -pedantic -Wall -Wextra -Wundef -Werror -fsyntax-only
#   $GF_CXX -std=c++11 -pedantic -Wall -Wextra -Wundef -Werror -fsyntax-only
# (-Wundef: a header that tests a GF_HAVE_* macro it did not get from
# config.h would silently see 0), against the build's config.h and against
# two made ones, every GF_HAVE_* 0 and every one 1, so that the headers of a
# left-out stage compile alone in every profile. A header that declares
# anything must also wrap it in extern "C" under __cplusplus (C++ compiles it
# either way; only a C++ program's link would fail).
#
#   headers_check.sh SRC_INCLUDE BUILD_INCLUDE SCRATCH
#
# SRC_INCLUDE the source tree's include/, BUILD_INCLUDE the build's include/
# (granflow/config.h), SCRATCH a directory for the translation units. The
# compilers are $GF_CC (the build's C compiler; default cc) and $GF_CXX (the
# build's C++ compiler; empty: none, the C checks run and the test is
# skipped, status 77).
set -uo pipefail

usage='usage: headers_check.sh SRC_INCLUDE BUILD_INCLUDE SCRATCH'
src=${1:?$usage} bld=${2:?$usage} scratch=${3:?$usage}
read -r -a cc <<<"${GF_CC:-cc}"
read -r -a cxx <<<"${GF_CXX-c++}"
flags=(-pedantic -Wall -Wextra -Wundef -Werror -fsyntax-only)

fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }

rm -rf -- "$scratch" && mkdir -p -- "$scratch" || exit 1

headers=("$src"/granflow/*.h)
[[ -e ${headers[0]} ]] || headers=()
if [[ ${#headers[@]} -lt 10 ]]; then
    echo "FAIL $src/granflow holds ${#headers[@]} headers, fewer than 10 (wrong SRC_INCLUDE?)"
    exit 1
fi
[[ -e $src/granflow/granflow.h ]] || bad "no granflow.h among the headers of $src/granflow"
if [[ ! -e $bld/granflow/config.h ]]; then
    echo "FAIL no generated $bld/granflow/config.h"
    exit 1
fi
names=()
for h in "${headers[@]}"; do names+=("${h##*/}"); done
names+=(config.h)
echo "${#headers[@]} public headers in $src/granflow and the generated config.h: ${names[*]}"

# the profiles: the build's config.h, and every GF_HAVE_* 0, every one 1
profiles=(build) incs=("$bld")
for v in 0 1; do
    mkdir -p -- "$scratch/all$v/granflow" || exit 1
    sed -E "s/^(#define GF_HAVE_[A-Z0-9_]+) +[01] *\$/\\1 $v/" "$bld/granflow/config.h" >"$scratch/all$v/granflow/config.h"
    if ! grep -q '^#define GF_HAVE_' "$scratch/all$v/granflow/config.h"; then
        bad "$bld/granflow/config.h defines no GF_HAVE_* macro"
    elif cmp -s "$scratch/all$v/granflow/config.h" "$bld/granflow/config.h"; then
        echo "     the build's config.h already has every GF_HAVE_* $v"
    else
        profiles+=("all$v") incs+=("$scratch/all$v")
    fi
done

# one translation unit per header and language, compiled in every profile
mkdir -p -- "$scratch/tu" || exit 1
for n in "${names[@]}"; do
    # (the typedef: ISO C forbids an empty unit, and config.h only defines)
    printf '#include <granflow/%s>\n#include <granflow/%s>\ntypedef int headers_check_unit;\n' "$n" "$n" \
        >"$scratch/tu/${n%.h}.c"
    cp -- "$scratch/tu/${n%.h}.c" "$scratch/tu/${n%.h}.cpp"
done
compile() {   # LABEL TU COMPILER... -- FLAGS...
    local label=$1 tu=$2 log=$scratch/${1//[ \/]/_}.log
    shift 2
    if "$@" "$tu" >"$log" 2>&1; then
        ok "$label"
    else
        bad "$label"
        sed 's/^/    /' "$log"
    fi
}
for i in "${!profiles[@]}"; do
    for n in "${names[@]}"; do
        [[ $n == config.h && ${profiles[i]} != build ]] && continue
        compile "$n C11 (${profiles[i]} config.h)" "$scratch/tu/${n%.h}.c" \
            "${cc[@]}" -x c -std=c11 "${flags[@]}" -I"$src" -I"${incs[i]}"
        if [[ ${#cxx[@]} -gt 0 ]]; then
            compile "$n C++11 (${profiles[i]} config.h)" "$scratch/tu/${n%.h}.cpp" \
                "${cxx[@]}" -x c++ -std=c++11 "${flags[@]}" -I"$src" -I"${incs[i]}"
        fi
    done
done

# C linkage: a header with anything besides preprocessor lines (comments
# cut) holds extern "C" { under #ifdef __cplusplus
strip_comments() {
    awk '{
        out = ""; line = $0
        while (line != "") {
            if (incom) {
                p = index(line, "*/"); if (!p) { line = ""; break }
                line = substr(line, p + 2); incom = 0
            } else {
                p = index(line, "/*")
                if (!p) { out = out line; line = "" }
                else { out = out substr(line, 1, p - 1); line = substr(line, p + 2); incom = 1 }
            }
        }
        sub(/\/\/.*/, "", out); print out
    }' "$1"
}
for h in "${headers[@]}"; do
    body=$(strip_comments "$h" | grep -v '^[[:space:]]*#' | grep -v '^[[:space:]]*$' |
           grep -v -x '[[:space:]]*extern "C" {[[:space:]]*' | grep -v -x '[[:space:]]*}[[:space:]]*')
    [[ -z $body ]] && { ok "${h##*/} declares nothing itself (no extern \"C\" needed)"; continue; }
    if strip_comments "$h" | grep -A1 -x '[[:space:]]*#[[:space:]]*ifdef __cplusplus[[:space:]]*' |
       grep -q -x '[[:space:]]*extern "C" {[[:space:]]*'; then
        ok "${h##*/} declares in extern \"C\" for C++"
    else
        bad "${h##*/} declares without #ifdef __cplusplus / extern \"C\" {"
    fi
done

if [[ $fail != 0 ]]; then
    echo "FAIL a public header does not stand alone (above)"
    exit 1
fi
if [[ ${#cxx[@]} -eq 0 ]]; then
    echo "SKIP no C++ compiler (GF_CXX empty): the C checks passed, the C++ ones did not run"
    exit 77
fi
echo "ok   every public header stands alone as C11 and C++11 in ${#profiles[@]} profiles"
