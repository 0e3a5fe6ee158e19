#!/usr/bin/env python3
"""two_way.sh's comparison (issue 23). Standard library only.

  two_way.py --circulation DIR --work DIR --out JSON

DIR/circulation.csv is the 0D model alone (its limit-cycle beat); WORK holds the runs
one-way, two-way-dt0.004, two-way-dt0.0001, two-way-beats and two-way-beat-tight-x1. Writes JSON with the figures
and exits 1 when a check fails:
  - every two-way run: no unconverged step;
  - the coupled beats (default and tight valve-velocity solve): the blood volume (0D
    compartments + RCR capacitors; the 3D volume is rigid) after the first beat within 1e-6
    of its start.
Flows in mL/s, volumes in mL, pressures in mmHg, times in s.
"""
import argparse
import csv
import json
import os
import sys

PA_PER_MMHG = 133.322
WINDOW = (0.15, 0.55)


def read(path):
    rows = list(csv.DictReader(open(path)))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def in_window(t, lo=WINDOW[0], hi=WINDOW[1]):
    return [i for i, x in enumerate(t) if lo - 1e-9 <= x <= hi + 1e-9]


def integral(t, q, idx):
    """Trapezoidal integral of q over the samples idx (consecutive)."""
    return sum(0.5 * (q[a] + q[b]) * (t[b] - t[a]) for a, b in zip(idx, idx[1:]))


def events(summary):
    out = {}
    for e in summary.get("valve_events", []):
        out.setdefault(e["kind"], [e["start"], e["end"]])
    return out


def zero_d_alone(folder):
    c = read(os.path.join(folder, "circulation.csv"))
    s = json.load(open(os.path.join(folder, "summary.json")))
    idx = in_window(c["t"])
    q = c["Q_PV"]
    return {
        "Q_PV_peak": max(q[i] for i in idx),
        "Q_PV_volume_window": integral(c["t"], q, idx),
        "stroke_volume": max(c["V_RV"]) - min(c["V_RV"]),
        "p_RV_peak": max(c["p_RV"]),
        "p_AR_PUL_peak": max(c["p_AR_PUL"]),
        "pressure_inversions": s.get("inversions", {}),
    }


def one_way(run, bc_folder):
    m = read(os.path.join(run, "monitor.csv"))
    s = json.load(open(os.path.join(run, "summary.json")))
    q = [-1e6 * x for x in m["Q_inlet"]]
    idx = list(range(len(q)))
    bc = read(os.path.join(bc_folder, "bc.csv"))
    bidx = in_window(bc["t"])
    return {
        "inflow_peak": max(q),
        "inflow_volume_window": integral(m["t"], q, idx),
        "p_RV_peak_imposed": max(bc["p_in"][i] for i in bidx) / PA_PER_MMHG,
        "p_AR_PUL_peak_imposed": max(bc["p_out"][i] for i in bidx) / PA_PER_MMHG,
        "valve_events": events(s),
        "unconverged_steps": s["unconverged_steps"],
        "krylov_its_mean": s["krylov_its_mean"],
        "wall_time_s": s["wall_time_s"],
    }


def two_way(run):
    m = read(os.path.join(run, "monitor.csv"))
    s = json.load(open(os.path.join(run, "summary.json")))
    c = s["circulation"]
    q = [-1e6 * x for x in m["Q_inlet"]]
    idx = list(range(len(q)))
    v = m["0d_V_RV"]
    return {
        "steps": s["steps"],
        "inflow_peak": max(q),
        "inflow_volume_window": integral(m["t"], q, idx),
        "ejected_volume": c["ejected_volume_mL"],
        "V_RV_start": v[0] + 0.0,
        "V_RV_min": min(v),
        "p_RV_peak": c["p_RV_max_mmHg"],
        "p_AR_PUL_peak": c["p_AR_PUL_max_mmHg"],
        "valve_events": events(s),
        "volume_drift_max": c["volume_drift_max"],
        "p_RV_linearisation_error_max": c["p_RV_linearisation_error_max_mmHg"],
        "unconverged_steps": s["unconverged_steps"],
        "retried_steps": s["retried_steps"],
        "krylov_its_mean": s["krylov_its_mean"],
        "krylov_its_max": s["krylov_its_max"],
        "wall_time_s": s["wall_time_s"],
        "beats": c["beats"],
    }


def beats(run):
    """The coupled beats: the volume balance after the first and the change of V_RV per beat."""
    m = read(os.path.join(run, "monitor.csv"))
    r = two_way(run)
    s = json.load(open(os.path.join(run, "summary.json")))
    start = s["circulation"]["blood_volume_start_mL"]
    first = r["beats"][0]["end_time_s"]
    i = min(range(len(m["t"])), key=lambda k: abs(m["t"][k] - first))
    r["blood_volume_start"] = start
    r["volume_drift_after_beat_1"] = abs(m["0d_blood_volume"][i] - start) / start
    r["V_RV_change_per_beat"] = [b["V_RV_change_mL"] for b in r["beats"]]
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--circulation", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    w = lambda name: os.path.join(a.work, name)
    result = {
        "case": "patient-a, demo resolution",
        "window_s": list(WINDOW),
        "units": "mL/s, mL, mmHg, s",
        "zero_d_alone": zero_d_alone(a.circulation),
        "one_way": one_way(w("one-way"), a.circulation),
        "two_way_dt0.004": two_way(w("two-way-dt0.004")),
        "two_way_dt0.0001": two_way(w("two-way-dt0.0001")),
        "two_way_beats_dt0.004": beats(w("two-way-beats")),
        "two_way_beat_tight_x1_dt0.004": beats(w("two-way-beat-tight-x1")),
    }
    failures = []
    for k in ("two_way_dt0.004", "two_way_dt0.0001", "two_way_beats_dt0.004", "two_way_beat_tight_x1_dt0.004"):
        if result[k]["unconverged_steps"] != 0:
            failures.append("%s: %d unconverged steps" % (k, result[k]["unconverged_steps"]))
    for k in ("two_way_beats_dt0.004", "two_way_beat_tight_x1_dt0.004"):
        drift = result[k]["volume_drift_after_beat_1"]
        if drift > 1e-6:
            failures.append("%s: blood volume drift after one coupled beat %.3g > 1e-6" % (k, drift))
    result["checks"] = {"passed": not failures, "failures": failures}
    with open(a.out, "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result, indent=2))
    if failures:
        sys.exit("two_way: " + "; ".join(failures))


if __name__ == "__main__":
    main()
