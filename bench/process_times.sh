#!/usr/bin/env bash
# Whole-process figures of the lensmap command (README's start-up rows): the median wall time of
# many runs (hyperfine -N, 3 warm-up runs) and the peak resident memory (GNU time), for
# `--version`, `trace` on one ray, the demo scene rendered to EXR, the README's quick start (the
# demo to EXR with a PNG preview), and a one-frame glass.json at 640x360 with the fit and probe
# caches warm and with --no-cache (its frame time and process CPU from `render --json`'s
# "times"). Usage: bench/process_times.sh [EXE] (default build/lensmap), from the repository's
# root; RUNS (default 30) runs of each, NAMES a subset of them (e.g. "demo demo_preview"). Needs
# hyperfine (Debian package) and /usr/bin/time.
set -euo pipefail
exe=${1:-build/lensmap}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ray='{"origin":[0,0,-1],"direction":[0,0,1]}'
echo "$ray" > "$tmp/ray.jsonl"
declare -A cmds=(
  [version]="$exe --version"
  [trace]="$exe trace --lens 1,-1,0.5,1.5 --rays $tmp/ray.jsonl"
  [demo]="$exe render data/scenes/demo.json -o $tmp/demo.exr --quiet"
  [demo_preview]="$exe render data/scenes/demo.json -o $tmp/demo.exr --preview $tmp/demo.png --quiet"
  [glass_warm]="$exe render data/scenes/glass.json -o $tmp/glass.exr --quiet"
  [glass_no_cache]="$exe render data/scenes/glass.json -o $tmp/glass.exr --quiet --no-cache"
)
for name in ${NAMES:-version trace demo demo_preview glass_warm glass_no_cache}; do
  c=${cmds[$name]}
  hyperfine -N -w 3 -r "${RUNS:-30}" --export-json "$tmp/$name.json" "$c" > /dev/null 2>&1
  median=$(python3 -c "import json,sys; print('%.1f' % (1000*json.load(open(sys.argv[1]))['results'][0]['median']))" "$tmp/$name.json")
  # shellcheck disable=SC2086
  peak=$(/usr/bin/time -f %M $c 2>&1 > /dev/null | tail -1)
  printf '%-16s median %8s ms  peak %6.1f MiB\n' "$name" "$median" "$(echo "$peak / 1024" | bc -l)"
done
for flag in "" --no-cache; do
  # shellcheck disable=SC2086
  "$exe" render data/scenes/glass.json -o "$tmp/g.exr" --json $flag | python3 -c '
import json, sys
j = json.load(sys.stdin); t = j["times"]
print("glass.json %-10s frame %.3f s, process CPU %.3f s: %.2fx the frame (CPU %.3f)" % (
    sys.argv[1] or "warm", j["seconds"], t["process_cpu"], t["process_cpu"] / j["cpu_seconds"],
    j["cpu_seconds"]))' "$flag"
done
