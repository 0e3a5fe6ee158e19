#include "solver/circulation/parameters.hpp"

#include <cmath>
#include <functional>

#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"

namespace pulmo::circulation {
namespace {

// One real parameter: its key, unit, doc, range, and where it lives in a Setup. The
// single table below drives the declaration, the defaults and the reading.
struct RealBinding {
  std::string key, unit, doc;
  double min, max;
  std::function<double&(Setup&)> field;
};

constexpr double inf = Parameters::inf;

const char* chamber_long_name(int c) {
  static const char* names[] = {"left atrium", "left ventricle", "right atrium", "right ventricle"};
  return names[c];
}

std::vector<RealBinding> make_real_bindings() {
  std::vector<RealBinding> b;
  b.push_back({"time/period", "s", "heartbeat period T (> 0)", -inf, inf,
               [](Setup& s) -> double& { return s.model.period; }});
  b.push_back({"time/dt", "s", "RK4 time step (> 0, a divisor of the period)", -inf, inf,
               [](Setup& s) -> double& { return s.run.dt; }});
  b.push_back({"time/periodic_tolerance", "",
               "periodic state: largest change of any state over one beat, relative to "
               "max(|value|, 1) in mL, mmHg, mL/s", 0, inf,
               [](Setup& s) -> double& { return s.run.periodic_tolerance; }});
  struct Field { const char* name; const char* unit; const char* doc; double min, max;
                 double Chamber::*member; };
  const Field chamber_fields[] = {
      {"EA", "mmHg/mL", "active elastance (>= 0; 0 is a passive chamber)", -inf, inf, &Chamber::EA},
      {"EB", "mmHg/mL", "passive (baseline) elastance (> 0)", -inf, inf, &Chamber::EB},
      {"V0", "mL", "unstressed volume", 0, inf, &Chamber::V0},
      {"tC", "x T", "start of contraction, fraction of the period", 0, 1, &Chamber::tC},
      {"TC", "x T", "duration of contraction, fraction of the period (> 0)", -inf, inf, &Chamber::TC},
      {"TR", "x T", "duration of relaxation, fraction of the period (> 0; TC + TR <= 1)", -inf, inf,
       &Chamber::TR}};
  for (int c = 0; c < chamber_count; ++c)
    for (const auto& f : chamber_fields)
      b.push_back({chamber_key(c, f.name), f.unit,
                   fmt::format("{}: {}", chamber_long_name(c), f.doc), f.min, f.max,
                   [c, m = f.member](Setup& s) -> double& { return s.model.chambers[c].*m; }});
  b.push_back({"valves/steepness", "1/mmHg", "k of the valve law R = 10^c (> 0)", -inf, inf,
               [](Setup& s) -> double& { return s.model.steepness; }});
  b.push_back({"valves/rmin_floor", "mmHg s/mL",
               "an Rmin below this (Rmin = 0 included) is raised to it: log10(0) is undefined", 0,
               inf, [](Setup& s) -> double& { return s.model.rmin_floor; }});
  for (int v = 0; v < valve_count; ++v) {
    b.push_back({valve_key(v, "Rmin"), "mmHg s/mL",
                 fmt::format("{} valve: resistance when open (>= 0, <= Rmax)", valve_names()[v]), 0,
                 inf, [v](Setup& s) -> double& { return s.model.valves[v].Rmin; }});
    b.push_back({valve_key(v, "Rmax"), "mmHg s/mL",
                 fmt::format("{} valve: resistance when closed (> 0)", valve_names()[v]), -inf,
                 inf, [v](Setup& s) -> double& { return s.model.valves[v].Rmax; }});
  }
  struct CircuitField { const char* name; const char* unit; const char* doc; double Circuit::*member; };
  const CircuitField circuit_fields[] = {
      {"R_AR", "mmHg s/mL", "arterial resistance (> 0)", &Circuit::R_AR},
      {"C_AR", "mL/mmHg", "arterial compliance (> 0)", &Circuit::C_AR},
      {"R_VEN", "mmHg s/mL", "venous resistance (> 0)", &Circuit::R_VEN},
      {"C_VEN", "mL/mmHg", "venous compliance (> 0)", &Circuit::C_VEN},
      {"L_AR", "mmHg s^2/mL", "arterial inductance (> 0)", &Circuit::L_AR},
      {"L_VEN", "mmHg s^2/mL", "venous inductance (> 0)", &Circuit::L_VEN}};
  const std::pair<const char*, Circuit Model::*> circuits[] = {{"systemic", &Model::systemic},
                                                               {"pulmonary", &Model::pulmonary}};
  for (const auto& [circuit, which] : circuits)
    for (const auto& f : circuit_fields)
      b.push_back({fmt::format("circuits/{}/{}", circuit, f.name), f.unit,
                   fmt::format("{} {}", circuit, f.doc), -inf, inf,
                   [w = which, m = f.member](Setup& s) -> double& { return (s.model.*w).*m; }});
  for (int i = 0; i < state_count; ++i)
    b.push_back({initial_key(i), state_unit(i), fmt::format("initial {}", state_names()[i]), -inf,
                 inf, [i](Setup& s) -> double& { return s.initial[i]; }});
  return b;
}

const std::vector<RealBinding>& real_bindings() {
  static const std::vector<RealBinding> b = make_real_bindings();
  return b;
}

Chamber chamber(double EA, double EB, double V0, double tC, double TC, double TR) {
  return {EA, EB, V0, tC, TC, TR};
}

Setup regazzoni2020() {
  Setup s;
  Model& m = s.model;
  m.period = 0.8;
  m.chambers[LA] = chamber(0.07, 0.09, 4, 0.80, 0.17, 0.17);
  m.chambers[LV] = chamber(2.75, 0.08, 5, 0.0, 0.34, 0.17);
  m.chambers[RA] = chamber(0.06, 0.07, 4, 0.80, 0.17, 0.17);
  m.chambers[RV] = chamber(0.55, 0.05, 10, 0.0, 0.34, 0.17);
  for (auto& v : m.valves) v = {0.0075, 75006.2};
  m.systemic = {0.8, 1.2, 0.26, 60, 5e-3, 5e-4};
  m.pulmonary = {0.1625, 10, 0.1625, 16, 5e-4, 5e-4};
  s.initial = {65, 120, 65, 145, 80, 30, 35, 24, 0, 0, 0, 0};
  return s;
}

Setup baseline() {
  Setup s;
  Model& m = s.model;
  m.period = 0.8;
  m.chambers[LA] = chamber(0.07, 0.18, 4, 0.90, 0.17, 0.17);
  m.chambers[LV] = chamber(3.35, 0.20, 42, 0.10, 0.25, 0.40);
  m.chambers[RA] = chamber(0.06, 0.07, 4, 0.90, 0.17, 0.17);
  m.chambers[RV] = chamber(0.55, 0.05, 16, 0.10, 0.25, 0.40);
  for (auto& v : m.valves) v = {0.0075, 75006.2};
  m.systemic = {0.84, 1.2, 0.32, 60, 5e-3, 5e-4};
  m.pulmonary = {0.032, 10, 0.035, 16, 5e-4, 5e-4};
  s.initial = {80, 110, 80, 110, 70, 40, 25, 20, 0, 0, 0, 0};
  return s;
}

Setup from_prm_text(const std::string& text, const std::string& source) {
  Parameters p;
  declare_parameters(p, regazzoni2020());
  p.read_string(text, source);
  return setup_from_parameters(p);
}

void require_positive(double value, const std::string& key, const std::string& what) {
  require_input(value > 0, fmt::format("{} = {} is not valid: {} must be positive", key, value, what));
}

}  // namespace

std::string chamber_key(int c, const std::string& field) {
  return fmt::format("chambers/{}/{}", chamber_names()[c], field);
}
std::string valve_key(int v, const std::string& field) {
  return fmt::format("valves/{}/{}", valve_names()[v], field);
}
std::string initial_key(int state) { return fmt::format("initial/{}", state_names()[state]); }

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"regazzoni2020", "baseline", "pulmo-thesis"};
  return names;
}

Setup preset(const std::string& name) {
  if (name == "regazzoni2020") return regazzoni2020();
  if (name == "baseline") return baseline();
  if (name == "pulmo-thesis") {
    require_input(!thesis_preset_prm().empty(),
                  "preset 'pulmo-thesis': this build has no data/circulation/pulmo-thesis.prm "
                  "(produce it with --calibrate data/circulation/pulmo-thesis.targets.json)");
    return from_prm_text(thesis_preset_prm(), "preset pulmo-thesis (data/circulation/pulmo-thesis.prm)");
  }
  throw InputError(fmt::format("--preset '{}' is not a preset: choose one of {}", name,
                               fmt::join(preset_names(), ", ")));
}

void declare_parameters(Parameters& p, const Setup& defaults) {
  Setup d = defaults;
  for (const auto& b : real_bindings()) p.real(b.key, b.field(d), b.unit, b.doc, b.min, b.max);
  p.integer("time/beats", d.run.beats, "beats to run; 0 runs until periodic (time/max_beats at most)", 0);
  p.integer("time/max_beats", d.run.max_beats, "most beats when running until periodic", 1);
  p.boolean("time/adapt_substeps", d.run.adapt_substeps,
            "split a step into RK4 substeps when a small Rmin makes the model stiff "
            "(dt x (E_up + E_down) / Rmin beyond 2)");
  p.integer("output/csv_stride", d.output.csv_stride,
            "circulation.csv keeps every n-th step (bc.csv keeps them all)", 1);
  p.boolean("output/plot", d.output.plot, "draw pressures.png (and the sweep's figures) with gnuplot");
}

Setup setup_from_parameters(const Parameters& p) {
  Setup s;
  for (const auto& b : real_bindings()) b.field(s) = p.get_real(b.key);
  s.run.beats = p.get_int("time/beats");
  s.run.max_beats = p.get_int("time/max_beats");
  s.run.adapt_substeps = p.get_bool("time/adapt_substeps");
  s.output.csv_stride = p.get_int("output/csv_stride");
  s.output.plot = p.get_bool("output/plot");
  validate(s);
  return s;
}

void validate(const Setup& s) {
  const Model& m = s.model;
  require_positive(m.period, "time/period", "the heartbeat period");
  require_positive(s.run.dt, "time/dt", "the time step");
  steps_per_beat(m.period, s.run.dt);
  require_positive(m.steepness, "valves/steepness", "the valve law's steepness k");
  for (int c = 0; c < chamber_count; ++c) {
    const Chamber& ch = m.chambers[c];
    require_positive(ch.EB, chamber_key(c, "EB"), std::string("the passive elastance of the ") +
                                                      chamber_long_name(c));
    require_input(ch.EA >= 0, fmt::format("{} = {} is not valid: an active elastance cannot be "
                                          "negative", chamber_key(c, "EA"), ch.EA));
    require_positive(ch.TC, chamber_key(c, "TC"), "the contraction time");
    require_positive(ch.TR, chamber_key(c, "TR"), "the relaxation time");
    require_input(ch.TC + ch.TR <= 1 + 1e-12,
                  fmt::format("{} + {} = {} + {} = {} T: contraction plus relaxation of the {} "
                              "is longer than the period", chamber_key(c, "TC"),
                              chamber_key(c, "TR"), ch.TC, ch.TR, ch.TC + ch.TR,
                              chamber_long_name(c)));
  }
  for (int v = 0; v < valve_count; ++v) {
    const Valve& va = m.valves[v];
    require_positive(va.Rmax, valve_key(v, "Rmax"), "the closed-valve resistance");
    require_input(va.Rmin <= va.Rmax,
                  fmt::format("{} = {} is above {} = {}: the open valve must not resist more "
                              "than the closed one", valve_key(v, "Rmin"), va.Rmin,
                              valve_key(v, "Rmax"), va.Rmax));
    require_input(std::max(va.Rmin, m.rmin_floor) <= va.Rmax,
                  fmt::format("valves/rmin_floor = {} is above {} = {}", m.rmin_floor,
                              valve_key(v, "Rmax"), va.Rmax));
  }
  require_positive(m.rmin_floor, "valves/rmin_floor", "the floor of Rmin");
  for (const char* name : {"systemic", "pulmonary"}) {
    const Circuit& c = std::string(name) == "systemic" ? m.systemic : m.pulmonary;
    const auto key = [&](const char* f) { return fmt::format("circuits/{}/{}", name, f); };
    require_positive(c.R_AR, key("R_AR"), "a resistance");
    require_positive(c.C_AR, key("C_AR"), "a compliance");
    require_positive(c.R_VEN, key("R_VEN"), "a resistance");
    require_positive(c.C_VEN, key("C_VEN"), "a compliance");
    require_positive(c.L_AR, key("L_AR"), "an inductance");
    require_positive(c.L_VEN, key("L_VEN"), "an inductance");
  }
  for (int i = V_LA; i <= V_RV; ++i)
    require_input(s.initial[i] >= 0, fmt::format("{} = {} mL is not valid: a volume cannot be "
                                                 "negative", initial_key(i), s.initial[i]));
}

std::string preset_from_command_line(int argc, char** argv) {
  std::string name = "regazzoni2020";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--preset") {
      require_input(i + 1 < argc, "command line: --preset needs a NAME (" +
                                      fmt::format("{}", fmt::join(preset_names(), ", ")) + ")");
      name = argv[++i];
    } else if (a.rfind("--preset=", 0) == 0) {
      name = a.substr(9);
    }
  }
  return name;
}

}  // namespace pulmo::circulation
