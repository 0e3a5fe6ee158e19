#include "solver/fsi/kernels/vms_element.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace pulmo::fsi::kernels {
namespace {
using Row8 = Eigen::Matrix<double, 1, 8>;
using Mat38 = Eigen::Matrix<double, 3, 8>;

// The reference cube's shape functions and gradients at the 8 Gauss points: the same
// for every cell, computed once.
struct ReferenceHex {
  std::array<Row8, 8> n;
  std::array<Mat38, 8> dn;
};
const ReferenceHex& reference_hex() {
  static const ReferenceHex r = [] {
    ReferenceHex h;
    const auto& quad = hex_gauss_2x2x2();
    for (int q = 0; q < 8; ++q) {
      const auto n = hex_shape(quad[q].xi);
      const auto dn = hex_shape_gradients(quad[q].xi);
      for (int a = 0; a < 8; ++a) {
        h.n[q][a] = n[a];
        h.dn[q].col(a) = dn[a];
      }
    }
    return h;
  }();
  return r;
}

using M8 = Eigen::Matrix<double, 8, 8>;
using M8x24 = Eigen::Matrix<double, 8, 24>;
using V8 = Eigen::Matrix<double, 8, 1>;
}  // namespace

double tau_m(const FluidCoefficients& k, const Vec3& w, const Mat3& metric, double sigma) {
  const double rho = k.density, mu = k.viscosity;
  const double g_contract = (metric.array() * metric.array()).sum();  // G:G
  const double dt = k.tau_dt > 0 ? k.tau_dt : k.tau_dt_max > 0 ? std::min(k.dt, k.tau_dt_max) : k.dt;
  const double s = rho * rho / (dt * dt) + rho * rho * w.dot(metric * w) +
                   k.c_r * mu * mu * g_contract + sigma * sigma;
  return 1.0 / std::sqrt(s);
}

void assemble_vms_element_reference(const std::array<Vec3, nodes_per_hex>& x,
                                    const std::array<Vec3, nodes_per_hex>& u_prev, const FluidCoefficients& k,
                                    const ResistiveData* valve, ElementSystem& out,
                                    const std::array<Vec3, nodes_per_hex>* history) {
  out.matrix.fill(0.0);
  out.rhs.fill(0.0);
  const double rho = k.density, mu = k.viscosity, rdt = rho / k.dt, rdt_mass = rdt * k.mass_factor;
  const auto& quad = hex_gauss_2x2x2();
  constexpr int nd = element_dofs;
  for (int q = 0; q < 8; ++q) {
    const HexGeometry geo = hex_geometry(x, quad[q].xi);
    const double dv = geo.det_j * quad[q].weight;
    Vec3 w = Vec3::Zero(), h = Vec3::Zero();
    for (int b = 0; b < 8; ++b) w += geo.n[b] * u_prev[b];
    for (int b = 0; b < 8; ++b) h += geo.n[b] * (history ? (*history)[b] : u_prev[b]);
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
      op[a] = rdt_mass * geo.n[a] + conv[a] + sigma * geo.n[a];
    }
    // r_M's known part (moved to the right-hand side): rho/dt h + sigma u_Gamma.
    const Vec3 known = rdt * h + sigma_ug;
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

CellGeometry cell_geometry(const std::array<Vec3, nodes_per_hex>& x) {
  const auto& ref = reference_hex();
  const auto& quad = hex_gauss_2x2x2();
  Mat38 xs;
  for (int a = 0; a < 8; ++a) xs.col(a) = x[a];
  CellGeometry c;
  Eigen::Map<M8x24> grad(c.grad.data());
  for (int q = 0; q < 8; ++q) {
    const Mat3 jac = xs * ref.dn[q].transpose();
    c.dv[q] = jac.determinant() * quad[q].weight;
    const Mat3 jinv_t = jac.inverse().transpose();
    const Mat38 g = jinv_t * ref.dn[q];  // dN_a/dx_i in column a
    for (int i = 0; i < 3; ++i) grad.block<1, 8>(q, 8 * i) = g.row(i);
    c.metric[q] = jinv_t * jinv_t.transpose();
    c.g_g[q] = (jinv_t * Vec3::Ones()).squaredNorm();
  }
  return c;
}

void assemble_vms_element(const std::array<Vec3, nodes_per_hex>& x,
                          const std::array<Vec3, nodes_per_hex>& u_prev,
                          const FluidCoefficients& k, const ResistiveData* valve, ElementSystem& out,
                          const std::array<Vec3, nodes_per_hex>* history) {
  assemble_vms_element(cell_geometry(x), u_prev, k, valve, out, history);
}

void assemble_vms_element(const CellGeometry& geometry, const std::array<Vec3, nodes_per_hex>& u_prev,
                          const FluidCoefficients& k, const ResistiveData* valve, ElementSystem& out,
                          const std::array<Vec3, nodes_per_hex>* history) {
  // The same terms as assemble_vms_element_reference (see there for each one's origin),
  // written as sums over the Gauss points q of products of per-point 8-vectors: with the
  // point values stacked as rows of 8 x 8 (point x node) matrices, each kind of term of the
  // element matrix is one small matrix product X^T diag(weight) Y (vectorised by Eigen),
  // scattered once into the 32 x 32 matrix.
  const double rho = k.density, mu = k.viscosity, rdt = rho / k.dt, rdt_mass = rdt * k.mass_factor;
  const auto& ref = reference_hex();
  Mat38 us, hs;
  for (int a = 0; a < 8; ++a) {
    us.col(a) = u_prev[a];
    hs.col(a) = history ? (*history)[a] : u_prev[a];
  }
  const bool active = valve && valve->active;
  const M8x24 grad = Eigen::Map<const M8x24>(geometry.grad.data());  // row q: dN/dx, dN/dy, dN/dz at q
  const V8 dv = Eigen::Map<const V8>(geometry.dv.data());
  M8 shape, op, test, conv;  // row q: N, operator of r_M on N, N + tau_M conv, rho w.grad N
  V8 dv_tc, dv_tm;
  Eigen::Matrix<double, 8, 3> known;  // row q: rho/dt h + sigma u_Gamma
  for (int q = 0; q < 8; ++q) {
    const Row8& n = ref.n[q];
    const Vec3 w = us * n.transpose();
    const double sigma = active ? valve->sigma[q] : 0.0;
    double tm = 0, tc = 0;
    if (k.supg_pspg) {
      tm = tau_m(k, w, geometry.metric[q], k.resistive_tau ? sigma : 0.0);
      tc = 1.0 / (tm * geometry.g_g[q]);
    }
    shape.row(q) = n;
    // rho w.grad N_a = rho sum_i w_i dN_a/dx_i
    conv.row(q) = rho * (w[0] * grad.block<1, 8>(q, 0) + w[1] * grad.block<1, 8>(q, 8) + w[2] * grad.block<1, 8>(q, 16));
    op.row(q) = (rdt_mass + sigma) * n + conv.row(q);
    test.row(q) = n + tm * conv.row(q);
    const Vec3 h = history ? Vec3(hs * n.transpose()) : w;
    known.row(q) = (rdt * h + (active ? valve->sigma_u_gamma[q] : Vec3::Zero())).transpose();
    dv_tc[q] = dv[q] * tc;
    dv_tm[q] = dv[q] * tm;
  }
  // lazyProduct: Eigen's coefficient-based product, unrolled and vectorised for these fixed
  // sizes; the plain operator* sends products this large (rows + columns + depth > 20) to
  // its general GEMM, whose packing cost more than the arithmetic (perf, thesis pipe).
  const Eigen::Matrix<double, 24, 8> grad_dv = (dv.asDiagonal() * grad).transpose();
  const Eigen::Matrix<double, 24, 8> grad_tm = (dv_tm.asDiagonal() * grad).transpose();
  const Eigen::Matrix<double, 24, 8> grad_tc = (dv_tc.asDiagonal() * grad).transpose();
  const Eigen::Matrix<double, 24, 24> gg = grad_dv.lazyProduct(grad);    // G_i(a) G_j(b)
  const Eigen::Matrix<double, 24, 24> tgg = grad_tc.lazyProduct(grad);   // tau_C weight
  const Eigen::Matrix<double, 24, 8> g_n = grad_dv.lazyProduct(shape);   // G_i(a) N(b)
  const Eigen::Matrix<double, 24, 8> g_op = grad_tm.lazyProduct(op);     // tau_M G_i(a) op(b)
  const M8 conv_tm = (dv_tm.asDiagonal() * conv).transpose();
  const Eigen::Matrix<double, 8, 24> conv_g = conv_tm.lazyProduct(grad);  // tau_M conv(a) G_i(b)
  M8 pp = M8::Zero();
  for (int i = 0; i < 3; ++i) pp.noalias() += grad_tm.block<8, 8>(8 * i, 0).lazyProduct(grad.block<8, 8>(0, 8 * i));
  const M8 test_dv = (dv.asDiagonal() * test).transpose();
  const M8 diagonal = test_dv.lazyProduct(op) +
                      mu * (gg.block<8, 8>(0, 0) + gg.block<8, 8>(8, 8) + gg.block<8, 8>(16, 16));
  const Eigen::Matrix<double, 8, 3> rhs_u = test.transpose() * (dv.asDiagonal() * known);
  const V8 rhs_p = grad_tm.block<8, 8>(0, 0) * known.col(0) + grad_tm.block<8, 8>(8, 0) * known.col(1) +
                   grad_tm.block<8, 8>(16, 0) * known.col(2);
  constexpr int nd = element_dofs;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) {
      double* row = &out.matrix[(4 * a) * nd + 4 * b];
      for (int i = 0; i < 3; ++i) {
        double* r = row + i * nd;
        for (int j = 0; j < 3; ++j) {
          double v = tgg(8 * i + a, 8 * j + b);
          if (k.symmetric_viscous) v += mu * gg(8 * j + a, 8 * i + b);
          r[j] = v + (i == j ? diagonal(a, b) : 0.0);
        }
        r[3] = conv_g(a, 8 * i + b) - g_n(8 * i + a, b);
      }
      double* rc = row + 3 * nd;
      for (int j = 0; j < 3; ++j) rc[j] = g_n(8 * j + b, a) + g_op(8 * j + a, b);
      rc[3] = pp(a, b);
    }
  for (int a = 0; a < 8; ++a) {
    for (int i = 0; i < 3; ++i) out.rhs[4 * a + i] = rhs_u(a, i);
    out.rhs[4 * a + 3] = rhs_p[a];
  }
}

std::array<double, element_dofs> valve_velocity_rhs(const std::array<Vec3, nodes_per_hex>& x,
                                                    const std::array<Vec3, nodes_per_hex>& u_prev,
                                                    const FluidCoefficients& k, const ResistiveData& valve) {
  std::array<double, element_dofs> rhs{};
  const auto& quad = hex_gauss_2x2x2();
  for (int q = 0; q < 8; ++q) {
    const Vec3& known = valve.sigma_u_gamma[q];
    if (known.squaredNorm() == 0) continue;
    const HexGeometry geo = hex_geometry(x, quad[q].xi);
    const double dv = geo.det_j * quad[q].weight;
    Vec3 w = Vec3::Zero();
    for (int b = 0; b < 8; ++b) w += geo.n[b] * u_prev[b];
    const double tm = k.supg_pspg ? tau_m(k, w, geo.metric, k.resistive_tau ? valve.sigma[q] : 0.0) : 0.0;
    for (int a = 0; a < 8; ++a) {
      const double test = geo.n[a] + tm * k.density * w.dot(geo.grad_n[a]);  // N_a + tau_M rho w.grad N_a
      for (int i = 0; i < 3; ++i) rhs[4 * a + i] += dv * test * known[i];
      rhs[4 * a + 3] += dv * tm * geo.grad_n[a].dot(known);
    }
  }
  return rhs;
}

void assemble_neumann_face(const std::array<Vec3, nodes_per_quad>& x,
                           const std::array<Vec3, nodes_per_quad>& u_prev, double pressure,
                           const FaceTreatment& treatment, double density, FaceSystem& out) {
  out.matrix.fill(0.0);
  out.rhs.fill(0.0);
  constexpr int nd = face_dofs;
  for (const auto& qp : quad_gauss_2x2()) {
    const QuadGeometry geo = quad_geometry(x, qp.xi[0], qp.xi[1]);
    const double da = geo.area_jac * qp.weight;
    Vec3 w = Vec3::Zero();
    for (int b = 0; b < 4; ++b) w += geo.n[b] * u_prev[b];
    const double wn = w.dot(geo.normal);
    const double backflow = treatment.backflow_beta * density * (wn < 0 ? -wn : 0.0);
    for (int a = 0; a < 4; ++a) {
      for (int i = 0; i < 3; ++i) out.rhs[4 * a + i] += -da * pressure * geo.normal[i] * geo.n[a];
      for (int b = 0; b < 4; ++b) {
        const double nab = da * geo.n[a] * geo.n[b];
        for (int i = 0; i < 3; ++i) {
          if (backflow != 0) {
            if (!treatment.tangential_only) {
              out.matrix[(4 * a + i) * nd + 4 * b + i] += da * backflow * geo.n[a] * geo.n[b];
            } else {
              for (int j = 0; j < 3; ++j)
                out.matrix[(4 * a + i) * nd + 4 * b + j] +=
                    nab * backflow * ((i == j ? 1.0 : 0.0) - geo.normal[i] * geo.normal[j]);
            }
          }
          // Total pressure: -(p - rho w.u / 2) n.v on the rhs side, i.e. -rho/2 (w.u)(n.v) here.
          if (treatment.total_pressure)
            for (int j = 0; j < 3; ++j) out.matrix[(4 * a + i) * nd + 4 * b + j] += -0.5 * density * nab * geo.normal[i] * w[j];
        }
      }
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

PressureElement pressure_element(const std::array<Vec3, nodes_per_hex>& x, const std::array<Vec3, nodes_per_hex>& w,
                                 const ResistiveData* valve, double mass_coefficient) {
  PressureElement e{};
  const auto& quad = hex_gauss_2x2x2();
  for (int q = 0; q < 8; ++q) {
    const HexGeometry geo = hex_geometry(x, quad[q].xi);
    const double dv = geo.det_j * quad[q].weight;
    Vec3 wq = Vec3::Zero();
    for (int b = 0; b < 8; ++b) wq += geo.n[b] * w[b];
    const double sigma = valve && valve->active ? valve->sigma[q] : 0.0;
    const double kappa = sigma > 0 ? mass_coefficient / (mass_coefficient + sigma) : 1.0;
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b) {
        const double gg = dv * geo.grad_n[a].dot(geo.grad_n[b]);
        e.laplacian[8 * a + b] += gg;
        e.weighted_laplacian[8 * a + b] += kappa * gg;
        e.mass[8 * a + b] += dv * geo.n[a] * geo.n[b];
        e.convection[8 * a + b] += 0.5 * dv * (geo.n[a] * wq.dot(geo.grad_n[b]) - geo.n[b] * wq.dot(geo.grad_n[a]));
      }
  }
  return e;
}

}  // namespace pulmo::fsi::kernels
