// Signed distance, free-edge rule, closest-point extension, search tree and thread safety
// of ValveLevelSet, against exact geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "pipeline/valve/triangle_bvh.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "test_meshes.hpp"

using namespace pulmo::valve_geometry;
namespace t = pulmo::valve_geometry::test;

namespace {

double brute_force_distance(const std::vector<Eigen::Vector3d>& pts,
                            const std::vector<std::array<int, 3>>& tris, const Eigen::Vector3d& x) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& tri : tris) {
    const TrianglePoint cp = closest_point_on_triangle(x, pts[tri[0]], pts[tri[1]], pts[tri[2]]);
    best = std::min(best, (cp.point - x).norm());
  }
  return best;
}

std::vector<Eigen::Vector3d> random_points(int n, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                           unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> out(n);
  for (auto& x : out)
    for (int k = 0; k < 3; ++k) x[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
  return out;
}

}  // namespace

TEST(ClosestPointOnTriangle, RegionsAndBarycentrics) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto face = closest_point_on_triangle({0.2, 0.3, 5}, a, b, c);
  EXPECT_EQ(face.feature, TriangleFeature::face);
  EXPECT_NEAR((face.point - Eigen::Vector3d(0.2, 0.3, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((face.barycentric - Eigen::Vector3d(0.5, 0.2, 0.3)).norm(), 0, 1e-15);
  auto edge = closest_point_on_triangle({0.5, -1, 1}, a, b, c);
  EXPECT_EQ(edge.feature, TriangleFeature::edge_ab);
  EXPECT_NEAR((edge.point - Eigen::Vector3d(0.5, 0, 0)).norm(), 0, 1e-15);
  auto hyp = closest_point_on_triangle({1, 1, 0}, a, b, c);
  EXPECT_EQ(hyp.feature, TriangleFeature::edge_bc);
  EXPECT_NEAR((hyp.point - Eigen::Vector3d(0.5, 0.5, 0)).norm(), 0, 1e-15);
  auto vc = closest_point_on_triangle({-1, 2, 0}, a, b, c);
  EXPECT_EQ(vc.feature, TriangleFeature::vertex_c);
  auto va = closest_point_on_triangle({-1, -1, 3}, a, b, c);
  EXPECT_EQ(va.feature, TriangleFeature::vertex_a);
  auto ca = closest_point_on_triangle({-1, 0.5, 0}, a, b, c);
  EXPECT_EQ(ca.feature, TriangleFeature::edge_ca);
}

TEST(TriangleBvh, MatchesBruteForceAfterRefitAndRebuild) {
  auto s = t::three_leaflets(0.012, 12, 12, 5e-4);
  TriangleBvh tree;
  std::vector<Eigen::Vector3d> pts = s.closed_points;
  tree.build(pts, s.triangles);
  for (double c : {0.0, 0.3, 1.0}) {
    for (size_t i = 0; i < pts.size(); ++i) pts[i] = s.closed_points[i] + c * s.opening_field[i];
    tree.refit(pts);
    for (const auto& x : random_points(300, {-0.015, -0.015, -0.005}, {0.015, 0.015, 0.015}, 7)) {
      const BvhHit hit = tree.closest(x, std::numeric_limits<double>::infinity());
      ASSERT_GE(hit.triangle, 0);
      EXPECT_NEAR(std::sqrt(hit.distance_squared), brute_force_distance(pts, s.triangles, x), 1e-15)
          << "c = " << c;
      // A hint never changes the answer, only the work.
      const BvhHit hinted = tree.closest(x, std::numeric_limits<double>::infinity(), 17);
      EXPECT_NEAR(hinted.distance_squared, hit.distance_squared, 1e-20);
    }
  }
}

TEST(ValveLevelSet, FlatPlateSignedDistanceAndFreeEdgeRule) {
  auto s = t::rectangle(0.01, 0.01, 10, 10);  // [-1 cm, 1 cm]^2, normal +z (downstream)
  ValveLevelSet ls(s);
  const double eps = 2e-3;
  // Above and below the interior: phi = z, normal +z.
  auto up = ls.evaluate({0.002, -0.003, 0.001}, eps);
  EXPECT_NEAR(up.phi, 0.001, 1e-15);
  EXPECT_TRUE(up.in_band);
  EXPECT_FALSE(up.on_boundary);
  EXPECT_NEAR((up.normal - Eigen::Vector3d(0, 0, 1)).norm(), 0, 1e-12);
  auto down = ls.evaluate({0.002, -0.003, -0.0015}, eps);
  EXPECT_NEAR(down.phi, -0.0015, 1e-15);
  auto far = ls.evaluate({0.0, 0.0, 0.004}, eps);
  EXPECT_FALSE(far.in_band);
  EXPECT_NEAR(far.phi, 0.004, 1e-15);
  // Past the free edge x = 1 cm: |phi| is the distance to the edge, the sign is the side
  // of the plate's plane, so phi jumps across the plane extending the plate.
  const double d = 0.0008, z = 0.0006;
  auto beyond_up = ls.evaluate({0.01 + d, 0.001, z}, eps);
  auto beyond_down = ls.evaluate({0.01 + d, 0.001, -z}, eps);
  EXPECT_NEAR(beyond_up.phi, std::hypot(d, z), 1e-15);
  EXPECT_NEAR(beyond_down.phi, -std::hypot(d, z), 1e-15);
  EXPECT_TRUE(beyond_up.on_boundary);
  EXPECT_NEAR((beyond_up.closest_point - Eigen::Vector3d(0.01, 0.001, 0)).norm(), 0, 1e-15);
  auto just_up = ls.evaluate({0.01 + d, 0.001, 1e-12}, eps);
  auto just_down = ls.evaluate({0.01 + d, 0.001, -1e-12}, eps);
  EXPECT_GT(just_up.phi, 0.9 * d);
  EXPECT_LT(just_down.phi, -0.9 * d);
  // Past a corner: distance to the corner vertex, sign of the plane.
  auto corner = ls.evaluate({0.011, 0.012, -0.0005}, eps);
  EXPECT_NEAR(corner.phi, -std::sqrt(1e-6 + 4e-6 + 0.25e-6), 1e-15);
  EXPECT_TRUE(corner.on_boundary);
}

TEST(ValveLevelSet, SphereSignAndDistanceOnBothSidesOfCreases) {
  const double r = 0.01;
  auto s = t::icosphere(r, 3);
  ValveLevelSet ls(s);
  // Largest gap between the inscribed polyhedron and the sphere (level 3: about 0.45 %).
  const double sag = 6e-3 * r;
  int checked = 0;
  for (const auto& x : random_points(3000, {-0.012, -0.012, -0.012}, {0.012, 0.012, 0.012}, 3)) {
    const double radial = x.norm() - r;
    if (std::abs(radial) < 0.02 * r) continue;
    auto b = ls.evaluate(x, 1e-3);
    ASSERT_EQ(b.phi > 0, radial > 0) << x.transpose();
    EXPECT_NEAR(std::abs(b.phi), brute_force_distance(ls.current_points(), s.triangles, x), 1e-15);
    EXPECT_NEAR(std::abs(b.phi), std::abs(radial), sag);
    ++checked;
  }
  EXPECT_GT(checked, 2500);
}

TEST(ValveLevelSet, ClosestPointExtensionOfG) {
  auto s = t::three_leaflets(0.012, 8, 8, 5e-4);
  // A linear g is interpolated exactly by the barycentric extension.
  const Eigen::Matrix3d a = (Eigen::Matrix3d() << 0.1, 0.2, 0, -0.3, 0.05, 0.1, 0.4, 0, 0.2).finished();
  const Eigen::Vector3d b(1e-3, -2e-3, 5e-3);
  for (size_t i = 0; i < s.closed_points.size(); ++i) s.opening_field[i] = a * s.closed_points[i] + b;
  ValveLevelSet ls(s);
  for (double c : {0.0, 0.6}) {
    ls.update(c);
    EXPECT_EQ(ls.opening(), c);
    for (const auto& x : random_points(200, {-0.012, -0.012, -0.003}, {0.012, 0.012, 0.006}, 11)) {
      auto smp = ls.evaluate(x, 1e-3);
      // The closest point on the current surface is closed + c g of one material point y:
      // y = (I + c a)^-1 (cp - c b); g there is a y + b.
      const Eigen::Vector3d y = (Eigen::Matrix3d::Identity() + c * a).inverse() * (smp.closest_point - c * b);
      EXPECT_NEAR((smp.g - (a * y + b)).norm(), 0, 1e-12);
      EXPECT_GE(smp.leaflet, 0);
      EXPECT_LE(smp.leaflet, 2);
    }
  }
}

TEST(ValveLevelSet, UpdateMovesTheSurfaceAndTheBox) {
  auto s = t::three_leaflets(0.012, 10, 10, 5e-4);
  ValveLevelSet ls(s);
  for (double c : {0.0, 0.2, 0.5, 0.9, 1.0, 0.4, 0.0}) {
    ls.update(c);
    const auto box = ls.bounding_box(1e-3);
    for (size_t i = 0; i < s.closed_points.size(); ++i) {
      const Eigen::Vector3d p = s.closed_points[i] + c * s.opening_field[i];
      EXPECT_NEAR((ls.current_points()[i] - p).norm(), 0, 1e-15);
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(box[2 * k] + 1e-3 - 1e-15, p[k]);
        EXPECT_GE(box[2 * k + 1] - 1e-3 + 1e-15, p[k]);
      }
    }
    // The search after refits (and the rebuilds they trigger) is exact.
    for (const auto& x : random_points(100, {-0.013, -0.013, -0.003}, {0.013, 0.013, 0.013}, 5)) {
      auto smp = ls.evaluate(x, 1e-3);
      EXPECT_NEAR(std::abs(smp.phi), brute_force_distance(ls.current_points(), s.triangles, x), 1e-15);
    }
  }
}

TEST(ValveLevelSet, InBandAndManyAgreeWithEvaluate) {
  auto s = t::three_leaflets(0.012, 10, 10, 5e-4);
  ValveLevelSet ls(s);
  ls.update(0.35);
  const double eps = 1e-3;
  const auto xs = random_points(2000, {-0.013, -0.013, -0.003}, {0.013, 0.013, 0.012}, 9);
  std::vector<BandSample> many, many_band;
  ls.evaluate_many(xs, eps, false, many);
  ls.evaluate_many(xs, eps, true, many_band);
  int in_band = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    const BandSample full = ls.evaluate(xs[i], eps);
    const BandSample band = ls.evaluate_in_band(xs[i], eps);
    EXPECT_EQ(many[i].phi, full.phi);
    EXPECT_EQ(band.in_band, full.in_band);
    EXPECT_EQ(many_band[i].in_band, full.in_band);
    if (full.in_band) {
      ++in_band;
      EXPECT_EQ(band.phi, full.phi);
      EXPECT_EQ(many_band[i].phi, full.phi);
      EXPECT_EQ(band.curvature, full.curvature);
    } else {
      EXPECT_TRUE(std::isinf(band.phi));
      EXPECT_EQ(band.triangle, -1);
      EXPECT_EQ(smeared_delta(band.phi, eps), 0.0);
    }
  }
  EXPECT_GT(in_band, 50);
}

TEST(ValveLevelSet, NearAgreesWithTheDistance) {
  auto s = t::three_leaflets(0.012, 10, 10, 5e-4);
  ValveLevelSet ls(s);
  ls.update(0.7);
  int near_count = 0;
  for (const auto& x : random_points(3000, {-0.013, -0.013, -0.003}, {0.013, 0.013, 0.012}, 21)) {
    const double d = std::abs(ls.evaluate(x, 1.0).phi);
    const double radius = 1.5e-3;
    if (std::abs(d - radius) < 1e-12) continue;
    EXPECT_EQ(ls.near(x, radius), d < radius);
    near_count += d < radius;
  }
  EXPECT_GT(near_count, 100);
}

TEST(ValveLevelSet, ConcurrentEvaluateIsThreadSafe) {
  auto s = t::three_leaflets(0.012, 14, 14, 5e-4);
  ValveLevelSet ls(s);
  ls.update(0.5);
  const auto xs = random_points(4000, {-0.013, -0.013, -0.003}, {0.013, 0.013, 0.012}, 13);
  std::vector<double> serial(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) serial[i] = ls.evaluate(xs[i], 1e-3).phi;
  std::vector<std::vector<double>> results(4, std::vector<double>(xs.size()));
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      for (int rep = 0; rep < 3; ++rep)
        for (size_t i = 0; i < xs.size(); ++i)
          results[k][i] = k % 2 ? ls.evaluate(xs[i], 1e-3).phi : ls.evaluate_in_band(xs[i], 1e9).phi;
    });
  for (auto& th : threads) th.join();
  for (int k = 0; k < 4; ++k) EXPECT_EQ(results[k], serial) << "thread " << k;
}

TEST(ValveLevelSet, CurvatureOffGivesNaN) {
  auto s = t::icosphere(0.01, 2);
  ValveLevelSetOptions o;
  o.curvature = false;
  ValveLevelSet ls(s, o);
  auto b = ls.evaluate({0.0105, 0, 0}, 1e-3);
  EXPECT_TRUE(std::isnan(b.curvature));
  EXPECT_NEAR(b.reference_curvature, -2 / 0.01, 0.05 * 2 / 0.01);  // still computed once
  EXPECT_GT(b.phi, 0);
}

TEST(SmearedDelta, IntegratesToOneAcross) {
  for (double eps : {1e-3, 2.5e-3, 1.0}) {
    // Composite Simpson on [-1.5 eps, 1.5 eps], 3000 intervals.
    const int n = 3000;
    const double a = -1.5 * eps, h = 3 * eps / n;
    double sum = smeared_delta(a, eps) + smeared_delta(-a, eps);
    for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * smeared_delta(a + i * h, eps);
    EXPECT_NEAR(sum * h / 3, 1.0, 1e-9) << "eps = " << eps;
    // Half of it on each side; support |phi| <= eps; peak 1/eps.
    double half = 0;
    for (int i = 0; i < n / 2; ++i) half += h * smeared_delta(a + (i + 0.5) * h, eps);
    EXPECT_NEAR(half, 0.5, 1e-6);
    EXPECT_EQ(smeared_delta(1.0001 * eps, eps), 0.0);
    EXPECT_EQ(smeared_delta(-1.0001 * eps, eps), 0.0);
    EXPECT_NEAR(smeared_delta(0, eps), 1 / eps, 1e-12 / eps);
    EXPECT_EQ(smeared_delta(std::numeric_limits<double>::infinity(), eps), 0.0);
  }
}
