#!/usr/bin/env bash
# Patient-a (held out) with Murray resistance outlets against its equal-pressure Full FSI
# run (issue 21): the outlets' total resistance is set so that the systolic mean outlet
# pressure p_VEN,PUL + R Q of the equal-pressure run's flow equals its p_AR,PUL, the valve
# parameters unchanged; then both runs' valve events, peak inflow and systolic outlet
# pressure side by side (patient_resistance.py).
# Usage: patient_resistance.sh BUILD_DIR [CASE]   Exit 77 (skipped) without the demo inputs.
set -euo pipefail
build=$(cd "$1" && pwd) case=${2:-patient-a}
here=$(cd "$(dirname "$0")" && pwd) src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="$src/runs/$case/demo" work="$build/tests/outlets-validation/$case"
for f in hex.vtu valve.vtp surface.quality.json circulation/circulation.used.prm; do
  [ -f "$inputs/$f" ] || { echo "patient_resistance: no $inputs/$f (make patient CASE=data/cases/$case first; skipped)"; exit 77; }
done
mkdir -p "$work"
# The equal-pressure run: the Full FSI validation's calibrated run (reused when it exists).
FULL_FSI_RUNS=calibrated bash "$src/tests/validation/fsi-valve/full_fsi.sh" "$build" "$case" demo > "$work/equal.log" 2>&1 ||
  { echo "patient_resistance: the equal-pressure run failed (see $work/equal.log)"; exit 1; }
equal="$build/tests/fsi-valve-validation/$case/calibrated"
# bc.csv with p_ven from the case's own circulation parameters (its p_in, p_out unchanged).
rm -rf "$work/circulation"
"$build/bin/pulmo-circulation" --prm "$inputs/circulation/circulation.used.prm" --set output/plot=false -q -o "$work/circulation"
total=$(python3 "$here/patient_resistance.py" total --bc "$work/circulation/bc.csv" --equal "$equal")
resistance=$(python3 "$src/pipeline/outlet_models.py" resistance "$inputs/surface.quality.json" --total "$total")
pressure=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json" --outlets resistance)
read -r -a prms <<< "$(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE=fsi \
  CASE="$src/data/cases/$case" RES=demo)"
args=(); for f in "${prms[@]}"; do args+=(--prm "$f"); done
echo "patient_resistance: $case, R_total $total Pa s/m^3: $resistance"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$work/resistance"
mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
  --bc "$work/circulation/bc.csv" "${args[@]}" --set "boundary conditions/pressure=$pressure" \
  --set "boundary conditions/resistance=$resistance" --set valve/motion=full-fsi --set "time/end time=0.52" \
  --set output/progress=false --set output/every=1000000 -o "$work/resistance" > "$work/resistance.log" 2>&1 ||
  { echo "patient_resistance: pulmo-fsi failed (see $work/resistance.log)"; exit 1; }
python3 "$here/patient_resistance.py" compare --bc "$work/circulation/bc.csv" --equal "$equal" \
  --resistance "$work/resistance" --out "$work/patient-resistance.json"
