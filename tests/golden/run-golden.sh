#!/usr/bin/env bash
# run-golden.sh check|update STAGE CASE_DIR BIN_DIR OUT_DIR   (args may use {case} {out} {bin} {shared})
# check:  run the stage on the case, compare every listed output with expected/ under
#         its tolerance file; exit non-zero if any differs.
# update: run the stage, print what changed against the stored files, then store the new
#         outputs in expected/. `make golden-update` is the only caller of this mode.
set -euo pipefail
mode=$1 stage=$2 case_dir=$3 bin=$4 out=$5
[ -f "$case_dir/args" ] || { echo "golden: no args file in $case_dir"; exit 1; }
[ -f "$case_dir/outputs" ] || { echo "golden: no outputs file in $case_dir"; exit 1; }
# {shared}: the CI machine's ../shared/data beside the checkout (surfaces Pulmo may not
# redistribute); a clone without it skips such a case (exit 77, ctest SKIP_RETURN_CODE).
top=$(cd "$case_dir/../../../.." && pwd)
shared=$(cd "$top/.." && pwd)/shared
if grep -v '^#' "$case_dir/args" | grep -q '{shared}' && [ ! -d "$shared/data" ]; then
  echo "golden: skipped: $(basename "$case_dir") reads $shared/data (test surfaces that are not redistributed with Pulmo), which this checkout does not have"
  exit 77
fi
rm -rf "$out" && mkdir -p "$out"
args=$(sed -e "s#{case}#$case_dir#g" -e "s#{out}#$out#g" -e "s#{bin}#$bin#g" -e "s#{shared}#$shared#g" "$case_dir/args" | grep -v '^#' | tr '\n' ' ')
runner=()
if [ -f "$case_dir/np" ]; then
  runner=(mpirun --oversubscribe -np "$(cat "$case_dir/np")")
fi
echo "golden: ${runner[*]:-} $bin/pulmo-$stage $args"
eval "${runner[@]:-}" "\"$bin/pulmo-$stage\"" $args
status=0
while read -r output; do
  [ -z "$output" ] && continue
  tol="$case_dir/tolerances/$output.json"
  if [ "$mode" = update ]; then
    if [ -f "$case_dir/expected/$output" ]; then
      echo "golden: changes in $output against the stored file:"
      "$bin/pulmo-compare" "$out/$output" "$case_dir/expected/$output" --tolerances "$tol" || true
    else
      echo "golden: $output is new"
    fi
    mkdir -p "$(dirname "$case_dir/expected/$output")"
    cp "$out/$output" "$case_dir/expected/$output"
  else
    [ -f "$case_dir/expected/$output" ] || { echo "golden: no expected $output (run make golden-update STAGE=$stage CASE=$(basename "$case_dir"))"; status=1; continue; }
    "$bin/pulmo-compare" "$out/$output" "$case_dir/expected/$output" --tolerances "$tol" || status=1
  fi
done < "$case_dir/outputs"
exit $status
