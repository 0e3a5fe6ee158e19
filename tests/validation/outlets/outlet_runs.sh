# Sourced by the outlet validations (tree_split.sh, many_outlets.sh): one steady pulmo-fsi run
# on a valve-less mesh, and the iterations' comparison of resistance outlets with pressure
# outlets on the same flow history. Expects: build, src, inputs (folder of hex.vtu), work,
# outlets (the pressure map with DP for the inlet's pressure and 0 at the outlets), tag (the
# message prefix); OUTLET_RUN_END (end time, default 2 s; steps of 20 ms from rest).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# murray_outlets: the pulmo-thesis circulation into WORK/circulation, then `resistance` (Murray
# resistances of its R_AR,PUL, pipeline/outlet_models.py) and `outlets` (every outlet at 0,
# the inlet at DP) for the surface of $inputs.
murray_outlets() {
  rm -rf "$work/circulation"
  "$build/bin/pulmo-circulation" --preset pulmo-thesis --set output/plot=false -q -o "$work/circulation"
  resistance=$(python3 "$src/pipeline/outlet_models.py" resistance "$inputs/surface.quality.json" \
    "$work/circulation/summary.json")
  outlets=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json" | sed 's/p_in/DP/; s/p_out/0/g')
}
run() {  # run NAME DP [--set ...]: reused when its summary.json exists and the settings match (NAME.key)
  local name=$1 dp=$2; shift 2
  local key
  key=$(printf '%s\n' "$dp" "$@" "$outlets" ${KEY_EXTRA:+"$KEY_EXTRA"} ${OUTLET_RUN_END:+"$OUTLET_RUN_END"} |
        sha1sum | cut -c1-16)
  if [ -f "$work/$name/summary.json" ] && [ "$(cat "$work/$name.key" 2>/dev/null)" = "$key" ]; then
    echo "$tag: reusing $work/$name"; return; fi
  rm -rf "$work/$name"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" \
    --set valve/motion=none --set "boundary conditions/pressure=${outlets/DP/$dp}" \
    --set "time/time step=0.02" --set "time/end time=${OUTLET_RUN_END:-2}" --set output/progress=false \
    --set output/every=1000 "$@" -o "$work/$name" > "$work/$name.log" 2>&1 ||
    { echo "$tag: pulmo-fsi $name failed (see $work/$name.log)"; exit 1; }
  echo "$key" > "$work/$name.key"
}
# replay_iterations RUN RESISTANCE_MAP DP: pressure outlets that replay the resistance run
# RUN's outlet pressures step by step (p_k(t) = R_k Q_k(t) from its monitor, a bc.csv column
# each; p_d = 0 here), so that both runs solve the same flow history, with the same GMRES
# settings (right-preconditioned on the true residual, as pulmo-fsi chooses for resistance
# outlets): run 'matched', then WORK/iterations.json (each run's mean iterations per step,
# over the second half too, the solve time per step, and how far the two inflows differ).
replay_iterations() {
  local resistance_run=$1 resistance_map=$2 dp=$3
  local matched
  matched=$(python3 "$src/tests/validation/outlets/replay_bc.py" "$work/$resistance_run/monitor.csv" "$resistance_map" \
    "$work/matched-bc.csv")
  KEY_EXTRA=$(sha1sum < "$work/matched-bc.csv") run matched "$dp" --bc "$work/matched-bc.csv" \
    --set "boundary conditions/pressure=inlet: $dp; $matched" \
    --set "linear solver/petsc options=-ksp_pc_side right -ksp_norm_type unpreconditioned"
  python3 - "$work" "$resistance_run" "$tag" <<'PY'
import csv, json, sys
work, res, tag = sys.argv[1:4]
names = [n for n in (res, "matched", "equal") if __import__("os").path.exists("%s/%s/summary.json" % (work, n))]
s = {n: json.load(open("%s/%s/summary.json" % (work, n))) for n in names}
m = {n: list(csv.DictReader(open("%s/%s/monitor.csv" % (work, n)))) for n in (res, "matched")}
its = {("resistance" if n == res else n): s[n]["krylov_its_mean"] for n in s}
half = {("resistance" if n == res else n): sum(int(r["krylov_its"]) for r in m[n][len(m[n]) // 2:]) /
        (len(m[n]) - len(m[n]) // 2) for n in m}
solve = {("resistance" if n == res else n): s[n]["mean_step_s"]["solve"] for n in s}
q = [(float(a["Q_inlet"]), float(b["Q_inlet"])) for a, b in zip(m[res], m["matched"])]
flow_gap = max(abs(a - b) for a, b in q) / max(abs(a) for a, _ in q)
print("%s: GMRES iterations per step: resistance outlets %.1f, pressure outlets replaying their pressures %.1f "
      "(ratio %.2f; second half %.1f vs %.1f); solve %.3f s vs %.3f s per step; the two inflows differ by %.2g of the "
      "peak" % (tag, its["resistance"], its["matched"], its["resistance"] / its["matched"], half["resistance"],
                half["matched"], solve["resistance"], solve["matched"], flow_gap))
json.dump({"outlets": len([b for b in s[res]["boundaries"] if b.startswith("outlet")]), "cells": s[res]["cells"],
           "steps": len(m[res]), "krylov_its_mean": its, "krylov_its_mean_second_half": half, "solve_s_per_step": solve,
           "inflow_gap_to_peak": flow_gap, "unconverged_steps": {n: s[n]["unconverged_steps"] for n in s}},
          open(work + "/iterations.json", "w"), indent=1)
PY
}
