"""Asserts the key outputs of the tiny end-to-end run (tests/e2e/README.md).
usage: check_outputs.py RUN_DIR BOUNDS_JSON   (RUN_DIR = runs/tiny/demo)"""
import csv, json, math, os, sys

run, bounds = sys.argv[1], json.load(open(sys.argv[2]))
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def within(name, value):
    lo, hi = bounds[name]
    check(lo <= value <= hi, f"{name} = {value} within [{lo}, {hi}]")


def load(rel):
    return json.load(open(os.path.join(run, rel)))


# surface: the caps and their tags (wall 1, inlet 2, outlets 3, 4)
caps = load("surface.quality.json")["caps"]
check(sorted((c["tag"], c["name"]) for c in caps) == [(2, "inlet"), (3, "outlet_1"), (4, "outlet_2")],
      f"surface caps {[(c['tag'], c['name']) for c in caps]} are inlet 2, outlet_1 3, outlet_2 4")

# tetrahedra, then four hexahedra per tetrahedron and three quadrilaterals per triangle
tet = load("tet.vtu.report.json")
within("tetrahedra", tet["tetrahedra"])
hexr = load("hex.vtu.report.json")
check(hexr["active_cells"] == 4 * tet["tetrahedra"],
      f"hexahedra {hexr['active_cells']} = 4 x tetrahedra {tet['tetrahedra']}")
check(hexr["boundary_quads"] == 3 * tet["boundary_triangles"],
      f"boundary quads {hexr['boundary_quads']} = 3 x boundary triangles {tet['boundary_triangles']}")
check(sorted(hexr["boundary_quads_per_tag"]) == ["1", "2", "3", "4"],
      f"hex boundary tags {sorted(hexr['boundary_quads_per_tag'])} are 1, 2, 3, 4")
within("hex_points", hexr["points"])
check(hexr["min_scaled_jacobian"] > 0, f"min scaled Jacobian {hexr['min_scaled_jacobian']} > 0")
check(abs(hexr["volume_m3"] - tet["volume_m3"]) <= 1e-9 * tet["volume_m3"] + 1e-15,
      "hex volume equals the tet volume")

# the solver: every step done, flow through the inlet finite
summary = load("fsi/summary.json")
within("fsi_steps", summary["steps"])
rows = list(csv.DictReader(open(os.path.join(run, "fsi/monitor.csv"))))
check(len(rows) == summary["steps"], f"monitor.csv has {len(rows)} rows for {summary['steps']} steps")
q_in = [float(r["Q_inlet"]) for r in rows]
check(all(math.isfinite(q) for q in q_in), "Q_inlet finite at every step")
opened = [float(r["Q_inlet"]) for r in rows if float(r["c"]) > 0]
check(bool(opened) and max(opened) < 0,
      "blood flows into the domain at the inlet at every step once the valve has started to open (Q_inlet < 0)")

# postprocessing: finite, positive WSS at every processed step, the report and its plots
wss = list(csv.DictReader(open(os.path.join(run, "post/wss.csv"))))
check(len(wss) >= 2, f"wss.csv has {len(wss)} processed steps")
for col in ("wss_mean", "wss_max"):
    vals = [float(r[col]) for r in wss]
    check(all(math.isfinite(v) and v >= 0 for v in vals), f"{col} finite and >= 0 at every step")
# WSS against its analytic order of magnitude: Poiseuille's 4 mu Q / (pi R^3) with the inflow
# Q of that step and the inlet's radius R. The real flow is developing and its branches are
# narrower, so the mean is a few times that and the peak (at the valve, the branch origins)
# an order more; bounds.json holds the ratios' ranges.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline"))
import pulmo_prm  # noqa: E402
mu = pulmo_prm.get_float(pulmo_prm.read(os.path.join(run, "fsi/fsi.used.prm")), "physics/viscosity")
r_inlet = 0.5 * next(c["diameter_m"] for c in caps if c["tag"] == 2)
for r in wss:
    t = float(r["t"])
    if t < float(rows[0]["t"]) - 1e-9:
        continue  # the initial state, before the first step: fluid at rest
    q = abs(float(min(rows, key=lambda m: abs(float(m["t"]) - t))["Q_inlet"]))
    tau = 4 * mu * q / (math.pi * r_inlet ** 3)
    within("wss_mean_over_poiseuille", float(r["wss_mean"]) / tau)
    within("wss_max_over_poiseuille", float(r["wss_max"]) / tau)
report = os.path.join(run, "post/report.html")
check(os.path.isfile(report) and os.path.getsize(report) > 1000, "post/report.html present")
plots = os.path.join(run, "post/plots")
check(os.path.isdir(plots) and any(f.endswith(".png") for f in os.listdir(plots)), "post/plots holds PNG plots")

if failures:
    print(f"e2e: {len(failures)} check(s) failed")
    sys.exit(1)
