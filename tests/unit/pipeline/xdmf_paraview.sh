#!/usr/bin/env bash
# Writes an XDMF series on NP ranks and reads it back with ParaView's own Python.
set -euo pipefail
exe=$1 np=$2
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../../.." && pwd)
tmp=$(mktemp -d)
mpirun --oversubscribe -np "$np" "$exe" "$tmp/run"
"$top/pipeline/pvpython" "$here/read_xdmf.py" "$tmp/run/fields.xdmf"
rm -rf "$tmp"
