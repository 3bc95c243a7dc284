#!/usr/bin/env bash
# tools/format_check.sh: how far the code is from .clang-format (issue 22).
# Formats every *.c and *.h under the given paths to a scratch file (never in
# place) and counts the lines of the files as they are that clang-format would
# change (diff's deleted or changed lines). Not a test: the .clang-format
# describes the existing style, and the code is not reformatted to it.
#
#   tools/format_check.sh [-v] [--style FILE] [--clang-format PROG] [PATH...]
#
# PATH... files or folders (default: src include tools tests, from the
# repository root); --style the style file (default: the repository's
# .clang-format); -v also a line per file with changes, most first.
# Prints "N of M lines (P%) would change, in F of K files".
set -euo pipefail

here=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd)
root=$(cd -- "$here/.." && pwd)
style=$root/.clang-format
cf=${CLANG_FORMAT:-clang-format}
verbose=0
paths=()
while [[ $# -gt 0 ]]; do
    case $1 in
        -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
        -v|--verbose) verbose=1 ;;
        --style) style=${2:?--style needs a file}; shift ;;
        --style=*) style=${1#*=} ;;
        --clang-format) cf=${2:?--clang-format needs a program}; shift ;;
        --clang-format=*) cf=${1#*=} ;;
        -*) echo "format_check.sh: unknown option '$1' (see --help)" >&2; exit 64 ;;
        *) paths+=("$1") ;;
    esac
    shift
done
command -v "$cf" >/dev/null || { echo "format_check.sh: '$cf' not found (apt-get install clang-format)" >&2; exit 2; }
[[ -f $style ]] || { echo "format_check.sh: no style file '$style'" >&2; exit 2; }
style=$(cd -- "$(dirname -- "$style")" && pwd)/${style##*/}
if [[ ${#paths[@]} -eq 0 ]]; then
    cd -- "$root"
    paths=(src include tools tests)
fi

mapfile -t files < <(find "${paths[@]}" -type f \( -name '*.c' -o -name '*.h' \) | LC_ALL=C sort)
[[ ${#files[@]} -gt 0 ]] || { echo "format_check.sh: no *.c or *.h under ${paths[*]}" >&2; exit 2; }

tmp=$(mktemp) && trap 'rm -f -- "$tmp"' EXIT
total=0 changed=0 touched=0
report=()
for f in "${files[@]}"; do
    n=$(wc -l <"$f")
    "$cf" --style="file:$style" "$f" >"$tmp" || { echo "format_check.sh: $cf failed on $f" >&2; exit 2; }
    c=$(diff -- "$f" "$tmp" | grep -c '^<' || true)
    total=$((total + n)) changed=$((changed + c))
    if [[ $c -gt 0 ]]; then
        touched=$((touched + 1))
        report+=("$(printf '%6d of %6d  %s' "$c" "$n" "$f")")
    fi
done
if [[ $verbose == 1 && ${#report[@]} -gt 0 ]]; then
    printf '%s\n' "${report[@]}" | sort -rn
fi
awk -v c="$changed" -v t="$total" -v f="$touched" -v k="${#files[@]}" -v s="$($cf --version | head -1)" \
    'BEGIN { printf "%d of %d lines (%.1f%%) would change, in %d of %d files (%s)\n", c, t, t ? 100 * c / t : 0, f, k, s }'
