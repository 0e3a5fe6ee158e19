#!/usr/bin/env python3
"""Meshing a large synthetic tree with no option set: pulmo-synth's tree preset with enough
generations for 90 or more outlets and 150,000 or more triangles, then pulmo-surface (the
demo preset: radius sizing, the valve band at the landmarks' ring plane), pulmo-tetmesh and
pulmo-tet2hex, each timed (wall clock) with its peak memory (GNU time's maximum resident
set size). Targets: the surface stage under 60 s; at most 300,000 predicted hexahedra;
tetmesh and tet2hex under 10 minutes and 8 GB together.

    python3 tree_bench.py BUILD_DIR WORK_DIR [GENERATIONS] [TRIANGLES]

Prints a Markdown section; writes WORK_DIR/tree.json (json module, never by hand).
"""
import json
import os
import subprocess
import sys


def timed(command, log):
    """Runs `command` under GNU time; returns (wall seconds, peak resident set size in MB)."""
    stats = log + ".time"
    with open(log, "w") as out:
        subprocess.run(["/usr/bin/time", "-f", "%e %M", "-o", stats] + command, stdout=out, stderr=subprocess.STDOUT,
                       check=True)
    wall, rss_kb = open(stats).read().split()[-2:]
    return float(wall), float(rss_kb) / 1024.0


def ring_plane_flags(landmarks_file):
    """pipeline/stages.mk's valve plane: the landmarks' ring plane, in metres."""
    lm = json.load(open(landmarks_file))
    scale = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}[lm["unit"]]
    point = ",".join(repr(scale * x) for x in lm["ring_plane"]["point"])
    normal = ",".join(repr(x) for x in lm["ring_plane"]["normal"])
    return ["--set", "remesh/valve_point=" + point, "--set", "remesh/valve_normal=" + normal]


def main():
    build, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    generations = sys.argv[3] if len(sys.argv) > 3 else "7"
    triangles = sys.argv[4] if len(sys.argv) > 4 else "160000"
    top = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    binary = os.path.join(build, "bin")
    os.makedirs(work, exist_ok=True)
    case = os.path.join(work, "tree")
    r = {"generations": int(generations), "target_triangles": int(triangles)}
    r["synth_s"], r["synth_mb"] = timed(
        [os.path.join(binary, "pulmo-synth"), "artery", "--preset", "tree", "--set", "artery/generations=" + generations,
         "--set", "mesh/target_triangles=" + triangles, "-o", case], os.path.join(work, "synth.log"))
    truth = json.load(open(os.path.join(case, "truth.json")))
    r["outlets"] = len(truth["boundaries"]) - 1
    surface, tet, hexes = (os.path.join(work, f) for f in ("surface.vtp", "tet.vtu", "hex.vtu"))
    r["surface_s"], r["surface_mb"] = timed(
        [os.path.join(binary, "pulmo-surface"), "-i", os.path.join(case, "artery-open.stl"),
         "--prm", os.path.join(top, "data", "defaults", "surface.demo.prm")] +
        ring_plane_flags(os.path.join(case, "landmarks.json")) + ["-o", surface], os.path.join(work, "surface.log"))
    quality = json.load(open(os.path.join(work, "surface.quality.json")))
    r["input_triangles"] = quality["input_triangles"]
    r["predicted_hexahedra"] = quality["predicted_hexahedra"]
    r["narrowest_outlet"] = quality["cells_across"]["narrowest"]
    r["fewest_cells_across"] = quality["cells_across"]["fewest"]
    r["volume_change_by_remeshing_rel"] = quality["volume_change_by_remeshing_rel"]
    r["length_unit_assumed"] = quality["length_unit_assumed"]
    r["tetmesh_s"], r["tetmesh_mb"] = timed(
        [os.path.join(binary, "pulmo-tetmesh"), "-i", surface, "--prm", os.path.join(top, "data", "defaults", "tetmesh.prm"),
         "-o", tet], os.path.join(work, "tetmesh.log"))
    r["tet2hex_s"], r["tet2hex_mb"] = timed(
        [os.path.join(binary, "pulmo-tet2hex"), "-i", tet, "--prm", os.path.join(top, "data", "defaults", "tet2hex.prm"),
         "-o", hexes], os.path.join(work, "tet2hex.log"))
    report = json.load(open(hexes + ".report.json"))
    r["hexahedra"] = report["active_cells"]
    r["tetrahedra"] = json.load(open(tet + ".report.json"))["tetrahedra"]
    r["targets"] = {"surface_under_60_s": r["surface_s"] < 60,
                    "predicted_at_most_300000": r["predicted_hexahedra"] <= 300000,
                    "tetmesh_tet2hex_under_600_s": r["tetmesh_s"] + r["tet2hex_s"] < 600,
                    "tetmesh_tet2hex_under_8_GB": max(r["tetmesh_mb"], r["tet2hex_mb"]) < 8192}
    with open(os.path.join(work, "tree.json"), "w") as f:
        json.dump(r, f, indent=1)
    n = r["narrowest_outlet"]
    print("### A %d-outlet tree of %s triangles (pulmo-synth --preset tree, generations %d), demo preset\n" % (
        r["outlets"], format(r["input_triangles"], ","), r["generations"]))
    print("| stage | wall [s] | peak memory [MB] | result |")
    print("|---|---|---|---|")
    print("| pulmo-synth | %.1f | %.0f | %d outlets |" % (r["synth_s"], r["synth_mb"], r["outlets"]))
    print("| pulmo-surface | %.1f | %.0f | %s predicted hexahedra; narrowest outlet %s (%.2f mm): %.1f cells across |" % (
        r["surface_s"], r["surface_mb"], format(round(r["predicted_hexahedra"]), ","), n["name"],
        1e3 * n["diameter_m"], n["cells_across"]))
    print("| pulmo-tetmesh | %.1f | %.0f | %s tetrahedra |" % (r["tetmesh_s"], r["tetmesh_mb"], format(r["tetrahedra"], ",")))
    print("| pulmo-tet2hex | %.1f | %.0f | %s hexahedra |" % (r["tet2hex_s"], r["tet2hex_mb"], format(r["hexahedra"], ",")))
    print()
    print("Targets: " + ", ".join("%s %s" % (k.replace("_", " "), "yes" if v else "**no**") for k, v in r["targets"].items()))
    print()


if __name__ == "__main__":
    main()
