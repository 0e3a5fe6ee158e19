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
mkdir -p "$work" && rm -rf "$work/circulation"
"$build/bin/pulmo-circulation" --preset pulmo-thesis --set output/plot=false -q -o "$work/circulation"
resistance=$(python3 "$src/pipeline/outlet_models.py" resistance "$inputs/surface.quality.json" "$work/circulation/summary.json")
outlets=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json" | sed 's/p_in/DP/; s/p_out/0/g')
dp_resistance=300 dp_low=30 dp_equal=10  # [Pa]: about 70 and 7 mL/s through R_AR,PUL; equal pressures at about 19
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run() {  # run NAME DP [--set ...]
  local name=$1 dp=$2; shift 2
  local key
  key=$(printf '%s\n' "$dp" "$@"  "$outlets" ${KEY_EXTRA:+"$KEY_EXTRA"} | sha1sum | cut -c1-16)
  if [ -f "$work/$name/summary.json" ] && [ "$(cat "$work/$name.key" 2>/dev/null)" = "$key" ]; then
    echo "tree_split: reusing $work/$name"; return; fi
  rm -rf "$work/$name"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" \
    --set valve/motion=none --set "boundary conditions/pressure=${outlets/DP/$dp}" \
    --set "time/time step=0.02" --set "time/end time=2" --set output/progress=false --set output/every=1000 \
    "$@" -o "$work/$name" > "$work/$name.log" 2>&1 || { echo "tree_split: pulmo-fsi $name failed (see $work/$name.log)"; exit 1; }
  echo "$key" > "$work/$name.key"
}
run resistance "$dp_resistance" --set "boundary conditions/resistance=$resistance"
run resistance-low "$dp_low" --set "boundary conditions/resistance=$resistance"
run equal "$dp_equal"
# The iterations' reference: pressure outlets that replay the resistance run's outlet
# pressures step by step (p_k(t) = R_k Q_k(t) from its monitor, a bc.csv column each), so that
# both runs solve the same flow history, with the same GMRES settings (right-preconditioned on
# the true residual, as pulmo-fsi chooses for resistance outlets).
python3 - "$work/resistance/monitor.csv" "$resistance" "$work/matched-bc.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
r = dict((k.strip(), float(v)) for k, v in (e.split(":") for e in sys.argv[2].split(";") if e.strip()))
with open(sys.argv[3], "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["t"] + ["p_" + n for n in r])
    w.writerow([0.0] + [0.0] * len(r))  # at rest
    for row in rows:
        w.writerow([row["t"]] + ["%.9g" % (r[n] * float(row["Q_" + n])) for n in r])
PY
matched=$(python3 -c "import sys; print('; '.join('%s: p_%s' % (n, n) for n in (e.split(':')[0].strip() for e in sys.argv[1].split(';') if e.strip())))" "$resistance")
KEY_EXTRA=$(sha1sum < "$work/matched-bc.csv") run matched "$dp_resistance" --bc "$work/matched-bc.csv" --set "boundary conditions/pressure=inlet: $dp_resistance; $matched" \
  --set "linear solver/petsc options=-ksp_pc_side right -ksp_norm_type unpreconditioned"
python3 - "$work" <<'PY'
import csv, json, sys
work = sys.argv[1]
s = {n: json.load(open("%s/%s/summary.json" % (work, n))) for n in ("resistance", "matched", "equal")}
m = {n: list(csv.DictReader(open("%s/%s/monitor.csv" % (work, n)))) for n in ("resistance", "matched")}
its = {n: s[n]["krylov_its_mean"] for n in s}
half = {n: sum(int(r["krylov_its"]) for r in m[n][len(m[n]) // 2:]) / (len(m[n]) - len(m[n]) // 2) for n in m}
solve = {n: s[n]["mean_step_s"]["solve"] for n in s}
q = [(float(a["Q_inlet"]), float(b["Q_inlet"])) for a, b in zip(m["resistance"], m["matched"])]
flow_gap = max(abs(a - b) for a, b in q) / max(abs(a) for a, _ in q)
print("tree_split: GMRES iterations per step: resistance outlets %.1f, pressure outlets replaying their pressures %.1f "
      "(ratio %.2f; second half %.1f vs %.1f); solve %.3f s vs %.3f s per step; the two inflows differ by %.2g of the "
      "peak" % (its["resistance"], its["matched"], its["resistance"] / its["matched"], half["resistance"],
                half["matched"], solve["resistance"], solve["matched"], flow_gap))
json.dump({"krylov_its_mean": its, "krylov_its_mean_second_half": half, "solve_s_per_step": solve,
           "inflow_gap_to_peak": flow_gap, "unconverged_steps": {n: s[n]["unconverged_steps"] for n in s}},
          open(work + "/iterations.json", "w"), indent=1)
PY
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
