// Trilinear (Q1) hexahedron and bilinear quadrilateral on the UNIT reference cube [0,1]^3
// (deal.II's, which lifex and the constant C_r = 30 assume; model-notes sign table): node
// a sits at the corner hex_corner(a) in VTK_HEXAHEDRON order. Pure functions, no PETSc.
#pragma once
#include <array>

#include <Eigen/Core>
#include <Eigen/LU>

#include "solver/fsi/fsi_types.hpp"

namespace pulmo::fsi::kernels {

using Mat3 = Eigen::Matrix3d;

Vec3 hex_corner(int a);  // reference coordinates of node a

// Shape functions N_a(xi) and their reference gradients dN_a/dxi.
std::array<double, nodes_per_hex> hex_shape(const Vec3& xi);
std::array<Vec3, nodes_per_hex> hex_shape_gradients(const Vec3& xi);

// 2 x 2 x 2 Gauss points on [0,1]^3 (weights sum to 1).
struct QuadraturePoint {
  Vec3 xi;
  double weight;
};
const std::array<QuadraturePoint, 8>& hex_gauss_2x2x2();
// 2 x 2 Gauss points on [0,1]^2 (xi[2] unused).
const std::array<QuadraturePoint, 4>& quad_gauss_2x2();

// The element map at one reference point.
struct HexGeometry {
  Mat3 jacobian;   // J = dx/dxi [m]
  double det_j;    // [m^3]
  Mat3 metric;     // G = J^-T J^-1 [1/m^2]
  Vec3 metric_g;   // g = J^-T (1,1,1) [1/m]
  std::array<double, nodes_per_hex> n;     // N_a
  std::array<Vec3, nodes_per_hex> grad_n;  // dN_a/dx [1/m]
  Vec3 x;                                  // physical point [m]
};
HexGeometry hex_geometry(const std::array<Vec3, nodes_per_hex>& x, const Vec3& xi);

// Bilinear quadrilateral face (nodes in cyclic order).
std::array<double, nodes_per_quad> quad_shape(double s, double t);
struct QuadGeometry {
  std::array<double, nodes_per_quad> n;
  Vec3 x;
  Vec3 normal;      // unit, along (dx/ds x dx/dt)
  double area_jac;  // |dx/ds x dx/dt| [m^2]
  Vec3 ts, tt;      // tangents dx/ds, dx/dt [m]
};
QuadGeometry quad_geometry(const std::array<Vec3, nodes_per_quad>& x, double s, double t);

}  // namespace pulmo::fsi::kernels
