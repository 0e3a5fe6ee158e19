"""The checks of the Scenario Trial validation on a pipeline run folder
runs/<case>/<RES>/ (trial/ from pulmo-fsi, trial-post/ from pulmo-post, circulation/bc.csv,
surface.quality.json): prints each figure, writes them to a JSON file, exits 1 when a
check fails. See scenario_trial.sh for what is checked. Standard library only."""
import csv
import json
import math
import os
import sys

# the scripts' one .prm reader (pipeline/pulmo_prm.py)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline"))
import pulmo_prm  # noqa: E402

MMHG = 133.322
SLICE_MIN, SLICE_MAX = 0.4, 2.0      # m/s, peak |u| on the slice in systole
MASS_TOL = 0.01                      # of the peak inflow
BIFURCATION_TOL = 2 * MMHG           # Pa
BAND_SHARE = 0.9                     # of the drop across the closed valve
BAND_MIN_DROP = 1 * MMHG             # Pa: a closed step with a smaller drop tests nothing


def table(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"scenario_trial: {path} has no rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def interpolate(ts, vs, t):
    if not ts[0] - 1e-12 <= t <= ts[-1] + 1e-12:
        raise ValueError(f"t = {t} outside [{ts[0]}, {ts[-1]}]")
    for i in range(1, len(ts)):
        if t <= ts[i]:
            a = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
            return vs[i - 1] + a * (vs[i] - vs[i - 1])
    return vs[-1]


def pressure_map(used_prm):
    """'boundary conditions/pressure = inlet: p_in; outlet_1: p_out' of the solver's used
    parameters, as {boundary: bc.csv column or number}."""
    value = pulmo_prm.get(used_prm, "boundary conditions/pressure")
    if value is None:
        sys.exit(f"scenario_trial: {used_prm} sets no 'boundary conditions/pressure'")
    items = value.split(";")
    return {k.strip(): v.strip() for k, v in (i.split(":", 1) for i in items if ":" in i)}


def opening_at(monitor, t, dt):
    """c at an output time: monitor.csv's row at t; the initial output (before the first
    step) takes the first step's c."""
    ts = monitor["t"]
    for i, tm in enumerate(ts):
        if abs(tm - t) <= 0.25 * dt:
            return monitor["c"][i]
    if t < ts[0]:
        return monitor["c"][0]
    raise ValueError(f"no monitor row at output time {t}")


def main(run_dir, out_json):
    trial, post = f"{run_dir}/trial", f"{run_dir}/trial-post"
    monitor = table(f"{trial}/monitor.csv")
    summary = json.load(open(f"{trial}/summary.json"))
    bench = table(f"{post}/benchmarks.csv")
    bounds = table(f"{post}/boundaries.csv")
    band = table(f"{post}/valve_band.csv")
    post_json = json.load(open(f"{post}/post.json"))
    bc = table(f"{run_dir}/circulation/bc.csv")
    caps = json.load(open(f"{run_dir}/surface.quality.json"))["caps"]
    mapping = pressure_map(f"{trial}/fsi.used.prm")
    dt = monitor["t"][1] - monitor["t"][0]
    times = bench["t"]
    c_out = [opening_at(monitor, t, dt) for t in times]
    systole = [i for i, c in enumerate(c_out) if c >= 1 - 1e-12]
    closed = [i for i, c in enumerate(c_out) if c <= 1e-12]
    inlet = [c["name"] for c in caps if c["tag"] == 2]
    outlets = [c["name"] for c in caps if c["tag"] >= 3]
    results, failures = {"run": run_dir, "output_steps": len(times)}, []

    def check(name, ok, text):
        print(f"  [{'ok' if ok else 'FAIL'}] {name}: {text}")
        if not ok:
            failures.append(name)

    print(f"scenario_trial: {run_dir}: {len(times)} output steps in [{times[0]:.4g}, {times[-1]:.4g}] s; "
          f"systole (c = 1) at {len(systole)}, valve closed (c = 0) at {len(closed)}")
    print(f"  valve events (pulmo-fsi): {summary.get('valve_events')}")
    print(f"  run: {summary.get('steps')} steps, {summary.get('cells')} cells, {summary.get('ranks')} ranks, "
          f"wall time {summary.get('wall_time_s')} s, mean step {summary.get('mean_step_s', {}).get('total')} s")
    if not systole:
        sys.exit("scenario_trial: no output step with the valve open")

    # 1. Peak velocity on the slice upstream of the valve, in systole.
    peak_i = max(systole, key=lambda i: bench["max_velocity_slice"][i])
    peak = bench["max_velocity_slice"][peak_i]
    sl = post_json["slice"]
    results["slice"] = {"peak_m_per_s": peak, "t_s": times[peak_i], "origin_m": sl["origin"], "normal": sl["normal"],
                        "radius_m": sl["radius"], "cut_points": sl["cut_points"]}
    check("slice velocity", SLICE_MIN <= peak <= SLICE_MAX,
          f"peak max|u| on the slice {peak:.3f} m/s at t = {times[peak_i]:.3f} s (want {SLICE_MIN} to {SLICE_MAX}); "
          f"slice {1e3 * math.dist(sl['origin'], post_json['valve']['centre']):.1f} mm upstream of the valve centre, "
          f"radius {1e3 * sl['radius']:.1f} mm, {sl['cut_points']} cut points")

    # 2. Mass balance at every output step (pulmo-post's own boundary integrals).
    q_in = [-v for v in bounds[f"Q_{inlet[0]}"]]
    q_out = [sum(bounds[f"Q_{o}"][i] for o in outlets) for i in range(len(times))]
    peak_in = max(q_in)
    worst_i = max(range(len(times)), key=lambda i: abs(q_in[i] - q_out[i]))
    worst = abs(q_in[worst_i] - q_out[worst_i])
    mq_in = [-v for v in monitor[f"Q_{inlet[0]}"]]
    mworst = max(abs(mq_in[i] - sum(monitor[f"Q_{o}"][i] for o in outlets)) for i in range(len(mq_in)))
    results["mass"] = {"peak_inflow_m3_per_s": peak_in, "worst_imbalance_m3_per_s": worst, "t_s": times[worst_i],
                       "relative_to_peak": worst / peak_in, "monitor_every_step_relative": mworst / max(mq_in)}
    check("mass balance", worst <= MASS_TOL * peak_in,
          f"peak inflow {1e6 * peak_in:.2f} mL/s; worst |Q_in - sum Q_out| {1e6 * worst:.3g} mL/s at t = "
          f"{times[worst_i]:.3f} s = {100 * worst / peak_in:.3f} % of the peak (want <= {100 * MASS_TOL:g} %); "
          f"every solver step (monitor.csv): {100 * mworst / max(mq_in):.3f} %")

    # 3. Bifurcation pressure against the imposed outlet pressure, in systole.
    period = bc["t"][-1] - bc["t"][0]
    def imposed(name, t):
        v = mapping.get(name)
        if v is None:
            sys.exit(f"scenario_trial: no pressure condition for {name} in fsi.used.prm")
        if v in bc:
            return interpolate(bc["t"], bc[v], bc["t"][0] + (t - bc["t"][0]) % period)
        try:
            return float(v)
        except ValueError:
            sys.exit(f"scenario_trial: outlet {name}: pressure '{v}' is neither a bc.csv column nor a number")
    diffs = [(bench["p_bifurcation"][i] - sum(imposed(o, times[i]) for o in outlets) / len(outlets), i) for i in systole]
    worst_d, worst_bi = max(diffs, key=lambda d: abs(d[0]))
    bif = post_json["bifurcation"]
    results["bifurcation"] = {"worst_difference_Pa": worst_d, "worst_difference_mmHg": worst_d / MMHG,
                              "t_s": times[worst_bi], "centre_m": bif["centre"], "radius_m": bif["radius"],
                              "per_step": [{"t_s": times[i], "p_bifurcation_Pa": bench["p_bifurcation"][i],
                                            "p_outlet_imposed_Pa": bench["p_bifurcation"][i] - d} for d, i in diffs]}
    check("bifurcation pressure", abs(worst_d) <= BIFURCATION_TOL,
          f"largest |p_bifurcation - p_outlet imposed| in systole {abs(worst_d) / MMHG:.3f} mmHg "
          f"({worst_d:+.1f} Pa) at t = {times[worst_bi]:.3f} s (want <= 2 mmHg); sphere at "
          f"({', '.join(f'{1e3 * x:.1f}' for x in bif['centre'])}) mm, radius {1e3 * bif['radius']:.1f} mm; "
          f"outlets {', '.join(f'{o} <- {mapping.get(o)}' for o in outlets)}")

    # 4. Closed valve: share of the drop across it within |phi| <= eps + h.
    vb = post_json.get("valve_band")
    if vb is None:
        sys.exit("scenario_trial: pulmo-post wrote no valve band results (post.json 'valve_band')")
    tested = [i for i in closed if band["lines"][i] > 0 and abs(band["dp_lines"][i]) >= BAND_MIN_DROP]
    steps = [{"t_s": times[i], "dp_lines_Pa": band["dp_lines"][i], "dp_band_Pa": band["dp_band"][i],
              "share": band["band_fraction"][i], "share_min_line": band["band_fraction_min"][i],
              "lines": int(band["lines"][i])} for i in closed]
    results["valve_band"] = {"eps_m": vb["half_thickness"], "h_m": vb["cell_size"], "band_m": vb["band"],
                             "half_length_m": vb["half_length"], "lines": vb["lines"], "closed_steps": steps}
    for s in steps:
        print(f"      closed t = {s['t_s']:.3f} s: drop along the lines {s['dp_lines_Pa']:+.1f} Pa, within the band "
              f"{s['dp_band_Pa']:+.1f} Pa, share {s['share']:.4f} (lowest line {s['share_min_line']:.4f}), "
              f"{s['lines']} lines")
    if not tested:
        check("closed valve band", False, f"no closed output step with a drop of at least {BAND_MIN_DROP:.0f} Pa")
    else:
        low = min(tested, key=lambda i: band["band_fraction"][i])
        results["valve_band"]["lowest_share"] = band["band_fraction"][low]
        check("closed valve band", all(band["band_fraction"][i] >= BAND_SHARE for i in tested),
              f"lowest share of the drop within |phi| <= eps + h = {1e3 * vb['half_thickness']:.2f} + "
              f"{1e3 * vb['cell_size']:.2f} mm: {band['band_fraction'][low]:.4f} at t = {times[low]:.3f} s over "
              f"{len(tested)} closed steps with |drop| >= 1 mmHg (want >= {BAND_SHARE}); {vb['lines']} lines of "
              f"+-{1e3 * vb['half_length']:.1f} mm")

    results["failures"] = failures
    with open(out_json, "w") as f:
        json.dump(results, f, indent=2)
    print(f"scenario_trial: {'FAILED: ' + ', '.join(failures) if failures else 'all checks passed'} ({out_json})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
