#!/usr/bin/env bash
# bench.sh BUILD_DIR WORK_DIR: the cost of the outlets' implicit coupling (issue 21). The
# tree case's demo mesh (data/cases/tree through pipeline/stages.mk up to tet2hex, reused when
# up to date), 2 ranks, a steady 300 Pa inlet, STEPS steps of 20 ms from rest (default 10):
#   - Murray resistance outlets (MATLRC operator, Woodbury-corrected SIMPLE, the default);
#   - pressure outlets replaying that run's outlet pressures (the same flow history);
#   - the same without the Woodbury correction (linear solver/outlet correction = false).
# Per run the medians over the steps after the first of assembly, preconditioner set-up,
# solve, GMRES iterations and solve time per iteration (report.py). Prints a Markdown
# section and writes WORK_DIR/bench.json.
set -euo pipefail
build=$(cd "$1" && pwd)
mkdir -p "$2"
work=$(cd "$2" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../../.." && pwd)
steps=${3:-10}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MAKEFLAGS= make -s --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$build" CASE="$src/data/cases/tree" RES=demo \
  RUNS="$work/runs" tet2hex > "$work/mesh.log" 2>&1
inputs="$work/runs/tree/demo"
rm -rf "$work/circulation"
"$build/bin/pulmo-circulation" --preset pulmo-thesis --set output/plot=false -q -o "$work/circulation"
resistance=$(python3 "$src/pipeline/outlet_models.py" resistance "$inputs/surface.quality.json" "$work/circulation/summary.json")
outlets=$(python3 "$src/pipeline/outlet_models.py" pressure "$inputs/surface.quality.json" | sed 's/p_in/300/; s/p_out/0/g')
end=$(python3 -c "print($steps * 0.02)")
run() {  # run NAME [--set ...]
  local name=$1; shift
  rm -rf "$work/$name"
  mpirun --oversubscribe -np 2 "$build/bin/pulmo-fsi" --mesh "$inputs/hex.vtu" --set valve/motion=none \
    --set "boundary conditions/pressure=$outlets" --set "time/time step=0.02" --set "time/end time=$end" \
    --set output/progress=false --set output/every=100000 --set "output/checkpoint every=100000" "$@" \
    -o "$work/$name" -q > "$work/$name.log" 2>&1
}
run resistance --set "boundary conditions/resistance=$resistance"
run resistance-uncorrected --set "boundary conditions/resistance=$resistance" --set "linear solver/outlet correction=false"
# pressure outlets replaying the resistance run's outlet pressures step by step (bc.csv columns
# p_k(t) = R_k Q_k(t)) with the same GMRES settings: the same flow history, so that the
# difference is the coupling's cost alone
replay=$(python3 "$src/tests/validation/outlets/replay_bc.py" "$work/resistance/monitor.csv" "$resistance" \
  "$work/replay-bc.csv")
run pressure --bc "$work/replay-bc.csv" --set "boundary conditions/pressure=inlet: 300; $replay" \
  --set "linear solver/petsc options=-ksp_pc_side right -ksp_norm_type unpreconditioned"
/usr/bin/python3 "$here/report.py" "$work" "$steps"
