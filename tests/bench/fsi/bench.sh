#!/usr/bin/env bash
# pulmo-fsi benchmark (make bench; not a test): structured
# pipes at demo (~15 k hexahedra), half-thesis (~30 k) and thesis (~61 k, 260 k unknowns)
# resolution, thesis parameters (dt 1e-4, GMRES 1e-5 + SIMPLE), a pulsatile pressure drop,
# on 1 and 2 ranks; a moving valve on the thesis mesh (level-set share); the before/after
# table of the optimisations (each switched by a parameter); the element kernel's CPU time.
# Prints a Markdown section; writes WORK/bench.json. 28 min at load 12 on the 2 shared cores
# with 10 + 5 steps (2026-12-13, commit 7726920); the defaults (8 + 4 steps, a 300-step long run) aim at < 20 min.
# Usage: bench.sh BUILD_DIR WORK_DIR [STEPS]
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
mkdir -p "$work"
work=$(cd "$work" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
steps=${3:-8}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
uptime | sed 's/.*load average/load average/' > "$work/load.txt"

# STREAM triad: the machine bench's result when make bench has one, else measured here.
if [ -f "$work/../machine/bench.json" ]; then
  cp "$work/../machine/bench.json" "$work/stream.json"
else
  bash "$here/../machine/bench.sh" "$build" "$work/machine" > /dev/null
  cp "$work/machine/bench.json" "$work/stream.json"
fi
"$build/bin/fsi-kernel-bench" > "$work/kernel.json"
# The same kernel on both cores at once: how much a compute-bound stage can gain from the
# second core of this machine (it bounds the 1 -> 2 rank efficiency of assembly).
"$build/bin/fsi-kernel-bench" > "$work/kernel-pair-0.json" &
"$build/bin/fsi-kernel-bench" > "$work/kernel-pair-1.json"
wait

"$build/bin/fsi-pipe-mesh" "$work/demo.vtu" 8 4 80 0.012 0.08 > /dev/null
"$build/bin/fsi-pipe-mesh" "$work/half-thesis.vtu" 12 6 70 0.012 0.08 > /dev/null
"$build/bin/fsi-pipe-mesh" "$work/thesis.vtu" 16 8 80 0.012 0.08 > /dev/null
valve=0  # the valve case needs the valve library (fsi-disc-valve exists only with it)
if [ -x "$build/bin/fsi-disc-valve" ]; then
  "$build/bin/fsi-disc-valve" "$work/valve.vtp" 0.0125 0.04 > "$work/valve.txt"
  valve=1
fi
printf 't,c\n0,0\n0.01,1\n' > "$work/ramp.csv"

prm() {  # prm NAME STEPS MOTION [OUTPUT_EVERY CHECKPOINT_EVERY]
  cat > "$work/$1.prm" <<PRM
subsection time
  set time step = 1e-4
  set end time = $(awk "BEGIN{print $2*1e-4}")
end
subsection valve
  set motion = $3
  set opening table = $work/ramp.csv
end
subsection boundary conditions
  set wall = wall
  set pressure = inlet: 1000*sin(pi*t/0.3); outlet: 0
end
subsection output
  set every = ${4:-100000}
  set checkpoint every = ${5:-100000}
  set progress = false
end
PRM
}
prm none "$steps" none
prm short 4 none
prm valve "$steps" table
# A long run as a thesis systole runs (outputs every 100 steps, checkpoint every 500, the
# preconditioner rebuilt every 100 steps as data/defaults/fsi.thesis.prm says): its
# mean step, preconditioner rebuilds and outputs included, times 3500 is the systole.
long_steps=${BENCH_LONG_STEPS:-300}
prm long "$long_steps" none 100 500

runs="["
run() {  # run GROUP NAME MESH NP PRM LABEL [pulmo-fsi options...]
  local group=$1 name=$2 mesh=$3 np=$4 p=$5 label=$6
  shift 6
  rm -rf "$work/$name"
  /usr/bin/time -f "%M" -o "$work/rss-$name.txt" mpirun --oversubscribe -np "$np" "$build/bin/pulmo-fsi" \
    --mesh "$work/$mesh.vtu" --prm "$work/$p.prm" -o "$work/$name" -q "$@" > "$work/log-$name.txt" 2>&1
  [ "$runs" = "[" ] || runs+=","
  runs+="{\"group\": \"$group\", \"name\": \"$name\", \"mesh\": \"$mesh\", \"np\": $np, \"label\": \"$label\"}"
  echo "bench fsi: $name done" >&2
}
for mesh in demo half-thesis thesis; do
  for np in 1 2; do run scaling "$mesh-np$np" "$mesh" "$np" none ""; done
done
run long thesis-long-np2 thesis 2 long "" --set "linear solver/preconditioner rebuild every=100"  # as fsi.thesis.prm
if [ $valve -eq 1 ]; then
  run valve thesis-valve-np2 thesis 2 valve "" --valve "$work/valve.vtp"
  run valve thesis-valve-exact-np2 thesis 2 valve "" --valve "$work/valve.vtp" --set "valve/band shortcuts=false"
fi
# Before/after: every optimisation off, then switched on one by one (the last row is the default).
off_pc="linear solver/preconditioner rebuild every=1"
off_amg="linear solver/amg options="
off_ins="linear solver/direct matrix insertion=false"
off_x0="linear solver/extrapolated initial guess=false"
run ablation before thesis 2 short "before: PC rebuilt every step, hypre default AMG, MatSetValuesBlockedLocal" \
  --set "$off_pc" --set "$off_amg" --set "$off_ins" --set "$off_x0"
hmis="linear solver/amg options=-fieldsplit_1_pc_hypre_boomeramg_coarsen_type HMIS \
-fieldsplit_1_pc_hypre_boomeramg_interp_type ext+i -fieldsplit_1_pc_hypre_boomeramg_P_max 4 \
-fieldsplit_1_pc_hypre_boomeramg_strong_threshold 0.5"
run ablation amg thesis 2 short "+ BoomerAMG HMIS / ext+i / P_max 4 / threshold 0.5" --set "$off_pc" --set "$off_ins" \
  --set "$hmis" --set "$off_x0"
run ablation smoother thesis 2 short "+ aggressive coarsening on level 1, V(1,0) cycle of forward Gauss-Seidel" \
  --set "$off_pc" --set "$off_ins" --set "$off_x0"
run ablation reuse thesis 2 short "+ preconditioner reuse (rebuild every 20 steps or on need)" --set "$off_ins" \
  --set "$off_x0"
run ablation direct thesis 2 short "+ direct CSR insertion" --set "$off_x0"
run ablation extrapolate thesis 2 short "+ extrapolated initial guess (= after, all defaults)"
runs+="]"
echo "$runs" > "$work/runs.json"
# Schur approximations (issue 22): selfp (the default, thesis-np2 above), PCD and LSC on the
# thesis pipe, and all three on the patient-a demo's valve opening (dt = 4 ms, 0.15-0.25 s)
# where make demo has made its inputs. A run that stops is recorded, not fatal.
solver_runs="["
run_solver() {  # run_solver NAME CASE SCHUR [pulmo-fsi options...]
  local name=$1 case=$2 schur=$3 status=ok
  shift 3
  rm -rf "$work/$name"
  mpirun --oversubscribe -np 2 "$build/bin/pulmo-fsi" -o "$work/$name" -q \
    --set "linear solver/schur complement=$schur" "$@" > "$work/log-$name.txt" 2>&1 || status=stopped
  [ "$solver_runs" = "[" ] || solver_runs+=","
  solver_runs+="{\"name\": \"$name\", \"case\": \"$case\", \"schur\": \"$schur\", \"status\": \"$status\"}"
  echo "bench fsi: $name $status" >&2
}
for schur in selfp pcd lsc; do
  run_solver "solver-pipe-$schur" "thesis pipe, dt 1e-4 s, $steps steps" "$schur" --mesh "$work/thesis.vtu" --prm "$work/none.prm"
done
demo=$(cd "$here/../../.." && pwd)/runs/patient-a/demo
if [ -f "$demo/hex.vtu" ] && [ -f "$demo/valve.vtp" ] && [ -f "$demo/circulation/bc.csv" ]; then
  for schur in selfp pcd lsc; do
    run_solver "solver-demo-$schur" "patient-a demo, dt 4 ms, 0.15-0.25 s (valve opening)" "$schur" \
      --mesh "$demo/hex.vtu" --valve "$demo/valve.vtp" --bc "$demo/circulation/bc.csv" \
      --prm "$here/../../../data/defaults/fsi.demo.prm" \
      --set "boundary conditions/pressure=inlet: p_in; outlet_1: p_out; outlet_2: p_out" \
      --set "time/end time=0.25" --set "output/every=100000" --set "output/checkpoint every=100000"
  done
else
  echo "bench fsi: no patient-a demo inputs in $demo (make demo makes them); the demo's solver rows are left out" >&2
fi
solver_runs+="]"
echo "$solver_runs" > "$work/solver-runs.json"
# Matrix sizes of the Krylov solve (one step, thesis mesh, 2 ranks) for the byte model.
prm one 1 none
mpirun --oversubscribe -np 2 "$build/bin/pulmo-fsi" --mesh "$work/thesis.vtu" --prm "$work/one.prm" -o "$work/ksp-view" \
  -q -ksp_view -fieldsplit_1_pc_hypre_boomeramg_print_statistics 1 > "$work/ksp-view.txt" 2>&1 || true
/usr/bin/python3 "$here/report.py" "$work"
