#!/usr/bin/env bash
# Cost of Scenario Full FSI (issue 8): mean time of a pulmo-fsi step with valve/motion =
# full-fsi against a prescribed-motion step (table mode, the same c(t) as the Full FSI run,
# so that both move the surface and update the level set every step) on the same mesh,
# back to back. Target: ratio <= 1.15.
#   bench.sh BUILD_DIR WORK_DIR   -> Markdown on stdout, WORK_DIR/bench.json
# Inputs: PULMO_VALVE_INPUTS/<case>/demo (default SOURCE/runs/patient-a/demo, made by make demo)
# and data/defaults/fsi.demo.prm with the case's calibrated data/cases/<case>/fsi.demo.prm over it;
# BENCH_T0, BENCH_STEPS (default 0.19, 12: the opening, where the valve moves every step),
# FSI_RANKS (default 2).
set -euo pipefail
build=$(cd "$1" && pwd) work=$2
src=$(cd "$(dirname "$0")/../../.." && pwd)
case=${BENCH_CASE:-patient-a}
inputs="${PULMO_VALVE_INPUTS:-$src/runs}/$case/demo"
# the stage graph's parameter files: the defaults, then the case's calibrated valve over them
read -r -a prms <<< "$(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE=fsi \
  CASE="$src/data/cases/$case" RES=demo)"
prm_args=()
for f in "${prms[@]}"; do prm_args+=(--prm "$f"); done
prm=${prms[0]}  # the defaults' file, which sets the time step
for f in "$inputs/hex.vtu" "$inputs/valve.vtp" "$prm" "$build/bin/pulmo-fsi"; do
  [ -e "$f" ] || { echo "## fsi-valve bench: skipped ($f missing; \`make demo\` makes the inputs)"; exit 0; }
done
mkdir -p "$work"
t0=${BENCH_T0:-0.19} steps=${BENCH_STEPS:-12}
dt=$(awk '$1=="set" && $2=="time" && $3=="step" {print $5}' "$prm")
t1=$(python3 -c "print($t0 + $steps * $dt)")
pressure=$(python3 -c "import json,sys;c=json.load(open(sys.argv[1]))['caps'];print('; '.join(x['name']+(': p_in' if x['tag']==2 else ': p_out') for x in c))" "$inputs/surface.quality.json")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fsi() {
  local out=$1; shift
  rm -rf "$out"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
    --bc "$inputs/circulation/bc.csv" "${prm_args[@]}" --set "boundary conditions/pressure=$pressure" \
    --set "time/start time=$t0" --set "time/end time=$t1" --set output/every=1000000 --set output/progress=false \
    --set "valve/initial opening=${INITIAL_C:-0}" "$@" -o "$out" > "$out.log" 2>&1
}
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
# The Full FSI valve opens from rest at t0 only if the jump is there: start it at c = 0.3 so
# that it moves during the whole window.
INITIAL_C=0.3 fsi "$work/full-fsi" --set valve/motion=full-fsi
# the table gives the surface's own opening: f c with f the Full FSI valve's open fraction
# (the prescribed modes open fully), so that both runs move the same surface
open_fraction=$(awk '$1=="set" && $2=="open" && $3=="fraction" {v=$5} END {print (v == "" ? 1 : v)}' "${prms[@]}")
python3 - "$work/full-fsi/monitor.csv" "$work/table.csv" "$open_fraction" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
f_open = float(sys.argv[3])
with open(sys.argv[2], "w") as f:
    f.write("t,c\n")
    f.write("0,%.17g\n" % (0.3 * f_open))
    for r in rows:
        f.write("%s,%.17g\n" % (r["t"], f_open * float(r["c"])))
PY
INITIAL_C=0.3 fsi "$work/prescribed" --set valve/motion=table --set "valve/opening table=$work/table.csv"
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$work" "$load_before" "$load_after" "$steps" <<'PY'
import json, sys
w, lb, la, steps = sys.argv[1:5]
f = json.load(open(w + "/full-fsi/summary.json"))["mean_step_s"]
p = json.load(open(w + "/prescribed/summary.json"))["mean_step_s"]
ratio = f["total"] / p["total"]
out = {"full_fsi_step_s": f, "prescribed_step_s": p, "ratio": ratio, "steps": int(steps),
       "loadavg_before": lb, "loadavg_after": la, "target": 1.15}
json.dump(out, open(w + "/bench.json", "w"), indent=1)
print("## fsi-valve: Full FSI step vs prescribed-motion step (issue 8)\n")
print("| | total [s] | assembly | level set | solve | valve ODE integrals |")
print("|---|---|---|---|---|---|")
print("| full-fsi | %.3f | %.3f | %.4f | %.3f | %.4f |" % (f["total"], f["assembly"], f["level_set"], f["solve"], f.get("valve_ode", 0)))
print("| prescribed (table) | %.3f | %.3f | %.4f | %.3f | - |" % (p["total"], p["assembly"], p["level_set"], p["solve"]))
print("\nratio %.3f (target <= 1.15), %s steps each, load average %s before, %s after\n" % (ratio, steps, lb, la))
PY
