#!/usr/bin/env bash
# calibration_reproducible.sh EXE DATA_DIR: reruns
#   pulmo-circulation --preset regazzoni2020 --calibrate DATA_DIR/pulmo-thesis.targets.json
# and checks that (1) every target is met at the periodic state, (2) the inversions lie
# within 2 ms of 0.1718 s and 0.4069 s, (3) each fitted parameter equals the shipped
# DATA_DIR/pulmo-thesis.prm within a relative 1e-3 (the optimiser is deterministic; the
# slack absorbs another compiler's rounding).
set -euo pipefail
exe=$1 data=$2
src=$(cd "$(dirname "$0")/../../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$exe" --preset regazzoni2020 --calibrate "$data/pulmo-thesis.targets.json" -o "$work" --set output/plot=false
python3 - "$work/calibration.json" "$work/summary.json" "$data/pulmo-thesis.prm" "$src/pipeline" <<'PY'
import json, sys
sys.path.insert(0, sys.argv[4])
import pulmo_prm  # the scripts' one .prm reader
cal = json.load(open(sys.argv[1]))
summary = json.load(open(sys.argv[2]))
shipped = {}
for key, value in pulmo_prm.read(sys.argv[3]).items():  # {'subsection/.../key': value}
    try:
        shipped[key] = float(value)
    except ValueError:
        pass  # booleans and texts: not fitted
failed = False
for t in cal['targets']:
    print(f"target {t['target']}: achieved {t['achieved']} -> {'met' if t['met'] else 'NOT MET'}")
    failed |= not t['met']
inv = summary['inversions']
for name, want in (('opening_s', 0.1718), ('closing_s', 0.4069)):
    got = inv[name]
    ok = got is not None and abs(got - want) <= 2e-3
    print(f"{name}: {got} (target {want} +- 0.002) {'ok' if ok else 'FAIL'}")
    failed |= not ok
for p in cal['parameters']:
    ref = shipped[p['key']]
    ok = abs(p['fitted'] - ref) <= 1e-3 * max(abs(ref), 1e-12)
    print(f"{p['key']}: fitted {p['fitted']:.8g}, shipped {ref:.8g} {'ok' if ok else 'DIFFERS'}")
    failed |= not ok
sys.exit(1 if failed else 0)
PY
