"""Reads Pulmo's XDMF time series with ParaView's own reader and checks what is there."""
import sys

from paraview import servermanager as sm
from paraview.simple import XDMFReader, UpdatePipeline
from paraview.vtk.numpy_interface import dataset_adapter as dsa

path = sys.argv[1]
reader = XDMFReader(FileNames=[path])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
assert len(times) == 2 and abs(times[1] - 0.1) < 1e-12, times
failures = []
for t in times:
    UpdatePipeline(time=t, proxy=reader)
    data = dsa.WrapDataObject(sm.Fetch(reader))
    if data.GetNumberOfPoints() != 7 ** 3 or data.GetNumberOfCells() != 6 ** 3:
        failures.append(f"t={t}: {data.GetNumberOfPoints()} points, {data.GetNumberOfCells()} cells")
    p = data.PointData["pressure"]
    u = data.PointData["velocity"]
    x = data.Points
    expected = x[:, 0] + 2 * x[:, 1] + 3 * x[:, 2] + t
    err = abs(p - expected).max()
    if err > 1e-12:
        failures.append(f"t={t}: pressure off by {err}")
    if u.shape != (343, 3) or abs(u[:, 0] - x[:, 1]).max() > 1e-12:
        failures.append(f"t={t}: velocity wrong, shape {u.shape}")
    volume = 0.0
print("read", path, "times", times, "FAIL" if failures else "ok")
for f in failures:
    print(" ", f)
sys.exit(1 if failures else 0)
