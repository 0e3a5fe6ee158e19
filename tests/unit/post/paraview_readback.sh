#!/usr/bin/env bash
# pulmo-post on a synthetic run folder (images included, through xvfb-run), every output
# read back by ParaView's own Python.
set -euo pipefail
bin=$1
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin/post-synthetic-run" "$tmp" 8 24 6
env -u DISPLAY "$bin/pulmo-post" --run "$tmp/run" -o "$tmp/post" --quiet
# 9 x 9 points per section, 25 sections; 8 x 8 x 24 hexahedra; wall: 32 points per ring.
"$top/pipeline/pvpython" "$here/read_post.py" "$tmp/post" $((81 * 25)) $((64 * 24)) $((32 * 25)) 6
