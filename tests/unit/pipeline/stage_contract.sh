#!/usr/bin/env bash
# The stage contract from the shell: --help/--version/--print-parameters exit 0; a
# misspelled key, a wrong type, an out-of-range value and a missing input each exit 1
# with one line naming the problem, and no output file appears; numerical failure exits 3.
set -u
bin=$1
stage=$2
fail=0
tmp=$(mktemp -d)
# prm_get FILE... --get PATH: a value of a .prm file (pipeline/pulmo_prm.py, the scripts' one reader)
prm_get() { python3 "$(dirname "$0")/../../../pipeline/pulmo_prm.py" "$@"; }
check() {  # check NAME EXPECTED_CODE COMMAND...
  local name=$1 want=$2; shift 2
  out=$("$@" 2>&1); code=$?
  if [ "$code" != "$want" ]; then echo "FAIL $name: exit $code, expected $want: $out"; fail=1; else echo "ok   $name"; fi
}
one_line() {  # one_line NAME PATTERN: the last message is one line and contains PATTERN
  local lines; lines=$(printf '%s\n' "$out" | wc -l)
  [ "$lines" -eq 1 ] || { echo "FAIL $1: $lines lines: $out"; fail=1; }
  printf '%s' "$out" | grep -q -- "$2" || { echo "FAIL $1: message lacks '$2': $out"; fail=1; }
}
no_output() {
  if ls -A "$tmp/out" | grep -q .; then echo "FAIL $1: output left behind: $(ls -A "$tmp/out")"; fail=1; fi
}
mkdir -p "$tmp/out"
echo "data" > "$tmp/in.txt"
check help 0 "$stage" --help
printf '%s' "$out" | grep -q "physics/density" || { echo "FAIL help lists no parameters"; fail=1; }
check version 0 "$stage" --version
check print-parameters 0 "$stage" --print-parameters
printf '%s\n' "$out" > "$tmp/defaults.prm"
check defaults-read-back 0 "$stage" --prm "$tmp/defaults.prm" -i "$tmp/in.txt" -o "$tmp/out/a.txt"
[ -f "$tmp/out/a.txt.used.prm" ] && [ -f "$tmp/out/a.txt.provenance.json" ] || { echo "FAIL no provenance sidecars"; fail=1; }
grep -q '"sha256"' "$tmp/out/a.txt.provenance.json" || { echo "FAIL provenance without input hashes"; fail=1; }
check used-prm-read-back 0 "$stage" --prm "$tmp/out/a.txt.used.prm" -i "$tmp/in.txt" -o "$tmp/out/b.txt"
# --prm repeated: a case file over the defaults overrides only what it sets (pipeline/stages.mk)
printf 'subsection physics\n  set density = 1200\nend\n' > "$tmp/case.prm"
check two-prm-files 0 "$stage" --prm "$tmp/defaults.prm" --prm "$tmp/case.prm" --set time/steps=7 \
  -i "$tmp/in.txt" -o "$tmp/out/c.txt"
grep -q "1200" "$tmp/out/c.txt" || { echo "FAIL two-prm-files: the second file's density is not used: $(cat "$tmp/out/c.txt")"; fail=1; }
[ "$(prm_get "$tmp/out/c.txt.used.prm" --get time/steps)" = 7 ] &&
  [ "$(prm_get "$tmp/out/c.txt.used.prm" --get valve/mode)" = full-fsi ] ||
  { echo "FAIL two-prm-files: used.prm lost a value"; fail=1; }
check two-prm-files-reversed 0 "$stage" --prm "$tmp/case.prm" --prm "$tmp/defaults.prm" -i "$tmp/in.txt" -o "$tmp/out/d.txt"
grep -q "1060" "$tmp/out/d.txt" || { echo "FAIL two-prm-files-reversed: the last file does not win: $(cat "$tmp/out/d.txt")"; fail=1; }
printf 'subsection physics\n  set densty = 1200\nend\n' > "$tmp/case-typo.prm"
check second-prm-typo 1 "$stage" --prm "$tmp/defaults.prm" --prm "$tmp/case-typo.prm" -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line second-prm-typo "case-typo.prm:2: unknown parameter 'physics/densty'"
rm -f "$tmp"/out/c.txt* "$tmp"/out/d.txt*
rm -f "$tmp"/out/*

printf 'subsection physics\n  set densty = 1000\nend\n' > "$tmp/typo.prm"
check misspelled-key 1 "$stage" --prm "$tmp/typo.prm" -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line misspelled-key "typo.prm:2: unknown parameter 'physics/densty' (did you mean 'physics/density'?)"
no_output misspelled-key
printf 'subsection time\n  set steps = ten\nend\n' > "$tmp/type.prm"
check wrong-type 1 "$stage" --prm "$tmp/type.prm" -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line wrong-type "expected an integer"
no_output wrong-type
check out-of-range 1 "$stage" --set physics/density=-5 -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line out-of-range "out of range"
no_output out-of-range
check bad-choice 1 "$stage" --set valve/mode=ful-fsi -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line bad-choice "did you mean 'full-fsi'"
check missing-input 1 "$stage" -i "$tmp/nothing.txt" -o "$tmp/out/x.txt"
one_line missing-input "nothing.txt' does not exist"
no_output missing-input
check missing-prm 1 "$stage" --prm "$tmp/nothing.prm" -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line missing-prm "nothing.prm"
check unknown-option 1 "$stage" --bogus -i "$tmp/in.txt" -o "$tmp/out/x.txt"
check numerical-failure 3 "$stage" --set time/steps=13 -i "$tmp/in.txt" -o "$tmp/out/x.txt"
one_line numerical-failure "numerical failure: step 13 diverged"
no_output numerical-failure

# pulmo-compare follows the same contract.
check compare-missing 1 "$bin/pulmo-compare" "$tmp/none.vtp" "$tmp/none.vtp" --tolerances "$tmp/t.json"
one_line compare-missing "none.vtp' does not exist"
printf 't,c\n0,1\n' > "$tmp/a.csv"
echo '{not json' > "$tmp/bad.json"
check bad-tolerance-json 1 "$bin/pulmo-compare" "$tmp/a.csv" "$tmp/a.csv" -t "$tmp/bad.json"
echo '{"fields": {"t": {"abs": 0}, "c": {"abs": 0}}}' > "$tmp/t.json"
check identical-csv 0 "$bin/pulmo-compare" "$tmp/a.csv" "$tmp/a.csv" -t "$tmp/t.json"
printf 't,c\n0,2\n' > "$tmp/b.csv"
check differing-csv 1 "$bin/pulmo-compare" "$tmp/b.csv" "$tmp/a.csv" -t "$tmp/t.json"
rm -rf "$tmp"
exit $fail
