#include "solver/fsi/kernels/vms_element.hpp"

#include <cmath>

namespace pulmo::fsi::kernels {

double tau_m(const FluidCoefficients& k, const Vec3& w, const Mat3& metric, double sigma) {
  const double rho = k.density, mu = k.viscosity;
  const double g_contract = (metric.array() * metric.array()).sum();  // G:G
  const double s = rho * rho / (k.dt * k.dt) + rho * rho * w.dot(metric * w) +
                   k.c_r * mu * mu * g_contract + sigma * sigma;
  return 1.0 / std::sqrt(s);
}

void assemble_vms_element(const std::array<Vec3, nodes_per_hex>& x,
                          const std::array<Vec3, nodes_per_hex>& u_prev,
                          const FluidCoefficients& k, const ResistiveData* valve, ElementSystem& out) {
  out.matrix.fill(0.0);
  out.rhs.fill(0.0);
  const double rho = k.density, mu = k.viscosity, rdt = rho / k.dt;
  const auto& quad = hex_gauss_2x2x2();
  constexpr int nd = element_dofs;
  for (int q = 0; q < 8; ++q) {
    const HexGeometry geo = hex_geometry(x, quad[q].xi);
    const double dv = geo.det_j * quad[q].weight;
    Vec3 w = Vec3::Zero();
    for (int b = 0; b < 8; ++b) w += geo.n[b] * u_prev[b];
    const double sigma = valve && valve->active ? valve->sigma[q] : 0.0;
    const Vec3 sigma_ug = valve && valve->active ? valve->sigma_u_gamma[q] : Vec3::Zero();
    double tm = 0, tc = 0;
    if (k.supg_pspg) {
      tm = tau_m(k, w, geo.metric, k.resistive_tau ? sigma : 0.0);
      tc = 1.0 / (tm * geo.metric_g.squaredNorm());
    }
    // Per node: convective derivative rho w.grad N, and the operator L_b of r_M on N_b.
    std::array<double, 8> conv, op;
    for (int a = 0; a < 8; ++a) {
      conv[a] = rho * w.dot(geo.grad_n[a]);
      op[a] = rdt * geo.n[a] + conv[a] + sigma * geo.n[a];
    }
    // r_M's known part (moved to the right-hand side): rho/dt u^{n-1} + sigma u_Gamma.
    const Vec3 known = rdt * w + sigma_ug;
    for (int a = 0; a < 8; ++a) {
      const double na = geo.n[a];
      const Vec3& ga = geo.grad_n[a];
      const double supg_a = tm * conv[a];  // tau_M rho w.grad N_a
      for (int i = 0; i < 3; ++i) out.rhs[4 * a + i] += dv * (na + supg_a) * known[i];
      out.rhs[4 * a + 3] += dv * tm * ga.dot(known);
      for (int b = 0; b < 8; ++b) {
        const double nb = geo.n[b];
        const Vec3& gb = geo.grad_n[b];
        double* row = &out.matrix[(4 * a) * nd + 4 * b];
        // Momentum, velocity columns: mass + convection + resistance + viscosity + SUPG.
        const double diag = na * op[b] + mu * ga.dot(gb) + supg_a * op[b];
        for (int i = 0; i < 3; ++i) {
          double* r = row + i * nd;
          r[i] += dv * diag;
          for (int j = 0; j < 3; ++j) {
            double v = tc * ga[i] * gb[j];
            if (k.symmetric_viscous) v += mu * ga[j] * gb[i];
            r[j] += dv * v;
          }
          // Momentum, pressure column: -(p, div v) + SUPG tau_M (grad p, rho w.grad v).
          r[3] += dv * (-nb * ga[i] + supg_a * gb[i]);
        }
        // Continuity: +(div u, q) + PSPG tau_M (r_M, grad q).
        double* rc = row + 3 * nd;
        for (int j = 0; j < 3; ++j) rc[j] += dv * (na * gb[j] + tm * ga[j] * op[b]);
        rc[3] += dv * tm * ga.dot(gb);
      }
    }
  }
}

void assemble_neumann_face(const std::array<Vec3, nodes_per_quad>& x,
                           const std::array<Vec3, nodes_per_quad>& u_prev, double pressure,
                           double backflow_beta, double density, FaceSystem& out) {
  out.matrix.fill(0.0);
  out.rhs.fill(0.0);
  constexpr int nd = face_dofs;
  for (const auto& qp : quad_gauss_2x2()) {
    const QuadGeometry geo = quad_geometry(x, qp.xi[0], qp.xi[1]);
    const double da = geo.area_jac * qp.weight;
    Vec3 w = Vec3::Zero();
    for (int b = 0; b < 4; ++b) w += geo.n[b] * u_prev[b];
    const double wn = w.dot(geo.normal);
    const double backflow = backflow_beta * density * (wn < 0 ? -wn : 0.0);
    for (int a = 0; a < 4; ++a) {
      for (int i = 0; i < 3; ++i) out.rhs[4 * a + i] += -da * pressure * geo.normal[i] * geo.n[a];
      if (backflow == 0) continue;
      for (int b = 0; b < 4; ++b)
        for (int i = 0; i < 3; ++i) out.matrix[(4 * a + i) * nd + 4 * b + i] += da * backflow * geo.n[a] * geo.n[b];
    }
  }
}

std::array<double, 64> hex_mass_matrix(const std::array<Vec3, nodes_per_hex>& x) {
  std::array<double, 64> m{};
  for (const auto& qp : hex_gauss_2x2x2()) {
    const auto geo = hex_geometry(x, qp.xi);
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b) m[8 * a + b] += geo.det_j * qp.weight * geo.n[a] * geo.n[b];
  }
  return m;
}

}  // namespace pulmo::fsi::kernels
