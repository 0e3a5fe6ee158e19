#!/usr/bin/env bash
# The machine: cores, CPU, memory and its STREAM triad bandwidth on 1 and 2 threads.
set -euo pipefail
build=$1 work=$2
mkdir -p "$work"
here=$(cd "$(dirname "$0")" && pwd)
gcc -O3 -march=native -fopenmp "$here/stream_triad.c" -o "$work/stream_triad"
one=$(OMP_NUM_THREADS=1 "$work/stream_triad")
two=$(OMP_NUM_THREADS=2 "$work/stream_triad")
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)
/usr/bin/python3 "$here/../bench_json.py" object "$work/bench.json" "cpu=$cpu" "cores=$(nproc)" \
  "memory_GiB=$(free -g | awk '/Mem:/{print $2}')" "stream_1_thread=$one" "stream_2_threads=$two"
best() { echo "$1" | sed 's/.*"best_GBs": \([0-9.]*\).*/\1/'; }
cat <<MD
## Machine

| | |
|---|---|
| CPU | $cpu |
| cores | $(nproc) |
| memory | $(free -g | awk '/Mem:/{print $2}') GiB |
| STREAM triad, 1 thread | $(best "$one") GB/s (best of 20, 768 MB arrays) |
| STREAM triad, 2 threads | $(best "$two") GB/s |

MD
