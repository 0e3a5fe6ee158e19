#include "solver/fsi/time/time_stepper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pipeline/errors.hpp"

namespace pulmo::fsi::time {

BdfCoefficients bdf_coefficients(int order, double dt, double dt_previous) {
  if (order == 1) return {};
  const double w = dt / dt_previous;
  BdfCoefficients c;
  c.a0 = (1 + 2 * w) / (1 + w);
  c.a1 = -(1 + w);
  c.a2 = w * w / (1 + w);
  c.w1 = 1 + w;
  c.w2 = -w;
  return c;
}

ErrorEstimator error_estimator(int order, const std::vector<double>& steps) {
  const int p = order, points = order + 1;
  require_internal(static_cast<int>(steps.size()) >= points, "error_estimator: p + 1 steps are needed");
  // Times relative to t_n of the p + 1 previous solutions.
  std::vector<double> tau(points);
  double back = 0;
  for (int j = 0; j < points; ++j) tau[j] = -(back += steps[j]);
  ErrorEstimator e;
  for (int j = 0; j < points; ++j) {
    double l = 1;
    for (int k = 0; k < points; ++k)
      if (k != j) l *= (0 - tau[k]) / (tau[j] - tau[k]);
    e.weights.push_back(l);
  }
  // y = t^(p+1) / (p+1)! (y^(p+1) = 1, y(t_n) = 0): the scheme's and the predictor's errors.
  double factorial = 1;
  for (int k = 2; k <= p + 1; ++k) factorial *= k;
  const auto y = [&](double t) { return std::pow(t, p + 1) / factorial; };
  const BdfCoefficients a = bdf_coefficients(p, steps[0], p > 1 ? steps[1] : steps[0]);
  const double history = a.a1 * y(tau[0]) + (p > 1 ? a.a2 * y(tau[1]) : 0.0);
  const double c = -history / a.a0;
  double d = 1 / factorial;
  for (double t : tau) d *= -t;
  e.factor = c / (c + d);
  return e;
}

TimeStepper::TimeStepper(StepControl control) : control_(control), proposal_(control.dt) {}

TimeStepper::Step TimeStepper::next_step(double t, double limit, const std::vector<double>& targets) const {
  if (!control_.adaptive) return {control_.dt, control_.dt, -1};
  const double dt = std::max(control_.dt_min, std::min({proposal_, limit, control_.dt_max}));
  const double eps = 1e-9 * dt;
  for (double target : targets) {
    const double remaining = target - t;
    if (remaining <= eps) continue;
    if (dt >= remaining - eps) return {remaining, dt, target};
    if (2 * dt > remaining) return {remaining / 2, dt, -1};
    break;
  }
  return {dt, dt, -1};
}

double TimeStepper::error_norm(double error, double max_velocity) const {
  return error / (control_.absolute_tolerance + control_.tolerance * max_velocity);
}

double TimeStepper::factor(double error, int order) const {
  if (!(error > 0)) return control_.max_growth;
  if (!std::isfinite(error)) return 0.5;
  const double f = control_.safety * std::pow(error, -1.0 / (order + 1));
  return std::clamp(f, 0.1, control_.max_growth);
}

void TimeStepper::rejected(double dt, double error, int order, double cap) {
  ++rejections_;
  proposal_ = std::clamp(std::min(dt * std::min(factor(error, order), 0.9), cap), control_.dt_min, control_.dt_max);
}

void TimeStepper::accepted(const Step& step, double error, int order) {
  // The error of the unlanded step, had it been taken: e ~ dt^(p+1).
  const double base = std::max(step.dt, step.unlanded);
  const double scaled = error > 0 ? error * std::pow(base / step.dt, order + 1) : error;
  const double f = factor(scaled, order);
  proposal_ = std::clamp(base * (f > 1 && f < 1.2 ? 1.0 : f), control_.dt_min, control_.dt_max);
  steps_.push_back(step.dt);
}

void TimeStepper::restore(std::vector<double> steps, double proposal) {
  steps_ = std::move(steps);
  proposal_ = proposal;
}

}  // namespace pulmo::fsi::time
