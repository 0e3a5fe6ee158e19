// The parameters of pulmo-circulation, declared once, and the presets that give them
// their defaults.
//
// A preset is a complete set of defaults: `--preset NAME` declares every parameter with
// that preset's value, then `--prm FILE` and `--set key=value` override single keys (in
// that order). So `--preset baseline --print-parameters` prints the baseline set, and a
// .prm written by one preset can be read on top of another (every key it names wins).
//   regazzoni2020  Regazzoni et al. 2020, the author's code defaults, T = 0.8 s (default)
//   baseline       the author's params_bsln
//   pulmo-thesis   calibrated to the thesis's valve timing (data/circulation/pulmo-thesis.prm,
//                  compiled into the executable; produced by --calibrate)
#pragma once
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "solver/circulation/model.hpp"
#include "solver/circulation/simulate.hpp"

namespace pulmo::circulation {

struct OutputOptions {
  long csv_stride = 10;  // circulation.csv keeps every n-th step (bc.csv keeps every step)
  bool plot = true;      // pressures.png (and the sweep's figures)
};

struct Setup {
  Model model;
  State initial{};
  RunOptions run;
  OutputOptions output;
};

const std::vector<std::string>& preset_names();
// The published or calibrated set; InputError naming the valid presets otherwise.
Setup preset(const std::string& name);
// The text of data/circulation/pulmo-thesis.prm as compiled in ("" if none was shipped).
const std::string& thesis_preset_prm();

// Declares every parameter with `defaults` as its default value.
void declare_parameters(Parameters& p, const Setup& defaults);

// The setup the parameters describe. InputError with one clear sentence for a value the
// model cannot run with (Rmin > Rmax, a compliance, elastance, resistance, inductance or
// period <= 0, contraction + relaxation longer than the period, dt not dividing T).
Setup setup_from_parameters(const Parameters& p);
void validate(const Setup& s);

// Key of every model quantity (for --sweep and --calibrate messages).
std::string chamber_key(int chamber, const std::string& field);
std::string valve_key(int valve, const std::string& field);
std::string initial_key(int state);

// The preset named on a command line (--preset NAME or --preset=NAME), or
// "regazzoni2020" when none is given. Read before the parameters are declared, because
// the preset decides their defaults.
std::string preset_from_command_line(int argc, char** argv);

}  // namespace pulmo::circulation
