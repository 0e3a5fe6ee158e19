// The implicit-velocity valve coupling ('valve/coupling' = implicit) on a mesh: a
// flat resistive disc across a pipe whose opening field is a uniform downstream
// translation g, so that the valve is a piston. With the leaflet velocity in the resistive
// term (eta > 0) and almost no valve mass, the fluid can only pass by moving the disc, and
// the force balance makes the disc move with the fluid it blocks: eta c' g_z equals the
// mean velocity through the pipe up to the leak through the layer (about dp eps / R) and
// the wall's boundary layer (15 % allowed; 3 % measured on this mesh). The explicit
// coupling (Algorithm 1, the force of step n-1) cannot carry that stiff feedback with the
// same parameters: it bangs between the bounds, or the run stops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "pipeline/errors.hpp"
#include "pipeline/table.hpp"
#include "support/disc_valve.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double pipe_radius = 0.01, g_z = 0.006, eta = 0.5;

std::vector<std::string> settings(const std::string& coupling) {
  return {"time/time step=1e-3",
          "time/end time=0.02",
          "valve/motion=full-fsi",
          "valve/coupling=" + coupling,
          "valve/velocity fraction=0.5",
          "valve/density factor=0.01",
          "valve/valve damping=0",
          "valve/elasticity=0",
          "valve/resistance=1e3",
          "valve/half thickness=2e-3",
          "boundary conditions/wall=wall",
          "boundary conditions/pressure=inlet: 20; outlet: 0",
          "linear solver/relative tolerance=1e-10",
          "output/every=1000",
          "output/checkpoint every=1000"};
}

mesh::HexMesh pipe() {
  PipeSpec spec;
  spec.radius = pipe_radius;
  spec.length = 0.04;
  spec.core = 4;
  spec.ring = 2;
  spec.layers = 16;
  return make_pipe(spec);
}

}  // namespace

TEST(FsiImplicitCoupling, ThePistonValveMovesWithTheFluid) {
  if (!riis::have_valve_library()) GTEST_SKIP() << "pulmo-fsi built without the valve library";
  const std::string folder = scratch_folder("implicit-coupling");
  const auto implicit = run_case(pipe(), settings("implicit"), folder + "/implicit", flat_disc_valve(g_z));
  const auto monitor = pulmo::read_csv(folder + "/implicit/monitor.csv");
  const auto& c = monitor.column("c");
  const auto& v = monitor.column("dc_dt");
  const auto& q = monitor.column("Q_outlet");
  const auto& df = monitor.column("ode_dF_dv");
  const double area = M_PI * pipe_radius * pipe_radius;
  int moving = 0;
  for (size_t n = 1; n < c.size(); ++n) {
    EXPECT_GE(v[n], 0.0) << "step " << n << ": the disc moved upstream under a downstream jump";
    if (!(c[n] > 0 && c[n] < 1)) continue;
    ++moving;
    EXPECT_LT(df[n], 0.0) << "step " << n << ": the fluid does not resist the disc's motion";
    const double piston = eta * v[n] * g_z, mean = q[n] / area;
    std::printf("t = %.3f s: c = %.4f, eta c' g_z = %.4g m/s, Q/A = %.4g m/s, dF/dc' = %.3g N s\n",
                monitor.column("t")[n], c[n], piston, mean, df[n]);
    EXPECT_NEAR(mean / piston, 1.0, 0.15) << "step " << n;
  }
  EXPECT_GE(moving, 10);
  EXPECT_GT(implicit.summary["valve_events"].size(), 0u);

  // The explicit coupling, the same valve: it bangs between the bounds (c goes up, down,
  // up again, or jumps by more than half its range in one step), or the run stops.
  bool stopped = false;
  try {
    run_case(pipe(), settings("explicit"), folder + "/explicit", flat_disc_valve(g_z));
  } catch (const std::runtime_error&) {
    stopped = true;
  }
  if (!stopped) {
    const auto explicit_monitor = pulmo::read_csv(folder + "/explicit/monitor.csv");
    const auto& ce = explicit_monitor.column("c");
    int reversals = 0, last_direction = 0;
    double largest_jump = 0;
    for (size_t n = 1; n < ce.size(); ++n) {
      const double d = ce[n] - ce[n - 1];
      largest_jump = std::max(largest_jump, std::abs(d));
      const int direction = d > 0 ? 1 : (d < 0 ? -1 : 0);
      if (direction != 0 && last_direction != 0 && direction != last_direction) ++reversals;
      if (direction != 0) last_direction = direction;
    }
    std::printf("explicit coupling: %d reversals of c, largest one-step change %.3f\n", reversals, largest_jump);
    EXPECT_TRUE(reversals >= 1 || largest_jump > 0.5) << "the explicit coupling carried the stiff fluid feedback";
  }
}

// 'valve/open fraction' f: the surface moves by f g per unit c, so the piston's velocity is
// eta c' f g_z (the same 15 % as above), and the valve's c = 1 is the disc moved by f g.
TEST(FsiImplicitCoupling, TheOpenFractionScalesTheLeafletVelocity) {
  if (!riis::have_valve_library()) GTEST_SKIP() << "pulmo-fsi built without the valve library";
  const std::string folder = scratch_folder("implicit-coupling-fraction");
  constexpr double f = 0.5;
  auto s = settings("implicit");
  s.push_back("valve/open fraction=0.5");
  run_case(pipe(), s, folder + "/run", flat_disc_valve(g_z));
  const auto monitor = pulmo::read_csv(folder + "/run/monitor.csv");
  const auto& c = monitor.column("c");
  const auto& v = monitor.column("dc_dt");
  const auto& q = monitor.column("Q_outlet");
  int moving = 0;
  for (size_t n = 1; n < c.size(); ++n) {
    if (!(c[n] > 0 && c[n] < 1)) continue;
    ++moving;
    EXPECT_NEAR(q[n] / (M_PI * pipe_radius * pipe_radius) / (eta * v[n] * f * g_z), 1.0, 0.15) << "step " << n;
  }
  EXPECT_GE(moving, 10);
}

// The initial guesses of the implicit coupling ('linear solver/extrapolated initial guess'):
// x0 from the extrapolated solution less c' x1, x1 from the line through the last two x1.
// They save iterations while the piston moves (measured: x0 24.9 against 37.6 a step, x1
// 19.5 against 22.5; both solves at 1e-10, so the solutions are the same to the tolerance:
// c within 1e-6, measured 4e-12), and a run stopped while the valve moves and
// restarted from its checkpoint repeats the run that wrote the same checkpoint without
// stopping (a checkpoint forgets the guesses in both).
TEST(FsiImplicitCoupling, TheInitialGuessesSaveIterationsAndRestartExactly) {
  if (!riis::have_valve_library()) GTEST_SKIP() << "pulmo-fsi built without the valve library";
  const std::string folder = scratch_folder("implicit-coupling-guesses");
  auto s = settings("implicit");
  s.insert(s.end(), {"valve/velocity solve tolerance=1e-10", "linear solver/preconditioner rebuild every=1",
                     "output/checkpoint every=10"});
  auto plain = s;
  plain.push_back("linear solver/extrapolated initial guess=false");
  const auto guessed = run_case(pipe(), s, folder + "/guessed", flat_disc_valve(g_z));
  run_case(pipe(), plain, folder + "/plain", flat_disc_valve(g_z));
  const auto monitor_g = pulmo::read_csv(folder + "/guessed/monitor.csv");
  const auto monitor_p = pulmo::read_csv(folder + "/plain/monitor.csv");
  const auto& c = monitor_g.column("c");
  const auto& dc_dt = monitor_g.column("dc_dt");
  double its_g = 0, its_p = 0, x1_g = 0, x1_p = 0, c_gap = 0;
  int moving = 0;
  for (size_t n = 0; n < c.size(); ++n) {
    c_gap = std::max(c_gap, std::abs(c[n] - monitor_p.column("c")[n]));
    if (n == 0 || dc_dt[n] == 0 || dc_dt[n - 1] == 0) continue;
    ++moving;  // a moving step after a moving step: both guesses apply
    its_g += monitor_g.column("krylov_its")[n];
    its_p += monitor_p.column("krylov_its")[n];
    x1_g += monitor_g.column("x1_its")[n];
    x1_p += monitor_p.column("x1_its")[n];
  }
  std::printf("%d moving steps: x0 %.1f against %.1f GMRES iterations a step, x1 %.1f against %.1f; c within %.2g\n",
              moving, its_g / moving, its_p / moving, x1_g / moving, x1_p / moving, c_gap);
  EXPECT_GE(moving, 5);
  EXPECT_LT(its_g, 0.8 * its_p) << "x0's guess saves no iterations";  // measured 0.66
  EXPECT_LT(x1_g, 0.95 * x1_p) << "x1's guess saves no iterations";  // measured 0.87 (0.78 on patient-a at 1e-4)
  EXPECT_LT(c_gap, 1e-6);

  // Stopped at 0.01 s (step 10, its checkpoint), while the piston moves, and restarted.
  auto first = s;
  first.push_back("time/end time=0.01");
  run_case(pipe(), first, folder + "/first", flat_disc_valve(g_z));
  const auto second = run_case(pipe(), s, folder + "/second", flat_disc_valve(g_z), "", folder + "/first");
  const auto& t = monitor_g.column("t");
  const size_t at = std::find_if(t.begin(), t.end(), [](double v) { return std::abs(v - 0.01) < 1e-9; }) - t.begin();
  ASSERT_LT(at, t.size());
  EXPECT_GT(c[at], 0.0);
  EXPECT_LT(c[at], 1.0) << "the valve does not move at the restart";
  const double diff = max_relative_difference(second.solution, guessed.solution);
  std::printf("restart at t = 0.01 s (c = %.4f): max |restarted - whole| / max |whole| = %.3g\n", c[at], diff);
  EXPECT_LE(diff, 1e-13);
}
