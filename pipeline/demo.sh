#!/usr/bin/env bash
# make demo: the whole pipeline on the embedded synthetic patient-a at demo resolution.
# The stage graph lives in pipeline/stages.mk; this script only runs, times and reports it.
#   pipeline/demo.sh [BUILD_DIR]      (BUILD_DIR/bin holds the pulmo-* executables)
# Environment: NP (ranks of the fsi stage, default 2), VALVE (e.g. full-fsi), RUNS.
set -euo pipefail
build=${1:-build}
top=$(cd "$(dirname "$0")/.." && pwd)
case "$build" in /*) ;; *) build="$top/$build" ;; esac
start=$(date +%s)
extra=()
[ -n "${VALVE:-}" ] && extra+=("VALVE=$VALVE")
[ -n "${RUNS:-}" ] && extra+=("RUNS=$RUNS")
echo "demo: patient-a, demo resolution, ${NP:-2} ranks; every stage prints '== [patient-a/demo HH:MM:SS] <stage>' as it starts"
make --no-print-directory -f "$top/pipeline/stages.mk" BUILD="$build" \
  CASE="$top/data/cases/patient-a" RES=demo NP="${NP:-2}" "${extra[@]}" patient
runs=${RUNS:-$top/runs}
echo "demo: finished in $(( $(date +%s) - start )) s"
echo "demo: report: $runs/patient-a/demo/post/report.html"
echo "demo: open in ParaView: $runs/patient-a/demo/fsi/fields.xdmf, post/wss.pvd, post/q-isosurface.pvd"
