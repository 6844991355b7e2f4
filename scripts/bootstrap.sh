#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks (scripts/install-packages.sh: as root, or with
# sudo), then configures and builds lensmap in ./build (Release, Ninja). Safe to run again: a
# warm tree rebuilds only what changed. Warnings are errors (-DLENSMAP_WERROR=ON;
# CMAKE_ARGS=-DLENSMAP_WERROR=OFF undoes it). Environment: BUILD_DIR (default build), CMAKE_ARGS
# (extra configure flags).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-packages.sh

build=${BUILD_DIR:-build}
# shellcheck disable=SC2086
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLENSMAP_WERROR=ON ${CMAKE_ARGS:-} >&2
cmake --build "$build" >&2
