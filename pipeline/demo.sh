#!/usr/bin/env bash
# make demo: the whole pipeline on the embedded synthetic patient-a at demo resolution.
# The stage graph lives in pipeline/stages.mk; this script only reports and times it.
set -euo pipefail
build=${1:-build}
top=$(cd "$(dirname "$0")/.." && pwd)
start=$(date +%s)
if [ -f "$top/pipeline/stages.mk" ]; then
  make -f "$top/pipeline/stages.mk" BUILD="$build" CASE="$top/data/cases/patient-a" RES=demo patient
else
  echo "demo: no stage graph yet (pipeline/stages.mk); stages built:"
  ls "$build/bin"
fi
echo "demo: finished in $(( $(date +%s) - start )) s"
