#include "solver/circulation/model.hpp"

#include <algorithm>
#include <cmath>

namespace pulmo::circulation {
namespace {

constexpr double pi = 3.14159265358979323846;
constexpr double ln10 = 2.30258509299404568402;

// x mod T in [0, T), also for negative x (std::fmod keeps the sign of x).
double wrap(double x, double period) {
  double r = std::fmod(x, period);
  if (r < 0) r += period;
  return r;
}

double chamber_pressure(const Model& m, int chamber, double t, double volume) {
  const Chamber& c = m.chambers[chamber];
  return elastance(c, m.period, t) * (volume - c.V0);
}


}  // namespace

const std::array<const char*, state_count>& state_names() {
  static const std::array<const char*, state_count> names = {
      "V_LA", "V_LV", "V_RA", "V_RV", "p_AR_SYS", "p_VEN_SYS", "p_AR_PUL", "p_VEN_PUL",
      "Q_AR_SYS", "Q_VEN_SYS", "Q_AR_PUL", "Q_VEN_PUL"};
  return names;
}

const char* state_unit(int index) {
  if (index < p_AR_SYS) return "mL";
  if (index < Q_AR_SYS) return "mmHg";
  return "mL/s";
}

const std::array<const char*, chamber_count>& chamber_names() {
  static const std::array<const char*, chamber_count> names = {"LA", "LV", "RA", "RV"};
  return names;
}

const std::array<const char*, valve_count>& valve_names() {
  static const std::array<const char*, valve_count> names = {"mitral", "aortic", "tricuspid",
                                                              "pulmonary"};
  return names;
}

double activation(const Chamber& c, double period, double t) {
  const double contraction_start = c.tC * period;
  const double contraction = c.TC * period;
  const double relaxation = c.TR * period;
  const double a = wrap(t - contraction_start, period);
  const double b = wrap(t - contraction_start - contraction, period);
  const double rising = a < contraction ? 0.5 * (1 - std::cos(pi * a / contraction)) : 0.0;
  const double falling = b < relaxation ? 0.5 * (1 + std::cos(pi * b / relaxation)) : 0.0;
  return std::clamp(rising + falling, 0.0, 1.0);
}

double elastance(const Chamber& c, double period, double t) {
  return c.EB + c.EA * activation(c, period, t);
}

double valve_resistance(const Valve& v, double steepness, double rmin_floor, double p_up,
                        double p_down) {
  const double log_min = std::log10(std::max(v.Rmin, rmin_floor));
  const double log_max = std::log10(v.Rmax);
  const double closedness = 0.5 + std::atan(steepness * (pi / 2) * (p_down - p_up)) / pi;
  return std::pow(10.0, log_min + (log_max - log_min) * closedness);
}

PreparedModel::PreparedModel(const Model& m) : m_(m) {
  for (int v = 0; v < valve_count; ++v) {
    log_min_[v] = std::log10(std::max(m.valves[v].Rmin, m.rmin_floor));
    log_span_[v] = std::log10(m.valves[v].Rmax) - log_min_[v];
  }
}

double PreparedModel::flow(int valve, double p_up, double p_down) const {
  const double closedness = 0.5 + std::atan(m_.steepness * (pi / 2) * (p_down - p_up)) / pi;
  // 10^c computed as exp(c ln 10), cheaper than pow in the innermost loop.
  const double resistance = std::exp(ln10 * (log_min_[valve] + log_span_[valve] * closedness));
  return (p_up - p_down) / resistance;
}

Algebraic PreparedModel::algebraic(double t, const State& y) const {
  Algebraic a;
  a.p_LA = chamber_pressure(m_, LA, t, y[V_LA]);
  a.p_LV = chamber_pressure(m_, LV, t, y[V_LV]);
  a.p_RA = chamber_pressure(m_, RA, t, y[V_RA]);
  a.p_RV = chamber_pressure(m_, RV, t, y[V_RV]);
  a.Q_MV = flow(MV, a.p_LA, a.p_LV);
  a.Q_AV = flow(AV, a.p_LV, y[p_AR_SYS]);
  a.Q_TV = flow(TV, a.p_RA, a.p_RV);
  a.Q_PV = flow(PV, a.p_RV, y[p_AR_PUL]);
  return a;
}

State PreparedModel::rhs(double t, const State& y) const { return rhs(t, y, nullptr); }

State PreparedModel::rhs(double t, const State& y, const ExternalFlows& external) const {
  return rhs(t, y, &external);
}

State PreparedModel::rhs(double t, const State& y, const ExternalFlows* external) const {
  const Algebraic a = algebraic(t, y);
  const double q_rv_out = external ? external->valve : a.Q_PV;
  const double q_ar_in = external ? external->arterial : a.Q_PV;
  const double q_ven_in = y[Q_AR_PUL] + (external ? external->venous : 0.0);
  const Circuit& s = m_.systemic;
  const Circuit& p = m_.pulmonary;
  State d{};
  d[V_LA] = y[Q_VEN_PUL] - a.Q_MV;
  d[V_LV] = a.Q_MV - a.Q_AV;
  d[V_RA] = y[Q_VEN_SYS] - a.Q_TV;
  d[V_RV] = a.Q_TV - q_rv_out;
  d[p_AR_SYS] = (a.Q_AV - y[Q_AR_SYS]) / s.C_AR;
  d[p_VEN_SYS] = (y[Q_AR_SYS] - y[Q_VEN_SYS]) / s.C_VEN;
  d[p_AR_PUL] = (q_ar_in - y[Q_AR_PUL]) / p.C_AR;
  d[p_VEN_PUL] = (q_ven_in - y[Q_VEN_PUL]) / p.C_VEN;
  d[Q_AR_SYS] = -(s.R_AR * y[Q_AR_SYS] + y[p_VEN_SYS] - y[p_AR_SYS]) / s.L_AR;
  d[Q_VEN_SYS] = -(s.R_VEN * y[Q_VEN_SYS] + a.p_RA - y[p_VEN_SYS]) / s.L_VEN;
  d[Q_AR_PUL] = -(p.R_AR * y[Q_AR_PUL] + y[p_VEN_PUL] - y[p_AR_PUL]) / p.L_AR;
  d[Q_VEN_PUL] = -(p.R_VEN * y[Q_VEN_PUL] + a.p_LA - y[p_VEN_PUL]) / p.L_VEN;
  return d;
}

Algebraic algebraic(const Model& m, double t, const State& y) {
  return PreparedModel(m).algebraic(t, y);
}

State rhs(const Model& m, double t, const State& y) { return PreparedModel(m).rhs(t, y); }

double total_volume(const Model& m, const State& y) {
  return y[V_LA] + y[V_LV] + y[V_RA] + y[V_RV] + m.systemic.C_AR * y[p_AR_SYS] +
         m.systemic.C_VEN * y[p_VEN_SYS] + m.pulmonary.C_AR * y[p_AR_PUL] +
         m.pulmonary.C_VEN * y[p_VEN_PUL];
}

double stiffest_rate(const Model& m) {
  auto max_elastance = [&](int c) { return m.chambers[c].EB + m.chambers[c].EA; };
  const double sides[valve_count][2] = {
      {max_elastance(LA), max_elastance(LV)},
      {max_elastance(LV), 1 / m.systemic.C_AR},
      {max_elastance(RA), max_elastance(RV)},
      {max_elastance(RV), 1 / m.pulmonary.C_AR}};
  double rate = 0;
  for (int v = 0; v < valve_count; ++v) {
    const double r_open = std::max(m.valves[v].Rmin, m.rmin_floor);
    rate = std::max(rate, (sides[v][0] + sides[v][1]) / r_open);
  }
  return rate;
}

}  // namespace pulmo::circulation
