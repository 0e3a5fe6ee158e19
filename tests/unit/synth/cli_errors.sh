#!/usr/bin/env bash
# pulmo-synth from the shell: bad parameters exit 1 with one clear line, and leave no output.
set -u
bin=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail=0
expect_error() {  # expect_error NEEDLE ARGS...
  local needle=$1; shift
  local msg rc
  msg=$("$bin/pulmo-synth" "$@" 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 1 ]; then echo "FAIL (exit $rc, expected 1): pulmo-synth $*"; fail=1; return; fi
  if ! grep -q -- "$needle" <<<"$msg"; then echo "FAIL (message lacks '$needle'): $msg"; fail=1; return; fi
  if [ "$(echo "$msg" | wc -l)" -ne 1 ]; then echo "FAIL (not one line): $msg"; fail=1; return; fi
  echo "ok: pulmo-synth $* -> $msg"
}
expect_error "trunk_diameter" artery --preset patient-a -o "$out/a" --set artery/trunk_diameter=-27
expect_error "rpa_diameter" artery --preset patient-a -o "$out/a" --set artery/rpa_diameter=30
expect_error "landmarks/noise" artery --preset patient-b -o "$out/a" --set landmarks/noise=12
expect_error "surface_noise" artery --preset patient-b -o "$out/a" --set mesh/surface_noise=3
expect_error "patient-z" artery --preset patient-z -o "$out/a"
# The tree: a narrowest branch under 1 mm, an outlet diameter under it, a grid too large.
expect_error "artery/generations = 6 with artery/split_ratio = 0.5" artery --preset tree -o "$out/a" \
  --set artery/generations=6 --set artery/split_ratio=0.5
expect_error "below the 1 mm minimum" artery --preset tree -o "$out/a" --set artery/generations=10
expect_error "artery/outlet_diameter" artery --preset tree -o "$out/a" --set artery/outlet_diameter=0.6
expect_error "million contour triangles" artery --preset tree -o "$out/a" --set artery/generations=7 \
  --set mesh/grid_spacing=0.1
expect_error "artery/generations" artery --preset tree -o "$out/a" --set artery/generations=11
expect_error "subcommand" tube -o "$out/a"
expect_error "annulus_radius" valve -o "$out/v.vtp" --set valve/annulus_radius=-2
if [ -n "$(ls -A "$out")" ]; then echo "FAIL: a failed run left output: $(ls -A "$out")"; fail=1; fi
"$bin/pulmo-synth" --help | grep -q "pulmo-synth artery" || { echo "FAIL: --help"; fail=1; }
"$bin/pulmo-synth" artery --print-parameters | grep -q "rpa_diameter" || { echo "FAIL: --print-parameters"; fail=1; }
for key in generations split_ratio outlet_diameter branch_length_ratio; do
  "$bin/pulmo-synth" artery --print-parameters | grep -q "set $key" || { echo "FAIL: --print-parameters lacks $key"; fail=1; }
done
exit $fail
