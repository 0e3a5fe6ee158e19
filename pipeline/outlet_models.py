#!/usr/bin/env python3
"""The outlets' boundary conditions of a 3D run, from the surface stage's caps
(surface.quality.json: name, tag, area) and the circulation's pulmonary arterial
compartment (circulation/summary.json: R_AR, C_AR). Standard library only.

  outlet_models.py pressure QUALITY [--outlets pressure|resistance|rcr] [--coupling one-way|two-way]
      'boundary conditions/pressure': inlet (tag 2) p_in; every outlet p_out (pressure
      outlets, the thesis) or p_ven (resistance and RCR outlets: their distal pressure),
      bc.csv's columns. Two-way coupling: the 0D model's p_RV, p_AR_PUL and p_VEN_PUL.
  outlet_models.py resistance QUALITY CIRCULATION_SUMMARY [--split murray|FILE]
      'boundary conditions/resistance': R_k split from R_AR,PUL so that the outlets in
      parallel make R_AR,PUL: Murray's law R_k ~ A_k^(-3/2) (the default), or a given flow
      split (FILE: JSON {outlet name: share}), R_k = R_AR,PUL / share_k; --total R
      replaces R_AR,PUL (the summary may then be left out).
  outlet_models.py rcr QUALITY CIRCULATION_SUMMARY [--split ...] [--proximal-fraction F]
      'boundary conditions/rcr': Rp_k = F R_k, Rd_k = (1 - F) R_k, C_k = share_k C_AR,PUL
      (sum C_AR,PUL; every outlet has the same time constant Rd_k C_k).

Why R_AR,PUL: the outlets with p_d = p_VEN,PUL replace the 0D model's pulmonary arterial
compartment (C_AR,PUL, R_AR,PUL) between the 3D domain and the veins, so its resistance is
counted once, in the outlets (solver/fsi/README.md 'Outlet resistances').
"""
import argparse
import json
import sys

INLET_TAG = 2


def caps(quality):
    c = json.load(open(quality))["caps"]
    if not any(x["tag"] == INLET_TAG for x in c):
        sys.exit("outlet_models: %s has no inlet cap (tag %d)" % (quality, INLET_TAG))
    return c


def shares(outlets, split):
    """Each outlet's share of the total flow: Murray (A^(3/2)) or a JSON file's."""
    if split == "murray":
        w = {x["name"]: x["area_m2"] ** 1.5 for x in outlets}
    else:
        w = json.load(open(split))
        missing = [x["name"] for x in outlets if x["name"] not in w]
        if missing:
            sys.exit("outlet_models: the flow split %s has no share for %s" % (split, ", ".join(missing)))
        bad = [k for k, v in w.items() if not (isinstance(v, (int, float)) and v > 0)]
        if bad:
            sys.exit("outlet_models: the flow split %s gives %s no positive share" % (split, ", ".join(bad)))
    total = sum(w[x["name"]] for x in outlets)
    return {x["name"]: w[x["name"]] / total for x in outlets}


def compartment(summary):
    try:
        pa = json.load(open(summary))["pulmonary_arterial"]
        return pa["R_AR_Pa_s_per_m3"], pa["C_AR_m3_per_Pa"]
    except (KeyError, OSError, ValueError) as e:
        sys.exit("outlet_models: %s has no pulmonary_arterial R_AR, C_AR (%s); rerun pulmo-circulation" % (summary, e))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["pressure", "resistance", "rcr"])
    ap.add_argument("quality")
    ap.add_argument("summary", nargs="?")
    ap.add_argument("--outlets", choices=["pressure", "resistance", "rcr"], default="pressure")
    ap.add_argument("--coupling", choices=["one-way", "two-way"], default="one-way")
    ap.add_argument("--split", default="murray")
    ap.add_argument("--proximal-fraction", type=float, default=0.1)
    ap.add_argument("--total", type=float, help="the outlets' total resistance [Pa s/m^3] instead of R_AR,PUL")
    a = ap.parse_args()
    c = caps(a.quality)
    outlets = [x for x in c if x["tag"] != INLET_TAG]
    if a.what == "pressure":
        two_way = a.coupling == "two-way"
        inlet = "p_RV" if two_way else "p_in"
        if a.outlets == "pressure":
            distal = "p_AR_PUL" if two_way else "p_out"
        else:
            distal = "p_VEN_PUL" if two_way else "p_ven"
        print("; ".join(x["name"] + (": " + inlet if x["tag"] == INLET_TAG else ": " + distal) for x in c))
        return
    if not a.summary and not (a.what == "resistance" and a.total):
        sys.exit("outlet_models: %s needs the circulation's summary.json" % a.what)
    r_total, c_total = compartment(a.summary) if a.summary else (None, None)
    if a.total:
        r_total = a.total
    s = shares(outlets, a.split)
    if a.what == "resistance":
        print("; ".join("%s: %.6g" % (x["name"], r_total / s[x["name"]]) for x in outlets))
    else:
        f = a.proximal_fraction
        if not 0 <= f <= 1:
            sys.exit("outlet_models: --proximal-fraction %g is not in [0, 1]" % f)
        print("; ".join("%s: %.6g, %.6g, %.6g" % (x["name"], f * r_total / s[x["name"]], s[x["name"]] * c_total,
                                                  (1 - f) * r_total / s[x["name"]]) for x in outlets))


if __name__ == "__main__":
    main()
