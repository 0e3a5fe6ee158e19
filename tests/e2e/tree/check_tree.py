"""Asserts the outputs of the e2e tree run (tests/e2e/README.md, e2e.tree).
usage: check_tree.py RUN_DIR TRUTH_JSON   (RUN_DIR = runs/tree/demo)"""
import csv
import json
import math
import os
import sys

run, truth = sys.argv[1], json.load(open(sys.argv[2]))
failures = []


def check(ok, what):
    print("e2e.tree: " + ("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def load(rel):
    return json.load(open(os.path.join(run, rel)))


def angle_deg(a, b):
    dot = sum(x * y for x, y in zip(a, b)) / math.hypot(*a) / math.hypot(*b)
    return math.degrees(math.acos(max(-1.0, min(1.0, abs(dot)))))


# landmarks found on the artery: the ring plane against the generator's (pulmo-landmarks'
# validated limits: 1 mm, 3 degrees)
found, exact = load("landmarks.json")["ring_plane"], truth["landmarks_exact"]["ring_plane"]
offset = math.dist(found["point"], exact["point"])
check(offset < 1.0, "ring centre %.2f mm from the truth (< 1 mm)" % offset)
tilt = angle_deg(found["normal"], exact["normal"])
check(tilt < 3.0, "ring normal %.2f degrees from the truth (< 3)" % tilt)

# caps: the inlet and 16 outlets, numbered by decreasing area, each one of the generator's
# openings (centre within 1 mm after remeshing, diameter within 10 %)
quality = load("surface.quality.json")
check(quality["length_unit_assumed"] == "mm", "length unit inferred: %s (mm)" % quality["length_unit_assumed"])
caps = sorted(quality["caps"], key=lambda c: c["tag"])
names = ["inlet"] + ["outlet_%d" % k for k in range(1, len(truth["boundaries"]))]
check([(c["tag"], c["name"]) for c in caps] == list(zip(range(2, 2 + len(names)), names)),
      "%d caps tagged inlet 2, outlet_1 3 ... outlet_16 18" % len(caps))
areas = [c["area_before_remeshing_m2"] for c in caps[1:]]
check(all(a >= b for a, b in zip(areas, areas[1:])), "outlets numbered by decreasing area")
worst_centre = worst_diameter = 0.0
for opening in truth["boundaries"]:
    cap = min(caps, key=lambda c: math.dist([1e3 * x for x in c["centroid_m"]], opening["centre"]))
    worst_centre = max(worst_centre, math.dist([1e3 * x for x in cap["centroid_m"]], opening["centre"]))
    worst_diameter = max(worst_diameter, abs(1e3 * cap["diameter_m"] / opening["diameter"] - 1))
check(worst_centre < 1.0, "every opening has its cap: centres within %.2f mm (< 1 mm)" % worst_centre)
check(worst_diameter < 0.10, "cap diameters within %.1f %% of the openings' (< 10 %%)" % (100 * worst_diameter))
fewest = quality["cells_across"]["fewest"]
check(fewest["cells_across"] >= 2.0, "fewest cells across a cap: %.2f (%s; >= 2 at 1 cell per radius)" % (
    fewest["cells_across"], fewest["name"]))

# meshing: four hexahedra per tetrahedron, every tag on the boundary, the predicted count
tet, hexes = load("tet.vtu.report.json"), load("hex.vtu.report.json")
check(hexes["active_cells"] == 4 * tet["tetrahedra"], "hexahedra %d = 4 x tetrahedra" % hexes["active_cells"])
check(sorted(int(t) for t in hexes["boundary_quads_per_tag"]) == list(range(1, 2 + len(names))),
      "hex boundary tags 1..%d" % (1 + len(names)))
predicted = quality["predicted_hexahedra"]
check(abs(predicted / hexes["active_cells"] - 1) < 0.15,
      "predicted hexahedra %.0f within 15 %% of the %d made" % (predicted, hexes["active_cells"]))
check(hexes["min_scaled_jacobian"] > 0, "min scaled Jacobian %.3f > 0" % hexes["min_scaled_jacobian"])

# fsi: every step converged, the valve opens, flow leaves through every outlet, mass balance
rows = list(csv.DictReader(open(os.path.join(run, "fsi", "monitor.csv"))))
check(len(rows) == 30, "fsi: %d steps (30)" % len(rows))
check(all(r["converged"] == "1" for r in rows), "fsi: every linear solve converged")
last = rows[-1]
check(float(last["c"]) > 0.05, "valve opening c = %.3f at %.3f s (> 0.05)" % (float(last["c"]), float(last["t"])))
outflows = [float(last["Q_outlet_%d" % k]) for k in range(1, len(names))]
check(min(outflows) > 0, "flow leaves through all %d outlets (smallest %.3g m^3/s)" % (len(outflows), min(outflows)))
summary = load("fsi/summary.json")
models = [summary["boundaries"]["outlet_%d" % k].get("model", {}) for k in range(1, len(names))]
check(all(m.get("kind") == "resistance" and m.get("R", 0) > 0 for m in models),
      "fsi: all %d outlets are Murray resistance outlets (data/cases/tree/case.mk)" % len(models))
r = [m.get("R", 0) for m in models]
areas_now = {c["name"]: c["area_m2"] for c in caps}
murray = [(areas_now["outlet_%d" % (k + 1)] / areas_now["outlet_1"]) ** -1.5 for k in range(len(r))]
check(max(abs(x / r[0] / y - 1) for x, y in zip(r, murray)) < 1e-4, "R_k / R_1 = (A_k / A_1)^(-3/2) on every outlet")
q_in = float(last["Q_inlet"])
imbalance = abs(q_in + sum(outflows) + float(last["Q_wall"])) / abs(q_in)
check(imbalance < 0.02, "mass balance: inflow - outflow %.2g of the inflow (< 2 %%)" % imbalance)

# post: no valve or bifurcation parameter given, wall indices and the valve's jump reported
post = load("post/post.json")
check(post["tawss_mean"] is not None and math.isfinite(post["tawss_mean"]) and post["tawss_mean"] > 0,
      "post: TAWSS mean %s Pa" % post["tawss_mean"])
check(isinstance(post["p_jump_peak"], (int, float)), "post: peak pressure jump across the valve %s Pa" % post["p_jump_peak"])
check(os.path.isfile(os.path.join(run, "post", "report.html")), "post: report.html written")

print("e2e.tree: " + ("all checks passed" if not failures else "%d check(s) FAILED" % len(failures)))
sys.exit(1 if failures else 0)
