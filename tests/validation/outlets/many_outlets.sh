#!/usr/bin/env bash
# Resistance outlets on a tree of 64 outlets (issue 21, "stable for dozens of outlets"):
# pulmo-synth's tree preset at 6 generations (1.5 mm terminal outlets), meshed by the stage
# graph at demo resolution (no option set, reused when up to date), Murray resistances of
# R_AR,PUL at p_d = 0 under a steady 300 Pa inlet, 30 steps of 20 ms from rest; then pressure
# outlets replaying that run's outlet pressures (outlet_runs.sh): the GMRES iterations per
# step of both, at most about 1.3 x. Writes WORK/iterations.json.
# Usage: many_outlets.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/../../.." && pwd)
work="$build/tests/outlets-validation/tree64"
case_dir="$work/case" inputs="$work/runs/case/demo"
mkdir -p "$work"
[ -x "$build/bin/pulmo-synth" ] || { echo "many_outlets: no pulmo-synth in $build/bin (skipped)"; exit 77; }
if [ ! -f "$case_dir/artery-open.stl" ]; then
  "$build/bin/pulmo-synth" artery --preset tree --set artery/generations=6 -q -o "$case_dir"
  rm -f "$case_dir"/landmarks.json* "$case_dir"/*.provenance.json "$case_dir"/*.used.prm "$case_dir"/artery-open.vtp
fi
echo "many_outlets: meshing (make -f pipeline/stages.mk tet2hex, $(date +%H:%M:%S))"
MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$build" CASE="$case_dir" RES=demo \
  RUNS="$work/runs" tet2hex > "$work/mesh.log" 2>&1 || { echo "many_outlets: meshing failed (see $work/mesh.log)"; exit 1; }
tag=many_outlets OUTLET_RUN_END=${OUTLET_RUN_END:-0.6}
. "$src/tests/validation/outlets/outlet_runs.sh"
murray_outlets
echo "many_outlets: resistance outlets ($(date +%H:%M:%S))"
run resistance 300 --set "boundary conditions/resistance=$resistance"
echo "many_outlets: pressure outlets replaying them ($(date +%H:%M:%S))"
replay_iterations resistance "$resistance" 300
python3 - "$work/iterations.json" <<'PY'
import json, sys
its = json.load(open(sys.argv[1]))
ratio = its["krylov_its_mean"]["resistance"] / its["krylov_its_mean"]["matched"]
print("many_outlets: %d outlets, %d hexahedra: iterations ratio %.2f (at most about 1.3): %s" % (
    its["outlets"], its["cells"], ratio, "PASS" if ratio <= 1.35 else "FAIL"))
sys.exit(0 if ratio <= 1.35 and not any(its["unconverged_steps"].values()) else 1)
PY
