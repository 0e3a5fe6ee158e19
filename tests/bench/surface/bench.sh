#!/usr/bin/env bash
# bench.sh BUILD_DIR WORK_DIR: time of pulmo-surface on the synthetic patients at thesis
# and demo resolution (the first of the three meshing stages; target for all three
# together: under one minute on 2 cores). Prints a Markdown section, writes bench.json.
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
mkdir -p "$work"
top=$(cd "$(dirname "$0")/../../.." && pwd)
bin="$build/bin/pulmo-surface"
[ -x "$bin" ] || { echo "bench surface: $bin not built" >&2; exit 1; }
echo "## pulmo-surface"
echo
echo "| case | preset | triangles | min quality | wall time [s] |"
echo "|---|---|---|---|---|"
rows="$work/rows.jsonl"; rm -f "$rows"
for patient in patient-a patient-b; do
  case_dir="$top/data/cases/$patient"
  [ -f "$case_dir/artery-open.stl" ] || continue
  # The valve plane: the ring plane of the patient's landmarks, mm -> m.
  plane=$(/usr/bin/python3 -c "
import json; r=json.load(open('$case_dir/landmarks.json'))['ring_plane']
print(','.join(str(x*1e-3) for x in r['point']), ','.join(str(x) for x in r['normal']))")
  point=${plane% *}; normal=${plane#* }
  for preset in thesis demo; do
    out="$work/$patient-$preset.vtp"
    start=$(date +%s.%N)
    "$bin" -i "$case_dir/artery-open.stl" --length-unit mm -o "$out" --quiet \
      --set remesh/preset=$preset --set remesh/valve_point="$point" --set remesh/valve_normal="$normal"
    end=$(date +%s.%N)
    t=$(echo "$end - $start" | bc -l)
    stats=$(/usr/bin/python3 -c "
import json; q=json.load(open('${out%.vtp}.quality.json'))['quality']
print(q['triangles'], round(q['quality']['min'],3))")
    printf "| %s | %s | %s | %s | %.2f |\n" "$patient" "$preset" "${stats% *}" "${stats#* }" "$t"
    /usr/bin/python3 "$top/tests/bench/bench_json.py" append "$rows" "case=$patient" "preset=$preset" \
      "triangles=${stats% *}" "wall_s=$(printf '%.3f' "$t")"
  done
done
echo
/usr/bin/python3 "$top/tests/bench/bench_json.py" list "$rows" "$work/bench.json"
