#!/usr/bin/env bash
# Two-way 3D-0D coupling on patient-a at demo resolution (issue 23; make validate, never
# part of make test): the thesis's one-way run, two-way runs at dt = 4 ms and 1e-4 s over
# the systolic window 0.15-0.55 s, and four coupled beats at dt = 4 ms (--cycles 4, the
# volume balance and the change of V_RV between beats), one more beat with a tight
# valve-velocity solve; two_way.py compares them with the
# 0D model alone and writes two-way.json. Runs that finished are reused (delete the folder
# to rerun one); a run that stopped resumes from its checkpoint.
# Usage: two_way.sh BUILD_DIR [CASE]   Exit 77 (skipped) without the demo inputs.
set -euo pipefail
build=$(cd "$1" && pwd) case=${2:-patient-a}
here=$(cd "$(dirname "$0")" && pwd) src=$(cd "$(dirname "$0")/../../.." && pwd)
inputs="$src/runs/$case/demo" work="$build/tests/coupling-validation/$case"
for f in hex.vtu valve.vtp surface.quality.json circulation/circulation.used.prm circulation/bc.csv; do
  [ -f "$inputs/$f" ] || { echo "two_way: no $inputs/$f (make patient CASE=data/cases/$case first; skipped)"; exit 77; }
done
mkdir -p "$work"
read -r -a prms <<< "$(MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" print-prm STAGE=fsi \
  CASE="$src/data/cases/$case" RES=demo)"
args=(); for f in "${prms[@]}"; do args+=(--prm "$f"); done
quality="$inputs/surface.quality.json" circulation="$inputs/circulation/circulation.used.prm"
one_way=$(python3 "$src/pipeline/outlet_models.py" pressure "$quality")
two_way=$(python3 "$src/pipeline/outlet_models.py" pressure "$quality" --coupling two-way)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# run NAME ARGS...: pulmo-fsi into $work/NAME, skipped when its summary exists, resumed
# from its checkpoint when one is there.
run() {
  local name=$1; shift
  local out="$work/$name"
  [ -f "$out/summary.json" ] && { echo "two_way: $name reused"; return; }
  local restart=()
  if [ -f "$out/checkpoint/state.h5" ]; then
    rm -rf "$out.stopped"; mv "$out" "$out.stopped"; restart=(--restart "$out.stopped")
  fi
  echo "two_way: $name ($(date +%H:%M:%S))"
  mpirun --oversubscribe -np "${FSI_RANKS:-2}" "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" \
    --valve "$inputs/valve.vtp" "${args[@]}" --set output/progress=false "$@" "${restart[@]}" -o "$out" \
    > "$work/$name.log" 2>&1 || { echo "two_way: $name failed (see $work/$name.log)"; exit 1; }
}
coupled=(--set circulation/coupling=two-way --set "circulation/parameter file=$circulation"
         --set "boundary conditions/pressure=$two_way")
run one-way --bc "$inputs/circulation/bc.csv" --set "boundary conditions/pressure=$one_way"
run two-way-dt0.004 "${coupled[@]}"
run two-way-dt0.0001 "${coupled[@]}" --set "time/time step=1e-4" --set output/every=1000 \
  --set "output/checkpoint every=500"
run two-way-beats "${coupled[@]}" --set "time/end time=0.95" --cycles 4 --set output/every=50
# One beat with the valve-velocity solve as tight as the fluid's: what the volume balance
# owes to that solve's loose default tolerance (1e-2) while the valve moves.
run two-way-beat-tight-x1 "${coupled[@]}" --set "time/end time=0.95" --set output/every=50 \
  --set "valve/velocity solve tolerance=1e-5"
python3 "$here/two_way.py" --circulation "$inputs/circulation" --work "$work" --out "$work/two-way.json"
