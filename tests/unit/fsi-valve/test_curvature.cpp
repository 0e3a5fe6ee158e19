// Curvature H = -div n where it is known: sphere (|H| = 2/R), cylinder (|H| = 1/R), with
// the sign checked against the normal orientation, on regular and jittered meshes, and
// through the motion closed + c g (current and pulled-back reference curvature).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "pipeline/valve/surface_curvature.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "test_meshes.hpp"

using namespace pulmo::valve_geometry;
namespace t = pulmo::valve_geometry::test;

namespace {

struct ErrorStats {
  double mean = 0, max = 0;
};

// Relative errors of per-vertex H against `exact`, over the vertices `use` accepts.
template <class Use>
ErrorStats relative_errors(const std::vector<double>& h, double exact, Use use) {
  ErrorStats e;
  int n = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    if (!use(i)) continue;
    const double rel = std::abs(h[i] - exact) / std::abs(exact);
    e.mean += rel;
    e.max = std::max(e.max, rel);
    ++n;
  }
  e.mean /= std::max(n, 1);
  return e;
}

void reverse_orientation(ValveSurface& s) {
  for (auto& tri : s.triangles) std::swap(tri[1], tri[2]);
  for (auto& n : s.closed_normals) n = -n;
}

// Moves every vertex of a sphere by a random tangential offset (fraction of `spacing`)
// and back onto the sphere: an irregular mesh of the same surface.
void jitter_on_sphere(ValveSurface& s, double r, double amount, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& p : s.closed_points) {
    p += amount * Eigen::Vector3d(u(rng), u(rng), u(rng));
    p *= r / p.norm();
  }
}

double mean_edge(const ValveSurface& s) {
  double sum = 0;
  for (const auto& tri : s.triangles) sum += (s.closed_points[tri[0]] - s.closed_points[tri[1]]).norm();
  return sum / s.triangles.size();
}

void report(const char* what, const ErrorStats& e) {
  std::printf("[curvature] %-46s mean %.3f %%  max %.3f %%\n", what, 100 * e.mean, 100 * e.max);
}

}  // namespace

TEST(Curvature, SphereOutwardNormalsGiveMinusTwoOverR) {
  const double r = 0.01;
  const double tolerance_max[] = {0.0, 0.0, 0.005, 0.002, 0.001};
  for (int level = 2; level <= 4; ++level) {
    auto s = t::icosphere(r, level);
    ValveLevelSet ls(s);
    const auto e = relative_errors(ls.vertex_curvature(), -2 / r, [](size_t) { return true; });
    char what[64];
    std::snprintf(what, sizeof what, "sphere icosphere level %d (%zu tri)", level, s.triangles.size());
    report(what, e);
    EXPECT_LT(e.max, tolerance_max[level]) << what;
    // The reference curvature of the closed shape is the same fit.
    EXPECT_EQ(ls.reference_vertex_curvature(), ls.vertex_curvature());
    // Fitted normals point outward, as the winding does.
    for (size_t i = 0; i < s.closed_points.size(); ++i)
      EXPECT_GT(ls.vertex_normals()[i].dot(s.closed_points[i].normalized()), 0.9999);
  }
}

TEST(Curvature, SphereInwardNormalsGivePlusTwoOverR) {
  const double r = 0.01;
  auto s = t::icosphere(r, 3);
  reverse_orientation(s);
  ValveLevelSet ls(s);
  const auto e = relative_errors(ls.vertex_curvature(), 2 / r, [](size_t) { return true; });
  report("sphere level 3, inward normals (H = +2/R)", e);
  EXPECT_LT(e.max, 0.002);
  // At points off the surface: the value at the closest point, phi < 0 outside now.
  auto b = ls.evaluate({0.0, 0.0, 0.0107}, 1e-3);
  EXPECT_LT(b.phi, 0);
  EXPECT_NEAR(b.curvature, 2 / r, 0.01 * 2 / r);
  EXPECT_LT(b.normal.z(), -0.999);
}

TEST(Curvature, JitteredSphere) {
  const double r = 0.01;
  auto s = t::icosphere(r, 4);
  jitter_on_sphere(s, r, 0.25 * mean_edge(s), 5);
  s = t::make_surface(s.closed_points, s.triangles);
  ValveLevelSet ls(s);
  const auto e = relative_errors(ls.vertex_curvature(), -2 / r, [](size_t) { return true; });
  report("sphere level 4, jittered 25 % of an edge", e);
  EXPECT_LT(e.mean, 0.002);
  EXPECT_LT(e.max, 0.01);
}

TEST(Curvature, OpenCylinderInteriorAndBoundary) {
  const double r = 0.01, length = 0.02;
  for (double jitter : {0.0, 0.2}) {
    auto s = t::cylinder(r, length, 64, 20, jitter, 3);
    ValveLevelSet ls(s);
    const auto& pts = s.closed_points;
    auto interior = [&](size_t i) { return pts[i].z() > 1e-9 && pts[i].z() < length - 1e-9; };
    auto rim = [&](size_t i) { return !interior(i); };
    const auto ei = relative_errors(ls.vertex_curvature(), -1 / r, interior);
    const auto eb = relative_errors(ls.vertex_curvature(), -1 / r, rim);
    char what[80];
    std::snprintf(what, sizeof what, "cylinder 64x20, jitter %.0f %%, interior", 100 * jitter);
    report(what, ei);
    std::snprintf(what, sizeof what, "cylinder 64x20, jitter %.0f %%, rims (boundary)", 100 * jitter);
    report(what, eb);
    EXPECT_LT(ei.max, jitter == 0 ? 0.002 : 0.01);
    EXPECT_LT(eb.max, jitter == 0 ? 0.002 : 0.01);
    // Reversed: H = +1/R.
    reverse_orientation(s);
    ValveLevelSet flipped(s);
    const auto ef = relative_errors(flipped.vertex_curvature(), 1 / r, interior);
    EXPECT_LT(ef.max, jitter == 0 ? 0.002 : 0.01);
  }
}

// The torus's normal field is not linear in position, so the fit is not exact there: the
// honest accuracy figure for a curved leaflet. Mesh spacing about r/8 around the tube.
TEST(Curvature, TorusVaryingCurvature) {
  const double big_r = 0.02, r = 0.008;
  for (int refine : {1, 2}) {
    auto s = t::torus(big_r, r, 60 * refine, 24 * refine);
    ValveLevelSet ls(s);
    ErrorStats e;
    for (size_t i = 0; i < s.closed_points.size(); ++i) {
      const Eigen::Vector3d& p = s.closed_points[i];
      const double rho = std::hypot(p.x(), p.y());
      const double cos_v = (rho - big_r) / r;
      const double exact = -(1 / r + cos_v / (big_r + r * cos_v));
      // Relative to the largest |H| (1/r + 1/(R - r)) so that the zero crossing does not
      // blow the relative error up.
      const double rel = std::abs(ls.vertex_curvature()[i] - exact) * r;
      e.mean += rel / s.closed_points.size();
      e.max = std::max(e.max, rel);
    }
    char what[80];
    std::snprintf(what, sizeof what, "torus R = 2.5 r, %zu tri (|error| x r)", s.triangles.size());
    report(what, e);
    EXPECT_LT(e.max, refine == 1 ? 0.035 : 0.01);  // second order: 2.8 % -> 0.7 %
  }
}

// A flat strip (closed, H-hat = 0) whose opening field wraps it onto a cylinder of radius
// R at c = 1 (arc length kept): H(c = 1) = -1/R with the normal +z at the top (outward),
// and the reference curvature at the same material point stays 0.
TEST(Curvature, StripBentByTheOpeningFieldPullsBackTheReference) {
  const double r = 0.01, a = 0.01;
  auto s = t::rectangle(a, 0.008, 30, 24);
  for (size_t i = 0; i < s.closed_points.size(); ++i) {
    const Eigen::Vector3d& p = s.closed_points[i];
    const Eigen::Vector3d bent(r * std::sin(p.x() / r), p.y(), r * std::cos(p.x() / r) - r);
    s.opening_field[i] = bent - p;
  }
  ValveLevelSet ls(s);
  auto at_rest = ls.evaluate({0.003, 0.001, 0.0005}, 1e-3);
  EXPECT_EQ(at_rest.curvature, at_rest.reference_curvature);
  EXPECT_NEAR(at_rest.curvature, 0, 1e-9);
  ls.update(1.0);
  // Points above the bent strip, away from its edges.
  double worst = 0;
  for (double x : {-0.004, -0.001, 0.0, 0.002, 0.005})
    for (double y : {-0.004, 0.0, 0.003}) {
      const Eigen::Vector3d on(r * std::sin(x / r), y, r * std::cos(x / r) - r);
      const Eigen::Vector3d outward = (on - Eigen::Vector3d(0, y, -r)).normalized();
      auto b = ls.evaluate(on + 5e-4 * outward, 1e-3);
      EXPECT_GT(b.phi, 0);
      EXPECT_NEAR(b.phi, 5e-4, 1e-5);  // chords: sagitta h^2/8R = 6e-6
      worst = std::max(worst, std::abs(b.curvature + 1 / r) * r);
      EXPECT_NEAR(b.reference_curvature, 0, 1e-6 / r);
      EXPECT_GT(b.normal.dot(outward), 0.9999);
    }
  std::printf("[curvature] strip wrapped on a cylinder by g (c = 1): max %.3f %%\n", 100 * worst);
  EXPECT_LT(worst, 0.002);
}

// Closed: sphere of radius R1; g = (R2/R1 - 1) x, so at c the sphere has radius
// R(c) = R1 + c (R2 - R1): H = -2/R(c), H-hat = -2/R1 at every material point.
TEST(Curvature, GrowingSphereCurrentAndReference) {
  const double r1 = 0.008, r2 = 0.012;
  auto s = t::icosphere(r1, 4);
  for (size_t i = 0; i < s.closed_points.size(); ++i)
    s.opening_field[i] = (r2 / r1 - 1) * s.closed_points[i];
  ValveLevelSet ls(s);
  for (double c : {0.0, 0.5, 1.0}) {
    ls.update(c);
    const double rc = r1 + c * (r2 - r1);
    const auto e = relative_errors(ls.vertex_curvature(), -2 / rc, [](size_t) { return true; });
    const auto er = relative_errors(ls.reference_vertex_curvature(), -2 / r1, [](size_t) { return true; });
    EXPECT_LT(e.max, 0.002) << "c = " << c;
    EXPECT_LT(er.max, 0.002);
    auto b = ls.evaluate({0.3 * rc, -0.5 * rc, 0.85 * rc}, 0.5 * rc);
    EXPECT_NEAR(b.curvature, -2 / rc, 0.005 * 2 / rc);
    EXPECT_NEAR(b.reference_curvature, -2 / r1, 0.005 * 2 / r1);
    EXPECT_NEAR(ls.area(), 4 * t::pi * rc * rc, 0.01 * 4 * t::pi * rc * rc);
  }
}
