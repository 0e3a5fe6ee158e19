#!/usr/bin/env bash
# Regenerates the committed synthetic inputs with pulmo-synth:
#   data/cases/patient-a/, data/cases/patient-b/  (pulmo-synth artery --preset ...)
#   data/cases/tree/                              (pulmo-synth artery --preset tree)
#   data/valve/template.vtp                       (pulmo-synth valve)
# and deletes the *.used.prm and *.provenance.json sidecars it writes there: generated
# provenance is not committed (data/README.md; .gitignore ignores them).
# Usage: bash preprocess/synth/regenerate-data.sh [BUILD_DIR]   (default: build)
# Run from anywhere; it needs BUILD_DIR/bin/pulmo-synth (cmake --build BUILD_DIR --target pulmo-synth).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$top/$build ;; esac
synth=$build/bin/pulmo-synth
[ -x "$synth" ] || { echo "regenerate-data: $synth not found; build the pulmo-synth target first" >&2; exit 1; }
cd "$top"
written=()
for p in patient-a patient-b tree; do
  "$synth" artery --preset "$p" -o "data/cases/$p"
  for f in artery-open.stl artery-open.vtp landmarks.json truth.json; do written+=("data/cases/$p/$f"); done
done
mkdir -p data/valve
"$synth" valve -o data/valve/template.vtp
written+=(data/valve/template.vtp)
for f in "${written[@]}"; do rm -f "$f.used.prm" "$f.provenance.json"; done
echo "regenerate-data: wrote data/cases/patient-a, data/cases/patient-b, data/cases/tree, data/valve/template.vtp (sidecars removed)"
