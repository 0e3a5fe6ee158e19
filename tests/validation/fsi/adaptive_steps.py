"""Adaptive time steps against fixed steps (adaptive_steps.sh): reads WORK/<run>/ and
WORK/<run>-post/, compares each adaptive run with its fixed-step reference and writes
WORK/adaptive-steps.json (json module) and a Markdown table on stdout.
  adaptive_steps.py WORK [PREVIOUS_JSON]   (PREVIOUS_JSON: a part whose runs are not in
  WORK, e.g. the beat, is kept from it: an adaptive-steps.json or the validation report.json)

Systole (per valve mode): wall time and steps; the valve events (summary.json, from c(t));
peak inflow (monitor.csv, max -Q_inlet), peak |u| (monitor.csv u_max), the maximum of the
transvalvular jump (pulmo-post p_jump_peak at the output times, and monitor.csv dp_in_out
over every step), the space-time maximum of WSS (pulmo-post wss.csv at the output times).
Goal: events within 1 ms, peaks within 1 %, wall time at most 1/5 of the fixed run's.
Beat: TAWSS and OSI (pulmo-post wall/wall-indices.vtp) at every wall point: the largest
difference, TAWSS relative to its largest value (goal 5 %), OSI absolute (goal 0.02).
"""
import csv
import json
import os
import sys

work = sys.argv[1]


def monitor(run):
    with open(os.path.join(work, run, "monitor.csv")) as f:
        return list(csv.DictReader(f))


def column_max(rows, name, sign=1.0):
    return max(sign * float(r[name]) for r in rows)


def figures(run):
    s = json.load(open(os.path.join(work, run, "summary.json")))
    post = json.load(open(os.path.join(work, run + "-post", "post.json")))
    rows = monitor(run)
    with open(os.path.join(work, run + "-post", "wss.csv")) as f:
        wss = max(float(r["wss_max"]) for r in csv.DictReader(f))
    events = {e["kind"]: e for e in s["valve_events"]}
    return {
        "wall_time_s": s["wall_time_s"],
        "steps": s["steps"],
        "time_stepping": s.get("time_stepping", {}),
        "unconverged_steps": s["unconverged_steps"],
        "opening_s": events["opening"]["start"] if "opening" in events else None,
        "closing_s": events["closing"]["start"] if "closing" in events else None,
        "peak_inflow_m3_s": column_max(rows, "Q_inlet", -1.0),
        "peak_u_m_s": column_max(rows, "u_max"),
        # The same over the steps with the valve fully open: the maximum above can be a
        # one-step spike at nodes the closing leaflets sweep (Full FSI, fixed run: 1.02 m/s at
        # 0.461 s, c = 0.36, against 0.98 at peak systole), which no step size samples alike.
        "peak_u_open_m_s": max([float(r["u_max"]) for r in rows if float(r["c"]) >= 1.0] or [float("nan")]),
        "commit": json.load(open(os.path.join(work, run, "fsi.provenance.json"))).get("git_commit", "?"),
        "peak_jump_Pa": post["p_jump_peak"],
        "peak_jump_every_step_Pa": column_max(rows, "dp_in_out"),
        "peak_wss_Pa": wss,
    }


def compare(fixed, run):
    c = {"wall_time_ratio": run["wall_time_s"] / fixed["wall_time_s"], "steps_ratio": run["steps"] / fixed["steps"]}
    for k in ("opening_s", "closing_s"):
        if fixed[k] is not None and run[k] is not None:
            c[k.replace("_s", "_shift_ms")] = 1e3 * (run[k] - fixed[k])
    for k in ("peak_inflow_m3_s", "peak_u_m_s", "peak_u_open_m_s", "peak_jump_Pa", "peak_jump_every_step_Pa",
              "peak_wss_Pa"):
        c[k.rsplit("_", 1)[0] + "_rel"] = run[k] / fixed[k] - 1 if fixed[k] else None
    shifts = [abs(c[k]) for k in ("opening_shift_ms", "closing_shift_ms") if k in c]
    peaks = [abs(c[k]) for k in ("peak_inflow_m3_rel", "peak_u_m_rel", "peak_jump_rel", "peak_wss_rel")
             if c.get(k) is not None]
    c["goal_met"] = bool(all(s <= 1.0 for s in shifts) and all(p <= 0.01 for p in peaks)
                         and c["wall_time_ratio"] <= 0.2)
    return c


def wall_indices(run):
    import vtk  # Debian's python3-vtk9 (/usr/bin/python3)
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(work, run + "-post", "wall", "wall-indices.vtp"))
    r.Update()
    pd = r.GetOutput().GetPointData()
    return vtk_to_numpy(pd.GetArray("TAWSS")), vtk_to_numpy(pd.GetArray("OSI"))


def finished_runs(prefix):
    """The run folders under work whose name starts with prefix and that have a summary.json."""
    return sorted(d for d in os.listdir(work) if d.startswith(prefix) and not d.endswith("-post")
                  and os.path.exists(os.path.join(work, d, "summary.json")))


# Fixed-run variants that check the reference (adaptive_steps.sh): no goal of their own.
REFERENCE_CHECKS = {"x1tol1e-2": "the reference's own solver error: x1 at 1e-2",
                    "dt2e-4": "the reference's own time error: twice its step"}
fmt_t = lambda v: "-" if v is None else "%.4f" % v


def systole_entry(valve):
    """The fixed run of one valve mode and every run beside it, or None without the fixed run."""
    fixed_name = "systole-%s-fixed" % valve
    if not os.path.exists(os.path.join(work, fixed_name, "summary.json")):
        return None
    fixed = figures(fixed_name)
    entry = {"fixed": fixed}
    # adaptive-bdf1, adaptive-bdf2 and any variant beside them (adaptive-bdf2-dtmax8e-4, ...)
    prefix = "systole-%s-adaptive-" % valve
    for name in finished_runs(prefix):
        f = figures(name)
        entry["adaptive_" + name[len(prefix):]] = {"figures": f, "against_fixed": compare(fixed, f)}
    # Fixed runs with another setting beside the reference: checks of the reference itself
    # (no goal) or other fixed steps (the same goal as the adaptive runs).
    for name in finished_runs(fixed_name + "-"):
        f = figures(name)
        entry["fixed_" + name[len(fixed_name) + 1:]] = {"figures": f, "against_fixed": compare(fixed, f)}
    return entry


def systole_rows(valve, entry):
    rows = [("fixed", entry["fixed"], None)] + [(k.replace("_", " ", 1), v["figures"], v["against_fixed"])
                                                for k, v in entry.items() if k != "fixed"]
    lines = []
    for label, f, c in rows:
        check = REFERENCE_CHECKS.get(label[len("fixed "):]) if label.startswith("fixed ") else None
        goal = "" if c is None else "(%s)" % check if check else "met" if c["goal_met"] else "missed"
        rel = lambda k: "" if c is None or c.get(k) is None else " (%+.2f %%)" % (100 * c[k])
        lines.append("| %s %s | %s | %d | %.0f | %s | %s | %s | %.1f%s | %.3f%s | %.0f%s | %.2f%s | %s | %.3f%s |" % (
            valve, label, f["commit"], f["steps"], f["wall_time_s"], "" if c is None else "%.3f" % c["wall_time_ratio"],
            fmt_t(f["opening_s"]), fmt_t(f["closing_s"]), 1e6 * f["peak_inflow_m3_s"], rel("peak_inflow_m3_rel"),
            f["peak_u_m_s"], rel("peak_u_m_rel"), f["peak_jump_Pa"], rel("peak_jump_rel"), f["peak_wss_Pa"],
            rel("peak_wss_rel"), goal, f["peak_u_open_m_s"], rel("peak_u_open_m_rel")))
    return lines


def beat_difference(reference, run):
    """TAWSS and OSI of `run` against `reference` at every wall point."""
    import numpy as np
    tf, of = wall_indices(reference)
    ta, oa = wall_indices(run)
    return {"reference": reference, "run": run,
            "tawss_max_rel_difference": float(np.max(np.abs(ta - tf)) / np.max(tf)),
            "tawss_mean_rel_difference": float(np.mean(ta) / np.mean(tf) - 1),
            "osi_max_abs_difference": float(np.max(np.abs(oa - of))),
            "osi_mean_abs_difference": float(np.mean(np.abs(oa - of))),
            "osi_p99_abs_difference": float(np.percentile(np.abs(oa - of), 99)),
            "osi_fraction_within_0.02": float(np.mean(np.abs(oa - of) <= 0.02)),
            "wall_points": int(len(of))}


def beat_row(label, run, d, goal):
    return "| %s | %d | %.0f | %.2f %% | %+.2f %% | %.4f | %.4f | %.4f | %.1f %% of %d | %s |" % (
        label, run["steps"], run["wall_time_s"], 100 * d["tawss_max_rel_difference"],
        100 * d["tawss_mean_rel_difference"], d["osi_max_abs_difference"], d["osi_p99_abs_difference"],
        d["osi_mean_abs_difference"], 100 * d["osi_fraction_within_0.02"], d["wall_points"], goal)


def beat_entry():
    """The adaptive beats against the fixed 5e-4 s beat (and its half step), or None."""
    beat_runs = finished_runs("beat-adaptive-")
    if not beat_runs or not os.path.exists(os.path.join(work, "beat-fixed-5e-4", "summary.json")):
        return None
    summary = lambda name: json.load(open(os.path.join(work, name, "summary.json")))
    sf = summary("beat-fixed-5e-4")
    beat = {"fixed_wall_time_s": sf["wall_time_s"], "fixed_steps": sf["steps"], "adaptive": {}}
    for name in beat_runs:
        sa = summary(name)
        d = beat_difference("beat-fixed-5e-4", name)
        d.update({"wall_time_s": sa["wall_time_s"], "steps": sa["steps"],
                  "goal_met": bool(d["tawss_max_rel_difference"] <= 0.05 and d["osi_max_abs_difference"] <= 0.02)})
        beat["adaptive"][name] = d
    # The reference's own time error: the fixed BDF1 beat at half its step, where it exists.
    if os.path.exists(os.path.join(work, "beat-fixed-2.5e-4", "summary.json")):
        sh = summary("beat-fixed-2.5e-4")
        beat["fixed_2.5e-4"] = {"steps": sh["steps"], "wall_time_s": sh["wall_time_s"],
                                "fixed_5e-4_against_it": beat_difference("beat-fixed-2.5e-4", "beat-fixed-5e-4")}
        for name in beat_runs:
            beat["adaptive"][name]["against_fixed_2.5e-4"] = beat_difference("beat-fixed-2.5e-4", name)
    return beat


def beat_rows(beat):
    fixed = {"steps": beat["fixed_steps"], "wall_time_s": beat["fixed_wall_time_s"]}
    lines = ["", "| full beat | steps | wall [s] | TAWSS max diff | TAWSS mean diff | OSI max diff | OSI 99th percentile "
                 "| OSI mean diff | points within 0.02 | goal |",
             "|---|---|---|---|---|---|---|---|---|---|",
             "| fixed 5e-4 s | %d | %.0f | | | | | | | |" % (fixed["steps"], fixed["wall_time_s"])]
    for name, d in beat["adaptive"].items():
        lines.append(beat_row("%s against fixed 5e-4 s" % name[len("beat-"):], d, d, "met" if d["goal_met"] else "missed"))
    half = beat.get("fixed_2.5e-4")
    if half:
        lines += ["| fixed 2.5e-4 s | %d | %.0f | | | | | | | |" % (half["steps"], half["wall_time_s"]),
                  beat_row("fixed 5e-4 s against fixed 2.5e-4 s", fixed, half["fixed_5e-4_against_it"], "")]
        for name, d in beat["adaptive"].items():
            lines.append(beat_row("%s against fixed 2.5e-4 s" % name[len("beat-"):], d, d["against_fixed_2.5e-4"], ""))
    return lines


def previous_result(path):
    """A previous adaptive-steps result: its own JSON, or the validation report.json holding it."""
    if not path or not os.path.exists(path):
        return {}
    data = json.load(open(path))
    return (data.get("results", {}).get("adaptive_steps") if "results" in data else data) or {}


# Parts without their runs in work (a build tree that reran only some) are kept from the
# previous result (adaptive_steps.sh passes the validation report's), and say so.
before = previous_result(sys.argv[2] if len(sys.argv) > 2 else None)
result = {"systole": {}, "beat": beat_entry(), "kept": []}
for valve in ("instantaneous", "full-fsi"):
    entry = systole_entry(valve)
    if entry is None and valve in before.get("systole", {}):
        entry = before["systole"][valve]
        result["kept"].append("systole " + valve)
    if entry is not None:
        result["systole"][valve] = entry
if result["beat"] is None and before.get("beat"):
    result["beat"] = before["beat"]
    result["kept"].append("beat")
table = ["| run | commit | steps | wall [s] | wall ratio | opening [s] | closing [s] | peak inflow [mL/s] | "
         "peak |u| [m/s] | peak jump [Pa] | peak WSS [Pa] | goal | peak |u| valve open [m/s] |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for valve, entry in result["systole"].items():
    table += systole_rows(valve, entry)
if result["beat"]:
    table += beat_rows(result["beat"])
if result["kept"]:
    table += ["", "Kept from the previous report (their runs are not in this build tree): %s." % ", ".join(result["kept"])]
with open(os.path.join(work, "load.txt")) as f:
    result["load_before"] = f.read().strip()
result["table"] = table
with open(os.path.join(work, "adaptive-steps.json"), "w") as f:
    json.dump(result, f, indent=1)
print("\n".join(table))
