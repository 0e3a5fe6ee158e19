// Placement on a synthetic root with a known ground truth (no pulmo-synth needed): centre,
// axis, commissure angles, attachment on the wall, nothing outside the lumen, no gap.
#include <cmath>

#include <gtest/gtest.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/schemas.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/valve_checks.hpp"
#include "synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {

RootShape tilted_root() {
  RootShape s;
  s.to_patient.R = rotation_about(Vec3(1, -2, 0.5).normalized(), 0.7);
  s.to_patient.t = Vec3(0.01, -0.04, 0.12);
  return s;
}

struct Placed {
  RootShape shape = tilted_root();
  TestValve valve;
  Truth truth;
  vtkSmartPointer<vtkPolyData> root;
  std::unique_ptr<Lumen> lumen;
  ValveTemplate tpl;
  Placement placement;
  explicit Placed(double noise, unsigned seed = 1) {
    root = make_root(shape);
    lumen = std::make_unique<Lumen>(root, "root");
    const auto lm_json = make_landmarks(shape, valve, noise, seed, &truth);
    const std::string lm_path = write_temp_text(lm_json.dump(), "lm.json");
    tpl = read_template(write_temp(make_test_valve(valve), "template.vtp"), "", true);
    placement = place_valve(tpl, *lumen, read_landmarks(lm_path, ""), PlaceOptions{}, "root", lm_path);
  }
  double commissure_error_deg() const {
    double worst = 0;
    for (const auto& c : placement.commissures) {
      double best = 1e9;
      for (double t : truth.commissure_deg)
        best = std::min(best, std::abs(std::remainder(azimuth_deg(truth, c) - t, 360.0)));
      worst = std::max(worst, best);
    }
    return worst;
  }
};

}  // namespace

TEST(Template, FrameAndCommissuresOfTheTestValve) {
  const auto tpl = read_template(write_temp(make_test_valve({}), "t.vtp"), "", true);
  EXPECT_EQ(tpl.leaflets, 3);
  EXPECT_NEAR(tpl.axis.dot(Vec3::UnitZ()), 1, 1e-12);
  EXPECT_NEAR(tpl.stent_circle.radius, 10e-3, 1e-12);
  for (int k = 0; k < 3; ++k) {
    const Vec3 c = tpl.commissures[size_t(k)];
    EXPECT_NEAR(c.z(), 10e-3, 1e-9);
    EXPECT_NEAR(std::hypot(c.x(), c.y()), 10e-3, 1e-9);
  }
}

TEST(Placement, MeetsTheTruthWithHalfAMillimetreOfLandmarkNoise) {
  for (unsigned seed : {1u, 2u}) {
    Placed p(0.5e-3, seed);
    const auto& pl = p.placement;
    EXPECT_LT((pl.centre - p.truth.centre).norm(), 0.5e-3) << "seed " << seed;
    EXPECT_LT(angle_between(pl.axis, p.truth.axis) * 180 / M_PI, 2.0) << "seed " << seed;
    EXPECT_LT(p.commissure_error_deg(), 2.0) << "seed " << seed;
    EXPECT_NEAR(pl.scale, 1.2, 0.02);
    EXPECT_LT(pl.max_attachment_wall_distance, 0.3e-3);
    EXPECT_LE(pl.max_signed_distance, 0.0);
    EXPECT_LT(pl.icp.rms, 0.3e-3);
    EXPECT_GT(pl.icp.iterations, 0);
    // Normals point downstream, leaflet by leaflet.
    const Points n = point_normals(pl.valve);
    Vec3 mean = Vec3::Zero();
    for (const auto& v : n) mean += v;
    EXPECT_GT(mean.normalized().dot(p.truth.axis), 0.5);
    // The resize weight is 1 on the attachment line and 0 at the centre of the leaflets.
    auto* w = pl.valve->GetPointData()->GetArray("ResizeWeight");
    auto* a = pl.valve->GetPointData()->GetArray("Attachment");
    ASSERT_TRUE(w && a);
    for (vtkIdType i = 0; i < w->GetNumberOfTuples(); ++i)
      if (a->GetComponent(i, 0) > 0.5) {
        EXPECT_EQ(w->GetComponent(i, 0), 1.0);
      }
    EXPECT_EQ(w->GetComponent(0, 0), 0.0);  // point 0: the centre of leaflet 0
    const double gap = widest_gap(pl.valve, *p.lumen, pl.centre, pl.axis, 4e-4);
    EXPECT_LT(gap, 2.5e-3);
  }
}

TEST(Placement, ExactLandmarksGiveTheTruthClosely) {
  Placed p(0.0);
  EXPECT_LT((p.placement.centre - p.truth.centre).norm(), 0.1e-3);
  EXPECT_LT(angle_between(p.placement.axis, p.truth.axis) * 180 / M_PI, 0.3);
  EXPECT_LT(p.commissure_error_deg(), 0.3);
}

TEST(Placement, LandmarksAwayFromTheWallAreAnInputError) {
  RootShape s = tilted_root();
  auto root = make_root(s);
  Lumen lumen(root, "root");
  auto lm = make_landmarks(s, {}, 0, 1, nullptr);
  lm["commissures"][1] = {lm["commissures"][1][0].get<double>() + 5.0, lm["commissures"][1][1],
                          lm["commissures"][1][2]};
  const std::string path = write_temp_text(lm.dump(), "far.json");
  const auto tpl = read_template(write_temp(make_test_valve({}), "t2.vtp"), "", true);
  try {
    place_valve(tpl, lumen, read_landmarks(path, ""), {}, "root", path);
    FAIL() << "no error";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("commissure 1"), std::string::npos) << e.what();
  }
}

TEST(Placement, ARingPlaneThatMissesTheArteryIsAnInputError) {
  RootShape s = tilted_root();
  auto root = make_root(s);
  Lumen lumen(root, "root");
  auto lm = make_landmarks(s, {}, 0, 1, nullptr);
  lm["ring_plane"]["point"] = {1000.0, 1000.0, 1000.0};
  const std::string path = write_temp_text(lm.dump(), "miss.json");
  const auto tpl = read_template(write_temp(make_test_valve({}), "t3.vtp"), "", true);
  EXPECT_THROW(place_valve(tpl, lumen, read_landmarks(path, ""), {}, "root", path), pulmo::InputError);
}

TEST(Landmarks, WithoutAUnitAreAnInputErrorUnlessTheCommandLineGivesOne) {
  auto lm = make_landmarks(tilted_root(), {}, 0, 1, nullptr);
  lm.erase("unit");
  const std::string path = write_temp_text(lm.dump(), "nounit.json");
  EXPECT_THROW(read_landmarks(path, ""), pulmo::InputError);
  const Landmarks l = read_landmarks(path, "mm");
  EXPECT_NEAR(l.stent_vertices[0].norm(), Vec3(lm["stent_vertices"][0][0], lm["stent_vertices"][0][1],
                                                lm["stent_vertices"][0][2]).norm() * 1e-3, 1e-12);
}

TEST(UserValve, ArraysFromConnectivityBoundaryAndDifference) {
  TestValve v;
  const std::string closed = write_temp(make_test_valve(v), "user-closed.vtp");
  const std::string open = write_temp(make_test_valve(v, true), "user-open.vtp");
  const auto reference = read_template(closed, "", true);
  const auto user = template_from_surfaces(closed, open, "", {});
  auto* l_ref = reference.surface->GetPointData()->GetArray("LeafletId");
  auto* l_user = user.surface->GetPointData()->GetArray("LeafletId");
  auto* a_ref = reference.surface->GetPointData()->GetArray("Attachment");
  auto* a_user = user.surface->GetPointData()->GetArray("Attachment");
  auto* f_ref = reference.surface->GetPointData()->GetArray("FreeEdge");
  auto* f_user = user.surface->GetPointData()->GetArray("FreeEdge");
  auto* g_ref = reference.surface->GetPointData()->GetArray("OpenDisplacement");
  auto* g_user = user.surface->GetPointData()->GetArray("OpenDisplacement");
  int attachment_mismatch = 0, free_mismatch = 0;
  for (vtkIdType i = 0; i < reference.surface->GetNumberOfPoints(); ++i) {
    EXPECT_EQ(l_ref->GetComponent(i, 0), l_user->GetComponent(i, 0));
    attachment_mismatch += a_ref->GetComponent(i, 0) != a_user->GetComponent(i, 0);
    // The commissure points are on both lines in the reference, on the attachment here.
    free_mismatch += f_ref->GetComponent(i, 0) != f_user->GetComponent(i, 0) && a_ref->GetComponent(i, 0) == 0;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(g_ref->GetComponent(i, c), g_user->GetComponent(i, c), 1e-12);
  }
  EXPECT_EQ(attachment_mismatch, 0);
  EXPECT_EQ(free_mismatch, 0);
  EXPECT_NEAR(angle_between(user.axis, Vec3::UnitZ()), 0, 1e-6);
}

TEST(UserValve, DifferentConnectivityIsAnInputError) {
  TestValve v;
  const std::string closed = write_temp(make_test_valve(v), "user-closed2.vtp");
  v.rows = 12;
  const std::string open = write_temp(make_test_valve(v, true), "user-open2.vtp");
  try {
    template_from_surfaces(closed, open, "", {});
    FAIL() << "no error";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("connectivity"), std::string::npos) << e.what();
  }
}
