# Preview pictures of pulmo-synth outputs (ParaView offscreen):
#   xvfb-run -a pipeline/pvpython preprocess/synth/preview.py OUT.png SURFACE.vtp [LANDMARKS.json] [--open]
# Shows the surface from two sides; with landmarks.json, its points as spheres; for a
# valve template with --open, the open configuration (closed + OpenDisplacement) beside it.
import json
import sys

from paraview.simple import *  # noqa: F401,F403

out, surface = sys.argv[1], sys.argv[2]
rest = sys.argv[3:]
show_open = "--open" in rest
landmark_files = [a for a in rest if a.endswith(".json")]

reader = XMLPolyDataReader(FileName=[surface])
view = CreateRenderView()
view.ViewSize = [1400, 700]
view.Background = [1, 1, 1]
view.UseColorPaletteForBackground = 0
view.OrientationAxesVisibility = 1
display = Show(reader, view)
display.DiffuseColor = [0.85, 0.55, 0.55]
if show_open:
    warp = WarpByVector(Input=reader)
    warp.Vectors = ["POINTS", "OpenDisplacement"]
    move = Transform(Input=warp)
    move.Transform.Translate = [30, 0, 0]
    d2 = Show(move, view)
    d2.DiffuseColor = [0.55, 0.55, 0.85]
for f in landmark_files:
    lm = json.load(open(f))
    pts = lm["stent_vertices"] + lm["commissures"] + [lm["ring_plane"]["point"]]
    colours = [[1, 0, 0]] * 6 + [[0, 0, 1]] * 3 + [[0, 0.6, 0]]
    for p, c in zip(pts, colours):
        s = Sphere(Center=p, Radius=1.0)
        ds = Show(s, view)
        ds.DiffuseColor = c
view.ResetCamera()
Render(view)
SaveScreenshot(out, view, ImageResolution=[1400, 700])
cam = view.GetActiveCamera()
cam.Azimuth(90)
view.ResetCamera()
SaveScreenshot(out.replace(".png", "-side.png"), view, ImageResolution=[1400, 700])
