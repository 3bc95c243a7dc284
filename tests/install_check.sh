#!/usr/bin/env bash
# meson test install (issue 21): the build installed into a scratch DESTDIR
# holds what a program needs to use the library, and a program built against
# that tree with nothing but pkg-config compiles, links and runs.
#
#   install_check.sh MESON BUILD_DIR SCRATCH VERSION BINDIR EXAMPLE.c [EXE...]
#
# MESON the meson that configured BUILD_DIR; VERSION the project's version;
# BINDIR the absolute install directory of the executables (prefix/bindir);
# EXAMPLE.c the program to build (tools/examples/embed.c; chain.c beside it
# is built and run the same way); EXE... the
# executables that must be installed in BINDIR. The compiler is $GF_CC (the
# build's C compiler; default cc), the pkg-config $GF_PKG_CONFIG (default
# pkg-config).
#
# The install is staged: the .pc says prefix=/usr/local (say), the files are
# under SCRATCH/stage/usr/local, and PKG_CONFIG_SYSROOT_DIR=SCRATCH/stage
# puts the stage in front of every -I and -L, as for any staged install.
# PKG_CONFIG_LIBDIR holds the stage's pkgconfig directory alone, so nothing
# of the machine's own is found, and the compiler's dependency list and the
# linker's trace must show that the granflow headers and libgranflow.a it
# used are the stage's (a granflow installed on the machine, in
# /usr/local/include say, would otherwise hide a missing header).
set -uo pipefail

meson=${1:?usage: install_check.sh MESON BUILD_DIR SCRATCH VERSION BINDIR EXAMPLE.c [EXE...]}
build=${2:?} scratch=${3:?} version=${4:?} bindir=${5:?} example=${6:?}
shift 6
read -r -a cc <<<"${GF_CC:-cc}"
pkgconfig=${GF_PKG_CONFIG:-pkg-config}

fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }

rm -rf -- "$scratch" && mkdir -p -- "$scratch" || exit 1
scratch=$(cd -- "$scratch" && pwd)
stage=$scratch/stage

# 1. the install
echo "+ $meson install -C $build --destdir $stage --no-rebuild --quiet"
if ! "$meson" install -C "$build" --destdir "$stage" --no-rebuild --quiet >"$scratch/install.log" 2>&1; then
    cat "$scratch/install.log"
    echo "FAIL meson install"
    exit 1
fi
ok "meson install into $stage"
(cd -- "$stage" && find . -type f | sort) | sed 's|^\.|    |'

mapfile -t pcs < <(find "$stage" -name granflow.pc)
if [[ ${#pcs[@]} != 1 ]]; then
    echo "FAIL the stage holds ${#pcs[@]} granflow.pc files, not one"
    exit 1
fi
pcdir=$(dirname -- "${pcs[0]}")
ok "granflow.pc in ${pcdir#"$stage"}"
export PKG_CONFIG_LIBDIR=$pcdir PKG_CONFIG_PATH=$pcdir PKG_CONFIG_SYSROOT_DIR=$stage
echo "+ export PKG_CONFIG_LIBDIR=$pcdir PKG_CONFIG_PATH=$pcdir PKG_CONFIG_SYSROOT_DIR=$stage"
sed 's/^/    /' "${pcs[0]}"

# 2. the .pc itself
if "$pkgconfig" --validate granflow; then ok "pkg-config --validate granflow"; else bad "pkg-config --validate granflow"; fi
v=$("$pkgconfig" --modversion granflow)
if [[ $v == "$version" ]]; then ok "modversion $v"; else bad "modversion '$v', the project is $version"; fi
cflags=$("$pkgconfig" --cflags granflow) libs=$("$pkgconfig" --libs granflow) slibs=$("$pkgconfig" --static --libs granflow)
echo "    --cflags: $cflags"
echo "    --libs: $libs"
echo "    --static --libs: $slibs"
# the library is static: libm must come with it, in the plain link line too
for l in "$libs" "$slibs"; do
    if [[ " $l " == *" -lgranflow "* && " $l " == *" -lm "* ]]; then ok "links -lgranflow -lm: $l"
    else bad "the link line lacks -lgranflow or -lm: $l"; fi
done

# 3. what else is installed: the headers (config.h among them) and the tools
# (pkgconf puts the sysroot in front of a --variable too, pkg-config does not)
incdir=$("$pkgconfig" --variable=includedir granflow)
[[ $incdir == "$stage"/* ]] || incdir=$stage$incdir
for h in granflow.h config.h core.h scene.h calib.h; do
    if [[ -f $incdir/granflow/$h ]]; then ok "header ${incdir#"$stage"}/granflow/$h"; else bad "no header ${incdir#"$stage"}/granflow/$h"; fi
done
for e in "$@"; do
    if [[ -x $stage$bindir/$e ]]; then ok "executable $bindir/$e"; else bad "no executable $bindir/$e"; fi
done

# 4. the examples against the stage, strictly, with pkg-config's plain and
# --static lines: EXAMPLE.c and, beside it, chain.c (particles -> fields ->
# calibration -> model) when there is one; each prints "NAME: granflow
# VERSION ..." first and "NAME: ok" last
examples=("$example")
chain=$(dirname -- "$example")/chain.c
[[ -f $chain && $(realpath -- "$chain") != $(realpath -- "$example") ]] && examples+=("$chain")
for ex in "${examples[@]}"; do
    name=$(basename -- "$ex" .c)
    for mode in plain static; do
        exe=$scratch/$name-$mode dep=$scratch/$name-$mode.d
        if [[ $mode == static ]]; then l=$slibs; else l=$libs; fi
        read -r -a cf <<<"$cflags"
        read -r -a lf <<<"$l"
        cmd=("${cc[@]}" -std=c11 -pedantic -Wall -Wextra -Werror "$ex" "${cf[@]}" "${lf[@]}" -o "$exe")
        echo "+ ${cmd[*]}"
        if ! "${cmd[@]}" -MD -MF "$dep" -Wl,--trace >"$scratch/link-$name-$mode.log" 2>&1; then
            cat "$scratch/link-$name-$mode.log"
            bad "$name.c does not build ($mode)"
            continue
        fi
        ok "$name.c builds ($mode)"
        # the granflow headers the compiler read, and the archive the linker took
        mapfile -t hs < <(tr ' \\' '\n\n' <"$dep" | grep 'granflow/[a-z_]*\.h$')
        foreign=0
        for h in "${hs[@]}"; do
            [[ $(realpath -- "$h") == "$stage"/* ]] || { bad "header $h from outside the stage"; foreign=1; }
        done
        [[ ${#hs[@]} -gt 0 && $foreign == 0 ]] && ok "${#hs[@]} granflow headers, all from the stage"
        a=$(grep -m1 'libgranflow\.a' "$scratch/link-$name-$mode.log" | sed 's/^[^/]*//; s/[)(].*//')
        if [[ -n $a && $(realpath -- "$a") == "$stage"/* ]]; then ok "libgranflow.a from the stage"
        else bad "libgranflow.a not from the stage ('$a')"; fi
        out=$("$exe" 2>&1)
        rc=$?
        printf '%s\n' "$out" | sed 's/^/    /'
        if [[ $rc == 0 ]] && grep -qx "$name: ok" <<<"$out" && grep -q "^$name: granflow $version " <<<"$out"; then
            ok "$name runs ($mode)"
        else
            bad "$name ($mode) exits $rc or does not print '$name: ok' and granflow $version"
        fi
    done
done

if [[ $fail != 0 ]]; then echo "install: FAILED"; exit 1; fi
echo "install: every check passed"
