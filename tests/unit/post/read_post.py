"""Reads every output of pulmo-post with ParaView's own readers (paraview.simple) and
checks that the arrays are there with the right sizes.
Usage: pipeline/pvpython read_post.py POST N_POINTS N_CELLS N_WALL_POINTS N_STEPS"""
import csv
import glob
import os
import sys

from paraview import servermanager as sm
from paraview.simple import (CSVReader, PVDReader, UpdatePipeline, XDMFReader, XMLPolyDataReader,
                             XMLUnstructuredGridReader)
from paraview.vtk.numpy_interface import dataset_adapter as dsa

post, n_points, n_cells, n_wall, n_steps = sys.argv[1], *map(int, sys.argv[2:6])
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def fetch(reader, t=None):
    if t is None:
        UpdatePipeline(proxy=reader)
    else:
        UpdatePipeline(time=t, proxy=reader)
    return dsa.WrapDataObject(sm.Fetch(reader))


def arrays(data, names, rows, comps, where):
    for name, c in zip(names, comps):
        a = data.PointData[name]
        if not hasattr(a, "shape"):
            failures.append(f"{where}: no point array {name}")
            continue
        want = (rows,) if c == 1 else (rows, c)
        check(a.shape == want, f"{where}: {name} has shape {a.shape}, expected {want}")


# Volume fields (XDMF).
vol = XDMFReader(FileNames=[os.path.join(post, "volume.xdmf")])
vol.UpdatePipelineInformation()
times = list(vol.TimestepValues)
check(len(times) == n_steps, f"volume.xdmf: {len(times)} steps, expected {n_steps}")
for t in times[:2] + times[-1:]:
    d = fetch(vol, t)
    check(d.GetNumberOfPoints() == n_points and d.GetNumberOfCells() == n_cells,
          f"volume.xdmf t={t}: {d.GetNumberOfPoints()} points, {d.GetNumberOfCells()} cells")
    arrays(d, ["Q", "velocity_magnitude"], n_points, [1, 1], f"volume.xdmf t={t}")

# Wall shear stress series (PVD of .vtp) and the time-averaged indices.
wss = PVDReader(FileName=os.path.join(post, "wss.pvd"))
wss.UpdatePipelineInformation()
check(len(wss.TimestepValues) == n_steps, f"wss.pvd: {len(wss.TimestepValues)} steps")
d = fetch(wss, wss.TimestepValues[-1])
check(d.GetNumberOfPoints() == n_wall, f"wss.pvd: {d.GetNumberOfPoints()} wall points, expected {n_wall}")
arrays(d, ["WSS", "WSS_magnitude"], n_wall, [3, 1], "wss.pvd")
d = fetch(XMLPolyDataReader(FileName=[os.path.join(post, "wall", "wall-indices.vtp")]))
arrays(d, ["TAWSS", "OSI", "RRT", "WSS_time_average"], n_wall, [1, 1, 1, 3], "wall-indices.vtp")
osi = d.PointData["OSI"]
check(osi.min() >= 0 and osi.max() <= 0.5, f"OSI outside [0, 0.5]: {osi.min()} .. {osi.max()}")

# Q isosurfaces (PVD of .vtp), coloured by |u|.
iso = PVDReader(FileName=os.path.join(post, "q-isosurface.pvd"))
iso.UpdatePipelineInformation()
check(len(iso.TimestepValues) == n_steps, f"q-isosurface.pvd: {len(iso.TimestepValues)} steps")
nonempty = 0
for t in iso.TimestepValues:
    d = fetch(iso, t)
    if d.GetNumberOfPoints() > 0:
        nonempty += 1
        arrays(d, ["Q", "velocity_magnitude"], d.GetNumberOfPoints(), [1, 1], f"q-isosurface t={t}")
        q = d.PointData["Q"]
        check(abs(q - 300).max() < 1e-6 * 300, f"q-isosurface t={t}: Q not at the level 300 ({q.min()}..{q.max()})")
check(nonempty > 0, "every Q isosurface is empty")

# Snapshots at the image times (.vtu) and the landmark spheres.
snaps = sorted(glob.glob(os.path.join(post, "snapshots", "fields-*.vtu")))
check(len(snaps) >= 1, "no snapshots/*.vtu")
for s in snaps:
    d = fetch(XMLUnstructuredGridReader(FileName=[s]))
    check(d.GetNumberOfPoints() == n_points and d.GetNumberOfCells() == n_cells, f"{s}: wrong size")
    arrays(d, ["velocity", "pressure", "Q", "velocity_magnitude"], n_points, [3, 1, 1, 1], s)
d = fetch(XMLPolyDataReader(FileName=[os.path.join(post, "landmarks.vtp")]))
check(d.GetNumberOfPoints() > 0 and "LandmarkId" in d.PointData.keys(), "landmarks.vtp: no spheres")

# Tables, through ParaView's CSV reader.
for name, columns in [("control_volumes.csv", ["t", "p_upstream", "p_downstream", "p_jump", "dp_overall"]),
                      ("benchmarks.csv", ["t", "max_velocity_slice", "p_bifurcation"]),
                      ("boundaries.csv", ["t", "Q_inlet", "Q_outlet_lpa", "Fp_wall_x", "Fv_wall_z"]),
                      ("wss.csv", ["t", "wss_mean", "wss_max"]),
                      ("monitor.csv", ["t", "c", "ode_fluid"])]:
    table = sm.Fetch(CSVReader(FileName=[os.path.join(post, name)]))
    got = [table.GetColumnName(i) for i in range(table.GetNumberOfColumns())]
    for c in columns:
        check(c in got, f"{name}: no column {c} (has {got})")
    rows = table.GetNumberOfRows()
    check(rows == (n_steps if name != "monitor.csv" else rows), f"{name}: {rows} rows, expected {n_steps}")
with open(os.path.join(post, "valve_events.csv")) as f:
    events = list(csv.DictReader(f))
check(len(events) == 2 and events[0]["kind"] == "opening", f"valve_events.csv: {events}")

# Plots, images and the report.
for png in ["plots/pressure_jump.png", "plots/max_velocity_slice.png", "plots/p_bifurcation.png",
            "plots/flow_rates.png", "plots/opening_coefficient.png", "plots/fluid_stress_jump.png",
            "images/tawss.png", "images/osi.png"]:
    p = os.path.join(post, png)
    check(os.path.exists(p) and open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"{png} is not a PNG")
for kind in ["velocity", "pressure", "wss", "q"]:
    check(len(glob.glob(os.path.join(post, "images", kind + "-*.png"))) >= 1, f"no {kind} image")
report = open(os.path.join(post, "report.html")).read()
for needle in ["Case and provenance", "pulmo-post", "Interval averaged", "valve events", "images/q-"]:
    check(needle.lower() in report.lower(), f"report.html lacks '{needle}'")
for img in __import__("re").findall(r'src="([^"]+)"', report):
    check(os.path.exists(os.path.join(post, img)), f"report.html links a missing {img}")
check(os.path.exists(os.path.join(post, "report.html.provenance.json")), "no report.html.provenance.json")

print("pulmo-post outputs read by ParaView:", "FAIL" if failures else "ok")
for f in failures:
    print("  ", f)
sys.exit(1 if failures else 0)
