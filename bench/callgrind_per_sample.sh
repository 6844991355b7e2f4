#!/usr/bin/env bash
# callgrind_per_sample.sh BENCH OUT: instructions inside lensmap::render::Render for each
# per_sample benchmark (one iteration), one line "name Ir" each.
bench=$1; out=$2; : > "$out"
for k in ${KINDS:-env mirror paraxial exact thin none}; do
  valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$$.out --toggle-collect='lensmap::render::Render(*' \
    "$bench" --benchmark_filter="^per_sample/$k\$" --benchmark_min_time=0.000001 > /dev/null 2>/tmp/cg.$$.err
  ir=$(grep -E "^summary:|^totals:" /tmp/cg.$$.out | head -1 | awk '{print $2}')
  echo "$k $ir" >> "$out"
done
