#include "solver/fsi/bc/circulation_link.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"

namespace pulmo::fsi::bc {
namespace circ = pulmo::circulation;
namespace {

constexpr double ml_per_m3 = 1e6;

}  // namespace

void declare_circulation_parameters(Parameters& prm) {
  prm.selection("circulation/coupling", "one-way", {"one-way", "two-way"},
                "one-way: the boundary pressures come from bc.csv (the thesis); two-way: from the closed-loop 0D "
                "model advanced with the 3D flows at every step, the 3D artery replacing its pulmonary valve "
                "(pressure sources p_RV, p_AR_PUL, p_VEN_PUL; solver/fsi/README.md 'Two-way coupling')")
      .text("circulation/parameter file", "",
            "two-way: the 0D model, a pulmo-circulation parameter file (its circulation.used.prm)")
      .selection("circulation/initial state", "limit cycle", {"limit cycle", "parameters"},
                 "two-way: the 0D state at the start time: on the model's limit cycle (the 0D loop run alone until "
                 "periodic, as pulmo-circulation), or the parameter file's initial values")
      .integer("circulation/cycles", 1,
               "two-way: coupled beats to run (--cycles); above 1 the window 'time/start time' to 'time/end time' "
               "must be one period, and each beat's change of V_RV is reported",
               1, 1000);
}

bool two_way_coupling(const Parameters& prm) { return prm.get_text("circulation/coupling") == "two-way"; }

CirculationLink::CirculationLink(const Parameters& prm, double t0, double dt, bool restarting) : dt_(dt) {
  const std::string file = prm.get_text("circulation/parameter file");
  require_input(!file.empty(), "parameter 'circulation/coupling' = two-way needs 'circulation/parameter file' (a "
                               "pulmo-circulation .prm, e.g. its circulation.used.prm)");
  require_input(std::filesystem::is_regular_file(file),
                fmt::format("parameter 'circulation/parameter file': no such file '{}'", file));
  const circ::Setup setup = circ::CoupledCirculation::read_setup(file);
  circulation_ = std::make_unique<circ::CoupledCirculation>(setup, dt);
  if (restarting) return;
  const bool limit_cycle = prm.get_text("circulation/initial state") == "limit cycle";
  state_ = limit_cycle ? circulation_->periodic_state(t0) : setup.initial;
  beat_start_ = state_;
  volume_ = volume_start_ = circ::total_volume(circulation_->model(), state_);
  const auto a = circulation_->algebraic(t0, state_);
  log::info("pulmo-fsi: two-way coupling with the 0D model of '{}' ({} RK4 substep(s) a step), from {} at t = {} s: "
            "V_RV = {:.2f} mL, p_RV = {:.2f} mmHg, p_AR_PUL = {:.2f} mmHg, blood volume {:.1f} mL",
            file, circulation_->substeps(), limit_cycle ? "its limit cycle" : "the file's initial state", t0,
            state_[circ::V_RV], a.p_RV, state_[circ::p_AR_PUL], volume_);
}

void CirculationLink::attach(const BoundaryConditions& bcs, int upstream_tag) {
  bcs_ = &bcs;
  const std::string where = "parameter 'boundary conditions/pressure' (two-way coupling)";
  for (const auto& b : bcs.boundaries()) {
    if (b.kind != Kind::pressure) continue;
    const std::string& s = b.circulation_source;
    const bool modelled = b.outlet.kind != OutletModel::Kind::none;
    if (b.tag == upstream_tag) {
      require_input(s == source_rv, fmt::format("{}: the inlet '{}' must take p_RV (it has '{}')", where, b.name,
                                                b.signal ? b.signal->spec() : ""));
      inlet_tag_ = b.tag;
      continue;
    }
    const char* expected = modelled ? source_venous : source_arterial;
    require_input(s == expected,
                  fmt::format("{}: the {} '{}' must take {} (it has '{}'): {}", where,
                              modelled ? "resistance/RCR outlet" : "pressure outlet", b.name, expected,
                              b.signal ? b.signal->spec() : "",
                              modelled ? "its distal pressure p_d is the pulmonary veins'"
                                       : "it opens into the 0D pulmonary arterial compartment"));
    (modelled ? venous_tags_ : arterial_tags_).push_back(b.tag);
  }
  require_input(inlet_tag_ >= 0, fmt::format("{}: the two-way coupling needs a pressure inlet taking p_RV", where));
  require_input(!arterial_tags_.empty() || !venous_tags_.empty(),
                fmt::format("{}: the two-way coupling needs at least one outlet taking p_AR_PUL or p_VEN_PUL", where));
}

std::vector<std::vector<int>> CirculationLink::columns() const {
  std::vector<std::vector<int>> c = {{inlet_tag_}};
  if (!arterial_tags_.empty()) c.push_back(arterial_tags_);
  return c;
}

CirculationLink::StepTerms CirculationLink::prepare(double t_prev) {
  lin_ = circulation_->linearise(t_prev, state_, last_);
  const double pa = circ::pascal_per_mmhg;
  StepTerms terms;
  // p(Q) = p* + slope (Q - Q*), Q the column's outward flux b^T x (the inlet's is -Q_valve).
  const double s_rv = lin_.dp_RV_dvalve, s_ar = lin_.dp_AR_PUL_darterial;
  terms.pressure[inlet_tag_] = pa * (lin_.p_RV - s_rv * last_.valve);
  terms.resistance.push_back(std::max(0.0, -s_rv) * pa * ml_per_m3);
  for (int tag : arterial_tags_) terms.pressure[tag] = pa * (lin_.p_AR_PUL - s_ar * last_.arterial);
  if (!arterial_tags_.empty()) terms.resistance.push_back(std::max(0.0, s_ar) * pa * ml_per_m3);
  for (int tag : venous_tags_) terms.pressure[tag] = pa * lin_.p_VEN_PUL;
  return terms;
}

void CirculationLink::advance(double t_prev, const std::map<int, double>& outflow,
                              const std::map<int, double>& capacitors) {
  circ::ExternalFlows q;
  q.valve = -outflow.at(inlet_tag_) * ml_per_m3;
  for (int tag : arterial_tags_) q.arterial += outflow.at(tag) * ml_per_m3;
  double capacitor_volume = 0;  // [m^3]
  for (int tag : venous_tags_) {
    const OutletModel& m = bcs_->boundary(tag).outlet;
    if (m.kind != OutletModel::Kind::rcr) {
      q.venous += outflow.at(tag) * ml_per_m3;
      continue;
    }
    // The capacitor's outflow over the step, P_C^n / Rd (the BDF1 step of OutletModel).
    q.venous += capacitors.at(tag) / m.r_d * ml_per_m3;
    capacitor_volume += m.c * capacitors.at(tag);
  }
  const double p_seen = lin_.p_RV + lin_.dp_RV_dvalve * (q.valve - last_.valve);
  state_ = circulation_->step(t_prev, state_, q);
  last_ = q;
  const double t = t_prev + dt_;
  const std::string bad = circ::unphysical(state_);
  if (!bad.empty())
    throw NumericalError(fmt::format("two-way coupling, t = {:.6g} s: the 0D state is not physical ({}) with the 3D "
                                     "flows Q_valve = {:.4g} mL/s, Q_arterial = {:.4g} mL/s",
                                     t, bad, q.valve, q.arterial));
  const auto a = circulation_->algebraic(t, state_);
  mismatch_ = std::max(mismatch_, std::abs(a.p_RV - p_seen));
  volume_ = circ::total_volume(circulation_->model(), state_) + capacitor_volume * ml_per_m3;
  volume_drift_ = std::max(volume_drift_, std::abs(volume_ - volume_start_) / volume_start_);
  ejected_ += q.valve * dt_;
  p_rv_max_ = std::max(p_rv_max_, a.p_RV);
  p_ar_max_ = std::max(p_ar_max_, state_[circ::p_AR_PUL]);
  q_valve_max_ = std::max(q_valve_max_, q.valve);
}

void CirculationLink::end_beat(double t) {
  const double dv = state_[circ::V_RV] - beat_start_[circ::V_RV];
  const double change = circ::relative_change(state_, beat_start_);
  beats_.push_back({t, dv, change});
  log::info("pulmo-fsi: coupled beat {} ended at t = {:.4g} s: V_RV changed by {:.4g} mL over it (state change {:.3g})",
            beats_.size(), t, dv, change);
  beat_start_ = state_;
}

std::vector<std::string> CirculationLink::monitor_columns() const {
  std::vector<std::string> c;
  for (const char* n : circ::state_names()) c.push_back(std::string("0d_") + n);
  for (const char* n : {"0d_p_RV", "0d_Q_TV", "0d_Q_valve", "0d_Q_arterial", "0d_Q_venous", "0d_blood_volume"})
    c.push_back(n);
  return c;
}

std::vector<double> CirculationLink::monitor_values(double t) const {
  std::vector<double> v(state_.begin(), state_.end());
  const auto a = circulation_->algebraic(t, state_);
  v.insert(v.end(), {a.p_RV, a.Q_TV, last_.valve, last_.arterial, last_.venous, volume_});
  return v;
}

nlohmann::json CirculationLink::summary() const {
  nlohmann::json state = nlohmann::json::object();
  for (int i = 0; i < circ::state_count; ++i)
    state[std::string(circ::state_names()[i]) + "_" + circ::state_unit(i)] = state_[i];
  nlohmann::json beats = nlohmann::json::array();
  for (const auto& b : beats_)
    beats.push_back({{"end_time_s", b.end_time}, {"V_RV_change_mL", b.v_rv_change}, {"state_change", b.state_change}});
  return {{"coupling", "two-way"},
          {"units", "mmHg, mL, mL/s (the 0D model's)"},
          {"rk4_substeps", circulation_->substeps()},
          {"final_state", state},
          {"ejected_volume_mL", ejected_},
          {"p_RV_max_mmHg", p_rv_max_},
          {"p_AR_PUL_max_mmHg", p_ar_max_},
          {"Q_valve_max_mL_s", q_valve_max_},
          {"blood_volume_mL", volume_},
          {"blood_volume_start_mL", volume_start_},
          {"volume_drift_max", volume_drift_},
          {"p_RV_linearisation_error_max_mmHg", mismatch_},
          {"beats", beats}};
}

std::vector<double> CirculationLink::checkpoint() const {
  std::vector<double> v(state_.begin(), state_.end());
  v.insert(v.end(), {last_.valve, last_.arterial, last_.venous, volume_, volume_start_, volume_drift_, mismatch_,
                     ejected_, p_rv_max_, p_ar_max_, q_valve_max_});
  v.insert(v.end(), beat_start_.begin(), beat_start_.end());
  for (const auto& b : beats_) v.insert(v.end(), {b.end_time, b.v_rv_change, b.state_change});
  return v;
}

void CirculationLink::restore(const std::vector<double>& v, const std::string& where) {
  const size_t fixed = 2 * circ::state_count + 11;
  require_input(v.size() >= fixed && (v.size() - fixed) % 3 == 0,
                fmt::format("{}: the checkpoint's 0D state has {} values, not a two-way coupling's", where, v.size()));
  size_t k = 0;
  for (auto& y : state_) y = v[k++];
  last_ = {v[k], v[k + 1], v[k + 2]};
  k += 3;
  volume_ = v[k++];
  volume_start_ = v[k++];
  volume_drift_ = v[k++];
  mismatch_ = v[k++];
  ejected_ = v[k++];
  p_rv_max_ = v[k++];
  p_ar_max_ = v[k++];
  q_valve_max_ = v[k++];
  for (auto& y : beat_start_) y = v[k++];
  beats_.clear();
  for (; k < v.size(); k += 3) beats_.push_back({v[k], v[k + 1], v[k + 2]});
}

}  // namespace pulmo::fsi::bc
