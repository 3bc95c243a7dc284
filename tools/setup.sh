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
quiet ninja -C "$dir"
