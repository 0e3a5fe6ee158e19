#!/usr/bin/env bash
# The inlet treatments on a patient (issue 19, solver/fsi/README.md "Pressure inlets"):
# pulmo-fsi on the case's demo inputs (hex.vtu, valve.vtp, circulation/bc.csv as
# `make patient CASE=... RES=demo` makes them, in runs/<case>/demo) with the shipped
# parameters and valve/motion = full-fsi (the thesis files prescribe an instantaneous valve),
# once per 'boundary conditions/inlet treatment' (backflow, tangential, total
# pressure), then pulmo-post; prints a Markdown table of peak inflow, peak valve jump and
# the valve events, and writes it with the figures to WORK/inlet-treatments.json.
# Usage: inlet_treatments.sh BUILD_DIR CASE [RES [DT]]   Exit 77 (skipped) without the inputs.
# RES (default demo) picks the inputs (PULMO_VALVE_INPUTS/<case>/<RES>, default runs/) and the
# parameter files; DT [s], if given, replaces their time step (the thesis mesh at 1 ms: the
# events' time-step study shows 1 ms within 0.5 ms of 0.5 ms).
set -euo pipefail
build=$(cd "$1" && pwd) case=$2 res=${3:-demo} dt=${4:-}
src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="${PULMO_VALVE_INPUTS:-$src/runs}/$case/$res" work="$build/tests/fsi-validation/inlet-$case-$res${dt:+-dt$dt}"
for f in hex.vtu valve.vtp circulation/bc.csv surface.quality.json; do
  [ -f "$inputs/$f" ] || { echo "inlet_treatments: no $inputs/$f (make patient CASE=data/cases/$case RES=$res first; skipped)"; exit 77; }
done
read -r -a prms <<< "$(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE=fsi \
  CASE="$src/data/cases/$case" RES="$res")"
args=(); for f in "${prms[@]}"; do args+=(--prm "$f"); done
[ -n "$dt" ] && args+=(--set "time/time step=$dt")
# every outlet at p_out, from the surface's own outlets (pipeline/outlet_models.py, as make patient does)
pressure=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json")
rm -rf "$work" && mkdir -p "$work"
for v in backflow tangential "total pressure"; do
  out="$work/${v// /-}"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
    --bc "$inputs/circulation/bc.csv" "${args[@]}" --set "boundary conditions/inlet treatment=$v" \
    --set "boundary conditions/pressure=$pressure" --set valve/motion=full-fsi \
    --set output/progress=false \
    -o "$out" > "$out.log" 2>&1 || { echo "inlet_treatments: pulmo-fsi with '$v' failed (see $out.log)"; exit 1; }
  "$build/bin/pulmo-post" --run "$out" -o "$out-post" --set images/enabled=false > "$out-post.log" 2>&1 ||
    { echo "inlet_treatments: pulmo-post on '$v' failed (see $out-post.log)"; exit 1; }
done
/usr/bin/python3 - "$work" <<'PY'
import csv, json, os, sys
work = sys.argv[1]
rows, table = [], ["| treatment | peak inflow [mL/s] | peak valve jump [Pa] | opening | closing | unconverged |",
                   "|---|---|---|---|---|---|"]
for v in ("backflow", "tangential", "total-pressure"):
    s = json.load(open(os.path.join(work, v, "summary.json")))
    post = json.load(open(os.path.join(work, v + "-post", "post.json")))
    q = max(-float(r["Q_inlet"]) for r in csv.DictReader(open(os.path.join(work, v, "monitor.csv"))))
    ev = {e["kind"]: e for e in s["valve_events"]}
    fmt = lambda e: "%.3f s, %.0f ms" % (e["start"], 1e3 * e["duration"]) if e else "-"
    rows.append({"treatment": v, "peak_inflow_m3_s": q, "peak_jump_Pa": post["p_jump_peak"],
                 "valve_events": s["valve_events"], "unconverged_steps": s["unconverged_steps"]})
    table.append("| %s | %.1f | %.0f | %s | %s | %d |" % (v, 1e6 * q, post["p_jump_peak"], fmt(ev.get("opening")),
                                                       fmt(ev.get("closing")), s["unconverged_steps"]))
json.dump(rows, open(os.path.join(work, "inlet-treatments.json"), "w"), indent=1)
print("\n".join(table))
PY
