#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks (as root, or with sudo), then configures and
# builds lensmap in ./build (Release, Ninja). Safe to run again: a warm tree rebuilds only
# what changed. Warnings are errors (-DLENSMAP_WERROR=ON; CMAKE_ARGS=-DLENSMAP_WERROR=OFF
# undoes it). Environment: BUILD_DIR (default build), CMAKE_ARGS (extra configure flags).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(libopenimageio-dev openimageio-tools libopenexr-dev libopencolorio-dev libcgal-dev
  libeigen3-dev libglm-dev libcli11-dev libtbb-dev libembree-dev nlohmann-json3-dev
  libtinygltf-dev libdraco-dev libmeshoptimizer-dev
  libgtest-dev libbenchmark-dev cmake ninja-build pkg-config g++ python3 python3-jsonschema
  slurm-wlm munge)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

build=${BUILD_DIR:-build}
# shellcheck disable=SC2086
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLENSMAP_WERROR=ON ${CMAKE_ARGS:-} >&2
cmake --build "$build" >&2
