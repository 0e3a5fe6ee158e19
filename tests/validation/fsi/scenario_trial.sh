#!/usr/bin/env bash
# Scenario Trial validation (issue 7): pulmo-fsi on a synthetic patient at demo
# resolution with the pulmo-thesis boundary pressures, prescribed instantaneous valve.
# Inputs (made by the pipeline's other stages): CASE_DIR/hex.vtu, CASE_DIR/valve.vtp,
# CASE_DIR/bc.csv; override with FSI_MESH, FSI_VALVE, FSI_BC. Exit 77 (skip) if absent.
# Checks from monitor.csv:
#   - peak |u| in systole between 0.4 and 2 m/s (u_max over the domain; the issue asks for
#     a slice upstream of the valve: that needs pulmo-post, see the report);
#   - inflow equals the sum of outflows within 1 % of the peak inflow at every step.
set -euo pipefail
build=$1 case=$2
src=$(cd "$(dirname "$0")/../../.." && pwd)
dir="$src/data/cases/$case"
mesh=${FSI_MESH:-$dir/hex.vtu} valve=${FSI_VALVE:-$dir/valve.vtp} bc=${FSI_BC:-$dir/bc.csv}
for f in "$mesh" "$valve" "$bc"; do
  [ -f "$f" ] || { echo "scenario_trial: missing input $f (skipped)"; exit 77; }
done
out="$build/tests/fsi-validation/$case"
rm -rf "$out"; mkdir -p "$(dirname "$out")"
np=${FSI_RANKS:-2}
mpirun --oversubscribe -np "$np" "$build/bin/pulmo-fsi" --mesh "$mesh" --valve "$valve" --bc "$bc" \
  --prm "$src/solver/fsi/presets/scenario-trial.prm" -o "$out"
/usr/bin/python3 - "$out/monitor.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
q_in = [r for r in rows[0] if r.startswith("Q_inlet")][0]
outs = [k for k in rows[0] if k.startswith("Q_outlet")]
peak_in = max(-float(r[q_in]) for r in rows)
worst = max(abs(float(r[q_in]) + sum(float(r[k]) for k in outs)) for r in rows)
systole = [float(r["u_max"]) for r in rows if 0.2 <= float(r["t"]) <= 0.35]
umax = max(systole)
print(f"peak inflow {peak_in:.4g} m^3/s, worst mass imbalance {worst:.3g} ({100*worst/peak_in:.2f} % of peak)")
print(f"peak |u| in systole {umax:.3f} m/s")
ok = worst <= 0.01 * peak_in and 0.4 <= umax <= 2.0
sys.exit(0 if ok else 1)
PY
