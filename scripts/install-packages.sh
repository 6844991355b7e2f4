#!/usr/bin/env bash
# Installs the Debian 12 packages lensmap's build, tests and checks need (as root, or with sudo):
# only those missing, so a machine that has them all runs no apt at all. scripts/bootstrap.sh
# calls it first; .ci/run calls it before starting Slurm (slurm-wlm and munge are in the list).
set -euo pipefail

packages=(libopenimageio-dev openimageio-tools libopenexr-dev libpng-dev libopencolorio-dev libcgal-dev
  libeigen3-dev libglm-dev libcli11-dev libtbb-dev libembree-dev nlohmann-json3-dev
  libtinygltf-dev libdraco-dev libmeshoptimizer-dev
  libgtest-dev libbenchmark-dev cmake ninja-build pkg-config g++ python3 python3-jsonschema
  slurm-wlm munge
  clang-format clang-tidy)  # scripts/check-format.sh and scripts/tidy.sh (both version 14)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-packages: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
