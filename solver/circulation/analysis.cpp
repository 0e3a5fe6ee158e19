#include "solver/circulation/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

namespace pulmo::circulation {
namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

PressureStats stats_of(const std::vector<double>& t, const std::vector<double>& v, double period) {
  PressureStats s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  double integral = 0;  // trapezoid rule over the beat
  for (size_t i = 0; i + 1 < v.size(); ++i) integral += 0.5 * (v[i] + v[i + 1]) * (t[i + 1] - t[i]);
  s.mean = integral / period;
  return s;
}

double integral_of(const std::vector<double>& t, const std::vector<double>& v) {
  double integral = 0;
  for (size_t i = 0; i + 1 < v.size(); ++i) integral += 0.5 * (v[i] + v[i + 1]) * (t[i + 1] - t[i]);
  return integral;
}

nlohmann::json finite_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

// p_RV at the end of diastole: the last sample before the pulmonary valve opens at which
// the tricuspid valve was still open (p_RV <= p_RA), searched backwards through the beat
// (periodic, so it wraps). Not at the largest V_RV: the closed valves' Rmax leaks keep
// V_RV creeping up through the isovolumic contraction, which would read a systolic
// pressure as diastolic. Without an opening, the sample of largest volume.
double end_diastolic_pressure(const std::vector<double>& p_v, const std::vector<double>& p_a,
                              const std::vector<double>& t, double opening, size_t largest_volume) {
  if (!std::isfinite(opening)) return p_v[largest_volume];
  const size_t n = t.size() - 1;  // sample n (t = T) repeats sample 0
  size_t i = static_cast<size_t>(std::lower_bound(t.begin(), t.end(), opening) - t.begin()) % n;
  for (size_t count = 0; count < n; ++count, i = (i + n - 1) % n)
    if (p_v[i] <= p_a[i]) return p_v[i];
  return p_v[largest_volume];
}

}  // namespace

const std::vector<std::string>& algebraic_names() {
  static const std::vector<std::string> names = {"p_LA", "p_LV", "p_RA", "p_RV",
                                                 "Q_MV", "Q_AV", "Q_TV", "Q_PV"};
  return names;
}

BeatSeries beat_series(const Model& m, const BeatSamples& beat) {
  const PreparedModel pm(m);
  BeatSeries s;
  s.t = beat.t;
  const size_t n = beat.t.size();
  for (int i = 0; i < state_count; ++i) s.values[state_names()[i]].resize(n);
  for (const auto& name : algebraic_names()) s.values[name].resize(n);
  for (size_t k = 0; k < n; ++k) {
    const State& y = beat.y[k];
    for (int i = 0; i < state_count; ++i) s.values[state_names()[i]][k] = y[i];
    const Algebraic a = pm.algebraic(beat.t[k], y);
    const double alg[] = {a.p_LA, a.p_LV, a.p_RA, a.p_RV, a.Q_MV, a.Q_AV, a.Q_TV, a.Q_PV};
    for (size_t j = 0; j < algebraic_names().size(); ++j) s.values[algebraic_names()[j]][k] = alg[j];
  }
  return s;
}

BeatAnalysis analyse_beat(const BeatSeries& beat, double period) {
  BeatAnalysis a;
  const auto& t = beat.t;
  const auto& p_rv = beat["p_RV"];
  const auto& p_pa = beat["p_AR_PUL"];
  for (size_t i = 0; i + 1 < t.size(); ++i) {
    const double g0 = p_rv[i] - p_pa[i], g1 = p_rv[i + 1] - p_pa[i + 1];
    const bool rises = g0 < 0 && g1 >= 0, falls = g0 >= 0 && g1 < 0;
    if (!rises && !falls) continue;
    const double crossing = t[i] + (t[i + 1] - t[i]) * g0 / (g0 - g1);
    (rises ? a.rises : a.falls).push_back(crossing);
  }
  a.opening = a.rises.empty() ? nan : a.rises.front();
  a.closing = nan;
  for (double f : a.falls)
    if (std::isfinite(a.opening) && f > a.opening) {
      a.closing = f;
      break;
    }
  for (const char* p : {"p_LA", "p_LV", "p_RA", "p_RV", "p_AR_SYS", "p_VEN_SYS", "p_AR_PUL",
                        "p_VEN_PUL"})
    a.pressures[p] = stats_of(t, beat[p], period);
  const auto& v_lv = beat["V_LV"];
  const auto& v_rv = beat["V_RV"];
  a.lv_edv = *std::max_element(v_lv.begin(), v_lv.end());
  a.lv_esv = *std::min_element(v_lv.begin(), v_lv.end());
  const auto rv_max = std::max_element(v_rv.begin(), v_rv.end());
  a.rv_edv = *rv_max;
  a.rv_esv = *std::min_element(v_rv.begin(), v_rv.end());
  a.rv_edp = end_diastolic_pressure(p_rv, beat["p_RA"], t, a.opening,
                                     static_cast<size_t>(rv_max - v_rv.begin()));
  a.lv_stroke_volume = a.lv_edv - a.lv_esv;
  a.rv_stroke_volume = a.rv_edv - a.rv_esv;
  a.aortic_forward_volume = integral_of(t, beat["Q_AV"]);
  a.pulmonary_forward_volume = integral_of(t, beat["Q_PV"]);
  a.cardiac_output = a.lv_stroke_volume * 60.0 / period / 1000.0;
  return a;
}

Classification classify(const RunResult& run, const BeatAnalysis* beat,
                        const PhysiologicalRanges& r) {
  if (run.status == RunStatus::unstable || !beat)
    return {"unstable", fmt::format("stopped at t = {:.4f} s: {}", run.failure_time, run.failure)};
  std::vector<std::string> why;
  const double pa_mean = beat->pressures.at("p_AR_PUL").mean;
  const double rv_peak = beat->pressures.at("p_RV").max;
  if (pa_mean > r.pa_hypertensive)
    why.push_back(fmt::format("PA mean {:.1f} mmHg > {} (hypertensive)", pa_mean, r.pa_hypertensive));
  else if (pa_mean < r.pa_mean_min || pa_mean > r.pa_mean_max)
    why.push_back(fmt::format("PA mean {:.1f} mmHg outside [{}, {}]", pa_mean, r.pa_mean_min,
                              r.pa_mean_max));
  if (rv_peak < r.rv_systolic_min || rv_peak > r.rv_systolic_max)
    why.push_back(fmt::format("RV systolic {:.1f} mmHg outside [{}, {}]", rv_peak,
                              r.rv_systolic_min, r.rv_systolic_max));
  if (!std::isfinite(beat->opening) || !std::isfinite(beat->closing))
    why.push_back("no pulmonary valve opening and closing in the beat");
  if (!run.periodic) why.push_back("not periodic");
  if (why.empty())
    return {"physiological", fmt::format("PA mean {:.1f} mmHg, RV systolic {:.1f} mmHg", pa_mean, rv_peak)};
  return {"not physiological", fmt::format("{}", fmt::join(why, "; "))};
}

Table bc_table(const BeatSeries& beat) {
  // p_ven: the pulmonary venous pressure, the distal pressure p_d of resistance and RCR
  // outlets, which replace the arterial compartment (solver/fsi/README.md 'Outlet resistances').
  Table bc({"t", "p_in", "p_out", "p_ven"});
  const auto& p_rv = beat["p_RV"];
  const auto& p_pa = beat["p_AR_PUL"];
  const auto& p_pv = beat["p_VEN_PUL"];
  for (size_t k = 0; k < beat.t.size(); ++k)
    bc.add_row({beat.t[k], p_rv[k] * pascal_per_mmhg, p_pa[k] * pascal_per_mmhg, p_pv[k] * pascal_per_mmhg});
  return bc;
}

Table circulation_table(const BeatSeries& beat, long stride) {
  std::vector<std::string> columns = {"t"};
  for (const auto* n : state_names()) columns.push_back(n);
  for (const auto& n : algebraic_names()) columns.push_back(n);
  Table table(columns);
  const size_t n = beat.t.size();
  std::vector<size_t> rows;
  for (size_t k = 0; k < n; k += static_cast<size_t>(stride)) rows.push_back(k);
  if (rows.back() != n - 1) rows.push_back(n - 1);  // the beat's end (t = T) is always kept
  for (size_t k : rows) {
    std::vector<double> row = {beat.t[k]};
    for (size_t c = 1; c < columns.size(); ++c) row.push_back(beat[columns[c]][k]);
    table.add_row(row);
  }
  return table;
}

nlohmann::json summary_json(const Setup& setup, const RunResult& run, const BeatAnalysis& beat) {
  nlohmann::json j;
  j["unit"] = "SI";
  j["units_note"] = "keys ending in _s, _mmHg, _Pa, _mL, _L_per_min carry that unit; times are "
                    "beat-relative (0 = start of the last, periodic beat)";
  j["period_s"] = setup.model.period;
  j["dt_s"] = setup.run.dt;
  j["rk4_substeps"] = run.substeps;
  j["beats"] = run.beats;
  j["periodic"] = run.periodic;
  j["periodic_tolerance"] = setup.run.periodic_tolerance;
  j["last_beat_change"] = run.beat_change.empty() ? 0.0 : run.beat_change.back();
  j["inversions"] = {{"opening_s", finite_or_null(beat.opening)},
                     {"closing_s", finite_or_null(beat.closing)},
                     {"p_RV_rises_above_p_AR_PUL_s", beat.rises},
                     {"p_RV_falls_below_p_AR_PUL_s", beat.falls}};
  nlohmann::json p = nlohmann::json::object();
  for (const auto& [name, s] : beat.pressures)
    p[name] = {{"min_mmHg", s.min}, {"max_mmHg", s.max}, {"mean_mmHg", s.mean},
               {"min_Pa", s.min * pascal_per_mmhg}, {"max_Pa", s.max * pascal_per_mmhg},
               {"mean_Pa", s.mean * pascal_per_mmhg}};
  j["pressures"] = p;
  j["volumes"] = {{"LV_EDV_mL", beat.lv_edv}, {"LV_ESV_mL", beat.lv_esv},
                  {"RV_EDV_mL", beat.rv_edv}, {"RV_ESV_mL", beat.rv_esv},
                  {"LV_stroke_volume_mL", beat.lv_stroke_volume},
                  {"RV_stroke_volume_mL", beat.rv_stroke_volume},
                  {"aortic_net_flow_per_beat_mL", beat.aortic_forward_volume},
                  {"pulmonary_net_flow_per_beat_mL", beat.pulmonary_forward_volume}};
  j["cardiac_output_L_per_min"] = beat.cardiac_output;
  // The compartment that resistance and RCR outlets replace (pipeline/outlet_models.py splits it).
  const Circuit& pul = setup.model.pulmonary;
  const double ml_per_m3 = 1e6;
  j["pulmonary_arterial"] = {{"R_AR_mmHg_s_per_mL", pul.R_AR},
                             {"C_AR_mL_per_mmHg", pul.C_AR},
                             {"R_AR_Pa_s_per_m3", pul.R_AR * pascal_per_mmhg * ml_per_m3},
                             {"C_AR_m3_per_Pa", pul.C_AR / (pascal_per_mmhg * ml_per_m3)}};
  j["RV_end_diastolic_pressure_mmHg"] = beat.rv_edp;
  j["total_volume_mL"] = run.volume_initial;
  j["total_volume_relative_drift"] = run.volume_drift;
  j["integration_wall_s"] = run.wall_s;
  j["steps"] = run.beats * run.steps_per_beat;
  return j;
}

}  // namespace pulmo::circulation
