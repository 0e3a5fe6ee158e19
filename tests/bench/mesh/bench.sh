#!/usr/bin/env bash
# Meshing benchmark: wall time of pulmo-surface, pulmo-tetmesh and pulmo-tet2hex
# on the synthetic patients with the thesis and demo sizing presets, and the numbers of
# thesis Table 3.1 with the cell size by distance from the valve (sizing_profile.py).
#   bench.sh BUILD_DIR WORK_DIR   -> Markdown on stdout, WORK_DIR/bench.json
# Without pulmo-surface or the synthetic patients it times tetmesh + tet2hex on the
# SimVascular bifurcation of shared/data (already capped, about 10x a thesis mesh).
set -euo pipefail
build=$(cd "$1" && pwd)
mkdir -p "$2"
work=$(cd "$2" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../../.." && pwd)
bin=$build/bin
py=/usr/bin/python3
now() { date +%s.%N; }
run_timed() {  # run_timed VAR COMMAND...: wall seconds into VAR; the log in $work/last.log
  local var=$1 t0; shift
  t0=$(now)
  "$@" > "$work/last.log" 2>&1 || { echo "bench: failed: $*" >&2; tail -3 "$work/last.log" >&2; exit 1; }
  printf -v "$var" '%.3f' "$(echo "$(now) - $t0" | bc -l)"
}
scaled() { $py -c "import sys; print(float(sys.argv[1]) * float(sys.argv[2]))" "$1" "$2"; }
json_of() { $py -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

printf '## Meshing (pulmo-surface, pulmo-tetmesh, pulmo-tet2hex)\n\n'
printf 'Target: the three stages under 60 s together on 2 cores (thesis-size patient).\n\n'
rows=$work/runs.jsonl; rm -f "$rows"
record() { $py "$here/../bench_json.py" append "$rows" "$@"; }
if [ -x "$bin/pulmo-surface" ] && [ -f "$top/data/cases/patient-a/artery-open.stl" ]; then
  printf '| patient | preset | surface [s] | tetmesh [s] | tet2hex [s] | total [s] | tetrahedra | active cells | dofs Q1-Q1 | diameter min / mean / max [mm] | min scaled Jacobian | volume [mL] |\n'
  printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
  profiles=""
  for patient in patient-a patient-b; do
    case_dir=$top/data/cases/$patient
    [ -f "$case_dir/artery-open.stl" ] || continue
    valve_point=$($py -c "import json; l=json.load(open('$case_dir/landmarks.json')); print(','.join(repr(x*1e-3) for x in l['ring_plane']['point']))")
    valve_normal=$($py -c "import json; l=json.load(open('$case_dir/landmarks.json')); print(','.join(repr(x) for x in l['ring_plane']['normal']))")
    for preset in thesis demo; do
      w=$work/$patient-$preset
      mkdir -p "$w"
      run_timed ts "$bin/pulmo-surface" -i "$case_dir/artery-open.stl" --length-unit mm -o "$w/surface.vtp" \
        --set remesh/preset=$preset --set "remesh/valve_point=$valve_point" --set "remesh/valve_normal=$valve_normal"
      run_timed tt "$bin/pulmo-tetmesh" -i "$w/surface.vtp" -o "$w/tet.vtu"
      run_timed th "$bin/pulmo-tet2hex" -i "$w/tet.vtu" -o "$w/hex.vtu" --msh "$w/hex.msh" \
        --set output/cell_diameter_array=true
      r=$w/hex.vtu.report.json
      total=$(echo "$ts + $tt + $th" | bc -l)
      tets=$(json_of "$w/tet.vtu.report.json" tetrahedra)
      cells=$(json_of "$r" active_cells); dofs=$(json_of "$r" dofs_q1_q1)
      dmin=$(json_of "$r" cell_diameter_min_m); dmean=$(json_of "$r" cell_diameter_mean_m)
      dmax=$(json_of "$r" cell_diameter_max_m); sj=$(json_of "$r" min_scaled_jacobian)
      vol=$(json_of "$r" volume_m3)
      printf '| %s | %s | %.2f | %.2f | %.2f | %.2f | %s | %s | %s | %.2f / %.2f / %.2f | %.3f | %.1f |\n' \
        "$patient" "$preset" "$ts" "$tt" "$th" "$total" "$tets" "$cells" "$dofs" \
        "$(scaled "$dmin" 1e3)" "$(scaled "$dmean" 1e3)" "$(scaled "$dmax" 1e3)" "$sj" "$(scaled "$vol" 1e6)"
      profile=""
      if [ -x "$top/pipeline/pvpython" ] && [ -d "$top/.deps/paraview-python" ]; then
        profile=$("$top/pipeline/pvpython" "$here/sizing_profile.py" "$w/hex.vtu" "$case_dir" 2>/dev/null || true)
        profiles+=$'\n'"### $patient, $preset preset"$'\n\n'"$(printf '%s\n' "$profile" | grep '^|')"$'\n'
      fi
      record "patient=$patient" "preset=$preset" surface_s=$ts tetmesh_s=$tt tet2hex_s=$th \
        "total_s=$(printf '%.3f' "$total")" tetrahedra=$tets active_cells=$cells dofs_q1_q1=$dofs \
        cell_diameter_min_m=$dmin cell_diameter_mean_m=$dmean cell_diameter_max_m=$dmax \
        min_scaled_jacobian=$sj volume_m3=$vol "profile=$(printf '%s\n' "$profile" | grep '^{' || echo null)"
    done
  done
  printf '\nThesis Table 3.1: patient 1 51752 cells, 235988 dofs, diameter 1.22 / 2.81 / 7.80 mm; patient 2 61036 cells, 276676 dofs, 1.22 / 2.92 / 6.98 mm.\n'
  printf '%s\n\n' "$profiles"
else
  surface=$top/../shared/data/sv-simple-bifurcation/bifurcation.vtp
  run_timed tt "$bin/pulmo-tetmesh" -i "$surface" --length-unit mm --set input/tag_array=ModelFaceID \
    --set "input/tag_map=2:1, 4:2, 1:3, 3:4" -o "$work/tet.vtu"
  run_timed th "$bin/pulmo-tet2hex" -i "$work/tet.vtu" -o "$work/hex.vtu" --msh "$work/hex.msh"
  cells=$(json_of "$work/hex.vtu.report.json" active_cells)
  printf 'pulmo-surface or the synthetic patients are missing: SimVascular bifurcation (shared/data) instead.\n\n'
  printf '| stage | wall time [s] |\n|---|---|\n| pulmo-tetmesh | %s |\n| pulmo-tet2hex (%s hexahedra, + .msh) | %s |\n\n' "$tt" "$cells" "$th"
  record case=sv-bifurcation tetmesh_s=$tt tet2hex_s=$th active_cells=$cells
fi
# A tree of 90+ outlets and 150,000+ triangles with no option set (issue 24's targets).
tree=()
if [ -x "$bin/pulmo-synth" ]; then
  $py "$here/tree_bench.py" "$build" "$work/tree"
  tree=("tree=@$work/tree/tree.json")
fi
$py "$here/../bench_json.py" list "$rows" "$work/runs.json"
$py "$here/../bench_json.py" object "$work/bench.json" "runs=@$work/runs.json" "${tree[@]}"
