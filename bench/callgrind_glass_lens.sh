#!/usr/bin/env bash
# callgrind_glass_lens.sh BENCH OUT: instructions inside lensmap::render::Render for one
# iteration of each glass_sphere_lens_nofresnel benchmark (the glass and its mirror twin;
# mirror_material renders the mirror twice), one line "name Ir" each.
bench=$1; out=$2; : > "$out"
for k in ${KINDS:-mirror_material thin mirror paraxial exact}; do
  valgrind --tool=callgrind --callgrind-out-file=/tmp/cgl.$$.out --toggle-collect='lensmap::render::Render(*' \
    "$bench" --benchmark_filter="^glass_sphere_lens_nofresnel/$k/threads:1/manual_time\$" \
    --benchmark_min_time=0.000001 > /dev/null 2>/tmp/cgl.$$.err
  ir=$(grep -E "^summary:|^totals:" /tmp/cgl.$$.out | head -1 | awk '{print $2}')
  echo "$k $ir" >> "$out"
done
rm -f /tmp/cgl.$$.out /tmp/cgl.$$.err
