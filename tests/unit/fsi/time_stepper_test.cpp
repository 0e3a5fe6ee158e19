// The time steps of pulmo-fsi (solver/fsi/time/time_stepper.hpp) on scalar problems with
// known answers: the variable-step BDF coefficients differentiate polynomials of their
// order exactly, the error estimate recovers the true local error of a step of
// y' = -lambda y, and the controller's adaptive integration of a pulse meets its tolerance
// with fewer steps than fixed steps of the same accuracy, landing on its targets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "solver/fsi/time/time_stepper.hpp"

using namespace pulmo::fsi::time;

namespace {

// One BDF step of y' = f(t) - lambda y (linear, so the implicit step is solved exactly):
// (a0 y + a1 y1 + a2 y2) / dt = f(t) - lambda y.
double bdf_step(int order, double t, double dt, double dt_previous, double y1, double y2, double lambda,
                const std::function<double(double)>& f) {
  const BdfCoefficients a = bdf_coefficients(order, dt, dt_previous);
  return (dt * f(t) - a.a1 * y1 - a.a2 * y2) / (a.a0 + lambda * dt);
}

}  // namespace

TEST(TimeStepper, BdfCoefficientsDifferentiatePolynomialsOfTheirOrder) {
  const double dt = 0.3, dt_previous = 0.7, t = 2.0;
  // BDF2: quadratics exactly, on unequal steps; the convecting extrapolation: linears.
  const auto q = [](double s) { return 1.5 - 2 * s + 0.8 * s * s; };
  const BdfCoefficients a = bdf_coefficients(2, dt, dt_previous);
  const double derivative = (a.a0 * q(t) + a.a1 * q(t - dt) + a.a2 * q(t - dt - dt_previous)) / dt;
  EXPECT_NEAR(derivative, -2 + 1.6 * t, 1e-12);
  const auto l = [](double s) { return 3 - 0.5 * s; };
  EXPECT_NEAR(a.w1 * l(t - dt) + a.w2 * l(t - dt - dt_previous), l(t), 1e-12);
  EXPECT_NEAR(a.a0 + a.a1 + a.a2, 0.0, 1e-14);  // constants have no derivative
  // Equal steps: the textbook 3/2, -2, 1/2.
  const BdfCoefficients e = bdf_coefficients(2, 0.1, 0.1);
  EXPECT_NEAR(e.a0, 1.5, 1e-15);
  EXPECT_NEAR(e.a1, -2.0, 1e-15);
  EXPECT_NEAR(e.a2, 0.5, 1e-15);
  const BdfCoefficients b = bdf_coefficients(1, 0.1, 0.5);
  EXPECT_EQ(b.a0, 1.0);
  EXPECT_EQ(b.a1, -1.0);
  EXPECT_EQ(b.w1, 1.0);
}

TEST(TimeStepper, ErrorEstimatorHasTheTextbookConstants) {
  // Equal steps: BDF1 (C = 1/2, linear predictor D = 1): 1/3; BDF2 (C = 2/9, D = 1): 2/11.
  EXPECT_NEAR(error_estimator(1, {0.1, 0.1}).factor, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(error_estimator(2, {0.1, 0.1, 0.1}).factor, 2.0 / 11.0, 1e-12);
  // The predictor extrapolates polynomials of degree p exactly.
  const std::vector<double> steps = {0.2, 0.5, 0.3};
  const auto e = error_estimator(2, steps);
  const auto q = [](double s) { return 1 + s - 3 * s * s; };
  const double t = 1.0;
  const double predicted = e.weights[0] * q(t - 0.2) + e.weights[1] * q(t - 0.7) + e.weights[2] * q(t - 1.0);
  EXPECT_NEAR(predicted, q(t), 1e-12);
}

TEST(TimeStepper, ErrorEstimateRecoversTheLocalErrorOfAStep) {
  // y' = -lambda y from the exact history: the estimate against the true local error
  // y_numerical - y_exact, on unequal steps.
  const double lambda = 3.0;
  const auto exact = [&](double t) { return std::exp(-lambda * t); };
  const auto none = [](double) { return 0.0; };
  for (int order : {1, 2}) {
    for (double dt : {1e-2, 5e-3}) {
      const std::vector<double> steps = {dt, 0.8 * dt, 1.1 * dt};
      const double t = 0.5, t1 = t - steps[0], t2 = t1 - steps[1], t3 = t2 - steps[2];
      const double y = bdf_step(order, t, dt, steps[1], exact(t1), exact(t2), lambda, none);
      const auto e = error_estimator(order, steps);
      const double predicted = e.weights[0] * exact(t1) + e.weights[1] * exact(t2) +
                               (order == 2 ? e.weights[2] * exact(t3) : 0.0);
      const double estimate = e.factor * (y - predicted), truth = y - exact(t);
      std::printf("BDF%d, dt %.0e: local error %.4e, estimate %.4e (ratio %.4f)\n", order, dt, truth, estimate,
                  estimate / truth);
      EXPECT_NEAR(estimate / truth, 1.0, order == 1 ? 0.1 : 0.15) << "BDF" << order << " dt " << dt;
    }
  }
}

TEST(TimeStepper, NextStepLandsOnTargetsAndRespectsLimits) {
  StepControl c;
  c.adaptive = true;
  c.dt = 1e-3;
  c.dt_min = 1e-5;
  c.dt_max = 4e-3;
  TimeStepper s(c);
  // A target within one step is hit exactly; within two, in two equal steps.
  auto step = s.next_step(0.0, 1.0, {0.0007, 1.0});
  EXPECT_DOUBLE_EQ(step.dt, 0.0007);
  EXPECT_DOUBLE_EQ(step.target, 0.0007);
  step = s.next_step(0.0, 1.0, {0.0015, 1.0});
  EXPECT_DOUBLE_EQ(step.dt, 0.00075);
  EXPECT_LT(step.target, 0.0);
  // The limit and dt max cap the proposal; dt min floors it.
  EXPECT_DOUBLE_EQ(s.next_step(0.0, 2e-4, {1.0}).dt, 2e-4);
  EXPECT_DOUBLE_EQ(s.next_step(0.0, 1e-7, {1.0}).dt, 1e-5);
  // Growth: at most 2x a step, also after an error-free one; a landing step does not
  // slow the next.
  s.accepted({1e-3, 1e-3, -1}, 0.0, 2);
  EXPECT_DOUBLE_EQ(s.proposal(), 2e-3);
  s.accepted({1e-4, 2e-3, 0.5}, 0.0, 2);
  EXPECT_DOUBLE_EQ(s.proposal(), 4e-3);
  // A failed solve halves the step, an error of 8 (BDF2) shrinks it by 0.9 / 2.
  s.rejected(2e-3, std::numeric_limits<double>::infinity(), 2);
  EXPECT_DOUBLE_EQ(s.proposal(), 1e-3);
  s.rejected(2e-3, 8.0, 2);
  EXPECT_NEAR(s.proposal(), 2e-3 * 0.45, 1e-15);
  EXPECT_EQ(s.rejections(), 2);
  // Fixed steps ignore everything.
  StepControl fixed;
  fixed.dt = 1e-4;
  EXPECT_DOUBLE_EQ(TimeStepper(fixed).next_step(0.0, 1e-9, {1e-5}).dt, 1e-4);
}

namespace {

struct Integration {
  double max_error = 0;
  long steps = 0, rejected = 0;
  bool hit_target = false;
};

// y' = f(t) - lambda y with a Gaussian pulse f (the shape of a systolic inflow): adaptive
// or fixed steps to t = 1, the largest global error against a fine reference integral.
Integration integrate(int order, bool adaptive, double dt, double tolerance) {
  const double lambda = 5.0, target = 0.55;
  const auto f = [](double t) { return 40 * std::exp(-std::pow((t - 0.3) / 0.05, 2)); };
  // Exact: y(t) = int_0^t e^{-lambda (t - s)} f(s) ds, the Gaussian completed to a square.
  const double a = 0.05, centre = 0.3, m = centre + lambda * a * a / 2;
  const auto reference = [&](double t) {
    return 40 * std::exp(-lambda * t + (m * m - centre * centre) / (a * a)) * a * std::sqrt(M_PI) / 2 *
           (std::erf((t - m) / a) + std::erf(m / a));
  };
  StepControl c;
  c.adaptive = adaptive;
  c.order = order;
  c.dt = dt;
  c.dt_min = 1e-6;
  c.dt_max = 0.05;
  c.tolerance = tolerance;
  c.absolute_tolerance = tolerance;  // y is of order 1: as the solver scales by the largest |u|
  TimeStepper s(c);
  std::vector<double> ys = {0.0};
  double t = 0;
  Integration out;
  while (t < 1.0 - 1e-12) {
    const int p = order == 2 && ys.size() >= 2 ? 2 : 1;
    const auto step = s.next_step(t, 1.0, {target, 1.0});
    const double t1 = step.target >= 0 ? step.target : t + step.dt, h = t1 - t;
    const auto& past = s.history();
    const double y1 = ys.back(), y2 = ys.size() >= 2 ? ys[ys.size() - 2] : 0.0;
    const double y = bdf_step(p, t1, h, past.empty() ? h : past.back(), y1, y2, lambda, f);
    double error = 0;
    if (adaptive && static_cast<int>(ys.size()) >= p + 1) {
      std::vector<double> steps = {h};
      for (int k = 0; k < p; ++k) steps.push_back(past[past.size() - 1 - k]);
      const auto e = error_estimator(p, steps);
      double predicted = 0;
      for (int j = 0; j <= p; ++j) predicted += e.weights[j] * ys[ys.size() - 1 - j];
      error = s.error_norm(std::abs(e.factor * (y - predicted)), std::abs(y));
      if (error > 1 && h > c.dt_min) {
        s.rejected(h, error, p);
        ++out.rejected;
        continue;
      }
    }
    s.accepted(step, error, p);
    ys.push_back(y);
    t = t1;
    ++out.steps;
    out.hit_target = out.hit_target || t == target;
    if (std::abs(t - 0.3) < 0.2 || t == 1.0) out.max_error = std::max(out.max_error, std::abs(y - reference(t)));
  }
  return out;
}

}  // namespace

TEST(TimeStepper, AdaptiveStepsMeetTheToleranceWithFewerSteps) {
  // The peak of y is about 1.9; tolerance 1e-4 relative per step.
  for (int order : {1, 2}) {
    const Integration a = integrate(order, true, 1e-3, 1e-4);
    // Fixed steps with the same number of steps.
    const Integration same = integrate(order, false, 1.0 / a.steps, 0);
    std::printf("BDF%d adaptive: %ld steps (%ld rejected), max error %.3e; fixed with as many steps: %.3e\n", order,
                a.steps, a.rejected, a.max_error, same.max_error);
    EXPECT_TRUE(a.hit_target) << "BDF" << order;
    EXPECT_LT(a.max_error, same.max_error) << "BDF" << order;  // the steps went where the pulse is
    EXPECT_LT(a.max_error, order == 1 ? 0.05 : 0.01) << "BDF" << order;
  }
  // BDF2's error falls as dt^2: a quarter of the steps' error at half the step.
  const Integration coarse = integrate(2, false, 0.004, 0), fine = integrate(2, false, 0.002, 0);
  const double rate = std::log2(coarse.max_error / fine.max_error);
  std::printf("BDF2 fixed 4 ms -> 2 ms: max error %.3e -> %.3e, order %.2f\n", coarse.max_error, fine.max_error, rate);
  EXPECT_GT(rate, 1.8);
  EXPECT_LT(rate, 2.3);
}
