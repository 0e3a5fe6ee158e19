#!/usr/bin/env bash
# SimVascular's aorta-iliac model (../shared/data, cm, capped, ModelFaceID) through the whole
# chain a user's own segmentation takes: pulmo-surface (caps dropped, two clips, radius
# sizing), pulmo-tetmesh, pulmo-tet2hex, pulmo-fsi with no valve (steady pressure drop), and
# pulmo-post with no valve or bifurcation parameter. Checks: every stage exits 0, mass is
# conserved, post.json has no valve and a bifurcation sphere, the report is written.
# A checkout without ../shared skips (exit 77): the surface is not redistributed with Pulmo.
#   run.sh SOURCE_DIR BIN_DIR WORK_DIR
set -euo pipefail
src=$1 bin=$2 work=$3
shared=$(cd "$src/.." && pwd)/shared
input="$shared/data/sv-demo-aorta-iliac/demo.vtp"
[ -f "$input" ] || { echo "sv-aorta-iliac: skipped: $input is absent (SimVascular's surfaces are not redistributed with Pulmo)"; exit 77; }
rm -rf "$work" && mkdir -p "$work"
say() { echo "sv-aorta-iliac: $*"; }
"$bin/pulmo-surface" -i "$input" --length-unit cm -o "$work/surface.vtp" -q \
  --set input/drop_cells_array=ModelFaceID --set input/drop_cell_values=3,4,5 \
  --set clip/planes=-0.0473,0.0448,-0.180,-0.0086,0.0078,-0.0196 \
  --set clip/branches=0.0180,0.0340,-0.080,0.0817,0.0508,-0.1995,0.1256 \
  --set caps/expected_ends=3 --set remesh/sizing=radius --set remesh/cells_per_radius=1.5
"$bin/pulmo-tetmesh" -i "$work/surface.vtp" -o "$work/tet.vtu" -q
"$bin/pulmo-tet2hex" -i "$work/tet.vtu" -o "$work/hex.vtu" -q
say "meshed: $(/usr/bin/python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['active_cells'])" "$work/hex.vtu.report.json") hexahedra"
mpirun --oversubscribe -np 2 "$bin/pulmo-fsi" --mesh "$work/hex.vtu" -o "$work/fsi" -q \
  --set valve/motion=none --set "boundary conditions/pressure=inlet: 100; outlet_1: 0; outlet_2: 0" \
  --set "time/time step=0.01" --set "time/end time=0.05" --set output/every=1 --set output/progress=false
"$bin/pulmo-post" --run "$work/fsi" --mesh "$work/hex.vtu" -o "$work/post" -q --set images/enabled=false
/usr/bin/python3 - "$work/fsi/summary.json" "$work/post/post.json" "$work/post/report.html" <<'PY'
import json, os, sys
summary, post, report = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), sys.argv[3]
flows = {k: v["flow_rate"] for k, v in summary["boundaries"].items() if k != "wall"}
net = sum(flows.values())
fail = []
if not flows["inlet"] < 0: fail.append("no inflow at the inlet: %g m^3/s" % flows["inlet"])
if abs(net) > 1e-3 * abs(flows["inlet"]): fail.append("mass not conserved: net outflow %g of %g" % (net, -flows["inlet"]))
if post["valve"] is not None: fail.append("post.json has a valve")
if post["bifurcation"] is None: fail.append("post.json has no bifurcation sphere (two outlets)")
if not os.path.getsize(report): fail.append("report.html is empty")
print("sv-aorta-iliac: inflow %.4g mL/s, outlets %s mL/s, net %.2g; bifurcation sphere at %s" % (
    -1e6 * flows["inlet"], ", ".join("%.4g" % (1e6 * flows[k]) for k in sorted(flows) if k != "inlet"), net,
    post["bifurcation"] and post["bifurcation"]["centre"]))
for f in fail: print("sv-aorta-iliac: FAIL: " + f)
sys.exit(1 if fail else 0)
PY
say "all checks passed"
