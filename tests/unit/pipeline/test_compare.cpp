// pulmo-compare's own tests, including the cases that must fail.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSphereSource.h>

#include "pipeline/compare/compare.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
fs::path dir() {
  static fs::path p = [] {
    fs::path d = fs::temp_directory_path() / "pulmo-unit-compare";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return p;
}

vtkSmartPointer<vtkPolyData> sphere(int resolution, double bump = 0) {
  auto s = vtkSmartPointer<vtkSphereSource>::New();
  s->SetThetaResolution(resolution);
  s->SetPhiResolution(resolution);
  s->Update();
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->DeepCopy(s->GetOutput());
  pd->GetPointData()->RemoveArray("Normals");
  auto p = vtkSmartPointer<vtkDoubleArray>::New();
  p->SetName("pressure");
  for (vtkIdType i = 0; i < pd->GetNumberOfPoints(); ++i) p->InsertNextValue(100.0 + i + (i == 3 ? bump : 0));
  pd->GetPointData()->AddArray(p);
  pulmo::set_cell_tags(pd, std::vector<int>(static_cast<size_t>(pd->GetNumberOfCells()), 1));
  pulmo::set_length_unit(pd, "m");
  return pd;
}

std::string save(vtkPolyData* pd, const std::string& name) {
  const std::string path = (dir() / name).string();
  pulmo::write_surface(pd, path);
  return path;
}

json exact_tolerances() {
  return json::parse(R"({"topology": "exact", "fields": {
      "Points": {"abs": 1e-12}, "pressure": {"abs": 1e-6, "rel": 1e-9},
      "CellEntityIds": {"abs": 0}, "LengthUnit": {"exact": true}}})");
}
}  // namespace

TEST(Compare, IdenticalFilesPass) {
  const auto a = save(sphere(12), "a.vtp");
  const auto r = pulmo::compare::compare_files(a, a, exact_tolerances());
  EXPECT_TRUE(r.ok()) << r.text();
  EXPECT_EQ(r.fields.size(), 4u);
}

TEST(Compare, ValueBeyondToleranceFailsAndIsCounted) {
  const auto a = save(sphere(12, 1e-3), "bumped.vtp");
  const auto b = save(sphere(12), "b.vtp");
  const auto r = pulmo::compare::compare_files(a, b, exact_tolerances());
  EXPECT_FALSE(r.ok());
  bool seen = false;
  for (const auto& f : r.fields)
    if (f.name == "pressure") {
      seen = true;
      EXPECT_EQ(f.off, 1u);
      EXPECT_NEAR(f.max_abs_diff, 1e-3, 1e-12);
    } else {
      EXPECT_TRUE(f.ok()) << f.name;  // every other field was still checked
    }
  EXPECT_TRUE(seen);
  // Within a looser tolerance the same files pass.
  auto loose = exact_tolerances();
  loose["fields"]["pressure"]["abs"] = 2e-3;
  EXPECT_TRUE(pulmo::compare::compare_files(a, b, loose).ok());
}

TEST(Compare, FieldWithoutToleranceFails) {
  const auto a = save(sphere(12), "c.vtp");
  auto tol = exact_tolerances();
  tol["fields"].erase("pressure");
  const auto r = pulmo::compare::compare_files(a, a, tol);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.text().find("no tolerance"), std::string::npos) << r.text();
}

TEST(Compare, ChangedTopologyFails) {
  const auto a = save(sphere(12), "d.vtp");
  const auto b = save(sphere(14), "e.vtp");
  const auto r = pulmo::compare::compare_files(a, b, exact_tolerances());
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.topology_problems.empty()) << r.text();
}

TEST(Compare, InvariantsAcceptARemeshWithinBoundsAndRejectTagChanges) {
  const auto a = save(sphere(40), "fine.vtp");
  const auto b = save(sphere(41), "fine2.vtp");
  json tol = json::parse(R"({"topology": "invariants",
      "invariants": {"count_percent": 10, "area_rel": 0.01, "cell_entity_ids": true},
      "fields": {"Points": {"abs": 0.01}, "pressure": {"abs": 100, "rel": 0.1},
                 "CellEntityIds": {"abs": 0}, "LengthUnit": {"exact": true}}})");
  const auto r = pulmo::compare::compare_files(a, b, tol);
  EXPECT_TRUE(r.ok()) << r.text();
  auto retagged = sphere(41);
  pulmo::set_cell_tags(retagged, std::vector<int>(static_cast<size_t>(retagged->GetNumberOfCells()), 2));
  const auto c = save(retagged, "retagged.vtp");
  EXPECT_FALSE(pulmo::compare::compare_files(c, b, tol).ok());
}

TEST(Compare, HausdorffDistanceBoundsTheSurfaceShape) {
  // Two remeshes of the unit-diameter sphere lie within their chord error of each other
  // (well below 0.005 at 40 divisions); the same sphere moved by 0.02 along x is 0.02 away.
  const auto a = save(sphere(40), "h-fine.vtp");
  const auto b = save(sphere(41), "h-fine2.vtp");
  json tol = json::parse(R"({"topology": "invariants", "invariants": {"count_percent": 10, "hausdorff_abs": 0.005},
      "fields": {"Points": {"abs": 0.05}, "pressure": {"abs": 100, "rel": 0.1}, "CellEntityIds": {"abs": 0},
                 "LengthUnit": {"exact": true}}})");
  const auto r = pulmo::compare::compare_files(a, b, tol);
  EXPECT_TRUE(r.ok()) << r.text();
  EXPECT_NE(r.text().find("Hausdorff distance"), std::string::npos) << r.text();
  auto moved = sphere(41);
  for (vtkIdType i = 0; i < moved->GetNumberOfPoints(); ++i) {
    double x[3];
    moved->GetPoint(i, x);
    x[0] += 0.02;
    moved->GetPoints()->SetPoint(i, x);
  }
  const auto m = save(moved, "h-moved.vtp");
  const auto rm = pulmo::compare::compare_files(m, b, tol);
  EXPECT_FALSE(rm.ok()) << rm.text();
  ASSERT_FALSE(rm.topology_problems.empty());
  EXPECT_NE(rm.topology_problems[0].find("Hausdorff distance 0.02"), std::string::npos) << rm.text();
}

TEST(Compare, CsvColumnsAreFields) {
  const std::string a = (dir() / "a.csv").string(), b = (dir() / "b.csv").string();
  std::ofstream(a) << "t,c\n0,0\n0.1,0.5\n";
  std::ofstream(b) << "t,c\n0,0\n0.1,0.5001\n";
  json tol = json::parse(R"({"fields": {"t": {"abs": 1e-12}, "c": {"abs": 1e-3}}})");
  EXPECT_TRUE(pulmo::compare::compare_files(a, b, tol).ok());
  tol["fields"]["c"]["abs"] = 1e-6;
  EXPECT_FALSE(pulmo::compare::compare_files(a, b, tol).ok());
  std::ofstream(a) << "t,c\n0,0\n";
  EXPECT_FALSE(pulmo::compare::compare_files(a, b, tol).ok());
}
