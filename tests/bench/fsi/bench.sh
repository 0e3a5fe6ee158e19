#!/usr/bin/env bash
# pulmo-fsi benchmark (make bench; not a test): a straight pipe at about the thesis
# resolution (61 thousand hexahedra, 260 thousand unknowns), thesis parameters (dt 1e-4,
# GMRES 1e-5 + SIMPLE), a pulsatile pressure drop; 1 and 2 ranks. Prints a Markdown
# section; writes WORK/bench.json. Usage: bench.sh BUILD_DIR WORK_DIR [CORE RING LAYERS STEPS]
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
mkdir -p "$work"
core=${3:-16} ring=${4:-8} layers=${5:-80} steps=${6:-10}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$build/bin/fsi-pipe-mesh" "$work/pipe.vtu" "$core" "$ring" "$layers" 0.012 0.08 > "$work/mesh.txt"
cat > "$work/fsi.prm" <<PRM
subsection time
  set time step = 1e-4
  set end time = $(awk "BEGIN{print $steps*1e-4}")
end
subsection valve
  set motion = none
end
subsection boundary conditions
  set wall = wall
  set pressure = inlet: 1000*sin(pi*t/0.3); outlet: 0
end
subsection output
  set every = $steps
  set checkpoint every = 100000
  set progress = false
end
PRM
json="{\"mesh\": \"$(cat "$work/mesh.txt")\""
echo "## pulmo-fsi"
echo
echo "Pipe $(cat "$work/mesh.txt" | cut -d: -f2), $steps steps of dt = 1e-4 s, GMRES rtol 1e-5 + SIMPLE (fieldsplit schur selfp, jacobi / BoomerAMG)."
echo
echo "| ranks | s/step | assembly | level set | PC set-up | solve | output | GMRES its/step | peak RSS per rank (MB) |"
echo "|---|---|---|---|---|---|---|---|---|"
for np in 1 2; do
  out="$work/run-np$np"
  rm -rf "$out"
  /usr/bin/time -f "%M" -o "$work/rss-np$np.txt" mpirun --oversubscribe -np "$np" "$build/bin/pulmo-fsi" \
    --mesh "$work/pipe.vtu" --prm "$work/fsi.prm" -o "$out" -q > "$work/log-np$np.txt" 2>&1
  rss=$(tail -1 "$work/rss-np$np.txt")
  row=$(/usr/bin/python3 - "$out/summary.json" "$rss" "$np" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); m = s["mean_step_s"]
print("| %s | %.3f | %.3f | %.4f | %.3f | %.3f | %.3f | %.1f | %.0f |" % (sys.argv[3], m["total"], m["assembly"], m["level_set"],
      m["pc_setup"], m["solve"], m["output"], s["krylov_its_mean"], int(sys.argv[2]) / 1024.0))
PY
)
  echo "$row"
  json+=", \"np$np\": $(cat "$out/summary.json" | tr -d '\n')"
done
json+="}"
echo "$json" > "$work/bench.json"
echo
echo "Peak RSS is mpirun's child maximum (per process). Target (issue 7): <= 1 s/step with 2 ranks."
