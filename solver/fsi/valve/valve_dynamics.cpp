#include "solver/fsi/valve/valve_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::fsi::valve {
namespace {

// |M| below this fraction of int |rho_Gamma| |g| delta counts as a vanishing mass: the
// opening field is (nearly) tangent to the leaflets and F / M would be meaningless.
constexpr double vanishing_mass_fraction = 1e-3;

struct Derivative {
  double dc = 0, dv = 0;
};

}  // namespace

void check_damping_step(double valve_damping, double dt) {
  if (valve_damping * dt <= rk4_real_stability_limit) return;
  throw InputError(fmt::format(
      "'valve/valve damping' = {} 1/s with 'time/time step' = {} s gives beta dt = {:.3g}, beyond the "
      "stability limit {:.4f} of the valve ODE's explicit RK4 step: lower the damping below {:.4g} 1/s or the "
      "time step below {:.3g} s",
      valve_damping, dt, valve_damping * dt, rk4_real_stability_limit, rk4_real_stability_limit / dt,
      rk4_real_stability_limit / valve_damping));
}

ValveState advance_valve_rk4(const ValveState& state, double t, double dt,
                             const ValveOdeParameters& p, const ValveForcing& forcing) {
  if (!(dt > 0)) throw InternalError(fmt::format("advance_valve_rk4: time step {} is not positive", dt));
  const double beta = p.valve_damping;
  auto rate = [&](double c, double v, double time) {
    const double a = forcing(std::clamp(c, 0.0, 1.0), v, time);
    if (!std::isfinite(a))
      throw NumericalError(fmt::format("valve ODE: the forcing is not finite at t = {:.6g} s "
                                       "(c = {:.6g}, dc/dt = {:.6g})",
                                       time, c, v));
    return Derivative{v, a - beta * v};
  };
  const double c0 = state.c, v0 = state.dc_dt, h = dt;
  const Derivative k1 = rate(c0, v0, t);
  const Derivative k2 = rate(c0 + 0.5 * h * k1.dc, v0 + 0.5 * h * k1.dv, t + 0.5 * h);
  const Derivative k3 = rate(c0 + 0.5 * h * k2.dc, v0 + 0.5 * h * k2.dv, t + 0.5 * h);
  const Derivative k4 = rate(c0 + h * k3.dc, v0 + h * k3.dv, t + h);
  ValveState next;
  next.c = c0 + h / 6.0 * (k1.dc + 2 * k2.dc + 2 * k3.dc + k4.dc);
  next.dc_dt = v0 + h / 6.0 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  if (!std::isfinite(next.c) || !std::isfinite(next.dc_dt))
    throw NumericalError(fmt::format("valve ODE: the state is not finite after the step from "
                                     "t = {:.6g} s",
                                     t));
  // Kinematic contact: c stays in [0, 1], and at a bound it cannot keep moving outwards.
  if (next.c <= 0) {
    next.c = 0;
    next.dc_dt = std::max(next.dc_dt, 0.0);
  } else if (next.c >= 1) {
    next.c = 1;
    next.dc_dt = std::min(next.dc_dt, 0.0);
  }
  return next;
}

double implicit_valve_position(const ValveState& previous, double dt, double acceleration) {
  return std::clamp(previous.c + dt * previous.dc_dt + 0.5 * dt * dt * acceleration, 0.0, 1.0);
}

double implicit_valve_drive(double history_velocity, double dt, const ImplicitValveForces& f) {
  return f.mass * history_velocity / dt + f.fluid_static - f.elastic;
}

bool implicit_valve_stays_at_bound(double c, double drive) { return (c <= 0 && drive <= 0) || (c >= 1 && drive >= 0); }

double implicit_valve_velocity(double c, double history_velocity, double dt, double valve_damping,
                               const ImplicitValveForces& f, double mass_factor) {
  if (!(dt > 0)) throw InternalError(fmt::format("implicit_valve_velocity: time step {} is not positive", dt));
  const double drive = implicit_valve_drive(history_velocity, dt, f);
  if (implicit_valve_stays_at_bound(c, drive)) return 0.0;
  const double resistance = mass_factor * f.mass / dt + valve_damping * f.mass - f.fluid_per_velocity;
  if (!(resistance > 0) || !std::isfinite(drive))
    throw NumericalError(fmt::format(
        "valve ODE (implicit coupling): a0 M/dt + beta M - dF/dc' = {:.4g} N s is not positive (M = {:.4g} kg m, "
        "dF/dc' = {:.4g} N s, drive {:.4g} N): the fluid would feed the leaflets' motion",
        resistance, f.mass, f.fluid_per_velocity, drive));
  const double v = drive / resistance;
  if ((c <= 0 && v < 0) || (c >= 1 && v > 0)) return 0.0;
  return v;
}

ValveIntegrals& ValveIntegrals::operator+=(const ValveIntegrals& o) {
  fluid += o.fluid;
  elastic += o.elastic;
  mass += o.mass;
  mass_scale += o.mass_scale;
  area += o.area;
  side_weight += o.side_weight;
  stress_moment += o.stress_moment;
  return *this;
}

double normal_stress(const Eigen::Matrix3d& grad_u, double p, double mu, const Eigen::Vector3d& n) {
  return -p + 2.0 * mu * n.dot(grad_u * n);
}

void accumulate_valve_integrals(const BandSample& sample, double weight, double normal_stress_value,
                                const ValveIntegralParameters& p, ValveIntegrals& sums) {
  if (!sample.in_band) return;
  const double wd = weight * smeared_delta(sample.phi, p.eps);
  if (wd == 0) return;
  const double side = sample.phi > 0 ? 1.0 : (sample.phi < 0 ? -1.0 : 0.0);
  const double rho_gamma = p.density_scaling * 2.0 * p.eps * p.blood_density;
  sums.fluid += 2.0 * side * normal_stress_value * wd;
  sums.mass += rho_gamma * sample.g.dot(sample.normal) * wd;
  sums.mass_scale += std::abs(rho_gamma) * sample.g.norm() * wd;
  sums.elastic += (sample.curvature - sample.reference_curvature - p.initial_curvature) * wd;
  sums.area += wd;
  sums.side_weight += 2.0 * side * wd;
  sums.stress_moment += normal_stress_value * wd;
}

double fluid_force(const ValveIntegrals& sums) {
  if (!(sums.area > 0)) return sums.fluid;
  return sums.fluid - sums.side_weight * sums.stress_moment / sums.area;
}

void check_valve_mass(const ValveIntegrals& sums, const std::string& valve_file) {
  if (!(sums.area > 0))
    throw InputError(fmt::format(
        "valve '{}': no quadrature point lies within eps of the valve, so its ODE integrals "
        "vanish (valve outside the mesh, or eps smaller than the mesh size near it)",
        valve_file));
  if (!(sums.mass_scale > 0))
    throw InputError(fmt::format(
        "valve '{}': the mass integral int rho_Gamma g.n delta is zero because OpenDisplacement "
        "is zero on the leaflets or the density scaling factor is 0; the valve ODE cannot be "
        "solved",
        valve_file));
  if (!(std::abs(sums.mass) > vanishing_mass_fraction * sums.mass_scale))
    throw InputError(fmt::format(
        "valve '{}': the mass integral int rho_Gamma g.n delta = {:.3g} kg m vanishes against "
        "int |rho_Gamma| |g| delta = {:.3g} kg m: OpenDisplacement is tangent to the leaflets, "
        "so it does not open them; the valve ODE cannot be solved",
        valve_file, sums.mass, sums.mass_scale));
}

double valve_forcing(const ValveIntegrals& sums, double gamma, const std::string& valve_file) {
  check_valve_mass(sums, valve_file);
  return (fluid_force(sums) - gamma * sums.elastic) / sums.mass;
}

namespace {
// int over the current surface of a field given at the vertices, linear on each triangle.
template <class VertexValue>
double surface_integral(const ValveLevelSet& ls, VertexValue value) {
  const auto& pts = ls.current_points();
  double sum = 0;
  for (const auto& t : ls.surface().triangles) {
    const double area = 0.5 * (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]).norm();
    sum += area * (value(t[0]) + value(t[1]) + value(t[2])) / 3.0;
  }
  return sum;
}
}  // namespace

double elastic_surface_integral(const ValveLevelSet& ls, double initial_curvature) {
  const auto& h = ls.vertex_curvature();
  const auto& h_hat = ls.reference_vertex_curvature();
  return surface_integral(ls, [&](int i) { return h[i] - h_hat[i] - initial_curvature; });
}

double opening_flux_surface_integral(const ValveLevelSet& ls) {
  const auto& g = ls.surface().opening_field;
  const auto& n = ls.vertex_normals();
  if (g.size() != n.size()) return 0.0;
  return surface_integral(ls, [&](int i) { return g[i].dot(n[i]); });
}

}  // namespace pulmo::fsi::valve

namespace pulmo::fsi::valve {

std::vector<ValveShapeRow> tabulate_valve_shape(const ValveSurface& surface, int n) {
  if (n < 1) throw InternalError(fmt::format("tabulate_valve_shape: {} intervals", n));
  ValveLevelSet ls(surface);
  std::vector<ValveShapeRow> rows;
  for (int i = 0; i <= n; ++i) {
    ValveShapeRow r;
    r.c = static_cast<double>(i) / n;
    ls.update(r.c);
    r.area = ls.area();
    r.curvature_change = elastic_surface_integral(ls, 0.0);
    r.opening_flux = opening_flux_surface_integral(ls);
    r.min_change = std::numeric_limits<double>::infinity();
    r.max_change = -r.min_change;
    const auto& h = ls.vertex_curvature();
    const auto& h_hat = ls.reference_vertex_curvature();
    for (size_t v = 0; v < h.size(); ++v) {
      if (surface.free_edge[v] || surface.attachment[v]) continue;  // one-sided fits there
      r.min_change = std::min(r.min_change, h[v] - h_hat[v]);
      r.max_change = std::max(r.max_change, h[v] - h_hat[v]);
    }
    rows.push_back(r);
  }
  return rows;
}

double check_elastic_sign(const std::vector<ValveShapeRow>& shape, double gamma, double initial_curvature,
                          const std::string& valve_file) {
  double min_mean = std::numeric_limits<double>::infinity();
  double h0_bound = std::numeric_limits<double>::infinity();  // E > 0 for all c needs H0 < this
  const ValveShapeRow* worst = nullptr;
  for (const auto& r : shape) {
    if (!(r.area > 0)) continue;
    const double mean = r.curvature_change / r.area - initial_curvature;
    h0_bound = std::min(h0_bound, r.curvature_change / r.area);
    if (r.c > 0 && mean < min_mean) {
      min_mean = mean;
      worst = &r;
    }
  }
  if (gamma == 0 || worst == nullptr) return min_mean;
  if (!(gamma * min_mean > 0))
    throw InputError(fmt::format(
        "valve '{}': with 'valve/elasticity' = {} N/m and 'valve/initial curvature term' = {} 1/m the elastic "
        "term gamma int (H - H_hat - H0) = {:.4g} N at c = {:.2f} does not pull the valve closed "
        "(model-notes section 4: gamma E > 0 for every c in (0, 1]); with gamma > 0 choose H0 below {:.4g} 1/m "
        "(the smallest mean of H - H_hat over c of this valve)",
        valve_file, gamma, initial_curvature, gamma * min_mean * worst->area, worst->c, h0_bound));
  return min_mean;
}

}  // namespace pulmo::fsi::valve
