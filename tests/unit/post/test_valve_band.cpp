// pulmo-post's valve band metric (Scenario Trial's check: share of the pressure drop across a
// closed valve within |phi| <= eps + h of the leaflets) against exact answers on the
// straight test pipe with a flat valve disc at z = 0.02 m: a pressure linear in z gives
// the share (eps + h) / half_length; a pressure that is piecewise linear in z with its
// kinks on mesh layers (so that the trilinear interpolation is exact) gives the share of
// its ramp inside the band; a valve that does not cross the lines gives no line; a line
// radius outside the valve is a bad parameter.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "pipeline/vtk_io.hpp"
#include "postprocess/post/postprocess.hpp"
#include "postprocess/post/probes.hpp"
#include "postprocess/post/run_folder.hpp"
#include "postprocess/post/valve_band.hpp"
#include "mpi_environment.hpp"
#include "synthetic_run.hpp"

namespace fs = std::filesystem;
using namespace pulmo::post;
using namespace pulmo::post::testing;

namespace {
const auto* const mpi_env = ::testing::AddGlobalTestEnvironment(new MpiEnvironment);

constexpr double kValveZ = 0.02;

// A pipe run folder (one step) with pressure p(z) and a flat valve disc at kValveZ.
struct BandCase {
  PipeMesh mesh;
  std::string dir;
  std::unique_ptr<RunFolder> run;
  vtkSmartPointer<vtkStaticCellLocator> locator;
  vtkSmartPointer<vtkPolyData> valve;
  ValveFrame frame;
  BandCase(const std::string& name, const std::function<double(double)>& p_of_z) {
    mesh = make_pipe({0.01, 0.06, 8, 24});  // layers every 2.5 mm: z = 0.0175, 0.02, 0.0225 are nodes
    dir = (fs::path(PULMO_BINARY_DIR) / "test-scratch" / "post-valve-band" / name).string();
    fs::remove_all(dir);
    fs::create_directories(dir);
    write_mesh_vtu(mesh, dir + "/hex.vtu");
    RunSpec spec;
    spec.times = {0.5};
    spec.valve_z = kValveZ;
    spec.mesh_path = dir + "/hex.vtu";
    write_run_folder(
        mesh, [p_of_z](double, const double* x, double* u, double& p) { u[0] = u[1] = u[2] = 0, p = p_of_z(x[2]); }, spec,
        dir + "/run");
    run = std::make_unique<RunFolder>(dir + "/run");
    locator = vtkSmartPointer<vtkStaticCellLocator>::New();
    locator->SetDataSet(run->grid());
    locator->BuildLocator();
    valve = pulmo::read_surface(run->valve_file(0));
    frame = valve_frame(valve, run->valve_file(0));
  }
  // The band of the step's valve file, measured on `step_valve_file` (default: the same).
  ValveBandResult measure(const ValveBandSettings& s, const std::string& step_valve_file = "") const {
    const ValveBandProbe probe(run->grid(), locator, frame, s, StepValves({run->valve_file(0)}), "test band");
    return probe.evaluate(run->read_fields(0).pressure,
                          StepValves({step_valve_file.empty() ? run->valve_file(0) : step_valve_file}));
  }
};

ValveBandSettings settings(double eps, double h, double half_length) {
  ValveBandSettings s;
  s.half_thickness = eps;
  s.cell_size = h;
  s.half_length = half_length;
  return s;
}
}  // namespace

TEST(ValveBand, LinearPressureGivesTheBandShareOfTheLine) {
  const double G = 3e4;  // [Pa/m]
  BandCase c("linear", [G](double z) { return 1500 - G * z; });
  EXPECT_NEAR(c.frame.centre[2], kValveZ, 1e-9);  // the .vtp stores single-precision points
  const double eps = 1e-3, h = 0.5e-3, L = 0.009;
  const auto r = c.measure(settings(eps, h, L));
  EXPECT_EQ(r.lines, 24);  // 3 radii x 8 azimuths
  EXPECT_NEAR(r.dp_total, G * 2 * L, 1e-9 * G * L);
  EXPECT_NEAR(r.dp_band, G * 2 * (eps + h), 1e-9 * G * L);
  EXPECT_NEAR(r.fraction, (eps + h) / L, 1e-9);
  EXPECT_NEAR(r.fraction_min, (eps + h) / L, 1e-9);
  EXPECT_NEAR(r.fraction_max, (eps + h) / L, 1e-9);
}

TEST(ValveBand, RampBetweenMeshLayersGivesItsShareInTheBand) {
  // p falls by 2000 Pa from z = 0.0175 to 0.0225 (two mesh layers), constant elsewhere.
  BandCase c("ramp", [](double z) { return 1000 + 2000 * std::clamp((0.0225 - z) / 0.005, 0.0, 1.0); });
  // Band [0.0185, 0.0215] holds 3 of the ramp's 5 mm: 60 % of the drop.
  const auto narrow = c.measure(settings(1e-3, 0.5e-3, 0.009));
  EXPECT_NEAR(narrow.dp_total, 2000, 1e-9 * 2000);
  EXPECT_NEAR(narrow.fraction, 0.6, 1e-9);
  // Band [0.0165, 0.0235] holds the whole ramp.
  const auto wide = c.measure(settings(2.5e-3, 0.5e-3, 0.009));
  EXPECT_NEAR(wide.fraction, 1.0, 1e-9);
  EXPECT_NEAR(wide.fraction_min, 1.0, 1e-9);
}

TEST(ValveBand, ValveAwayFromTheLinesGivesNoLine) {
  BandCase c("moved", [](double z) { return 1000 - 1e4 * z; });
  // The same disc moved 15 mm downstream: no line leaves it upstream outside the band.
  auto moved = vtkSmartPointer<vtkPolyData>::New();
  moved->DeepCopy(c.valve);
  for (vtkIdType i = 0; i < moved->GetNumberOfPoints(); ++i) {
    double x[3];
    moved->GetPoint(i, x);
    x[2] += 0.015;
    moved->GetPoints()->SetPoint(i, x);
  }
  pulmo::write_surface(moved, c.dir + "/moved.vtp");
  const auto r = c.measure(settings(1e-3, 0.5e-3, 0.009), c.dir + "/moved.vtp");
  EXPECT_EQ(r.lines, 0);
  EXPECT_TRUE(std::isnan(r.fraction));
}

TEST(ValveBand, WrittenByPostprocessRun) {
  const double G = 2e4;
  BandCase c("post", [G](double z) { return 2000 - G * z; });
  pulmo::Parameters params;
  declare_post_parameters(params);
  params.set("images/enabled", "false", "test");
  params.set("bifurcation/centre", "0, 0, 0.045", "test");
  params.set("bifurcation/radius", "0.004", "test");
  params.set("valve_band/cell_size", "0.001", "test");
  const auto result = postprocess_run(params, {c.dir + "/run", "", c.dir + "/post", ""}, {});
  // eps: the synthetic run's fsi.used.prm has none, so the thesis value 2.5 mm.
  const auto& vb = result.at("valve_band");
  EXPECT_NEAR(vb.at("band").get<double>(), 2.5e-3 + 1e-3, 1e-15);
  const double L = vb.at("half_length").get<double>();
  EXPECT_NEAR(L, c.frame.radius, 1e-12);  // the control-volume offset: the valve radius
  const auto table = pulmo::read_csv(c.dir + "/post/valve_band.csv");
  EXPECT_NEAR(table.column("band_fraction").back(), 3.5e-3 / L, 1e-9);
  EXPECT_NEAR(table.column("dp_lines").back(), G * 2 * L, 1e-9 * G * L);
}

TEST(ValveBand, RadiusOutsideTheValveIsABadParameter) {
  BandCase c("bad-radius", [](double z) { return 1000 - 1e4 * z; });
  pulmo::Parameters params;
  declare_post_parameters(params);
  params.set("images/enabled", "false", "test");
  params.set("bifurcation/centre", "0, 0, 0.045", "test");
  params.set("bifurcation/radius", "0.004", "test");
  params.set("valve_band/radii", "0.5, 1.5", "test");
  std::string message;
  try {
    postprocess_run(params, {c.dir + "/run", "", c.dir + "/post", ""}, {});
  } catch (const pulmo::InputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("valve_band/radii: 1.5"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(c.dir + "/post"));  // nothing written
}
