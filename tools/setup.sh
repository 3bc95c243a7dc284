#!/usr/bin/env bash
# Shared set-up of tools/run.sh and tools/test.sh: installs any missing build
# dependency with apt-get (Debian), then configures and builds build/.
# Extra arguments go to `meson setup` (e.g. -Dsimd=none).
set -eu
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
if [ ! -f build/build.ninja ]; then
  meson setup build "$@" >/dev/null
elif [ $# -gt 0 ]; then
  meson configure build "$@" >/dev/null
fi
ninja -C build >/dev/null
