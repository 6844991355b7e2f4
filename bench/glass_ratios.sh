#!/usr/bin/env bash
# glass_ratios.sh BENCH [BASELINE_BENCH] [ROUNDS]: issue 26's glass ratios from render_bench,
# each the lowest of ROUNDS runs (default 3), run alternately with BASELINE_BENCH when given
# (ABBA order): per_sample paraxial and exact against mirror (ns_per_sample of the same run), and
# glass_sphere_lens_nofresnel's cost_vs_mirror (thin, mirror, paraxial, exact: glass and its
# mirror twin rendered in the same iterations).
set -euo pipefail
new=$1; base=${2:-}; rounds=${3:-3}
filter='^(per_sample/(mirror|paraxial|exact)|glass_sphere_lens_nofresnel/(thin|mirror|paraxial|exact)/threads:1/manual_time)$'
tmp=$(mktemp -d)
run() {  # run BENCH OUT
  "$1" --benchmark_filter="$filter" --benchmark_format=json --benchmark_min_time=0.5 > "$2" 2>/dev/null
}
for ((r = 0; r < rounds; ++r)); do
  order=(new base); ((r % 2)) && order=(base new)
  for who in "${order[@]}"; do
    [[ $who == base && -z $base ]] && continue
    bin=$new; [[ $who == base ]] && bin=$base
    run "$bin" "$tmp/$who.$r.json"
  done
done
python3 - "$tmp" <<'PY'
import glob, json, os, sys
tmp = sys.argv[1]
for who in ("base", "new"):
    files = sorted(glob.glob(os.path.join(tmp, who + ".*.json")))
    if not files:
        continue
    ratios = {}
    for f in files:
        b = {x["name"]: x for x in json.load(open(f))["benchmarks"]}
        mirror = b["per_sample/mirror"]["ns_per_sample"]
        for m in ("paraxial", "exact"):
            ratios.setdefault("per_sample/%s vs mirror" % m, []).append(
                b["per_sample/" + m]["ns_per_sample"] / mirror)
        for m in ("thin", "mirror", "paraxial", "exact"):
            x = b["glass_sphere_lens_nofresnel/%s/threads:1/manual_time" % m]
            ratios.setdefault("lens_nofresnel/%s cost_vs_mirror" % m, []).append(x["cost_vs_mirror"])
    for k, v in ratios.items():
        print("%-6s %-40s lowest %.3f  median %.3f  (%d runs)" %
              (who, k, min(v), sorted(v)[len(v) // 2], len(v)))
PY
rm -rf "$tmp"
