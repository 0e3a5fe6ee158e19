#!/usr/bin/python3
"""pulmo-landmarks on the seven patients of issue 20, and the valve stages on its landmarks.

    seven_patients.py SOURCE_DIR BIN_DIR WORK_DIR [RESULTS.json]

For each patient: the capped surface (pulmo-surface, default remeshing), pulmo-landmarks on it,
the errors against truth.json's valve block (ring centre distance [mm], axis angle [deg],
commissure azimuth error [deg] where there are sinuses); then, as pipeline/stages.mk does at
RES=demo with the landmarks' ring plane, the demo surface (surface.demo.prm, remesh/valve_point
and valve_normal from OUR ring plane), pulmo-valve-place and pulmo-valve-open with
data/valve/template.vtp and their default parameter files. Writes RESULTS.json (default
WORK_DIR/results.json) and prints a Markdown table; exit 1 when a pass mark is missed:
ring centre within 1 mm, axis within 3 degrees, commissures within 5 degrees (sinuses only),
valve-place and valve-open exit 0, attachment line within 0.3 mm of the wall, no valve point
outside the lumen (largest signed distance <= 0).
"""
import json
import os
import subprocess
import sys
import time

import numpy as np

# The five generated patients: --preset patient-a with these artery/ settings, each with its own
# mesh/seed and landmarks/seed. L3 as the issue writes it (sinus_height=12, trunk_length=40) is
# refused by pulmo-synth: commissure_height (15) must lie below sinus_height + ring_offset (14),
# and trunk_length - sinus_height - ring_offset must be at least a trunk diameter (27 mm); L3
# therefore also sets commissure_height = 11.25 (the preset's 15/16 of the sinus height) and
# trunk_length = 41 (the shortest accepted).
GENERATED = [
    ("L1", "annulus_diameter=19 trunk_diameter=22 trunk_bend=10 rotation=0,0,0", 21, 22),
    ("L2", "annulus_diameter=27 trunk_diameter=30 trunk_bend=45 rotation=60,-20,15", 23, 24),
    ("L3", "sinus_bulge=1 sinus_height=12 commissure_height=11.25 trunk_length=41 rotation=-40,10,-30", 25, 26),
    ("L4", "sinus_bulge=0", 27, 28),
    ("L5", "rvot_length=25 bifurcation_angle=80 rotation=90,45,0", 29, 30),
]
MARKS = {"centre_mm": 1.0, "axis_deg": 3.0, "commissure_deg": 5.0, "attachment_mm": 0.3, "max_signed_mm": 0.0}


def synth_command(bindir, settings, mesh_seed, landmarks_seed, out):
    """pulmo-synth for one generated patient (--preset patient-a with its artery/ settings)."""
    cmd = [os.path.join(bindir, "pulmo-synth"), "artery", "-q", "--preset", "patient-a",
           "--set", "mesh/seed=%d" % mesh_seed, "--set", "landmarks/seed=%d" % landmarks_seed]
    for kv in settings.split():
        cmd += ["--set", "artery/" + kv]
    return cmd + ["-o", out]


def run(cmd, log):
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(log, "a") as f:
        f.write("$ " + " ".join(cmd) + "\n" + p.stdout + "\n")
    return p.returncode, time.time() - t0, p.stdout


def errors(lm, truth):
    v = truth["valve"]
    c = np.array(v["centre"])
    axis = np.array(v["axis"]) / np.linalg.norm(v["axis"])
    ref = np.array(v["angle_reference"])
    e1 = ref - ref.dot(axis) * axis
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    p = np.array(lm["ring_plane"]["point"])
    n = np.array(lm["ring_plane"]["normal"]) / np.linalg.norm(lm["ring_plane"]["normal"])
    comm = 0.0
    for q in lm["commissures"]:
        d = np.array(q) - c
        az = np.degrees(np.arctan2(d.dot(e2), d.dot(e1)))
        comm = max(comm, min(abs((az - t + 180) % 360 - 180) for t in v["commissure_angles_deg"]))
    return {
        "centre_mm": float(np.linalg.norm(p - c)),
        "centre_along_axis_mm": float((p - c).dot(axis)),
        "axis_deg": float(np.degrees(np.arccos(min(1.0, float(n.dot(axis)))))),
        "commissure_deg": float(comm),
    }


def facts(path):
    try:
        return json.load(open(path + ".provenance.json")).get("facts", {})
    except (OSError, ValueError):
        return {}


def main():
    src, bindir, work = sys.argv[1:4]
    out_json = sys.argv[4] if len(sys.argv) > 4 else os.path.join(work, "results.json")
    os.makedirs(work, exist_ok=True)
    b = lambda s: os.path.join(bindir, s)
    defaults = os.path.join(src, "data", "defaults")
    template = os.path.join(src, "data", "valve", "template.vtp")
    cases = [("patient-a", os.path.join(src, "data", "cases", "patient-a"), None),
             ("patient-b", os.path.join(src, "data", "cases", "patient-b"), None)]
    cases += [(name, os.path.join(work, name), (settings, ms, ls)) for name, settings, ms, ls in GENERATED]
    rows = []
    for name, case_dir, gen in cases:
        d = os.path.join(work, name)
        os.makedirs(d, exist_ok=True)
        log = os.path.join(d, "run.log")
        open(log, "w").close()
        row = {"patient": name, "settings": gen[0] if gen else "data/cases/" + name}
        if gen:
            rc, _, _ = run(synth_command(bindir, gen[0], gen[1], gen[2], d), log)
            if rc != 0:
                row["failure"] = "pulmo-synth exit %d" % rc
                rows.append(row)
                continue
        stl = os.path.join(case_dir, "artery-open.stl")
        truth = json.load(open(os.path.join(case_dir, "truth.json")))
        capped = os.path.join(d, "capped.vtp")
        rc, _, _ = run([b("pulmo-surface"), "-q", "-i", stl, "--length-unit", "mm", "-o", capped], log)
        lm_path = os.path.join(d, "landmarks.json")
        rc, secs, out = run([b("pulmo-landmarks"), "-i", capped, "-o", lm_path], log) if rc == 0 else (rc, 0, "")
        row["landmarks_exit"] = rc
        row["landmarks_s"] = round(secs, 2)
        if rc != 0:
            row["failure"] = "pulmo-landmarks exit %d: %s" % (rc, (out.strip().splitlines() or [""])[-1])
            rows.append(row)
            continue
        lm = json.load(open(lm_path))
        row["sinuses"] = bool(lm["sinus"]["detected"])
        row["lobe_ratio"] = lm["sinus"]["peak_lobe_ratio"]
        row.update({k: round(v, 3) for k, v in errors(lm, truth).items()})
        # The valve stages on these landmarks, at the demo resolution.
        point = ",".join("%.9g" % (1e-3 * v) for v in lm["ring_plane"]["point"])
        normal = ",".join("%.9g" % v for v in lm["ring_plane"]["normal"])
        demo = os.path.join(d, "surface.vtp")
        rc, _, _ = run([b("pulmo-surface"), "-q", "-i", stl, "--length-unit", "mm",
                        "--prm", os.path.join(defaults, "surface.demo.prm"),
                        "--set", "remesh/valve_point=" + point, "--set", "remesh/valve_normal=" + normal,
                        "-o", demo], log)
        row["demo_surface_exit"] = rc
        closed = os.path.join(d, "valve-closed.vtp")
        rc, _, _ = run([b("pulmo-valve-place"), "-q", "--template", template, "--artery", demo,
                        "--landmarks", lm_path, "--prm", os.path.join(defaults, "valve-place.prm"),
                        "-o", closed], log) if rc == 0 else (rc, 0, "")
        row["valve_place_exit"] = rc
        placement = facts(closed).get("placement", {})
        if placement:
            row["attachment_mm"] = round(1e3 * placement["max_attachment_wall_distance_m"], 4)
            row["max_signed_mm"] = round(1e3 * placement["max_signed_distance_m"], 4)
            row["folded_triangles"] = placement.get("folded_triangles")
        valve = os.path.join(d, "valve.vtp")
        rc, _, _ = run([b("pulmo-valve-open"), "-q", "--valve", closed, "--template", template, "--artery", demo,
                        "--prm", os.path.join(defaults, "valve-open.prm"), "-o", valve], log) \
            if row["valve_place_exit"] == 0 else (rc, 0, "")
        row["valve_open_exit"] = rc
        opening = facts(valve).get("opening", {})
        if "orifice_fraction" in opening:
            row["orifice_fraction"] = round(opening["orifice_fraction"], 3)
        rows.append(row)

    failures = []
    for r in rows:
        why = []
        if "failure" in r:
            why.append(r["failure"])
        else:
            if r["centre_mm"] > MARKS["centre_mm"]:
                why.append("ring centre %.2f mm" % r["centre_mm"])
            if r["axis_deg"] > MARKS["axis_deg"]:
                why.append("axis %.2f deg" % r["axis_deg"])
            if r["sinuses"] and r["commissure_deg"] > MARKS["commissure_deg"]:
                why.append("commissures %.2f deg" % r["commissure_deg"])
            for k in ("demo_surface_exit", "valve_place_exit", "valve_open_exit"):
                if r.get(k) != 0:
                    why.append("%s %s" % (k, r.get(k)))
            if r.get("attachment_mm", 1e9) > MARKS["attachment_mm"]:
                why.append("attachment %.3f mm" % r.get("attachment_mm", float("nan")))
            if r.get("max_signed_mm", 1e9) > MARKS["max_signed_mm"]:
                why.append("valve outside the lumen by %.3f mm" % r.get("max_signed_mm", float("nan")))
        r["pass"] = not why
        r["problems"] = why
        if why:
            failures.append(r["patient"])
    with open(out_json, "w") as f:
        json.dump({"pass_marks": MARKS, "patients": rows}, f, indent=2)

    print("| patient | sinuses (lobe ratio) | ring centre [mm] (along axis) | axis [deg] | commissures [deg] "
          "| valve-place | attachment-wall [mm] | max signed distance [mm] | valve-open | pulmo-landmarks [s] | pass |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "failure" in r and "centre_mm" not in r:
            print("| %s | %s | | | | | | | | | no |" % (r["patient"], r["failure"]))
            continue
        comm = "%.2f" % r["commissure_deg"] if r["sinuses"] else "(none: %.1f)" % r["commissure_deg"]
        print("| %s | %s (%.3f) | %.2f (%+.2f) | %.2f | %s | exit %s | %s | %s | exit %s | %.1f | %s |" % (
            r["patient"], "yes" if r["sinuses"] else "no", r["lobe_ratio"], r["centre_mm"],
            r["centre_along_axis_mm"], r["axis_deg"], comm, r.get("valve_place_exit"),
            "%.3f" % r["attachment_mm"] if "attachment_mm" in r else "-",
            "%.3f" % r["max_signed_mm"] if "max_signed_mm" in r else "-", r.get("valve_open_exit"),
            r["landmarks_s"], "yes" if r["pass"] else "NO: " + "; ".join(r["problems"])))
    print("results: " + out_json)
    if failures:
        print("pass marks missed: " + ", ".join(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
