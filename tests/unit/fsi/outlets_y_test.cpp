// Two resistance outlets on a Y bifurcation meshed by Pulmo's own stages (issue 21): the
// capped synthetic Y of tests/golden/inputs (patient-b's trunk, RPA and LPA in cm;
// pulmo-tetmesh -> pulmo-tet2hex), steady Stokes-like flow (mu = 1 Pa s), R_1 = 10 R_b1
// and R_2 = 20 R_b2 on the RPA (outlet_1, the larger) and the LPA: the split
//   Q1 / Q2 = (R2 + R_b2) / (R1 + R_b1)
// within 2 %, R_b each branch's Poiseuille resistance 8 mu L / (pi r^4) from the
// generator's lengths and diameters; two steps of dt = 5 s (rho / dt is negligible: steady) (data/cases/patient-b/truth.json: RPA 36 mm x 17 mm,
// LPA 27 mm x 15 mm). Without R_b the ratio would be R2 / R1, 4.7 % away.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "support/run_case.hpp"
#include "support/stage_pipe.hpp"

using namespace pulmo::fsi::testing;

namespace {
constexpr double mu = 1.0;
double poiseuille(double length, double diameter) { return 8 * mu * length / (M_PI * std::pow(diameter / 2, 4)); }
}  // namespace

TEST(ResistanceOutlets, YSplitFollowsTheBranchAndOutletResistances) {
  const std::string y = std::string(PULMO_SOURCE_DIR) + "/tests/golden/inputs/synthetic-y-cm.vtp";
  const std::string folder = scratch_folder("outlets-y");
  const std::string hex = mesh_surface_with_stages(
      "-i " + y + " --length-unit cm --set input/tag_array=ModelFaceID --set 'input/tag_map=1:1, 3:2, 4:3, 5:4'",
      folder + "/mesh");
  const double rb1 = poiseuille(0.036, 0.017), rb2 = poiseuille(0.027, 0.015);
  const double r1 = 10 * rb1, r2 = 20 * rb2;
  nlohmann::json summary;
  run_pulmo_fsi(hex,
                {"physics/density=1000", fmt::format("physics/viscosity={}", mu), "physics/viscous term=laplacian",
                 "boundary conditions/backflow beta=0", "time/time step=5", "time/end time=10", "valve/motion=none",
                 "boundary conditions/wall=1", "boundary conditions/pressure=2: 10; 3: 0; 4: 0",
                 fmt::format("boundary conditions/resistance=3: {:.17g}; 4: {:.17g}", r1, r2),
                 "linear solver/relative tolerance=1e-9", "output/every=1000", "output/checkpoint every=1000"},
                folder + "/run", summary);
  const auto& b = summary["boundaries"];
  std::string n1, n2;  // the boundaries of tags 3 and 4, by name
  for (auto it = b.begin(); it != b.end(); ++it) {
    if (it.value().contains("model") && it.value()["model"]["R"].get<double>() == r1) n1 = it.key();
    if (it.value().contains("model") && it.value()["model"]["R"].get<double>() == r2) n2 = it.key();
  }
  ASSERT_FALSE(n1.empty() || n2.empty()) << summary["boundaries"].dump();
  const double q1 = b[n1]["flow_rate"].get<double>(), q2 = b[n2]["flow_rate"].get<double>();
  const double expected = (r2 + rb2) / (r1 + rb1);
  std::printf("Y: Q1/Q2 = %.5g vs (R2 + R_b2) / (R1 + R_b1) = %.5g (%+.2f %%); R2 / R1 alone %.5g; shares %.4f, %.4f\n",
              q1 / q2, expected, 100 * (q1 / q2 / expected - 1), r2 / r1, b[n1]["inflow_share"].get<double>(),
              b[n2]["inflow_share"].get<double>());
  EXPECT_NEAR(q1 / q2 / expected, 1.0, 0.02);
}
