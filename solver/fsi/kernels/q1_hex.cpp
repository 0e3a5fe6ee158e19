#include "solver/fsi/kernels/q1_hex.hpp"

#include <cmath>

namespace pulmo::fsi::kernels {
namespace {
// VTK_HEXAHEDRON: bottom face 0-1-2-3 counter-clockwise, top face 4-5-6-7 above it.
constexpr int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                              {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
inline double lin(int c, double s) { return c ? s : 1.0 - s; }
inline double dlin(int c) { return c ? 1.0 : -1.0; }
}  // namespace

Vec3 hex_corner(int a) { return Vec3(corner[a][0], corner[a][1], corner[a][2]); }

std::array<double, nodes_per_hex> hex_shape(const Vec3& xi) {
  std::array<double, nodes_per_hex> n;
  for (int a = 0; a < 8; ++a)
    n[a] = lin(corner[a][0], xi[0]) * lin(corner[a][1], xi[1]) * lin(corner[a][2], xi[2]);
  return n;
}

std::array<Vec3, nodes_per_hex> hex_shape_gradients(const Vec3& xi) {
  std::array<Vec3, nodes_per_hex> g;
  for (int a = 0; a < 8; ++a) {
    const auto& c = corner[a];
    const double l0 = lin(c[0], xi[0]), l1 = lin(c[1], xi[1]), l2 = lin(c[2], xi[2]);
    g[a] = Vec3(dlin(c[0]) * l1 * l2, l0 * dlin(c[1]) * l2, l0 * l1 * dlin(c[2]));
  }
  return g;
}

const std::array<QuadraturePoint, 8>& hex_gauss_2x2x2() {
  static const std::array<QuadraturePoint, 8> q = [] {
    const double a = 0.5 - 0.5 / std::sqrt(3.0), b = 0.5 + 0.5 / std::sqrt(3.0);
    std::array<QuadraturePoint, 8> r;
    int k = 0;
    for (double z : {a, b})
      for (double y : {a, b})
        for (double x : {a, b}) r[k++] = {Vec3(x, y, z), 0.125};
    return r;
  }();
  return q;
}

const std::array<QuadraturePoint, 4>& quad_gauss_2x2() {
  static const std::array<QuadraturePoint, 4> q = [] {
    const double a = 0.5 - 0.5 / std::sqrt(3.0), b = 0.5 + 0.5 / std::sqrt(3.0);
    std::array<QuadraturePoint, 4> r;
    int k = 0;
    for (double y : {a, b})
      for (double x : {a, b}) r[k++] = {Vec3(x, y, 0), 0.25};
    return r;
  }();
  return q;
}

HexGeometry hex_geometry(const std::array<Vec3, nodes_per_hex>& x, const Vec3& xi) {
  HexGeometry g;
  g.n = hex_shape(xi);
  const auto dn = hex_shape_gradients(xi);
  g.jacobian.setZero();
  g.x.setZero();
  for (int a = 0; a < 8; ++a) {
    g.jacobian += x[a] * dn[a].transpose();
    g.x += g.n[a] * x[a];
  }
  g.det_j = g.jacobian.determinant();
  const Mat3 jinv = g.jacobian.inverse();  // dxi/dx
  g.metric = jinv.transpose() * jinv;
  g.metric_g = jinv.transpose() * Vec3::Ones();
  for (int a = 0; a < 8; ++a) g.grad_n[a] = jinv.transpose() * dn[a];
  return g;
}

std::array<double, nodes_per_quad> quad_shape(double s, double t) {
  return {(1 - s) * (1 - t), s * (1 - t), s * t, (1 - s) * t};
}

QuadGeometry quad_geometry(const std::array<Vec3, nodes_per_quad>& x, double s, double t) {
  QuadGeometry g;
  g.n = quad_shape(s, t);
  g.ts = (x[1] - x[0]) * (1 - t) + (x[2] - x[3]) * t;
  g.tt = (x[3] - x[0]) * (1 - s) + (x[2] - x[1]) * s;
  g.x = g.n[0] * x[0] + g.n[1] * x[1] + g.n[2] * x[2] + g.n[3] * x[3];
  const Vec3 c = g.ts.cross(g.tt);
  g.area_jac = c.norm();
  g.normal = c / g.area_jac;
  return g;
}

}  // namespace pulmo::fsi::kernels
