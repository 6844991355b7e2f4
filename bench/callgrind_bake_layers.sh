#!/usr/bin/env bash
# callgrind_bake_layers.sh LENSMAP SCENE OUT: instructions inside lensmap::nearfield::BakeProbe
# for `lensmap bake SCENE --face-size 64 --threads 1` with 1, 2, 3 and 4 depth layers
# (--near-field-layers), one line "layers Ir Ir/layer" each (LAYERS overrides the list; the
# baseline's lensmap has no --near-field-layers: give LAYERS=1 BASE=1 for it).
lensmap=$1; scene=$2; out=$3; : > "$out"
for l in ${LAYERS:-1 2 3 4}; do
  opt="--near-field-layers $l"; [ -n "$BASE" ] && opt=""
  valgrind --tool=callgrind --callgrind-out-file=/tmp/cgb.$$.out \
    --toggle-collect='lensmap::nearfield::BakeProbe(*' "$lensmap" bake "$scene" \
    -o /tmp/cgb.$$.dir --face-size 64 --threads 1 --no-cache $opt > /dev/null 2>/tmp/cgb.$$.err
  ir=$(grep -E "^summary:|^totals:" /tmp/cgb.$$.out | head -1 | awk '{print $2}')
  echo "$l $ir $(awk -v a="$ir" -v l="$l" 'BEGIN { printf "%.0f", a / l }')" >> "$out"
  rm -rf /tmp/cgb.$$.dir
done
rm -f /tmp/cgb.$$.out /tmp/cgb.$$.err
