// Calibration (--calibrate TARGETS): fits chosen parameters to timing and pressure
// targets with a derivative-free optimiser (Nelder-Mead with restarts) and writes the
// fitted preset as a complete .prm. The pulmo-thesis preset is produced this way from
// data/circulation/pulmo-thesis.targets.json.
//
// Targets file (JSON):
//   {
//     "name": "pulmo-thesis",                 the preset's name: writes <name>.prm
//     "base_preset": "regazzoni2020",         optional; must match the command line's --preset
//     "periodic_tolerance": 1e-5,             optional; used while fitting (the final check
//                                              uses time/periodic_tolerance)
//     "parameters": [                          what is fitted, from the base's values
//       {"key": "chambers/RV/tC", "min": 0, "max": 0.5, "step": 0.02}, ...],
//     "targets": [
//       {"kind": "opening", "value": 0.1718, "tolerance": 0.002},   p_RV rises above p_AR_PUL [s]
//       {"kind": "closing", "value": 0.4069, "tolerance": 0.002},   p_RV falls below p_AR_PUL [s]
//       {"kind": "range", "signal": "p_AR_PUL", "min": 8, "max": 30},  whole beat in [min, max] mmHg
//       {"kind": "peak", "signal": "p_RV", "min": 20, "max": 35},      beat maximum in [min, max]
//       {"kind": "mean", "signal": "p_AR_PUL", "min": 8, "max": 20},   beat mean in [min, max]
//       {"kind": "end_diastolic", "signal": "p_RV", "max": 8},         RV end-diastolic pressure
//       {"kind": "cardiac_output", "min": 4.5, "max": 6.5}],           L/min (LV stroke volume x rate)
//     "optimiser": {"max_evaluations": 1500, "restarts": 3, "tolerance": 1e-9}
//   }
// Each range-like target may carry "margin" (mmHg, default 0): the fit aims that far
// inside the range, while "met" is judged on the range itself. The objective is the sum
// of squared residuals: (t - value) / (tolerance / 4) for a time, and the distance
// outside the (margin-shrunk) range divided by 0.1 (mmHg, or L/min) for the others.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/params.hpp"
#include "solver/circulation/analysis.hpp"
#include "solver/circulation/parameters.hpp"

namespace pulmo::circulation {

// ---- Nelder-Mead (derivative-free simplex search) ----
struct NelderMeadOptions {
  int max_evaluations = 1000;
  int restarts = 2;          // fresh simplices around the best point after convergence
  double tolerance = 1e-9;   // stop when the simplex's f values spread less than this
};
struct NelderMeadResult {
  std::vector<double> x;
  double f = 0;
  int evaluations = 0;
};
// Minimises f from x0; the first simplex is x0 plus steps[i] along each axis.
NelderMeadResult nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                             std::vector<double> x0, const std::vector<double>& steps,
                             const NelderMeadOptions& options);

// ---- targets ----
struct FitParameter {
  std::string key;
  double min = 0, max = 0, step = 0;
};
struct Target {
  std::string kind;    // opening, closing, range, peak, mean, end_diastolic, cardiac_output
  std::string signal;  // pressure name for the pressure kinds
  double value = 0, tolerance = 0;  // timing kinds [s]
  double min = -1e300, max = 1e300, margin = 0;  // pressure kinds [mmHg]
  std::string describe() const;
};
struct CalibrationSpec {
  std::string name, base_preset, source;
  double periodic_tolerance = 1e-5;
  std::vector<FitParameter> parameters;
  std::vector<Target> targets;
  NelderMeadOptions optimiser;
};
// Reads and checks a targets file against the declared parameters (InputError naming
// the file and the entry).
CalibrationSpec read_calibration_spec(const std::string& path, const Parameters& declared);
CalibrationSpec parse_calibration_spec(const nlohmann::json& j, const std::string& source,
                                       const Parameters& declared);

struct TargetOutcome {
  double achieved = 0;  // the time [s] or pressure [mmHg] the model gives (NaN if absent)
  bool met = false;
  double residual = 0;
};
struct Evaluation {
  bool ok = false;        // the run was stable and the targets could be measured
  std::string problem;
  double objective = 0;
  std::vector<TargetOutcome> outcomes;
  RunResult run;
  BeatAnalysis beat;
};
// Runs `setup` to its periodic state and scores it on the targets. With `warm_start`,
// the run starts from that state (a periodic state of nearby parameters) instead,
// shifted in p_VEN_SYS so that its total blood volume is the one of setup.initial: the
// limit cycle is the same, reached in far fewer beats.
Evaluation evaluate_targets(const Setup& setup, const std::vector<Target>& targets,
                            const State* warm_start = nullptr);
// `start` with p_VEN_SYS moved so its total volume equals that of `reference`.
State with_total_volume(const Model& m, const State& start, const State& reference);

struct CalibrationResult {
  std::vector<double> start, fitted;  // values of spec.parameters
  Evaluation final;                   // at the fitted values, with the setup's own tolerance
  Parameters parameters;              // the base with the fitted values set
  int evaluations = 0;
  bool all_met() const;
};
CalibrationResult calibrate(const Parameters& base, const CalibrationSpec& spec);

// The report: each target with the value achieved, each parameter start -> fitted.
nlohmann::json calibration_json(const CalibrationSpec& spec, const CalibrationResult& r);
std::string calibration_text(const CalibrationSpec& spec, const CalibrationResult& r);

}  // namespace pulmo::circulation
