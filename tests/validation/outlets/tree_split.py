#!/usr/bin/env python3
"""The tree case's flow split with Murray resistance outlets against the network that the
3D branches and the outlets' resistances make (issue 21), and the equal-pressure split
beside it. Standard library only.

  tree_split.py --truth truth.json --quality surface.quality.json --viscosity MU
                --resistance-run RUN --resistance-prm PRM_TEXT --equal-run RUN
                [--physiological-run RUN] [--out JSON]

The network: every vessel of truth.json's tree a Poiseuille resistance 8 mu L / (pi r^4)
(its centreline length and radius), the trunk below them too (lengths/trunk,
diameters/trunk), each outlet vessel ending in its R_k to p_d; the inlet pressure and p_d
of the run (the last row of monitor.csv; steady; p_d = 0). Passes when every outlet's flow is within
10 % of the network's. The network is driven by the 3D inlet's mean pressure.
"""
import argparse
import csv
import json
import math
import sys


def poiseuille(mu, length_mm, radius_mm):
    return 8 * mu * 1e-3 * length_mm / (math.pi * (1e-3 * radius_mm) ** 4)


def last_row(run):
    rows = list(csv.DictReader(open(run + "/monitor.csv")))
    return {k: float(v) for k, v in rows[-1].items()}


def cap_of_opening(truth, quality):
    """truth.json's opening name -> the cap name of the surface stage (nearest centroid)."""
    out = {}
    for o in truth["boundaries"]:
        cap = min(quality["caps"], key=lambda c: math.dist([1e3 * x for x in c["centroid_m"]], o["centre"]))
        out[o["name"]] = cap["name"]
    return out


def network(truth, mu, resistance, dp):
    """Outlet cap name -> predicted flow [m^3/s] for an inlet dp above p_d."""
    tree = truth["tree"]
    branches = {b["name"]: b for b in tree["branches"]}
    children = {}
    for b in tree["branches"]:
        children.setdefault(b["parent"], []).append(b["name"])
    opening = {o["name"]: o for o in truth["boundaries"]}

    def outlet_name(b):
        return "outlet_" + b

    def r_eq(name):
        b = branches[name]
        own = poiseuille(mu, b["length"], b["radius"])
        if b["outlet"]:
            return own + resistance[outlet_name(name)]
        return own + 1 / sum(1 / r_eq(c) for c in children[name])

    r_trunk = poiseuille(mu, truth["lengths"]["trunk"], truth["diameters"]["trunk"] / 2)
    roots = children["trunk"]
    r_below = 1 / sum(1 / r_eq(c) for c in roots)
    q_total = dp / (r_trunk + r_below)
    flows = {}

    def share(names, q, p):  # p: the pressure above p_d where these vessels start
        for n in names:
            qn = p / r_eq(n)
            b = branches[n]
            if b["outlet"]:
                flows[outlet_name(n)] = qn
            else:
                share(children[n], qn, p - qn * poiseuille(mu, b["length"], b["radius"]))

    share(roots, q_total, dp - q_total * r_trunk)
    assert all(k in opening for k in flows)
    return flows


def physiological(run, truth, mu, resistance, cap):
    """At a physiological flow: each outlet's flow and share against the network's."""
    row = last_row(run)
    predicted = network(truth, mu, resistance, row["p_inlet"])
    q_in, total = -row["Q_inlet"], sum(predicted.values())
    out = []
    for o in sorted(predicted, key=lambda o: int(cap[o].split("_")[1])):
        q = row["Q_" + cap[o]]
        out.append({"outlet": cap[o], "network_m3_s": predicted[o], "run_m3_s": q, "flow_error": q / predicted[o] - 1,
                    "share_error": (q / q_in) / (predicted[o] / total) - 1})
    worst_flow = max(abs(x["flow_error"]) for x in out)
    worst_share = max(abs(x["share_error"]) for x in out)
    print("tree split at %.1f mL/s (network %.1f): outlets' flows within %.1f %% of the network's, their shares "
          "within %.1f %%" % (1e6 * q_in, 1e6 * total, 100 * worst_flow, 100 * worst_share))
    return {"outlets": out, "inflow_m3_s": q_in, "inflow_network_m3_s": total, "worst_flow_error": worst_flow,
            "worst_share_error": worst_share}


def parse_map(text):
    out = {}
    for entry in text.split(";"):
        if entry.strip():
            name, value = entry.split(":")
            out[name.strip()] = float(value)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--truth", required=True)
    ap.add_argument("--quality", required=True)
    ap.add_argument("--viscosity", type=float, required=True)
    ap.add_argument("--resistance-run", required=True)
    ap.add_argument("--resistance-prm", required=True, help="the 'boundary conditions/resistance' text")
    ap.add_argument("--equal-run", required=True)
    ap.add_argument("--physiological-run", help="the same outlets at a physiological flow: its split is compared")
    ap.add_argument("--out")
    a = ap.parse_args()
    truth, quality = json.load(open(a.truth)), json.load(open(a.quality))
    cap = cap_of_opening(truth, quality)
    r_cap = parse_map(a.resistance_prm)
    resistance = {o: r_cap[c] for o, c in cap.items() if c != "inlet"}
    res, eq = last_row(a.resistance_run), last_row(a.equal_run)
    # the network is driven by the 3D inlet's mean pressure (p_d = 0), so that the inlet
    # treatment's own loss stays out of the comparison
    predicted = network(truth, a.viscosity, resistance, res["p_inlet"])
    q_in_res, q_in_eq = -res["Q_inlet"], -eq["Q_inlet"]
    rows, worst = [], 0.0
    print("| outlet | diameter [mm] | R_k [Pa s/m^3] | network [mL/s] | 3D resistance [mL/s] | error | "
          "share (resistance) | share (equal pressure) |")
    print("|---|---|---|---|---|---|---|---|")
    caps = {c["name"]: c for c in quality["caps"]}
    for o in sorted(predicted, key=lambda o: int(cap[o].split("_")[1])):
        c = cap[o]
        q3 = res["Q_" + c]
        err = q3 / predicted[o] - 1
        worst = max(worst, abs(err))
        rows.append({"outlet": c, "truth": o, "diameter_mm": 1e3 * caps[c]["diameter_m"], "R": resistance[o],
                     "network_m3_s": predicted[o], "resistance_run_m3_s": q3, "error": err,
                     "share_resistance": q3 / q_in_res, "share_equal_pressure": eq["Q_" + c] / q_in_eq})
        print("| %s | %.1f | %.3g | %.3f | %.3f | %+.1f %% | %.4f | %.4f |" % (
            c, rows[-1]["diameter_mm"], resistance[o], 1e6 * predicted[o], 1e6 * q3, 100 * err,
            rows[-1]["share_resistance"], rows[-1]["share_equal_pressure"]))
    result = {"outlets": rows, "worst_error": worst, "inflow_resistance_run_m3_s": q_in_res,
              "inflow_network_m3_s": sum(predicted.values()), "inflow_equal_pressure_run_m3_s": q_in_eq,
              "pass": worst < 0.10}
    if a.physiological_run:
        result["physiological"] = physiological(a.physiological_run, truth, a.viscosity, resistance, cap)
    print("tree split: inflow %.2f mL/s (network %.2f); worst outlet error %.1f %% (< 10 %%): %s" % (
        1e6 * q_in_res, 1e6 * result["inflow_network_m3_s"], 100 * worst, "PASS" if result["pass"] else "FAIL"))
    if a.out:
        json.dump(result, open(a.out, "w"), indent=1)
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
