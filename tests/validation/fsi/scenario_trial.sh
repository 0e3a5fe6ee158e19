#!/usr/bin/env bash
# Scenario Trial validation (thesis 4.3): the whole pipeline on a synthetic patient
# at demo resolution (pulmo-circulation preset pulmo-thesis -> boundary pressures,
# pulmo-surface ... pulmo-valve-open -> mesh and valve, pulmo-fsi with the prescribed
# instantaneous valve of data/defaults/fsi-trial.<RES>.prm, pulmo-post), i.e.
# `make -f pipeline/stages.mk trial`, into BUILD/tests/fsi-validation/<case>/, then the
# issue's checks from the post folder (every place derived from the case's own geometry:
# the valve frame from the run's valve surface, the bifurcation from the mesh):
#   1. peak of the maximum |u| on the slice just upstream of the valve (pulmo-post
#      benchmarks.csv, slice normal to the valve axis, half a valve radius upstream of its
#      centre) over the systolic output steps (valve open, c = 1): between 0.4 and 2 m/s;
#   2. inflow = sum of outflows within 1 % of the peak inflow at every output step
#      (pulmo-post boundaries.csv; monitor.csv's every-step figure is reported too);
#   3. mean pressure in the bifurcation sphere within 2 mmHg of the imposed outlet
#      pressure (bc.csv column mapped to the outlets in fsi.used.prm) at every systolic
#      output step;
#   4. valve closed (c = 0) with a pressure difference across it (|drop| >= 1 mmHg along
#      the lines through the valve): at least 90 % of the drop within |phi| <= eps + h of
#      the leaflets (pulmo-post valve_band.csv) at every such output step.
# Usage: scenario_trial.sh BUILD_DIR CASE [RES]   (CASE: a folder name under data/cases)
# Environment: FSI_RANKS (default 2), PULMO_STAGES_BIN (a bin folder to take the stages
# this build lacks from), PULMO_TRIAL_KEEP=1 (keep the previous outputs: make reruns only
# what changed). Exit 77 (skipped) when a stage executable is missing.
set -euo pipefail
build=$(cd "$1" && pwd) case=$2 res=${3:-demo}
src=$(cd "$(dirname "$0")/../../.." && pwd)
case_dir="$src/data/cases/$case"
[ -f "$case_dir/landmarks.json" ] || { echo "scenario_trial: no case folder $case_dir (skipped)"; exit 77; }
work="$build/tests/fsi-validation/$case"
[ "${PULMO_TRIAL_KEEP:-0}" = 1 ] || rm -rf "$work"
mkdir -p "$work/stages/bin"

# The stages, from this build or PULMO_STAGES_BIN (a build made with other PULMO_AREAS).
for stage in circulation surface tetmesh tet2hex valve-place valve-open fsi post; do
  exe=""
  for dir in "$build/bin" ${PULMO_STAGES_BIN:+"$PULMO_STAGES_BIN"}; do
    [ -x "$dir/pulmo-$stage" ] && { exe="$dir/pulmo-$stage"; break; }
  done
  [ -n "$exe" ] || { echo "scenario_trial: pulmo-$stage is not built (set PULMO_STAGES_BIN; skipped)"; exit 77; }
  ln -sfn "$exe" "$work/stages/bin/pulmo-$stage"
done

start=$(date +%s)
make --no-print-directory -f "$src/pipeline/stages.mk" trial CASE="$case_dir" RES="$res" \
  RUNS="$work/runs" BUILD="$work/stages" NP="${FSI_RANKS:-2}" 2>&1 | tee "$work/make.log"
echo "scenario_trial: pipeline wall time $(( $(date +%s) - start )) s"

/usr/bin/python3 "$src/tests/validation/fsi/scenario_trial_checks.py" "$work/runs/$case/$res" "$work/checks.json"
