#!/usr/bin/env bash
# no_absolute_paths.sh SOURCE_DIR: fails when a committed file holds the checkout's own
# absolute path, or when a file under data/ holds any absolute path of a machine (a
# calibration record or a provenance file copied from a run). A clone that is not a git
# checkout (a source tarball) has no list of committed files: skipped (exit 77).
set -uo pipefail
src=$1
top=$(git -C "$src" rev-parse --show-toplevel 2>/dev/null) || { echo "skipped: $src is not a git checkout"; exit 77; }
cd "$top" || exit 1
status=0
own=$(git grep -lF -- "$top" 2>/dev/null)
if [ -n "$own" ]; then
  echo "FAIL: committed files hold the checkout's path $top:"; echo "$own" | sed 's/^/  /'; status=1
fi
machine=$(git grep -nE '"/(work|root|home|tmp|mnt|opt|srv|Users)/' -- data 2>/dev/null)
if [ -n "$machine" ]; then
  echo "FAIL: files under data/ hold absolute paths of a machine:"; echo "$machine" | cut -c1-160 | sed 's/^/  /'; status=1
fi
[ $status -eq 0 ] && echo "ok: no committed file holds $top, and data/ holds no absolute path"
exit $status
