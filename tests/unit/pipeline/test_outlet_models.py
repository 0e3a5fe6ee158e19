#!/usr/bin/env python3
"""pipeline/outlet_models.py: the outlets' maps from a surface stage's caps and the
circulation's pulmonary arterial compartment. Standard library unittest."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "pipeline", "outlet_models.py")
R_AR, C_AR = 3.2853e6, 7.5006e-8  # pulmo-thesis's, SI


def parse(text):
    return {k.strip(): [float(x) for x in v.split(",")] for k, v in (e.split(":") for e in text.split(";"))}


class OutletModels(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()
        caps = [{"name": "inlet", "tag": 2, "area_m2": 5e-4},
                {"name": "outlet_1", "tag": 3, "area_m2": 2e-4},
                {"name": "outlet_2", "tag": 4, "area_m2": 1e-4},
                {"name": "outlet_3", "tag": 5, "area_m2": 2.5e-5}]
        self.quality = os.path.join(self.dir, "surface.quality.json")
        json.dump({"caps": caps}, open(self.quality, "w"))
        self.summary = os.path.join(self.dir, "summary.json")
        json.dump({"pulmonary_arterial": {"R_AR_Pa_s_per_m3": R_AR, "C_AR_m3_per_Pa": C_AR}}, open(self.summary, "w"))

    def run_script(self, *args, ok=True):
        r = subprocess.run([sys.executable, SCRIPT] + list(args), capture_output=True, text=True)
        self.assertEqual(r.returncode == 0, ok, r.stdout + r.stderr)
        return r.stdout.strip() if ok else r.stderr

    def test_pressure_maps(self):
        self.assertEqual(self.run_script("pressure", self.quality),
                         "inlet: p_in; outlet_1: p_out; outlet_2: p_out; outlet_3: p_out")
        self.assertIn("outlet_3: p_ven", self.run_script("pressure", self.quality, "--outlets", "resistance"))

    def test_murray_resistances_make_r_ar_in_parallel(self):
        r = {k: v[0] for k, v in parse(self.run_script("resistance", self.quality, self.summary)).items()}
        self.assertAlmostEqual(1 / sum(1 / x for x in r.values()) / R_AR, 1, places=5)
        # R_k ~ A_k^(-3/2): halving the area multiplies R by 2^(3/2)
        self.assertAlmostEqual(r["outlet_2"] / r["outlet_1"], 2 ** 1.5, places=4)

    def test_given_split(self):
        split = os.path.join(self.dir, "split.json")
        json.dump({"outlet_1": 0.5, "outlet_2": 0.3, "outlet_3": 0.2}, open(split, "w"))
        r = {k: v[0] for k, v in parse(self.run_script("resistance", self.quality, self.summary, "--split", split)).items()}
        self.assertAlmostEqual(r["outlet_3"] / R_AR, 5, places=4)  # R_AR / 0.2
        json.dump({"outlet_1": 0.5, "outlet_2": 0.5}, open(split, "w"))
        self.assertIn("no share for outlet_3", self.run_script("resistance", self.quality, self.summary, "--split",
                                                               split, ok=False))

    def test_rcr_splits_resistance_and_compliance(self):
        rcr = parse(self.run_script("rcr", self.quality, self.summary))
        self.assertAlmostEqual(sum(v[1] for v in rcr.values()) / C_AR, 1, places=5)
        total = 1 / sum(1 / (v[0] + v[2]) for v in rcr.values())
        self.assertAlmostEqual(total / R_AR, 1, places=5)
        taus = [v[1] * v[2] for v in rcr.values()]
        self.assertAlmostEqual(max(taus) / min(taus), 1, places=5)  # one time constant Rd C
        self.assertAlmostEqual(rcr["outlet_1"][0] / (rcr["outlet_1"][0] + rcr["outlet_1"][2]), 0.1, places=6)

    def test_missing_compartment_is_named(self):
        json.dump({}, open(self.summary, "w"))
        self.assertIn("rerun pulmo-circulation", self.run_script("resistance", self.quality, self.summary, ok=False))


if __name__ == "__main__":
    unittest.main()
