// Checks of the Full FSI valve model that need no fluid solve:
// - RK4 against the analytic solution of c'' + beta c' = a up to the bound c = 1, where
//   the valve must stop at rest (kinematic contact) within one step of the analytic
//   hitting time;
// - Pulmo's sign conventions with the real band integrals on the synthetic valve template
//   (pulmo-synth's, the shape every patient valve is registered from), fed by a prescribed
//   pressure field: a jump pushing downstream opens the closed valve, the reversed jump
//   closes the open one, and with no fluid force the elastic term alone brings the open
//   valve back to c = 0; the elastic-sign rule refuses H0 = 0 on this template.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "solver/fsi/valve/valve_dynamics.hpp"
#include "pipeline/valve/valve_geometry.hpp"

using namespace pulmo::fsi::valve;
using namespace pulmo::valve_geometry;
namespace fs = std::filesystem;

namespace {

constexpr double rho = 1060;

// c'' + beta c' = a, c(0) = c'(0) = 0.
double exact_c(double a, double beta, double t) { return a / beta * t - a / (beta * beta) * (1 - std::exp(-beta * t)); }
double exact_v(double a, double beta, double t) { return a / beta * (1 - std::exp(-beta * t)); }

}  // namespace

// Analytic up to the bound, then at rest at c = 1. Error bound of classical RK4 for this
// linear problem: its amplification factor differs from exp(-beta dt) by (beta dt)^5 / 120,
// acting on the transient of size a / beta^2 (on c) or a / beta (on c'), so after N steps
// the error is at most N (beta dt)^5 / 120 times that (asserted; observed about 13 times
// smaller).
TEST(FullFsiOde, AnalyticUntilTheBoundThenAtRest) {
  const double a = 600, beta = 50, dt = 1e-3;
  // Hitting time of c = 1 by Newton on exact_c(t) = 1.
  double t_hit = 0.1;
  for (int i = 0; i < 50; ++i) t_hit -= (exact_c(a, beta, t_hit) - 1) / exact_v(a, beta, t_hit);
  ASSERT_NEAR(exact_c(a, beta, t_hit), 1.0, 1e-14);
  ValveOdeParameters p;
  p.valve_damping = beta;
  ValveState s;
  double t = 0, max_err_c = 0, max_err_v = 0, t_reached = -1;
  for (int n = 0; n < 400; ++n) {
    s = advance_valve_rk4(s, t, dt, p, [&](double, double, double) { return a; });
    t += dt;
    if (t < t_hit - 1e-12) {
      max_err_c = std::max(max_err_c, std::abs(s.c - exact_c(a, beta, t)));
      max_err_v = std::max(max_err_v, std::abs(s.dc_dt - exact_v(a, beta, t)));
    } else {
      if (t_reached < 0) t_reached = t;
      ASSERT_EQ(s.c, 1.0) << "t = " << t;
      ASSERT_EQ(s.dc_dt, 0.0) << "t = " << t;
    }
  }
  std::printf("[full-fsi ode] hitting time %.6f s analytic, %.6f s RK4 (dt %.0e); max error before it: c %.2e, "
              "c' %.2e 1/s\n",
              t_hit, t_reached, dt, max_err_c, max_err_v);
  const double n_steps = std::ceil(t_hit / dt), local = std::pow(beta * dt, 5) / 120;
  EXPECT_LT(max_err_c, n_steps * local * a / (beta * beta));
  EXPECT_LT(max_err_v, n_steps * local * a / beta);
  EXPECT_GT(max_err_c, 0.0);  // a genuine approximation, not the exact formula
  EXPECT_GE(t_reached, t_hit - 1e-12);
  EXPECT_LT(t_reached, t_hit + dt + 1e-12);
}

namespace {

// The coarse synthetic template (pulmo-synth golden output, in mm) in metres.
ValveSurface template_valve() {
  const std::string file = std::string(PULMO_SOURCE_DIR) + "/tests/golden/synth/valve-coarse/expected/template.vtp";
  auto data = pulmo::read_surface(file);
  pulmo::scale_to_metres(data.GetPointer(), pulmo::metres_per(pulmo::length_unit_of(data.GetPointer()).value_or("mm"), file),
                         {"OpenDisplacement"});
  return valve_surface_from_polydata(data, file, true);
}

// Band integrals on a voxel grid (side h, midpoint rule) covering the valve at its current
// opening, with the prescribed pressure p = p_up upstream of the leaflets (phi < 0) and
// p_down downstream (phi > 0): the stress field of a closed valve holding a jump.
struct GridIntegrator {
  double eps, h;
  ValveIntegralParameters prm;
  ValveIntegrals operator()(const ValveLevelSet& ls, double p_up, double p_down) const {
    const auto box = ls.bounding_box(eps + h);
    std::vector<Eigen::Vector3d> xs;
    for (double z = box[4]; z < box[5]; z += h)
      for (double y = box[2]; y < box[3]; y += h)
        for (double x = box[0]; x < box[1]; x += h) xs.emplace_back(x + h / 2, y + h / 2, z + h / 2);
    std::vector<BandSample> samples;
    ls.evaluate_many(xs, eps, true, samples);
    ValveIntegrals sums;
    for (const auto& s : samples)
      if (s.in_band) accumulate_valve_integrals(s, h * h * h, -(s.phi < 0 ? p_up : p_down), prm, sums);
    return sums;
  }
};

struct ValveRun {
  double c_end = 0, t_end = 0;
  int steps = 0;
};

// Algorithm 1 without the fluid: integrals of the current shape, one RK4 step with them
// frozen, move the surface; until c reaches `target` or max_steps.
ValveRun algorithm_one(ValveLevelSet& ls, const GridIntegrator& integrate, ValveState s, double gamma, double beta,
                  double p_up, double p_down, double dt, double target, int max_steps) {
  ValveOdeParameters ode;
  ode.valve_damping = beta;
  ValveRun r;
  for (; r.steps < max_steps; ++r.steps) {
    ls.update(s.c);
    const double a = valve_forcing(integrate(ls, p_up, p_down), gamma, "template.vtp");
    s = advance_valve_rk4(s, r.t_end, dt, ode, [a](double, double, double) { return a; });
    r.t_end += dt;
    if (s.c == target) break;
  }
  r.c_end = s.c;
  return r;
}

}  // namespace

TEST(FullFsiSigns, TemplateValveOpensUnderADownstreamJumpClosesUnderTheReverseAndElasticallyAlone) {
  const std::string file = std::string(PULMO_SOURCE_DIR) + "/tests/golden/synth/valve-coarse/expected/template.vtp";
  if (!fs::exists(file)) GTEST_SKIP() << file << " is not there";
  const ValveSurface valve = template_valve();
  // The elastic-sign rule on this template: H0 = 0 with gamma > 0 pushes it open (refused,
  // naming the bound on H0); below the bound it is accepted.
  const auto shape = tabulate_valve_shape(valve, 10);
  double bound = 1e300;
  for (const auto& r : shape) bound = std::min(bound, r.curvature_change / r.area);
  std::printf("[full-fsi signs] template: int (H - H_hat) dA at c = 1: %.4g m, smallest mean of H - H_hat over c: "
              "%.1f 1/m\n",
              shape.back().curvature_change, bound);
  ASSERT_LT(bound, 0.0);  // the leaflets flatten as they open (README.md, elastic sign)
  const double gamma = 0.05, h0 = bound - 30;  // H0 30 1/m below the bound
  try {
    check_elastic_sign(shape, gamma, 0.0, "template.vtp");
    ADD_FAILURE() << "H0 = 0 accepted";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("initial curvature term"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("template.vtp"), std::string::npos) << e.what();
  }
  EXPECT_GT(check_elastic_sign(shape, gamma, h0, "template.vtp"), 0.0);

  GridIntegrator integrate;
  integrate.eps = 1.5e-3;
  integrate.h = 0.6e-3;
  integrate.prm.eps = integrate.eps;
  integrate.prm.blood_density = rho;
  integrate.prm.density_scaling = 1;
  integrate.prm.initial_curvature = h0;
  ValveLevelSet ls(valve);
  // Gauge invariance: a uniform pressure exerts no force on the leaflets. The raw band
  // integral sees -p0 W (the band's halves differ in weight on the curved leaflets); the
  // fluid force of the ODE does not.
  const double p0 = 2000;
  const ValveIntegrals uniform = integrate(ls, p0, p0);
  std::printf("[full-fsi signs] uniform %.0f Pa: raw int 2 sign(phi) (sigma n).n delta = %.4g N, W = %.4g |Gamma|, "
              "fluid_force = %.3g N\n",
              p0, uniform.fluid, uniform.side_weight / ls.area(), fluid_force(uniform));
  EXPECT_GT(std::abs(uniform.fluid), 0.01 * p0 * ls.area());  // the offset the correction removes
  EXPECT_NEAR(fluid_force(uniform), 0.0, 1e-9 * p0 * ls.area());
  // The fluid force measures the jump: F ~ (p_up - p_down) |Gamma|, at any gauge.
  const ValveIntegrals closed = integrate(ls, 2000, 0);
  const double f_closed = fluid_force(closed);
  std::printf("[full-fsi signs] closed: F %.4g N (jump x area %.4g N), gamma E %.4g N, M %.4g kg m\n", f_closed,
              2000 * ls.area(), gamma * closed.elastic, closed.mass);
  EXPECT_GT(f_closed, 0.0);
  EXPECT_NEAR(f_closed / (2000 * ls.area()), 1.0, 0.15);
  EXPECT_NEAR(fluid_force(integrate(ls, 2000 + p0, p0)) / f_closed, 1.0, 1e-9);
  EXPECT_GT(closed.mass, 0.0);
  EXPECT_GT(closed.elastic, 0.0);  // with H0 below the bound, E > 0 pulls closed
  // Opening threshold: a jump below gamma E(0) / |Gamma| keeps the valve shut.
  const double threshold = gamma * closed.elastic / f_closed * 2000;
  std::printf("[full-fsi signs] opening threshold %.1f Pa\n", threshold);
  const double dt = 1e-3, beta = 20;
  const ValveRun shut = algorithm_one(ls, integrate, {}, gamma, beta, 0.5 * threshold, 0, dt, 1.0, 5);
  EXPECT_EQ(shut.c_end, 0.0);
  // A jump pushing downstream (p_up > p_down) opens the closed valve all the way.
  const double jump = 2 * threshold;
  const ValveRun open = algorithm_one(ls, integrate, {}, gamma, beta, jump, 0, dt, 1.0, 150);
  std::printf("[full-fsi signs] jump %.0f Pa downstream: c = %.3f after %.0f ms\n", jump, open.c_end,
              1e3 * open.t_end);
  EXPECT_EQ(open.c_end, 1.0);
  // The reversed jump closes the open valve.
  const ValveRun closing = algorithm_one(ls, integrate, {1.0, 0.0}, gamma, beta, 0, jump, dt, 0.0, 150);
  std::printf("[full-fsi signs] jump %.0f Pa reversed: c = %.3f after %.0f ms\n", jump, closing.c_end,
              1e3 * closing.t_end);
  EXPECT_EQ(closing.c_end, 0.0);
  // No fluid force: the elastic term alone closes it, more slowly.
  const ValveRun elastic = algorithm_one(ls, integrate, {1.0, 0.0}, gamma, beta, 0, 0, dt, 0.0, 400);
  std::printf("[full-fsi signs] no fluid force: c = %.3f after %.0f ms\n", elastic.c_end, 1e3 * elastic.t_end);
  EXPECT_EQ(elastic.c_end, 0.0);
  EXPECT_GT(elastic.t_end, closing.t_end);
}
