// Velocity gradients on the hexahedral mesh and what follows from them.
//
// Notation: G_ij = du_i/dx_j (row-major, 9 values per point); S = (G + G^T)/2,
// W = (G - G^T)/2. Q = 1/2 (|W|_F^2 - |S|_F^2) = -1/2 tr(G G), the definition VTK's
// vtkGradientFilter uses too (no factor 2 between them; model-notes section 6).
#pragma once
#include <array>
#include <cstddef>
#include <vector>

namespace pulmo::post {

// Nodal gradients exactly as vtkGradientFilter computes them on hexahedra: the average,
// over the cells that share a point, of the trilinear element's derivative evaluated at
// that point. Geometry (one inverse Jacobian per cell corner) is factored once.
class NodalGradient {
 public:
  NodalGradient(const std::vector<double>& points, const std::vector<long long>& hexes);
  // `field`: `comps` values per point; `grad`: 3*comps per point (d field_c / dx_j at c*3+j).
  void compute(const double* field, int comps, std::vector<double>& grad) const;

 private:
  std::size_t n_points_;
  std::vector<long long> hexes_;
  std::vector<double> inverse_jacobian_;  // 9 per (cell, corner), row-major J^-1
  std::vector<double> inverse_count_;     // 1 / (cells sharing the point)
};

// Gradients at chosen (boundary) points by a quadratic least-squares fit over the point's
// two-ring of mesh neighbours: exact for quadratic fields such as Poiseuille flow, where
// the element derivative at the wall is only first-order accurate. Falls back to a linear
// fit where the neighbourhood cannot determine a quadratic.
class QuadraticFitGradient {
 public:
  QuadraticFitGradient(const std::vector<double>& points, const std::vector<long long>& hexes,
                       const std::vector<long long>& at_points);
  // grad: 9 per requested point, G_ij = du_i/dx_j of the 3-component `velocity`.
  void compute(const double* velocity, std::vector<double>& grad) const;
  size_t linear_fallbacks() const { return linear_fallbacks_; }

 private:
  std::vector<long long> at_;
  std::vector<size_t> offset_;           // into neighbours_/weights_
  std::vector<long long> neighbours_;
  std::vector<double> weights_;          // 3 per neighbour: d/dx, d/dy, d/dz weights
  size_t linear_fallbacks_ = 0;
};

// Q-criterion of one gradient G (9 values): -1/2 tr(G G) [1/s^2].
double q_criterion(const double* g);
// Q at every point from 9-per-point gradients.
std::vector<double> q_criterion_field(const std::vector<double>& grad);

}  // namespace pulmo::post
