// Resistance and RCR outlets (issue 21) against their analytic answers on a straight
// pipe (tags wall 1, inlet 2, outlet 3; Poiseuille resistance R_pipe = 8 mu L / (pi R^4)):
//   - resistance R on the outlet, inlet pressure dp: steady Q = dp / (R_pipe + R), 2 %;
//   - RCR (Rp, C, Rd) under a step of the inlet pressure: Q relaxes to its final value with
//     tau = C Rd (Rp + R_pipe) / (Rp + R_pipe + Rd), 5 % (the pipe's own inertial time,
//     R^2 rho / (mu 5.78) = 0.017 s, is far below tau = 0.5 s).
// Steady Stokes-like flow (mu = 1 Pa s, Re far below 1) and the Laplacian viscous form, as
// in the Poiseuille tests; no backflow term (no inflow through the outlet).
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double radius = 0.01, length = 0.04, mu = 1.0, dp = 10.0;
const double r_pipe = 8 * mu * length / (M_PI * std::pow(radius, 4));

mesh::HexMesh pipe_mesh() { return outlet_test_pipe(); }

std::vector<std::string> common(double dt, double end) {
  return {"physics/density=1000", "physics/viscosity=" + std::to_string(mu), "physics/viscous term=laplacian",
          "boundary conditions/backflow beta=0", fmt::format("time/time step={}", dt),
          fmt::format("time/end time={}", end), "valve/motion=none", "boundary conditions/wall=wall",
          "linear solver/relative tolerance=1e-10", "output/every=100000", "output/checkpoint every=100000",
          fmt::format("boundary conditions/pressure=inlet: {}; outlet: 0", dp)};
}


}  // namespace

TEST(ResistanceOutlet, PipeFlowIsPressureOverTheSumOfResistances) {
  // R = R_pipe: half the flow of the pressure outlet, and the outlet's pressure dp / 2.
  const std::string out = scratch_folder("outlets-resistance");
  auto settings = common(5, 20);
  settings.push_back(fmt::format("boundary conditions/resistance=outlet: {:.17g}", r_pipe));
  const auto r = run_case(pipe_mesh(), settings, out);
  const double q = r.summary["boundaries"]["outlet"]["flow_rate"].get<double>();
  const double expected = dp / (r_pipe + r_pipe);
  std::printf("resistance outlet: Q %.6g vs dp / (R_pipe + R) %.6g m^3/s (%+.2f %%), outlet pressure %.4g Pa\n", q,
              expected, 100 * (q / expected - 1), r.summary["boundaries"]["outlet"]["mean_pressure"].get<double>());
  EXPECT_NEAR(q / expected, 1.0, 0.02);
  EXPECT_EQ(r.summary["boundaries"]["outlet"]["model"]["kind"], "resistance");
  EXPECT_NEAR(r.summary["boundaries"]["outlet"]["inflow_share"].get<double>(), 1.0, 1e-6);
}

TEST(RcrOutlet, StepResponseHasTheWindkesselTimeConstant) {
  const double r_p = r_pipe, r_d = 4 * r_pipe, tau = 0.5;
  const double c = tau * (r_p + r_pipe + r_d) / (r_d * (r_p + r_pipe));
  const double dt = 0.01, end = 9 * tau;
  const std::string out = scratch_folder("outlets-rcr");
  auto settings = common(dt, end);
  settings.push_back(fmt::format("boundary conditions/rcr=outlet: {:.17g}, {:.17g}, {:.17g}", r_p, c, r_d));
  const auto r = run_case(pipe_mesh(), settings, out);
  const auto t = monitor_column(out, "t"), q = monitor_column(out, "Q_outlet");
  // Q(t) = Q_end + (Q_0 - Q_end) e^{-t / tau}: the slope of log(Q - Q_end) over [0.1, 1.5] s,
  // Q_end the last step's (e^-9 of the amplitude left). BDF1 stretches tau by about dt / 2.
  const double q_end = q.back();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < 0.1 || t[i] > 1.5) continue;
    const double y = std::log(q[i] - q_end);
    sx += t[i], sy += y, sxx += t[i] * t[i], sxy += t[i] * y, ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), tau_h = -1 / slope;
  const double q_final = dp / (r_pipe + r_p + r_d);
  std::printf("RCR outlet: tau %.5g s vs C Rd (Rp + R_pipe) / (Rp + R_pipe + Rd) = %.5g s (%+.2f %%); final Q %.5g vs "
              "%.5g m^3/s (%+.2f %%); capacitor %.4g Pa\n",
              tau_h, tau, 100 * (tau_h / tau - 1), q_end, q_final, 100 * (q_end / q_final - 1),
              r.summary["boundaries"]["outlet"]["model"]["capacitor_pressure"].get<double>());
  EXPECT_NEAR(tau_h / tau, 1.0, 0.05);
  EXPECT_NEAR(q_end / q_final, 1.0, 0.02);
}

TEST(OutletModels, BadEntriesNameTheParameterAndTheValue) {
  const auto expect_error = [](const std::string& setting, const std::string& fragment) {
    auto settings = common(5, 5);
    settings.push_back(setting);
    try {
      run_case(pipe_mesh(), settings, scratch_folder("outlets-bad"));
      ADD_FAILURE() << setting << " was accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("boundary conditions/resistance=wall: 1e6", "'wall' is not a pressure boundary");
  expect_error("boundary conditions/resistance=outlet: 1e6x", "'1e6x' of boundary 'outlet' is not a number >= 0");
  expect_error("boundary conditions/rcr=outlet: 1e6, 1e-9", "boundary 'outlet' needs 3 values");
  expect_error("boundary conditions/rcr=outlt: 1e6, 1e-9, 1e7", "outlt");
}
