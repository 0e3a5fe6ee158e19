#!/usr/bin/env bash
# pulmo-post's bad inputs from the shell: each exits 1 with one line naming the problem
# and leaves no output folder.
set -u
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
"$bin/post-synthetic-run" "$tmp" 6 12 3 poiseuille
quick=(--set images/enabled=false)
check() {  # check NAME PATTERN COMMAND...
  local name=$1 pattern=$2; shift 2
  out=$("$@" 2>&1); code=$?
  lines=$(printf '%s\n' "$out" | grep -c 'pulmo-post: error')
  if [ "$code" != 1 ]; then echo "FAIL $name: exit $code, expected 1: $out"; fail=1;
  elif [ "$lines" != 1 ] || ! printf '%s' "$out" | grep -q -- "$pattern"; then echo "FAIL $name: message: $out"; fail=1;
  elif [ -e "$tmp/post" ] || ls -a "$tmp" | grep -q partial; then echo "FAIL $name: output left behind"; fail=1;
  else echo "ok   $name: $(printf '%s\n' "$out" | grep 'pulmo-post: error')"; fi
}
check sphere-outside "outside the fluid domain" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" "${quick[@]}" \
  --set control_volumes/upstream_centre=0.5,0,0
check interval-outside "outside the run" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" "${quick[@]}" \
  --set steps/interval=1,2
check image-time-outside "outside the run" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" --set images/times=-1
check no-run-folder "does not exist" "$bin/pulmo-post" --run "$tmp/nothing" -o "$tmp/post" "${quick[@]}"
check bad-parameter "q_criterion/level" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" --set q_criterion/levl=3
printf 't,V_RV\n0,100\n0.8,100\n' > "$tmp/not-circulation.csv"
check not-circulation "not a pulmo-circulation circulation.csv" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" \
  "${quick[@]}" --circulation "$tmp/not-circulation.csv"
rm "$tmp/run/fields-000001.h5"
check missing-step "fields-000001.h5" "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" "${quick[@]}"
exit $fail
