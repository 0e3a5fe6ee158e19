#!/usr/bin/env python3
"""The pressures a resistance-outlet run put on its outlets, as a bc.csv to replay.

    replay_bc.py MONITOR.csv 'outlet_1: R1; ...' OUT.csv

Writes OUT.csv with t and one column p_<outlet> = R_k Q_k(t) per outlet (p_d = 0), from rest at
t = 0, and prints the pressure map that reads them ('outlet_1: p_outlet_1; ...'). Pressure
outlets with that map carry the resistance run's flow history, so that the two runs' solver
costs compare on the same flow (validation.outlets.*, tests/bench/outlets). Standard library."""
import csv
import sys

monitor, resistance_map, out = sys.argv[1:4]
rows = list(csv.DictReader(open(monitor)))
r = dict((k.strip(), float(v)) for k, v in (e.split(":") for e in resistance_map.split(";") if e.strip()))
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["t"] + ["p_" + n for n in r])
    w.writerow([0.0] + [0.0] * len(r))  # at rest
    for row in rows:
        w.writerow([row["t"]] + ["%.9g" % (r[n] * float(row["Q_" + n])) for n in r])
print("; ".join("%s: p_%s" % (n, n) for n in r))
