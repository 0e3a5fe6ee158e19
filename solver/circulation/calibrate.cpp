#include "solver/circulation/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"

namespace pulmo::circulation {
namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();
// Objective of a setup the model cannot run or measure: worse than any measured one.
constexpr double infeasible = 1e12;
// Pressure residuals are in units of this many mmHg outside the range.
constexpr double pressure_scale_mmhg = 0.1;

using Point = std::vector<double>;

Point lerp(const Point& a, const Point& b, double t) {  // a + t (b - a)
  Point r(a.size());
  for (size_t i = 0; i < a.size(); ++i) r[i] = a[i] + t * (b[i] - a[i]);
  return r;
}

// One Nelder-Mead descent from a simplex (standard coefficients 1, 2, 0.5, 0.5).
void descend(const std::function<double(const Point&)>& f, std::vector<Point>& simplex,
             std::vector<double>& values, int& evaluations, const NelderMeadOptions& o) {
  const size_t n = simplex.size() - 1;
  std::vector<size_t> order(n + 1);
  while (evaluations < o.max_evaluations) {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
    const size_t best = order.front(), worst = order.back(), second = order[n - 1];
    if (values[worst] - values[best] <= o.tolerance * (1 + std::abs(values[best]))) return;
    Point centroid(n, 0.0);
    for (size_t k : order)
      if (k != worst)
        for (size_t i = 0; i < n; ++i) centroid[i] += simplex[k][i] / static_cast<double>(n);
    const Point reflected = lerp(centroid, simplex[worst], -1.0);
    const double f_reflected = f(reflected);
    ++evaluations;
    if (f_reflected < values[best]) {
      const Point expanded = lerp(centroid, simplex[worst], -2.0);
      const double f_expanded = f(expanded);
      ++evaluations;
      if (f_expanded < f_reflected) simplex[worst] = expanded, values[worst] = f_expanded;
      else simplex[worst] = reflected, values[worst] = f_reflected;
      continue;
    }
    if (f_reflected < values[second]) {
      simplex[worst] = reflected, values[worst] = f_reflected;
      continue;
    }
    const bool outside = f_reflected < values[worst];
    const Point contracted = lerp(centroid, outside ? reflected : simplex[worst], 0.5);
    const double f_contracted = f(contracted);
    ++evaluations;
    if (f_contracted < std::min(f_reflected, values[worst])) {
      simplex[worst] = contracted, values[worst] = f_contracted;
      continue;
    }
    for (size_t k : order) {  // shrink towards the best vertex
      if (k == best) continue;
      simplex[k] = lerp(simplex[best], simplex[k], 0.5);
      values[k] = f(simplex[k]);
      ++evaluations;
    }
  }
}

double signal_value(const BeatAnalysis& beat, const Target& t) {
  if (t.kind == "opening") return beat.opening;
  if (t.kind == "closing") return beat.closing;
  if (t.kind == "end_diastolic") return beat.rv_edp;
  if (t.kind == "cardiac_output") return beat.cardiac_output;
  const PressureStats& s = beat.pressures.at(t.signal);
  if (t.kind == "peak") return s.max;
  if (t.kind == "mean") return s.mean;
  return nan;  // "range" uses both ends, see score()
}

TargetOutcome score(const BeatAnalysis& beat, const Target& t) {
  TargetOutcome o;
  if (t.kind == "opening" || t.kind == "closing") {
    o.achieved = signal_value(beat, t);
    if (!std::isfinite(o.achieved)) return {nan, false, infeasible};
    o.met = std::abs(o.achieved - t.value) <= t.tolerance;
    o.residual = (o.achieved - t.value) / (t.tolerance / 4);
    return o;
  }
  double low = 0, high = 0;
  if (t.kind == "range") {
    low = beat.pressures.at(t.signal).min;
    high = beat.pressures.at(t.signal).max;
    // Report the end that is worse (or the one nearer its bound when both are in).
    o.achieved = (low - t.min) < (t.max - high) ? low : high;
  } else {
    low = high = o.achieved = signal_value(beat, t);
  }
  o.met = low >= t.min && high <= t.max;
  const double below = std::max(0.0, (t.min + t.margin) - low);
  const double above = std::max(0.0, high - (t.max - t.margin));
  o.residual = (below + above) / pressure_scale_mmhg;
  return o;
}

double json_number(const nlohmann::json& j, const char* key, double fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_number()) throw InputError(fmt::format("{}: '{}' must be a number", where, key));
  return j.at(key).get<double>();
}

std::string json_text(const nlohmann::json& j, const char* key, const std::string& where, bool required) {
  if (!j.contains(key)) {
    if (required) throw InputError(fmt::format("{}: '{}' is missing", where, key));
    return "";
  }
  if (!j.at(key).is_string()) throw InputError(fmt::format("{}: '{}' must be a text", where, key));
  return j.at(key).get<std::string>();
}

Point normalised(const CalibrationSpec& spec, const Point& values) {
  Point u(values.size());
  for (size_t i = 0; i < values.size(); ++i)
    u[i] = (values[i] - spec.parameters[i].min) / (spec.parameters[i].max - spec.parameters[i].min);
  return u;
}

// Optimiser coordinates are the parameters scaled to [0, 1] over their bounds; a point
// outside is clamped back, so the model only ever sees values within the bounds.
Point physical(const CalibrationSpec& spec, const Point& u) {
  Point v(u.size());
  for (size_t i = 0; i < u.size(); ++i) {
    const auto& p = spec.parameters[i];
    v[i] = p.min + std::clamp(u[i], 0.0, 1.0) * (p.max - p.min);
  }
  return v;
}

Parameters with_values(const Parameters& base, const CalibrationSpec& spec, const Point& v) {
  Parameters p = base;
  for (size_t i = 0; i < v.size(); ++i)
    p.set(spec.parameters[i].key, fmt::format("{}", v[i]), "calibration " + spec.name);
  return p;
}

}  // namespace

NelderMeadResult nelder_mead(const std::function<double(const Point&)>& f, Point x0,
                             const Point& steps, const NelderMeadOptions& o) {
  require_internal(steps.size() == x0.size() && !x0.empty(), "nelder_mead: bad dimensions");
  NelderMeadResult r;
  r.x = std::move(x0);
  r.f = f(r.x);
  r.evaluations = 1;
  for (int round = 0; round <= o.restarts && r.evaluations < o.max_evaluations; ++round) {
    std::vector<Point> simplex = {r.x};
    std::vector<double> values = {r.f};
    for (size_t i = 0; i < r.x.size(); ++i) {
      Point v = r.x;
      v[i] += steps[i] / (1 << round);  // each restart searches a finer neighbourhood
      simplex.push_back(v);
      values.push_back(f(v));
      ++r.evaluations;
    }
    descend(f, simplex, values, r.evaluations, o);
    const size_t best = static_cast<size_t>(std::min_element(values.begin(), values.end()) - values.begin());
    if (values[best] <= r.f) r.x = simplex[best], r.f = values[best];
  }
  return r;
}

std::string Target::describe() const {
  if (kind == "opening" || kind == "closing")
    return fmt::format("{} at {} s (within {} s)", kind, value, tolerance);
  if (kind == "cardiac_output") {
    if (max < 1e299 && min > -1e299) return fmt::format("cardiac output in [{}, {}] L/min", min, max);
    return max < 1e299 ? fmt::format("cardiac output <= {} L/min", max)
                       : fmt::format("cardiac output >= {} L/min", min);
  }
  const std::string what = kind == "end_diastolic" ? "end-diastolic " + signal
                           : kind == "range"       ? signal + " over the beat"
                                                   : kind + " " + signal;
  if (min > -1e299 && max < 1e299) return fmt::format("{} in [{}, {}] mmHg", what, min, max);
  if (max < 1e299) return fmt::format("{} <= {} mmHg", what, max);
  return fmt::format("{} >= {} mmHg", what, min);
}

CalibrationSpec parse_calibration_spec(const nlohmann::json& j, const std::string& source,
                                       const Parameters& declared) {
  if (!j.is_object()) throw InputError(source + ": a targets file is a JSON object");
  CalibrationSpec s;
  s.source = source;
  s.name = json_text(j, "name", source, true);
  s.base_preset = json_text(j, "base_preset", source, false);
  s.periodic_tolerance = json_number(j, "periodic_tolerance", s.periodic_tolerance, source);
  require_input(j.contains("parameters") && j["parameters"].is_array() && !j["parameters"].empty(),
                source + ": 'parameters' must be a non-empty list of {key, min, max, step}");
  for (const auto& e : j["parameters"]) {
    FitParameter p;
    const std::string where = source + ": parameters";
    p.key = json_text(e, "key", where, true);
    if (!declared.has(p.key))
      throw InputError(fmt::format("{}: '{}' is not a parameter (did you mean '{}'?)", where,
                                   p.key, declared.closest_key(p.key)));
    p.min = json_number(e, "min", nan, where + " " + p.key);
    p.max = json_number(e, "max", nan, where + " " + p.key);
    require_input(std::isfinite(p.min) && std::isfinite(p.max) && p.min < p.max,
                  fmt::format("{} {}: needs 'min' < 'max'", where, p.key));
    p.step = json_number(e, "step", 0.1 * (p.max - p.min), where + " " + p.key);
    require_input(p.step > 0, fmt::format("{} {}: 'step' must be positive", where, p.key));
    s.parameters.push_back(p);
  }
  require_input(j.contains("targets") && j["targets"].is_array() && !j["targets"].empty(),
                source + ": 'targets' must be a non-empty list");
  const std::vector<std::string> kinds = {"opening", "closing", "range", "peak", "mean",
                                          "end_diastolic", "cardiac_output"};
  const std::vector<std::string> signals = {"p_LA", "p_LV", "p_RA", "p_RV", "p_AR_SYS",
                                            "p_VEN_SYS", "p_AR_PUL", "p_VEN_PUL"};
  for (const auto& e : j["targets"]) {
    Target t;
    const std::string where = source + ": targets";
    t.kind = json_text(e, "kind", where, true);
    require_input(std::find(kinds.begin(), kinds.end(), t.kind) != kinds.end(),
                  fmt::format("{}: kind '{}' is not one of {}", where, t.kind, fmt::join(kinds, ", ")));
    if (t.kind == "opening" || t.kind == "closing") {
      t.value = json_number(e, "value", nan, where + " " + t.kind);
      t.tolerance = json_number(e, "tolerance", nan, where + " " + t.kind);
      require_input(std::isfinite(t.value) && t.tolerance > 0,
                    fmt::format("{} {}: needs 'value' and a positive 'tolerance' [s]", where, t.kind));
    } else {
      t.signal = t.kind == "end_diastolic"    ? "p_RV"
                 : t.kind == "cardiac_output" ? "p_LV"  // unused: CO is LV stroke volume x rate
                                              : json_text(e, "signal", where + " " + t.kind, true);
      require_input(std::find(signals.begin(), signals.end(), t.signal) != signals.end(),
                    fmt::format("{} {}: signal '{}' is not one of {}", where, t.kind, t.signal,
                                fmt::join(signals, ", ")));
      require_input(t.kind != "end_diastolic" || t.signal == "p_RV",
                    where + " end_diastolic: only p_RV is supported");
      t.min = json_number(e, "min", t.min, where + " " + t.kind);
      t.max = json_number(e, "max", t.max, where + " " + t.kind);
      t.margin = json_number(e, "margin", 0.0, where + " " + t.kind);
      require_input(t.min < t.max && t.margin >= 0,
                    fmt::format("{} {} {}: needs 'min' < 'max' and 'margin' >= 0", where, t.kind, t.signal));
    }
    s.targets.push_back(t);
  }
  if (j.contains("optimiser")) {
    const auto& o = j["optimiser"];
    s.optimiser.max_evaluations = static_cast<int>(json_number(o, "max_evaluations", s.optimiser.max_evaluations, source + ": optimiser"));
    s.optimiser.restarts = static_cast<int>(json_number(o, "restarts", s.optimiser.restarts, source + ": optimiser"));
    s.optimiser.tolerance = json_number(o, "tolerance", s.optimiser.tolerance, source + ": optimiser");
    require_input(s.optimiser.max_evaluations > 0 && s.optimiser.restarts >= 0,
                  source + ": optimiser: max_evaluations > 0 and restarts >= 0 are required");
  }
  return s;
}

CalibrationSpec read_calibration_spec(const std::string& path, const Parameters& declared) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  return parse_calibration_spec(j, path, declared);
}

State with_total_volume(const Model& m, const State& start, const State& reference) {
  State s = start;
  s[p_VEN_SYS] += (total_volume(m, reference) - total_volume(m, start)) / m.systemic.C_VEN;
  return s;
}

Evaluation evaluate_targets(const Setup& setup, const std::vector<Target>& targets,
                            const State* warm_start) {
  Evaluation e;
  const State initial =
      warm_start ? with_total_volume(setup.model, *warm_start, setup.initial) : setup.initial;
  e.run = run(setup.model, initial, setup.run);
  if (e.run.status != RunStatus::ok) {
    e.problem = "unstable: " + e.run.failure;
    e.objective = infeasible;
    return e;
  }
  e.beat = analyse_beat(beat_series(setup.model, e.run.last_beat), setup.model.period);
  e.ok = true;
  for (const auto& t : targets) {
    e.outcomes.push_back(score(e.beat, t));
    e.objective += std::pow(std::min(std::abs(e.outcomes.back().residual), infeasible), 2);
  }
  e.objective = std::min(e.objective, infeasible);
  return e;
}

bool CalibrationResult::all_met() const {
  if (!final.ok) return false;
  return std::all_of(final.outcomes.begin(), final.outcomes.end(), [](const auto& o) { return o.met; });
}

CalibrationResult calibrate(const Parameters& base, const CalibrationSpec& spec) {
  CalibrationResult r;
  for (const auto& p : spec.parameters) {
    const double v = base.get_real(p.key);
    require_input(v >= p.min && v <= p.max,
                  fmt::format("{}: {} starts at {}, outside its bounds [{}, {}]", spec.source,
                              p.key, v, p.min, p.max));
    r.start.push_back(v);
  }
  log::Progress progress("calibrating " + spec.name, spec.optimiser.max_evaluations);
  double best = infeasible * 10;
  // Each evaluation starts from the periodic state of the best one so far (see
  // evaluate_targets): deterministic, and several times faster than from setup.initial.
  State warm{};
  bool have_warm = false;
  auto objective = [&](const Point& u) {
    progress.step();
    Setup s;
    try {
      s = setup_from_parameters(with_values(base, spec, physical(spec, u)));
    } catch (const InputError&) {
      return infeasible;  // e.g. TC + TR beyond the period: not a model to run
    }
    s.run.periodic_tolerance = spec.periodic_tolerance;
    const Evaluation e = evaluate_targets(s, spec.targets, have_warm ? &warm : nullptr);
    const double f = e.objective;
    if (f < best) {
      best = f;
      if (e.ok) warm = e.run.final_state, have_warm = true;
      log::verbose("calibration: objective {:.6g}", f);
    }
    return f;
  };
  Point steps;
  for (const auto& p : spec.parameters) steps.push_back(p.step / (p.max - p.min));
  const NelderMeadResult nm = nelder_mead(objective, normalised(spec, r.start), steps, spec.optimiser);
  progress.finish();
  r.evaluations = nm.evaluations;
  r.fitted = physical(spec, nm.x);
  r.parameters = with_values(base, spec, r.fitted);
  r.final = evaluate_targets(setup_from_parameters(r.parameters), spec.targets);
  return r;
}

nlohmann::json calibration_json(const CalibrationSpec& spec, const CalibrationResult& r) {
  nlohmann::json j;
  j["name"] = spec.name;
  j["targets_file"] = spec.source;
  j["evaluations"] = r.evaluations;
  j["objective"] = r.final.objective;
  j["all_targets_met"] = r.all_met();
  j["parameters"] = nlohmann::json::array();
  for (size_t i = 0; i < spec.parameters.size(); ++i)
    j["parameters"].push_back({{"key", spec.parameters[i].key}, {"start", r.start[i]},
                               {"fitted", r.fitted[i]}, {"min", spec.parameters[i].min},
                               {"max", spec.parameters[i].max}});
  j["targets"] = nlohmann::json::array();
  for (size_t i = 0; i < spec.targets.size(); ++i) {
    const bool have = i < r.final.outcomes.size();
    const double achieved = have ? r.final.outcomes[i].achieved : nan;
    j["targets"].push_back({{"target", spec.targets[i].describe()},
                            {"achieved", std::isfinite(achieved) ? nlohmann::json(achieved) : nlohmann::json()},
                            {"met", have && r.final.outcomes[i].met}});
  }
  return j;
}

std::string calibration_text(const CalibrationSpec& spec, const CalibrationResult& r) {
  std::string out = fmt::format("calibration '{}' ({} evaluations, objective {:.4g}):\n", spec.name,
                                r.evaluations, r.final.objective);
  for (size_t i = 0; i < spec.parameters.size(); ++i)
    out += fmt::format("  {} = {:.6g} (from {:.6g})\n", spec.parameters[i].key, r.fitted[i], r.start[i]);
  for (size_t i = 0; i < spec.targets.size(); ++i) {
    const bool have = i < r.final.outcomes.size();
    out += fmt::format("  target {}: {:.5g} {}\n", spec.targets[i].describe(),
                       have ? r.final.outcomes[i].achieved : nan,
                       have && r.final.outcomes[i].met ? "met" : "NOT met");
  }
  return out;
}

}  // namespace pulmo::circulation
