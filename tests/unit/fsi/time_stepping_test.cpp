// Adaptive steps and BDF2 in pulmo-fsi's time loop, on a pipe with a pulsatile pressure
// drop and a valve disc that opens instantaneously (the thesis's Scenario Trial):
//   - the adaptive BDF2 run lands on the valve instants and on every output time, and its
//     outlet flow at the output times matches a fixed-step BDF2 run 4 times finer than its
//     mean step, with the same tau_M time scale (2 % of the peak flow; measured 0.16 % at 8
//     times finer), in less than a third of its steps;
//   - a run stopped at an output time and restarted from its checkpoint ends where the
//     uninterrupted run ends (the dt sequence, the controller and u^{n-2}, u^{n-3} are in
//     the checkpoint): difference 0 to round-off;
//   - monitor.csv's dt column sums to the simulated time;
//   - 'time/courant number' bounds every step's Courant number and restarts exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <fmt/format.h>

#include "solver/fsi/fsi_parameters.hpp"
#include "support/disc_valve.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double t_open = 0.004, t_close = 0.021, t_end = 0.03, interval = 0.005;

std::vector<std::string> settings(double end_time) {
  return {fmt::format("time/end time={:.17g}", end_time),
          "valve/motion=instantaneous",
          fmt::format("valve/opening time={}", t_open),
          fmt::format("valve/closing time={}", t_close),
          "valve/resistance=1e3",
          "valve/half thickness=2e-3",
          "boundary conditions/wall=wall",
          "boundary conditions/pressure=inlet: 50*sin(pi*t/0.03); outlet: 0",
          "linear solver/relative tolerance=1e-10",
          // Independent of where a run segment starts: the restart check compares bits.
          "linear solver/preconditioner rebuild every=1",
          "linear solver/extrapolated initial guess=false",
          fmt::format("output/interval={}", interval),
          "output/checkpoint every=100000"};
}

std::vector<std::string> with(std::vector<std::string> s, const std::vector<std::string>& more) {
  s.insert(s.end(), more.begin(), more.end());
  return s;
}

const std::vector<std::string> adaptive_bdf2 = {"time/scheme=bdf2", "time/adaptive=true", "time/time step=2e-4",
                                                "time/dt max=4e-3", "time/tolerance=2e-3"};

// Q_outlet at time `at` (an exact row of the monitor).
double flow_at(const std::string& folder, double at) {
  const auto t = monitor_column(folder, "t"), q = monitor_column(folder, "Q_outlet");
  for (size_t i = 0; i < t.size(); ++i)
    if (std::abs(t[i] - at) < 1e-9 * at) return q[i];  // fixed steps: t0 + n dt
  throw std::runtime_error(folder + "/monitor.csv has no row at t = " + std::to_string(at));
}

}  // namespace

TEST(TimeStepping, AdaptiveBdf2LandsOnEventsAndMatchesFineFixedSteps) {
  const auto mesh = make_pipe(valve_test_pipe());
  const std::string folder = scratch_folder("time-stepping");
  const auto adaptive = run_case(mesh, with(settings(t_end), adaptive_bdf2), folder + "/adaptive", flat_disc_valve());
  const long steps = adaptive.summary["steps"].get<long>();
  const auto t = monitor_column(folder + "/adaptive", "t"), dt = monitor_column(folder + "/adaptive", "dt");
  // Lands: on the valve instants and every output time, exactly.
  for (double at : {t_open, t_close, 0.005, 0.01, 0.015, 0.02, 0.025, t_end})
    EXPECT_TRUE(std::any_of(t.begin(), t.end(), [&](double s) { return std::abs(s - at) < 1e-15; })) << at;
  EXPECT_NEAR(std::accumulate(dt.begin(), dt.end(), 0.0), t_end, 1e-14);
  const double mean_dt = t_end / static_cast<double>(steps);
  const double outputs = t_end / interval;  // the fixed steps land on the output times too
  const double fine_dt = t_end / (outputs * std::ceil(4 * t_end / mean_dt / outputs));
  // tau_M's time scale as the adaptive run's (its first step): the same stabilised operator.
  const auto fixed = run_case(mesh,
                              with(settings(t_end), {"time/scheme=bdf2", fmt::format("time/time step={:.17g}", fine_dt),
                                                     "stabilisation/tau time step=2e-4"}),
                              folder + "/fixed", flat_disc_valve());
  double peak = 0, worst = 0;
  for (double at = interval; at <= t_end + 1e-12; at += interval) {
    const double qa = flow_at(folder + "/adaptive", at), qf = flow_at(folder + "/fixed", at);
    peak = std::max(peak, std::abs(qf));
    worst = std::max(worst, std::abs(qa - qf));
  }
  const auto& ts = adaptive.summary["time_stepping"];
  std::printf("adaptive BDF2: %ld steps (%ld rejected, dt %.3g .. %.3g s) against %ld fixed steps of %.3g s: outlet "
              "flow at the output times within %.3g %% of the peak\n",
              steps, ts["rejected_steps"].get<long>(), ts["dt_smallest"].get<double>(), ts["dt_largest"].get<double>(),
              fixed.summary["steps"].get<long>(), fine_dt, 100 * worst / peak);
  EXPECT_LT(worst / peak, 0.02);
  EXPECT_LT(steps, fixed.summary["steps"].get<long>() / 3);
}

TEST(TimeStepping, AdaptiveBdf2RestartsExactly) {
  const auto mesh = make_pipe(valve_test_pipe());
  const std::string folder = scratch_folder("time-stepping-restart");
  const auto whole = run_case(mesh, with(settings(t_end), adaptive_bdf2), folder + "/whole", flat_disc_valve());
  // The first part ends on the output time 0.015, where the whole run lands too.
  run_case(mesh, with(settings(0.015), adaptive_bdf2), folder + "/first", flat_disc_valve());
  const auto second = run_case(mesh, with(settings(t_end), adaptive_bdf2), folder + "/second", flat_disc_valve(), "", folder + "/first");
  EXPECT_EQ(second.summary["steps"].get<long>(), whole.summary["steps"].get<long>());
  const double diff = max_relative_difference(second.solution, whole.solution);
  std::printf("restart at t = 0.015 s: %ld steps in all, max |restarted - whole| / max |whole| = %.3g\n",
              second.summary["steps"].get<long>(), diff);
  EXPECT_LE(diff, 1e-13);
}


TEST(TimeStepping, AnUnconvergedSolveIsARejectedStep) {
  // GMRES limited to 40 iterations at the 1e-10 tolerance, no valve: the steps above about
  // 1 ms need more and are recomputed shorter (whose mass-dominated systems converge in
  // fewer iterations), so the run ends with every accepted step converged and the
  // rejections counted. (With the valve the step at its opening needs 51 iterations at any
  // dt: there a failed solve is the convergence policy's, at dt min.)
  const auto mesh = make_pipe(valve_test_pipe());
  const std::string folder = scratch_folder("time-stepping-unconverged");
  const auto r = run_case(mesh, with(settings(t_end), with(adaptive_bdf2, {"linear solver/max iterations=40",
                                                                            "linear solver/fail on no convergence=true",
                                                                            "valve/motion=none"})),
                          folder + "/run");
  const auto& ts = r.summary["time_stepping"];
  const auto converged = monitor_column(folder + "/run", "converged");
  std::printf("GMRES at most 40 iterations: %ld steps, %ld rejected, dt %.3g .. %.3g s\n", r.summary["steps"].get<long>(),
              ts["rejected_steps"].get<long>(), ts["dt_smallest"].get<double>(), ts["dt_largest"].get<double>());
  EXPECT_GT(ts["rejected_steps"].get<long>(), 0);
  EXPECT_EQ(r.summary["unconverged_steps"].get<long>(), 0);
  EXPECT_TRUE(std::all_of(converged.begin(), converged.end(), [](double c) { return c == 1.0; }));
}

namespace {

// The smallest and largest over the pipe's nodes of the shortest edge at a node [m].
std::pair<double, double> edge_range(const mesh::HexMesh& mesh) {
  const auto h = mesh::shortest_edge_at_nodes(mesh);
  const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
  return {*lo, *hi};
}

// Per step n >= 2: dt_n max|u^{n-1}| / h, the Courant number of step n on edges of length h
// with the velocity its limit saw (the step before).
std::vector<double> courant_numbers(const std::string& folder, double h) {
  const auto dt = monitor_column(folder, "dt"), u = monitor_column(folder, "u_max");
  std::vector<double> c;
  for (size_t n = 1; n < dt.size(); ++n) c.push_back(dt[n] * u[n - 1] / h);
  return c;
}

}  // namespace

TEST(TimeStepping, TheCourantLimitBoundsEveryStepAndRestartsExactly) {
  // 'time/courant number' C caps dt_n at C / max_i |u_i| / h_i (u of step n-1, h_i the
  // shortest edge at node i), so every step has dt_n max|u| / h_max <= C, and a step the
  // limit set has dt_n max|u| / h_min >= C (h_min, h_max: the extremes of h_i). C: half the largest Courant number (on h_max)
  // that the unlimited run reaches, so that the limit binds.
  const auto mesh = make_pipe(valve_test_pipe());
  const auto [h_min, h_max] = edge_range(mesh);
  const std::string folder = scratch_folder("time-stepping-courant");
  const auto free = run_case(mesh, with(settings(t_end), adaptive_bdf2), folder + "/free", flat_disc_valve());
  const auto free_c = courant_numbers(folder + "/free", h_max);
  const double courant = 0.5 * *std::max_element(free_c.begin(), free_c.end());
  const std::string limit = fmt::format("time/courant number={:.17g}", courant);
  const auto limited_settings = with(with(settings(t_end), adaptive_bdf2), {limit});
  const auto limited = run_case(mesh, limited_settings, folder + "/limited", flat_disc_valve());
  const auto on_h_max = courant_numbers(folder + "/limited", h_max), on_h_min = courant_numbers(folder + "/limited", h_min);
  const long bound = std::count_if(on_h_min.begin(), on_h_min.end(), [&](double c) { return c >= courant * (1 - 1e-9); });
  std::printf("Courant number %.3g (edges %.3g .. %.3g mm): %ld steps against %ld unlimited; dt max|u| / h_max at most "
              "%.4g; %ld steps at the limit\n",
              courant, 1e3 * h_min, 1e3 * h_max, limited.summary["steps"].get<long>(), free.summary["steps"].get<long>(),
              *std::max_element(on_h_max.begin(), on_h_max.end()), bound);
  EXPECT_LE(*std::max_element(on_h_max.begin(), on_h_max.end()), courant * (1 + 1e-9));
  EXPECT_GT(bound, 0);
  EXPECT_GT(limited.summary["steps"].get<long>(), free.summary["steps"].get<long>());
  // Restart at an output time: the limit reads the restored solution.
  run_case(mesh, with(with(settings(0.015), adaptive_bdf2), {limit}), folder + "/first", flat_disc_valve());
  const auto second = run_case(mesh, limited_settings, folder + "/second", flat_disc_valve(), "", folder + "/first");
  EXPECT_EQ(second.summary["steps"].get<long>(), limited.summary["steps"].get<long>());
  const double diff = max_relative_difference(second.solution, limited.solution);
  std::printf("restart at t = 0.015 s with the limit: max |restarted - whole| / max |whole| = %.3g\n", diff);
  EXPECT_LE(diff, 1e-13);
}

TEST(TimeStepping, TheFullFsiPresetReadsAsItsValidationRanIt) {
  // presets/adaptive-full-fsi.prm, read after the thesis parameters as adaptive_steps.sh
  // passes it: every key exists (a typo is an InputError), BDF2 with the Courant limit, and
  // steps no shorter than the thesis's fixed one (the implicit coupling's floor).
  pulmo::Parameters prm;
  declare_fsi_parameters(prm);
  prm.read_file(std::string(PULMO_SOURCE_DIR) + "/data/defaults/fsi.thesis.prm");
  prm.read_file(std::string(PULMO_SOURCE_DIR) + "/solver/fsi/presets/adaptive-full-fsi.prm");
  EXPECT_TRUE(prm.get_bool("time/adaptive"));
  EXPECT_EQ(prm.get_text("time/scheme"), "bdf2");
  EXPECT_EQ(prm.get_real("time/courant number"), 1.0);
  EXPECT_EQ(prm.get_real("time/dt min"), prm.get_real("time/time step"));
  EXPECT_LE(prm.get_real("time/time step"), prm.get_real("time/dt max"));
}
