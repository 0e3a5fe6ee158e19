#!/usr/bin/python3
"""Turns bench.sh's pulmo-fsi runs into the Markdown section and bench.json.

Usage: report.py WORK_DIR. Reads WORK_DIR/runs.json (what bench.sh ran), each run's
summary.json and monitor.csv, rss-*.txt, ksp-view.txt (matrix sizes of the Krylov solve),
kernel.json and the machine's STREAM triad (stream.json). Figures per step are medians
over the steps of a run (the first step, which builds the preconditioner and the
insertion map, is left out); 'mean' columns include it, amortised as in a long run.
"""
import csv
import json
import os
import re
import statistics
import sys

work = sys.argv[1]
runs = json.load(open(os.path.join(work, "runs.json")))
stream = json.load(open(os.path.join(work, "stream.json")))
kernel = json.load(open(os.path.join(work, "kernel.json")))
pair = [json.load(open(os.path.join(work, "kernel-pair-%d.json" % i)))
        for i in range(2) if os.path.exists(os.path.join(work, "kernel-pair-%d.json" % i))]
SPLIT = ["assembly_s", "level_set_s", "pc_setup_s", "solve_s", "output_s"]


def load(run):
    folder = os.path.join(work, run["name"])
    summary = json.load(open(os.path.join(folder, "summary.json")))
    rows = list(csv.DictReader(open(os.path.join(folder, "monitor.csv"))))
    steady = rows[1:] if len(rows) > 1 else rows
    med = {c: statistics.median(float(r[c]) for r in steady) for c in ["step_s", "krylov_its"] + SPLIT}
    mean = {c: statistics.mean(float(r[c]) for r in rows) for c in ["step_s", "krylov_its"] + SPLIT}
    # Valve ODE: the step time that none of the measured parts holds (integrals, RK4 step;
    # zero without full FSI), median.
    med["valve_ode_s"] = max(0.0, statistics.median(
        float(r["step_s"]) - sum(float(r[c]) for c in SPLIT) for r in steady))
    rss = open(os.path.join(work, "rss-%s.txt" % run["name"])).read().split()[-1]
    return {"summary": summary, "median": med, "mean": mean, "peak_rss_MB": int(rss) / 1024.0,
            "steps": len(rows), "rebuilds": summary.get("preconditioner_builds")}


data = {r["name"]: dict(r, **load(r)) for r in runs}


def ksp_sizes(path):
    """nonzeros of the Krylov matrix, of A01/A10, of the selfp matrix and BoomerAMG's
    operator complexity, from -ksp_view and hypre's statistics of one step."""
    text = open(path).read() if os.path.exists(path) else ""
    nz = [int(x) for x in re.findall(r"total: nonzeros=(\d+)", text)]
    cx = re.findall(r"Complexity:\s+grid = [\d.]+\s+operator = ([\d.]+)", text)
    out = {"nnz_all": max(nz) if nz else None, "operator_complexity": float(cx[-1]) if cx else None}
    m = re.search(r"A10\s+Mat Object:.*?total: nonzeros=(\d+)", text, re.S)
    out["nnz_a10"] = int(m.group(1)) if m else None
    m = re.search(r"Mat Object: \(fieldsplit_1_\).*?type: (?:mpi|seq)aij.*?total: nonzeros=(\d+)", text, re.S)
    out["nnz_a11"] = int(m.group(1)) if m else None
    return out


sizes = ksp_sizes(os.path.join(work, "ksp-view.txt"))


def fraction_of_stream(run, np_):
    """Bytes moved per second by assembly and by the Krylov solve, and their ratio to
    the STREAM triad of as many threads as ranks. Byte model (AIJ, 8-byte values and
    4-byte column indices, vectors ignored where small):
      assembly: zero the values (8 B/nnz) + read-modify-write each value once (16 B/nnz);
      one GMRES iteration: the matrix-vector product (12 B/nnz), A01 and A10 in the
      Schur factorisation (12 B/nnz each), one V(1,1) BoomerAMG cycle on the selfp matrix
      (3 sweeps over every level: 36 B/nnz x operator complexity x nnz(Sp)), and the
      Gram-Schmidt of GMRES (2 x 8 B per unknown and basis vector, half the iterations).
    nnz(Sp) is counted as 125 per pressure row (B D^-1 B^T of Q1 hexahedra)."""
    s = run["summary"]
    nnz = s.get("matrix_nonzeros") or sizes["nnz_all"]
    n = s["unknowns"]
    its = run["median"]["krylov_its"]
    sp = 125 * (n / 4)
    a10 = sizes["nnz_a10"] or 0.75 * nnz / 4
    cx = sizes["operator_complexity"] or 1.5
    per_it = 12 * nnz + 2 * 12 * a10 + 36 * cx * sp + 2 * 8 * n * its / 2
    solve_bytes = its * per_it
    asm_bytes = 24 * nnz
    bw = stream["stream_2_threads" if np_ == 2 else "stream_1_thread"]["best_GBs"] * 1e9
    med = run["median"]
    a = asm_bytes / med["assembly_s"] if med["assembly_s"] > 0 else 0
    k = solve_bytes / med["solve_s"] if med["solve_s"] > 0 else 0
    return {"assembly_GBs": a / 1e9, "assembly_fraction": a / bw, "solve_GBs": k / 1e9, "solve_fraction": k / bw,
            "solve_bytes_per_step": solve_bytes, "bytes_per_iteration": per_it, "stream_GBs": bw / 1e9,
            "min_solve_s_at_stream": solve_bytes / bw}


out = []
p = out.append
p("## pulmo-fsi")
p("")
p("Structured pipe (radius 12 mm, length 80 mm), thesis parameters: dt = 1e-4 s, GMRES rtol 1e-5 with SIMPLE "
  "(fieldsplit Schur, selfp, jacobi / BoomerAMG), pulsatile pressure drop. Median over the steps of each run "
  "(the first step, which builds the preconditioner, left out); 'mean' includes the preconditioner builds as a long "
  "run amortises them (rebuilt every 20 steps, after checkpoints, or when GMRES slows down or the valve moves). "
  "Load while measuring: %s. STREAM triad: %.1f GB/s (1 thread), %.1f GB/s (2 threads), best of 20." % (
      open(os.path.join(work, "load.txt")).read().strip(), stream["stream_1_thread"]["best_GBs"],
      stream["stream_2_threads"]["best_GBs"]))
p("")
p("| mesh | cells | nodes | unknowns | ranks | s/step (median) | mean | assembly | level set | valve ODE + other | PC set-up | "
  "solve | output | GMRES its/step | peak RSS/rank (MB) | assembly GB/s (of STREAM) | Krylov GB/s (of STREAM) |")
p("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
res = {"runs": {}, "ksp": sizes, "stream": stream, "kernel_us": kernel}
for r in runs:
    if r["group"] != "scaling":
        continue
    d = data[r["name"]]
    s, m = d["summary"], d["median"]
    bw = fraction_of_stream(d, r["np"])
    p("| %s | %d | %d | %d | %d | %.3f | %.3f | %.3f | %.4f | %.4f | %.3f | %.3f | %.3f | %.1f | %.0f | %.2f (%.0f %%) | "
      "%.2f (%.0f %%) |" % (r["mesh"], s["cells"], s["nodes"], s["unknowns"], r["np"], m["step_s"], d["mean"]["step_s"],
                            m["assembly_s"], m["level_set_s"], m["valve_ode_s"], m["pc_setup_s"], m["solve_s"],
                            m["output_s"], m["krylov_its"], d["peak_rss_MB"], bw["assembly_GBs"],
                            100 * bw["assembly_fraction"], bw["solve_GBs"], 100 * bw["solve_fraction"]))
    res["runs"][r["name"]] = {"mesh": r["mesh"], "ranks": r["np"], "cells": s["cells"], "nodes": s["nodes"],
                              "unknowns": s["unknowns"], "median_step_s": m, "mean_step_s": d["mean"],
                              "peak_rss_MB_per_rank": d["peak_rss_MB"], "bandwidth": bw,
                              "preconditioner_builds": d["rebuilds"], "steps": d["steps"]}
p("")
p("Parallel efficiency 1 -> 2 ranks, T1 / (2 T2) of the median step:")
p("")
p("| mesh | T1 (s) | T2 (s) | efficiency |")
p("|---|---|---|---|")
eff = {}
for mesh in ["demo", "half-thesis", "thesis"]:
    a, b = data.get(mesh + "-np1"), data.get(mesh + "-np2")
    if a and b:
        e = a["median"]["step_s"] / (2 * b["median"]["step_s"])
        eff[mesh] = e
        p("| %s | %.3f | %.3f | %.0f %% |" % (mesh, a["median"]["step_s"], b["median"]["step_s"], 100 * e))
res["parallel_efficiency"] = eff
p("")
v = data.get("thesis-valve-np2")
if v:
    m = v["median"]
    share = m["level_set_s"] / m["step_s"]
    triangles = open(os.path.join(work, "valve.txt")).read().split()[1]
    p("Valve present (thesis mesh, 2 ranks, a flat three-leaflet valve of %s triangles across the pipe, opening "
      "prescribed as a ramp so that the surface moves and the band is rebuilt at EVERY step, the worst case of full "
      "FSI): level set %.4f s of %.3f s per step = **%.1f %%**." % (triangles, m["level_set_s"], m["step_s"],
                                                                 100 * share))
    res["level_set_share_valve_moving"] = share
    p("")
p("Before / after, thesis mesh, 2 ranks (each row adds one optimisation to the row above; median s/step, mean with "
  "the preconditioner builds amortised):")
p("")
p("| configuration | s/step (median) | mean | assembly | PC set-up | solve | GMRES its |")
p("|---|---|---|---|---|---|---|")
ba = []
for r in runs:
    if r["group"] != "ablation":
        continue
    d = data[r["name"]]
    m = d["median"]
    p("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.1f |" % (r["label"], m["step_s"], d["mean"]["step_s"],
                                                         m["assembly_s"], m["pc_setup_s"], m["solve_s"],
                                                         m["krylov_its"]))
    ba.append({"label": r["label"], "median_step_s": m["step_s"], "mean_step_s": d["mean"]["step_s"], "median": m})
res["before_after"] = ba
p("")
p("Element kernel (CPU time per hexahedron, fsi-kernel-bench): reference %.2f us, optimised %.2f us (x %.2f), "
  "optimised from the kept cell geometry (the assembly's default) %.2f us." % (
    kernel["reference_us"], kernel["optimised_us"], kernel["reference_us"] / kernel["optimised_us"],
    kernel.get("cached_geometry_us", float("nan"))))
core_gain = None
if len(pair) == 2:
    both = [q["optimised_us"] for q in pair]
    core_gain = sum(kernel["optimised_us"] / b for b in both)  # throughput of 2 cores / 1 core
    p("The same kernel on both cores at once: %.2f and %.2f us per hexahedron, so two cores do %.2f x the work of "
      "one on compute-bound code (%.0f %% efficiency at best for assembly on this machine)." % (
          both[0], both[1], core_gain, 50 * core_gain))
    res["kernel_two_cores_gain"] = core_gain
lv = [data.get("thesis-valve-exact-np2"), v]
if all(lv):
    p("Valve band (moving valve, per step): exact distance at every point of the valve's box %.4f s, near() + "
      "evaluate_in_band %.4f s (x %.1f)." % (lv[0]["median"]["level_set_s"], lv[1]["median"]["level_set_s"],
                                            lv[0]["median"]["level_set_s"] / max(lv[1]["median"]["level_set_s"], 1e-12)))
    res["level_set_before_after_s"] = [lv[0]["median"]["level_set_s"], lv[1]["median"]["level_set_s"]]
p("")
longrun = data.get("thesis-long-np2")
if longrun:
    m, mean = longrun["median"], longrun["mean"]
    p("Long run (thesis mesh, 2 ranks, %d steps, fields every 100 steps, checkpoint every 500, "
      "preconditioner rebuilt every 100 steps, as data/defaults/fsi.thesis.prm): mean step %.3f s (median %.3f), %s preconditioner builds, %.1f GMRES "
      "iterations per step on average; mean per step: assembly %.3f, PC set-up %.3f, solve %.3f, output %.4f s." % (
          longrun["steps"], mean["step_s"], m["step_s"], longrun["rebuilds"], mean["krylov_its"],
          mean["assembly_s"], mean["pc_setup_s"], mean["solve_s"], mean["output_s"]))
    res["long_run"] = {"steps": longrun["steps"], "mean_step_s": mean, "median_step_s": m,
                       "preconditioner_builds": longrun["rebuilds"]}
    p("")
# Targets.
t = data.get("thesis-np2")
if t:
    m, mean = t["median"], t["mean"]
    bw = fraction_of_stream(t, 2)
    longrun = data.get("thesis-long-np2")
    systole_step = longrun["mean"]["step_s"] if longrun else mean["step_s"]
    systole = 3500 * systole_step / 60
    p("Targets (thesis mesh, 2 ranks):")
    p("")
    p("| target | measured | met |")
    p("|---|---|---|")
    rows = [("<= 1 s/step", "%.3f s" % m["step_s"], m["step_s"] <= 1.0),
            ("<= 0.35 s/step (issue 22)", "%.3f s (assembly %.0f %% of it, solve at %.0f %% of STREAM)" % (
                m["step_s"], 100 * m["assembly_s"] / m["step_s"], 100 * bw["solve_fraction"]), m["step_s"] <= 0.35),
            ("<= 0.5 s/step (stretch 0.3)", "%.3f s" % m["step_s"], m["step_s"] <= 0.5),
            ("parallel efficiency >= 75 %", "%.0f %%" % (100 * eff.get("thesis", 0)), eff.get("thesis", 0) >= 0.75),
            ("level set <= 5 % of a step (valve moving every step)",
             "%.1f %%" % (100 * res.get("level_set_share_valve_moving", 0)),
             res.get("level_set_share_valve_moving", 1) <= 0.05),
            ("peak memory < 2 GB (all ranks)", "%.0f MB" % (2 * t["peak_rss_MB"]), 2 * t["peak_rss_MB"] < 2048),
            ("systole, 3500 steps < 30 min", "%.1f min (%s mean step %.3f s)" % (
                systole, "%d-step run's" % longrun["steps"] if longrun else "short run's", systole_step),
             systole < 30)]
    for name, val, ok in rows:
        p("| %s | %s | %s |" % (name, val, "yes" if ok else "**no**"))
    res["targets"] = [{"target": a, "measured": b, "met": c} for a, b, c in rows]
    p("")
    p("What bounds the step: the Krylov solve moves about %.0f MB per GMRES iteration (matrix %.1f M nonzeros, "
      "selfp Schur matrix ~125 nonzeros per pressure row under BoomerAMG, operator complexity %s); at the 2-thread "
      "STREAM triad (%.1f GB/s) the %.1f iterations of a step need at least %.3f s, measured %.3f s (%.0f %% of "
      "STREAM). Assembly reaches %.0f %% of STREAM by the byte model above; the element kernel takes %.3f s of its "
      "%.3f s (%.2f us per hexahedron from the kept geometry, %d hexahedra per rank); the rest is the scatter of "
      "1024 values a cell into the CSR arrays, MatZeroEntries and the ghost rows, memory traffic the 24 bytes per "
      "nonzero of the model undercount (a value is added to by up to 8 cells)." % (
          bw["bytes_per_iteration"] / 1e6, (t["summary"].get("matrix_nonzeros") or 0) / 1e6,
          sizes["operator_complexity"], bw["stream_GBs"], m["krylov_its"], bw["min_solve_s_at_stream"], m["solve_s"],
          100 * bw["solve_fraction"], 100 * bw["assembly_fraction"],
          1e-6 * kernel.get("cached_geometry_us", kernel["optimised_us"]) * (t["summary"]["cells"] // 2),
          m["assembly_s"], kernel.get("cached_geometry_us", kernel["optimised_us"]), t["summary"]["cells"] // 2))
    p("")
t1 = data.get("thesis-np1")
if t and t1 and core_gain:
    a1, a2 = t1["median"]["assembly_s"], t["median"]["assembly_s"]
    s1, s2 = t1["median"]["solve_s"], t["median"]["solve_s"]
    stream_gain = stream["stream_2_threads"]["best_GBs"] / stream["stream_1_thread"]["best_GBs"]
    head = ("What bounds the parallel efficiency: assembly goes %.3f -> %.3f s from 1 to 2 ranks (x %.2f; the "
            "element kernel alone gains x %.2f from the second core, above) and the solve %.3f -> %.3f s (x %.2f; "
            "memory-bound, and STREAM gains x %.2f). " % (a1, a2, a1 / a2, core_gain, s1, s2, s1 / s2, stream_gain))
    if core_gain < 1.8:
        p(head + "The machine's second core adds only %.0f %% of the first on compute-bound code while measuring, "
          "so 1 -> 2 rank efficiency is capped near %.0f %% for the assembly half of the step." % (
              100 * (core_gain - 1), 50 * core_gain))
    else:
        p(head + "The cores do not limit it while measuring: what is lost lies in the parts of assembly besides the "
          "kernel (ghost rows sent through PETSc's stash at MatAssemblyEnd, boundary terms) and in the solve's "
          "halo exchanges and reductions.")
    p("")
solver_runs_file = os.path.join(work, "solver-runs.json")
if os.path.exists(solver_runs_file):
    p("Schur complement approximations in the SIMPLE preconditioner ('linear solver/schur complement'), 2 ranks, "
      "back to back; medians over the steps after the first, means over all steps (preconditioner builds "
      "included); a run that stopped shows its stage message:")
    p("")
    p("| case | Schur approximation | result | s/step (median) | mean | PC set-up (mean) | solve (median) | "
      "GMRES its (mean) | max | peak inflow against selfp |")
    p("|---|---|---|---|---|---|---|---|---|---|")
    res["schur_approximations"] = []
    solver_runs = json.load(open(solver_runs_file))

    def monitor_rows(name):
        path = os.path.join(work, name, "monitor.csv")
        return list(csv.DictReader(open(path))) if os.path.exists(path) else []

    def peak_inflow(rows):
        return max((abs(float(x["Q_inlet"])) for x in rows), default=0.0)

    # A GMRES that stops at once on a vanishing preconditioned residual reports success:
    # the inflow against selfp's tells a solution from a false convergence.
    selfp_inflow = {r["case"]: peak_inflow(monitor_rows(r["name"])) for r in solver_runs
                    if r["schur"] == "selfp" and r["status"] == "ok"}
    for r in solver_runs:
        rows = monitor_rows(r["name"])
        entry = {"case": r["case"], "schur": r["schur"], "status": r["status"], "steps": len(rows)}
        reference = selfp_inflow.get(r["case"])
        if reference and rows:
            entry["peak_inflow_against_selfp"] = peak_inflow(rows) / reference - 1
        if r["status"] == "ok" and abs(entry.get("peak_inflow_against_selfp", 0.0)) > 0.05:
            entry["status"] = "false convergence"
        if r["status"] == "ok" and rows:
            steady = rows[1:] if len(rows) > 1 else rows
            its = [float(x["krylov_its"]) for x in rows]
            entry.update({"median_step_s": statistics.median(float(x["step_s"]) for x in steady),
                          "mean_step_s": statistics.mean(float(x["step_s"]) for x in rows),
                          "mean_pc_setup_s": statistics.mean(float(x["pc_setup_s"]) for x in rows),
                          "median_solve_s": statistics.median(float(x["solve_s"]) for x in steady),
                          "mean_its": statistics.mean(its), "max_its": max(its)})
            against = entry.get("peak_inflow_against_selfp")
            p("| %s | %s | %s | %.3f | %.3f | %.3f | %.3f | %.1f | %.0f | %s |" % (
                r["case"], r["schur"], "%d steps" % len(rows) if entry["status"] == "ok" else
                "**%s** (%d steps)" % (entry["status"], len(rows)), entry["median_step_s"], entry["mean_step_s"],
                entry["mean_pc_setup_s"], entry["median_solve_s"], entry["mean_its"], entry["max_its"],
                "" if against is None else "%+.2f %%" % (100 * against)))
        else:
            log = open(os.path.join(work, "log-%s.txt" % r["name"])).read()
            m = re.search(r"pulmo-fsi: (numerical failure[^\n]*?iterations[^\n]*?\))", log)
            entry["message"] = m.group(1) if m else "stopped (see log-%s.txt)" % r["name"]
            p("| %s | %s | stopped after %d steps: %s | | | | | | | |" % (r["case"], r["schur"], len(rows),
                                                                        entry["message"]))
        res["schur_approximations"].append(entry)
    p("")
p("Peak RSS: the largest rank's maximum resident set (GNU time over mpirun); the total is at most ranks x that.")
json.dump(res, open(os.path.join(work, "bench.json"), "w"), indent=1)
print("\n".join(out))
