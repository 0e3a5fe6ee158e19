#!/usr/bin/python3
"""bench.sh's three tree runs as a Markdown section (stdout) and WORK/bench.json.

Usage: report.py WORK_DIR STEPS. Medians over the steps after the first (which builds the
preconditioner and, with the Woodbury correction, W = P^-1 U)."""
import csv
import json
import os
import statistics
import sys

work, steps = sys.argv[1], int(sys.argv[2])
RUNS = [("pressure", "pressure outlets replaying the resistance run's outlet pressures"),
        ("resistance", "resistance outlets, Woodbury-corrected SIMPLE (default)"),
        ("resistance-uncorrected", "resistance outlets, SIMPLE without the correction")]
out, lines = {}, []
for name, label in RUNS:
    s = json.load(open(os.path.join(work, name, "summary.json")))
    rows = list(csv.DictReader(open(os.path.join(work, name, "monitor.csv"))))[1:]
    med = {c: statistics.median(float(r[c]) for r in rows) for c in ("assembly_s", "pc_setup_s", "solve_s", "krylov_its", "step_s")}
    med["solve_s_per_iteration"] = statistics.median(float(r["solve_s"]) / max(1, int(r["krylov_its"])) for r in rows)
    out[name] = {"label": label, "median": med, "krylov_its_mean": s["krylov_its_mean"], "cells": s["cells"],
                 "unknowns": s["unknowns"], "ranks": s["ranks"], "preconditioner_builds": s["preconditioner_builds"],
                 "first_step_s": float(list(csv.DictReader(open(os.path.join(work, name, "monitor.csv"))))[0]["step_s"])}
outlets = len([k for k in json.load(open(os.path.join(work, "resistance", "summary.json")))["boundaries"]
               if k.startswith("outlet")])
first = out["resistance"]
lines += ["## outlets: the cost of implicit resistance outlets (the tree case, %d outlets)" % outlets, "",
          "Demo mesh of data/cases/tree (%d hexahedra, %d unknowns), 2 ranks, 300 Pa steady inlet, %d steps of 20 ms "
          "from rest; medians over the steps after the first." % (first["cells"], first["unknowns"], steps), "",
          "| run | step [s] | assembly [s] | PC set-up [s] | solve [s] | GMRES its | solve per iteration [s] | first step [s] |",
          "|---|---|---|---|---|---|---|---|"]
for name, label in RUNS:
    m = out[name]["median"]
    lines.append("| %s | %.3f | %.3f | %.3f | %.3f | %.0f | %.4f | %.2f |" % (
        label, m["step_s"], m["assembly_s"], m["pc_setup_s"], m["solve_s"], m["krylov_its"], m["solve_s_per_iteration"],
        out[name]["first_step_s"]))
p, r = out["pressure"]["median"], out["resistance"]["median"]
lines += ["", "Resistance outlets against pressure outlets: %.2fx the solve time per iteration, %.2fx the step." % (
    r["solve_s_per_iteration"] / p["solve_s_per_iteration"], r["step_s"] / p["step_s"]), ""]
print("\n".join(lines))
json.dump({"steps": steps, "outlets": outlets, "runs": out}, open(os.path.join(work, "bench.json"), "w"), indent=1)
