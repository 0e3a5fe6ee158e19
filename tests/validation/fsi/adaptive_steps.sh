#!/usr/bin/env bash
# Adaptive time steps against the thesis's fixed step (issue 22), on a patient's inputs as
# `make patient CASE=... RES=...` makes them (runs/<case>/<RES>: hex.vtu, valve.vtp,
# circulation/bc.csv), back to back on this machine:
#   systole (the fsi stage's window, 0.15-0.55 s at thesis resolution), prescribed valve
#   (Table 4.2 instants) and Full FSI, each as
#     fixed   BDF1 at the parameter file's dt (1e-4 s at thesis resolution; Full FSI also
#             with the x1 solve's tolerance at 1e-2 instead of the thesis parameters' 1e-4,
#             the reference's own solver error, and at 2e-4 s, its own time error),
#     adaptive BDF1 and BDF2 (the default tolerance, dt max 1 ms), and BDF2 at dt max
#     0.8 ms and at the default 0.7 ms; Full FSI also BDF2 at 0.5 ms (fixed, and adaptive
#     capped there), adaptive capped at 0.6 ms, and at 0.7 ms with 60 steps per valve
#     motion; and the Full FSI preset (solver/fsi/presets/adaptive-full-fsi.prm: BDF2, dt max
#     1.5 ms, Courant number 1) with BDF2 and with BDF1;
#   a full beat (0-0.8 s, prescribed valve): fixed BDF1 at 5e-4 s against adaptive BDF2
#     (dt max 1, 0.8 and 0.7 ms),
#     for TAWSS and OSI (pulmo-post), and fixed BDF1 at 2.5e-4 s, the 5e-4 s reference's own
#     time error.
# Fields at the same output times in every run (output/interval = 0.01 s), so that
# pulmo-post's maxima (WSS, the valve jump) sample the same instants; the monitor's maxima
# are over every step. adaptive_steps.py compares (events within 1 ms, peaks within 1 %,
# wall time at most 1/5; TAWSS within 5 %, OSI within 0.02) and writes
# WORK/adaptive-steps.json and a Markdown table.
# Usage: adaptive_steps.sh BUILD_DIR CASE [RES]   Exit 77 (skipped) without the inputs.
# Environment: FSI_RANKS (default 2), ADAPTIVE_TOL (default the parameter's), ADAPTIVE_PARTS
# (default "systole beat"), ADAPTIVE_VALVES (the systole's valve modes; default
# "instantaneous full-fsi"), ADAPTIVE_WINDOW="t0 t1" (default the fsi stage's),
# ADAPTIVE_PRM_RES (the parameter files' resolution; default RES: e.g. thesis parameters on
# the demo mesh for a quick look), ADAPTIVE_REUSE=1 (keep the runs that have their
# summary.json and post.json: only the missing ones run), ADAPTIVE_HELD_OUT=1 (Full FSI: the
# fixed run and the preset's runs only, for a case the preset was not chosen on; nothing kept
# from the report). A part not run here (its fixed run absent from WORK) is kept from
# tests/validation/report.json's previous result, marked kept.
set -euo pipefail
build=$(cd "$1" && pwd) case=$2 res=${3:-thesis}
src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="${PULMO_VALVE_INPUTS:-$src/runs}/$case/$res" work="$build/tests/fsi-validation/adaptive-$case-$res"
for f in hex.vtu valve.vtp circulation/bc.csv surface.quality.json; do
  [ -f "$inputs/$f" ] || { echo "adaptive_steps: no $inputs/$f (make patient CASE=data/cases/$case RES=$res first; skipped)"; exit 77; }
done
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
prm_args() {  # the parameter files of a stage, as --prm options
  local f
  for f in $(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE="$1" \
    CASE="$src/data/cases/$case" RES="${ADAPTIVE_PRM_RES:-$res}"); do printf -- '--prm\n%s\n' "$f"; done
}
mapfile -t systole_prm < <(prm_args fsi)
mapfile -t beat_prm < <(prm_args fsi-cycle)
pressure=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json")
tol=()
[ -n "${ADAPTIVE_TOL:-}" ] && tol=(--set "time/tolerance=$ADAPTIVE_TOL")
window=()
if [ -n "${ADAPTIVE_WINDOW:-}" ]; then
  read -r w0 w1 <<< "$ADAPTIVE_WINDOW"
  window=(--set "time/start time=$w0" --set "time/end time=$w1")
fi
mkdir -p "$work"
uptime > "$work/load.txt"
run() {  # run NAME PRM_ARRAY_NAME [pulmo-fsi options...]
  local name=$1 prms="$2[@]"
  shift 2
  local out="$work/$name"
  if [ -n "${ADAPTIVE_REUSE:-}" ] && [ -f "$out/summary.json" ] && [ -f "$out-post/post.json" ]; then
    echo "adaptive_steps: $name kept (ADAPTIVE_REUSE)"
    return
  fi
  rm -rf "$out" "$out-post"
  echo "adaptive_steps: $name ($(date +%H:%M:%S))"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --valve "$inputs/valve.vtp" \
    --bc "$inputs/circulation/bc.csv" "${!prms}" --set "boundary conditions/pressure=$pressure" \
    --set output/progress=false --set output/interval=0.01 --set "output/checkpoint every=100000" "$@" \
    -o "$out" > "$out.log" 2>&1 || { echo "adaptive_steps: pulmo-fsi $name failed (see $out.log)"; exit 1; }
  "$build/bin/pulmo-post" --run "$out" --mesh "$inputs/hex.vtu" -o "$out-post" --set images/enabled=false \
    > "$out-post.log" 2>&1 || { echo "adaptive_steps: pulmo-post on $name failed (see $out-post.log)"; exit 1; }
}
adaptive=(--set time/adaptive=true "${tol[@]}")
for part in ${ADAPTIVE_PARTS:-systole beat}; do
  if [ "$part" = systole ]; then
    for valve in ${ADAPTIVE_VALVES:-instantaneous full-fsi}; do
      # Full FSI: steps no shorter than the fixed run's (the implicit valve coupling goes
      # unstable below about 1e-5 s, the added-mass limit of a light valve; measured on the
      # demo mesh), so the adaptive steps only coarsen there.
      floor=()
      [ $valve = full-fsi ] && floor=(--set "time/dt min=$(grep -A3 'subsection time' "${systole_prm[1]}" |
        sed -n 's/.*time step *= *//p')")
      run "systole-$valve-fixed" systole_prm "${window[@]}" --set valve/motion=$valve
      if [ $valve = full-fsi ]; then
        # The Full FSI preset (solver/fsi/presets/adaptive-full-fsi.prm: BDF2, the Courant
        # limit 1, dt max 1.5 ms), and its limits with BDF1; a held-out case stops there.
        run "systole-$valve-adaptive-preset" systole_prm "${window[@]}" --set valve/motion=$valve \
          --prm "$src/solver/fsi/presets/adaptive-full-fsi.prm" "${tol[@]}"
        run "systole-$valve-adaptive-preset-bdf1" systole_prm "${window[@]}" --set valve/motion=$valve \
          --prm "$src/solver/fsi/presets/adaptive-full-fsi.prm" "${tol[@]}" --set time/scheme=bdf1
        [ -n "${ADAPTIVE_HELD_OUT:-}" ] && continue
      fi
      # The runs that decide the default cap first (a shortened session still has them):
      # Full FSI adaptive BDF2 capped at 0.5 and 0.6 ms (what the peaks need), then both
      # valves at 0.7 ms, the default cap (0.8 ms left the beat's OSI 0.021 from the fixed
      # beat's, below), and fixed BDF2 at 0.5 ms.
      if [ $valve = full-fsi ]; then
        for cap in 5e-4 6e-4; do
          run "systole-$valve-adaptive-bdf2-dtmax$cap" systole_prm "${window[@]}" --set valve/motion=$valve \
            "${adaptive[@]}" "${floor[@]}" --set time/scheme=bdf2 --set "time/dt max=$cap"
        done
      fi
      run "systole-$valve-adaptive-bdf2-dtmax7e-4" systole_prm "${window[@]}" --set valve/motion=$valve \
        "${adaptive[@]}" "${floor[@]}" --set time/scheme=bdf2 --set "time/dt max=7e-4"
      [ $valve = full-fsi ] && run "systole-$valve-fixed-bdf2-5e-4" systole_prm "${window[@]}" --set valve/motion=$valve \
        --set time/scheme=bdf2 --set "time/time step=5e-4" --set "stabilisation/tau time step=1e-4"
      # BDF1 and BDF2 with steps of at most 1 ms, then BDF2 at 0.8 ms (its
      # error is about 1 % on the peaks at 1 ms, and falls as dt^2).
      run "systole-$valve-adaptive-bdf1" systole_prm "${window[@]}" --set valve/motion=$valve "${adaptive[@]}" \
        "${floor[@]}" --set "time/dt max=1e-3"
      run "systole-$valve-adaptive-bdf2" systole_prm "${window[@]}" --set valve/motion=$valve "${adaptive[@]}" \
        "${floor[@]}" --set time/scheme=bdf2 --set "time/dt max=1e-3"
      run "systole-$valve-adaptive-bdf2-dtmax8e-4" systole_prm "${window[@]}" --set valve/motion=$valve \
        "${adaptive[@]}" "${floor[@]}" --set time/scheme=bdf2 --set "time/dt max=8e-4"
      if [ $valve = full-fsi ]; then
        # the default cap with a three times finer valve limit (|dc| <= 1/60 a step)
        run "systole-$valve-adaptive-bdf2-dtmax7e-4-valve60" systole_prm "${window[@]}" --set valve/motion=$valve \
          "${adaptive[@]}" "${floor[@]}" --set time/scheme=bdf2 --set "time/dt max=7e-4" \
          --set "time/steps per valve motion=60"
        # The reference's own solver error: the fixed run with the x1 tolerance of the thesis
        # parameters before 1e-4 (1e-2, the declared default),
        run "systole-$valve-fixed-x1tol1e-2" systole_prm "${window[@]}" --set valve/motion=$valve \
          --set "valve/velocity solve tolerance=1e-2"
        # and its own time error (BDF1 is first order): the fixed run at twice its step, tau_M
        # at the reference's time scale (as the beat's reference below)
        run "systole-$valve-fixed-dt2e-4" systole_prm "${window[@]}" --set valve/motion=$valve \
          --set "time/time step=2e-4" --set "stabilisation/tau time step=1e-4"
      fi
    done
  else
    # tau_M's time scale as the adaptive run's (its first step, the thesis's 1e-4 s): the same
    # stabilised operator, so that the difference is the time error's.
    run beat-fixed-5e-4 beat_prm --set "time/time step=5e-4" --set "stabilisation/tau time step=1e-4"
    run beat-adaptive-bdf2 beat_prm "${adaptive[@]}" --set time/scheme=bdf2 --set "time/dt max=1e-3"
    run beat-adaptive-bdf2-dtmax8e-4 beat_prm "${adaptive[@]}" --set time/scheme=bdf2 --set "time/dt max=8e-4"
    run beat-adaptive-bdf2-dtmax7e-4 beat_prm "${adaptive[@]}" --set time/scheme=bdf2 --set "time/dt max=7e-4"
    # The reference's own time error (BDF1 is first order): the fixed beat at half its step.
    run beat-fixed-2.5e-4 beat_prm --set "time/time step=2.5e-4" --set "stabilisation/tau time step=1e-4"
  fi
done
# A held-out case keeps nothing from the report (its parts are patient-a's).
previous="$src/tests/validation/report.json"
[ -n "${ADAPTIVE_HELD_OUT:-}" ] && previous=""
/usr/bin/python3 "$src/tests/validation/fsi/adaptive_steps.py" "$work" $previous
