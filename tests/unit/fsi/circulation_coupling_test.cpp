// Two-way 3D-0D coupling (issue 23) on a straight pipe (tags wall 1, inlet 2, outlet 3;
// Poiseuille resistance R_pipe = 8 mu L / (pi R^4)):
//   - RC discharge: the 0D right ventricle as a constant compliance C = 1/E (EA = 0, the
//     tricuspid shut), emptying through the pipe and a resistance outlet R into veins
//     held at 0 (C_VEN huge): V_RV(t) = V_0 e^{-t/tau}, tau = (R_pipe + R) C, within 3 %;
//   - the closed loop (regazzoni2020 from its limit cycle) through the pipe for two beats:
//     the blood volume conserved to 1e-8 at GMRES tolerance 1e-10, the 3D inflow is what
//     the ventricle lost to the pipe, V_RV's change over the second beat below the first's
//     (the pipe has no valve: it regurgitates in diastole, and the loop settles to a new
//     periodic state);
//   - restart: the two beats resumed from the first beat's checkpoint end where the
//     uninterrupted run does (the 0D state to 1e-9);
//   - an RCR outlet at p_VEN,PUL: its capacitor's blood counted, the volume kept to 1e-8;
//   - bad parameters name what is wrong.
// Stokes-like flow (mu = 1 Pa s) as in the outlet tests, the Laplacian viscous form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "pipeline/log.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double radius = 0.01, length = 0.04, pa_per_mmhg = 133.322, m3_per_ml = 1e-6;

mesh::HexMesh pipe_mesh() { return outlet_test_pipe(); }

double pipe_resistance(double mu) { return 8 * mu * length / (M_PI * std::pow(radius, 4)); }

std::vector<std::string> coupled(double mu, double dt, double end, const std::string& circulation_prm,
                                 const std::string& outlet_source) {
  return {"physics/density=1000", fmt::format("physics/viscosity={}", mu), "physics/viscous term=laplacian",
          "boundary conditions/backflow beta=0", fmt::format("time/time step={}", dt),
          fmt::format("time/end time={}", end), "valve/motion=none", "boundary conditions/wall=wall",
          "linear solver/relative tolerance=1e-10", "output/every=100000", "output/checkpoint every=100000",
          "circulation/coupling=two-way", "circulation/parameter file=" + circulation_prm,
          "boundary conditions/pressure=inlet: p_RV; outlet: " + outlet_source};
}

std::string write_file(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}


// The closed loop's 0D model: regazzoni2020 as published (an empty file over its defaults).
std::string loop_prm(const std::string& folder) {
  return write_file(folder + "/loop.prm", "# regazzoni2020 defaults\n");
}

}  // namespace

TEST(TwoWayCoupling, RcDischargeThroughThePipeHasTheTimeConstantOfItsResistances) {
  const double mu = 1.0, r_pipe = pipe_resistance(mu), r_out = r_pipe, tau = 0.5, v0 = 20;
  const double compliance = tau / (r_pipe + r_out);                      // m^3/Pa
  const double elastance = 1 / compliance * m3_per_ml / pa_per_mmhg;     // mmHg/mL
  const std::string out = scratch_folder("coupling-rc");
  const std::string prm = write_file(out + "/rc.prm", fmt::format(R"(# a compliance chamber: the RV at constant elastance, its inflow shut
subsection chambers
  subsection RV
    set EA = 0
    set EB = {:.17g}
    set V0 = 0
  end
end
subsection valves
  subsection tricuspid
    set Rmin = 1e12
    set Rmax = 1e12
  end
end
subsection circuits
  subsection pulmonary
    set C_VEN = 1e7
  end
end
subsection initial
  set V_RV = {}
  set p_VEN_PUL = 0
end
)", elastance, v0));
  const double dt = 0.005, end = 3 * tau;
  auto settings = coupled(mu, dt, end, prm, "p_VEN_PUL");
  settings.push_back("circulation/initial state=parameters");
  settings.push_back(fmt::format("boundary conditions/resistance=outlet: {:.17g}", r_out));
  const auto r = run_case(pipe_mesh(), settings, out + "/run");
  const auto t = monitor_column(out + "/run", "t"), v = monitor_column(out + "/run", "0d_V_RV");
  // V = V_0 e^{-t / tau}: the slope of log V over [0.1, 1.5] s (the pipe's own inertial
  // time, R^2 rho / (5.78 mu) = 0.017 s, is far below tau). The coupled BDF1 step
  // stretches tau by about dt / 2 = 0.5 %.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < 0.1 || t[i] > 1.5) continue;
    const double y = std::log(v[i]);
    sx += t[i], sy += y, sxx += t[i] * t[i], sxy += t[i] * y, ++n;
  }
  const double tau_h = -1 / ((n * sxy - sx * sy) / (n * sxx - sx * sx));
  const auto& c = r.summary["circulation"];
  std::printf("RC discharge: tau %.5g s vs (R_pipe + R) C = %.5g s (%+.2f %%); V_RV %.4g -> %.4g mL; volume drift "
              "%.3g; p_RV linearisation error %.3g mmHg\n",
              tau_h, tau, 100 * (tau_h / tau - 1), v0, v.back(), c["volume_drift_max"].get<double>(),
              c["p_RV_linearisation_error_max_mmHg"].get<double>());
  EXPECT_NEAR(tau_h / tau, 1.0, 0.03);
  EXPECT_LT(c["volume_drift_max"].get<double>(), 1e-8);
  EXPECT_EQ(r.summary["unconverged_steps"].get<long>(), 0);
}

TEST(TwoWayCoupling, ClosedLoopConservesBloodAndRestartsExactly) {
  const double mu = 1.0, dt = 0.004, period = 0.8;
  const std::string out = scratch_folder("coupling-loop");
  const std::string prm = loop_prm(out);
  auto settings = coupled(mu, dt, period, prm, "p_AR_PUL");
  settings.push_back("output/checkpoint every=200");
  auto two_beats = settings;
  two_beats.push_back("circulation/cycles=2");
  const auto whole = run_case(pipe_mesh(), two_beats, out + "/whole");
  const auto& c = whole.summary["circulation"];
  const auto t = monitor_column(out + "/whole", "t"), q_in = monitor_column(out + "/whole", "Q_inlet");
  double inflow = 0;
  for (double q : q_in) inflow += -q / m3_per_ml * dt;  // BDF1: the step's flow over the step
  const auto& beats = c["beats"];
  ASSERT_EQ(beats.size(), 2u);
  const double dv1 = beats[0]["V_RV_change_mL"].get<double>(), dv2 = beats[1]["V_RV_change_mL"].get<double>();
  std::printf("closed loop, two beats: volume drift %.3g of %.1f mL; ejected %.4g mL = 3D inflow %.4g mL; V_RV "
              "change %.4g then %.4g mL; p_RV max %.2f, p_AR_PUL max %.2f mmHg\n",
              c["volume_drift_max"].get<double>(), c["blood_volume_mL"].get<double>(),
              c["ejected_volume_mL"].get<double>(), inflow, dv1, dv2, c["p_RV_max_mmHg"].get<double>(),
              c["p_AR_PUL_max_mmHg"].get<double>());
  EXPECT_EQ(t.size(), 400u);
  EXPECT_LT(c["volume_drift_max"].get<double>(), 1e-8);
  EXPECT_NEAR(c["ejected_volume_mL"].get<double>(), inflow, 1e-9 * std::abs(inflow));
  EXPECT_LT(std::abs(dv2), std::abs(dv1));
  EXPECT_EQ(whole.summary["unconverged_steps"].get<long>(), 0);

  // The first beat alone, then the second from its checkpoint.
  run_case(pipe_mesh(), settings, out + "/first");
  const auto resumed = run_case(pipe_mesh(), two_beats, out + "/second", {}, "", out + "/first");
  const auto& a = whole.summary["circulation"]["final_state"];
  const auto& b = resumed.summary["circulation"]["final_state"];
  double worst = 0;
  for (auto it = a.begin(); it != a.end(); ++it)
    worst = std::max(worst, std::abs(it.value().get<double>() - b[it.key()].get<double>()) /
                                std::max(1.0, std::abs(it.value().get<double>())));
  std::printf("restart after beat 1: largest relative difference of the final 0D state %.3g\n", worst);
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(resumed.summary["circulation"]["beats"].size(), 2u);
  EXPECT_NEAR(resumed.summary["circulation"]["volume_drift_max"].get<double>(), c["volume_drift_max"].get<double>(),
              1e-12);
}

TEST(TwoWayCoupling, RcrOutletFillsTheVeinsAndKeepsTheBloodVolume) {
  // An RCR outlet at p_VEN,PUL (the arterial compartment's place): the blood it stores,
  // C P_C, is counted, and what leaves it, P_C / Rd, fills C_VEN,PUL.
  const double mu = 1.0, r = 3.3e6, c = 7.5e-8, dt = 0.004;
  const std::string out = scratch_folder("coupling-rcr");
  auto settings = coupled(mu, dt, 0.4, loop_prm(out), "p_VEN_PUL");
  settings.push_back(fmt::format("boundary conditions/rcr=outlet: {:.17g}, {:.17g}, {:.17g}", 0.1 * r, c, 0.9 * r));
  const auto result = run_case(pipe_mesh(), settings, out + "/run");
  const auto& k = result.summary["circulation"];
  const double stored = c * result.summary["boundaries"]["outlet"]["model"]["capacitor_pressure"].get<double>() / m3_per_ml;
  const auto venous = monitor_column(out + "/run", "0d_Q_venous");
  std::printf("RCR outlet, two-way: volume drift %.3g of %.1f mL with %.2f mL in the capacitor; ejected %.4g mL, "
              "largest venous inflow %.4g mL/s\n",
              k["volume_drift_max"].get<double>(), k["blood_volume_mL"].get<double>(), stored,
              k["ejected_volume_mL"].get<double>(), *std::max_element(venous.begin(), venous.end()));
  EXPECT_GT(stored, 1.0);
  EXPECT_GT(*std::max_element(venous.begin(), venous.end()), 1.0);
  EXPECT_LT(k["volume_drift_max"].get<double>(), 1e-8);
  EXPECT_EQ(result.summary["unconverged_steps"].get<long>(), 0);
}

TEST(TwoWayCoupling, BadParametersNameTheProblem) {
  const std::string out = scratch_folder("coupling-bad");
  const std::string prm = loop_prm(out);
  const auto expect_error = [&](std::vector<std::string> settings, const std::string& fragment) {
    try {
      run_case(pipe_mesh(), settings, out + "/run");
      ADD_FAILURE() << "accepted; expected an error with '" << fragment << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error(coupled(1, 0.01, 0.02, prm, "1330"), "the pressure outlet 'outlet' must take p_AR_PUL (it has '1330')");
  expect_error(coupled(1, 0.01, 0.02, out + "/missing.prm", "p_AR_PUL"),
               "'circulation/parameter file': no such file");
  auto settings = coupled(1, 0.01, 0.02, prm, "p_AR_PUL");
  settings.push_back("circulation/cycles=2");
  expect_error(settings, "must be one period of the 0D model (0.8 s)");
  settings = coupled(1, 0.01, 0.02, prm, "p_AR_PUL");
  settings.push_back("circulation/coupling=one-way");
  settings.push_back("circulation/cycles=2");
  expect_error(settings, "needs 'circulation/coupling' = two-way");
}
