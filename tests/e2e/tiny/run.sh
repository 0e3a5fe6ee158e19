#!/usr/bin/env bash
# End-to-end test: a tiny synthetic patient through every stage of pipeline/stages.mk.
#   run.sh check|update SOURCE_DIR BIN_DIR WORK_DIR
# check:  run the pipeline, assert the key outputs (see tests/e2e/README.md), compare the
#         valve's c(t) with expected/c.csv under tolerances/c.csv.json.
# update: run the pipeline and store c(t) as expected/c.csv (prints what changed first);
#         run by hand (tests/e2e/README.md), and only for an intended change of c(t).
set -euo pipefail
mode=$1 src=$2 bin=$3 work=$4
here="$src/tests/e2e/tiny"
rm -rf "$work" && mkdir -p "$work"
say() { echo "e2e: $*"; }

# 1. the tiny patient (pulmo-synth), with the case's parameter files beside it
"$bin/pulmo-synth" artery --preset patient-a --prm "$here/synth.prm" -o "$work/tiny" -q
cp "$here"/case/*.prm "$work/tiny/"

# 2. every stage, through the same make graph as `make patient`
make --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$(dirname "$bin")" \
  CASE="$work/tiny" RES=demo NP=2 RUNS="$work/runs" patient
run="$work/runs/tiny/demo"

# 3. c(t) from the solver's monitor.csv, against the stored curve
/usr/bin/python3 - "$run/fsi/monitor.csv" "$work/c.csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
with open(sys.argv[2], "w") as f:
    f.write("t,c\n")
    for r in rows:
        f.write("%.9g,%.9g\n" % (float(r["t"]), float(r["c"])))
EOF
if [ "$mode" = update ]; then
  [ -f "$here/expected/c.csv" ] && { say "changes in c.csv:"; "$bin/pulmo-compare" "$work/c.csv" \
    "$here/expected/c.csv" --tolerances "$here/tolerances/c.csv.json" || true; }
  mkdir -p "$here/expected" && cp "$work/c.csv" "$here/expected/c.csv"
  say "stored $here/expected/c.csv"
  exit 0
fi
"$bin/pulmo-compare" "$work/c.csv" "$here/expected/c.csv" --tolerances "$here/tolerances/c.csv.json"

# 4. tags, cell counts, finite WSS, the report
/usr/bin/python3 "$here/check_outputs.py" "$run" "$here/bounds.json"
say "all checks passed"
