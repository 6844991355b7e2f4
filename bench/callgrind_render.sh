#!/usr/bin/env bash
# callgrind_render.sh BENCH [BENCHMARK...]: instructions inside lensmap::render::Render for one
# iteration of each named render_bench benchmark (default: the lattice ball's glass and its
# mirror twin, and the 1.3M-triangle sphere), one line "name Ir" each.
set -uo pipefail
bench=$1; shift
names=("$@")
[[ ${#names[@]} -eq 0 ]] && names=(lattice_ball_327k/320x240/glass/threads:1/manual_time
  lattice_ball_327k/320x240/mirror/threads:1/manual_time
  sphere_1.3M_triangles/320x240_spp1/threads:1/real_time)
for n in "${names[@]}"; do
  valgrind --tool=callgrind --callgrind-out-file=/tmp/cgr.$$.out \
    --toggle-collect='lensmap::render::Render(*' "$bench" --benchmark_filter="^$n\$" \
    --benchmark_min_time=0.000001 > /dev/null 2> /tmp/cgr.$$.err
  echo "$n $(grep -E '^summary:|^totals:' /tmp/cgr.$$.out | head -1 | awk '{print $2}')"
done
rm -f /tmp/cgr.$$.out /tmp/cgr.$$.err
