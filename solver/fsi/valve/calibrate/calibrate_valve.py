#!/usr/bin/env python3
"""Calibration of the Full FSI valve model of pulmo-fsi (thesis 4.4).

Searches the valve damping beta, the elasticity gamma, the density factor s and the leaflet
velocity fraction eta of one case so that the valve's opening and closing times fall in
target intervals (default: opening 40-110 ms, closing 25-60 ms, the issue's bounds around
the physiological 76 +- 30 ms and 42 +- 16 ms of thesis 4.4.1), and that the valve opens
after the pressure jump turns positive and closes after it inverts.

Two levels (README.md next to this file):
  1. a coarse PROXY: the valve ODE alone (Algorithm 1 with the fluid replaced), with the
     coefficients of the real valve as functions of c (fsi-valve-shape: area, int (H - H_hat),
     int g.n) and the fluid force F = A(c) dp(t) k(c, sign dp), dp = p_in - p_out from
     bc.csv, with separate coefficients for dp > 0 and dp < 0 (force_model). They start at
     1/2 (the smeared layer's half jump) and are refitted by least squares on the ode_fluid
     column of every 3D run. Thousands of candidates in seconds.
  2. 3D pulmo-fsi runs of the best proxy candidates (with the eta candidates in order), each
     in its own run folder named by its parameters and REUSED if its summary.json exists, so
     an interrupted calibration resumes where it stopped.
The coupling and the open fraction f come from the parameter files (a --try candidate may
set f as a fifth value); both enter the evaluation folders' hash.
H0 (the initial curvature term) is not searched: it follows from the valve's shape, H0 =
min over c of mean(H - H_hat) - margin, so that the elastic term pulls towards closure for
every c (model-notes section 4; pulmo-fsi refuses other signs).

Outputs in --out: shape.csv, proxy.json (ranked proxy candidates of each round),
calibration.json (every evaluation, fits, the chosen parameters), valve.prm (the valve
subsection to paste into a case's fsi.<res>.prm) and eval-*/ (3D run folders).
Only the standard library (the bare python3 of the project).
"""
import argparse
import bisect
import csv
import hashlib
import json
import os
import subprocess
import tempfile
import sys

# the scripts' one .prm reader (pipeline/pulmo_prm.py)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "..", "pipeline"))
import pulmo_prm  # noqa: E402


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def interp(xs, ys, x):
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x)
    w = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
    return ys[i - 1] * (1 - w) + ys[i] * w


class Shape:
    """The ODE coefficients of the valve as functions of c (fsi-valve-shape)."""

    def __init__(self, path):
        t = read_csv(path)
        self.c, self.area, self.cc, self.flux = t["c"], t["area"], t["curvature_change"], t["opening_flux"]
        self.h0_bound = min(cc / a for cc, a in zip(self.cc, self.area))

    def at(self, c):
        return interp(self.c, self.area, c), interp(self.c, self.cc, c), interp(self.c, self.flux, c)


def inversions(bc):
    """Times where p_in - p_out changes sign: (first rise above 0, first fall below 0 after it)."""
    t, dp = bc["t"], [a - b for a, b in zip(bc["p_in"], bc["p_out"])]
    rise = fall = None
    for i in range(1, len(t)):
        if rise is None and dp[i - 1] <= 0 < dp[i]:
            rise = t[i]
        elif rise is not None and dp[i - 1] >= 0 > dp[i]:
            fall = t[i]
            break
    return rise, fall


EVENTS_TOOL = "pulmo-valve-events"  # set from --bin in main()


def events_of_series(ts, series):
    """The valve events of each c(t) in `series` (a list over the same times `ts`) by
    pulmo-valve-events, the detector pulmo-fsi writes summary.json's valve_events with
    (pipeline/valve_events.hpp): one list of events per series."""
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        f.write(",".join(["t"] + ["c_%d" % i for i in range(len(series))]) + "\n")
        for j, t in enumerate(ts):
            f.write(",".join(["%.17g" % t] + ["%.17g" % cs[j] for cs in series]) + "\n")
        name = f.name
    try:
        found = json.loads(subprocess.check_output([EVENTS_TOOL, name]))
    finally:
        os.unlink(name)
    return [found["c_%d" % i] for i in range(len(series))]


def force_model(area, dp, c, k):
    """Proxy fluid force [N]: A(c) dp (k[0] (1 - c) + k[2] c) for dp > 0, with k[1], k[3]
    for dp < 0 (the closed valve holds a backward jump much better than it feels a forward
    one in the 3D runs)."""
    if dp >= 0:
        return area * dp * (k[0] * (1 - c) + k[2] * c)
    return area * dp * (k[1] * (1 - c) + k[3] * c)


def proxy_run(p, shape, bc, consts, k):
    """Algorithm 1 with the fluid replaced: forcing frozen over each step, one RK4 step."""
    t0, t1, dt, eps, rho = consts["t0"], consts["t1"], consts["dt"], consts["eps"], consts["rho"]
    beta, gamma, s, h0 = p["beta"], p["gamma"], p["s"], p["h0"]
    c, v, t = 0.0, 0.0, t0
    ts, cs = [t], [c]
    bt, dps = bc["t"], [a - b for a, b in zip(bc["p_in"], bc["p_out"])]
    n = int(round((t1 - t0) / dt))
    for step in range(n):
        area, cc, flux = shape.at(c)
        f = force_model(area, interp(bt, dps, t), c, k)
        a = (f - gamma * (cc - h0 * area)) / (s * 2 * eps * rho * flux)
        def rate(cc_, vv):
            return vv, a - beta * vv
        k1c, k1v = rate(c, v)
        k2c, k2v = rate(c + 0.5 * dt * k1c, v + 0.5 * dt * k1v)
        k3c, k3v = rate(c + 0.5 * dt * k2c, v + 0.5 * dt * k2v)
        k4c, k4v = rate(c + dt * k3c, v + dt * k3v)
        c += dt / 6 * (k1c + 2 * k2c + 2 * k3c + k4c)
        v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if c <= 0:
            c, v = 0.0, max(v, 0.0)
        elif c >= 1:
            c, v = 1.0, min(v, 0.0)
        t = t0 + (step + 1) * dt
        ts.append(t)
        cs.append(c)
    return ts, cs


# A duration closer than this to a bound of its interval is penalised: the issue lets a halved
# time step move an event by up to 5 ms, so a choice nearer a bound may leave the interval at
# another dt or on the second patient.
BOUND_MARGIN_MS = 5.0


def bound_margin_penalty(d, lo, hi):
    return 0.5 * max(0.0, BOUND_MARGIN_MS - min(abs(d - lo), abs(hi - d)))


def score(evs, targets, rise, fall):
    """0 when: one complete opening then one complete closing, durations in the intervals,
    opening after the jump turns positive, closing after it inverts. Otherwise a penalty in
    ms-like units. Returns (penalty, opening, closing)."""
    (o_lo, o_hi), (c_lo, c_hi) = targets
    opening = next((e for e in evs if e["kind"] == "opening"), None)
    closing = next((e for e in evs if e["kind"] == "closing"), None)
    pen = 0.0
    if opening is None:
        return 1e6, None, None
    if opening["duration"] is None:
        pen += 1e4
    else:
        d = 1e3 * opening["duration"]
        pen += max(0.0, o_lo - d) + max(0.0, d - o_hi)
        pen += 0.05 * abs(d - 76.0)  # prefer the physiological mean inside the interval
        pen += bound_margin_penalty(d, o_lo, o_hi)
    if rise is not None and opening["start"] < rise - 1e-9:
        pen += 1e3 * (rise - opening["start"])
    if closing is None:
        pen += 1e4
    elif closing["duration"] is None:
        pen += 5e3
    else:
        d = 1e3 * closing["duration"]
        pen += max(0.0, c_lo - d) + max(0.0, d - c_hi)
        pen += 0.05 * abs(d - 42.0)
        pen += bound_margin_penalty(d, c_lo, c_hi)
        if fall is not None and closing["start"] < fall - 1e-9:
            pen += 1e3 * (fall - closing["start"])
    extra = sum(1 for e in evs if e["kind"] == "opening") - 1
    pen += 500.0 * max(0, extra)
    return pen, opening, closing


def event_checks(evs, targets, fall):
    """The issue's checks that follow from the valve events alone, by name: one complete
    opening and one complete closing, their durations within `targets` [ms], the closing
    starting at or after the pressure-gradient inversion `fall`. Works on these events and
    on pulmo-fsi's (summary.json: duration null while incomplete); full_fsi_checks.py reports
    the same checks. Returns (checks, opening_ms, closing_ms)."""
    (o_lo, o_hi), (c_lo, c_hi) = targets
    openings = [e for e in evs if e["kind"] == "opening"]
    closings = [e for e in evs if e["kind"] == "closing"]
    o = openings[0] if openings and openings[0]["duration"] is not None else None
    c = closings[0] if closings and closings[0]["duration"] is not None else None
    o_ms = None if o is None else 1e3 * o["duration"]
    c_ms = None if c is None else 1e3 * c["duration"]
    checks = {
        "opens_once_closes_once": len(openings) == 1 and len(closings) == 1 and
        all(e["duration"] is not None for e in evs),
        "opening_%g_%g_ms" % (o_lo, o_hi): o_ms is not None and o_lo <= o_ms <= o_hi,
        "closing_%g_%g_ms" % (c_lo, c_hi): c_ms is not None and c_lo <= c_ms <= c_hi,
        "closing_after_inversion": c is not None and fall is not None and c["start"] >= fall,
    }
    return checks, o_ms, c_ms


def failed_checks(evs, targets, rise, fall):
    """How many of the issue's checks a c(t) fails: event_checks, and the opening starting
    after the jump turns positive. The choice among 3D runs ranks by this first, then by
    the penalty."""
    checks = event_checks(evs, targets, fall)[0]
    opening = next((e for e in evs if e["kind"] == "opening"), None)
    opens_after_rise = opening is not None and (rise is None or opening["start"] >= rise - 1e-9)
    return sum(1 for ok in list(checks.values()) + [opens_after_rise] if not ok)


def rank_key(ev, targets, rise, fall):
    return (failed_checks(ev["events"], targets, rise, fall), ev["penalty"])


def geometric(lo, hi, n):
    return [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)]


def proxy_search(shape, bc, consts, targets, h0, k, grid):
    rise, fall = inversions(bc)
    candidates, series, ts = [], [], None
    for beta in grid["beta"]:
        for gamma in grid["gamma"]:
            for s in grid["s"]:
                p = {"beta": beta, "gamma": gamma, "s": s, "h0": h0}
                ts, cs = proxy_run(p, shape, bc, consts, k)
                candidates.append(p)
                series.append(cs)
    ranked = []
    for p, evs in zip(candidates, events_of_series(ts, series)):
        pen, o, c = score(evs, targets, rise, fall)
        ranked.append({"penalty": pen, "params": p, "opening": o, "closing": c})
    ranked.sort(key=lambda r: r["penalty"])
    return ranked


def tag_of(p, eta, consts):
    """The evaluation's folder name: a hash of everything that changes its run. The coupling
    and the open fraction of the parameter files enter only when they differ from pulmo-fsi's
    defaults (explicit, 1), so the folders of earlier calibrations keep their names."""
    key = {"beta": p["beta"], "gamma": p["gamma"], "s": p["s"], "h0": p["h0"], "eta": eta, "dt": consts["dt"]}
    if consts.get("coupling", "explicit") != "explicit":
        key["coupling"] = consts["coupling"]
    f = p.get("f", consts.get("open_fraction", 1.0))
    if f != 1.0:
        key["open_fraction"] = f
    return "eval-" + hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:10]


def fsi_sets(p, eta):
    return [
        "valve/motion=full-fsi",
        "valve/valve damping=%.6g" % p["beta"],
        "valve/elasticity=%.6g" % p["gamma"],
        "valve/density factor=%.6g" % p["s"],
        "valve/initial curvature term=%.6g" % p["h0"],
        "valve/velocity fraction=%.6g" % eta,
    ] + (["valve/open fraction=%.6g" % p["f"]] if "f" in p else [])


def run_3d(args, p, eta, consts):
    folder = os.path.join(args.out, tag_of(p, eta, consts))
    summary = os.path.join(folder, "summary.json")
    if os.path.exists(summary):
        print("calibrate-valve: reusing %s" % folder, flush=True)
    else:
        cmd = []
        if args.np > 1:
            cmd = ["mpirun", "--oversubscribe", "-np", str(args.np)]
        cmd += [os.path.join(args.bin, "pulmo-fsi"), "--mesh", os.path.join(args.run, "hex.vtu"),
                "--valve", os.path.join(args.run, "valve.vtp"), "--bc", os.path.join(args.run, "circulation", "bc.csv"),
                ] + [a for f in args.prm for a in ("--prm", f)] + [
                "--set", "boundary conditions/pressure=" + args.pressure,
                "--set", "time/start time=%.6g" % consts["t0"], "--set", "time/end time=%.6g" % consts["t1"],
                "--set", "time/time step=%.6g" % consts["dt"], "--set", "output/every=1000000",
                "--set", "output/progress=false"]
        for s in fsi_sets(p, eta):
            cmd += ["--set", s]
        cmd += ["-o", folder]
        print("calibrate-valve: 3D run %s (beta %.3g, gamma %.3g, s %.3g, H0 %.4g, eta %.3g)" %
              (folder, p["beta"], p["gamma"], p["s"], p["h0"], eta), flush=True)
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        with open(folder + ".log", "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
        if rc != 0 or not os.path.exists(summary):
            tail = open(folder + ".log").read()[-600:]
            print("calibrate-valve: the 3D run failed (exit %d): %s" % (rc, tail), flush=True)
            return None
    mon = read_csv(os.path.join(folder, "monitor.csv"))
    return folder, mon


def fit_force(mon, shape, bc, k_prior):
    """Least squares of ode_fluid on the four regressors of force_model; a coefficient whose
    regressor the run never excited keeps its prior value."""
    bt, dps = bc["t"], [a - b for a, b in zip(bc["p_in"], bc["p_out"])]
    k = list(k_prior)
    for j in range(4):
        num = den = 0.0
        for t, c, f in zip(mon["t"], mon["c"], mon["ode_fluid"]):
            dp = interp(bt, dps, t)
            base = shape.at(c)[0] * dp
            w = (1 - c) if j in (0, 1) else c
            if (dp >= 0) != (j in (0, 2)):
                continue
            # the other blend term's contribution, at its current value
            other = base * (k[j + 2] * c if j < 2 else k[j - 2] * (1 - c))
            num += base * w * (f - other)
            den += (base * w) ** 2
        if den > 0:
            k[j] = num / den
    return k


def evaluation_name(folder):
    """An evaluation's folder as calibration.json records it: its name inside OUT (eval-<hash>),
    never the machine's absolute path, so that the file can be committed and read elsewhere."""
    return os.path.basename(os.path.normpath(folder))


def evaluate_3d(args, p, eta, consts, cal, budget, shape, bc, targets, rise, fall):
    """One 3D evaluation, recorded in cal["evaluations"] (a run folder with summary.json is
    reused; a new run counts against --max-3d). Returns None once that budget is spent, else
    the evaluation (with "failed" if the run stopped); the force model cal["k"] is refitted to it."""
    folder = os.path.join(args.out, tag_of(p, eta, consts))
    if not os.path.exists(os.path.join(folder, "summary.json")):
        if budget["new_runs"] >= args.max_3d:
            return None
        budget["new_runs"] += 1
    res = run_3d(args, p, eta, consts)
    if res is None:
        ev = {"folder": evaluation_name(folder), "params": p, "eta": eta, "failed": True}
        cal["evaluations"].append(ev)
        return ev
    folder, mon = res
    evs = json.load(open(os.path.join(folder, "summary.json")))["valve_events"]  # pulmo-fsi's own
    pen = score(evs, targets, rise, fall)[0]
    cal["k"] = fit_force(mon, shape, bc, cal["k"])
    ev = {"folder": evaluation_name(folder), "params": p, "eta": eta, "penalty": pen, "events": evs, "k_fit": cal["k"],
          "checks_failed": failed_checks(evs, targets, rise, fall)}
    cal["evaluations"].append(ev)
    return ev


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", required=True, help="case run folder with hex.vtu, valve.vtp, circulation/bc.csv")
    ap.add_argument("--bin", required=True, help="build bin folder (pulmo-fsi, fsi-valve-shape)")
    ap.add_argument("--prm", required=True, action="append",
                    help="pulmo-fsi parameter file of the resolution; repeat it for a case file over the defaults")
    ap.add_argument("--pressure", required=True, help="'boundary conditions/pressure' mapping")
    ap.add_argument("--out", required=True)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--t0", type=float, default=0.15)
    ap.add_argument("--t1", type=float, default=0.55)
    ap.add_argument("--dt", type=float, default=0.004)
    ap.add_argument("--eta", default="0.1,0,0.2", help="eta candidates, tried in this order")
    ap.add_argument("--max-3d", type=int, default=3, help="at most this many new 3D runs")
    ap.add_argument("--opening", default="40,110", help="target opening duration [ms]")
    ap.add_argument("--closing", default="25,60", help="target closing duration [ms]")
    ap.add_argument("--h0-margin", type=float, default=20.0, help="H0 = bound - margin [1/m]")
    ap.add_argument("--fixed-gamma", type=float, default=None,
                    help="keep the other parameters of --from and search gamma only (thesis 4.4.2)")
    ap.add_argument("--from", dest="from_json", default=None, help="calibration.json of another case")
    ap.add_argument("--try", dest="try_list", default="",
                    help="'beta,gamma,s,eta[,f]/...' (or ';'-separated): 3D candidates evaluated before the proxy's (e.g. after a 3D run "
                         "showed the proxy's force model off; f the open fraction, else the parameter files'); their "
                         "run folders are reused like the others")
    args = ap.parse_args()
    global EVENTS_TOOL
    EVENTS_TOOL = os.path.join(args.bin, "pulmo-valve-events")
    os.makedirs(args.out, exist_ok=True)
    targets = (tuple(float(x) for x in args.opening.split(",")), tuple(float(x) for x in args.closing.split(",")))
    shape_csv = os.path.join(args.out, "shape.csv")
    if not os.path.exists(shape_csv):
        with open(shape_csv + ".tmp", "w") as f:
            subprocess.check_call([os.path.join(args.bin, "fsi-valve-shape"), os.path.join(args.run, "valve.vtp"), "20"],
                                  stdout=f)
        os.replace(shape_csv + ".tmp", shape_csv)
    shape = Shape(shape_csv)
    bc = read_csv(os.path.join(args.run, "circulation", "bc.csv"))
    rise, fall = inversions(bc)
    consts = {"t0": args.t0, "t1": args.t1, "dt": args.dt, "eps": 2.5e-3, "rho": 1060.0}
    prm = pulmo_prm.read(*args.prm)  # in order: a later file overrides
    consts["eps"] = pulmo_prm.get_float(prm, "valve/half thickness", consts["eps"])
    consts["rho"] = pulmo_prm.get_float(prm, "physics/density", consts["rho"])
    if "valve/coupling" in prm:
        consts["coupling"] = prm["valve/coupling"]
    if "valve/open fraction" in prm:
        consts["open_fraction"] = pulmo_prm.get_float(prm, "valve/open fraction")
    h0 = shape.h0_bound - args.h0_margin
    print("calibrate-valve: %s: min over c of mean(H - H_hat) = %.1f 1/m -> H0 = %.1f 1/m; dp inverts at %s s, %s s"
          % (args.run, shape.h0_bound, h0, rise, fall), flush=True)
    cal_path = os.path.join(args.out, "calibration.json")
    cal = json.load(open(cal_path)) if os.path.exists(cal_path) else {"evaluations": []}
    for e in cal["evaluations"]:  # files written before evaluation_name() held absolute paths
        e["folder"] = evaluation_name(e["folder"])
    cal.setdefault("k", [0.5, 0.5, 0.5, 0.5])
    for e in cal["evaluations"]:  # the stored events under this version's score
        if not e.get("failed"):
            e["penalty"] = score(e["events"], targets, rise, fall)[0]
            e["checks_failed"] = failed_checks(e["events"], targets, rise, fall)
    grid = {"beta": [0, 5, 10, 20, 40, 80], "gamma": geometric(0.005, 2.0, 17), "s": geometric(0.25, 64, 9)}
    base = None
    if args.from_json:
        base = json.load(open(args.from_json))["chosen"]
        grid = {"beta": [base["beta"]], "gamma": geometric(0.005, 5.0, 41), "s": [base["s"]]}
    etas = [float(x) for x in args.eta.split(",")] if base is None else [base["eta"]]
    budget = {"new_runs": 0}
    chosen = None
    rounds = cal.setdefault("proxy_rounds", [])
    for item in filter(None, args.try_list.replace("/", ";").split(";")):  # '/' passes through make and sh
        values = [float(x) for x in item.split(",")]
        beta, gamma, s_, eta = values[:4]
        p = {"beta": beta, "gamma": gamma, "s": s_, "h0": h0}
        if len(values) > 4:
            p["f"] = values[4]  # the open fraction, else the parameter files' value
        if any(e["folder"] == tag_of(p, eta, consts) for e in cal["evaluations"]):
            continue
        ev = evaluate_3d(args, p, eta, consts, cal, budget, shape, bc, targets, rise, fall)
        if ev is None or ev.get("failed"):
            continue
        ev["source"] = "--try"
        print("calibrate-valve: 3D (--try) penalty %.1f, events %s" % (ev["penalty"], ev["events"]), flush=True)
    json.dump(cal, open(cal_path, "w"), indent=1)
    best_tried = min((e for e in cal["evaluations"] if not e.get("failed")),
                     key=lambda e: rank_key(e, targets, rise, fall), default=None)
    if best_tried is not None and failed_checks(best_tried["events"], targets, rise, fall) == 0:
        chosen = best_tried
    while chosen is None:
        k = cal["k"]
        ranked = proxy_search(shape, bc, consts, targets, h0, k, grid)
        rounds.append({"k": k, "best": ranked[:5]})
        json.dump(rounds, open(os.path.join(args.out, "proxy.json"), "w"), indent=1)
        best = ranked[0]
        print("calibrate-valve: proxy (k %s): best beta %.3g gamma %.3g s %.3g, penalty %.1f, opening %s, "
              "closing %s" % (["%.3f" % x for x in k], best["params"]["beta"], best["params"]["gamma"], best["params"]["s"],
                              best["penalty"], best["opening"], best["closing"]), flush=True)
        # The next 3D candidate: the best proxy parameters with the first eta not yet run.
        p = best["params"]
        done = {e["folder"] for e in cal["evaluations"]}
        eta = next((e for e in etas if tag_of(p, e, consts) not in done), None)
        if eta is None:
            break
        ev = evaluate_3d(args, p, eta, consts, cal, budget, shape, bc, targets, rise, fall)
        if ev is None:
            break
        json.dump(cal, open(cal_path, "w"), indent=1)
        if ev.get("failed"):
            continue
        pen = ev["penalty"]
        print("calibrate-valve: 3D: penalty %.1f, events %s; refit k %s" % (pen, ev["events"],
                                                                       ["%.3f" % x for x in cal["k"]]),
              flush=True)
        if ev["checks_failed"] == 0:
            chosen = ev
            break
    good = [e for e in cal["evaluations"] if not e.get("failed")]
    if chosen is None and good:
        chosen = min(good, key=lambda e: rank_key(e, targets, rise, fall))
        print("calibrate-valve: no 3D evaluation met every target; the best one is kept", flush=True)
    if chosen is None:
        print("calibrate-valve: no 3D evaluation succeeded", file=sys.stderr)
        return 3
    p = chosen["params"]
    failed = failed_checks(chosen["events"], targets, rise, fall)
    cal["chosen"] = dict(p, eta=chosen["eta"], folder=chosen["folder"], penalty=chosen["penalty"],
                         checks_failed=failed, meets_targets=failed == 0)
    cal["targets_ms"] = {"opening": list(targets[0]), "closing": list(targets[1])}
    cal["pressure_inversions_s"] = [rise, fall]
    json.dump(cal, open(cal_path, "w"), indent=1)
    with open(os.path.join(args.out, "valve.prm"), "w") as f:
        f.write("# Full FSI valve parameters calibrated by solver/fsi/valve/calibrate/calibrate_valve.py on %s\n"
                % os.path.relpath(args.run))
        f.write("subsection valve\n")
        for s in fsi_sets(p, chosen["eta"]):
            k, v = s.split("=")
            f.write("  set %s = %s\n" % (k.split("/")[1], v))
        f.write("end\n")
    print("calibrate-valve: chosen %s -> %s" % (cal["chosen"], os.path.join(args.out, "valve.prm")), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
