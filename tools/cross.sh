#!/usr/bin/env bash
# Cross builds of the portable scalar library (simd none, no threads, no
# tools, no tests) and the self-check (tests/selfcheck.c) on them, against
# the same self-check built here for x86-64 with simd none. Installs missing
# packages with apt-get (Debian).
#
#   m7          Cortex-M7 with the single-precision FPU (tools/cross/cortex-m7.ini,
#               gcc-arm-none-eabi, newlib): the library, warning-free
#               (werror); a table of the code size of every stage from
#               arm-none-eabi-size on the stage's objects, at the release
#               build's -O3 and at -Os, with the call sites of software
#               double precision (the FPU computes single only); then the
#               self-check linked with newlib for qemu's mps2-an500 board
#               (a Cortex-M7) and run there (qemu-system-arm, semihosting)
#   aarch64     aarch64 Linux (tools/cross/aarch64-linux.ini, gcc-aarch64-linux-gnu,
#               static): the self-check under qemu-aarch64 (qemu-user)
#   tolerances  the self-check on x86-64 with a stand-in C library that
#               moves one result in four of every transcendental function by
#               an ulp (tests/selfcheck_ulp.c), 24 seeds: the changes of the
#               figures against their tolerances; and once with glibc's FMA
#               code paths off, so that the reference does not depend on the
#               CPU it runs on
#
#   tools/cross.sh [m7] [aarch64] [tolerances] [--objects] [--double] [--wipe]
#     no step named: all three; --objects: sizes per object file too;
#     --double: the functions calling software double precision; --wipe:
#     configure the build directories (build-cross/*) afresh.
# Comparisons: tools/selfcheck_compare.py (bitwise, or within the tolerance
# each figure states); outputs in build-cross/selfcheck-*.txt. Exits non-zero
# when a build fails or warns, a fused multiply-add shows up in the library's
# code, a self-check exits non-zero (on qemu too), or a target disagrees
# with x86-64 (every step runs; the status covers them all).
# GF_CI_CANARY=1 (the CI's own check, tools/ci_selftest.sh): one figure of
# the x86-64 reference is changed in its last bit before the comparisons
# (build-cross/selfcheck-x86-64-canary.txt), so that every comparison must
# fail and the script with it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

do_m7=0 do_a64=0 do_tol=0 objects=0 double=0 wipe=0
for a in "$@"; do
  case $a in
    m7) do_m7=1 ;;
    aarch64) do_a64=1 ;;
    tolerances) do_tol=1 ;;
    --objects) objects=1 ;;
    --double) double=1 ;;
    --wipe) wipe=1 ;;
    -h|--help) sed -n '2,36p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "cross.sh: unknown argument $a (m7, aarch64, tolerances, --objects, --double, --wipe)" >&2; exit 2 ;;
  esac
done
[ $do_m7 = 1 ] || [ $do_a64 = 1 ] || [ $do_tol = 1 ] || { do_m7=1; do_a64=1; do_tol=1; }

t0=$(date +%s.%N)
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# ---- packages -------------------------------------------------------------
need=()
command -v meson >/dev/null 2>&1 || need+=(meson)
command -v ninja >/dev/null 2>&1 || need+=(ninja-build)
command -v python3 >/dev/null 2>&1 || need+=(python3)
command -v cc >/dev/null 2>&1 || need+=(gcc libc6-dev)
if [ $do_m7 = 1 ]; then
  command -v arm-none-eabi-gcc >/dev/null 2>&1 || need+=(gcc-arm-none-eabi)
  [ -f /usr/lib/arm-none-eabi/newlib/libc.a ] || need+=(libnewlib-arm-none-eabi)
  command -v qemu-system-arm >/dev/null 2>&1 || need+=(qemu-system-arm)
fi
if [ $do_a64 = 1 ]; then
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
mkdir -p build-cross
status=0

# configure DIR [meson setup arguments]: a build directory, set up once
configure() {
  local dir=$1; shift
  [ $wipe = 0 ] || rm -rf "$dir"
  if [ ! -f "$dir/build.ninja" ]; then
    rm -rf "$dir"
    meson setup "$dir" "$@" >"$dir.setup.log" 2>&1 || { cat "$dir.setup.log" >&2; exit 1; }
  fi
}

# build DIR TARGET...: warnings are errors (werror); any warning left fails too
build() {
  local dir=$1; shift
  ninja -C "$dir" "$@" >"$dir.build.log" 2>&1 || { cat "$dir.build.log" >&2; exit 1; }
  if grep -q 'warning' "$dir.build.log"; then
    grep 'warning' "$dir.build.log" >&2
    echo "cross: warnings in $dir" >&2
    exit 1
  fi
}

# no_fused DIR OBJDUMP PATTERN: the library's code holds no fused multiply-add
# (the project builds with -ffp-contract=off; a fused operation rounds once
# and would change the bits)
no_fused() {
  local n
  "$2" -d "$1"/libgranflow.a.p/*.o >"$1.objdump.txt" || { echo "cross: $2 failed on $1's library" >&2; exit 1; }
  n=$(grep -cE "$3" "$1.objdump.txt" || true)
  if [ "$n" != 0 ]; then
    echo "cross: $n fused multiply-add instructions in $1's library" >&2
    exit 1
  fi
}

# compare NAME OUTPUT: against the x86-64 reference
compare() {
  python3 tools/selfcheck_compare.py "$ref" "$2" --names x86-64 "$1" ||
    { echo "cross: $1 disagrees with x86-64 ($2 against $ref)" >&2; status=1; }
}

# selfcheck NAME OUTPUT COMMAND...: runs a self-check (its status in rc);
# one exiting non-zero fails
selfcheck() {
  local name=$1 out=$2
  shift 2
  rc=0
  "$@" >"$out" || rc=$?
  if [ $rc != 0 ]; then
    echo "cross: the $name self-check exited with $rc ($*; output in $out)" >&2
    status=1
  fi
}

# the reference: the self-check for x86-64 with simd none, run here
t=$(date +%s.%N)
x86=build-cross/x86-64
configure $x86 "${common[@]}"
build $x86 granflow_selfcheck
ref=build-cross/selfcheck-x86-64.txt
$x86/granflow_selfcheck >$ref || { echo "cross: the x86-64 reference self-check exited with $? ($ref)" >&2; exit 1; }
if [ "${GF_CI_CANARY:-0}" = 1 ]; then
  # the first exact figure held as a double's bits, its last bit flipped
  awk '!done && $2 == "exact" && $3 ~ /^d:/ && length($3) == 18 {
         i = index("0123456789abcdef", substr($3, 18, 1))
         n = substr($3, 1, 17) substr("1032547698badcfe", i, 1)
         printf "cross: GF_CI_CANARY=1: reference %s changed from %s to %s\n", $1, $3, n > "/dev/stderr"
         $3 = n; done = 1 }
       { print }' $ref >build-cross/selfcheck-x86-64-canary.txt
  ref=build-cross/selfcheck-x86-64-canary.txt
fi
echo "cross: x86-64 reference in $(since "$t") s" >&2

# ---- Cortex-M7 --------------------------------------------------------------
if [ $do_m7 = 1 ]; then
  t=$(date +%s.%N)
  m7=build-cross/cortex-m7
  m7s=build-cross/cortex-m7-Os
  # the flags of tools/cross/cortex-m7.ini, for the program linked by hand below
  m7cpu="-mcpu=cortex-m7 -mfpu=fpv5-sp-d16 -mfloat-abi=hard -mthumb"
  configure $m7 --cross-file tools/cross/cortex-m7.ini "${common[@]}"
  configure $m7s --cross-file tools/cross/cortex-m7.ini "${common[@]}" -Dbuildtype=minsize
  build $m7 libgranflow.a
  build $m7s libgranflow.a
  no_fused $m7 arm-none-eabi-objdump '\svf(n)?m(a|s)\.'
  # software double precision: calls to the run-time's double routines and to
  # the C library's double functions
  dsyms='^(__aeabi_(d[a-z]+|[il]2d|ul2d|ui2d|f2d|d2[a-z]+)|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log1p|log2|log10|pow|sqrt|cbrt|hypot|fmod|floor|ceil|round|lround|trunc|fmin|fmax|fabs|nextafter|ldexp|frexp|modf)$'
  {
    echo "stage text data bss text_Os dcalls"
    for o in $m7/libgranflow.a.p/*.o; do
      b=$(basename "$o")
      st=${b#src_}; st=${st%%_*}
      sz=$(arm-none-eabi-size "$o" | tail -1)
      read -r tx da bs _ <<<"$sz"
      txs=$(arm-none-eabi-size "$m7s/libgranflow.a.p/$b" | tail -1 | awk '{ print $1 }')
      dc=$(arm-none-eabi-readelf -rW "$o" | awk -v re="$dsyms" '$3 ~ /R_ARM_THM_(CALL|JUMP24)/ && $5 ~ re { n++ } END { print n + 0 }')
      echo "$st $tx $da $bs $txs $dc ${b%.o}"
    done
  } > build-cross/m7-sizes.txt
  echo "Cortex-M7 ($m7cpu), arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpfullversion), newlib"
  echo "code size of every stage in bytes (arm-none-eabi-size; text holds code and constants)"
  awk -v per="$objects" '
    NR == 1 { next }
    { if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 }
      for (k = 2; k <= 6; ++k) { s[$1, k] += $k; tot[k] += $k }
      if (per) obj[$1] = obj[$1] sprintf("    %-26s %8d %6d %6d %10d %8d\n", $7, $2, $3, $4, $5, $6) }
    END {
      printf "  %-28s %8s %6s %6s %10s %8s\n", "stage", "text", "data", "bss", "text -Os", "dcalls"
      for (i = 1; i <= n; ++i) {
        st = order[i]
        printf "  %-28s %8d %6d %6d %10d %8d\n", st, s[st, 2], s[st, 3], s[st, 4], s[st, 5], s[st, 6]
        if (per) printf "%s", obj[st]
      }
      printf "  %-28s %8d %6d %6d %10d %8d\n", "total", tot[2], tot[3], tot[4], tot[5], tot[6]
    }' build-cross/m7-sizes.txt
  echo "  (text: buildtype release, -O3; text -Os: buildtype minsize; dcalls: call sites of software"
  echo "   double precision, the run-time's __aeabi_d* routines and the C library's double functions)"
  # the smallest profile (tools/profiles.sh): particles only, frictionless,
  # non-rotating, monodisperse, open box, no noise
  m7min=build-cross/cortex-m7-smallest
  configure $m7min --cross-file tools/cross/cortex-m7.ini "${common[@]}" -Dfields=false -Dhydro=false -Dfit=false \
    -Dmix=false -Dnoise=false -Dfriction=false -Dlid=false -Drotation=false -Dpolydisperse=false
  build $m7min libgranflow.a
  echo "  smallest profile (particles only; no friction, rotation, polydispersity, lid, noise), -O3:"
  for o in $m7min/libgranflow.a.p/*.o; do
    b=$(basename "$o"); st=${b#src_}; st=${st%%_*}
    echo "$st $(arm-none-eabi-size "$o" | tail -1 | awk '{ print $1 }')"
  done | awk '{ t[$1] += $2; tot += $2 } END { printf "    core %d, particles %d, total %d text bytes\n", t["core"], t["dem"], tot }'
  if [ $double = 1 ]; then
    echo "functions calling software double precision (call sites, routines):"
    for o in $m7/libgranflow.a.p/*.o; do
      arm-none-eabi-objdump -dr "$o" | awk -v re="$dsyms" -v obj="$(basename "$o" .o)" '
        /^[0-9a-f]+ <[^>]+>:$/ { f = substr($2, 2, length($2) - 3) }
        $2 ~ /R_ARM_THM_(CALL|JUMP24)/ && $3 ~ re { c[f]++; if (index(r[f], " " $3 " ") == 0) r[f] = r[f] " " $3 " " }
        END { for (f in c) { gsub(/  +/, " ", r[f]); printf "  %-22s %-26s %4d %s\n", obj, f, c[f], r[f] } }' | sort
    done
  fi
  # the self-check as a bare-metal program: linked with newlib (libc, libm,
  # rdimon: system calls by semihosting), so every symbol the library needs
  # resolves on the target, and run on qemu's Cortex-M7 board
  elf=build-cross/selfcheck-cortex-m7.elf
  crt0=$(arm-none-eabi-gcc $m7cpu -print-file-name=rdimon-crt0.o)
  arm-none-eabi-gcc $m7cpu -std=c11 -O2 -ffp-contract=off -Wall -Wextra -Werror -Iinclude -I$m7/include \
    tests/selfcheck.c tools/cross/mps2-an500-start.c $m7/libgranflow.a -lm --specs=rdimon.specs \
    -nostartfiles "$crt0" -T tools/cross/mps2-an500.ld -Wl,--gc-sections -o $elf \
    >build-cross/cortex-m7.link.log 2>&1 || { cat build-cross/cortex-m7.link.log >&2; exit 1; }
  if [ -s build-cross/cortex-m7.link.log ]; then cat build-cross/cortex-m7.link.log >&2; exit 1; fi
  arm-none-eabi-size $elf | awk 'NR == 2 {
    printf "  self-check program with newlib (printf, libm): text %d, data %d, bss %d (its static buffers)\n", $1, $2, $3 }'
  echo "cross: Cortex-M7 built in $(since "$t") s" >&2
  ta=$(date +%s.%N)
  selfcheck Cortex-M7 build-cross/selfcheck-cortex-m7.txt timeout 900 qemu-system-arm -M mps2-an500 -nographic \
    -monitor none -serial none -semihosting-config enable=on,target=native -kernel $elf
  echo "cross: the Cortex-M7 self-check ran $(since "$ta") s on qemu-system-arm mps2-an500 (exit $rc)" >&2
  compare cortex-m7 build-cross/selfcheck-cortex-m7.txt
fi

# ---- aarch64 ------------------------------------------------------------------
if [ $do_a64 = 1 ]; then
  t=$(date +%s.%N)
  a64=build-cross/aarch64
  configure $a64 --cross-file tools/cross/aarch64-linux.ini "${common[@]}"
  build $a64 granflow_selfcheck
  no_fused $a64 aarch64-linux-gnu-objdump '\s(fmadd|fmsub|fnmadd|fnmsub|fmla|fmls)\s'
  ta=$(date +%s.%N)
  selfcheck aarch64 build-cross/selfcheck-aarch64.txt qemu-aarch64 $a64/granflow_selfcheck
  echo "cross: the aarch64 self-check ran $(since "$ta") s under qemu-aarch64 (exit $rc)" >&2
  compare aarch64 build-cross/selfcheck-aarch64.txt
  echo "cross: aarch64 in $(since "$t") s" >&2
fi

# ---- tolerances -----------------------------------------------------------------
if [ $do_tol = 1 ]; then
  t=$(date +%s.%N)
  cc -std=c11 -O2 -Wall -Wextra -Werror -shared -fPIC tests/selfcheck_ulp.c -o build-cross/selfcheck_ulp.so -ldl
  runs=()
  for seed in $(seq 1 24); do
    selfcheck "stand-in C library (seed $seed)" build-cross/selfcheck-ulp-$seed.txt \
      env GF_ULP_SEED=$seed LD_PRELOAD="$top/build-cross/selfcheck_ulp.so" $x86/granflow_selfcheck
    runs+=(build-cross/selfcheck-ulp-$seed.txt)
  done
  echo "stand-in C library (an ulp on one result in four of every transcendental function):"
  python3 tools/selfcheck_compare.py --spread "$ref" "${runs[@]}" ||
    { echo "cross: a stand-in C library's run breaks a tolerance (build-cross/selfcheck-ulp-*.txt against $ref)" >&2; status=1; }
  selfcheck "x86-64 libm without FMA" build-cross/selfcheck-x86-64-nofma.txt \
    env GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F $x86/granflow_selfcheck
  compare x86-64-libm-without-FMA build-cross/selfcheck-x86-64-nofma.txt
  echo "cross: tolerances in $(since "$t") s" >&2
fi

if [ $status != 0 ]; then
  echo "cross: FAILED (the messages above say which step) in $(since "$t0") s" >&2
  exit 1
fi
echo "cross: done in $(since "$t0") s" >&2
