#include "solver/circulation/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::circulation {
namespace {

// RK4 is stable on the negative real axis for h * rate up to about 2.78; keep a margin.
constexpr double rk4_stable_rate_step = 2.0;
constexpr double blow_up_magnitude = 1e8;

State axpy(const State& y, double a, const State& k) {
  State r;
  for (int i = 0; i < state_count; ++i) r[i] = y[i] + a * k[i];
  return r;
}

template <class Rhs>
State rk4(const Rhs& f, double t, const State& y, double h) {
  const State k1 = f(t, y);
  const State k2 = f(t + h / 2, axpy(y, h / 2, k1));
  const State k3 = f(t + h / 2, axpy(y, h / 2, k2));
  const State k4 = f(t + h, axpy(y, h, k3));
  State next;
  for (int i = 0; i < state_count; ++i)
    next[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return next;
}

}  // namespace

State rk4_step(const PreparedModel& m, double t, const State& y, double h) {
  return rk4([&](double s, const State& x) { return m.rhs(s, x); }, t, y, h);
}

State rk4_step(const PreparedModel& m, double t, const State& y, double h, const ExternalFlows& external) {
  return rk4([&](double s, const State& x) { return m.rhs(s, x, external); }, t, y, h);
}

long steps_per_beat(double period, double dt) {
  require_input(dt > 0 && std::isfinite(dt), fmt::format("time/dt = {} must be positive", dt));
  const double n = period / dt;
  const long steps = std::lround(n);
  require_input(steps >= 1 && std::abs(n - static_cast<double>(steps)) < 1e-6 * n,
                fmt::format("time/dt = {} s does not divide the period {} s into whole steps "
                            "(the beat must end on a step)", dt, period));
  return steps;
}

int stable_substeps(const Model& m, double dt) {
  const double rate = stiffest_rate(m);
  return std::max(1, static_cast<int>(std::ceil(dt * rate / rk4_stable_rate_step)));
}

double relative_change(const State& a, const State& b) {
  double change = 0;
  for (int i = 0; i < state_count; ++i)
    change = std::max(change, std::abs(a[i] - b[i]) / std::max(std::abs(b[i]), 1.0));
  return change;
}

std::string unphysical(const State& y) {
  for (int i = 0; i < state_count; ++i) {
    if (!std::isfinite(y[i])) return fmt::format("{} is not finite", state_names()[i]);
    if (std::abs(y[i]) > blow_up_magnitude)
      return fmt::format("|{}| = {:.3g} {} overflows", state_names()[i], std::abs(y[i]),
                         state_unit(i));
  }
  for (int i = V_LA; i <= V_RV; ++i)
    if (y[i] < 0) return fmt::format("{} = {:.4g} mL is negative", state_names()[i], y[i]);
  return "";
}

RunResult run(const Model& model, const State& initial, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const PreparedModel m(model);
  RunResult r;
  r.steps_per_beat = steps_per_beat(model.period, options.dt);
  r.substeps = options.adapt_substeps ? stable_substeps(model, options.dt) : 1;
  const long n = r.steps_per_beat;
  // The beat-relative time n h is exact for the T-periodic activation, so no time
  // accumulates rounding over many beats.
  const double h = model.period / static_cast<double>(n);
  const double sub_h = h / r.substeps;
  r.volume_initial = total_volume(model, initial);
  const long beat_cap = options.beats > 0 ? options.beats : options.max_beats;

  State y = initial;
  BeatSamples beat;
  beat.t.resize(n + 1);
  beat.y.resize(n + 1);
  for (long b = 0; b < beat_cap; ++b) {
    const State beat_start = y;
    beat.t[0] = 0;
    beat.y[0] = y;
    for (long i = 0; i < n; ++i) {
      const double t0 = static_cast<double>(i) * h;
      for (int s = 0; s < r.substeps; ++s) y = rk4_step(m, t0 + s * sub_h, y, sub_h);
      const std::string why = unphysical(y);
      if (!why.empty()) {
        r.status = RunStatus::unstable;
        r.failure = why;
        r.failure_time = static_cast<double>(b) * model.period + t0 + h;
        r.final_state = y;
        r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return r;
      }
      r.volume_drift = std::max(
          r.volume_drift, std::abs(total_volume(model, y) - r.volume_initial) / r.volume_initial);
      beat.t[i + 1] = static_cast<double>(i + 1) * h;
      beat.y[i + 1] = y;
    }
    r.beats = b + 1;
    r.beat_change.push_back(relative_change(y, beat_start));
    r.periodic = r.beat_change.back() < options.periodic_tolerance;
    if (options.beats <= 0 && r.periodic) break;
  }
  r.last_beat = std::move(beat);
  r.final_state = y;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace pulmo::circulation
