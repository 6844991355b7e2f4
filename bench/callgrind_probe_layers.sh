#!/usr/bin/env bash
# callgrind_probe_layers.sh BENCH OUT: instructions per near-field lookup (inside
# lensmap::scene::TraceProbe, one run of the 16384 rays of bench/probe_bench.cpp) on the floor and
# box probe with 1, 2 and 3 depth layers, random and coherent rays; one line "name Ir/lookup" each.
# BENCH is build/bench/probe_bench (the baseline's has no layered benchmarks: its
# BM_TraceProbe/random is the one-layer figure).
bench=$1; out=$2; : > "$out"
for name in ${NAMES:-BM_TraceProbe/random BM_TraceProbe/coherent BM_TraceLayers/random/1 \
    BM_TraceLayers/random/2 BM_TraceLayers/random/3 BM_TraceLayers/coherent/1 \
    BM_TraceLayers/coherent/3}; do
  valgrind --tool=callgrind --callgrind-out-file=/tmp/cgp.$$.out \
    --toggle-collect='lensmap::scene::TraceProbe(*' "$bench" --benchmark_filter="^$name\$" \
    --benchmark_min_time=${MIN_TIME:-0.02} > /tmp/cgp.$$.txt 2>/tmp/cgp.$$.err
  ir=$(grep -E "^summary:|^totals:" /tmp/cgp.$$.out | head -1 | awk '{print $2}')
  # The iterations the benchmark ran (its output's third column).
  iters=$(grep -E "^$name " /tmp/cgp.$$.txt | awk '{print $6}')
  echo "$name $ir $iters $(awk -v a="$ir" -v b="$iters" 'BEGIN { if (b > 0) printf "%.0f", a / b }')" >> "$out"
done
rm -f /tmp/cgp.$$.out /tmp/cgp.$$.err /tmp/cgp.$$.txt
