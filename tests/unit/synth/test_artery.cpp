// pulmo-synth artery: the committed synthetic patients and the generator's parts,
// measured against the presets (diameters, topology, landmarks, noise).
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <vtkCellLocator.h>
#include <vtkCutter.h>
#include <vtkPlane.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "pipeline/errors.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/mesh_checks.hpp"

namespace {

using pulmo::synth::Vec3;

std::string case_dir(const std::string& name) { return std::string(PULMO_SOURCE_DIR) + "/data/cases/" + name; }

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  return nlohmann::json::parse(f);
}

Vec3 vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

// Equivalent diameter of the surface's cut by the plane (centre, normal), from the
// cut points within 1.6 radii of the centre (the loop around this vessel only).
double section_diameter(vtkPolyData* surface, const Vec3& centre, const Vec3& normal, double expected) {
  auto plane = vtkSmartPointer<vtkPlane>::New();
  plane->SetOrigin(centre.data());
  plane->SetNormal(normal.data());
  auto cutter = vtkSmartPointer<vtkCutter>::New();
  cutter->SetInputData(surface);
  cutter->SetCutFunction(plane);
  cutter->Update();
  auto* cut = cutter->GetOutput();
  double sum = 0;
  int n = 0;
  for (vtkIdType i = 0; i < cut->GetNumberOfPoints(); ++i) {
    double p[3];
    cut->GetPoint(i, p);
    const double r = (Vec3(p[0], p[1], p[2]) - centre).norm();
    if (r < 0.8 * expected) sum += r, ++n;
  }
  EXPECT_GT(n, 20);
  return n ? 2 * sum / n : 0;
}

double distance_to_surface(vtkCellLocator* locator, const Vec3& p) {
  double closest[3], d2;
  vtkIdType cell;
  int sub;
  double q[3] = {p.x(), p.y(), p.z()};
  locator->FindClosestPoint(q, closest, cell, sub, d2);
  return std::sqrt(d2);
}

class CommittedCase : public ::testing::TestWithParam<std::string> {};

TEST_P(CommittedCase, SurfaceIsOpenManifoldWithThreeLoopsAndNoSelfIntersection) {
  auto surface = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.vtp");
  const auto check = pulmo::synth::check_surface(surface, true);
  EXPECT_EQ(check.boundary_loops, 3);
  EXPECT_EQ(check.nonmanifold_edges, 0);
  EXPECT_EQ(check.nonmanifold_vertices, 0);
  EXPECT_EQ(check.inconsistent_edges, 0);
  EXPECT_EQ(check.degenerate_triangles, 0);
  EXPECT_FALSE(check.self_intersects);
  EXPECT_GT(check.triangles, 5000);
  EXPECT_LT(check.triangles, 60000);
  EXPECT_EQ(pulmo::length_unit_of(surface).value_or(""), "mm");
  auto stl = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.stl");
  EXPECT_EQ(stl->GetNumberOfCells(), surface->GetNumberOfCells());
}

TEST_P(CommittedCase, MidSectionDiametersWithinFivePercentOfThePreset) {
  auto surface = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.vtp");
  const auto truth = read_json(case_dir(GetParam()) + "/truth.json");
  const auto preset = pulmo::synth::preset_shape(GetParam());
  const std::map<std::string, double> wanted = {
      {"trunk", preset.trunk_diameter}, {"rpa", preset.rpa_diameter}, {"lpa", preset.lpa_diameter}};
  ASSERT_EQ(truth["sections"].size(), 3u);
  for (const auto& s : truth["sections"]) {
    const std::string name = s["name"];
    const double d = section_diameter(surface, vec(s["centre"]), vec(s["tangent"]), wanted.at(name));
    EXPECT_NEAR(d, wanted.at(name), 0.05 * wanted.at(name)) << GetParam() << " " << name;
    std::cout << GetParam() << " " << name << " diameter " << d << " mm (preset " << wanted.at(name) << ")\n";
  }
  EXPECT_GT(preset.rpa_diameter, preset.lpa_diameter);  // the right branch is the wider
  EXPECT_GT(preset.rpa_length, preset.lpa_length);      // and the longer
}

TEST_P(CommittedCase, BoundaryLoopsAreTheThreePlanarOpenings) {
  auto surface = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.vtp");
  const auto truth = read_json(case_dir(GetParam()) + "/truth.json");
  const auto loops = pulmo::synth::boundary_loops(surface);
  ASSERT_EQ(loops.size(), 3u);
  for (const auto& b : truth["boundaries"]) {
    const Vec3 c = vec(b["centre"]), n = vec(b["outward_normal"]);
    const double d = b["diameter"];
    bool matched = false;
    for (const auto& loop : loops) {
      Vec3 mean = Vec3::Zero();
      for (auto id : loop) {
        double p[3];
        surface->GetPoint(id, p);
        mean += Vec3(p[0], p[1], p[2]);
      }
      mean /= double(loop.size());
      if ((mean - c).norm() > 0.2 * d) continue;
      matched = true;
      double off_plane = 0, radius = 0;
      for (auto id : loop) {
        double p[3];
        surface->GetPoint(id, p);
        off_plane = std::max(off_plane, std::abs((Vec3(p[0], p[1], p[2]) - c).dot(n)));
        radius += (Vec3(p[0], p[1], p[2]) - c).norm() / double(loop.size());
      }
      EXPECT_LT(off_plane, 0.05) << b["name"];
      EXPECT_NEAR(2 * radius, d, 0.05 * d) << b["name"];
    }
    EXPECT_TRUE(matched) << b["name"];
  }
}

TEST_P(CommittedCase, ExactStentVerticesAndCommissuresLieOnTheWall) {
  auto surface = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.vtp");
  const auto truth = read_json(case_dir(GetParam()) + "/truth.json");
  auto locator = vtkSmartPointer<vtkCellLocator>::New();
  locator->SetDataSet(surface);
  locator->BuildLocator();
  const auto& exact = truth["landmarks_exact"];
  ASSERT_EQ(exact["stent_vertices"].size(), 6u);
  ASSERT_EQ(exact["commissures"].size(), 3u);
  for (const auto& p : exact["stent_vertices"]) EXPECT_LT(distance_to_surface(locator, vec(p)), 0.5);
  for (const auto& p : exact["commissures"]) EXPECT_LT(distance_to_surface(locator, vec(p)), 0.5);
  // The stent vertices lie in the ring plane, 60 degrees apart about the axis.
  const Vec3 centre = vec(exact["ring_plane"]["point"]), axis = vec(exact["ring_plane"]["normal"]);
  EXPECT_NEAR(axis.norm(), 1.0, 1e-9);
  for (size_t k = 0; k < 6; ++k) {
    const Vec3 a = vec(exact["stent_vertices"][k]) - centre, b = vec(exact["stent_vertices"][(k + 1) % 6]) - centre;
    EXPECT_NEAR(a.dot(axis), 0.0, 1e-6);
    const double angle = std::atan2(a.cross(b).dot(axis), a.dot(b)) * 180 / M_PI;
    EXPECT_NEAR(angle, 60.0, 0.5);  // counter-clockwise about the downstream normal
  }
  // Commissures upstream of the ring plane, at the azimuths of stent vertices 0, 2, 4.
  for (size_t k = 0; k < 3; ++k) {
    const Vec3 c = vec(exact["commissures"][k]) - centre, s = vec(exact["stent_vertices"][2 * k]) - centre;
    EXPECT_LT(c.dot(axis), -0.5);
    const Vec3 cp = c - c.dot(axis) * axis, sp = s - s.dot(axis) * axis;
    EXPECT_GT(cp.normalized().dot(sp.normalized()), std::cos(1.0 * M_PI / 180));
  }
}

TEST_P(CommittedCase, LandmarksFileIsNoisyByTheDeclaredAmount) {
  const auto lm = read_json(case_dir(GetParam()) + "/landmarks.json");
  const auto truth = read_json(case_dir(GetParam()) + "/truth.json");
  EXPECT_EQ(lm["unit"], "mm");
  const double noise = lm["noise_mm"];
  EXPECT_DOUBLE_EQ(noise, 0.5);
  double sq = 0;
  int n = 0;
  for (const char* key : {"stent_vertices", "commissures"})
    for (size_t i = 0; i < lm[key].size(); ++i, ++n)
      sq += (vec(lm[key][i]) - vec(truth["landmarks_exact"][key][i])).squaredNorm();
  const double rms = std::sqrt(sq / n);
  // Nine samples: a loose band around the requested RMS (the exact law is tested below).
  EXPECT_GT(rms, 0.25 * noise);
  EXPECT_LT(rms, 2.0 * noise);
}

TEST_P(CommittedCase, TriangleNormalsPointOutOfTheLumen) {
  auto surface = pulmo::read_surface(case_dir(GetParam()) + "/artery-open.vtp");
  const auto truth = read_json(case_dir(GetParam()) + "/truth.json");
  const auto normals = pulmo::synth::point_normals(surface);
  for (const auto& s : truth["sections"]) {
    const Vec3 c = vec(s["centre"]), t = vec(s["tangent"]);
    const double r = 0.5 * s["diameter"].get<double>();
    int outward = 0, inward = 0;
    for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) {
      double p[3];
      surface->GetPoint(i, p);
      const Vec3 d = Vec3(p[0], p[1], p[2]) - c;
      if (std::abs(d.dot(t)) > 2 || d.norm() > 1.3 * r) continue;  // a ring around the section
      (normals[static_cast<size_t>(i)].dot(d - d.dot(t) * t) > 0 ? outward : inward)++;
    }
    EXPECT_GT(outward, 50) << s["name"];
    EXPECT_EQ(inward, 0) << s["name"];
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, CommittedCase, ::testing::Values("patient-a", "patient-b"));

TEST(Landmarks, NoisyScatterHasTheRequestedRms) {
  pulmo::synth::Landmarks exact;
  for (auto& p : exact.stent_vertices) p = Vec3(1, 2, 3);
  for (auto& p : exact.commissures) p = Vec3(-1, 0, 4);
  exact.ring_point = Vec3::Zero();
  exact.ring_normal = Vec3::UnitZ();
  for (double noise : {0.5, 1.5}) {
    double sq = 0, tilt_sq = 0;
    long n = 0, m = 0;
    for (long seed = 0; seed < 400; ++seed) {
      const auto lm = pulmo::synth::perturb_landmarks(exact, noise, 12.0, seed);
      for (size_t k = 0; k < 6; ++k, ++n) sq += (lm.stent_vertices[k] - exact.stent_vertices[k]).squaredNorm();
      for (size_t k = 0; k < 3; ++k, ++n) sq += (lm.commissures[k] - exact.commissures[k]).squaredNorm();
      sq += lm.ring_point.squaredNorm(), ++n;
      tilt_sq += std::pow(std::acos(std::min(1.0, lm.ring_normal.dot(exact.ring_normal))), 2), ++m;
      EXPECT_NEAR(lm.ring_normal.norm(), 1.0, 1e-12);
    }
    EXPECT_NEAR(std::sqrt(sq / double(n)), noise, 0.03 * noise);  // 4000 samples: ~1.1 % std
    EXPECT_NEAR(std::sqrt(tilt_sq / double(m)), std::sqrt(2.0 / 3.0) * noise / 12.0, 0.1 * noise / 12.0);
  }
  const auto same = pulmo::synth::perturb_landmarks(exact, 0.0, 12.0, 3);
  EXPECT_EQ((same.commissures[1] - exact.commissures[1]).norm(), 0.0);
}

TEST(Artery, SurfaceRoughnessMatchesTheRequestedNoise) {
  // A coarse patient-b, with and without noise: the wall's distance from the exact lumen.
  auto shape = pulmo::synth::preset_shape("patient-b");
  pulmo::synth::ArteryMeshing meshing;
  meshing.grid_spacing = 0.75;
  meshing.target_triangles = 6000;
  const pulmo::synth::LandmarkOptions lm;
  const pulmo::synth::ArteryModel model(shape);
  for (double noise : {0.15, 0.3}) {
    meshing.surface_noise = noise;
    pulmo::synth::validate(shape, meshing, lm);
    auto surface = model.build_surface(meshing);
    // Back to the local frame: p_local = R^T (p - origin).
    Eigen::Matrix3d r;
    for (int c = 0; c < 3; ++c) r.col(c) = model.dir_to_patient(Vec3::Unit(c));
    double sq = 0;
    for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) {
      double p[3];
      surface->GetPoint(i, p);
      const Vec3 local = r.transpose() * (Vec3(p[0], p[1], p[2]) - shape.origin);
      sq += std::pow(model.lumen_local(local), 2);
    }
    const double rms = std::sqrt(sq / double(surface->GetNumberOfPoints()));
    std::cout << "surface noise " << noise << " mm: RMS distance from the exact lumen " << rms << " mm\n";
    EXPECT_NEAR(rms, noise, 0.05 * noise + 0.01);
    const auto check = pulmo::synth::check_surface(surface, true);
    EXPECT_EQ(check.boundary_loops, 3);
    EXPECT_TRUE(check.clean());
  }
}

TEST(Artery, BadParametersAreRejectedWithAClearMessage) {
  const pulmo::synth::ArteryMeshing meshing;
  const pulmo::synth::LandmarkOptions lm;
  auto expect_rejected = [&](pulmo::synth::ArteryShape s, pulmo::synth::ArteryMeshing m,
                             pulmo::synth::LandmarkOptions l, const std::string& needle) {
    try {
      pulmo::synth::validate(s, m, l);
      ADD_FAILURE() << "accepted, expected a message naming " << needle;
    } catch (const pulmo::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto s = pulmo::synth::preset_shape("patient-a");
  EXPECT_NO_THROW(pulmo::synth::validate(s, meshing, lm));
  auto bad = s;
  bad.trunk_diameter = -27;
  expect_rejected(bad, meshing, lm, "trunk_diameter");
  bad = s;
  bad.lpa_diameter = 28;
  expect_rejected(bad, meshing, lm, "lpa_diameter");
  auto noisy = lm;
  noisy.noise = 9;  // larger than the LPA radius
  expect_rejected(s, meshing, noisy, "landmarks/noise");
  auto rough = meshing;
  rough.surface_noise = 2;
  expect_rejected(s, rough, lm, "mesh/surface_noise");
  bad = s;
  bad.commissure_height = 30;
  expect_rejected(bad, meshing, lm, "commissure_height");
  EXPECT_THROW(pulmo::synth::preset_shape("patient-z"), pulmo::InputError);
}

}  // namespace
