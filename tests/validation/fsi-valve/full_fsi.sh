#!/usr/bin/env bash
# Scenario Full FSI validation (thesis 4.4): pulmo-fsi with valve/motion = full-fsi
# and the shipped valve parameters (data/defaults/fsi.<res>.prm; a case file over them if it has one), pulmo-thesis
# boundary pressures, systole and early diastole, on the demo-resolution inputs of the case
# (hex.vtu, valve.vtp, circulation/bc.csv as `make patient` makes them), then
# full_fsi_checks.py: closed until the jump builds up, one opening and one closing, opening
# 40-110 ms, closing 25-60 ms, closing after the pressure-gradient inversion; halving dt
# moves the event instants by < 5 ms; the thesis figure 4.11 comparison (eta = 1, the
# calibrated eta, eta = 0) as a PNG.
# Usage: full_fsi.sh BUILD_DIR CASE [RES]
# Environment: PULMO_VALVE_INPUTS (folder holding <case>/<res>/, default SOURCE/runs),
# FSI_RANKS (default 2), FULL_FSI_RUNS="calibrated half-dt eta1 eta0 eta0.1" (the runs to make;
# a run folder with a summary.json is reused if it ran with the same parameter files and
# settings, so an interrupted validation resumes and a recalibration reruns),
# FULL_FSI_CHECKS_OUT (where the checks and the plot go, default the work folder),
# FULL_FSI_T1 (end time, default 0.52 s: past the closing). This script sets
# valve/motion = full-fsi whatever the parameter files say.
# Exit 77 (skipped) when the inputs or pulmo-fsi are missing.
set -euo pipefail
build=$(cd "$1" && pwd) case=$2 res=${3:-demo}
src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="${PULMO_VALVE_INPUTS:-$src/runs}/$case/$res"
# the stage graph's parameter files (the defaults, then the case's own file)
read -r -a prms <<< "$(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE=fsi \
  CASE="$src/data/cases/$case" RES="$res")"
prm_args=()
for f in "${prms[@]}"; do prm_args+=(--prm "$f"); done
# prm_value PATH [--default V]: the value of 'subsection/.../key' in the parameter files, the
# last file's winning (pipeline/pulmo_prm.py, the scripts' one .prm reader)
prm_value() { python3 "$src/pipeline/pulmo_prm.py" "${prms[@]}" --get "$@"; }
exe="$build/bin/pulmo-fsi"
for f in "$inputs/hex.vtu" "$inputs/valve.vtp" "$inputs/circulation/bc.csv" "${prms[@]}" "$exe"; do
  [ -e "$f" ] || { echo "full_fsi: $f is missing (make patient CASE=data/cases/$case RES=$res; skipped)"; exit 77; }
done
work="$build/tests/fsi-valve-validation/$case"
mkdir -p "$work"
pressure=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json")
dt=$(prm_value "time/time step")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run_key() {  # the parameter files' settings (comments aside) and the run's own, hashed
  { grep -hv -E '^[[:space:]]*(#|$)' "${prms[@]}"; printf '%s\n' "$@" "${FULL_FSI_T1:-0.52}"; } | sha1sum | cut -c1-16
}
run() {  # run NAME --set ... : one pulmo-fsi run, reused when it finished before
  local name=$1; shift
  local out="$work/$name"
  # reused only if it ran with the same parameter files and settings (a recalibration reruns it)
  local key
  key=$(run_key "$@")
  if [ -f "$out/summary.json" ] && [ "$(cat "$out.key" 2>/dev/null)" = "$key" ]; then echo "full_fsi: reusing $out"; return; fi
  if [ -f "$out.failed" ] && [ "$(cat "$out.key" 2>/dev/null)" != "$key" ]; then rm -f "$out.failed"; fi
  # a run that stopped with an error is not retried (FULL_FSI_RETRY=1 does): its message stays
  if [ -f "$out.failed" ] && [ -z "${FULL_FSI_RETRY:-}" ]; then echo "full_fsi: $case $name failed before: $(cat "$out.failed")"; return; fi
  rm -rf "$out" "$out.failed" "$out-cont" "$out-cont.key" "$out-cont.failed"  # a continuation belongs to its run
  echo "full_fsi: $case $name ($(date +%H:%M:%S))"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$exe" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
    --bc "$inputs/circulation/bc.csv" "${prm_args[@]}" --set "boundary conditions/pressure=$pressure" \
    --set output/progress=false --set output/every=1000000 --set valve/motion=full-fsi \
    --set "time/end time=${FULL_FSI_T1:-0.52}" "$@" -o "$out" > "$work/$name.log" 2>&1 && echo "$key" > "$out.key" \
    || { echo "$key" > "$out.key"
         grep -m1 -E "pulmo-fsi: (error|numerical failure|internal error)" "$work/$name.log" > "$out.failed" || echo "stopped without a message, see $work/$name.log" > "$out.failed"
         echo "full_fsi: $case $name failed: $(cat "$out.failed")"; }
}
# A run whose valve is still closing at its end time is continued from its checkpoint into
# NAME-cont (FULL_FSI_T2, default 0.64 s); the checks join the two monitors.
still_moving() {  # the last c of a run is strictly between 0 and 1, and it has not closed yet
  python3 - "$1/monitor.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
c = [float(r["c"]) for r in rows]
opened = any(x >= 1 for x in c)
sys.exit(0 if opened and 0 < c[-1] < 1 else 1)
PY
}
cont() {  # cont NAME --set ... : continue NAME to FULL_FSI_T2
  local name=$1; shift
  [ -f "$work/$name/summary.json" ] && still_moving "$work/$name" || return 0
  FULL_FSI_T1=${FULL_FSI_T2:-0.64} run "$name-cont" "$@" --restart "$work/$name"
}
cal_eta=$(prm_value "valve/velocity fraction" --default "")  # empty when unset, as before
for r in ${FULL_FSI_RUNS:-calibrated half-dt eta1 eta0 eta0.1}; do
  case $r in
    calibrated) run calibrated; cont calibrated ;;
    half-dt) set -- --set "time/time step=$(python3 -c "print($dt/2)")"; run half-dt "$@"; cont half-dt "$@" ;;
    eta1) run eta1 --set "valve/velocity fraction=1"; cont eta1 --set "valve/velocity fraction=1" ;;
    dt*)  # the time-step study: dt in ms (dt2 dt1 dt0.5 dt0.1; the demo's own dt is 'calibrated')
      set -- --set "time/time step=$(python3 -c "print(${r#dt} / 1000)")"; run "$r" "$@"; cont "$r" "$@" ;;
    eta0.1) run eta0.1 --set "valve/velocity fraction=0.1" ;;  # thesis 4.4.1's choice, for the plot
    eta0)
      if [ "$cal_eta" = 0 ] && [ -f "$work/calibrated/summary.json" ] && [ ! -L "$work/calibrated" ]; then
        ln -sfn calibrated "$work/eta0"  # the same run
        if [ -e "$work/calibrated-cont" ]; then ln -sfn calibrated-cont "$work/eta0-cont"; fi
      else
        run eta0 --set "valve/velocity fraction=0"; cont eta0 --set "valve/velocity fraction=0"
      fi ;;
  esac
done
# The calibrated run is the eta0 run when the calibrated eta is 0 (same parameters).
if [ "$cal_eta" = 0 ] && [ -f "$work/eta0/summary.json" ] && { [ ! -e "$work/calibrated" ] || [ -L "$work/calibrated" ]; }; then
  ln -sfn eta0 "$work/calibrated"
  if [ -e "$work/eta0-cont" ]; then ln -sfn eta0-cont "$work/calibrated-cont"; fi
fi
args=(--bc "$inputs/circulation/bc.csv" --case "$case" --calibrated "$work/calibrated" --out "${FULL_FSI_CHECKS_OUT:-$work}")
[ -f "$work/half-dt/summary.json" ] && args+=(--half-dt "$work/half-dt")
[ -f "$work/eta1/summary.json" ] && args+=(--eta1 "$work/eta1")
[ -f "$work/eta0/summary.json" ] && args+=(--eta0 "$work/eta0")
# eta = 0.1 is drawn as far as it got (its GMRES may break down as the valve chatters)
if [ -f "$work/eta0.1/monitor.csv" ] && [ "$cal_eta" != 0.1 ]; then
  label="eta = 0.1 (thesis, Patient 2)"
  [ -f "$work/eta0.1/summary.json" ] || label="$label, stopped at t = $(tail -1 "$work/eta0.1/monitor.csv" | cut -d, -f1 | xargs printf "%.3f") s"
  args+=(--extra "$label=$work/eta0.1")
fi
for r in ${FULL_FSI_RUNS:-}; do
  case $r in dt*) [ -f "$work/$r/summary.json" ] && args+=(--dt-study "${r#dt}=$work/$r") ;; esac
done
[ -n "${FULL_FSI_EXTRA:-}" ] && args+=(--extra "$FULL_FSI_EXTRA")
python3 "$src/tests/validation/fsi-valve/full_fsi_checks.py" "${args[@]}"
