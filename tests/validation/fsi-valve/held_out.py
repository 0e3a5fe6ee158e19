#!/usr/bin/python3
"""Full FSI with the shipped valve parameters on cases they were not calibrated on (issue 19).

    held_out.py SOURCE_DIR BUILD_DIR WORK_DIR [--thesis-inputs DIR]

The cases: patient-a (held out), patient-b (the calibration case: listed as a reproduction)
and the five generated patients L1-L5 of the landmarks validation (the GENERATED list of
tests/validation/landmarks/seven_patients.py, one list for both), made by pulmo-synth as
bare STL surfaces (its landmarks and provenance removed, so that the pipeline finds the
landmarks and the length unit itself). `make -f pipeline/stages.mk patient RES=demo` runs the
whole chain on each with no option set, into WORK_DIR/runs (make reuses what is up to date).
--thesis-inputs DIR (patient-a's `make patient RES=thesis` folder; by default
$PULMO_VALVE_INPUTS/patient-a/thesis, or SOURCE_DIR/runs/patient-a/thesis, where it exists) adds Full FSI at thesis
resolution (dt = 0.1 ms, about 30 minutes on 2 ranks): pulmo-fsi with the stage graph's
thesis parameter files and valve/motion = full-fsi, into WORK_DIR/runs/patient-a-thesis
(reused when its summary.json exists and the command is the same). For each case: the
events that pulmo-fsi's detector wrote into summary.json, their start relative to the
pressure jump's sign changes (bc.csv), the initial curvature term pulmo-fsi derived from the
valve, and the unconverged steps; the thesis's ranges are 40-110 ms (opening) and 25-60 ms
(closing), the bounds around its physiological 76 +- 30 and 42 +- 16 ms (thesis 4.4.1).
Writes WORK_DIR/held-out.json and prints a Markdown table; exit 1 when a case leaves the
ranges, misses an event, starts closing before the inversion or has an unconverged step.
"""
import json
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "landmarks"))
from seven_patients import GENERATED, synth_command  # noqa: E402
# the pressure jump's sign changes as the calibration and full_fsi_checks.py find them
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "solver", "fsi", "valve", "calibrate"))
from calibrate_valve import inversions, read_csv  # noqa: E402

OPENING_MS, CLOSING_MS = (40.0, 110.0), (25.0, 60.0)


def generate(bindir, case_dir, settings, mesh_seed, landmarks_seed):
    """A bare generated surface: pulmo-synth's answers (landmarks, truth aside) removed."""
    if os.path.exists(os.path.join(case_dir, "artery-open.stl")):
        return
    shutil.rmtree(case_dir, ignore_errors=True)
    subprocess.run(synth_command(bindir, settings, mesh_seed, landmarks_seed, case_dir), check=True)
    for name in os.listdir(case_dir):
        if name.startswith("landmarks.json") or name.endswith((".provenance.json", ".used.prm")) \
                or name == "artery-open.vtp":
            os.remove(os.path.join(case_dir, name))


def row_for(name, run):
    s = json.load(open(os.path.join(run, "fsi", "summary.json")))
    up, down = inversions(read_csv(os.path.join(run, "circulation", "bc.csv")))
    ev = {e["kind"]: e for e in s.get("valve_events", [])}
    o, c = ev.get("opening"), ev.get("closing")
    ms = lambda e: None if not e or e.get("duration") is None else 1e3 * e["duration"]
    dt = subprocess.run([sys.executable, os.path.join(HERE, "..", "..", "..", "pipeline", "pulmo_prm.py"),
                         os.path.join(run, "fsi", "fsi.used.prm"), "--get", "time/time step"],
                        capture_output=True, text=True, check=True).stdout.strip()
    row = {"case": name, "run": run, "hexahedra": s.get("cells"), "dt_s": float(dt),
           "initial_curvature_term": s.get("initial_curvature_term"), "jump_positive_s": up, "inversion_s": down,
           "opening_start_s": o["start"] if o else None, "opening_ms": ms(o),
           "closing_start_s": c["start"] if c else None, "closing_ms": ms(c),
           "closing_after_inversion_ms": 1e3 * (c["start"] - down) if c else None,
           "unconverged_steps": s.get("unconverged_steps")}
    why = []
    for label, value, (lo, hi) in (("opening", row["opening_ms"], OPENING_MS), ("closing", row["closing_ms"], CLOSING_MS)):
        if value is None:
            why.append("no complete %s" % label)
        elif not lo <= value <= hi:
            why.append("%s %.0f ms outside %g-%g" % (label, value, lo, hi))
    if c and c["start"] < down:
        why.append("closing starts before the inversion")
    if row["unconverged_steps"] != 0:
        why.append("%s unconverged steps" % row["unconverged_steps"])
    row["problems"], row["within_thesis_ranges"] = why, not why
    return row


def pipeline(src, build, work, name, case_dir):
    """make patient RES=demo on one case; its run folder, or None with the reason."""
    log = os.path.join(work, name + ".log")
    with open(log, "w") as f:
        p = subprocess.run(["make", "--no-print-directory", "-f", os.path.join(src, "pipeline", "stages.mk"),
                            "BUILD=" + build, "CASE=" + case_dir, "RES=demo", "NP=2",
                            "RUNS=" + os.path.join(work, "runs"), "patient"], stdout=f, stderr=subprocess.STDOUT,
                           env=dict(os.environ, MAKEFLAGS=""))
    if p.returncode != 0:
        return None, "the pipeline stopped (exit %d, see %s)" % (p.returncode, log)
    return os.path.join(work, "runs", os.path.basename(case_dir), "demo"), None


def thesis_run(src, build, work, inputs):
    """Full FSI on patient-a's thesis-resolution inputs (the stage graph's parameter files)."""
    run = os.path.join(work, "runs", "patient-a-thesis")
    prms = subprocess.run(["make", "-s", "--no-print-directory", "-f", os.path.join(src, "pipeline", "stages.mk"),
                           "print-prm", "STAGE=fsi", "CASE=" + os.path.join(src, "data", "cases", "patient-a"),
                           "RES=thesis"], capture_output=True, text=True, check=True,
                          env=dict(os.environ, MAKEFLAGS="")).stdout.split()
    pressure = subprocess.run([sys.executable, os.path.join(src, "pipeline", "outlet_models.py"), "pressure",
                               os.path.join(inputs, "surface.quality.json")], capture_output=True, text=True,
                              check=True).stdout.strip()
    cmd = ["mpirun", "--oversubscribe", "-np", "2", os.path.join(build, "bin", "pulmo-fsi"),
           "--mesh", os.path.join(inputs, "hex.vtu"), "--valve", os.path.join(inputs, "valve.vtp"),
           "--bc", os.path.join(inputs, "circulation", "bc.csv")]
    for f in prms:
        cmd += ["--prm", f]
    cmd += ["--set", "boundary conditions/pressure=" + pressure, "--set", "valve/motion=full-fsi",
            "--set", "output/progress=false", "-o", os.path.join(run, "fsi")]
    key = os.path.join(run, "command.txt")
    done = os.path.exists(os.path.join(run, "fsi", "summary.json")) and os.path.exists(key) \
        and open(key).read() == " ".join(cmd[4:])
    if not done:
        shutil.rmtree(run, ignore_errors=True)
        os.makedirs(run)
        shutil.copytree(os.path.join(inputs, "circulation"), os.path.join(run, "circulation"))
        print("held_out: Full FSI at thesis resolution (about 30 minutes): " + " ".join(cmd), flush=True)
        with open(os.path.join(work, "patient-a-thesis.log"), "w") as f:
            if subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT,
                              env=dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1",
                                       OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")).returncode != 0:
                return None, "pulmo-fsi stopped (see %s)" % os.path.join(work, "patient-a-thesis.log")
        open(key, "w").write(" ".join(cmd[4:]))
    return run, None


def main():
    src, build, work = sys.argv[1:4]
    thesis_inputs = os.path.join(os.environ.get("PULMO_VALVE_INPUTS", os.path.join(src, "runs")), "patient-a", "thesis")
    if "--thesis-inputs" in sys.argv:
        thesis_inputs = sys.argv[sys.argv.index("--thesis-inputs") + 1]
    elif not os.path.exists(os.path.join(thesis_inputs, "hex.vtu")):
        print("held_out: no %s/hex.vtu (make patient CASE=data/cases/patient-a RES=thesis): the thesis-resolution "
              "case is not run" % thesis_inputs)
        thesis_inputs = None
    os.makedirs(work, exist_ok=True)
    cases = [("patient-a", os.path.join(src, "data", "cases", "patient-a")),
             ("patient-b (reproduction)", os.path.join(src, "data", "cases", "patient-b"))]
    for name, settings, mesh_seed, landmarks_seed in GENERATED:
        case_dir = os.path.join(work, "cases", name)
        generate(os.path.join(build, "bin"), case_dir, settings, mesh_seed, landmarks_seed)
        cases.append((name, case_dir))
    rows = []
    for name, case_dir in cases:
        run, why = pipeline(src, build, work, name.split()[0], case_dir)
        rows.append(row_for(name, run) if run else {"case": name, "problems": [why], "within_thesis_ranges": False})
    if thesis_inputs:
        run, why = thesis_run(src, build, work, thesis_inputs)
        rows.append(row_for("patient-a, thesis resolution", run) if run else
                    {"case": "patient-a, thesis resolution", "problems": [why], "within_thesis_ranges": False})
    json.dump({"ranges_ms": {"opening": OPENING_MS, "closing": CLOSING_MS}, "cases": rows},
              open(os.path.join(work, "held-out.json"), "w"), indent=1)
    print("| case | hexahedra | dt [ms] | H0 [1/m] | jump > 0 at [s] | opening start [s] | opening [ms] | inversion [s] "
          "| closing start [s] (after inversion [ms]) | closing [ms] | unconverged | in 40-110 / 25-60 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    f = lambda v, fmt: "-" if v is None else fmt % v
    for r in rows:
        if "jump_positive_s" not in r:
            print("| %s | %s |" % (r["case"], "; ".join(r["problems"])))
            continue
        print("| %s | %s | %s | %s | %.4f | %s | %s | %.4f | %s (%s) | %s | %s | %s |" % (
            r["case"], r["hexahedra"], f(r["dt_s"] and 1e3 * r["dt_s"], "%g"), f(r["initial_curvature_term"], "%.2f"),
            r["jump_positive_s"], f(r["opening_start_s"], "%.4f"), f(r["opening_ms"], "%.1f"), r["inversion_s"],
            f(r["closing_start_s"], "%.4f"), f(r["closing_after_inversion_ms"], "%+.0f"), f(r["closing_ms"], "%.1f"),
            r["unconverged_steps"], "yes" if r["within_thesis_ranges"] else "NO: " + "; ".join(r["problems"])))
    print("results: " + os.path.join(work, "held-out.json"))
    return 0 if all(r["within_thesis_ranges"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
