#!/usr/bin/env bash
# Regenerates the committed synthetic inputs with pulmo-synth:
#   data/cases/patient-a/, data/cases/patient-b/  (pulmo-synth artery --preset ...)
#   data/valve/template.vtp                       (pulmo-synth valve)
# Usage: bash preprocess/synth/regenerate-data.sh [BUILD_DIR]   (default: build)
# Run from anywhere; it needs BUILD_DIR/bin/pulmo-synth (cmake --build BUILD_DIR --target pulmo-synth).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$top/$build ;; esac
synth=$build/bin/pulmo-synth
[ -x "$synth" ] || { echo "regenerate-data: $synth not found; build the pulmo-synth target first" >&2; exit 1; }
cd "$top"
for p in patient-a patient-b; do
  "$synth" artery --preset "$p" -o "data/cases/$p"
done
mkdir -p data/valve
"$synth" valve -o data/valve/template.vtp
echo "regenerate-data: wrote data/cases/patient-a, data/cases/patient-b, data/valve/template.vtp"
