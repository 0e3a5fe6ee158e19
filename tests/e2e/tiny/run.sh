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

# 5. the stage graph: a changed valve-stage parameter reruns valve placement and
#    what follows only; a broken input stops the run at the stage that reads it, with that
#    stage's message, and the earlier stages' outputs stay.
graph() { make --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$(dirname "$bin")" \
  CASE="$work/tiny" RES=demo NP=2 RUNS="$work/runs" "$@" patient; }
sed 's/^\( *set smoothing_iterations *=\).*/\1 21/' "$src/data/defaults/valve-place.prm" > "$work/tiny/valve-place.prm"
cmp -s "$work/tiny/valve-place.prm" "$src/data/defaults/valve-place.prm" && { say "FAIL: no parameter changed"; exit 1; }
rerun=$(graph -n | grep -o 'bin/pulmo-[a-z-]*' | sed 's#bin/##' | sort -u | tr '\n' ' ')
[ "$rerun" = "pulmo-fsi pulmo-post pulmo-valve-open pulmo-valve-place " ] ||
  { say "FAIL: a valve-place parameter change reruns '$rerun', expected valve-place, valve-open, fsi, post"; exit 1; }
say "ok   a valve-place parameter change reruns only: $rerun"
rm "$work/tiny/valve-place.prm"
expect_stop() {  # expect_stop STAGE FILE: the run fails in STAGE naming FILE; earlier outputs kept
  local log="$work/broken-$1.log"
  if graph > "$log" 2>&1; then say "FAIL: the run went through with a broken $2"; exit 1; fi
  grep -q "^pulmo-$1: error: .*$(basename "$2")" "$log" ||
    { say "FAIL: no one-line pulmo-$1 message naming $(basename "$2"):"; tail -5 "$log"; exit 1; }
  say "ok   broken $(basename "$2") stops at pulmo-$1: $(grep "^pulmo-$1: error: " "$log" | head -1)"
}
cp "$work/tiny/landmarks.json" "$work/landmarks.good"
echo '{"unit": "mm", "ring_plane": {"point": [1, 2' > "$work/tiny/landmarks.json"
touch "$work/tiny/landmarks.json"
expect_stop valve-place "$work/tiny/landmarks.json"
for f in surface.vtp tet.vtu hex.vtu circulation/bc.csv; do
  [ -s "$run/$f" ] || { say "FAIL: $f of an earlier stage is gone"; exit 1; }
done
cp "$work/landmarks.good" "$work/tiny/landmarks.json"
head -c 300 "$work/tiny/artery-open.stl" > "$work/tiny/artery-open.stl.part"
mv "$work/tiny/artery-open.stl.part" "$work/tiny/artery-open.stl"
expect_stop surface "$work/tiny/artery-open.stl"
[ -s "$run/circulation/bc.csv" ] || { say "FAIL: circulation output gone"; exit 1; }
say "all checks passed"
