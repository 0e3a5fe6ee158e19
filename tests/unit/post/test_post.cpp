// pulmo-post against analytic answers: Q of rigid rotation and pure strain, Q against
// VTK's vtkGradientFilter, control-volume means of a linear field, WSS of Poiseuille flow
// through the whole run-folder reader, and bad inputs.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <filesystem>
#include <map>

#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkGradientFilter.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "postprocess/post/boundary.hpp"
#include "postprocess/post/kinematics.hpp"
#include "postprocess/post/postprocess.hpp"
#include "postprocess/post/probes.hpp"
#include "postprocess/post/run_folder.hpp"
#include "mpi_environment.hpp"
#include "synthetic_run.hpp"

namespace fs = std::filesystem;
using namespace pulmo::post;
using namespace pulmo::post::testing;

namespace {
const auto* const mpi_env = ::testing::AddGlobalTestEnvironment(new MpiEnvironment);

std::string scratch(const std::string& name) {
  const fs::path p = fs::path(PULMO_BINARY_DIR) / "test-scratch" / "post" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::vector<double> sample(const PipeMesh& m, const std::function<void(const double*, double*)>& f) {
  std::vector<double> u;
  for (size_t i = 0; i < m.points.size() / 3; ++i) {
    double v[3];
    f(&m.points[3 * i], v);
    u.insert(u.end(), {v[0], v[1], v[2]});
  }
  return u;
}

vtkSmartPointer<vtkUnstructuredGrid> as_grid(const PipeMesh& m, const std::string& dir) {
  write_mesh_vtu(m, dir + "/tmp.vtu");
  RunSpec spec;
  spec.times = {0};
  spec.mesh_path = dir + "/tmp.vtu";
  write_run_folder(m, poiseuille(m.spec.radius, 1, 3.5e-3), spec, dir + "/run");
  RunFolder run(dir + "/run");
  return run.grid();
}

// A run folder of steady Poiseuille flow and the parameters to postprocess it quickly.
struct PoiseuilleCase {
  PipeMesh mesh;
  std::string dir;
  double umax = 0.5, mu = 3.5e-3;
  pulmo::Parameters params;
  explicit PoiseuilleCase(const std::string& name, PipeSpec spec = {}) {
    mesh = make_pipe(spec);
    dir = scratch(name);
    write_mesh_vtu(mesh, dir + "/hex.vtu");
    RunSpec run;
    run.times = {0.0, 0.05, 0.1};
    run.mesh_path = dir + "/hex.vtu";
    run.viscosity = mu;
    write_run_folder(mesh, poiseuille(spec.radius, umax, mu), run, dir + "/run");
    declare_post_parameters(params);
    params.set("images/enabled", "false", "test");
    params.set("bifurcation/centre", "0, 0, 0.045", "test");
    params.set("bifurcation/radius", "0.004", "test");
  }
  PostPaths paths(const std::string& out = "post") const { return {dir + "/run", "", dir + "/" + out, ""}; }
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const pulmo::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(QCriterion, RigidRotationGivesOmegaSquared) {
  const double w = 7.5;  // u = w e_z x x
  const double g[9] = {0, -w, 0, w, 0, 0, 0, 0, 0};
  EXPECT_NEAR(q_criterion(g), w * w, 1e-12);
  // And through the mesh gradient: a linear field is differentiated exactly.
  const auto m = make_pipe({0.01, 0.03, 6, 6});
  const auto u = sample(m, [&](const double* x, double* v) { v[0] = -w * x[1], v[1] = w * x[0], v[2] = 0; });
  NodalGradient grad(m.points, m.hexes);
  std::vector<double> G;
  grad.compute(u.data(), 3, G);
  for (double q : q_criterion_field(G)) EXPECT_NEAR(q, w * w, 1e-9 * w * w);
}

TEST(QCriterion, PureStrainIsNegative) {
  const double a = 3;  // u = (a x, -a y, 0)
  const double g[9] = {a, 0, 0, 0, -a, 0, 0, 0, 0};
  EXPECT_NEAR(q_criterion(g), -a * a, 1e-12);
  const auto m = make_pipe({0.01, 0.03, 6, 6});
  const auto u = sample(m, [&](const double* x, double* v) { v[0] = a * x[0], v[1] = -a * x[1], v[2] = 0; });
  NodalGradient grad(m.points, m.hexes);
  std::vector<double> G;
  grad.compute(u.data(), 3, G);
  for (double q : q_criterion_field(G)) {
    EXPECT_LT(q, 0);
    EXPECT_NEAR(q, -a * a, 1e-9 * a * a);
  }
}

TEST(QCriterion, AgreesWithVtkGradientFilter) {
  const std::string dir = scratch("q-vtk");
  const auto m = make_pipe({0.01, 0.03, 6, 8});
  auto grid = as_grid(m, dir);
  const auto u = sample(m, [](const double* x, double* v) {
    v[0] = std::sin(200 * x[1]) * x[2] * 50, v[1] = 30 * x[0] * x[0] + std::cos(150 * x[2]), v[2] = 1e3 * x[0] * x[1];
  });
  auto arr = vtkSmartPointer<vtkDoubleArray>::New();
  arr->SetName("velocity");
  arr->SetNumberOfComponents(3);
  arr->SetNumberOfTuples(static_cast<vtkIdType>(u.size() / 3));
  std::copy(u.begin(), u.end(), arr->GetPointer(0));
  grid->GetPointData()->AddArray(arr);
  auto filter = vtkSmartPointer<vtkGradientFilter>::New();
  filter->SetInputData(grid);
  filter->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "velocity");
  filter->ComputeQCriterionOn();
  filter->Update();
  vtkDataArray* vtk_q = vtkDataSet::SafeDownCast(filter->GetOutput())->GetPointData()->GetArray("Q-criterion");
  ASSERT_NE(vtk_q, nullptr);
  NodalGradient grad(m.points, m.hexes);
  std::vector<double> G;
  grad.compute(u.data(), 3, G);
  const auto q = q_criterion_field(G);
  double scale = 0, worst = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    scale = std::max(scale, std::abs(vtk_q->GetTuple1(static_cast<vtkIdType>(i))));
    worst = std::max(worst, std::abs(q[i] - vtk_q->GetTuple1(static_cast<vtkIdType>(i))));
  }
  // Same definition (Q = -1/2 tr(G G)) and the same gradient: agreement to round-off.
  EXPECT_GT(scale, 0);
  EXPECT_LT(worst, 1e-9 * scale) << "max |Q - Q_vtk| = " << worst << ", max |Q_vtk| = " << scale;
}

TEST(ControlVolume, MeanOfLinearFieldIsValueAtCentre) {
  const std::string dir = scratch("cv");
  const auto m = make_pipe({0.01, 0.04, 8, 16});
  auto grid = as_grid(m, dir);
  auto locator = vtkSmartPointer<vtkStaticCellLocator>::New();
  locator->SetDataSet(grid);
  locator->BuildLocator();
  std::vector<double> p;
  auto linear = [](const double* x) { return 1200 + 3e4 * x[0] - 2e4 * x[1] + 5e4 * x[2]; };
  for (size_t i = 0; i < m.points.size() / 3; ++i) p.push_back(linear(&m.points[3 * i]));
  const Sphere s{{0.001, -0.002, 0.02}, 0.004};
  SphereMean cv(grid, locator, s, 0.0, "test sphere");
  EXPECT_EQ(cv.outside_fraction(), 0.0);
  EXPECT_NEAR(cv.mean(p), linear(s.centre.data()), 1e-9 * 1200);
  // A sphere outside the domain, and one reaching through the wall, are input errors.
  EXPECT_NE(error_of([&] { SphereMean(grid, locator, {{0.05, 0, 0.02}, 0.004}, 0.1, "far sphere"); })
                .find("outside the fluid domain"),
            std::string::npos);
  EXPECT_NE(error_of([&] { SphereMean(grid, locator, {{0.008, 0, 0.02}, 0.005}, 0.1, "wall sphere"); })
                .find("extends outside"),
            std::string::npos);
}

TEST(Poiseuille, WallShearStressFlowRateAndPressureJump) {
  PoiseuilleCase c("poiseuille", {0.01, 0.06, 12, 24});
  const auto result = postprocess_run(c.params, c.paths(), {});
  const double R = c.mesh.spec.radius;
  const double Q = M_PI * R * R * c.umax / 2;
  const double wss_exact = 4 * c.mu * Q / (M_PI * R * R * R);
  // Mean WSS over the wall points away from the pipe's ends (whole reader path: XDMF
  // index, HDF5 steps, mesh .vtu, wall .vtp written and read back).
  auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
  reader->SetFileName((c.dir + "/post/wall/wss-000002.vtp").c_str());
  reader->Update();
  vtkPolyData* wall = reader->GetOutput();
  vtkDataArray* wss = wall->GetPointData()->GetArray("WSS_magnitude");
  ASSERT_NE(wss, nullptr);
  double sum = 0, worst = 0;
  int n = 0;
  for (vtkIdType i = 0; i < wall->GetNumberOfPoints(); ++i) {
    double x[3];
    wall->GetPoint(i, x);
    if (x[2] < 0.1 * c.mesh.spec.length || x[2] > 0.9 * c.mesh.spec.length) continue;
    sum += wss->GetTuple1(i);
    worst = std::max(worst, std::abs(wss->GetTuple1(i) - wss_exact) / wss_exact);
    ++n;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, wss_exact, 0.05 * wss_exact) << "mean WSS " << mean << " vs 4 mu Q/(pi R^3) = " << wss_exact;
  EXPECT_LT(worst, 0.05) << "worst pointwise WSS error";
  // Steady flow: TAWSS equals WSS and OSI vanishes.
  EXPECT_NEAR(result["tawss_mean"].get<double>(), mean, 0.1 * mean);
  EXPECT_LT(result["osi_max"].get<double>(), 1e-9);
  // Flow rate through the inlet (into the domain: negative) and the discretised disc.
  const auto table = pulmo::read_csv(c.dir + "/post/boundaries.csv");
  EXPECT_NEAR(-table.column("Q_inlet").back(), Q, 0.03 * Q);
  EXPECT_NEAR(table.column("Q_outlet_lpa").back() + table.column("Q_outlet_rpa").back(), -table.column("Q_inlet").back(),
              1e-9 * Q);
  // Linear pressure: the jump between the spheres is G times their distance.
  const auto cvs = pulmo::read_csv(c.dir + "/post/control_volumes.csv");
  const double G = 4 * c.mu * c.umax / (R * R);
  const double distance = result["control_volumes"]["downstream"][2].get<double>() -
                          result["control_volumes"]["upstream"][2].get<double>();
  EXPECT_NEAR(cvs.column("p_jump").back(), G * distance, 1e-6 * G * distance);
  // The maximum speed on the slice is the centreline speed.
  EXPECT_NEAR(pulmo::read_csv(c.dir + "/post/benchmarks.csv").column("max_velocity_slice").back(), c.umax, 1e-9);
  // Viscous force on the wall: drag = pressure drop x area (momentum balance).
  const double drag = table.column("Fv_wall_z").back();
  EXPECT_NEAR(drag, G * c.mesh.spec.length * M_PI * R * R, 0.06 * G * c.mesh.spec.length * M_PI * R * R);
}

// TAWSS and OSI weight each output by the time around it (trapezoidal rule), so outputs at
// unequal intervals (adaptive time steps) average correctly. tau_x = t - 0.25 at t = 0,
// 0.25, 0.3, 1 is piecewise linear with its zero on a sample, where the rule is exact:
// int |tau| = 0.25^2 / 2 + 0.75^2 / 2 = 0.3125, int tau = 0.25, so TAWSS = 0.3125 and
// OSI = (1 - 0.25 / 0.3125) / 2 = 0.1 (equal weights would give TAWSS 0.2625).
TEST(WallShearIndices, UnequalOutputIntervalsWeightByTime) {
  pulmo::post::WallShearIndices w(1);
  for (double t : {0.0, 0.25, 0.3, 1.0}) w.add(t, {t - 0.25, 0.0, 0.0});
  std::vector<double> tawss, osi, rrt, mean;
  w.result(tawss, osi, rrt, mean);
  EXPECT_NEAR(tawss[0], 0.3125, 1e-14);
  EXPECT_NEAR(osi[0], 0.1, 1e-14);
  EXPECT_NEAR(mean[0], 0.25, 1e-14);
  EXPECT_NEAR(rrt[0], 1 / 0.25, 1e-12);
}

TEST(Poiseuille, ElementGradientIsFirstOrderAtTheWall) {
  // The averaged element derivative (VTK's) underestimates the wall gradient by about
  // h/(2R): the reason the quadratic fit is the default.
  PoiseuilleCase c("poiseuille-element", {0.01, 0.06, 12, 24});
  c.params.set("wss/gradient", "element", "test");
  const auto result = postprocess_run(c.params, c.paths(), {});
  const double wss_exact = 2 * c.mu * c.umax / c.mesh.spec.radius;
  const double err = std::abs(result["tawss_mean"].get<double>() - wss_exact) / wss_exact;
  EXPECT_GT(err, 0.03);
  EXPECT_LT(err, 0.5);
}

TEST(BadInputs, MissingStepFile) {
  PoiseuilleCase c("missing-step");
  fs::remove(c.dir + "/run/fields-000001.h5");
  const auto msg = error_of([&] { postprocess_run(c.params, c.paths(), {}); });
  EXPECT_NE(msg.find("fields-000001.h5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(c.dir + "/post"));
}

TEST(BadInputs, SphereOutsideTheDomain) {
  PoiseuilleCase c("sphere-outside");
  c.params.set("control_volumes/upstream_centre", "0.05, 0, 0.01", "test");
  const auto msg = error_of([&] { postprocess_run(c.params, c.paths(), {}); });
  EXPECT_NE(msg.find("upstream control volume"), std::string::npos) << msg;
  EXPECT_NE(msg.find("outside the fluid domain"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(c.dir + "/post"));
}

TEST(BadInputs, TimeOutsideTheRun) {
  PoiseuilleCase c("time-outside");
  c.params.set("steps/interval", "0.5, 0.7", "test");
  auto msg = error_of([&] { postprocess_run(c.params, c.paths(), {}); });
  EXPECT_NE(msg.find("outside the run"), std::string::npos) << msg;
  PoiseuilleCase d("image-time-outside");
  d.params.set("images/enabled", "true", "test");
  d.params.set("images/times", "2.0", "test");
  msg = error_of([&] { postprocess_run(d.params, d.paths(), {}); });
  EXPECT_NE(msg.find("t = 2 s lies outside the run"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(c.dir + "/post"));
  EXPECT_FALSE(fs::exists(d.dir + "/post"));
}

TEST(BadInputs, MeshWithOtherPoints) {
  PoiseuilleCase c("other-mesh");
  const auto other = make_pipe({0.01, 0.06, 8, 12});
  write_mesh_vtu(other, c.dir + "/other.vtu");
  auto paths = c.paths();
  paths.mesh = c.dir + "/other.vtu";
  const auto msg = error_of([&] { postprocess_run(c.params, paths, {}); });
  EXPECT_NE(msg.find("pass the mesh the solver read"), std::string::npos) << msg;
}

TEST(Bifurcation, CentreOfATJunction) {
  // A T of square channels (cells of 0.25): the stem x, y in [-1, 1], z in [0, 4] (inlet
  // at z = 0), the crossbar x in [-5, 5], z in [4, 6] (outlets at x = -5 and x = 5).
  const double h = 0.25;
  const int nx = 40, ny = 8, nz = 24;
  auto inside = [](double x, double, double z) { return z > 4 || std::abs(x) < 1; };
  auto id = [&](int i, int j, int k) { return static_cast<long long>(i + (nx + 1) * (j + (ny + 1) * k)); };
  std::vector<double> P;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) P.insert(P.end(), {-5 + h * i, -1 + h * j, h * k});
  std::vector<long long> hexes;
  std::map<long long, int> uses;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!inside(-5 + h * (i + 0.5), 0, h * (k + 0.5))) continue;
        hexes.insert(hexes.end(), {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                   id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
      }
  std::vector<long long> inlet, left, right, wall, boundary;
  // Boundary points: those of a kept cell on the T's surface (fewer than 8 cells around
  // them in the interior sense); here simply by coordinates.
  std::vector<char> used(P.size() / 3, 0);
  for (long long p : hexes) used[p] = 1;
  for (size_t p = 0; p < used.size(); ++p) {
    if (!used[p]) continue;
    const double x = P[3 * p], y = P[3 * p + 1], z = P[3 * p + 2];
    const bool on_inlet = z < 1e-9, on_left = x < -5 + 1e-9, on_right = x > 5 - 1e-9;
    const bool on_wall = std::abs(std::abs(y) - 1) < 1e-9 || z > 6 - 1e-9 ||
                         (std::abs(z - 4) < 1e-9 && std::abs(x) >= 1 - 1e-9) ||
                         (z < 4 + 1e-9 && std::abs(std::abs(x) - 1) < 1e-9);
    if (on_inlet) inlet.push_back(p);
    if (on_left) left.push_back(p);
    if (on_right) right.push_back(p);
    if (on_wall) wall.push_back(p);
    if (on_inlet || on_left || on_right || on_wall) boundary.push_back(p);
  }
  const auto b = find_bifurcation(P, hexes, inlet, {left, right}, boundary);
  // The Fermat-Steiner point lies where the stem enters the crossbar (z = 4 here), at most
  // one half-width below the junction's centre (0, 0, 5); on the stem's axis.
  EXPECT_GE(b.centre[2], 4.0 - 1e-9) << "junction height";
  EXPECT_LE(b.centre[2], 5.0 + 1e-9) << "junction height";
  EXPECT_LE(std::abs(b.centre[0]), 1.0) << "above the stem";
  EXPECT_NEAR(b.centre[1], 0.0, 1e-9);
  EXPECT_NEAR(b.wall_distance, 1.0, 1e-9);
}

TEST(RunFolderReader, MeshFileInAnotherPointOrder) {
  // A solver that numbers points rank by rank writes them in another order than the mesh
  // file: the boundary is then matched by coordinates, with the same results.
  PoiseuilleCase c("permuted");
  const size_t n = c.mesh.points.size() / 3;
  PipeMesh permuted = c.mesh;
  auto renumber = [&](long long p) { return static_cast<long long>(n - 1) - p; };
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) permuted.points[3 * renumber(static_cast<long long>(i)) + d] = c.mesh.points[3 * i + d];
  for (auto& p : permuted.hexes) p = renumber(p);
  for (auto& q : permuted.quads)
    for (auto& p : q) p = renumber(p);
  write_mesh_vtu(permuted, c.dir + "/permuted.vtu");
  const auto direct = postprocess_run(c.params, c.paths("direct"), {});
  auto paths = c.paths("matched");
  paths.mesh = c.dir + "/permuted.vtu";
  const auto matched = postprocess_run(c.params, paths, {});
  EXPECT_NEAR(matched["tawss_mean"].get<double>(), direct["tawss_mean"].get<double>(),
              1e-12 * direct["tawss_mean"].get<double>());
}

TEST(QCriterion, AgreesWithVtkOnASolverRun) {
  // On a pulmo-fsi run folder named by PULMO_POST_SOLVER_RUN (skipped without it): the
  // last step's Q against vtkGradientFilter's Q-criterion on the same grid and velocity.
  const char* folder = std::getenv("PULMO_POST_SOLVER_RUN");
  if (!folder || !*folder) GTEST_SKIP() << "set PULMO_POST_SOLVER_RUN to a pulmo-fsi run folder";
  RunFolder run(folder);
  auto grid = run.read_step(run.steps().size() - 1);
  auto filter = vtkSmartPointer<vtkGradientFilter>::New();
  filter->SetInputData(grid);
  filter->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "velocity");
  filter->ComputeQCriterionOn();
  filter->Update();
  vtkDataArray* vtk_q = vtkDataSet::SafeDownCast(filter->GetOutput())->GetPointData()->GetArray("Q-criterion");
  ASSERT_NE(vtk_q, nullptr);
  const auto f = run.read_fields(run.steps().size() - 1);
  NodalGradient grad(run.points(), run.hexes());
  std::vector<double> G;
  grad.compute(f.velocity.data(), 3, G);
  const auto q = q_criterion_field(G);
  double scale = 0, worst = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    scale = std::max(scale, std::abs(vtk_q->GetTuple1(static_cast<vtkIdType>(i))));
    worst = std::max(worst, std::abs(q[i] - vtk_q->GetTuple1(static_cast<vtkIdType>(i))));
  }
  std::cout << "solver run " << folder << ": " << q.size() << " points, max |Q_vtk| = " << scale
            << " 1/s^2, max |Q - Q_vtk| = " << worst << "\n";
  EXPECT_LE(worst, 1e-9 * std::max(scale, 1e-30));
}
