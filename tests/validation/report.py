#!/usr/bin/env python3
"""The validation report: the figures that `make validate`'s runs wrote (their JSON
results in the build tree), gathered into tests/validation/report.json and report.md by one
program (json module, never by hand). A result that is missing from the build tree is kept
from OUT_DIR's previous report.json, marked as kept with the date it was written (a fresh
build tree regenerates the results it reran and loses none); one in neither is listed as not
run, with the ctest name that makes it. Standard library only.

  report.py BUILD_DIR OUT_DIR      (make validate runs it after the tests)
"""
import datetime
import json
import os
import platform
import sys

build, out = sys.argv[1], sys.argv[2]
T = os.path.join(build, "tests")

# (key, ctest that writes it, path under build/tests)
SOURCES = [
    ("full_fsi_patient_a", "validation.fsi-valve.full_fsi.patient-a", "fsi-valve-validation/patient-a/checks-patient-a.json"),
    ("full_fsi_patient_b", "validation.fsi-valve.full_fsi_reproduction.patient-b",
     "fsi-valve-validation/patient-b/checks-patient-b.json"),
    ("dt_study_patient_a", "validation.fsi-valve.dt_study.patient-a",
     "fsi-valve-validation/patient-a/dt-study/checks-patient-a.json"),
    ("inlet_treatments_demo", "validation.fsi.inlet_treatments.patient-a",
     "fsi-validation/inlet-patient-a-demo/inlet-treatments.json"),
    ("inlet_treatments_thesis", "validation.fsi.inlet_treatments.patient-a.thesis",
     "fsi-validation/inlet-patient-a-thesis-dt0.001/inlet-treatments.json"),
    ("tree_split", "validation.outlets.tree_split", "outlets-validation/tree/tree-split.json"),
    ("tree_iterations", "validation.outlets.tree_split", "outlets-validation/tree/iterations.json"),
    ("patient_resistance", "validation.outlets.patient_resistance.patient-a",
     "outlets-validation/patient-a/patient-resistance.json"),
    ("many_outlets", "validation.outlets.many_outlets", "outlets-validation/tree64/iterations.json"),
    ("held_out", "validation.fsi-valve.held_out", "fsi-valve-validation/held-out/held-out.json"),
    ("womersley", "validation.fsi.womersley", "fsi-validation/womersley/womersley.json"),
    ("womersley_inlets", "validation.fsi.womersley_inlets", "fsi-validation/womersley/inlets.json"),
    ("two_way", "validation.coupling.two_way", "coupling-validation/patient-a/two-way.json"),
    ("adaptive_steps", "validation.fsi.adaptive_steps.patient-a.thesis",
     "fsi-validation/adaptive-patient-a-thesis/adaptive-steps.json"),
    ("adaptive_steps_held_out", "validation.fsi.adaptive_steps.patient-b.thesis",
     "fsi-validation/adaptive-patient-b-thesis/adaptive-steps.json"),
]


def load(path):
    p = os.path.join(T, path)
    if not os.path.exists(p):
        return None, None
    return json.load(open(p)), datetime.datetime.fromtimestamp(os.path.getmtime(p)).isoformat(timespec="seconds")


def events_row(ev):
    e = {x["kind"]: x for x in ev}
    f = lambda k: ("-" if k not in e else "%.4f s, %s" % (
        e[k]["start"], "incomplete" if e[k].get("duration") is None else "%.1f ms" % (1e3 * e[k]["duration"])))
    return f("opening"), f("closing")


def section_full_fsi(name, r):
    lines = ["### %s" % name, "", "| run | dt [ms] | opening | closing | unconverged |", "|---|---|---|---|---|"]
    for k in ("calibrated", "half_dt", "eta1", "eta0"):
        if k in r:
            o, c = events_row(r[k]["events"])
            lines.append("| %s | %g | %s | %s | %s |" % (k, 1e3 * r[k]["dt"], o, c, r[k].get("unconverged_steps")))
    return lines


def section_dt(r):
    lines = ["### Events against dt, patient-a at demo resolution (pressure inversion at %.4f s)" % r["dp_inverts_s"], "",
             "| dt [ms] | opening start [s] | opening [ms] | closing start [s] | closing [ms] | instants minus the finest dt's [ms] | unconverged |",
             "|---|---|---|---|---|---|---|"]
    for row in r["dt_study"]:
        shift = ", ".join("-" if s is None else "%+.1f" % s for s in row["shift_to_finest_ms"])
        lines.append("| %g | %s | %s | %s | %s | %s | %s |" % (row["dt_ms"], row["opening_start_s"], row["opening_ms"],
                                                               row["closing_start_s"], row["closing_ms"], shift,
                                                               row["unconverged_steps"]))
    return lines


def section_inlet(name, rows):
    lines = ["### Inlet treatments, %s" % name, "", "| treatment | peak inflow [mL/s] | peak valve jump [Pa] | opening | closing | unconverged |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        o, c = events_row(r["valve_events"])
        lines.append("| %s | %.1f | %.0f | %s | %s | %d |" % (r["treatment"], 1e6 * r["peak_inflow_m3_s"], r["peak_jump_Pa"],
                                                             o, c, r["unconverged_steps"]))
    return lines


def section_tree(split, its):
    lines = ["### Tree case, Murray resistance outlets against the Poiseuille network", "",
             "inflow %.2f mL/s (network %.2f); worst outlet %.1f %%; equal-pressure run %.2f mL/s" % (
                 1e6 * split["inflow_resistance_run_m3_s"], 1e6 * split["inflow_network_m3_s"], 100 * split["worst_error"],
                 1e6 * split["inflow_equal_pressure_run_m3_s"]), "",
             "| outlet | diameter [mm] | network [mL/s] | 3D [mL/s] | error | share | share, equal pressures |",
             "|---|---|---|---|---|---|---|"]
    for o in split["outlets"]:
        lines.append("| %s | %.1f | %.3f | %.3f | %+.1f %% | %.4f | %.4f |" % (
            o["outlet"], o["diameter_mm"], 1e6 * o["network_m3_s"], 1e6 * o["resistance_run_m3_s"], 100 * o["error"],
            o["share_resistance"], o["share_equal_pressure"]))
    if split.get("physiological"):
        ph = split["physiological"]
        lines += ["", "at a physiological %.1f mL/s (network %.1f): outlets' flows within %.1f %% of the network's, "
                  "their shares within %.1f %%" % (1e6 * ph["inflow_m3_s"], 1e6 * ph["inflow_network_m3_s"],
                                                   100 * ph["worst_flow_error"], 100 * ph["worst_share_error"])]
    if its:
        k, s = its["krylov_its_mean"], its["solve_s_per_step"]
        lines += ["", "GMRES iterations per step (matched: pressure outlets replaying the resistance run's outlet "
                  "pressures, the same GMRES settings): " + ", ".join("%s %.1f" % (n, k[n]) for n in k) +
                  "; ratio resistance / matched %.2f" % (k["resistance"] / k["matched"]) +
                  "; solve per step: " + ", ".join("%s %.3f s" % (n, s[n]) for n in s)]
        if "inflow_gap_to_peak" in its:
            h = its["krylov_its_mean_second_half"]
            lines += ["", "second half of the runs: resistance %.1f, matched %.1f iterations; the two runs' inflows differ "
                      "by %.2g of the peak" % (h["resistance"], h["matched"], its["inflow_gap_to_peak"])]
    return lines


def section_held_out(r):
    lines = ["### Full FSI with the shipped (patient-b) valve parameters, held out "
             "(thesis ranges: opening %g-%g ms, closing %g-%g ms)" % tuple(r["ranges_ms"]["opening"] + r["ranges_ms"]["closing"]),
             "", "| case | hexahedra | dt [ms] | H0 [1/m] | jump > 0 at [s] | opening start [s] | opening [ms] | inversion [s] "
             "| closing start [s] (after inversion [ms]) | closing [ms] | unconverged | in the ranges |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda v, fmt: "-" if v is None else fmt % v
    for c in r["cases"]:
        if "jump_positive_s" not in c:
            lines.append("| %s | %s | | | | | | | | | | no |" % (c["case"], "; ".join(c["problems"])))
            continue
        lines.append("| %s | %s | %g | %s | %.4f | %s | %s | %.4f | %s (%s) | %s | %s | %s |" % (
            c["case"], c["hexahedra"], 1e3 * c["dt_s"], f(c["initial_curvature_term"], "%.2f"), c["jump_positive_s"],
            f(c["opening_start_s"], "%.4f"), f(c["opening_ms"], "%.1f"), c["inversion_s"], f(c["closing_start_s"], "%.4f"),
            f(c["closing_after_inversion_ms"], "%+.0f"), f(c["closing_ms"], "%.1f"), c["unconverged_steps"],
            "yes" if c["within_thesis_ranges"] else "no: " + "; ".join(c["problems"])))
    return lines


def section_womersley(r):
    """gtest's JSON output of validation.fsi.womersley: the figures are its recorded properties."""
    cases = {c["name"]: c for suite in r.get("testsuites", []) for c in suite.get("testsuite", [])}
    lines = ["### Womersley flow (pipe from Pulmo's own surface and mesh stages, pressure-driven, tangential inlet)", "",
             "| run | hexahedra | mean flow | amplitude | phase [deg] | unconverged | pass marks | result |",
             "|---|---|---|---|---|---|---|---|"]
    marks = {"Alpha4WithinThreePercentAndThreeDegrees": "3 %, 3 deg", "Alpha10WithinFivePercentAndFiveDegrees": "5 %, 5 deg",
             "InletTreatmentsCompared": "backflow mean below -30 %, tangential within 5 %"}
    for test, mark in marks.items():
        c = cases.get(test)
        if not c:
            continue
        for key in sorted(k[:-len("_mean_error")] for k in c if k.endswith("_mean_error")):
            lines.append("| %s | %s | %+.2f %% | %+.2f %% | %+.2f | %s | %s | %s |" % (
                key, c[key + "_hexahedra"], 100 * float(c[key + "_mean_error"]), 100 * float(c[key + "_amplitude_error"]),
                float(c[key + "_phase_error_deg"]), c[key + "_unconverged_steps"], mark,
                "failed" if c.get("failures") else "passed"))
        for key in sorted(k for k in c if k.endswith("_stopped")):
            said = next((ln for ln in c[key].splitlines() if "numerical failure" in ln or "error" in ln), c[key].splitlines()[0])
            lines.append("| %s | | stopped: %s | | | | %s | %s |" % (key[:-len("_stopped")], said.replace("|", "/"),
                                                                   mark, "failed" if c.get("failures") else "passed"))
    order = cases.get("Bdf1IsFirstOrderInTime")
    if order:
        diffs = sorted((int(k[len("difference_T"):]), float(v)) for k, v in order.items() if k.startswith("difference_T"))
        rates = sorted((int(k.split("_")[1][1:]), float(v)) for k, v in order.items() if k.startswith("order_"))
        lines += ["", "BDF1 against T/640 on the same mesh (tau_M's time scale fixed at T/40), complex-amplitude "
                  "difference: " + ", ".join("T/%d %.4g" % d for d in diffs) + "; observed orders " +
                  ", ".join("%.2f" % r for _, r in rates) + " (band 0.8-1.3): " +
                  ("failed" if order.get("failures") else "passed")]
    return lines


def section_two_way(r):
    """two_way.py's figures: the 0D model alone, the one-way run and the two-way runs."""
    z, o = r["zero_d_alone"], r["one_way"]
    ev = lambda e, k: "-" if k not in e else "%.4f-%.4f s" % tuple(e[k])
    lines = ["### Two-way 3D-0D coupling, %s, %g-%g s" % (r["case"], r["window_s"][0], r["window_s"][1]), "",
             "| run | peak flow [mL/s] | volume over the window [mL] | stroke volume [mL] | p_RV peak [mmHg] "
             "| p_AR,PUL peak [mmHg] | opening | closing | unconverged | GMRES its/step | wall [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    inv = z["pressure_inversions"]
    lines.append("| 0D model alone (Q_PV) | %.1f | %.2f | %.2f | %.2f | %.2f | p_RV > p_AR at %s | p_RV < p_AR at %s | | | |" % (
        z["Q_PV_peak"], z["Q_PV_volume_window"], z["stroke_volume"], z["p_RV_peak"], z["p_AR_PUL_peak"],
        "%.4f s" % inv["opening_s"] if "opening_s" in inv else "-", "%.4f s" % inv["closing_s"] if "closing_s" in inv else "-"))
    lines.append("| one-way 3D (bc.csv's pressures) | %.1f | %.2f | - | %.2f (imposed) | %.2f (imposed) | %s | %s | %d | %.1f | %.0f |" % (
        o["inflow_peak"], o["inflow_volume_window"], o["p_RV_peak_imposed"], o["p_AR_PUL_peak_imposed"],
        ev(o["valve_events"], "opening"), ev(o["valve_events"], "closing"), o["unconverged_steps"], o["krylov_its_mean"],
        o["wall_time_s"]))
    for key, name in (("two_way_dt0.004", "two-way, dt 4 ms"), ("two_way_dt0.0001", "two-way, dt 0.1 ms")):
        t = r[key]
        lines.append("| %s | %.1f | %.2f | %.2f (ejected) | %.2f | %.2f | %s | %s | %d | %.1f | %.0f |" % (
            name, t["inflow_peak"], t["inflow_volume_window"], t["ejected_volume"], t["p_RV_peak"], t["p_AR_PUL_peak"],
            ev(t["valve_events"], "opening"), ev(t["valve_events"], "closing"), t["unconverged_steps"],
            t["krylov_its_mean"], t["wall_time_s"]))
    b, tight = r["two_way_beats_dt0.004"], r.get("two_way_beat_tight_x1_dt0.004")
    lines += ["", "%d coupled beats (dt 4 ms, --cycles %d, from the 0D limit cycle at 0.15 s): blood volume %.2f mL, "
              "drift after the first beat %.3g (largest over the run %.3g; check <= 1e-6); V_RV change over each beat "
              "%s mL (relative state change %s); stroke (ejected) volume per beat %.2f mL on average; p_RV "
              "linearisation error at most %.3g mmHg; unconverged %d." % (
                  len(b["beats"]), len(b["beats"]), b["blood_volume_start"], b["volume_drift_after_beat_1"],
                  b["volume_drift_max"], ", ".join("%+.3f" % v for v in b["V_RV_change_per_beat"]),
                  ", ".join("%.3g" % x["state_change"] for x in b["beats"]), b["ejected_volume"] / len(b["beats"]),
                  b["p_RV_linearisation_error_max"], b["unconverged_steps"])]
    if tight:
        lines += ["", "One beat with 'valve/velocity solve tolerance' = 1e-5 (default 1e-2): drift after the beat %.3g, "
                  "GMRES %.1f its/step, wall %.0f s." % (tight["volume_drift_after_beat_1"], tight["krylov_its_mean"],
                                                         tight["wall_time_s"])]
    lines += ["", "Checks: %s." % ("passed" if r["checks"]["passed"] else "; ".join(r["checks"]["failures"]))]
    return lines


def relative(value, prefixes):
    """The results with the checkout's and the build tree's absolute paths made relative, so
    that the committed report names no machine's folders."""
    if isinstance(value, dict):
        return {k: relative(v, prefixes) for k, v in value.items()}
    if isinstance(value, list):
        return [relative(v, prefixes) for v in value]
    if isinstance(value, str):
        for prefix, short in prefixes:
            value = value.replace(prefix, short)
    return value


def previous_report():
    p = os.path.join(out, "report.json")
    return json.load(open(p)) if os.path.exists(p) else {"sources": {}, "results": {}}


def main():
    results, made, lines = {}, {}, []
    top = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    prefixes = [(os.path.abspath(build), "build"), (top + "/", "")]
    before = previous_report()
    for key, test, path in SOURCES:
        data, when = load(path)
        made[key] = {"ctest": test, "file": "build/tests/" + path, "written": when}
        if data is None and before["results"].get(key) is not None:
            data = before["results"][key]
            made[key] = dict(before["sources"][key], kept=True)
        results[key] = data
    lines += ["# Validation report", "",
              "Written by `tests/validation/report.py` from the results of `make validate`'s runs (the files under "
              "build/tests named below); regenerate with `make validate` (or `make validation-report` after the "
              "runs). Machine: %s, %d cores." % (platform.machine(), os.cpu_count() or 0), ""]
    lines += ["| result | ctest | written |", "|---|---|---|"]
    for key in made:
        written = made[key]["written"] or "not run"
        if made[key].get("kept"):
            written = "%s (not in this build tree: kept from the previous report.json)" % written
        lines.append("| %s | %s | %s |" % (key, made[key]["ctest"], written))
    lines.append("")
    if results["full_fsi_patient_a"]:
        lines += section_full_fsi("Full FSI, patient-a (held out)", results["full_fsi_patient_a"]) + [""]
    if results["full_fsi_patient_b"]:
        lines += section_full_fsi("Full FSI, patient-b (the calibration case: a reproduction)",
                                  results["full_fsi_patient_b"]) + [""]
    if results["dt_study_patient_a"] and "dt_study" in results["dt_study_patient_a"]:
        lines += section_dt(results["dt_study_patient_a"]) + [""]
    for key, name in (("inlet_treatments_demo", "patient-a, demo"), ("inlet_treatments_thesis", "patient-a, thesis mesh, dt 1 ms")):
        if results[key]:
            lines += section_inlet(name, results[key]) + [""]
    if results["held_out"]:
        lines += section_held_out(results["held_out"]) + [""]
    if results["womersley"]:
        lines += section_womersley(results["womersley"]) + [""]
    if results["womersley_inlets"]:
        lines += ["#### The inlet treatments on the Womersley pipe (alpha 4, T/40)", ""]
        lines += section_womersley(results["womersley_inlets"])[2:] + [""]
    if results["two_way"]:
        lines += section_two_way(results["two_way"]) + [""]
    if results["adaptive_steps"]:
        lines += ["### Adaptive time steps against the fixed step, patient-a at thesis resolution (adaptive_steps.py)",
                  ""] + results["adaptive_steps"]["table"] + [""]
    if results["adaptive_steps_held_out"]:
        lines += ["### The Full FSI adaptive preset on a case it was not chosen on, patient-b at thesis resolution "
                  "(adaptive_steps.py)", ""] + results["adaptive_steps_held_out"]["table"] + [""]
    if results["tree_split"]:
        lines += section_tree(results["tree_split"], results["tree_iterations"]) + [""]
    if results["many_outlets"]:
        m = results["many_outlets"]
        k, h, t = m["krylov_its_mean"], m["krylov_its_mean_second_half"], m["solve_s_per_step"]
        lines += ["### A %d-outlet tree (pulmo-synth, %d hexahedra), resistance against pressure outlets on the same flow "
                  "history" % (m["outlets"], m["cells"]), "",
                  "%d steps: GMRES iterations per step %.1f against %.1f (ratio %.2f), second half %.1f against %.1f; "
                  "solve %.2f against %.2f s per step; inflows differ by %.2g of the peak; unconverged %s" % (
                      m["steps"], k["resistance"], k["matched"], k["resistance"] / k["matched"], h["resistance"],
                      h["matched"], t["resistance"], t["matched"], m["inflow_gap_to_peak"], m["unconverged_steps"]), ""]
    if results["patient_resistance"]:
        lines += ["### Patient-a, Murray resistance outlets against equal pressures", "",
                  "| outlets | opening | closing | peak inflow [mL/s] | systolic mean outlet pressure [mmHg] | unconverged |",
                  "|---|---|---|---|---|---|"]
        for name, r in results["patient_resistance"].items():
            o, c = events_row(r["events"])
            lines.append("| %s | %s | %s | %.1f | %.2f | %d |" % (name, o, c, 1e6 * r["peak_inflow_m3_s"],
                                                                 r["systolic_outlet_pressure_Pa"] / 133.322,
                                                                 r["unconverged_steps"]))
        lines.append("")
    os.makedirs(out, exist_ok=True)
    json.dump(relative({"sources": made, "results": results}, prefixes), open(os.path.join(out, "report.json"), "w"),
              indent=1)
    open(os.path.join(out, "report.md"), "w").write(relative("\n".join(lines) + "\n", prefixes))
    print("validation report: %s/report.md (%d of %d results present, %d of them kept from the previous report)" % (
        out, sum(v is not None for v in results.values()), len(results), sum(bool(m.get("kept")) for m in made.values())))


if __name__ == "__main__":
    main()
