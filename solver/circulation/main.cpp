// pulmo-circulation: the closed-loop 0D circulation and the 3D solver's boundary pressures.
//
// Purpose: run the 12-state lumped model of the whole circulation (thesis 2.6 and 4.2;
// Regazzoni et al. 2020) to its periodic state and hand p_RV and p_AR,PUL to pulmo-fsi
// as bc.csv; calibrate presets to timing and pressure targets; sweep one parameter.
//
// Sample runs:
//   pulmo-circulation --preset regazzoni2020 -o out/circ
//   pulmo-circulation --preset pulmo-thesis --set time/dt=5e-5 -o out/circ
//   pulmo-circulation --preset regazzoni2020 --calibrate data/circulation/pulmo-thesis.targets.json -o out/cal
//   pulmo-circulation --preset pulmo-thesis --sweep valves/pulmonary/Rmin=0,1e-4,5e-4,0.0075,0.1 -o out/sweep
//
// Description: the preset gives every parameter its default; --prm FILE and --set
// key=value override keys on top of it (see parameters.hpp). Exit 1 for a parameter the
// model cannot run with, 3 when a single run blows up (a sweep records it as unstable).
#include <cmath>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "solver/circulation/calibrate.hpp"
#include "solver/circulation/outputs.hpp"
#include "solver/circulation/sweep.hpp"

namespace circ = pulmo::circulation;
using pulmo::log::info;

namespace {

void log_setup_notes(const circ::Setup& s) {
  for (int v = 0; v < circ::valve_count; ++v)
    if (s.model.valves[v].Rmin < s.model.rmin_floor)
      pulmo::log::warning("{} = {} is below valves/rmin_floor and is raised to {} mmHg s/mL "
                          "(log10 of the valve law needs Rmin > 0)",
                          circ::valve_key(v, "Rmin"), s.model.valves[v].Rmin, s.model.rmin_floor);
  const int substeps = s.run.adapt_substeps ? circ::stable_substeps(s.model, s.run.dt) : 1;
  if (substeps > 1)
    info("each step of {} s is split into {} RK4 substeps: the smallest Rmin makes the model "
         "stiff ({:.3g} 1/s)", s.run.dt, substeps, circ::stiffest_rate(s.model));
}

int run_once(pulmo::Stage& stage, const circ::Setup& s, const std::string& out) {
  const circ::RunResult r = circ::run(s.model, s.initial, s.run);
  if (r.status != circ::RunStatus::ok)
    throw pulmo::NumericalError(fmt::format("the model blew up at t = {:.5f} s ({}); no output "
                                            "written (try a smaller time/dt)", r.failure_time, r.failure));
  if (s.run.beats == 0 && !r.periodic)
    pulmo::log::warning("not periodic after {} beats (last change {:.3g} > {}): the outputs "
                        "hold the last beat", r.beats, r.beat_change.back(), s.run.periodic_tolerance);
  const circ::BeatSeries beat = circ::beat_series(s.model, r.last_beat);
  const circ::BeatAnalysis a = circ::analyse_beat(beat, s.model.period);
  circ::write_run_outputs(out, s, r, beat, a);
  stage.facts()["beats"] = r.beats;
  stage.facts()["periodic"] = r.periodic;
  stage.write_provenance(out + "/circulation");
  info("{} beats ({}), change over the last beat {:.2g}, volume drift {:.2g}, {:.3f} s",
       r.beats, r.periodic ? "periodic" : "not periodic", r.beat_change.back(), r.volume_drift, r.wall_s);
  info("p_RV rises above p_AR_PUL at {:.4f} s, falls below at {:.4f} s", a.opening, a.closing);
  const auto& rv = a.pressures.at("p_RV");
  const auto& pa = a.pressures.at("p_AR_PUL");
  info("p_RV {:.2f}-{:.2f} mmHg (EDP {:.2f}), p_AR_PUL {:.2f}-{:.2f} mmHg (mean {:.2f}), CO {:.2f} L/min",
       rv.min, rv.max, a.rv_edp, pa.min, pa.max, pa.mean, a.cardiac_output);
  info("wrote {}/bc.csv, circulation.csv, summary.json{}", out, s.output.plot ? ", pressures.png" : "");
  return 0;
}

int run_calibration(pulmo::Stage& stage, const std::string& preset_name,
                    const std::string& targets, const std::string& out) {
  const circ::CalibrationSpec spec = circ::read_calibration_spec(targets, stage.parameters());
  pulmo::require_input(spec.base_preset.empty() || spec.base_preset == preset_name,
                       fmt::format("{}: the targets are fitted from preset '{}', the command line "
                                   "gives '{}' (add --preset {})", targets, spec.base_preset,
                                   preset_name, spec.base_preset));
  info("calibrating {} parameters to {} targets from preset {}", spec.parameters.size(),
       spec.targets.size(), preset_name);
  const circ::CalibrationResult r = circ::calibrate(stage.parameters(), spec);
  info("{}", circ::calibration_text(spec, r));
  if (!r.all_met()) pulmo::log::warning("calibration: not every target is met (see above)");
  pulmo::ensure_directory(out);
  const std::string header = fmt::format(
      "Preset {}: written by pulmo-circulation --calibrate {} (from preset {}).\n{}", spec.name,
      targets, preset_name, circ::calibration_text(spec, r));
  pulmo::write_text_file(out + "/" + spec.name + ".prm", r.parameters.to_prm(header));
  pulmo::write_text_file(out + "/calibration.json", circ::calibration_json(spec, r).dump(2) + "\n");
  info("wrote {}/{}.prm and calibration.json", out, spec.name);
  const circ::Setup fitted = circ::setup_from_parameters(r.parameters);
  stage.parameters() = r.parameters;  // the outputs' provenance records the fitted set
  return run_once(stage, fitted, out);
}

int run_sweep(pulmo::Stage& stage, const circ::Setup& s, const std::string& text,
              const std::string& out) {
  const circ::SweepSpec spec = circ::parse_sweep(text, stage.parameters());
  const auto rows = circ::run_sweep(stage.parameters(), spec);
  circ::write_sweep_outputs(out, spec, rows, s.output.plot, s.model.rmin_floor);
  stage.write_provenance(out + "/sweep");
  info("\n{}", circ::sweep_markdown(spec, rows));
  info("wrote {}/sweep.csv, sweep.md, sweep.json{}", out,
       s.output.plot ? ", sweep-pressures.png, sweep-inversions.png" : "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  pulmo::Stage stage(
      {"pulmo-circulation",
       "closed-loop 0D circulation (12 states, RK4) -> bc.csv (p_RV, p_AR,PUL) for the 3D solver",
       "Thesis 2.6 and 4.2; Regazzoni et al. 2020; equations in shared/docs/model-notes.md 2.\n"
       "Presets: regazzoni2020 (default), baseline, pulmo-thesis. The preset sets every\n"
       "parameter's default; --prm FILE, then each --set key=value, override it.\n"
       "Modes: a run to the periodic state (default), --calibrate TARGETS (fit a preset,\n"
       "writes <name>.prm and calibration.json), --sweep KEY=LIST (Table 4.1 analogue).",
       "  pulmo-circulation --preset regazzoni2020 -o out/circ\n"
       "  pulmo-circulation --preset regazzoni2020 --calibrate data/circulation/pulmo-thesis.targets.json -o out/cal\n"
       "  pulmo-circulation --preset pulmo-thesis --sweep valves/pulmonary/Rmax=1000,1e4,75006.2 -o out/sweep"});
  std::string preset_name, out, targets, sweep;
  circ::Setup defaults;
  try {
    preset_name = circ::preset_from_command_line(argc, argv);
    defaults = circ::preset(preset_name);
  } catch (const pulmo::InputError& e) {
    pulmo::log::write_error(fmt::format("pulmo-circulation: error: {}", e.what()));
    return pulmo::exit_input_error;
  }
  circ::declare_parameters(stage.parameters(), defaults);
  std::string preset_option;
  stage.cli().add_option("--preset", preset_option,
                         "parameter set giving every default: regazzoni2020 (default), baseline, pulmo-thesis")
      ->type_name("NAME");
  stage.output("-o,--output", out, "output folder");
  stage.input("--calibrate", targets, "targets file (JSON): fit a preset to it", false);
  stage.cli().add_option("--sweep", sweep, "run once per value of one parameter, e.g. "
                         "valves/pulmonary/Rmin=0,1e-4,0.0075")->type_name("KEY=LIST");
  return stage.run(argc, argv, [&] {
    pulmo::require_input(targets.empty() || sweep.empty(), "--calibrate and --sweep cannot be combined");
    const circ::Setup s = circ::setup_from_parameters(stage.parameters());
    stage.facts()["preset"] = preset_name;
    log_setup_notes(s);
    if (!targets.empty()) return run_calibration(stage, preset_name, targets, out);
    if (!sweep.empty()) return run_sweep(stage, s, sweep, out);
    return run_once(stage, s, out);
  });
}
