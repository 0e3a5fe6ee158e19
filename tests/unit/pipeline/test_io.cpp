// Readers, writers, units and provenance of the pipeline library.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <vtkCellData.h>
#include <vtkCubeSource.h>
#include <vtkPolyData.h>
#include <vtkTriangleFilter.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/provenance.hpp"
#include "pipeline/sha256.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"

namespace fs = std::filesystem;

namespace {
fs::path dir() {
  static fs::path p = [] {
    fs::path d = fs::temp_directory_path() / "pulmo-unit-io";
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return p;
}
vtkSmartPointer<vtkPolyData> cube_mm() {
  auto c = vtkSmartPointer<vtkCubeSource>::New();
  c->SetXLength(20), c->SetYLength(20), c->SetZLength(20);
  auto t = vtkSmartPointer<vtkTriangleFilter>::New();
  t->SetInputConnection(c->GetOutputPort());
  t->Update();
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->DeepCopy(t->GetOutput());
  return pd;
}
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const pulmo::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(VtkIo, EveryFormatRoundTrips) {
  pulmo::silence_vtk_output();
  auto cube = cube_mm();
  for (const std::string ext : {".vtp", ".stl", ".ply", ".obj"}) {
    const std::string path = (dir() / ("cube" + ext)).string();
    pulmo::write_surface(cube, path);
    auto back = pulmo::read_surface(path);
    EXPECT_EQ(back->GetNumberOfPolys(), 12) << ext;
  }
  // An .obj as other tools write it.
  const std::string obj = (dir() / "tri.obj").string();
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(pulmo::read_surface(obj)->GetNumberOfPolys(), 1);
}

TEST(VtkIo, BadFilesAreInputErrorsNamingTheFile) {
  pulmo::silence_vtk_output();
  const std::string empty = (dir() / "empty.stl").string();
  std::ofstream(empty).close();
  EXPECT_NE(error_of([&] { pulmo::read_surface(empty); }).find("empty.stl' is empty"), std::string::npos);
  const std::string garbage = (dir() / "garbage.vtp").string();
  std::ofstream(garbage) << "this is not xml";
  EXPECT_NE(error_of([&] { pulmo::read_surface(garbage); }).find("garbage.vtp"), std::string::npos);
  EXPECT_NE(error_of([&] { pulmo::read_surface((dir() / "none.stl").string()); }).find("does not exist"),
            std::string::npos);
  const std::string txt = (dir() / "surface.txt").string();
  std::ofstream(txt) << "x";
  EXPECT_NE(error_of([&] { pulmo::read_surface(txt); }).find("unknown format"), std::string::npos);
  EXPECT_NE(error_of([&] { pulmo::read_volume_mesh(garbage); }).find("expected a .vtu"), std::string::npos);
}

TEST(Units, ResolutionAndScaling) {
  auto cube = cube_mm();
  EXPECT_NE(error_of([&] { pulmo::resolve_length_unit("", cube, "cube.stl"); }).find("--length-unit"),
            std::string::npos);
  EXPECT_EQ(pulmo::resolve_length_unit("mm", cube, "cube.stl"), "mm");
  EXPECT_NE(error_of([&] { pulmo::resolve_length_unit("inch", cube, "cube.stl"); }).find("'inch'"),
            std::string::npos);
  pulmo::scale_to_metres(cube, pulmo::metres_per("mm", "test"));
  EXPECT_EQ(*pulmo::length_unit_of(cube), "m");
  EXPECT_EQ(pulmo::resolve_length_unit("", cube, "cube.vtp"), "m");
  double b[6];
  cube->GetBounds(b);
  EXPECT_NEAR(b[1] - b[0], 0.02, 1e-9);  // vtkCubeSource points are float
}

TEST(Tags, CellEntityIdsAndNamesRoundTripThroughAFile) {
  auto cube = cube_mm();
  std::vector<int> tags(12, pulmo::tag_wall);
  tags[0] = tags[1] = pulmo::tag_inlet;
  pulmo::set_cell_tags(cube, tags);
  pulmo::set_boundary_names(cube, {{1, "wall"}, {2, "inlet"}, {3, "outlet_rpa"}});
  const std::string path = (dir() / "tagged.vtp").string();
  pulmo::write_surface(cube, path);
  auto back = pulmo::read_surface(path);
  EXPECT_EQ(pulmo::read_cell_tags(back, path), tags);
  const auto names = pulmo::read_boundary_names(back);
  EXPECT_EQ(names.at(3), "outlet_rpa");
  back->GetCellData()->RemoveArray(pulmo::cell_entity_ids);
  EXPECT_NE(error_of([&] { pulmo::read_cell_tags(back, path); }).find("no CellEntityIds"), std::string::npos);
}

TEST(Provenance, SidecarsHoldHashesAndParameters) {
  const std::string input = (dir() / "input.txt").string();
  pulmo::write_text_file(input, "abc");
  pulmo::Provenance p;
  p.stage = "pulmo-test";
  p.used_prm = "set a = 1\n";
  p.inputs = {input};
  const std::string out = (dir() / "out.vtp").string();
  pulmo::write_provenance(out, p);
  const auto j = nlohmann::json::parse(pulmo::read_text_file(out + ".provenance.json"));
  EXPECT_EQ(j["stage"], "pulmo-test");
  EXPECT_EQ(j["inputs"][0]["sha256"], pulmo::sha256_hex("abc"));
  EXPECT_FALSE(j["git_commit"].get<std::string>().empty());
  EXPECT_EQ(pulmo::read_text_file(out + ".used.prm"), "set a = 1\n");
}
