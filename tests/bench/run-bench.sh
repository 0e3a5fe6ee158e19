#!/usr/bin/env bash
# make bench: runs every tests/bench/<area>/bench.sh and gathers their Markdown and JSON
# into tests/bench/report.md and report.json, with the machine described at the top.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
work="$here/work"; mkdir -p "$work"
report="$here/report.md"
{
  echo "# Pulmo benchmarks"
  echo
  echo "- date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "- machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/{print $2}') GiB"
  echo "- commit: $(git -C "$here" describe --always --dirty 2>/dev/null || echo unknown)"
  echo
} > "$report.tmp"
areas=()
for b in "$here"/*/bench.sh; do
  [ -f "$b" ] || continue
  area=$(basename "$(dirname "$b")")
  echo "bench: $area"
  bash "$b" "$build" "$work/$area" >> "$report.tmp"
  [ -f "$work/$area/bench.json" ] && areas+=("$area=@$work/$area/bench.json")
done
/usr/bin/python3 "$here/bench_json.py" object "$here/report.json.tmp" "${areas[@]}"
mv "$report.tmp" "$report"
mv "$here/report.json.tmp" "$here/report.json"
echo "bench: report in $report"
