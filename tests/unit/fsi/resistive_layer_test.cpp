// The resistive immersed layer (model-notes section 3, exact checks): a flat disc
// across a pipe, normal to the flow.
//  - Flow through the open layer: the mean pressure jump equals (R/eps) times the mean
//    normal velocity (integrate the resistive term across the layer, int delta = 1),
//    within 5 %.
//  - A closed layer under a fixed pressure difference dp leaks Q = A dp eps / R within
//    10 % (the pipe's own viscous resistance is negligible beside R/eps).
// The disc is the analytic FlatDisc surface (solver/fsi/riis), so the check needs no
// valve file and exercises exactly the solver's resistive terms.
#include <gtest/gtest.h>

#include <cmath>

#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double radius = 0.01, length = 0.02, eps = 2.5e-3, z_disc = 0.01;
constexpr int layers = 64;  // dz = eps / 8: the discrete jump converges to (R/eps) U as eps/h grows (17 %, 5 %, 2 % off at eps/h = 2, 4, 8)

mesh::HexMesh layer_pipe() {
  PipeSpec s;
  s.radius = radius;
  s.length = length;
  s.core = 4;
  s.ring = 2;
  s.layers = layers;
  return make_pipe(s);
}

std::vector<std::unique_ptr<riis::ImmersedSurface>> disc() {
  std::vector<std::unique_ptr<riis::ImmersedSurface>> v;
  v.push_back(std::make_unique<riis::FlatDisc>(Vec3(0, 0, z_disc), Vec3(0, 0, 1), 1.2 * radius, Vec3(0, 0, 0)));
  return v;
}

std::vector<std::string> common(double resistance) {
  return {"physics/density=1060",
          "physics/viscosity=3.5e-3",
          "time/time step=1",
          "time/end time=5",
          "valve/motion=table",
          "valve/opening table=" + std::string(PULMO_SOURCE_DIR) + "/tests/unit/fsi/data/closed.csv",
          "valve/resistance=" + std::to_string(resistance),
          "valve/half thickness=" + std::to_string(eps),
          "boundary conditions/wall=wall",
          "boundary conditions/backflow beta=0",
          "linear solver/relative tolerance=1e-10",
          "output/every=1000",
          "output/checkpoint every=1000"};
}

double plane_pressure(const mesh::HexMesh& mesh, const std::vector<double>& sol, double z) {
  double p = 0;
  int n = 0;
  for (size_t i = 0; i < mesh.points.size(); ++i)
    if (std::abs(mesh.points[i][2] - z) < 1e-9) p += sol[4 * i + 3], ++n;
  return p / n;
}

double section_area(const mesh::HexMesh& mesh) {
  double a = 0;
  for (const auto& f : mesh.faces) {
    if (f.tag != 2) continue;
    std::array<Vec3, 4> x;
    for (int k = 0; k < 4; ++k) x[k] = mesh.points[f.nodes[k]];
    a += 0.5 * ((x[2] - x[0]).cross(x[3] - x[1])).norm();
  }
  return a;
}

}  // namespace

TEST(FsiResistiveLayer, PressureJumpEqualsResistanceTimesVelocity) {
  const double resistance = 10.0, mean_velocity = 0.01;
  const auto mesh = layer_pipe();
  const double area = section_area(mesh);
  auto settings = common(resistance);
  settings.push_back("boundary conditions/flow=inlet: " + std::to_string(mean_velocity * area));
  settings.push_back("boundary conditions/pressure=outlet: 0");
  const auto r = run_case(mesh, settings, scratch_folder("layer-jump"), disc());
  const double dz = length / layers;
  // Node planes just outside the band |phi| <= eps.
  const double off = (std::ceil(eps / dz - 1e-9) + 1) * dz;
  const double up = plane_pressure(mesh, r.solution, z_disc - off), down = plane_pressure(mesh, r.solution, z_disc + off);
  const double expected = resistance / eps * mean_velocity;
  std::printf("pressure jump %.5g Pa, (R/eps) U = %.5g Pa (%.2f %%)\n", up - down, expected,
              100 * ((up - down) / expected - 1));
  EXPECT_NEAR((up - down) / expected, 1.0, 0.05);
}

TEST(FsiResistiveLayer, ClosedLayerLeaksAreaTimesJumpTimesEpsOverR) {
  const double resistance = 1e4, dp = 100.0;
  const auto mesh = layer_pipe();
  const double area = section_area(mesh);
  auto settings = common(resistance);
  settings.push_back("boundary conditions/pressure=inlet: " + std::to_string(dp) + "; outlet: 0");
  const auto r = run_case(mesh, settings, scratch_folder("layer-leak"), disc());
  // The outlet flow rate int u.n of the last step (summary.json, "boundaries").
  const double q = r.summary["boundaries"]["outlet"]["flow_rate"].get<double>();
  const double expected = area * dp * eps / resistance;
  std::printf("leakage %.5g m^3/s, A dp eps / R = %.5g (%.2f %%)\n", q, expected, 100 * (q / expected - 1));
  EXPECT_NEAR(q / expected, 1.0, 0.10);
}
