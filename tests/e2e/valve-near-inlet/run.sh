#!/usr/bin/env bash
# pulmo-post where the automatic control volumes do not fit as placed: the tiny patient of
# tests/e2e/tiny with a 2 mm RVOT, so the valve sits about one inlet radius from the inlet
# and the upstream sphere, a valve radius upstream of the valve centre, reaches past the
# inlet. pulmo-post (no control-volume parameter) must move and shrink it to fit, exit 0
# and report the pressure jump across the valve.
#   run.sh SOURCE_DIR BIN_DIR WORK_DIR
set -euo pipefail
src=$1 bin=$2 work=$3
tiny="$src/tests/e2e/tiny"
rm -rf "$work" && mkdir -p "$work"
"$bin/pulmo-synth" artery --preset patient-a --prm "$tiny/synth.prm" --set artery/rvot_length=2 -o "$work/near" -q
cp "$tiny/case/surface.prm" "$tiny/case/fsi.prm" "$work/near/"
printf 'subsection images\n  set enabled = false\nend\n' > "$work/near/post.prm"
make --no-print-directory -f "$src/pipeline/stages.mk" BUILD="$(dirname "$bin")" CASE="$work/near" RES=demo NP=2 \
  RUNS="$work/runs" patient
/usr/bin/python3 - "$work/runs/near/demo/post/post.json" "$work/runs/near/demo/surface.quality.json" <<'PY'
import json, math, sys
post, quality = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
inlet = next(c for c in quality["caps"] if c["tag"] == 2)
valve, cv = post["valve"], post["control_volumes"]
gap = sum((a - b) * n for a, b, n in zip(valve["centre"], inlet["centroid_m"], valve["normal"]))
print("valve-near-inlet: valve centre %.1f mm from the inlet (inlet radius %.1f mm); upstream sphere at %.1f mm from "
      "the valve centre, radius %.1f mm; peak jump %s Pa" % (
          1e3 * gap, 0.5e3 * inlet["diameter_m"],
          1e3 * math.dist(cv["upstream"], valve["centre"]) if cv else float("nan"),
          1e3 * cv["radius"] if cv else float("nan"), post["p_jump_peak"]))
fail = []
if not gap < 1.5 * 0.5 * inlet["diameter_m"]: fail.append("the valve is not near the inlet (%.1f mm)" % (1e3 * gap))
if cv is None: fail.append("no control volumes")
if not isinstance(post["p_jump_peak"], (int, float)): fail.append("no pressure jump reported")
for f in fail: print("valve-near-inlet: FAIL: " + f)
sys.exit(1 if fail else 0)
PY
echo "valve-near-inlet: all checks passed"
