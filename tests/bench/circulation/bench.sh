#!/usr/bin/env bash
# bench.sh BUILD_DIR WORK_DIR: one beat of regazzoni2020 at dt = 1e-4 (8000 RK4 steps),
# five times; the integration's own wall time comes from summary.json. Prints a
# Markdown section and writes WORK_DIR/bench.json.
set -euo pipefail
build=$1 work=$2
exe="$build/bin/pulmo-circulation"
mkdir -p "$work"
times=() process=()
for i in 1 2 3 4 5; do
  start=$(date +%s.%N)
  "$exe" --preset regazzoni2020 --set time/beats=1 --set output/plot=false -q -o "$work/run" > /dev/null
  end=$(date +%s.%N)
  process+=("$(echo "$end - $start" | bc -l)")
  times+=("$(grep -o '"integration_wall_s": [0-9.e-]*' "$work/run/summary.json" | awk '{print $2}')")
done
stats() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {printf "%.4f %.4f", a[1], a[int((NR+1)/2)]}'; }
read -r int_min int_median <<< "$(stats "${times[@]}")"
read -r proc_min proc_median <<< "$(stats "${process[@]}")"
steps_per_s=$(echo "8000 / $int_median" | bc -l)
cat <<MD
## circulation: one beat of the 0D model at dt = 1e-4 s

| what | min [s] | median [s] |
|---|---|---|
| RK4 integration of one beat (8000 steps, 12 states) | $int_min | $int_median |
| whole pulmo-circulation run (start, one beat, bc.csv, circulation.csv, summary.json) | $proc_min | $proc_median |

$(printf '%.0f' "$steps_per_s") RK4 steps per second (median).

MD
/usr/bin/python3 "$(dirname "$0")/../bench_json.py" object "$work/bench.json" \
  "one_beat_integration_s={\"min\": $int_min, \"median\": $int_median}" \
  "one_beat_process_s={\"min\": $proc_min, \"median\": $proc_median}" steps=8000 dt_s=1e-4
