// Time steps of pulmo-fsi: the BDF schemes' variable-step coefficients, the local error
// estimate and the step controller of 'time/adaptive'. Pure functions and a small state
// machine: no PETSc, no MPI (tests/unit/fsi/time_stepper_test.cpp).
//
// BDF of order p on the steps dt_n = t_n - t_{n-1}, dt_{n-1}, with omega = dt_n / dt_{n-1}:
//   du/dt(t_n) ~ (a0 u^n + a1 u^{n-1} + a2 u^{n-2}) / dt_n,
//   BDF1: a0 = 1, a1 = -1, a2 = 0;
//   BDF2: a0 = (1 + 2 omega) / (1 + omega), a1 = -(1 + omega), a2 = omega^2 / (1 + omega),
// and the convecting velocity of the semi-implicit step, extrapolated to the same order:
//   BDF1: w = u^{n-1};  BDF2: w = (1 + omega) u^{n-1} - omega u^{n-2}.
// BDF2's first step of a run (no u^{n-2}) is a BDF1 step (the start-up).
//
// Local error (the Milne device of predictor-corrector codes, e.g. Gresho, Griffiths and
// Silvester 2008 for Navier-Stokes): the solution u^n against the polynomial extrapolation
// u_pred of the p+1 previous solutions; for a smooth solution both errors are multiples of
// the same derivative u^(p+1), so
//   u^n - u(t_n) ~ C / (C + D) (u^n - u_pred),
// C the scheme's error constant and D the predictor's on the actual steps.
#pragma once
#include <limits>
#include <string>
#include <vector>

namespace pulmo::fsi::time {

struct BdfCoefficients {
  double a0 = 1, a1 = -1, a2 = 0;  // time derivative
  double w1 = 1, w2 = 0;           // convecting velocity w = w1 u^{n-1} + w2 u^{n-2}
};
// order 1 or 2; dt_previous is unused for order 1.
BdfCoefficients bdf_coefficients(int order, double dt, double dt_previous);

// u_pred = sum_j weights[j] u^{n-1-j} (p+1 weights) and the factor C / (C + D).
struct ErrorEstimator {
  std::vector<double> weights;
  double factor = 0;
};
// steps: dt_n, dt_{n-1}, ..., at least p + 1 of them (the step being taken first).
ErrorEstimator error_estimator(int order, const std::vector<double>& steps);

struct StepControl {
  bool adaptive = false;
  int order = 1;                   // 1: BDF1, 2: BDF2
  double dt = 1e-4;                // the fixed step, and the adaptive run's first step [s]
  double dt_min = 2e-5, dt_max = 8e-4;
  double tolerance = 1e-3;         // relative to the largest |u| of the step
  double absolute_tolerance = 1e-4;  // [m/s]
  double courant_number = 0;       // max |u| dt / h of a step (0: no limit; applied by the solver)
  double max_growth = 2, safety = 0.9;
};

// The adaptive controller's state: the accepted steps and the next step's proposal. The
// limits that need the solver (valve, boundary data) come in through limit().
class TimeStepper {
 public:
  explicit TimeStepper(StepControl control);
  const StepControl& control() const { return control_; }
  // The step from t: the proposal, capped by `limit` (the valve's and the boundary data's),
  // dt max and dt min (`unlanded`), then shortened to land on the first of `targets` after t
  // (sorted): a target within one step is hit exactly, one within two steps is reached in
  // two equal steps (`dt`). Fixed steps: 'time/time step'.
  struct Step {
    double dt = 0, unlanded = 0;
    double target = -1;  // the target hit exactly (then t = target), or -1
  };
  Step next_step(double t, double limit, const std::vector<double>& targets) const;
  // The error norm of a step (<= 1: accepted) from the size of its velocities' error
  // estimate (root mean square) and the largest |u^n|.
  double error_norm(double error, double max_velocity) const;
  // A rejected step of size dt and BDF order p with error norm `error` (infinite: a failed
  // solve): the proposal shrinks (halved for a failed solve), to at most `cap`.
  void rejected(double dt, double error, int order, double cap = std::numeric_limits<double>::infinity());
  // An accepted step with error norm `error` (0 or negative: none estimated). The next
  // proposal grows at most max growth times the step before its landing, so that a step
  // shortened to hit a target does not slow the steps after it; a growth below 1.2 is not
  // taken (each new dt costs a preconditioner and a low-rank term sooner or later).
  void accepted(const Step& step, double error, int order);
  // The accepted steps, the latest last (checkpointed for an exact restart).
  const std::vector<double>& history() const { return steps_; }
  double proposal() const { return proposal_; }
  void restore(std::vector<double> steps, double proposal);
  long rejections() const { return rejections_; }

 private:
  // safety (1 / error)^(1/(p+1)), between 0.1 and max growth.
  double factor(double error, int order) const;
  StepControl control_;
  std::vector<double> steps_;
  double proposal_ = 0;
  long rejections_ = 0;
};

}  // namespace pulmo::fsi::time
