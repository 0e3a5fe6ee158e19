// The valve ODE (RK4 against the analytic solution, order, bounds) and its integrals
// (fluid stress jump, mass, elastic) on surfaces where they are known; the sign checks of
// the Full FSI model at the level of this library.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "pipeline/errors.hpp"
#include "solver/fsi/valve/valve_dynamics.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "test_meshes.hpp"

using namespace pulmo::fsi::valve;
using namespace pulmo::valve_geometry;
namespace t = pulmo::valve_geometry::test;

namespace {

ValveState integrate(ValveState s, double t_end, int steps, double beta, const ValveForcing& f) {
  const double dt = t_end / steps;
  ValveOdeParameters p;
  p.valve_damping = beta;
  for (int n = 0; n < steps; ++n) s = advance_valve_rk4(s, n * dt, dt, p, f);
  return s;
}

// Composite Simpson of f on [a, b] with n (even) intervals.
double simpson(const std::function<double(double)>& f, double a, double b, int n = 2000) {
  const double h = (b - a) / n;
  double sum = f(a) + f(b);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * f(a + i * h);
  return sum * h / 3;
}

struct QuadraturePoint {
  Eigen::Vector3d x;
  BandSample sample;
};

// Midpoint rule on cubes of side h filling [lo, hi], keeping the cells `keep` accepts;
// each point evaluated in the band of half-thickness eps.
template <class Keep>
std::vector<QuadraturePoint> grid(const ValveLevelSet& ls, const Eigen::Vector3d& lo,
                                  const Eigen::Vector3d& hi, double h, double eps, Keep keep) {
  std::vector<Eigen::Vector3d> xs;
  const Eigen::Vector3i n = ((hi - lo) / h).array().ceil().cast<int>();
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const Eigen::Vector3d x = lo + h * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        if (keep(x)) xs.push_back(x);
      }
  std::vector<BandSample> samples;
  ls.evaluate_many(xs, eps, true, samples);
  std::vector<QuadraturePoint> out(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) out[i] = {xs[i], samples[i]};
  return out;
}

constexpr double rho = 1060;

}  // namespace

// c'' + beta c' = a, c(0) = c'(0) = 0: c = (a/beta) t - (a/beta^2)(1 - exp(-beta t)).
TEST(ValveRk4, ConstantForcingMatchesAnalyticWithOrderFour) {
  const double a = 200, beta = 50, t_end = 0.05;
  const double exact_c = a / beta * t_end - a / (beta * beta) * (1 - std::exp(-beta * t_end));
  const double exact_v = a / beta * (1 - std::exp(-beta * t_end));
  ASSERT_LT(exact_c, 1.0);
  auto forcing = [&](double, double, double) { return a; };
  double previous = 0;
  for (int steps : {10, 20, 40, 80}) {
    const ValveState s = integrate({}, t_end, steps, beta, forcing);
    const double err = std::abs(s.c - exact_c) + std::abs(s.dc_dt - exact_v) * t_end;
    if (previous > 0) {
      const double order = std::log2(previous / err);
      std::printf("[rk4] beta dt = %.4f  error %.3e  observed order %.3f\n", beta * t_end / steps, err, order);
      EXPECT_NEAR(order, 4.0, 0.2) << steps << " steps";
    } else {
      std::printf("[rk4] beta dt = %.4f  error %.3e\n", beta * t_end / steps, err);
    }
    previous = err;
  }
  // The thesis's time step: error at round-off level.
  const ValveState fine = integrate({}, t_end, 500, beta, forcing);
  EXPECT_NEAR(fine.c, exact_c, 1e-13);
  EXPECT_NEAR(fine.dc_dt, exact_v, 1e-11);
}

TEST(ValveRk4, NoDampingIsExactForConstantForcing) {
  const double a = 40, t_end = 0.2;  // c = a t^2 / 2 = 0.8
  const ValveState s = integrate({}, t_end, 7, 0.0, [&](double, double, double) { return a; });
  EXPECT_NEAR(s.c, 0.5 * a * t_end * t_end, 1e-14);
  EXPECT_NEAR(s.dc_dt, a * t_end, 1e-13);
}

// A state-dependent forcing (a spring about c = 0.5): order four too.
TEST(ValveRk4, StateDependentForcingOrderFour) {
  const double omega = 20, beta = 4, t_end = 0.3;
  const double mu = beta / 2, w = std::sqrt(omega * omega - mu * mu);
  const double v0 = 0.5;  // c(0) = 0.5, c'(0) = v0: amplitude ~ v0 / omega, inside (0, 1)
  auto exact = [&](double time) { return 0.5 + v0 / w * std::exp(-mu * time) * std::sin(w * time); };
  auto spring = [&](double c, double, double) { return -omega * omega * (c - 0.5); };
  double previous = 0;
  for (int steps : {40, 80, 160}) {
    const ValveState s = integrate({0.5, v0}, t_end, steps, beta, spring);
    const double err = std::abs(s.c - exact(t_end));
    if (previous > 0) {
      const double order = std::log2(previous / err);
      std::printf("[rk4] spring, %d steps: error %.3e, observed order %.3f\n", steps, err, order);
      EXPECT_NEAR(order, 4.0, 0.2);
    }
    previous = err;
  }
}

TEST(ValveRk4, BoundsStickAndRelease) {
  ValveOdeParameters p;
  p.valve_damping = 10;
  double a = -100;
  double seen_min = 1, seen_max = 0;
  auto forcing = [&](double c, double, double) {
    seen_min = std::min(seen_min, c);
    seen_max = std::max(seen_max, c);
    return a;
  };
  const double dt = 1e-3;
  ValveState s;
  double time = 0;
  auto run = [&](int steps) {
    for (int n = 0; n < steps; ++n, time += dt) {
      s = advance_valve_rk4(s, time, dt, p, forcing);
      ASSERT_GE(s.c, 0.0);
      ASSERT_LE(s.c, 1.0);
    }
  };
  run(50);  // forced shut: stays at 0 with zero velocity
  EXPECT_EQ(s.c, 0.0);
  EXPECT_EQ(s.dc_dt, 0.0);
  a = 100;  // the forcing reverses: it leaves the bound
  run(1);
  EXPECT_GT(s.c, 0.0);
  EXPECT_GT(s.dc_dt, 0.0);
  a = 2000;  // driven open: reaches 1, sticks there at rest
  run(200);
  EXPECT_EQ(s.c, 1.0);
  EXPECT_EQ(s.dc_dt, 0.0);
  a = -2000;
  run(1);
  EXPECT_LT(s.c, 1.0);
  EXPECT_LT(s.dc_dt, 0.0);
  run(200);
  EXPECT_EQ(s.c, 0.0);
  EXPECT_EQ(s.dc_dt, 0.0);
  // RK4's stage values overshoot the bounds; the forcing only ever saw [0, 1].
  EXPECT_GE(seen_min, 0.0);
  EXPECT_LE(seen_max, 1.0);
}

// c'' + beta c' = 0 from c' = 1: the velocity decays under RK4 just inside the stability
// limit and grows just outside it, and check_damping_step draws the line at that limit.
TEST(ValveRk4, DampingStabilityLimit) {
  const double beta = 600;
  for (double factor : {0.99, 1.01}) {
    const double dt = factor * rk4_real_stability_limit / beta;
    ValveState s{0.5, 1e-3};
    ValveOdeParameters p;
    p.valve_damping = beta;
    for (int n = 0; n < 400; ++n) s = advance_valve_rk4(s, n * dt, dt, p, [](double, double, double) { return 0.0; });
    if (factor < 1)
      EXPECT_LT(std::abs(s.dc_dt), 1e-3) << "beta dt = " << beta * dt;
    else
      EXPECT_GT(std::abs(s.dc_dt), 1e-3) << "beta dt = " << beta * dt;
  }
  EXPECT_NO_THROW(check_damping_step(600, 0.004));  // beta dt = 2.4, below the RK4 limit 2.785
  try {
    check_damping_step(600, 0.005);
    ADD_FAILURE() << "beta dt = 3 accepted";
  } catch (const pulmo::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'valve/valve damping' = 600"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'time/time step' = 0.005"), std::string::npos) << e.what();
  }
}

TEST(ValveRk4, NonFiniteForcingIsANumericalError) {
  ValveOdeParameters p;
  EXPECT_THROW(advance_valve_rk4({}, 0, 1e-4, p, [](double, double, double) { return std::nan(""); }),
               pulmo::NumericalError);
}

TEST(ValveIntegrals, NormalStress) {
  Eigen::Matrix3d grad_u;
  grad_u << 1, 2, 0, 0, -3, 4, 5, 0, 2;
  const Eigen::Vector3d n = Eigen::Vector3d(0, 0, 1);
  // (sigma n).n = -p + 2 mu du_z/dz.
  EXPECT_NEAR(normal_stress(grad_u, 100, 3.5e-3, n), -100 + 2 * 3.5e-3 * 2, 1e-12);
  const Eigen::Vector3d m = Eigen::Vector3d(1, 1, 0).normalized();
  EXPECT_NEAR(normal_stress(grad_u, 0, 1, m), 2 * 0.5 * (1 + 2 + 0 - 3), 1e-12);
}

// A flat disc filling a pipe of radius R (the quadrature domain stops at the wall, like
// the attachment line), p_up below and p_down above: F = (p_up - p_down) |Gamma|.
TEST(ValveIntegrals, FlatDiscUniformPressureJump) {
  const double r = 0.01, eps = 1e-3, h = eps / 5, a = 5e-3;
  auto s = t::disc(r, 20);
  for (auto& g : s.opening_field) g = Eigen::Vector3d(0, 0, a);
  ValveLevelSet ls(s);
  const auto points = grid(ls, {-r, -r, -1.2 * eps}, {r, r, 1.2 * eps}, h, eps,
                           [&](const Eigen::Vector3d& x) { return x.head<2>().norm() < r; });
  const double p_up = 1000, p_down = 200;
  ValveIntegralParameters prm;
  prm.eps = eps;
  prm.blood_density = rho;
  prm.density_scaling = 1;
  ValveIntegrals sums;
  double voxel_area = 0;
  for (const auto& q : points) {
    const double p = q.x.z() < 0 ? p_up : p_down;
    accumulate_valve_integrals(q.sample, h * h * h, -p, prm, sums);
    if (q.x.z() > 0 && q.x.z() < h) voxel_area += h * h;
  }
  const double area = t::pi * r * r;
  std::printf("[integrals] disc: F / (dp pi R^2) = %.5f, int delta / area = %.5f\n",
              sums.fluid / ((p_up - p_down) * area), sums.area / area);
  EXPECT_NEAR(sums.fluid / ((p_up - p_down) * voxel_area), 1.0, 1e-3);
  EXPECT_NEAR(sums.fluid / ((p_up - p_down) * area), 1.0, 0.02);
  EXPECT_NEAR(sums.area / voxel_area, 1.0, 1e-3);
  EXPECT_NEAR(sums.mass / (2 * eps * rho * a * voxel_area), 1.0, 1e-3);
  EXPECT_NEAR(sums.elastic, 0.0, 1e-9);  // flat at rest: H = H-hat = 0
  EXPECT_NO_THROW(check_valve_mass(sums, "disc.vtp"));
  // A jump pushing downstream opens the valve...
  const double forcing = valve_forcing(sums, 1.0, "disc.vtp");
  EXPECT_GT(forcing, 0);
  ValveOdeParameters ode;
  ode.valve_damping = 100;
  auto constant = [&](double f) { return [f](double, double, double) { return f; }; };
  const ValveState opened = advance_valve_rk4({}, 0, 1e-4, ode, constant(forcing));
  EXPECT_GT(opened.c, 0);
  // ...reversed, it keeps a closed valve closed and closes an open one.
  ValveIntegrals reversed;
  for (const auto& q : points) accumulate_valve_integrals(q.sample, h * h * h, -(q.x.z() < 0 ? p_down : p_up), prm, reversed);
  const double back = valve_forcing(reversed, 1.0, "disc.vtp");
  EXPECT_LT(back, 0);
  EXPECT_NEAR(reversed.fluid, -sums.fluid, 1e-9 * std::abs(sums.fluid));
  const ValveState shut = advance_valve_rk4({}, 0, 1e-4, ode, constant(back));
  EXPECT_EQ(shut.c, 0.0);
  EXPECT_EQ(shut.dc_dt, 0.0);
  const ValveState closing = advance_valve_rk4({0.5, 0}, 0, 1e-4, ode, constant(back));
  EXPECT_LT(closing.c, 0.5);
}

TEST(ValveIntegrals, VanishingMassIsRefused) {
  const double r = 0.01, eps = 1e-3, h = eps / 4;
  auto s = t::disc(r, 10);
  ValveIntegralParameters prm;
  prm.eps = eps;
  prm.blood_density = rho;
  auto integrals_with = [&](const Eigen::Vector3d& g, double scaling) {
    for (auto& v : s.opening_field) v = g;
    ValveLevelSet ls(s);
    prm.density_scaling = scaling;
    ValveIntegrals sums;
    for (const auto& q : grid(ls, {-r, -r, -eps}, {r, r, eps}, h, eps,
                              [&](const Eigen::Vector3d& x) { return x.head<2>().norm() < r; }))
      accumulate_valve_integrals(q.sample, h * h * h, 0.0, prm, sums);
    return sums;
  };
  auto message = [](const ValveIntegrals& sums) {
    try {
      check_valve_mass(sums, "valve.vtp");
    } catch (const pulmo::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string zero = message(integrals_with(Eigen::Vector3d::Zero(), 1));
  EXPECT_NE(zero.find("valve.vtp"), std::string::npos) << zero;
  EXPECT_NE(zero.find("zero"), std::string::npos) << zero;
  const std::string tangent = message(integrals_with(Eigen::Vector3d(3e-3, 1e-3, 0), 1));
  EXPECT_NE(tangent.find("tangent"), std::string::npos) << tangent;
  const std::string no_density = message(integrals_with(Eigen::Vector3d(0, 0, 1e-3), 0));
  EXPECT_NE(no_density.find("density scaling"), std::string::npos) << no_density;
  EXPECT_THROW(valve_forcing(ValveIntegrals{}, 1.0, "valve.vtp"), pulmo::InputError);  // no band
  EXPECT_EQ(message(integrals_with(Eigen::Vector3d(0, 0, 1e-3), 1)), "");
  EXPECT_EQ(message(integrals_with(Eigen::Vector3d(0, 0, 1e-3), -0.5)), "");  // negative s allowed
}

// Closed: a sphere of radius R1 (outward normals), g = (R2/R1 - 1) x, so the shape at c is
// the sphere of radius R = R1 + c (R2 - R1): H = -2/R, H-hat = -2/R1, g.n = R2 - R1.
// Pressure p_in inside, p_out outside. The volume integrals follow from
// int delta dV = 4 pi int delta(s) (R + s)^2 ds (phi = s), which the checks use.
TEST(ValveIntegrals, GrowingSphereFluidMassAndElastic) {
  const double r1 = 0.005, r2 = 0.0075, c = 0.6, eps = 7.5e-4, h = eps / 4;
  const double r = r1 + c * (r2 - r1);
  auto s = t::icosphere(r1, 4);
  for (size_t i = 0; i < s.closed_points.size(); ++i) s.opening_field[i] = (r2 / r1 - 1) * s.closed_points[i];
  ValveLevelSet ls(s);
  ls.update(c);
  const double reach = r + eps + 2 * h;
  const auto points = grid(ls, Eigen::Vector3d::Constant(-reach), Eigen::Vector3d::Constant(reach), h, eps,
                           [&](const Eigen::Vector3d& x) { return std::abs(x.norm() - r) < eps + 2 * h; });
  const double p_in = 900, p_out = 100, h0 = 30;
  ValveIntegralParameters prm;
  prm.eps = eps;
  prm.blood_density = rho;
  prm.density_scaling = 2;
  prm.initial_curvature = h0;
  ValveIntegrals sums;
  for (const auto& q : points) {
    // The pressure jumps on the discrete surface (the inscribed polyhedron lies up to 7 um
    // inside the sphere; a jump on the exact sphere would shift F by about 1 %).
    const double p = q.sample.phi < 0 ? p_in : p_out;
    accumulate_valve_integrals(q.sample, h * h * h, -p, prm, sums);
  }
  auto shell = [&](double from, double to) {
    return 4 * t::pi * simpson([&](double x) { return smeared_delta(x, eps) * (r + x) * (r + x); }, from, to);
  };
  const double inner = shell(-eps, 0), outer = shell(0, eps);
  const double f_expected = 2 * (p_in * inner - p_out * outer);
  const double e_expected = (-2 / r + 2 / r1 - h0) * (inner + outer);
  const double m_expected = 2 * 2 * eps * rho * (r2 - r1) * (inner + outer);
  std::printf("[integrals] sphere: F %.5f, E %.5f, M %.5f, area %.5f (ratios to exact)\n",
              sums.fluid / f_expected, sums.elastic / e_expected, sums.mass / m_expected,
              sums.area / (inner + outer));
  EXPECT_NEAR(sums.area / (inner + outer), 1.0, 0.01);
  EXPECT_NEAR(sums.fluid / f_expected, 1.0, 0.01);
  // Gauge-invariant force: 4 I O / (I + O) (p_in - p_out), I, O the half shells.
  EXPECT_NEAR(fluid_force(sums) / (4 * inner * outer / (inner + outer) * (p_in - p_out)), 1.0, 0.01);
  EXPECT_NEAR(sums.elastic / e_expected, 1.0, 0.01);
  EXPECT_NEAR(sums.mass / m_expected, 1.0, 0.01);
  // The same on the surface itself (start-up sign checks).
  const double area = 4 * t::pi * r * r;
  EXPECT_NEAR(elastic_surface_integral(ls, h0) / ((-2 / r + 2 / r1 - h0) * area), 1.0, 0.005);
  EXPECT_NEAR(opening_flux_surface_integral(ls) / ((r2 - r1) * area), 1.0, 0.005);
  // Uniform jump against the sphere's own area: within the curvature correction (eps/R).
  EXPECT_NEAR(sums.fluid / ((p_in - p_out) * 4 * t::pi * r * r), 1.0, 0.1);
}

// With no fluid force, the elastic term alone brings an open valve back to c = 0 when
// gamma E > 0 for c > 0: here (growing sphere, H0 = 0) E/M = (2/R1 - 2/R(c)) / (rho_G g.n),
// whose volume integrals the previous test checked; gamma > 0 closes the valve.
TEST(ValveIntegrals, ElasticTermAloneClosesAnOpenValve) {
  const double r1 = 0.005, r2 = 0.0075, eps = 7.5e-4, gamma = 0.05, rho_gamma = 2 * eps * rho;
  auto e_over_m = [&](double c) {
    const double rc = r1 + c * (r2 - r1);
    return (2 / r1 - 2 / rc) / (rho_gamma * (r2 - r1));
  };
  EXPECT_GT(e_over_m(0.5), 0);
  ValveOdeParameters ode;
  ode.valve_damping = 50;
  ValveState s{1.0, 0.0};
  double time = 0;
  const double dt = 1e-4;
  int steps = 0;
  while (s.c > 0 && steps < 20000) {
    s = advance_valve_rk4(s, time, dt, ode, [&](double c, double, double) { return -gamma * e_over_m(c); });
    time += dt;
    ++steps;
  }
  std::printf("[integrals] elastic closing from c = 1: %.1f ms\n", 1e3 * time);
  EXPECT_EQ(s.c, 0.0);
  EXPECT_EQ(s.dc_dt, 0.0);
  EXPECT_LT(steps, 20000);
}

// ---------------------------------------------------------------------------------------
// The implicit-velocity coupling (valve_dynamics.hpp, 'valve/coupling' = implicit).
// ---------------------------------------------------------------------------------------
namespace {
// n steps of the implicit-velocity scheme for a fluid force F0 + F1 c' with F0, F1
// constant: M c'' + (beta M - F1) c' = F0 - gamma E.
ValveState integrate_implicit(ValveState s, double t_end, int steps, double beta, const ImplicitValveForces& f) {
  const double dt = t_end / steps;
  for (int n = 0; n < steps; ++n) {
    const double c = implicit_valve_position(s, dt);
    s = {c, implicit_valve_velocity(c, s.dc_dt, dt, beta, f)};
  }
  return s;
}
}  // namespace

// M c'' + lambda M c' = a M from rest, lambda = beta - F1/M: c' = (a/lambda)(1 - exp(-lambda t)),
// c = (a/lambda) t - (a/lambda^2)(1 - exp(-lambda t)). BDF1 in the velocity, explicit in the
// position: first order, so halving dt halves the error (ratio 2 +- 0.2).
TEST(ValveImplicit, ConstantForcesMatchAnalyticWithOrderOne) {
  ImplicitValveForces f;
  f.mass = 1e-6;
  f.fluid_per_velocity = -2e-5;  // N s: with beta = 30, lambda = 50 1/s
  f.fluid_static = 3e-4;
  f.elastic = 1e-4;
  const double beta = 30, lambda = beta - f.fluid_per_velocity / f.mass, a = (f.fluid_static - f.elastic) / f.mass;
  const double t_end = 0.004;  // c stays inside (0, 1)
  const double v_exact = a / lambda * (1 - std::exp(-lambda * t_end));
  const double c_exact = a / lambda * t_end - a / (lambda * lambda) * (1 - std::exp(-lambda * t_end));
  ASSERT_LT(c_exact, 1.0);
  double previous_v = 0, previous_c = 0;
  for (int steps : {50, 100, 200, 400}) {
    const auto s = integrate_implicit({0, 0}, t_end, steps, beta, f);
    const double ev = std::abs(s.dc_dt - v_exact), ec = std::abs(s.c - c_exact);
    EXPECT_LT(ev, 0.05 * v_exact) << steps;
    if (previous_v > 0) {
      EXPECT_NEAR(previous_v / ev, 2.0, 0.2) << steps;
      EXPECT_NEAR(previous_c / ec, 2.0, 0.2) << steps;
    }
    previous_v = ev;
    previous_c = ec;
  }
}

namespace {
// The same with the BDF2 step of time/scheme = bdf2 at equal steps (a0 = 3/2, h = 2 c'^{n-1}
// - c'^{n-2} / 2; position to c'' = (c'^{n-1} - c'^{n-2}) / dt), started by one BDF1 step
// from rest, as pulmo-fsi does (Simulation::valve_second_order).
ValveState integrate_implicit_bdf2(double t_end, int steps, double beta, const ImplicitValveForces& f) {
  const double dt = t_end / steps;
  ValveState s{0, 0};
  double older = 0;  // c'^{n-2}
  for (int n = 0; n < steps; ++n) {
    const bool second = s.dc_dt != 0;
    const double c = implicit_valve_position(s, dt, second ? (s.dc_dt - older) / dt : 0.0);
    const double v = second ? implicit_valve_velocity(c, 2 * s.dc_dt - 0.5 * older, dt, beta, f, 1.5)
                            : implicit_valve_velocity(c, s.dc_dt, dt, beta, f);
    older = s.dc_dt;
    s = {c, v};
  }
  return s;
}
}  // namespace

// The same analytic solution: BDF2 in the velocity and c'' in the position make the step
// second order (halving dt quarters the error, ratio 4 +- 0.6), and at 100 steps it is more
// than 10 times closer than BDF1's.
TEST(ValveImplicit, Bdf2StepIsSecondOrder) {
  ImplicitValveForces f;
  f.mass = 1e-6;
  f.fluid_per_velocity = -2e-5;
  f.fluid_static = 3e-4;
  f.elastic = 1e-4;
  const double beta = 30, lambda = beta - f.fluid_per_velocity / f.mass, a = (f.fluid_static - f.elastic) / f.mass;
  const double t_end = 0.004;
  const double v_exact = a / lambda * (1 - std::exp(-lambda * t_end));
  const double c_exact = a / lambda * t_end - a / (lambda * lambda) * (1 - std::exp(-lambda * t_end));
  double previous_v = 0, previous_c = 0;
  for (int steps : {50, 100, 200, 400}) {
    const auto s = integrate_implicit_bdf2(t_end, steps, beta, f);
    const double ev = std::abs(s.dc_dt - v_exact), ec = std::abs(s.c - c_exact);
    std::printf("[implicit bdf2] %d steps: velocity error %.3g, position error %.3g\n", steps, ev / v_exact,
                ec / c_exact);
    if (previous_v > 0) {
      EXPECT_NEAR(previous_v / ev, 4.0, 0.6) << steps;
      EXPECT_NEAR(previous_c / ec, 4.0, 0.6) << steps;
    }
    previous_v = ev;
    previous_c = ec;
  }
  const auto bdf1 = integrate_implicit({0, 0}, t_end, 100, beta, f);
  const auto bdf2 = integrate_implicit_bdf2(t_end, 100, beta, f);
  EXPECT_LT(std::abs(bdf2.dc_dt - v_exact), 0.1 * std::abs(bdf1.dc_dt - v_exact));
  EXPECT_LT(std::abs(bdf2.c - c_exact), 0.1 * std::abs(bdf1.c - c_exact));
}

// The reason for the scheme: a fluid damping far beyond what the explicit step can carry
// (-F1 dt / M = 40). The explicitly lagged force, F0 + F1 c'^{n-1}, grows 39-fold a step; the implicit step goes straight to the terminal velocity (F0 - gamma E)/(-F1)
// and stays there without overshoot.
TEST(ValveImplicit, StiffFluidDampingIsStableWhereTheLaggedForceIsNot) {
  ImplicitValveForces f;
  f.mass = 1e-7;
  f.fluid_per_velocity = -1e-3;
  f.fluid_static = 1e-3;
  const double dt = 4e-3, terminal = f.fluid_static / -f.fluid_per_velocity;
  ValveState s{0, 0};
  for (int n = 0; n < 50; ++n) {
    const double c = implicit_valve_position(s, dt);
    s = {c, implicit_valve_velocity(c, s.dc_dt, dt, 0, f)};
    if (s.c >= 1) break;
    EXPECT_LE(s.dc_dt, terminal * (1 + 1e-9)) << n;
    EXPECT_GT(s.dc_dt, 0) << n;
  }
  EXPECT_NEAR(s.dc_dt, terminal, 1e-3 * terminal);
  // Lagged: the force frozen at F0 + F1 c'^{n-1} over the step (an RK4 step with a frozen
  // forcing and no damping is exact, c'^n = c'^{n-1} + dt force / M); no bounds here.
  double lagged = 0;
  for (int n = 0; n < 5; ++n) lagged += dt * (f.fluid_static + f.fluid_per_velocity * lagged) / f.mass;
  EXPECT_GT(std::abs(lagged), 1e3 * terminal);
}

// Contact at the bounds: closed and pushed closed, it stays at rest; open and pushed open,
// it stays; the first step of the other sign moves it off the bound.
TEST(ValveImplicit, BoundsStickAndRelease) {
  ImplicitValveForces f;
  f.mass = 1e-6;
  f.fluid_per_velocity = -1e-4;
  f.fluid_static = -1e-3;
  EXPECT_TRUE(implicit_valve_stays_at_bound(0, implicit_valve_drive(0, 1e-3, f)));
  EXPECT_EQ(implicit_valve_velocity(0, 0, 1e-3, 10, f), 0.0);
  EXPECT_GT(implicit_valve_velocity(1, 0, 1e-3, 10, f), -1e9);
  EXPECT_LT(implicit_valve_velocity(1, 0, 1e-3, 10, f), 0.0);  // open, pushed closed: leaves 1
  f.fluid_static = 1e-3;
  EXPECT_TRUE(implicit_valve_stays_at_bound(1, implicit_valve_drive(0, 1e-3, f)));
  EXPECT_EQ(implicit_valve_velocity(1, 0, 1e-3, 10, f), 0.0);
  EXPECT_GT(implicit_valve_velocity(0, 0, 1e-3, 10, f), 0.0);  // closed, pushed open: leaves 0
  EXPECT_EQ(implicit_valve_position({0.999, 5}, 1e-3), 1.0);
  EXPECT_EQ(implicit_valve_position({0.001, -5}, 1e-3), 0.0);
}

// A fluid that would feed the motion (dF/dc' > M/dt + beta M) is a NumericalError that
// names dF/dc', not a silent sign flip of the velocity.
TEST(ValveImplicit, FeedingFluidIsANumericalError) {
  ImplicitValveForces f;
  f.mass = 1e-6;
  f.fluid_per_velocity = 2e-3;  // > M/dt = 1e-3
  f.fluid_static = 1e-3;
  try {
    implicit_valve_velocity(0.5, 0, 1e-3, 0, f);
    ADD_FAILURE() << "accepted";
  } catch (const pulmo::NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("dF/dc' = 0.002"), std::string::npos) << e.what();
  }
}
