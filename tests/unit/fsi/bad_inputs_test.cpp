// Bad inputs to pulmo-fsi: each gives one clear message, exit code 1,
// before any time step, and no fields in the run folder.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/exe.hpp"
#include "support/pipe_mesh.hpp"
#include "support/run_case.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

PipeSpec small_pipe() {
  PipeSpec s;
  s.core = 2;
  s.ring = 1;
  s.layers = 4;
  return s;
}

const char* good_prm = R"(subsection time
  set end time = 0.002
  set time step = 0.001
end
subsection valve
  set motion = none
end
subsection boundary conditions
  set wall = wall
  set pressure = inlet: p_in; outlet: p_out
end
)";

struct Case {
  std::string dir, mesh, prm, bc;
};

Case make_case(const std::string& name) {
  Case c;
  c.dir = scratch_folder("bad-" + name);
  c.mesh = c.dir + "/pipe.vtu";
  c.prm = c.dir + "/fsi.prm";
  c.bc = c.dir + "/bc.csv";
  write_vtu(make_pipe(small_pipe()), c.mesh);
  write_file(c.prm, good_prm);
  write_file(c.bc, "t,p_in,p_out\n0,10,0\n1,10,0\n");
  return c;
}

ExeResult run(const Case& c, const std::string& extra = "") {
  return run_command(pulmo_fsi() + " --mesh " + c.mesh + " --bc " + c.bc + " --prm " + c.prm + " -o " + c.dir +
                         "/run " + extra,
                     c.dir + "/log.txt");
}

void expect_input_error(const Case& c, const ExeResult& r, const std::string& words) {
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find(words), std::string::npos) << "expected '" << words << "' in: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(c.dir + "/run/fields.xdmf")) << "no time step may run";
}

}  // namespace

TEST(FsiBadInputs, GoodCaseRuns) {
  const auto c = make_case("good");
  const auto r = run(c);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/fields.xdmf"));
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/monitor.csv"));
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/summary.json"));
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/run.log"));
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/checkpoint/state.h5"));
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/fsi.used.prm"));
}

TEST(FsiBadInputs, MeshWithoutTheNamedTag) {
  auto c = make_case("tag");
  write_file(c.prm, std::string(good_prm) + "subsection boundary conditions\n  set pressure = inlet: p_in; outlet_rpa: p_out\nend\n");
  expect_input_error(c, run(c), "boundary 'outlet_rpa' is not a tag of the mesh");
}

TEST(FsiBadInputs, UnassignedTag) {
  auto c = make_case("unassigned");
  write_file(c.prm, std::string(good_prm) + "subsection boundary conditions\n  set pressure = inlet: p_in\nend\n");
  expect_input_error(c, run(c), "has no condition in the parameter file");
}

TEST(FsiBadInputs, BcTableNotCoveringTheRun) {
  auto c = make_case("cover");
  write_file(c.bc, "t,p_in,p_out\n0,10,0\n0.001,10,0\n");
  expect_input_error(c, run(c), "covers [0, 0.001] s but the run needs [0, 0.002] s");
}

TEST(FsiBadInputs, AdaptiveStepsOutsideTheirBounds) {
  // The first step must lie in [dt min, dt max]; the two-way coupling takes fixed steps only.
  auto c = make_case("adaptive-bounds");
  expect_input_error(c, run(c, "--set time/adaptive=true --set \"time/dt max=5e-4\""),
                     "time/adaptive needs dt min <= time step <= dt max");
  expect_input_error(c, run(c, "--set time/adaptive=true --set \"time/dt max=2e-3\" --set circulation/coupling=two-way"),
                     "the two-way coupling ('circulation/coupling' = two-way) advances its 0D model with the fixed");
}

TEST(FsiBadInputs, PcdWithoutAPressureBoundary) {
  // PCD fixes the pressure of its Laplacian on the pressure boundaries; with velocity on
  // every boundary there is none, and the stage says so before the first step.
  auto c = make_case("pcd-no-pressure");
  write_file(c.prm, std::string(good_prm) +
                        "subsection boundary conditions\n  set pressure =\n  set velocity = inlet: 0, 0, 0.01; outlet: 0, 0, "
                        "0.01\nend\n");
  expect_input_error(c, run(c, "--set \"linear solver/schur complement=pcd\""),
                     "'linear solver/schur complement' = pcd needs a pressure boundary");
}

TEST(FsiBadInputs, AdaptiveRunEndsWhereTheBcTableEnds) {
  // Good input at the edge: a table that covers the run exactly. The adaptive step's
  // boundary-data limit probes t + dt; it must not look past the end time (it did at the
  // last step of a beat and stopped with "time ... lies outside its range").
  auto c = make_case("adaptive-table-end");
  write_file(c.bc, "t,p_in,p_out\n0,10,0\n0.0025,10,0\n");
  const auto r = run(c, "--set time/adaptive=true --set \"time/end time=0.0025\" --set \"time/dt max=2e-3\"");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/summary.json")) << r.output;
}

TEST(FsiBadInputs, BcTableWithNaN) {
  auto c = make_case("nan");
  write_file(c.bc, "t,p_in,p_out\n0,10,0\n1,nan,0\n");
  const auto r = run(c);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("bc.csv"), std::string::npos) << r.output;
}

TEST(FsiBadInputs, BcTableUnsorted) {
  auto c = make_case("unsorted");
  write_file(c.bc, "t,p_in,p_out\n0,10,0\n1,10,0\n0.5,10,0\n");
  const auto r = run(c);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("bc.csv"), std::string::npos) << r.output;
}

TEST(FsiBadInputs, TetrahedralMesh) {
  auto c = make_case("tet");
  // A mesh of one tetrahedron, as VTK writes it.
  write_file(c.dir + "/tet.vtu",
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>\n"
             "<FieldData><Array type=\"String\" Name=\"LengthUnit\" NumberOfTuples=\"1\" format=\"ascii\">109 0</Array>"
             "</FieldData>\n<Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n<Points><DataArray type=\"Float64\" "
             "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 0.01 0 0 0 0.01 0 0 0 0.01</DataArray></Points>\n"
             "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2 3</DataArray>"
             "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">4</DataArray>"
             "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells>\n"
             "<CellData><DataArray type=\"Int32\" Name=\"CellEntityIds\" format=\"ascii\">0</DataArray></CellData>\n"
             "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
  c.mesh = c.dir + "/tet.vtu";
  expect_input_error(c, run(c), "tetrahedra");
}

TEST(FsiBadInputs, InvertedHexahedron) {
  auto c = make_case("inverted");
  auto m = make_pipe(small_pipe());
  auto& h = m.hexes[3];
  std::swap(h[0], h[4]);
  std::swap(h[1], h[5]);
  std::swap(h[2], h[6]);
  std::swap(h[3], h[7]);
  write_vtu(m, c.mesh);
  expect_input_error(c, run(c), "is inverted or degenerate");
}

TEST(FsiBadInputs, MeshInMillimetres) {
  auto c = make_case("mm");
  write_vtu(make_pipe(small_pipe()), c.mesh, "mm", 1000.0);
  expect_input_error(c, run(c), "LengthUnit is 'mm'");
  write_vtu(make_pipe(small_pipe()), c.mesh, "m", 1000.0);
  expect_input_error(c, run(c), "not a plausible artery size in metres");
}

// The valve checks run in the Simulation constructor (before any step); the analytic disc
// stands in for a valve file so they are tested whether or not the valve library is built.
TEST(FsiBadInputs, ValveOutsideTheMeshOrPointingUpstream) {
  auto settings = std::vector<std::string>{"time/end time=0.002", "time/time step=0.001",
                                           "valve/motion=table",
                                           "valve/opening table=" + std::string(PULMO_SOURCE_DIR) +
                                               "/tests/unit/fsi/data/closed.csv",
                                           "boundary conditions/wall=wall",
                                           "boundary conditions/pressure=inlet: 10; outlet: 0"};
  auto disc = [](const Vec3& centre, const Vec3& normal) {
    std::vector<std::unique_ptr<riis::ImmersedSurface>> v;
    v.push_back(std::make_unique<riis::FlatDisc>(centre, normal, 0.01, Vec3::Zero()));
    return v;
  };
  const auto dir = scratch_folder("bad-valve");
  try {
    run_case(make_pipe(small_pipe()), settings, dir + "/a", disc(Vec3(0.5, 0, 0.02), Vec3(0, 0, 1)));
    ADD_FAILURE() << "a valve outside the mesh was accepted";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lies outside the mesh"), std::string::npos) << e.what();
  }
  try {
    run_case(make_pipe(small_pipe()), settings, dir + "/b", disc(Vec3(0, 0, 0.02), Vec3(0, 0, -1)));
    ADD_FAILURE() << "a valve with upstream normals was accepted";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("normals point upstream"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/a/fields.xdmf"));
}

// A velocity beyond the physiological bound stops the run with exit 3, naming the step,
// time and place, after saving the last good state.
TEST(FsiBadInputs, VelocityBeyondTheBoundStopsWithExit3) {
  const auto c = make_case("exit3");
  const auto r = run(c, "--set 'output/max velocity=1e-5'");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("step 1 (t = 0.001 s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at x = ("), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(c.dir + "/run/checkpoint/state.h5"));
}
