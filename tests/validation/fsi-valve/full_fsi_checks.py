#!/usr/bin/env python3
"""Checks of Scenario Full FSI on finished pulmo-fsi runs, and the thesis figure
4.11 comparison plot. Standard library + gnuplot.

  full_fsi_checks.py --bc bc.csv --case NAME --calibrated RUN [--half-dt RUN]
                     [--eta1 RUN] [--eta0 RUN] --out DIR

Checks (each reported, exit 1 if one of those asked for fails):
  1. the valve stays closed (c = 0) until the transvalvular jump p_in - p_out of bc.csv has
     turned positive; it opens once and closes once (complete events);
  2. opening lasts 40-110 ms, closing 25-60 ms (thesis 4.4.1 bounds of the issue);
  3. the closing starts after the pressure-gradient inversion (p_in - p_out < 0 again);
  4. (--half-dt) halving dt moves each of the four event instants by less than 5 ms.
The plot (DIR/eta-comparison-NAME.png): c(t) for eta = 1, the calibrated eta and eta = 0,
with p_in - p_out on the second axis.
"""
import argparse
import json
import os
import subprocess
import sys


# The CSV reader and the pressure-inversion instants are the calibration tool's, so that the
# validation judges the runs exactly as the calibration scored them.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                                "solver", "fsi", "valve", "calibrate"))
from calibrate_valve import event_checks, inversions, read_csv  # noqa: E402
# the scripts' one .prm reader (pipeline/pulmo_prm.py)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline"))
import pulmo_prm  # noqa: E402

TARGETS_MS = ((40, 110), (25, 60))  # opening, closing (thesis 4.4.1 bounds of the issue)
# The case the shipped valve parameters were calibrated on (solver/fsi/valve/calibrate):
# its checks repeat the calibration's own targets, so they are a reproduction, not a
# validation; every other case is held out (the shipped parameters, unchanged, with the
# initial curvature term pulmo-fsi derives from that case's valve).
CALIBRATION_CASE = "patient-b"


def kind_of(case):
    return "REPRODUCTION (the calibration case)" if case == CALIBRATION_CASE else "held-out validation"


def run_data(folder):
    """summary, monitor and parameters of a run. A continuation FOLDER-cont (a restart)
    holds the whole run: pulmo-fsi copies the earlier steps of monitor.csv into it and finds
    the valve events of the whole c(t) (summary.json's valve_events, the one detector)."""
    cont = folder.rstrip("/") + "-cont"
    source = cont if os.path.exists(os.path.join(cont, "summary.json")) else folder
    summary = json.load(open(os.path.join(source, "summary.json")))
    if source == cont:
        summary = dict(summary, continued=cont)
    mon = read_csv(os.path.join(source, "monitor.csv"))
    prm = pulmo_prm.read(os.path.join(folder, "fsi.used.prm"))  # {'subsection/key': value}
    return summary, mon, prm


def check_run(name, folder, rise, fall, results):
    summary, mon, prm = run_data(folder)
    ev = summary["valve_events"]
    r = {"folder": folder, "events": ev, "eta": float(prm.get("valve/velocity fraction", "nan")),
         "dt": float(prm.get("time/time step", "nan")), "mean_step_s": summary.get("mean_step_s"),
         "unconverged_steps": summary.get("unconverged_steps")}
    first_open = next((t for t, c in zip(mon["t"], mon["c"]) if c > 0), None)
    # Informative (not one of the checks): when c, after being fully open, first
    # drops below 0.95 -- the visible start of the closing, against the inversion.
    opened = False
    r["c_below_095_s"] = None
    for t, c in zip(mon["t"], mon["c"]):
        opened = opened or c >= 1
        if opened and c < 0.95:
            r["c_below_095_s"] = t
            break
    checks, r["opening_ms"], r["closing_ms"] = event_checks(ev, TARGETS_MS, fall)
    r["checks"] = dict({"closed_until_jump_positive": first_open is not None and rise is not None and first_open > rise},
                       **checks)
    results[name] = r
    return r


def instants(r):
    out = []
    for kind in ("opening", "closing"):
        e = next((x for x in r["events"] if x["kind"] == kind), None)
        out += [None, None] if e is None else [e["start"], e["end"]]
    return out


def plot(case, runs, bc, out_png):
    data_dir = os.path.dirname(out_png)
    dat = os.path.join(data_dir, "dp-%s.dat" % case)
    with open(dat, "w") as f:
        for t, a, b in zip(bc["t"], bc["p_in"], bc["p_out"]):
            if 0.1 <= t <= 0.6:
                f.write("%g %g\n" % (t, (a - b) / 133.322))
    plots = []
    colours = {"eta1": "#1f77b4", "calibrated": "#8c564b", "eta0": "#d62728", "extra0": "#2ca02c", "extra1": "#9467bd"}
    for key, (label, folder) in runs.items():
        if os.path.exists(os.path.join(folder, "summary.json")):
            mon = run_data(folder)[1]
        else:  # an unfinished run (--extra): its monitor as far as it got
            mon = read_csv(os.path.join(folder, "monitor.csv"))
        p = os.path.join(data_dir, "c-%s-%s.dat" % (case, key))
        with open(p, "w") as f:
            f.write("%g 0\n" % (mon["t"][0] - (mon["t"][1] - mon["t"][0])))
            for t, c in zip(mon["t"], mon["c"]):
                f.write("%g %g\n" % (t, c))
        plots.append("'%s' using 1:2 with lines lw 2 lc rgb '%s' title '%s'" % (p, colours.get(key, "black"), label))
    plots.append("'%s' using 1:2 axes x1y2 with lines dt 2 lc rgb 'gray40' title 'p_{in} - p_{out} [mmHg]'" % dat)
    script = """set terminal pngcairo size 900,520 font ',11'
set output '%s'
set title 'Scenario Full FSI, %s: opening coefficient c(t) (cf. thesis figure 4.11)'
set xlabel 't [s]'
set ylabel 'c'
set y2label 'p_{in} - p_{out} [mmHg]'
set yrange [-0.05:1.1]
set y2tics
set ytics nomirror
set key bottom center
set grid
plot %s
""" % (out_png, case, ", ".join(plots))
    subprocess.run(["gnuplot"], input=script.encode(), check=True)


def dt_study(cal, items, rise, fall, results):
    """The events against dt (the calibrated run's dt among them), as a table; passes when
    every run has both events and the demo dt's four instants lie within 5 ms of the
    finest dt's (the half-dt criterion, against the converged answer)."""
    rows = [(1e3 * cal["dt"], cal)]
    for item in items:
        dt_ms, folder = item.split("=", 1)
        rows.append((float(dt_ms), check_run("dt%s" % dt_ms, folder, rise, fall, results)))
    rows.sort(key=lambda x: -x[0])
    finest = instants(rows[-1][1])
    table, ok = [], True
    for dt_ms, r in rows:
        ins = instants(r)
        shift = [None if a is None or b is None else 1e3 * (a - b) for a, b in zip(ins, finest)]
        table.append({"dt_ms": dt_ms, "opening_start_s": ins[0], "opening_ms": r.get("opening_ms"),
                      "closing_start_s": ins[2], "closing_ms": r.get("closing_ms"),
                      "closing_after_inversion_ms": None if ins[2] is None or fall is None else 1e3 * (ins[2] - fall),
                      "shift_to_finest_ms": shift, "unconverged_steps": r.get("unconverged_steps")})
        ok = ok and None not in ins
    ok = ok and all(s is not None and abs(s) < 5 for s in table[0]["shift_to_finest_ms"])
    results["dt_study"], results["dt_study_ok"] = table, ok
    for row in table:
        print("full-fsi %s dt-study dt %6.2f ms: opening at %s s, %s ms; closing at %s s (%s ms after the inversion), "
              "%s ms; instants minus the finest dt's %s ms; unconverged %s"
              % (results["case"], row["dt_ms"], row["opening_start_s"], row["opening_ms"], row["closing_start_s"],
                 row["closing_after_inversion_ms"], row["closing_ms"],
                 [None if s is None else round(s, 2) for s in row["shift_to_finest_ms"]], row["unconverged_steps"]))
    return ok


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bc", required=True)
    ap.add_argument("--case", required=True)
    ap.add_argument("--calibrated", required=True)
    ap.add_argument("--half-dt")
    ap.add_argument("--eta1")
    ap.add_argument("--eta0")
    ap.add_argument("--out", required=True)
    ap.add_argument("--extra", action="append", default=[],
                    help="LABEL=RUN: another c(t) for the plot only (e.g. an unfinished run)")
    ap.add_argument("--dt-study", action="append", default=[],
                    help="DT_MS=RUN: a run of the time-step study (the calibrated run is its demo dt)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    bc = read_csv(args.bc)
    rise, fall = inversions(bc)
    results = {"case": args.case, "dp_turns_positive_s": rise, "dp_inverts_s": fall}
    runs = {}
    cal = check_run("calibrated", args.calibrated, rise, fall, results)
    ok = all(cal["checks"].values())
    if args.half_dt:
        half = check_run("half_dt", args.half_dt, rise, fall, results)
        a, b = instants(cal), instants(half)
        shifts = [None if x is None or y is None else 1e3 * abs(x - y) for x, y in zip(a, b)]
        results["half_dt_shift_ms"] = dict(zip(["opening_start", "opening_end", "closing_start", "closing_end"], shifts))
        results["half_dt_ok"] = all(s is not None and s < 5 for s in shifts)
        ok = ok and results["half_dt_ok"]
    if args.dt_study:
        ok = dt_study(cal, args.dt_study, rise, fall, results) and ok
    if args.eta1:
        runs["eta1"] = ("eta = 1", args.eta1)
        check_run("eta1", args.eta1, rise, fall, results)
    runs["calibrated"] = ("eta = %g (calibrated)" % cal["eta"], args.calibrated)
    if args.eta0 and os.path.realpath(args.eta0) != os.path.realpath(args.calibrated):
        runs["eta0"] = ("eta = 0 (quasi-static)", args.eta0)
        check_run("eta0", args.eta0, rise, fall, results)
    elif args.eta0:  # the calibrated eta is 0: one curve
        runs["calibrated"] = ("eta = 0 (quasi-static, calibrated)", args.calibrated)
    for i, item in enumerate(args.extra):
        label, folder = item.rsplit("=", 1)  # a label may hold "=" itself ("eta = 0.1")
        runs["extra%d" % i] = (label, folder)
    png = os.path.join(os.path.abspath(args.out), "eta-comparison-%s.png" % args.case)
    plot(args.case, runs, bc, png)
    results["plot"] = png
    json.dump(results, open(os.path.join(args.out, "checks-%s.json" % args.case), "w"), indent=1)
    for k in ("calibrated", "half_dt", "eta1", "eta0"):
        if k in results:
            r = results[k]
            print("full-fsi %s %-10s eta %.3g dt %.4g: opening %s ms, closing %s ms, c < 0.95 at %s s, events %s; "
                  "checks %s" % (args.case, k, r["eta"], r["dt"], r.get("opening_ms"), r.get("closing_ms"),
                                 r["c_below_095_s"],
                                 [(e["kind"], e["start"], e["end"]) for e in r["events"]], r["checks"]))
    if "half_dt_shift_ms" in results:
        print("full-fsi %s: halving dt moves the events by %s ms" % (args.case, results["half_dt_shift_ms"]))
    print("full-fsi %s: plot %s" % (args.case, png))
    failed = [k for k, v in cal["checks"].items() if not v]
    if results.get("dt_study_ok") is False:
        failed.append("dt_study")
    if results.get("half_dt_ok") is False:
        failed.append("half_dt_shift_below_5_ms")
    print("full-fsi %s, %s: %s" % (args.case, kind_of(args.case), "PASS" if ok else "FAIL: " + ", ".join(failed)))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
