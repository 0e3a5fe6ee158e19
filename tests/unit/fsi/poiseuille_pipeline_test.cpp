// Steady Poiseuille flow in a straight pipe meshed by Pulmo's own stages:
// an open tube -> pulmo-surface (caps, tags, uniform remeshing) -> pulmo-tetmesh ->
// pulmo-tet2hex -> pulmo-fsi, all run as the executables. Pressure-driven (inlet dp,
// outlet 0): centreline velocity at mid-length and flow rate against Hagen-Poiseuille,
//   u(r) = G (R^2 - r^2) / (4 mu),  Q = pi R^4 G / (8 mu),  G = dp / L;
// flow-driven (developed inlet profile of the face's own shape, outlet 0): the pressure
// drop over the middle half against 8 mu L Q / (pi R^4); both within 2 % on a moderate
// mesh; and the L2 velocity error falling at Q1's second order under refinement.
//
// Which R: the wall of the mesh is a polyhedron inscribed in the cylinder (surface
// vertices on it, the split's edge midpoints and face centroids inside it), so its
// section is smaller than pi R^2 by a relative O((h/R)^2): about 1 % at h = R/4, i.e.
// -1 % on the centreline velocity and -2 % on Q, the same order as the discretisation
// error. The analytic solution used is that of the circle of the mesh's own mean section,
// R_eff = sqrt(V / (pi L)); its difference from the polygonal section's solution is of
// second order in the wall's O(h^2) ripple, and the centreline value is not affected at
// first order (a ripple of angular mode n decays like (r/R)^n inwards). The numbers
// against the nominal R are printed beside, to show the geometric part.
//
// The Laplacian viscous form is used, whose natural outflow condition the developed
// profile satisfies exactly; backflow stabilisation is off (it would act as an inflow
// loss at the pressure inlet). Steady state: about R^2 / (5.8 nu) = 17 ms; the time steps
// are huge (10 s), which the semi-implicit BDF1 scheme allows: each step is nearly a steady
// Oseen solve (BDF1 leaves a fraction tau / dt = 0.2 % of the transient after the first
// step, its square after the second), and the second step also converges the (Re = 0.1)
// convection.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/vtk_io.hpp"

#include "support/run_case.hpp"
#include "support/stage_pipe.hpp"

using namespace pulmo::fsi;
using namespace pulmo::fsi::testing;

namespace {

constexpr double radius = 0.01, length = 0.05, mu = 1.0, dp = 10.0;
constexpr double moderate_edge = 0.0025, coarse_edge = 0.005, fine_edge = 0.00125;  // surface target [m]

OpenTubeSpec tube() {
  OpenTubeSpec t;
  t.radius = radius;
  t.length = length;
  return t;
}

// Meshes are made once per edge length and shared by the tests of this binary.
const StagePipe& pipe(double edge) {
  static std::map<double, std::unique_ptr<StagePipe>> cache;
  auto& p = cache[edge];
  if (!p) {
    p = std::make_unique<StagePipe>(
        mesh_pipe_with_stages(tube(), edge, scratch_folder(fmt::format("poiseuille-stages-{:g}mm", 1e3 * edge))));
    std::printf("surface edge %.3g mm: %ld hexahedra, %ld nodes, mean cell %.3g mm, R_eff %.5g mm (R %.5g mm, "
                "section %.3f %% below pi R^2)\n",
                1e3 * edge, static_cast<long>(p->mesh.n_cells()), static_cast<long>(p->mesh.n_nodes()),
                1e3 * p->mean_cell, 1e3 * p->effective_radius(), 1e3 * radius,
                100 * (1 - std::pow(p->effective_radius() / radius, 2)));
  }
  return *p;
}

std::vector<std::string> common() {
  return {"physics/density=1000",
          "physics/viscosity=" + std::to_string(mu),
          "physics/viscous term=laplacian",
          "boundary conditions/backflow beta=0",
          "boundary conditions/wall=wall",
          "time/time step=10",
          "time/end time=20",
          "valve/motion=none",
          // Right preconditioning: the tolerance bounds the true residual (SIMPLE is a weak
          // preconditioner at such time steps, and a small preconditioned residual left the
          // flow rate 0.3 % off at 1e-7); 1e-7 gives the flow rates to a few 1e-6.
          "linear solver/relative tolerance=1e-7",
          "linear solver/petsc options=-ksp_pc_side right",
          "output/every=1000",
          "output/checkpoint every=1000"};
}

struct FsiRun {
  std::vector<double> solution;
  nlohmann::json summary;
  double outflow() const { return summary["boundaries"]["outlet_1"]["flow_rate"].get<double>(); }
};

const FsiRun& pressure_driven(double edge) {
  static std::map<double, FsiRun> cache;
  if (!cache.count(edge)) {
    auto s = common();
    s.push_back("boundary conditions/pressure=inlet: " + std::to_string(dp) + "; outlet_1: 0");
    FsiRun r;
    r.solution = run_pulmo_fsi(pipe(edge).hex_file, s, pipe(edge).folder + "/run-p", r.summary);
    cache[edge] = std::move(r);
  }
  return cache[edge];
}

double centre_u(double r_pipe) { return dp * r_pipe * r_pipe / (4 * mu * length); }
double poiseuille_q(double r_pipe) { return M_PI * std::pow(r_pipe, 4) * dp / (8 * mu * length); }

Vec3 mid_centre() { return Vec3(0, 0, 0.5 * length); }

}  // namespace

TEST(FsiPoiseuilleStages, PressureDrivenCentrelineVelocityAndFlowRate) {
  const auto& p = pipe(moderate_edge);
  const auto& r = pressure_driven(moderate_edge);
  const double re = p.effective_radius();
  const double uc = interpolate_at(p.mesh, r.solution, 4, 2, mid_centre()), q = r.outflow();
  std::printf("pressure-driven: centreline %.6g m/s vs %.6g with R_eff (%+.2f %%), vs %.6g with R (%+.2f %%)\n", uc,
              centre_u(re), 100 * (uc / centre_u(re) - 1), centre_u(radius), 100 * (uc / centre_u(radius) - 1));
  std::printf("pressure-driven: flow rate %.6g m^3/s vs %.6g with R_eff (%+.2f %%), vs %.6g with R (%+.2f %%); "
              "GMRES its mean %.1f\n",
              q, poiseuille_q(re), 100 * (q / poiseuille_q(re) - 1), poiseuille_q(radius),
              100 * (q / poiseuille_q(radius) - 1), r.summary["krylov_its_mean"].get<double>());
  EXPECT_NEAR(uc / centre_u(re), 1.0, 0.02);
  EXPECT_NEAR(q / poiseuille_q(re), 1.0, 0.02);
  // Mass: what enters leaves (the solver's own boundary fluxes).
  EXPECT_NEAR(-r.summary["boundaries"]["inlet"]["flow_rate"].get<double>() / q, 1.0, 1e-5);
}

TEST(FsiPoiseuilleStages, FlowDrivenPressureDrop) {
  const auto& p = pipe(moderate_edge);
  const double re = p.effective_radius();
  const double q = poiseuille_q(radius);  // the flow the nominal pipe would carry under dp
  auto s = common();
  s.push_back(fmt::format("boundary conditions/flow=inlet: {:.17g}", q));
  s.push_back("boundary conditions/flow profile=developed");
  s.push_back("boundary conditions/pressure=outlet_1: 0");
  FsiRun r;
  r.solution = run_pulmo_fsi(p.hex_file, s, p.folder + "/run-q", r.summary);
  // Middle half: away from the few cells where the discrete inlet profile adapts.
  const double drop = pressure_gradient(p.mesh, r.solution, 0.25 * length, 0.75 * length) * length;
  const double expected = 8 * mu * length * q / (M_PI * std::pow(re, 4));
  const double nominal = 8 * mu * length * q / (M_PI * std::pow(radius, 4));
  const double uc = interpolate_at(p.mesh, r.solution, 4, 2, mid_centre()), uc_exact = 2 * q / (M_PI * re * re);
  std::printf("flow-driven: pressure drop (middle half, scaled to L) %.6g Pa vs %.6g with R_eff (%+.2f %%), vs %.6g "
              "with R (%+.2f %%); centreline %.6g vs %.6g m/s (%+.2f %%); outflow %.6g vs imposed %.6g\n",
              drop, expected, 100 * (drop / expected - 1), nominal, 100 * (drop / nominal - 1), uc, uc_exact,
              100 * (uc / uc_exact - 1), r.outflow(), q);
  EXPECT_NEAR(drop / expected, 1.0, 0.02);
  EXPECT_NEAR(uc / uc_exact, 1.0, 0.02);
  EXPECT_NEAR(r.outflow() / q, 1.0, 1e-5);  // to the linear tolerance
}

TEST(FsiPoiseuilleStages, VelocityErrorFallsAtSecondOrder) {
  std::vector<double> edges = {coarse_edge, moderate_edge};
  if (std::getenv("PULMO_FSI_LONG")) edges.push_back(fine_edge);  // the third level is a validation run
  std::vector<double> h, errors;
  for (double e : edges) {
    const auto& p = pipe(e);
    const auto& r = pressure_driven(e);
    const double re = p.effective_radius();
    auto exact = [&](double rp) {
      return [rp](const Vec3& x) { return Vec3(0, 0, dp / (4 * mu * length) * (rp * rp - x.head<2>().squaredNorm())); };
    };
    const double err = relative_velocity_l2_error(p.mesh, r.solution, exact(re), 0.25 * length, 0.75 * length);
    const double err_nominal = relative_velocity_l2_error(p.mesh, r.solution, exact(radius), 0.25 * length, 0.75 * length);
    h.push_back(p.mean_cell);
    errors.push_back(err);
    const double uc = interpolate_at(p.mesh, r.solution, 4, 2, mid_centre());
    std::printf("surface edge %.3g mm, mean cell %.3g mm, %ld hexahedra: L2 velocity error %.4g (R_eff), %.4g (R); "
                "centreline %+.3f %% (R_eff), %+.3f %% (R); Q %+.3f %% (R_eff), %+.3f %% (R)\n",
                1e3 * e, 1e3 * p.mean_cell, static_cast<long>(p.mesh.n_cells()), err, err_nominal,
                100 * (uc / centre_u(re) - 1), 100 * (uc / centre_u(radius) - 1),
                100 * (r.outflow() / poiseuille_q(re) - 1), 100 * (r.outflow() / poiseuille_q(radius) - 1));
    std::fflush(stdout);  // the validation level takes long: show the levels as they come
  }
  for (size_t i = 1; i < errors.size(); ++i) {
    const double rate = std::log(errors[i - 1] / errors[i]) / std::log(h[i - 1] / h[i]);
    std::printf("observed rate %.2f (mean cell %.3g -> %.3g mm)\n", rate, 1e3 * h[i - 1], 1e3 * h[i]);
    EXPECT_GT(rate, 1.7);
  }
}

// pulmo-post on the valve-less, single-outlet pipe, with no valve and no bifurcation
// parameter: it must run (no control volumes, no bifurcation sphere) and its wall shear
// stress must be Poiseuille's, tau = 4 mu Q / (pi R_eff^3), over the middle half of the
// pipe. The recovered wall gradient converges at about first order in the wall cell size:
// -4.3 % at the moderate mesh (surface edge 2.5 mm), -1.7 % at the fine one (1.25 mm,
// 163 thousand hexahedra, the validation level with PULMO_FSI_LONG), so the moderate mesh
// is held to 6 % and the fine one to 2 %.
TEST(FsiPoiseuilleStages, PostprocessingAValvelessPipeNeedsNoParameters) {
  const bool fine = std::getenv("PULMO_FSI_LONG") != nullptr;
  const double edge = fine ? fine_edge : moderate_edge, tolerance = fine ? 0.02 : 0.06;
  const auto& p = pipe(edge);
  const auto& r = pressure_driven(edge);
  const std::string run = p.folder + "/run-p", post = p.folder + "/post-p";
  std::string output;
  ASSERT_EQ(run_pulmo_post(run, p.hex_file, {"physics/viscosity=" + std::to_string(mu)}, post, output), 0) << output;
  std::ifstream in(post + "/post.json");
  const auto result = nlohmann::json::parse(in);
  EXPECT_TRUE(result["valve"].is_null());
  EXPECT_TRUE(result["control_volumes"].is_null());
  EXPECT_TRUE(result["bifurcation"].is_null());
  EXPECT_FALSE(result["slice"].is_null());  // placed in the inlet's frame
  std::string last;
  for (const auto& e : std::filesystem::directory_iterator(post + "/wall"))
    if (e.path().filename().string().rfind("wss-", 0) == 0 && e.path().string() > last) last = e.path().string();
  auto wall = pulmo::read_surface(last);
  vtkDataArray* wss = wall->GetPointData()->GetArray("WSS_magnitude");
  ASSERT_NE(wss, nullptr);
  double sum = 0;
  long n = 0;
  for (vtkIdType i = 0; i < wall->GetNumberOfPoints(); ++i) {
    double x[3];
    wall->GetPoint(i, x);
    if (x[2] < 0.25 * length || x[2] > 0.75 * length) continue;
    sum += wss->GetComponent(i, 0), ++n;
  }
  const double re = p.effective_radius(), tau = 4 * mu * r.outflow() / (M_PI * re * re * re);
  std::printf("valve-less pulmo-post, surface edge %.3g mm: mean WSS %.6g Pa over %ld wall points vs 4 mu Q / (pi "
              "R_eff^3) = %.6g Pa (%+.2f %%)\n",
              1e3 * edge, sum / n, n, tau, 100 * (sum / n / tau - 1));
  EXPECT_GT(n, 50);
  EXPECT_NEAR(sum / n / tau, 1.0, tolerance);
}
