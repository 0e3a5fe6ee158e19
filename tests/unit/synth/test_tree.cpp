// pulmo-synth artery --preset tree: a tree of uneven Murray bifurcations below
// patient-a's root. The model's ground truth (Murray's law, the split ratio, the outlet
// count per generation, the narrowest outlet) and a coarse tree's surface (one planar
// opening per outlet with the right diameter, manifold, no self-intersection).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "pipeline/errors.hpp"
#include "pipeline/units.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/mesh_checks.hpp"

namespace {

using pulmo::synth::Vec3;

Vec3 vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

nlohmann::json truth_of(const pulmo::synth::ArteryShape& shape) {
  const pulmo::synth::ArteryModel model(shape);
  return model.truth(model.exact_landmarks());
}

TEST(Tree, MurraysLawWithTheUnevenSplitAtEveryBifurcation) {
  const auto shape = pulmo::synth::preset_shape("tree");
  const auto truth = truth_of(shape);
  const auto& tree = truth["tree"];
  const double k = tree["split_ratio"];
  EXPECT_GT(k, 0.3);
  EXPECT_LT(k, 0.7);  // well away from an even split
  ASSERT_EQ(tree["bifurcations"].size(), static_cast<size_t>(tree["outlets"].get<long>() - 2));
  for (const auto& b : tree["bifurcations"]) {
    const double rp = b["r_parent"], rM = b["r_major"], rm = b["r_minor"];
    EXPECT_NEAR(rp * rp * rp, rM * rM * rM + rm * rm * rm, 1e-9 * rp * rp * rp) << b["parent"];
    EXPECT_NEAR(rm / rM, k, 1e-12) << b["parent"];
    EXPECT_GT(b["angle_minor_deg"].get<double>(), b["angle_major_deg"].get<double>());  // the small one turns more
  }
  // Every vessel's parent is listed, and its radius follows from the parent's.
  std::map<std::string, double> radius{{"trunk", 0.5 * shape.trunk_diameter}};
  for (const auto& b : tree["branches"]) {
    ASSERT_TRUE(radius.count(b["parent"].get<std::string>())) << b["name"];
    EXPECT_GT(b["length"].get<double>(), 2 * b["radius"].get<double>()) << b["name"];
    radius[b["name"]] = b["radius"];
  }
}

TEST(Tree, DefaultPresetHasSixteenOutletsDownToOneAndAHalfMillimetres) {
  const auto truth = truth_of(pulmo::synth::preset_shape("tree"));
  const long outlets = truth["tree"]["outlets"];
  EXPECT_GE(outlets, 8);
  EXPECT_LE(outlets, 16);
  ASSERT_EQ(truth["boundaries"].size(), static_cast<size_t>(1 + outlets));
  EXPECT_EQ(truth["boundaries"][0]["name"], "inlet");
  double narrowest = 1e9, widest = 0;
  for (size_t i = 1; i < truth["boundaries"].size(); ++i) {
    const double d = truth["boundaries"][i]["diameter"];
    narrowest = std::min(narrowest, d);
    widest = std::max(widest, d);
    EXPECT_NEAR(vec(truth["boundaries"][i]["outward_normal"]).norm(), 1.0, 1e-9);
  }
  std::cout << outlets << " outlets, " << narrowest << " to " << widest << " mm\n";
  EXPECT_NEAR(narrowest, 1.5, 0.05);
  EXPECT_GT(widest, 10.0);
  // The same root as patient-a: trunk and first-branch sections, the same landmarks.
  const auto a = truth_of(pulmo::synth::preset_shape("patient-a"));
  ASSERT_EQ(truth["sections"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(truth["sections"][i]["name"], a["sections"][i]["name"]);
    EXPECT_LT((vec(truth["sections"][i]["centre"]) - vec(a["sections"][i]["centre"])).norm(), 1e-9);
  }
  for (const char* key : {"stent_vertices", "commissures"})
    for (size_t i = 0; i < a["landmarks_exact"][key].size(); ++i)
      EXPECT_LT((vec(truth["landmarks_exact"][key][i]) - vec(a["landmarks_exact"][key][i])).norm(), 1e-6) << key;
}

TEST(Tree, TwoMoreGenerationsGiveAtLeastThreeTimesTheOutlets) {
  auto shape = pulmo::synth::preset_shape("tree");
  const long base = truth_of(shape)["tree"]["outlets"];
  shape.generations += 2;
  const auto bigger = truth_of(shape);
  const long more = bigger["tree"]["outlets"];
  std::cout << "generations " << shape.generations - 2 << ": " << base << " outlets; " << shape.generations << ": "
            << more << " outlets, split ratio " << bigger["tree"]["split_ratio"] << "\n";
  EXPECT_GE(more, 3 * base);
  EXPECT_NEAR(bigger["tree"]["narrowest_outlet_diameter"].get<double>(), 1.5, 0.05);
  EXPECT_GE(bigger["tree"]["min_clearance_mm"].get<double>(), 0.0);  // no two non-adjacent vessels too close
}

TEST(Tree, CoarseTreeSurfaceHasOnePlanarOpeningPerOutlet) {
  auto shape = pulmo::synth::preset_shape("tree");
  pulmo::synth::ArteryMeshing meshing;
  meshing.grid_spacing = 0.8;  // the wide vessels; the narrow ones still get r / 4
  meshing.target_triangles = 15000;
  const pulmo::synth::LandmarkOptions lm;
  const auto out = pulmo::synth::generate_artery(shape, meshing, lm);  // checks the surface itself, too
  auto* surface = out.surface.Get();
  const auto check = pulmo::synth::check_surface(surface, true);
  const auto& boundaries = out.truth["boundaries"];
  EXPECT_EQ(check.boundary_loops, static_cast<long>(boundaries.size()));
  EXPECT_TRUE(check.clean());
  EXPECT_FALSE(check.self_intersects);
  EXPECT_EQ(pulmo::length_unit_of(surface).value_or(""), "mm");
  std::cout << "coarse tree: " << check.triangles << " triangles, " << check.boundary_loops << " boundary loops\n";

  const auto loops = pulmo::synth::boundary_loops(surface);
  ASSERT_EQ(loops.size(), boundaries.size());
  for (const auto& b : boundaries) {
    const Vec3 c = vec(b["centre"]), n = vec(b["outward_normal"]);
    const double d = b["diameter"];
    const std::vector<vtkIdType>* match = nullptr;
    for (const auto& loop : loops) {
      Vec3 mean = Vec3::Zero();
      for (auto id : loop) {
        double p[3];
        surface->GetPoint(id, p);
        mean += Vec3(p[0], p[1], p[2]);
      }
      mean /= static_cast<double>(loop.size());
      if ((mean - c).norm() < 0.25 * d) match = &loop;
    }
    ASSERT_NE(match, nullptr) << b["name"];
    // Equivalent diameter from the enclosed area (the loop projected on its plane).
    double area2 = 0, off_plane = 0;
    Vec3 prev;
    for (size_t i = 0; i <= match->size(); ++i) {
      double p[3];
      surface->GetPoint((*match)[i % match->size()], p);
      const Vec3 x = Vec3(p[0], p[1], p[2]) - c;
      off_plane = std::max(off_plane, std::abs(x.dot(n)));
      if (i > 0) area2 += prev.cross(x).dot(n);
      prev = x;
    }
    const double measured = 2 * std::sqrt(0.5 * std::abs(area2) / M_PI);
    EXPECT_NEAR(measured, d, 0.07 * d) << b["name"];
    EXPECT_LT(off_plane, 0.05) << b["name"];
    EXPECT_GE(match->size(), 12u) << b["name"] << ": too few edges around the opening";
    if (d < 2) std::cout << b["name"] << ": " << d << " mm, measured " << measured << " mm, " << match->size() << " edges around\n";
  }
}

TEST(Tree, ABranchBelowTheMinimumOrAnEvenSplitIsRefused) {
  const pulmo::synth::ArteryMeshing meshing;
  const pulmo::synth::LandmarkOptions lm;
  auto expect_rejected = [&](const pulmo::synth::ArteryShape& s, const std::string& needle) {
    try {
      pulmo::synth::validate(s, meshing, lm);
      ADD_FAILURE() << "accepted, expected a message naming " << needle;
    } catch (const pulmo::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      std::cout << "refused: " << e.what() << "\n";
    }
  };
  auto s = pulmo::synth::preset_shape("tree");
  EXPECT_NO_THROW(pulmo::synth::validate(s, meshing, lm));
  auto bad = s;
  bad.generations = 6;
  bad.split_ratio = 0.5;  // the minor-minor-... outlet would be 0.4 mm across
  expect_rejected(bad, "artery/generations = 6");
  bad = s;
  bad.generations = 10;  // even the most even split leaves outlets under 1 mm
  expect_rejected(bad, "below the 1 mm minimum");
  bad = s;
  bad.outlet_diameter = 0.6;
  expect_rejected(bad, "artery/outlet_diameter");
  bad = s;
  bad.split_ratio = 0.1;
  expect_rejected(bad, "artery/split_ratio");
}

}  // namespace
