#!/usr/bin/env bash
# paired_abba.sh BASE NEW [ROUNDS] [FILTER]: runs a paired render_bench benchmark (default the
# lattice ball against its mirror twin) alternately under two builds, A B B A for each round,
# and prints each run's cost_vs_mirror and mirror_ms, then the lowest of each build's runs.
# (On a shared machine the lowest of alternated runs is the figure that moves least.)
set -euo pipefail
base=$1; new=$2; rounds=${3:-3}
filter=${4:-'^lattice_ball_327k/320x240/threads:1/manual_time$'}
run() {
  "$1" --benchmark_filter="$filter" --benchmark_min_time=2 --benchmark_format=csv 2>/dev/null |
    python3 -c '
import csv, sys
rows = [r for r in csv.reader(sys.stdin)]
head = rows[0]
for r in rows[1:]:
  d = dict(zip(head, r))
  print(d.get("cost_vs_mirror", ""), d.get("mirror_ms", ""), d.get("real_time", ""))'
}
: > /tmp/paired_abba.$$
for ((i = 0; i < rounds; ++i)); do
  for who in base new new base; do
    exe=$base; [[ $who == new ]] && exe=$new
    line=$(run "$exe")
    echo "$who $line" | tee -a /tmp/paired_abba.$$
  done
done
for who in base new; do
  awk -v w=$who '$1 == w { if (min == "" || $2 < min) min = $2; if (mm == "" || $3 < mm) mm = $3 }
    END { printf "%s lowest cost_vs_mirror %s, lowest mirror_ms %s\n", w, min, mm }' /tmp/paired_abba.$$
done
rm -f /tmp/paired_abba.$$
