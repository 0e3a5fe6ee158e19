#!/usr/bin/env bash
# Writes tests/golden/inputs/synthetic-y-cm.vtp: a capped Y bifurcation as a vascular
# modelling tool exports it, made by Pulmo itself so that the repository can carry it
# (the SimVascular surfaces of ../shared/data cannot be redistributed): the coarse
# synthetic patient-b of tests/golden/synth/artery-coarse (trunk and two branches),
# capped and remeshed to 2.5 mm by pulmo-surface, then written in centimetres, with no
# LengthUnit field, and its CellEntityIds renamed to SimVascular's ModelFaceID numbering
# (1 wall, 3 inflow, 4 and 5 outlets), so the golden cases that read it go through the
# same code paths as the SimVascular ones: a unit given on the command line, caps dropped
# by a cell array, ids mapped by a table.
# Usage: bash tests/golden/inputs/make-synthetic-y-cm.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=$(cd "$1" && pwd)/bin
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$bin/pulmo-synth" artery --preset patient-b --set mesh/grid_spacing=0.75 --set mesh/target_triangles=4000 \
  -o "$work/synth" -q
"$bin/pulmo-surface" -i "$work/synth/artery-open.stl" --length-unit mm --set remesh/edge_length=0.0025 \
  -o "$work/capped.vtp" -q
/usr/bin/python3 - "$work/capped.vtp" "$here/synthetic-y-cm.vtp" <<'PY'
import sys
import vtk
reader = vtk.vtkXMLPolyDataReader()
reader.SetFileName(sys.argv[1])
reader.Update()
surface = vtk.vtkPolyData()
surface.DeepCopy(reader.GetOutput())
points = surface.GetPoints()
for i in range(points.GetNumberOfPoints()):
    points.SetPoint(i, [100.0 * x for x in points.GetPoint(i)])  # m -> cm
tags = surface.GetCellData().GetArray("CellEntityIds")
ids = vtk.vtkIntArray()
ids.SetName("ModelFaceID")
ids.SetNumberOfTuples(tags.GetNumberOfTuples())
sv_id = {1: 1, 2: 3, 3: 4, 4: 5}  # wall, inlet, outlets in pulmo-surface's order (largest first)
for c in range(tags.GetNumberOfTuples()):
    ids.SetValue(c, sv_id[int(tags.GetTuple1(c))])
cd = surface.GetCellData()
cd.Initialize()
cd.AddArray(ids)
surface.GetPointData().Initialize()
surface.SetFieldData(vtk.vtkFieldData())  # no LengthUnit, like a SimVascular model
writer = vtk.vtkXMLPolyDataWriter()
writer.SetFileName(sys.argv[2])
writer.SetDataModeToBinary()
writer.SetInputData(surface)
writer.Write()
print("wrote %s: %d points, %d triangles (cm, ModelFaceID 1 wall, 3 inflow, 4 and 5 outlets)"
      % (sys.argv[2], surface.GetNumberOfPoints(), surface.GetNumberOfCells()))
PY
