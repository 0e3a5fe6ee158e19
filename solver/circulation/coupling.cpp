#include "solver/circulation/coupling.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::circulation {

CoupledCirculation::CoupledCirculation(const Setup& setup, double dt)
    : setup_(setup), prepared_(setup.model), dt_(dt) {
  require_input(dt > 0, fmt::format("circulation coupling: the time step {} s must be positive", dt));
  substeps_ = setup.run.adapt_substeps ? stable_substeps(setup.model, dt) : 1;
}

Setup CoupledCirculation::read_setup(const std::string& prm_file) {
  Parameters p;
  declare_parameters(p, preset("regazzoni2020"));
  p.read_file(prm_file);
  return setup_from_parameters(p);
}

State CoupledCirculation::periodic_state(double t0) const {
  const RunResult r = run(setup_.model, setup_.initial, setup_.run);
  require_input(r.status == RunStatus::ok,
                fmt::format("circulation coupling: the 0D model alone blew up at t = {:.5f} s ({})", r.failure_time,
                            r.failure));
  require_input(r.periodic || setup_.run.beats > 0,
                fmt::format("circulation coupling: the 0D model alone is not periodic after {} beats", r.beats));
  const auto& s = r.last_beat;
  const double period = setup_.model.period;
  double phase = std::fmod(t0, period);
  if (phase < 0) phase += period;
  const auto upper = std::lower_bound(s.t.begin(), s.t.end(), phase);
  const size_t j = std::min<size_t>(std::max<size_t>(static_cast<size_t>(upper - s.t.begin()), 1), s.t.size() - 1);
  const double w = (phase - s.t[j - 1]) / (s.t[j] - s.t[j - 1]);
  State y;
  for (int i = 0; i < state_count; ++i) y[i] = (1 - w) * s.y[j - 1][i] + w * s.y[j][i];
  return y;
}

State CoupledCirculation::step(double t, const State& y, const ExternalFlows& flows) const {
  const double h = dt_ / substeps_;
  State next = y;
  for (int k = 0; k < substeps_; ++k) next = rk4_step(prepared_, t + k * h, next, h, flows);
  return next;
}

StepLinearisation CoupledCirculation::linearise(double t, const State& y, const ExternalFlows& guess) const {
  // The response is affine in each flow up to the tricuspid's dependence on p_RV within
  // the step; the difference quotient over 1 mL/s (or 0.1 %) captures it to well below
  // the 3D solve's tolerance.
  const double t_end = t + dt_;
  const State base = step(t, y, guess);
  StepLinearisation l;
  l.p_RV = prepared_.algebraic(t_end, base).p_RV;
  l.p_AR_PUL = base[p_AR_PUL];
  l.p_VEN_PUL = base[p_VEN_PUL];
  ExternalFlows more = guess;
  const double dq_valve = std::max(1.0, 1e-3 * std::abs(guess.valve));
  more.valve += dq_valve;
  l.dp_RV_dvalve = (prepared_.algebraic(t_end, step(t, y, more)).p_RV - l.p_RV) / dq_valve;
  more = guess;
  const double dq_arterial = std::max(1.0, 1e-3 * std::abs(guess.arterial));
  more.arterial += dq_arterial;
  l.dp_AR_PUL_darterial = (step(t, y, more)[p_AR_PUL] - l.p_AR_PUL) / dq_arterial;
  return l;
}

}  // namespace pulmo::circulation
