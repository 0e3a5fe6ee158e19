#!/usr/bin/env bash
# The stage contract from the shell, on pulmo-compare (the one stage every build has):
# --help/--version/--print-parameters exit 0; bad input exits 1 with one line naming it.
set -u
bin=$1
fail=0
check() {  # check NAME EXPECTED_CODE COMMAND...
  local name=$1 want=$2; shift 2
  out=$("$@" 2>&1); code=$?
  if [ "$code" != "$want" ]; then echo "FAIL $name: exit $code, expected $want: $out"; fail=1; else echo "ok   $name"; fi
}
tmp=$(mktemp -d)
check help 0 "$bin/pulmo-compare" --help
check version 0 "$bin/pulmo-compare" --version
check missing-input 1 "$bin/pulmo-compare" "$tmp/none.vtp" "$tmp/none.vtp" --tolerances "$tmp/t.json"
lines=$(echo "$out" | wc -l)
[ "$lines" -eq 1 ] || { echo "FAIL missing-input printed $lines lines: $out"; fail=1; }
echo "$out" | grep -q "none.vtp' does not exist" || { echo "FAIL message does not name the file: $out"; fail=1; }
check unknown-option 1 "$bin/pulmo-compare" --bogus
check bad-set 1 "$bin/pulmo-compare" a b -t c --set nothing/here=1
printf 't,c\n0,1\n' > "$tmp/a.csv"
echo '{not json' > "$tmp/bad.json"
check bad-tolerance-json 1 "$bin/pulmo-compare" "$tmp/a.csv" "$tmp/a.csv" -t "$tmp/bad.json"
echo '{"fields": {"t": {"abs": 0}, "c": {"abs": 0}}}' > "$tmp/t.json"
check identical-csv 0 "$bin/pulmo-compare" "$tmp/a.csv" "$tmp/a.csv" -t "$tmp/t.json"
rm -rf "$tmp"
exit $fail
