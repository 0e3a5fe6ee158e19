#!/usr/bin/env bash
# Cost of Scenario Full FSI: mean time of a pulmo-fsi step with valve/motion =
# full-fsi against a prescribed-motion step (table mode, the same surface motion as the Full
# FSI run) on the same mesh, back to back, in two windows: the validation run (0.15-0.52 s
# from rest; the target's window, ratio <= 1.15) and the opening (12 steps from c = 0.01 at
# 0.176 s: the worst case, the valve moving every step).
#   bench.sh BUILD_DIR WORK_DIR   -> Markdown on stdout, WORK_DIR/bench.json
# Inputs: PULMO_VALVE_INPUTS/<case>/demo (default SOURCE/runs/patient-a/demo, made by make demo)
# and data/defaults/fsi.demo.prm (the shipped valve parameters; a case file over it if any);
# BENCH_T0, BENCH_STEPS (the first window, default 0.15 s, 93 steps), BENCH_SET (one more
# 'key=value' for the Full FSI runs), FSI_RANKS (default 2).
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
prm=${prms[0]}  # the defaults' file
# prm_value PATH [--default V]: the value of 'subsection/.../key' in the parameter files, the
# last file's winning (pipeline/pulmo_prm.py, the scripts' one .prm reader)
prm_value() { python3 "$src/pipeline/pulmo_prm.py" "${prms[@]}" --get "$@"; }
for f in "$inputs/hex.vtu" "$inputs/valve.vtp" "$prm" "$build/bin/pulmo-fsi"; do
  [ -e "$f" ] || { echo "## fsi-valve bench: skipped ($f missing; \`make demo\` makes the inputs)"; exit 0; }
done
mkdir -p "$work"
dt=$(prm_value "time/time step")
pressure=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fsi() {
  local out=$1; shift
  rm -rf "$out"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
    --bc "$inputs/circulation/bc.csv" "${prm_args[@]}" --set "boundary conditions/pressure=$pressure" \
    --set "time/start time=$T0" --set "time/end time=$T1" --set output/every=1000000 --set output/progress=false \
    --set "valve/initial opening=${INITIAL_C:-0}" "$@" -o "$out" > "$out.log" 2>&1
}
# pair NAME T0 STEPS C0: the Full FSI run from c = C0 at T0, then the prescribed-motion run of
# the same surface motion, in WORK/NAME/
pair() {
  local name=$1 w="$work/$1"
  mkdir -p "$w"
  T0=$2 T1=$(python3 -c "print($2 + $3 * $dt)")
  INITIAL_C=$4 fsi "$w/full-fsi" --set valve/motion=full-fsi ${BENCH_SET:+--set "$BENCH_SET"}
  # the table gives the surface's own opening: f c with f the Full FSI valve's open fraction
  # (the prescribed modes open fully), so that both runs move the same surface
  python3 - "$w/full-fsi/monitor.csv" "$w/table.csv" "$open_fraction" "$4" "$T0" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
f_open = float(sys.argv[3])
with open(sys.argv[2], "w") as f:
    f.write("t,c\n")
    f.write("%s,%.17g\n" % (sys.argv[5], float(sys.argv[4]) * f_open))
    for r in rows:
        f.write("%s,%.17g\n" % (r["t"], f_open * float(r["c"])))
PY
  INITIAL_C=$(python3 -c "print($4 * $open_fraction)") fsi "$w/prescribed" --set valve/motion=table \
    --set "valve/opening table=$w/table.csv"
}
open_fraction=$(prm_value "valve/open fraction" --default 1)  # pulmo-fsi's default
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
# The target's window: the Full FSI run of the validation (0.15-0.52 s from rest: closed,
# opening, open, closing, closed). The opening window (from c = 0.01 at 0.176 s, 12 steps) is
# the worst case, where the valve moves on 10 of 12 steps and the implicit coupling solves x1.
pair run "${BENCH_T0:-0.15}" "${BENCH_STEPS:-93}" 0
pair opening 0.176 12 0.01
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$work" "$load_before" "$load_after" <<'PY'
import csv, json, sys
w, lb, la = sys.argv[1:4]
out = {"loadavg_before": lb, "loadavg_after": la, "target": 1.15}
print("## fsi-valve: Full FSI step vs prescribed-motion step\n")
print("| window | run | steps (moving) | total [s] | assembly | level set | solve | valve ODE integrals |")
print("|---|---|---|---|---|---|---|---|")
for name in ("run", "opening"):
    r = {}
    for kind in ("full-fsi", "prescribed"):
        m = json.load(open("%s/%s/%s/summary.json" % (w, name, kind)))
        rows = list(csv.DictReader(open("%s/%s/%s/monitor.csv" % (w, name, kind))))
        moving = sum(1 for x in rows if float(x.get("x1_its", 0) or 0) > 0)
        r[kind] = m["mean_step_s"]
        f = m["mean_step_s"]
        print("| %s | %s | %d (%s) | %.3f | %.3f | %.4f | %.3f | %s |" % (
            name, kind, len(rows), moving if kind == "full-fsi" else "-", f["total"], f["assembly"], f["level_set"],
            f["solve"], "%.4f" % f["valve_ode"] if "valve_ode" in f else "-"))
    out[name] = {"full_fsi_step_s": r["full-fsi"], "prescribed_step_s": r["prescribed"],
                 "ratio": r["full-fsi"]["total"] / r["prescribed"]["total"]}
out["ratio"] = out["run"]["ratio"]
json.dump(out, open(w + "/bench.json", "w"), indent=1)
print("\nratio %.3f over the validation run (target <= 1.15); %.3f in the opening window, where the valve "
      "moves every step (the implicit coupling's extra loose solve x1 is paid only there); load average %s "
      "before, %s after\n" % (out["run"]["ratio"], out["opening"]["ratio"], lb, la))
PY
