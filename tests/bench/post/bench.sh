#!/usr/bin/env bash
# pulmo-post on a thesis-resolution-sized synthetic run: ~60k hexahedra (a 20 x 20 x 150
# hex pipe, 66,591 points), 100 output steps, images included. Target: under 2 minutes on
# 2 cores. Usage: bench.sh BUILD_DIR WORK_DIR; prints Markdown, writes WORK_DIR/bench.json.
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
rm -rf "$work" && mkdir -p "$work"
bin="$build/bin"
t0=$(date +%s.%N)
"$bin/post-synthetic-run" "$work/case" 20 150 100 > /dev/null
t1=$(date +%s.%N)
env -u DISPLAY "$bin/pulmo-post" --run "$work/case/run" -o "$work/post" --quiet
t2=$(date +%s.%N)
gen=$(echo "$t1 - $t0" | bc -l)
post=$(echo "$t2 - $t1" | bc -l)
cells=$((20 * 20 * 150))
images=$(ls "$work/post/images" | wc -l)
size=$(du -sm "$work/post" | cut -f1)
verdict=$(echo "$post < 120" | bc -l)
printf '## pulmo-post (postprocessing)\n\n'
printf '| mesh | output steps | images | pulmo-post wall time | target | output size |\n|---|---|---|---|---|---|\n'
printf '| %d hexahedra (synthetic pipe) | 100 | %d | %.1f s | < 120 s: %s | %d MB |\n\n' "$cells" "$images" "$post" \
  "$([ "$verdict" = 1 ] && echo met || echo MISSED)" "$size"
printf '(writing the synthetic run folder took %.1f s, not counted)\n\n' "$gen"
/usr/bin/python3 "$(dirname "$0")/../bench_json.py" object "$work/bench.json" hexahedra=$cells steps=100 \
  images=$images "wall_time_s=$(printf '%.2f' "$post")" target_s=120 \
  "met=$([ "$verdict" = 1 ] && echo true || echo false)" output_MB=$size
