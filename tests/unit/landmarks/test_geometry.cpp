// pulmo-landmarks' library on analytic tubes: plane sections, the no-sinus rule (ring plane at
// landmarks/ring_distance inlet diameters, commissures from the largest outlet), three sinus
// lobes (commissures between them, the sino-tubular junction, the conventions of
// pipeline/README.md), and the three refusals of the issue.
#include <cmath>
#include <set>

#include <gtest/gtest.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "preprocess/landmarks/landmarks.hpp"
#include "preprocess/landmarks/sections.hpp"
#include "tubes.hpp"

using namespace pulmo;
using namespace pulmo::landmarks;
using namespace pulmo::landmarks::test;

namespace {

constexpr double mm = 1e-3;
double deg_between(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}
// Azimuth of p about the z axis, from +x towards +y, in [0, 360).
double azimuth_z(const Vec3& p) {
  const double a = std::atan2(p.y(), p.x()) * 180 / M_PI;
  return a < 0 ? a + 360 : a;
}
double angle_diff(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

TubeSpec straight(double length, double radius) {
  TubeSpec t;
  t.pieces = {{length}};
  t.radius = [radius](double, double) { return radius; };
  return t;
}

// Three sinus lobes: r = r0 + b g(s) (1 + cos 3 (theta - lobe)) / 2, g a parabolic bump of
// half-width w about s = zc.
TubeSpec sinus_tube(double zc, double w, double b, double lobe_deg) {
  TubeSpec t;
  t.pieces = {{0.08}};
  t.radius = [=](double s, double th) {
    const double u = (s - zc) / w, g = std::max(0.0, 1 - u * u);
    return 12 * mm + b * g * 0.5 * (1 + std::cos(3 * (th - lobe_deg * M_PI / 180)));
  };
  t.around = 96;
  t.spacing = 0.5 * mm;
  return t;
}

Options no_image() { return Options{}; }

}  // namespace

TEST(Sections, CylinderCutIsOneCircle) {
  const Tube tube = make_tube(straight(0.06, 12 * mm));
  const SurfaceCutter cutter(tube.surface);
  const auto loops = cutter.cut({Vec3(0, 0, 0.03), Vec3::UnitZ()});
  ASSERT_EQ(loops.size(), 1u);
  const double exact = M_PI * 144e-6, polygon = 0.5 * 64 * 144e-6 * std::sin(2 * M_PI / 64);
  EXPECT_NEAR(loop_area(loops[0], Vec3::UnitZ()), polygon, 1e-3 * exact);
  EXPECT_LT((loop_centroid(loops[0], Vec3::UnitZ()) - Vec3(0, 0, 0.03)).norm(), 1e-9);
  EXPECT_TRUE(loop_encloses(loops[0], Vec3(0.005, 0, 0.03), Vec3::UnitZ()));
  EXPECT_FALSE(loop_encloses(loops[0], Vec3(0.013, 0, 0.03), Vec3::UnitZ()));
  EXPECT_TRUE(star_shaped(loops[0], Vec3(0, 0, 0.03), Vec3::UnitX(), Vec3::UnitY()));
  Vec3 hit;
  ASSERT_TRUE(ray_exit(loops[0], Vec3(0, 0, 0.03), Vec3::UnitX(), &hit));
  EXPECT_NEAR(hit.x(), 12 * mm, 1e-9);
  for (double r : radius_by_azimuth(loops[0], Vec3(0, 0, 0.03), Vec3::UnitX(), Vec3::UnitY(), 36))
    EXPECT_NEAR(r, 12 * mm, 12 * mm * (1 - std::cos(M_PI / 64)) + 1e-12);
  // A tilted plane: an ellipse of area pi r^2 / cos(tilt).
  const Vec3 n = Vec3(std::sin(0.3), 0, std::cos(0.3));
  const auto tilted = cutter.cut({Vec3(0, 0, 0.03), n});
  ASSERT_EQ(tilted.size(), 1u);
  EXPECT_NEAR(loop_area(tilted[0], n), polygon / std::cos(0.3), 2e-3 * exact);
}

TEST(Sections, TheLoopAroundThePointIsChosen) {
  const Tube a = make_tube(straight(0.06, 10 * mm));
  TubeSpec sb = straight(0.04, 6 * mm);
  sb.inlet_tag = sb.outlet_tag = 1;
  Tube b = make_tube(sb);
  // Move the second tube 25 mm along x.
  for (vtkIdType i = 0; i < b.surface->GetNumberOfPoints(); ++i) {
    double p[3];
    b.surface->GetPoint(i, p);
    p[0] += 0.025;
    p[2] += 0.01;
    b.surface->GetPoints()->SetPoint(i, p);
  }
  const auto both = append_closed(a.surface, b.surface);
  const auto loops = SurfaceCutter(both).cut({Vec3(0, 0, 0.03), Vec3::UnitZ()});
  ASSERT_EQ(loops.size(), 2u);
  const int k = enclosing_loop(loops, Vec3(0.001, 0, 0.03), Vec3::UnitZ());
  ASSERT_GE(k, 0);
  EXPECT_NEAR(loop_area(loops[size_t(k)], Vec3::UnitZ()), M_PI * 1e-4, 3e-6);
  EXPECT_EQ(enclosing_loop(loops, Vec3(0.017, 0, 0.03), Vec3::UnitZ()), -1);
}

// No sinuses: ring plane landmarks/ring_distance (1.15) inlet diameters from the inlet, normal
// to the tube, commissure 0 towards the largest outlet (here the only one, past a bend
// towards +x), the rest 120 and 240 degrees on, right-handed about the downstream normal.
TEST(Landmarks, TubeWithoutSinusesFollowsTheInletDiameterRule) {
  TubeSpec spec;
  spec.pieces = {{0.05}, {0.03, 1.0}, {0.02}};
  spec.radius = [](double, double) { return 12 * mm; };
  const Tube tube = make_tube(spec);
  const Result r = find_landmarks(tube.surface, no_image(), "tube");
  EXPECT_FALSE(r.sinus.detected);
  EXPECT_LT(r.sinus.peak_lobe_ratio, 1.01);
  EXPECT_NEAR(r.inlet_diameter, 24 * mm, 0.05 * mm);
  EXPECT_NEAR(r.ring_point.z(), 1.15 * r.inlet_diameter, 0.3 * mm);
  EXPECT_LT(std::hypot(r.ring_point.x(), r.ring_point.y()), 0.1 * mm);
  EXPECT_LT(deg_between(r.ring_normal, Vec3::UnitZ()), 0.3);
  EXPECT_NEAR(r.ring_diameter, 24 * mm, 0.1 * mm);
  EXPECT_EQ(r.commissure_method, "largest outlet");
  EXPECT_LT(deg_between(r.reference, Vec3::UnitX()), 0.5);
  for (int k = 0; k < 3; ++k) {
    const Vec3 c = r.commissures[size_t(k)];
    EXPECT_LT(angle_diff(azimuth_z(c), 120.0 * k), 1.0) << "commissure " << k;
    EXPECT_NEAR(c.z(), r.ring_point.z() - 3 * mm, 0.05 * mm);
    EXPECT_NEAR(std::hypot(c.x(), c.y()), 12 * mm, 0.05 * mm);
  }
  for (int j = 0; j < 6; ++j) {
    const Vec3 v = r.stent_vertices[size_t(j)];
    EXPECT_LT(angle_diff(azimuth_z(v), 60.0 * j), 1.0) << "stent vertex " << j;
    EXPECT_NEAR(v.z(), r.ring_point.z(), 1e-6);
    EXPECT_NEAR(std::hypot(v.x(), v.y()), 12 * mm, 0.05 * mm);
  }
  // landmarks/commissure_azimuth turns them all.
  Options o;
  o.commissure_azimuth = 25;
  const Result turned = find_landmarks(tube.surface, o, "tube");
  EXPECT_LT(angle_diff(azimuth_z(turned.commissures[0]), 25), 1.0);
  EXPECT_LT(angle_diff(azimuth_z(turned.stent_vertices[1]), 85), 1.0);
}

// Three lobes centred at 30, 150, 270 degrees: the commissures lie between them (90, 210,
// 330), the stent vertices alternate commissure / sinus middle counter-clockwise about +z,
// and the ring plane lies ring_offset past the junction: the sinus centre plus half the lobe
// extent at landmarks/lobe_fraction (0.1) of the peak amplitude, i.e. zc + w sqrt(0.9).
TEST(Landmarks, SinusLobesGiveCommissuresAndTheJunction) {
  const double zc = 25 * mm, w = 8 * mm;
  const Tube tube = make_tube(sinus_tube(zc, w, 3 * mm, 30));
  const Result r = find_landmarks(tube.surface, no_image(), "sinus tube");
  ASSERT_TRUE(r.sinus.detected);
  EXPECT_GT(r.sinus.peak_lobe_ratio, 1.2);
  EXPECT_EQ(r.commissure_method, "sinus lobes");
  EXPECT_NEAR(r.sinus.s_widest, zc, 0.2 * mm);
  EXPECT_NEAR(r.sinus.s_stj, zc + w * std::sqrt(0.9), 0.4 * mm);
  EXPECT_NEAR(r.sinus.s_annulus, zc - w * std::sqrt(0.9), 0.4 * mm);
  EXPECT_NEAR(r.ring_point.z(), r.sinus.s_stj + 2 * mm, 0.1 * mm);
  EXPECT_LT(std::hypot(r.ring_point.x(), r.ring_point.y()), 0.1 * mm);
  EXPECT_LT(deg_between(r.ring_normal, Vec3::UnitZ()), 0.3);
  std::set<int> expected{90, 210, 330};
  const double a0 = azimuth_z(r.commissures[0]);
  for (int k = 0; k < 3; ++k) {
    const double a = azimuth_z(r.commissures[size_t(k)]);
    EXPECT_NEAR(angle_diff(a, a0 + 120 * k), 0, 1.0) << "commissures counter-clockwise about the normal";
    double best = 360;
    for (int e : expected) best = std::min(best, angle_diff(a, e));
    EXPECT_LT(best, 1.0) << "commissure " << k << " at " << a;
    EXPECT_NEAR((r.commissures[size_t(k)] - r.ring_point).dot(r.ring_normal), -3 * mm, 0.05 * mm);
  }
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(angle_diff(azimuth_z(r.stent_vertices[size_t(j)]), a0 + 60 * j), 0, 1.0);
  // With the harmonics fit the symmetric lobes give the same commissures.
  Options o;
  o.commissure_fit = "harmonics";
  const Result h = find_landmarks(tube.surface, o, "sinus tube");
  for (int k = 0; k < 3; ++k) {
    double best = 360;
    for (int e : expected) best = std::min(best, angle_diff(azimuth_z(h.commissures[size_t(k)]), e));
    EXPECT_LT(best, 1.5) << "harmonics fit, commissure " << k;
  }
}

TEST(Landmarks, RefusesASurfaceWithoutAnInlet) {
  TubeSpec spec = straight(0.06, 12 * mm);
  spec.inlet_tag = 3;
  spec.outlet_tag = 4;
  const Tube tube = make_tube(spec);
  try {
    find_landmarks(tube.surface, no_image(), "no-inlet.vtp");
    FAIL() << "accepted a surface without tag 2";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no inlet"), std::string::npos) << e.what();
  }
}

TEST(Landmarks, RefusesARingPlanePastTheEndOfTheVessel) {
  const Tube tube = make_tube(straight(0.02, 13 * mm));  // 20 mm long; the ring would lie 30 mm in
  try {
    find_landmarks(tube.surface, no_image(), "short.vtp");
    FAIL() << "accepted a ring plane outside the vessel";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the vessel"), std::string::npos) << e.what();
  }
}

TEST(Landmarks, RefusesARingPlaneThatCutsTwoLoops) {
  // A hairpin: the vessel turns back and runs down beside itself, 6 mm from its own wall, so the
  // ring plane (23 mm from the inlet) crosses it twice.
  TubeSpec spec;
  spec.pieces = {{0.04}, {M_PI * 0.013, M_PI}, {0.035}};
  spec.radius = [](double, double) { return 10 * mm; };
  const Tube tube = make_tube(spec);
  try {
    find_landmarks(tube.surface, no_image(), "hairpin.vtp");
    FAIL() << "accepted a ring plane that cuts two loops";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 loops"), std::string::npos) << e.what();
  }
}
