// Time integration of the circulation model: classical RK4 at a fixed step, beat by
// beat, until the state is periodic or for a set number of beats, with a clean stop
// (status "unstable") when the solution blows up.
#pragma once
#include <string>
#include <vector>

#include "solver/circulation/model.hpp"

namespace pulmo::circulation {

struct RunOptions {
  double dt = 1e-4;                  // time step [s]; the period must be a multiple of it
  long beats = 0;                    // > 0: exactly this many beats; 0: until periodic
  long max_beats = 200;              // cap when running until periodic
  double periodic_tolerance = 1e-6;  // largest relative change of a state over one beat
  bool adapt_substeps = true;        // split a step when Rmin makes the model stiff
};

// One beat sampled at every step: t from 0 to T (beat-relative, N + 1 samples).
struct BeatSamples {
  std::vector<double> t;
  std::vector<State> y;
};

enum class RunStatus { ok, unstable };

struct RunResult {
  RunStatus status = RunStatus::ok;
  std::string failure;         // why the run stopped, when unstable
  double failure_time = 0;     // absolute time of the failure [s]
  long beats = 0;              // beats completed
  bool periodic = false;       // the last beat's change is below the tolerance
  std::vector<double> beat_change;  // relative change of the state over each beat
  long steps_per_beat = 0;
  int substeps = 1;            // RK4 substeps per output step (1 unless Rmin is tiny)
  double volume_initial = 0;   // total blood volume at t = 0 [mL]
  double volume_drift = 0;     // max |V(t) - V(0)| / V(0) over every step
  BeatSamples last_beat;       // the last complete beat
  State final_state{};
  double wall_s = 0;           // wall time of the integration
};

// One classical RK4 step of size h from (t, y).
State rk4_step(const PreparedModel& m, double t, const State& y, double h);
// The same step with the pulmonary valve's flow set by a 3D domain, held over the step.
State rk4_step(const PreparedModel& m, double t, const State& y, double h, const ExternalFlows& external);

// Steps per beat for `dt`: T / dt rounded; InputError if T is not a multiple of dt.
long steps_per_beat(double period, double dt);

// Number of RK4 substeps that keeps h * stiffest_rate within RK4's stability interval.
int stable_substeps(const Model& m, double dt);

// Runs the model from `initial`. Never throws on blow-up: the result says unstable.
RunResult run(const Model& m, const State& initial, const RunOptions& options);

// Relative change between two states: max_i |a_i - b_i| / max(|b_i|, 1).
double relative_change(const State& a, const State& b);

// Why a state is not physical ("" when it is): a NaN or infinite value, a negative
// chamber volume, or a value beyond 1e8 in model units.
std::string unphysical(const State& y);

}  // namespace pulmo::circulation
