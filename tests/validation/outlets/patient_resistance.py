#!/usr/bin/env python3
"""patient_resistance.sh's arithmetic. Standard library only.

  patient_resistance.py total --bc BC --equal RUN
      R_total = (<p_AR,PUL> - <p_VEN,PUL>) / <Q_in> over the equal-pressure run's systole
      (the steps where its valve is open, c > 0): with the outlets at p_VEN,PUL + R Q, the
      equal-pressure run's flow gives its mean systolic outlet pressure.
  patient_resistance.py compare --bc BC --equal RUN --resistance RUN [--out JSON]
      the two runs side by side: valve events, peak inflow, systolic mean outlet pressure.
"""
import argparse
import bisect
import csv
import json
import sys


def read(path):
    rows = list(csv.DictReader(open(path)))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def at(table, name, t):
    ts = table["t"]
    i = min(max(bisect.bisect_left(ts, t), 1), len(ts) - 1)
    w = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
    return (1 - w) * table[name][i - 1] + w * table[name][i]


def systole(mon):
    return [i for i, c in enumerate(mon["c"]) if c > 0]


def outlet_pressure(mon, i):
    names = [k[2:] for k in mon if k.startswith("Q_outlet")]
    q = sum(mon["Q_" + n][i] for n in names)
    return sum(mon["p_" + n][i] * mon["Q_" + n][i] for n in names) / q if q else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["total", "compare"])
    ap.add_argument("--bc", required=True)
    ap.add_argument("--equal", required=True)
    ap.add_argument("--resistance")
    ap.add_argument("--out")
    a = ap.parse_args()
    bc, eq = read(a.bc), read(a.equal + "/monitor.csv")
    sys_eq = systole(eq)
    mean = lambda xs: sum(xs) / len(xs)
    if a.what == "total":
        dp = mean([at(bc, "p_out", eq["t"][i]) - at(bc, "p_ven", eq["t"][i]) for i in sys_eq])
        q = mean([-eq["Q_inlet"][i] for i in sys_eq])
        print("%.6g" % (dp / q))
        return 0
    res = read(a.resistance + "/monitor.csv")
    out = {}
    table = ["| outlets | opening (start, duration) | closing (start, duration) | peak inflow [mL/s] | "
             "systolic mean outlet pressure [mmHg] | unconverged steps |", "|---|---|---|---|---|---|"]
    for name, run, mon in (("equal pressure (p_AR,PUL)", a.equal, eq), ("Murray resistances, p_VEN,PUL", a.resistance, res)):
        s = json.load(open(run + "/summary.json"))
        ev = {e["kind"]: e for e in s["valve_events"]}
        ps = [outlet_pressure(mon, i) for i in systole(mon)]
        row = {"events": s["valve_events"], "peak_inflow_m3_s": max(-q for q in mon["Q_inlet"]),
               "systolic_outlet_pressure_Pa": mean(ps) if ps else None, "unconverged_steps": s["unconverged_steps"]}
        out[name] = row
        fmt = lambda e: "%.3f s, %.0f ms" % (e["start"], 1e3 * e["duration"]) if e else "-"
        table.append("| %s | %s | %s | %.1f | %s | %d |" % (
            name, fmt(ev.get("opening")), fmt(ev.get("closing")), 1e6 * row["peak_inflow_m3_s"],
            "%.2f" % (row["systolic_outlet_pressure_Pa"] / 133.322) if ps else "-", row["unconverged_steps"]))
    print("\n".join(table))
    if a.out:
        json.dump(out, open(a.out, "w"), indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
