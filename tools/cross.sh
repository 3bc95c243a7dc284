#!/usr/bin/env bash
# Cross builds of the portable scalar library (simd none, no threads, no
# tools, no tests), installing missing packages with apt-get (Debian):
#
#   m7       Cortex-M7 with the single-precision FPU (cross/cortex-m7.ini,
#            gcc-arm-none-eabi and newlib): the library only, warning-free
#            (werror), then a table of the code size of every stage from
#            arm-none-eabi-size on the stage's objects, at the project's
#            release optimisation (-O3) and at -Os, with the calls into
#            software double precision (the M7's FPU has single only)
#   aarch64  aarch64 Linux (cross/aarch64-linux.ini, gcc-aarch64-linux-gnu,
#            static): tests/selfcheck.c run under qemu-aarch64 and compared
#            with the same program built here for x86-64 with simd none
#            (tools/selfcheck_compare.py: bitwise, or within the tolerance
#            each figure states); also with the C library's FMA code paths
#            switched off on x86-64, so that the reference does not depend
#            on the CPU
#
#   tools/cross.sh [m7] [aarch64] [--objects] [--double] [--wipe]
#     no stage: both; --objects: sizes per object file too; --double: the
#     functions calling software double precision; --wipe: configure the
#     build directories (build-cross/*) afresh.
# Exits non-zero when a build fails, a fused multiply-add shows up in the
# library's code, or the targets disagree.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

do_m7=0 do_a64=0 objects=0 double=0 wipe=0
for a in "$@"; do
  case $a in
    m7) do_m7=1 ;;
    aarch64) do_a64=1 ;;
    --objects) objects=1 ;;
    --double) double=1 ;;
    --wipe) wipe=1 ;;
    -h|--help) sed -n '2,27p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "cross.sh: unknown argument $a (m7, aarch64, --objects, --double, --wipe)" >&2; exit 2 ;;
  esac
done
[ $do_m7 = 1 ] || [ $do_a64 = 1 ] || { do_m7=1; do_a64=1; }

t0=$(date +%s.%N)
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# ---- packages -------------------------------------------------------------
need=()
command -v meson >/dev/null 2>&1 || need+=(meson)
command -v ninja >/dev/null 2>&1 || need+=(ninja-build)
command -v python3 >/dev/null 2>&1 || need+=(python3)
if [ $do_m7 = 1 ]; then
  command -v arm-none-eabi-gcc >/dev/null 2>&1 || need+=(gcc-arm-none-eabi)
  [ -f /usr/lib/arm-none-eabi/newlib/libc.a ] || need+=(libnewlib-arm-none-eabi)
fi
if [ $do_a64 = 1 ]; then
  command -v cc >/dev/null 2>&1 || need+=(gcc libc6-dev)
  command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || need+=(gcc-aarch64-linux-gnu)
  [ -f /usr/aarch64-linux-gnu/lib/libc.a ] || need+=(libc6-dev-arm64-cross)
  command -v qemu-aarch64 >/dev/null 2>&1 || need+=(qemu-user)
fi
if [ ${#need[@]} -gt 0 ]; then
  echo "cross: installing ${need[*]} with apt-get" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  echo "cross: packages in $(since "$t0") s" >&2
fi

common=(-Dtools=false -Dtests=disabled -Dthreads=disabled -Dsimd=none)

# configure DIR [meson setup arguments]: a build directory, set up once
configure() {
  local dir=$1; shift
  [ $wipe = 0 ] || rm -rf "$dir"
  if [ ! -f "$dir/build.ninja" ]; then
    meson setup "$dir" "$@" >"$dir.setup.log" 2>&1 || { cat "$dir.setup.log" >&2; exit 1; }
  fi
}

# build DIR TARGET...: warnings are errors (werror), so a clean build is warning-free
build() {
  local dir=$1; shift
  ninja -C "$dir" "$@" >"$dir.build.log" 2>&1 || { cat "$dir.build.log" >&2; exit 1; }
  if grep -q 'warning:' "$dir.build.log"; then
    grep 'warning:' "$dir.build.log" >&2
    echo "cross: warnings in $dir" >&2
    exit 1
  fi
}

# no_fused DIR OBJDUMP PATTERN: the library's code holds no fused multiply-add
# (the project builds with -ffp-contract=off; a fused operation rounds once
# and would change the bits)
no_fused() {
  local n
  n=$("$2" -d "$1"/libgranflow.a.p/*.o | grep -cE "$3" || true)
  if [ "$n" != 0 ]; then
    echo "cross: $n fused multiply-add instructions in $1's library" >&2
    exit 1
  fi
}

mkdir -p build-cross
status=0

# ---- Cortex-M7 --------------------------------------------------------------
if [ $do_m7 = 1 ]; then
  t=$(date +%s.%N)
  m7=build-cross/cortex-m7
  m7s=build-cross/cortex-m7-Os
  configure $m7 --cross-file cross/cortex-m7.ini "${common[@]}"
  configure $m7s --cross-file cross/cortex-m7.ini "${common[@]}" -Dbuildtype=minsize
  build $m7 libgranflow.a
  build $m7s libgranflow.a
  no_fused $m7 arm-none-eabi-objdump '\svf(n)?m(a|s)\.'
  # software double precision: calls to the run-time's double routines and to
  # the C library's double functions (the M7's FPU computes single only)
  dsyms='^(__aeabi_(d[a-z]+|[il]2d|ul2d|ui2d|f2d|d2[a-z]+)|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log1p|log2|log10|pow|sqrt|cbrt|hypot|fmod|floor|ceil|round|lround|trunc|fmin|fmax|fabs|nextafter|ldexp|frexp|modf)$'
  {
    echo "stage text data bss text_Os dcalls"
    for o in $m7/libgranflow.a.p/*.o; do
      b=$(basename "$o")
      st=${b#src_}; st=${st%%_*}
      read -r tx da bs _ < <(arm-none-eabi-size "$o" | tail -1)
      txs=$(arm-none-eabi-size "$m7s/libgranflow.a.p/$b" | tail -1 | awk '{ print $1 }')
      dc=$(arm-none-eabi-readelf -rW "$o" | awk -v re="$dsyms" '$3 ~ /R_ARM_THM_(CALL|JUMP24)/ && $5 ~ re { n++ } END { print n + 0 }')
      echo "$st $tx $da $bs $txs $dc ${b%.o}"
    done
  } > build-cross/m7-sizes.txt
  echo "Cortex-M7 (-mcpu=cortex-m7 -mfpu=fpv5-sp-d16 -mfloat-abi=hard -mthumb), $(arm-none-eabi-gcc -dumpfullversion), newlib"
  echo "code size of every stage in bytes (arm-none-eabi-size: text holds code and constants)"
  awk -v per="$objects" '
    NR == 1 { next }
    { if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 }
      for (k = 2; k <= 6; ++k) { s[$1, k] += $k; tot[k] += $k }
      if (per) obj[$1] = obj[$1] sprintf("  %-8s %8d %6d %6d %10d %8d\n", "", $2, $3, $4, $5, $6) sprintf("  %-8s   %s\n", "", $7) }
    END {
      printf "  %-8s %8s %6s %6s %10s %8s\n", "stage", "text", "data", "bss", "text -Os", "dcalls"
      for (i = 1; i <= n; ++i) {
        st = order[i]
        printf "  %-8s %8d %6d %6d %10d %8d\n", st, s[st, 2], s[st, 3], s[st, 4], s[st, 5], s[st, 6]
        if (per) printf "%s", obj[st]
      }
      printf "  %-8s %8d %6d %6d %10d %8d\n", "total", tot[2], tot[3], tot[4], tot[5], tot[6]
    }' build-cross/m7-sizes.txt
  echo "  (text at the release build's -O3, text -Os at buildtype=minsize; dcalls: call sites of"
  echo "   software double-precision routines, __aeabi_d* and the C library's double functions)"
  if [ $double = 1 ]; then
    echo "functions calling software double precision (calls, routines):"
    for o in $m7/libgranflow.a.p/*.o; do
      arm-none-eabi-objdump -dr "$o" | awk -v re="$dsyms" -v obj="$(basename "$o" .o)" '
        /^[0-9a-f]+ <[^>]+>:$/ { f = substr($2, 2, length($2) - 3) }
        $2 ~ /R_ARM_THM_(CALL|JUMP24)/ && $3 ~ re { c[f]++; if (index(r[f], " " $3 " ") == 0) r[f] = r[f] " " $3 " " }
        END { for (f in c) { gsub(/  +/, " ", r[f]); printf "  %-28s %-32s %4d %s\n", obj, f, c[f], r[f] } }' | sort
    done
  fi
  echo "cross: Cortex-M7 in $(since "$t") s" >&2
fi

# ---- aarch64 against x86-64 ---------------------------------------------------
if [ $do_a64 = 1 ]; then
  t=$(date +%s.%N)
  a64=build-cross/aarch64
  x86=build-cross/x86-64
  configure $a64 --cross-file cross/aarch64-linux.ini "${common[@]}"
  configure $x86 "${common[@]}"
  build $a64 granflow_selfcheck
  build $x86 granflow_selfcheck
  no_fused $a64 aarch64-linux-gnu-objdump '\s(fmadd|fmsub|fnmadd|fnmsub|fmla|fmls)\s'
  $x86/granflow_selfcheck > build-cross/selfcheck-x86-64.txt
  GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F $x86/granflow_selfcheck > build-cross/selfcheck-x86-64-nofma.txt
  ta=$(date +%s.%N)
  qemu-aarch64 $a64/granflow_selfcheck > build-cross/selfcheck-aarch64.txt
  echo "cross: the aarch64 self-check ran $(since "$ta") s under qemu-aarch64" >&2
  python3 tools/selfcheck_compare.py build-cross/selfcheck-x86-64.txt build-cross/selfcheck-aarch64.txt \
    --names x86-64 aarch64 || status=1
  python3 tools/selfcheck_compare.py build-cross/selfcheck-x86-64.txt build-cross/selfcheck-x86-64-nofma.txt \
    --names x86-64 x86-64-libm-without-FMA >/dev/null || {
    echo "cross: the x86-64 self-check depends on the C library's FMA code paths:" >&2
    python3 tools/selfcheck_compare.py build-cross/selfcheck-x86-64.txt build-cross/selfcheck-x86-64-nofma.txt \
      --names x86-64 x86-64-libm-without-FMA >&2 || true
    status=1
  }
  echo "cross: aarch64 against x86-64 in $(since "$t") s (outputs in build-cross/selfcheck-*.txt)" >&2
fi

echo "cross: done in $(since "$t0") s" >&2
exit $status
