#!/usr/bin/env bash
# pulmo-circulation from the shell: bad parameters exit 1 with one clear line and leave
# no output; a blow-up exits 3; presets drive --print-parameters; a one-beat run writes
# its four files and the provenance pair.
set -uo pipefail
exe=$1
src=$(cd "$(dirname "$0")/../../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
check_error() {  # expected_code expected_text args...
  local code=$1 text=$2; shift 2
  local out="$work/out-$RANDOM"
  "$exe" -o "$out" --set output/plot=false "$@" > "$work/log" 2>&1
  local got=$?
  if [ "$got" -ne "$code" ]; then echo "FAIL: $* exited $got, expected $code"; cat "$work/log"; fail=1; return; fi
  if ! grep -q -- "$text" "$work/log"; then echo "FAIL: $*: no '$text' in:"; cat "$work/log"; fail=1; return; fi
  if [ -e "$out/bc.csv" ] || [ -e "$out/summary.json" ]; then echo "FAIL: $*: left output behind"; fail=1; return; fi
  echo "ok: $* -> exit $got: $(grep -m1 'pulmo-circulation:' "$work/log")"
}
check_error 1 "valves/pulmonary/Rmin = 100000 is above valves/pulmonary/Rmax" --set valves/pulmonary/Rmin=1e5
check_error 1 "circuits/systemic/C_AR = 0 is not valid: a compliance must be positive" --set circuits/systemic/C_AR=0
check_error 1 "circuits/pulmonary/C_VEN = -1 is not valid" --set circuits/pulmonary/C_VEN=-1
check_error 1 "chambers/RV/EB = 0 is not valid" --set chambers/RV/EB=0
check_error 1 "time/period = 0 is not valid: the heartbeat period must be positive" --set time/period=0
check_error 1 "time/period = -1 is not valid" --set time/period=-1
check_error 1 "is longer than the period" --set chambers/LV/TC=0.6 --set chambers/LV/TR=0.5
check_error 1 "preset 'nope' is not a preset" --preset nope
check_error 1 "unknown parameter" --set valves/pulmonary/Rmn=1
check_error 3 "the model blew up" --set time/dt=0.02 --set time/adapt_substeps=false

# --preset sets the defaults that --print-parameters shows.
# (read back with pipeline/pulmo_prm.py, the scripts' one .prm reader)
if "$exe" --preset baseline --print-parameters > "$work/baseline.prm" &&
   [ "$(python3 "$src/pipeline/pulmo_prm.py" "$work/baseline.prm" --get chambers/LV/V0)" = 42 ]; then
  echo "ok: --preset baseline --print-parameters shows LV V0 = 42"
else echo "FAIL: --preset baseline --print-parameters"; fail=1; fi

# A one-beat run writes every output and the provenance pair.
out="$work/run"
if "$exe" --preset regazzoni2020 --set time/dt=1e-3 --set time/beats=1 -o "$out" > "$work/log" 2>&1; then
  for f in bc.csv circulation.csv summary.json pressures.png circulation.used.prm circulation.provenance.json; do
    [ -s "$out/$f" ] || { echo "FAIL: missing $f"; fail=1; }
  done
  head -1 "$out/bc.csv" | grep -q '^t,p_in,p_out,p_ven$' || { echo "FAIL: bc.csv header $(head -1 "$out/bc.csv")"; fail=1; }
  rows=$(($(wc -l < "$out/bc.csv") - 1))
  [ "$rows" -eq 801 ] || { echo "FAIL: bc.csv has $rows rows, expected 801"; fail=1; }
  # The used.prm reproduces the run.
  "$exe" --prm "$out/circulation.used.prm" -o "$work/again" --set output/plot=false > /dev/null 2>&1 \
    && cmp -s "$out/bc.csv" "$work/again/bc.csv" && echo "ok: circulation.used.prm reproduces bc.csv" \
    || { echo "FAIL: circulation.used.prm does not reproduce the run"; fail=1; }
else echo "FAIL: one-beat run"; cat "$work/log"; fail=1; fi

# --sweep writes the table and both figures.
if "$exe" --sweep valves/pulmonary/Rmax=1000,75006.2 --set time/dt=4e-4 -o "$work/sweep" > "$work/log" 2>&1; then
  for f in sweep.csv sweep.md sweep.json sweep-pressures.png sweep-inversions.png sweep.used.prm; do
    [ -s "$work/sweep/$f" ] || { echo "FAIL: sweep: missing $f"; fail=1; }
  done
  [ "$(grep -c '^| ' "$work/sweep/sweep.md")" -eq 3 ] && echo "ok: --sweep writes a two-row table and its figures" \
    || { echo "FAIL: sweep.md rows"; cat "$work/sweep/sweep.md"; fail=1; }
else echo "FAIL: --sweep"; cat "$work/log"; fail=1; fi

# --calibrate writes a preset that --prm reads back (a tiny fit: one parameter, 12 evaluations).
cat > "$work/targets.json" <<'JSON'
{"name": "tiny", "base_preset": "regazzoni2020",
 "parameters": [{"key": "chambers/RV/tC", "min": 0, "max": 0.2, "step": 0.05}],
 "targets": [{"kind": "opening", "value": 0.15, "tolerance": 0.01}],
 "optimiser": {"max_evaluations": 12, "restarts": 0}}
JSON
if "$exe" --calibrate "$work/targets.json" --set time/dt=4e-4 --set output/plot=false -o "$work/cal" > "$work/log" 2>&1 \
   && [ -s "$work/cal/tiny.prm" ] && [ -s "$work/cal/calibration.json" ] \
   && "$exe" --prm "$work/cal/tiny.prm" --set output/plot=false -o "$work/cal-again" > /dev/null 2>&1; then
  echo "ok: --calibrate writes tiny.prm and calibration.json, and --prm reads the preset back"
else echo "FAIL: --calibrate"; cat "$work/log"; fail=1; fi
check_error 1 "the targets are fitted from preset 'regazzoni2020'" --preset baseline --calibrate "$work/targets.json"
exit $fail
