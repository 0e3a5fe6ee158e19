#!/usr/bin/env bash
# The tree case's flow split (issue 21): pulmo-fsi on the tree's demo mesh
# (runs/tree/demo/hex.vtu, from `make patient CASE=data/cases/tree`) under a steady inlet
# pressure with Murray resistance outlets (pipeline/outlet_models.py: R_AR,PUL of the
# pulmo-thesis circulation split as A^(-3/2), p_d = 0 here), at 30 Pa (about 7 mL/s: the
# Poiseuille network's regime, the pass mark) and at 300 Pa (about 70 mL/s, physiological:
# the junctions' and sections' inertial losses, which no Poiseuille network holds, take
# about a tenth of the flow; the split is compared there), and with every outlet at the same
# pressure; tree_split.py compares each outlet's flow with the network of the 3D branches'
# Poiseuille resistances plus R_k and prints the splits. Also the GMRES iterations against
# pressure outlets that replay the resistance run's outlet pressures. A run folder whose
# summary.json exists and whose settings match (RUN.key) is reused.
# Usage: tree_split.sh BUILD_DIR   Exit 77 (skipped) without the tree's demo mesh.
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="$src/runs/tree/demo" work="$build/tests/outlets-validation/tree"
for f in "$inputs/hex.vtu" "$inputs/surface.quality.json"; do
  [ -f "$f" ] || { echo "tree_split: no $f (make patient CASE=data/cases/tree RES=demo first; skipped)"; exit 77; }
done
mkdir -p "$work"
tag=tree_split
. "$src/tests/validation/outlets/outlet_runs.sh"
murray_outlets
dp_resistance=300 dp_low=30 dp_equal=10  # [Pa]: about 70 and 7 mL/s through R_AR,PUL; equal pressures at about 19
run resistance "$dp_resistance" --set "boundary conditions/resistance=$resistance"
run resistance-low "$dp_low" --set "boundary conditions/resistance=$resistance"
run equal "$dp_equal"
# The iterations' reference: pressure outlets replaying the resistance run's outlet pressures.
replay_iterations resistance "$resistance" "$dp_resistance"
python3 "$src/tests/validation/outlets/tree_split.py" --truth "$src/data/cases/tree/truth.json" \
  --quality "$inputs/surface.quality.json" --viscosity 3.5e-3 --resistance-run "$work/resistance-low" \
  --physiological-run "$work/resistance" --resistance-prm "$resistance" --equal-run "$work/equal" \
  --out "$work/tree-split.json" || status=1
python3 - "$work/tree-split.json" "$work/iterations.json" <<'PY'
import json, sys
split, its = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
ratio = its["krylov_its_mean"]["resistance"] / its["krylov_its_mean"]["matched"]
print("tree_split: iterations ratio %.2f (at most about 1.3): %s" % (ratio, "PASS" if ratio <= 1.35 else "FAIL"))
sys.exit(0 if split["pass"] and ratio <= 1.35 else 1)
PY
exit ${status:-0}
