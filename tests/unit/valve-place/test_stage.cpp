// pulmo-valve-place and pulmo-valve-open seen from the shell: a full run, and each bad
// input the issue names gives one clear line, exit 1 and no output.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/vtk_io.hpp"
#include "synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {

std::string bin(const std::string& stage) {
  const char* b = std::getenv("PULMO_BIN");
  return std::string(b ? b : PULMO_BINARY_DIR "/bin") + "/" + stage;
}

struct StageRun {
  int code;
  std::string err;
};

StageRun run(const std::string& args, const std::string& stage = "pulmo-valve-place") {
  const std::string err_file = ::testing::TempDir() + "valve-place-stage.err";
  const int status = std::system((bin(stage) + " " + args + " -q 2> " + err_file).c_str());
  std::stringstream s;
  s << std::ifstream(err_file).rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, s.str()};
}

bool exists(const std::string& p) { return bool(std::ifstream(p)); }

struct Inputs {
  std::string root, tpl, lm;
  Inputs() {
    RootShape s;
    s.to_patient.R = rotation_about(Vec3(0.3, 1, 0).normalized(), 0.4);
    root = write_temp(make_root(s), "stage-root.vtp");
    tpl = write_temp(make_test_valve({}), "stage-template.vtp");
    lm = write_temp_text(make_landmarks(s, {}, 0.5e-3, 3, nullptr).dump(), "stage-lm.json");
  }
  std::string place_args(const std::string& out) const {
    return "--template " + tpl + " --artery " + root + " --landmarks " + lm + " -o " + out;
  }
};

void expect_input_error(const StageRun& r, const std::string& out, const std::string& words) {
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(words), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  EXPECT_FALSE(exists(out));
}

}  // namespace

TEST(Stages, PlaceThenOpen) {
  Inputs in;
  const std::string closed = ::testing::TempDir() + "valve-place-closed.vtp";
  const std::string valve = ::testing::TempDir() + "valve-place-valve.vtp";
  const std::string open = ::testing::TempDir() + "valve-place-valve.open.vtp";
  StageRun r = run(in.place_args(closed));
  ASSERT_EQ(r.code, 0) << r.err;
  auto c = pulmo::read_surface(closed);
  for (const char* a : {"LeafletId", "Attachment", "FreeEdge", "ResizeWeight", "Normals"})
    EXPECT_NE(c->GetPointData()->GetArray(a), nullptr) << a;
  EXPECT_NE(c->GetFieldData()->GetArray("TemplateToPatient"), nullptr);
  EXPECT_TRUE(exists(closed + ".provenance.json"));
  r = run("--valve " + closed + " --template " + in.tpl + " --artery " + in.root + " -o " + valve, "pulmo-valve-open");
  ASSERT_EQ(r.code, 0) << r.err;
  auto v = pulmo::read_surface(valve);
  auto o = pulmo::read_surface(open);
  vtkDataArray* g = v->GetPointData()->GetArray("OpenDisplacement");
  ASSERT_NE(g, nullptr);
  ASSERT_EQ(o->GetNumberOfPoints(), v->GetNumberOfPoints());
  double worst = 0;
  for (vtkIdType i = 0; i < v->GetNumberOfPoints(); ++i) {
    Vec3 x, y, d;
    v->GetPoint(i, x.data());
    o->GetPoint(i, y.data());
    g->GetTuple(i, d.data());
    worst = std::max(worst, (x + d - y).norm());
  }
  EXPECT_LT(worst, 1e-9);  // closed + 1.0 g is the open valve
}

TEST(Stages, LandmarksWithoutAUnit) {
  Inputs in;
  auto lm = read_json(in.lm);
  lm.erase("unit");
  in.lm = write_temp_text(lm.dump(), "stage-nounit.json");
  const std::string out = ::testing::TempDir() + "valve-place-nounit.vtp";
  expect_input_error(run(in.place_args(out)), out, "length unit");
}

TEST(Stages, LandmarksNotNearTheWall) {
  Inputs in;
  auto lm = read_json(in.lm);
  lm["stent_vertices"][2][0] = lm["stent_vertices"][2][0].get<double>() - 6;
  in.lm = write_temp_text(lm.dump(), "stage-far.json");
  const std::string out = ::testing::TempDir() + "valve-place-far.vtp";
  expect_input_error(run(in.place_args(out)), out, "stent vertex 2 lies");
}

TEST(Stages, RingPlaneThatMissesTheArtery) {
  Inputs in;
  auto lm = read_json(in.lm);
  lm["ring_plane"]["point"] = {500.0, 500.0, -500.0};
  in.lm = write_temp_text(lm.dump(), "stage-miss.json");
  const std::string out = ::testing::TempDir() + "valve-place-miss.vtp";
  expect_input_error(run(in.place_args(out)), out, "misses the artery");
}

TEST(Stages, TemplateWithoutOpenDisplacement) {
  Inputs in;
  auto t = make_test_valve({});
  t->GetPointData()->RemoveArray("OpenDisplacement");
  in.tpl = write_temp(t, "stage-noopen.vtp");
  const std::string out = ::testing::TempDir() + "valve-place-noopen.vtp";
  expect_input_error(run(in.place_args(out)), out, "OpenDisplacement");
}

TEST(Stages, UserValveWithDifferentConnectivity) {
  Inputs in;
  TestValve v;
  v.rows = 10;
  const std::string open = write_temp(make_test_valve(v, true), "stage-user-open.vtp");
  const std::string closed = write_temp(make_test_valve({}, true), "stage-user-closed.vtp");
  const std::string out = ::testing::TempDir() + "valve-place-user.vtp";
  expect_input_error(run("--template " + closed + " --template-open " + open + " --artery " + in.root +
                         " --landmarks " + in.lm + " -o " + out),
                     out, "differ in connectivity");
}

// Writes the small inputs of tests/golden/valve-place/root/ (run once by hand with
// --gtest_also_run_disabled_tests and PULMO_GOLDEN_INPUTS=folder; never part of the tests).
TEST(Golden, DISABLED_WriteInputs) {
  const char* dir = std::getenv("PULMO_GOLDEN_INPUTS");
  ASSERT_NE(dir, nullptr);
  RootShape s;
  s.n_theta = 48;
  s.n_z = 41;
  s.to_patient.R = rotation_about(Vec3(0.3, 1, 0).normalized(), 0.4);
  s.to_patient.t = Vec3(0.01, 0.02, 0.03);
  TestValve v;
  v.rows = 8;
  pulmo::write_surface(make_root(s), std::string(dir) + "/root.vtp");
  pulmo::write_surface(make_test_valve(v), std::string(dir) + "/template.vtp");
  std::ofstream(std::string(dir) + "/landmarks.json") << make_landmarks(s, v, 0.5e-3, 5, nullptr).dump(2) << "\n";
}
