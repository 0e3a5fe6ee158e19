#!/usr/bin/env bash
# Installs what Pulmo needs from Debian 12, only the packages that are missing.
# ParaView's Python (python3-paraview) conflicts with python3-vtk9, which libvtk9-dev
# needs, so it is unpacked beside the tree (.deps/paraview-python) instead of installed;
# pipeline/pvpython runs it. Everything else is an ordinary apt package.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
packages=(
  build-essential cmake pkg-config git
  libvtk9-dev libcgal-dev libtet1.5-dev libeigen3-dev
  petsc-dev libopenmpi-dev openmpi-bin libhdf5-openmpi-dev
  libcli11-dev libfmt-dev nlohmann-json3-dev libmuparser-dev libgtest-dev
  gnuplot-nox xvfb xauth paraview python3-numpy python3-matplotlib python3-mpi4py python3-six
  chromium
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  "${as_root[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "deps: all ${#packages[@]} Debian packages present"
fi
pv="$top/.deps/paraview-python"
if [ ! -f "$pv/.complete" ]; then
  echo "deps: unpacking python3-paraview into $pv"
  rm -rf "$pv" && mkdir -p "$pv"
  ( cd "$top/.deps" && rm -f python3-paraview_*.deb && apt-get download -q python3-paraview )
  dpkg -x "$top"/.deps/python3-paraview_*.deb "$pv"
  touch "$pv/.complete"
fi
