#!/usr/bin/env bash
# The embedded tree case (data/cases/tree, 16 outlets down to 1.5 mm) through every stage at a
# resolution coarser than demo, from its STL alone: no landmarks.json (pulmo-landmarks finds
# them), no length unit (pulmo-surface infers mm), no valve or bifurcation parameter for
# pulmo-post; the case's own case.mk (Murray resistance outlets). Asserts what tests/e2e/README.md lists under e2e.tree.
#   run.sh SOURCE_DIR BIN_DIR WORK_DIR
set -euo pipefail
src=$1 bin=$2 work=$3
here="$src/tests/e2e/tree"
rm -rf "$work" && mkdir -p "$work/tree"
cp "$src/data/cases/tree/artery-open.stl" "$src/data/cases/tree/case.mk" "$here"/case/*.prm "$work/tree/"
make --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$(dirname "$bin")" CASE="$work/tree" RES=demo NP=2 \
  RUNS="$work/runs" patient
/usr/bin/python3 "$here/check_tree.py" "$work/runs/tree/demo" "$src/data/cases/tree/truth.json"
