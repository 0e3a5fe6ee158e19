// Steady Poiseuille flow in a straight pipe: pressure-driven and
// flow-driven, centreline velocity and pressure drop within 2 % of
//   u(r) = dp (R^2 - r^2) / (4 mu L),   Q = pi R^4 dp / (8 mu L)
// on a moderate mesh, and the velocity error falling at Q1's second order under
// refinement. Large time steps reach steady state in a few steps (semi-implicit BDF1).
// The Laplacian viscous form is used: its natural outflow condition is satisfied by the
// developed profile exactly (the symmetric form's is not, see physics/viscous term).
#include <gtest/gtest.h>

#include <cmath>

#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double radius = 0.01, length = 0.04, mu = 1.0, dp = 10.0;

PipeSpec pipe(int core, int ring, int layers = 0) {
  PipeSpec s;
  s.radius = radius;
  s.length = length;
  s.core = core;
  s.ring = ring;
  s.layers = layers > 0 ? layers : 2 * core;  // cells of aspect ratio about 2 along the axis
  return s;
}

std::vector<std::string> common() {
  return {"physics/density=1000",
          "physics/viscosity=" + std::to_string(mu),
          "physics/viscous term=laplacian",
          // Backflow stabilisation acts on any inflow through a pressure boundary, the
          // inlet included (a loss of beta rho u_n^2): off for the analytic comparison.
          "boundary conditions/backflow beta=0",
          "time/time step=5",
          "time/end time=20",
          "valve/motion=none",
          "boundary conditions/wall=wall",
          "linear solver/relative tolerance=1e-10",
          "output/every=1000",
          "output/checkpoint every=1000"};
}

double exact_u(double r) { return dp / (4 * mu * length) * (radius * radius - r * r); }

struct Measures {
  double centre_u = 0, dp = 0, rms_error = 0;
};

// The pressure drop of the developed flow: the least-squares slope of p(z) over the
// nodes of the middle half of the pipe, times L (PSPG leaves a thin pressure boundary
// layer at the open ends, which a difference of end values would include).
double pressure_drop(const mesh::HexMesh& mesh, const std::vector<double>& sol) {
  double sz = 0, sp = 0, szz = 0, szp = 0;
  int n = 0;
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    const double z = mesh.points[i][2];
    if (z < 0.25 * length - 1e-12 || z > 0.75 * length + 1e-12) continue;
    const double p = sol[4 * i + 3];
    sz += z, sp += p, szz += z * z, szp += z * p, ++n;
  }
  const double slope = (n * szp - sz * sp) / (n * szz - sz * sz);
  return -slope * length;
}

Measures measure(const mesh::HexMesh& mesh, const std::vector<double>& sol) {
  Measures m;
  double p_in = 0, p_out = 0, err2 = 0;
  int n_in = 0, n_out = 0, n_mid = 0, n_centre = 0;
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    const auto& x = mesh.points[i];
    const double r = std::hypot(x[0], x[1]), w = sol[4 * i + 2];
    if (std::abs(x[2]) < 1e-12) p_in += sol[4 * i + 3], ++n_in;
    if (std::abs(x[2] - length) < 1e-12) p_out += sol[4 * i + 3], ++n_out;
    if (std::abs(x[2] - length / 2) < 1e-12) {
      err2 += std::pow(w - exact_u(r), 2);
      ++n_mid;
      if (r < 1e-12) m.centre_u += w, ++n_centre;
    }
  }
  m.centre_u /= n_centre;
  m.dp = pressure_drop(mesh, sol);
  (void)p_in, (void)p_out, (void)n_in, (void)n_out;
  m.rms_error = std::sqrt(err2 / n_mid) / exact_u(0);
  return m;
}

}  // namespace

TEST(FsiPoiseuille, PressureDrivenCentrelineVelocity) {
  auto settings = common();
  settings.push_back("boundary conditions/pressure=inlet: " + std::to_string(dp) + "; outlet: 0");
  const auto mesh = make_pipe(pipe(12, 4, 16));
  const auto r = run_case(mesh, settings, scratch_folder("poiseuille-p"));
  const auto m = measure(mesh, r.solution);
  const double umax = exact_u(0);
  std::printf("pressure-driven: centreline %.6g m/s vs %.6g (%.2f %%), rms error %.3g\n", m.centre_u, umax,
              100 * (m.centre_u / umax - 1), m.rms_error);
  EXPECT_NEAR(m.centre_u / umax, 1.0, 0.02);
  EXPECT_NEAR(m.dp / dp, 1.0, 0.02);
}

TEST(FsiPoiseuille, FlowDrivenPressureDrop) {
  const double q = M_PI * std::pow(radius, 4) * dp / (8 * mu * length);
  auto settings = common();
  settings.push_back("boundary conditions/flow=inlet: " + std::to_string(q));
  settings.push_back("boundary conditions/flow profile=developed");
  settings.push_back("boundary conditions/pressure=outlet: 0");
  const auto mesh = make_pipe(pipe(12, 4, 16));
  const auto r = run_case(mesh, settings, scratch_folder("poiseuille-q"));
  const auto m = measure(mesh, r.solution);
  std::printf("flow-driven: dp %.6g Pa vs %.6g (%.2f %%), centreline %.6g vs %.6g m/s\n", m.dp, dp,
              100 * (m.dp / dp - 1), m.centre_u, exact_u(0));
  EXPECT_NEAR(m.dp / dp, 1.0, 0.02);
  EXPECT_NEAR(m.centre_u / exact_u(0), 1.0, 0.02);
}

TEST(FsiPoiseuille, VelocityErrorFallsAtSecondOrder) {
  auto settings = common();
  settings.push_back("boundary conditions/pressure=inlet: " + std::to_string(dp) + "; outlet: 0");
  std::vector<double> errors;
  const int levels = std::getenv("PULMO_FSI_LONG") ? 3 : 2;  // the third level is a validation run
  for (int level = 0; level < levels; ++level) {
    const int n = 4 << level, m = 2 << level;
    const auto mesh = make_pipe(pipe(n, m));
    const auto r = run_case(mesh, settings, scratch_folder("poiseuille-rate"));
    errors.push_back(measure(mesh, r.solution).rms_error);
    std::printf("core %d ring %d: rms velocity error %.4g (relative to u_max)\n", n, m, errors.back());
  }
  for (size_t i = 1; i < errors.size(); ++i) {
    const double rate = std::log2(errors[i - 1] / errors[i]);
    std::printf("observed rate %.2f\n", rate);
    EXPECT_GT(rate, 1.7);
  }
}
