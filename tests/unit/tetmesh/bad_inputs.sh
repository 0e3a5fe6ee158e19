#!/usr/bin/env bash
# pulmo-tetmesh and pulmo-tet2hex on inputs they must refuse: each exits 1 with one line
# naming the file and the problem, leaves no mesh behind, and (for surfaces TetGen cannot
# mesh) writes the offending triangles to the defects file.
#   bad_inputs.sh BIN_DIR MAKE_TEST_SURFACE
set -u
bin=$1 make=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect NAME CODE PATTERN COMMAND...
  local name=$1 want=$2 pattern=$3; shift 3
  out=$("$@" 2>&1); code=$?
  last=$(printf '%s\n' "$out" | tail -n 1)
  if [ "$code" != "$want" ]; then echo "FAIL $name: exit $code, expected $want: $out"; fail=1; return; fi
  if [ "$want" != 0 ] && ! printf '%s' "$last" | grep -q -- "$pattern"; then
    echo "FAIL $name: message lacks '$pattern': $last"; fail=1; return
  fi
  echo "ok   $name: ${last:0:160}"
}
for kind in tube open untagged crossing tube-in-mm; do "$make" "$kind" "$tmp/$kind.vtp" || exit 1; done
mkdir -p "$tmp/out"

expect tube 0 "" "$bin/pulmo-tetmesh" -i "$tmp/tube.vtp" -o "$tmp/out/tube-tet.vtu"
[ -f "$tmp/out/tube-tet.vtu.report.json" ] || { echo "FAIL no report beside the mesh"; fail=1; }
expect no-cell-entity-ids 1 "no cell array 'CellEntityIds'" \
  "$bin/pulmo-tetmesh" -i "$tmp/untagged.vtp" -o "$tmp/out/a.vtu"
expect open-surface 1 "is not closed" "$bin/pulmo-tetmesh" -i "$tmp/open.vtp" -o "$tmp/out/b.vtu"
[ -f "$tmp/out/b.defects.vtp" ] || { echo "FAIL open surface: no defects file"; fail=1; }
expect self-intersecting 1 "intersects itself" \
  "$bin/pulmo-tetmesh" -i "$tmp/crossing.vtp" -o "$tmp/out/c.vtu"
[ -f "$tmp/out/c.defects.vtp" ] || { echo "FAIL self-intersection: no defects file"; fail=1; }
expect tetgen-failure-diagnosed 1 "TetGen failed" \
  "$bin/pulmo-tetmesh" -i "$tmp/crossing.vtp" -o "$tmp/out/d.vtu" --set checks/self_intersections=false
[ -f "$tmp/out/d.defects.vtp" ] || { echo "FAIL TetGen failure: no defects file"; fail=1; }
expect mm-declared-as-m 1 "implausible" "$bin/pulmo-tetmesh" -i "$tmp/tube-in-mm.vtp" -o "$tmp/out/e.vtu"
expect wrong-tag-array 1 "no cell array 'ModelFaceID'" \
  "$bin/pulmo-tetmesh" -i "$tmp/tube.vtp" -o "$tmp/out/f.vtu" --set input/tag_array=ModelFaceID
# TetGen that does not finish in time is stopped and reported: the repository's synthetic Y
# (cm, ModelFaceID) with a very fine interior, which takes TetGen far longer than 1 s.
y=$(dirname "$0")/../../golden/inputs/synthetic-y-cm.vtp
expect tetgen-timeout 1 "did not finish within tetgen/timeout" timeout 60 "$bin/pulmo-tetmesh" -i "$y" \
  --length-unit cm --set input/tag_array=ModelFaceID --set "input/tag_map=1:1, 3:2, 4:3, 5:4" \
  --set sizing/factor=0.1 --set tetgen/timeout=1 -o "$tmp/out/t.vtu"
[ -e "$tmp/out/t.vtu" ] && { echo "FAIL output t.vtu left behind"; fail=1; }
for f in a b c d e f; do
  [ -e "$tmp/out/$f.vtu" ] && { echo "FAIL output $f.vtu left behind"; fail=1; }
done

# pulmo-tet2hex (when built): a good run, then a hexahedral mesh where tetrahedra are expected.
if [ -x "$bin/pulmo-tet2hex" ]; then
  expect tet2hex 0 "" "$bin/pulmo-tet2hex" -i "$tmp/out/tube-tet.vtu" -o "$tmp/out/tube-hex.vtu" \
    --msh "$tmp/out/tube-hex.msh"
  grep -q '^\$PhysicalNames' "$tmp/out/tube-hex.msh" || { echo "FAIL .msh without physical names"; fail=1; }
  expect hex-into-tet2hex 1 "is not a tetrahedral mesh" \
    "$bin/pulmo-tet2hex" -i "$tmp/out/tube-hex.vtu" -o "$tmp/out/g.vtu"
  expect surface-into-tet2hex 1 "expected a .vtu" "$bin/pulmo-tet2hex" -i "$tmp/tube.vtp" -o "$tmp/out/h.vtu"
  for f in g h; do
    [ -e "$tmp/out/$f.vtu" ] && { echo "FAIL output $f.vtu left behind"; fail=1; }
  done
fi
exit $fail
