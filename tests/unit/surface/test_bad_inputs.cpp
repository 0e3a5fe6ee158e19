// pulmo-surface refuses bad inputs with exit code 1, one line naming the stage, the file
// and the problem, and no output.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline/atomic_file.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "tubes.hpp"

namespace pulmo::surface::test {

void write_mesh(const TriMesh& m, const std::string& path, const std::string& unit) {
  write_surface(with_unit(m, unit), path);
}
vtkSmartPointer<vtkPolyData> with_unit(const TriMesh& m, const std::string& unit) {
  auto p = to_polydata(m);
  if (!unit.empty()) set_length_unit(p, unit);
  return p;
}

namespace {

namespace fs = std::filesystem;

struct StageRun {
  int code = -1;
  std::string err;
};

const fs::path work = fs::path(PULMO_BINARY_DIR) / "test-work" / "surface-bad-inputs";

StageRun run_stage(const std::string& args) {
  const char* bin = std::getenv("PULMO_BIN");
  const std::string exe = std::string(bin ? bin : PULMO_BINARY_DIR "/bin") + "/pulmo-surface";
  const fs::path err = work / "stderr.txt";
  const std::string cmd = exe + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  StageRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text_file(err.string());
  return r;
}

int lines(const std::string& s) {
  int n = 0;
  for (char ch : s) n += ch == '\n';
  return n;
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(work);
    fs::remove(out());
    fs::remove(work / "out.quality.json");
  }
  static std::string out() { return (work / "out.vtp").string(); }
  // Runs, then checks exit 1, one line "pulmo-surface: error: ..." holding `words`, and
  // no output left behind.
  void expect_refused(const std::string& args, const std::vector<std::string>& words) {
    const StageRun r = run_stage(args + " -o " + out());
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("pulmo-surface: ", 0), 0u) << r.err;
    for (const auto& w : words) EXPECT_NE(r.err.find(w), std::string::npos) << "missing '" << w << "' in: " << r.err;
    EXPECT_FALSE(fs::exists(out()));
    EXPECT_FALSE(fs::exists(work / "out.quality.json"));
  }
  std::string file(const std::string& name) const { return (work / name).string(); }
};

TEST_F(BadInput, NonManifoldEdge) {
  TriMesh t = make_tube(5, 40, 24, 9);
  // A fin on the edge between points 30 and 31: that edge then has three triangles.
  t.points.emplace_back(10, 10, 15);
  t.tris.push_back({30, 31, static_cast<int>(t.points.size()) - 1});
  write_mesh(t, file("fin.vtp"), "mm");
  expect_refused("-i " + file("fin.vtp"), {"fin.vtp", "not manifold", "more than two triangles", "mm"});
}

TEST_F(BadInput, SelfIntersection) {
  TriMesh t = make_tube(5, 40, 24, 9);
  t.points[4 * 24] = Vec3(-8, 0, 20);  // pushed through the opposite wall
  write_mesh(t, file("crossed.stl"));
  expect_refused("-i " + file("crossed.stl") + " --length-unit mm", {"crossed.stl", "intersects itself", "near ("});
}

TEST_F(BadInput, EmptyFile) {
  std::ofstream(file("empty.stl")).close();
  expect_refused("-i " + file("empty.stl") + " --length-unit mm", {"empty.stl", "empty"});
}

// A capped model in cm with ModelFaceID caps: the repository's own synthetic Y.
const std::string synthetic_y = std::string(PULMO_SOURCE_DIR) + "/tests/golden/inputs/synthetic-y-cm.vtp";

TEST_F(BadInput, ClosedSurfaceWhereHolesAreExpected) {
  // Its flat caps would be found and dropped (SurfaceReference.FlatFacesOfACappedModelAreItsCaps).
  expect_refused("-i " + synthetic_y + " --length-unit cm --set input/uncap_flat_faces=false",
                 {"synthetic-y-cm.vtp", "closed", "no open ends"});
}

TEST_F(BadInput, MoreHolesThanExpected) {
  expect_refused("-i " + synthetic_y + " --length-unit cm --set input/drop_cells_array=ModelFaceID " +
                     "--set input/drop_cell_values=3,4,5 --set input/max_open_ends=2",
                 {"3 open ends", "more than the 2 expected", "diameter"});
}

TEST_F(BadInput, ClippingPlaneMissesTheSurface) {
  write_mesh(make_tube(5, 40, 24, 9), file("tube.vtp"), "mm");
  expect_refused("-i " + file("tube.vtp") + " --set clip/planes=0,0,1,0,0,1", {"clipping plane 1", "misses the surface"});
}

TEST_F(BadInput, ClippingPointOutsideTheVessel) {
  write_mesh(make_tube(5, 40, 24, 9), file("tube.vtp"), "mm");
  expect_refused("-i " + file("tube.vtp") + " --set clip/planes=0.05,0,0.02,0,0,1", {"clipping plane 1", "outside the section"});
}

TEST_F(BadInput, MillimetresDeclaredAsMetres) {
  write_mesh(make_tube(5, 40, 24, 9), file("tube-mm.stl"));
  expect_refused("-i " + file("tube-mm.stl") + " --length-unit m", {"tube-mm.stl", "implausible", "42.43 m across"});
}

// No unit in the file, and none that makes it an artery's size (40 km in mm): refused.
TEST_F(BadInput, NoLengthUnitFits) {
  write_mesh(make_tube(5e6, 4e7, 24, 9), file("tube-nounit.stl"));
  expect_refused("-i " + file("tube-nounit.stl"), {"tube-nounit.stl", "does not say its length unit", "--length-unit"});
}

TEST_F(BadInput, OutletTooNarrowForTheRadiusSizing) {
  // A 10 mm tube (24-gon ends: 9.94 mm by area) with 2 cells per radius needs 2.49 mm edges
  // at its ends; a minimum edge of 3 mm cannot give them: refused before remeshing, naming
  // the cap (the inlet, first of two alike ends), its diameter and the edge it needs.
  write_mesh(make_tube(5, 40, 24, 9), file("tube-narrow.vtp"), "mm");
  expect_refused("-i " + file("tube-narrow.vtp") +
                     " --set remesh/sizing=radius --set remesh/cells_per_radius=2 --set remesh/min_edge_length=0.003",
                 {"tube-narrow.vtp", " (tag 2) is 9.94 mm across", "needs an edge length of 2.49 mm",
                  "remesh/min_edge_length"});
}

TEST_F(BadInput, WrongNumberOfEnds) {
  write_mesh(make_tube(5, 40, 24, 9), file("tube.vtp"), "mm");
  expect_refused("-i " + file("tube.vtp") + " --set caps/expected_ends=3", {"2 open ends", "3 are expected"});
}

TEST(GoodInput, WritesSurfaceAndReport) {
  fs::create_directories(work);
  write_mesh(make_tube(5, 40, 24, 9), (work / "ok.vtp").string(), "mm");
  const std::string o = (work / "ok-out.vtp").string();
  const StageRun r = run_stage("-i " + (work / "ok.vtp").string() + " -o " + o + " --set remesh/edge_length=0.003 --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(o));
  EXPECT_TRUE(fs::exists(work / "ok-out.quality.json"));
  EXPECT_TRUE(fs::exists(o + ".provenance.json"));
}

TEST(GoodInput, InletOptionAndExpressionSizing) {
  fs::create_directories(work);
  write_mesh(make_tube(5, 40, 24, 9), (work / "ok2.vtp").string(), "mm");
  const std::string o = (work / "ok2-out.vtp").string();
  // --inlet in metres: the end at z = 40 mm becomes tag 2.
  const StageRun r = run_stage("-i " + (work / "ok2.vtp").string() + " -o " + o + " --inlet 0,0,0.041 --quiet" +
                               " --set remesh/sizing=expression --set 'remesh/expression=0.0015+0.05*abs(z-0.02)'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto q = nlohmann::json::parse(read_text_file((work / "ok2-out.quality.json").string()));
  EXPECT_EQ(q["caps"][0]["tag"], 2);
  EXPECT_NEAR(q["caps"][0]["centroid_m"][2].get<double>(), 0.04, 1e-9);
  EXPECT_EQ(q["length_unit_assumed"], "mm");
  EXPECT_NEAR(q["quality"]["target_edge_length"]["min"].get<double>(), 0.0015, 1e-4);
  EXPECT_NEAR(q["quality"]["target_edge_length"]["max"].get<double>(), 0.0015 + 0.05 * 0.02, 1e-4);
  EXPECT_NEAR(q["quality"]["edge_length"]["ratio_to_target"]["mean"].get<double>(), 1.0, 0.15);
}

}  // namespace
}  // namespace pulmo::surface::test
