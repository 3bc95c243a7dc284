#!/usr/bin/env bash
# Shared set-up of tools/run.sh and tools/test.sh: installs any missing build
# dependency with apt-get (Debian), then configures and builds build/ (or
# $GF_BUILD_DIR). Extra arguments go to `meson setup` (e.g. -Dsimd=none).
# Exits non-zero when an install, the configuration or the build fails.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
need=()
command -v meson >/dev/null 2>&1 || need+=(meson)
command -v ninja >/dev/null 2>&1 || need+=(ninja-build)
command -v pkg-config >/dev/null 2>&1 || need+=(pkg-config)
command -v cc >/dev/null 2>&1 || need+=(gcc libc6-dev)
pkg-config --exists check 2>/dev/null || need+=(check)
if [ ${#need[@]} -gt 0 ]; then
  echo "granflow: installing ${need[*]} with apt-get" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
fi
cd "$top"
dir=${GF_BUILD_DIR:-build}
# quiet when it works; the tool's whole output when it fails
quiet() {
  local out
  out=$("$@" 2>&1) || { printf '%s\n' "$out" >&2; echo "setup.sh: failed in $dir: $*" >&2; exit 1; }
}
if [ ! -f "$dir/build.ninja" ]; then
  quiet meson setup "$dir" "$@"
elif [ $# -gt 0 ]; then
  quiet meson configure "$dir" "$@"
fi
# the build with a progress line ([done/total] on stderr, one line
# rewritten when stderr is a terminal); the compiler's whole output only
# when it fails
todo=$(ninja -C "$dir" -n 2>/dev/null | grep -c '^\[' || true)
if [ "${todo:-0}" -gt 0 ]; then
  echo "granflow: building in $dir/ (one to three minutes from scratch on two cores)" >&2
  log=$(mktemp)
  t0=$(date +%s)
  set +e
  ninja -C "$dir" 2>&1 | tee "$log" | { last=""; while IFS= read -r l; do
      case $l in \[*/*\]*) p=${l%%]*}]; if [ -t 2 ]; then printf '\r  %s' "$p" >&2; else
          n=${p#[}; n=${n%%/*}; tot=${p#*/}; tot=${tot%]}
          # a line at every quarter of the build when stderr is a log
          if [ $((4 * n / tot)) != "$last" ]; then last=$((4 * n / tot)); echo "  $p" >&2; fi; fi ;; esac
    done; }
  rc=${PIPESTATUS[0]}
  set -e
  [ -t 2 ] && printf '\n' >&2
  if [ "$rc" != 0 ]; then cat "$log" >&2; rm -f "$log"; echo "setup.sh: the build failed in $dir" >&2; exit 1; fi
  rm -f "$log"
  echo "granflow: built in $(( $(date +%s) - t0 )) s" >&2
fi
