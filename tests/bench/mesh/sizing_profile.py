"""Cell diameter of a hexahedral mesh by distance from the valve plane and near the
bifurcation (the thesis's "finest at the valve, coarsest at the bifurcation", 3.1).
Usage: pipeline/pvpython tests/bench/mesh/sizing_profile.py HEX.vtu CASE_DIR
(HEX.vtu written with --set output/cell_diameter_array=true; CASE_DIR holds
landmarks.json and truth.json of pulmo-synth, in mm). Prints a Markdown table and a JSON line."""
import json
import sys

import numpy as np
from paraview import servermanager as sm
from paraview.simple import XMLUnstructuredGridReader
from vtk.util.numpy_support import vtk_to_numpy

mesh, case = sys.argv[1], sys.argv[2]
landmarks = json.load(open(case + "/landmarks.json"))
truth = json.load(open(case + "/truth.json"))
p0 = np.array(landmarks["ring_plane"]["point"]) * 1e-3
n = np.array(landmarks["ring_plane"]["normal"])
n /= np.linalg.norm(n)
bif = np.array(truth["bifurcation"]["point"]) * 1e-3

reader = XMLUnstructuredGridReader(FileName=[mesh])
reader.UpdatePipeline()
grid = sm.Fetch(reader)
points = vtk_to_numpy(grid.GetPoints().GetData())
diam = vtk_to_numpy(grid.GetCellData().GetArray("CellDiameter"))
conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray())
offsets = vtk_to_numpy(grid.GetCells().GetOffsetsArray())
types = vtk_to_numpy(grid.GetCellTypesArray())
hexes = np.where(types == 12)[0]
centres = np.array([points[conn[offsets[c]:offsets[c + 1]]].mean(axis=0) for c in hexes])
d = diam[hexes]
corners = points[conn[offsets[hexes][:, None] + np.arange(8)[None, :]]]
edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
h = np.mean([np.linalg.norm(corners[:, a] - corners[:, b], axis=1) for a, b in edges], axis=0)
dist_valve = np.abs((centres - p0) @ n)
dist_bif = np.linalg.norm(centres - bif, axis=1)
rows = []
for lo, hi in [(0, 0.005), (0.005, 0.015), (0.015, 0.03), (0.03, 0.05), (0.05, 1)]:
    sel = (dist_valve >= lo) & (dist_valve < hi)
    if sel.any():
        rows.append((f"{lo*1e3:.0f}-{hi*1e3:.0f} mm from the valve plane", int(sel.sum()),
                     d[sel].mean(), d[sel].min(), d[sel].max(), h[sel].mean(), h[sel].max()))
sel = dist_bif < 0.01
if sel.any():
    rows.append(("within 10 mm of the bifurcation", int(sel.sum()), d[sel].mean(), d[sel].min(), d[sel].max(),
                 h[sel].mean(), h[sel].max()))
print("| region | hexahedra | mean diameter [mm] | min [mm] | max [mm] | mean hex edge h [mm] | max h [mm] |")
print("|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r[0]} | {r[1]} | {r[2]*1e3:.2f} | {r[3]*1e3:.2f} | {r[4]*1e3:.2f} | {r[5]*1e3:.2f} | {r[6]*1e3:.2f} |")
near = dist_valve < 0.005
print(json.dumps({"valve_band_mean_diameter_m": float(d[near].mean()) if near.any() else None,
                  "valve_band_mean_edge_m": float(h[near].mean()) if near.any() else None,
                  "bifurcation_mean_diameter_m": float(d[dist_bif < 0.01].mean()) if (dist_bif < 0.01).any() else None}))
