// pulmo-post's valve band is the solver's, point for point: the signed distance that
// pulmo-post measures on a step's valve-NNNNNN.vtp (StepValves, which the band probe
// samples) equals, at every mesh node near the valve, the phi that pulmo-fsi's resistive
// band computes there (riis::ValveBand::node_fields, the 'level set' field it writes), for
// the closed valve and a half-open one whose free edges stand in the flow. Both go through
// pipeline/valve, so the two must agree to the last bit; the band membership |phi| <= eps
// is compared as well.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <filesystem>

#include "pipeline/valve/valve_geometry.hpp"
#include "postprocess/post/valve_band.hpp"
#include "solver/fsi/mesh/partition.hpp"
#include "solver/fsi/riis/valve_band.hpp"
#include "support/disc_valve.hpp"
#include "support/pipe_mesh.hpp"

namespace fs = std::filesystem;
using namespace pulmo;
namespace riis = pulmo::fsi::riis;
namespace mesh = pulmo::fsi::mesh;

namespace {

struct Comparison {
  long nodes_compared = 0, nodes_in_band = 0;
};

// Solver phi at the local nodes and pulmo-post's phi from the written valve at opening c.
// `fold`: one interior point's opening field swings it past its neighbours, so that the
// open shape has triangles turned over (as a real template's can on the way open).
Comparison compare_at_opening(double c, const std::string& dir, bool fold = false) {
  const auto mesh = fsi::testing::make_pipe({0.01, 0.04, 4, 4, 16});
  const auto local = mesh::distribute(MPI_COMM_WORLD, mesh, mesh::partition_cells(MPI_COMM_WORLD, mesh));
  auto valve = fsi::testing::three_sector_disc_valve(0.0095, 0.02, 12, 15);
  if (fold) {  // ring 6, segment 7 of leaflet 0 (disc_valve.cpp's numbering), pushed 2 rings outwards at c = 0.5
    const double theta = (2 * M_PI / 3) * 7 / 15;
    valve.opening_field[1 + 5 * 16 + 7] += 0.004 * Eigen::Vector3d(std::cos(theta), std::sin(theta), 0);
  }
  const std::string closed = dir + "/valve.vtp", step = dir + "/valve-000001.vtp";
  pulmo::valve_geometry::write_valve_surface(valve, 0.0, closed);  // pulmo-fsi's input
  pulmo::valve_geometry::write_valve_surface(valve, c, step);      // what it writes at c
  riis::BandParameters bp;
  bp.half_thickness = 2.5e-3;
  std::vector<std::unique_ptr<riis::ImmersedSurface>> surfaces;
  surfaces.push_back(riis::load_valve_surface(closed, true));
  riis::ValveBand band(local, std::move(surfaces), bp);
  band.update(c, true, 0.0);
  std::vector<double> solver_phi, delta;
  band.node_fields(solver_phi, delta);

  const pulmo::post::StepValves post_valves({step});
  Comparison out;
  for (size_t i = 0; i < solver_phi.size(); ++i) {
    if (std::isnan(solver_phi[i])) continue;  // outside the valve's box: the solver evaluates nothing
    const Eigen::Vector3d& x = local.points[i];
    const double post_phi = post_valves.phi(x);
    EXPECT_EQ(post_phi, solver_phi[i]) << "node " << i << " at (" << x.transpose() << "), c = " << c;
    EXPECT_EQ(std::abs(post_phi) <= bp.half_thickness, std::abs(solver_phi[i]) <= bp.half_thickness);
    ++out.nodes_compared;
    out.nodes_in_band += std::abs(solver_phi[i]) <= bp.half_thickness;
  }
  return out;
}

std::string scratch(const std::string& name) {
  const auto dir = fs::path(PULMO_BINARY_DIR) / "test-scratch" / "post-band-matches-solver" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace

TEST(ValveBandMatchesSolver, ClosedValve) {
  const auto r = compare_at_opening(0.0, scratch("closed"));
  EXPECT_GT(r.nodes_compared, 200);
  EXPECT_GT(r.nodes_in_band, 100);
}

TEST(ValveBandMatchesSolver, HalfOpenValveWithFreeEdgesInTheFlow) {
  const auto r = compare_at_opening(0.5, scratch("half-open"));
  EXPECT_GT(r.nodes_compared, 200);
  EXPECT_GT(r.nodes_in_band, 100);
}

TEST(ValveBandMatchesSolver, OpenValveWhoseShapeFolds) {
  const auto r = compare_at_opening(0.5, scratch("folded"), true);
  EXPECT_GT(r.nodes_compared, 200);
  EXPECT_GT(r.nodes_in_band, 100);
}
