#include "postprocess/post/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::post {
namespace {
// Parametric corner (a, b, c) of VTK's hexahedron corner k and its neighbour along each
// parametric direction: the trilinear derivative at a corner is a one-sided difference.
constexpr int corner_bits[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
int corner_of(int a, int b, int c) {
  for (int k = 0; k < 8; ++k)
    if (corner_bits[k][0] == a && corner_bits[k][1] == b && corner_bits[k][2] == c) return k;
  return -1;
}
struct CornerStencil {
  int neighbour[8][3];
  double sign[8][3];
  CornerStencil() {
    for (int k = 0; k < 8; ++k)
      for (int d = 0; d < 3; ++d) {
        int bits[3] = {corner_bits[k][0], corner_bits[k][1], corner_bits[k][2]};
        sign[k][d] = bits[d] == 0 ? 1.0 : -1.0;
        bits[d] = 1 - bits[d];
        neighbour[k][d] = corner_of(bits[0], bits[1], bits[2]);
      }
  }
};
const CornerStencil& stencil() {
  static const CornerStencil s;
  return s;
}
}  // namespace

NodalGradient::NodalGradient(const std::vector<double>& points, const std::vector<long long>& hexes)
    : n_points_(points.size() / 3), hexes_(hexes) {
  const size_t n_cells = hexes.size() / 8;
  inverse_jacobian_.resize(n_cells * 8 * 9);
  std::vector<int> count(n_points_, 0);
  const auto& st = stencil();
  for (size_t c = 0; c < n_cells; ++c)
    for (int k = 0; k < 8; ++k) {
      const long long p = hexes[8 * c + k];
      ++count[p];
      Eigen::Matrix3d J;  // J_dk = dx_d / dxi_k
      for (int d = 0; d < 3; ++d) {
        const long long q = hexes[8 * c + st.neighbour[k][d]];
        for (int i = 0; i < 3; ++i) J(i, d) = st.sign[k][d] * (points[3 * q + i] - points[3 * p + i]);
      }
      const double det = J.determinant();
      if (!(std::abs(det) > 0))
        throw InputError(fmt::format("hexahedron {} of the run's mesh is degenerate at its corner {}", c, k));
      const Eigen::Matrix3d inv = J.inverse();
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) inverse_jacobian_[(c * 8 + k) * 9 + 3 * i + j] = inv(i, j);
    }
  inverse_count_.resize(n_points_);
  for (size_t p = 0; p < n_points_; ++p) inverse_count_[p] = count[p] ? 1.0 / count[p] : 0.0;
}

void NodalGradient::compute(const double* field, int comps, std::vector<double>& grad) const {
  const int w = 3 * comps;
  grad.assign(n_points_ * w, 0.0);
  const auto& st = stencil();
  const size_t n_cells = hexes_.size() / 8;
  for (size_t c = 0; c < n_cells; ++c)
    for (int k = 0; k < 8; ++k) {
      const long long p = hexes_[8 * c + k];
      const double* inv = &inverse_jacobian_[(c * 8 + k) * 9];
      double* g = &grad[p * w];
      for (int m = 0; m < comps; ++m) {
        double dxi[3];  // d field / d xi_d
        for (int d = 0; d < 3; ++d)
          dxi[d] = st.sign[k][d] * (field[hexes_[8 * c + st.neighbour[k][d]] * comps + m] - field[p * comps + m]);
        // grad = dxi * J^-1: d f/dx_j = sum_d dxi_d (J^-1)_dj
        for (int j = 0; j < 3; ++j) g[3 * m + j] += dxi[0] * inv[j] + dxi[1] * inv[3 + j] + dxi[2] * inv[6 + j];
      }
    }
  for (size_t p = 0; p < n_points_; ++p)
    for (int k = 0; k < w; ++k) grad[p * w + k] *= inverse_count_[p];
}

QuadraticFitGradient::QuadraticFitGradient(const std::vector<double>& points, const std::vector<long long>& hexes,
                                           const std::vector<long long>& at_points)
    : at_(at_points) {
  const size_t n_points = points.size() / 3, n_cells = hexes.size() / 8;
  // point -> cells
  std::vector<size_t> start(n_points + 1, 0);
  for (long long p : hexes) ++start[p + 1];
  for (size_t i = 0; i < n_points; ++i) start[i + 1] += start[i];
  std::vector<long long> cells(hexes.size());
  std::vector<size_t> fill(start.begin(), start.end() - 1);
  for (size_t c = 0; c < n_cells; ++c)
    for (int k = 0; k < 8; ++k) cells[fill[hexes[8 * c + k]]++] = static_cast<long long>(c);
  auto ring_of = [&](const std::vector<long long>& seeds) {
    std::vector<long long> out;
    for (long long s : seeds)
      for (size_t i = start[s]; i < start[s + 1]; ++i)
        for (int k = 0; k < 8; ++k) out.push_back(hexes[8 * cells[i] + k]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };
  offset_.push_back(0);
  for (long long p : at_) {
    const auto ring1 = ring_of({p});
    auto ring2 = ring_of(ring1);
    ring2.erase(std::remove(ring2.begin(), ring2.end(), p), ring2.end());
    const double* x0 = &points[3 * p];
    double h = 0;
    for (long long q : ring1)
      h = std::max(h, std::sqrt(std::pow(points[3 * q] - x0[0], 2) + std::pow(points[3 * q + 1] - x0[1], 2) +
                                std::pow(points[3 * q + 2] - x0[2], 2)));
    require_input(h > 0, fmt::format("mesh point {} has no neighbours", p));
    const int n = static_cast<int>(ring2.size());
    Eigen::MatrixXd A(n, 9);
    for (int r = 0; r < n; ++r) {
      const double dx = (points[3 * ring2[r]] - x0[0]) / h, dy = (points[3 * ring2[r] + 1] - x0[1]) / h,
                   dz = (points[3 * ring2[r] + 2] - x0[2]) / h;
      A.row(r) << dx, dy, dz, dx * dx, dy * dy, dz * dz, dx * dy, dx * dz, dy * dz;
    }
    Eigen::MatrixXd rows;  // 3 x n: the gradient's weights on (u_q - u_p)
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const auto& s = svd.singularValues();
    if (n >= 9 && s(8) > 1e-6 * s(0)) {
      rows = (svd.matrixV() * s.cwiseInverse().asDiagonal() * svd.matrixU().transpose()).topRows(3);
    } else {
      ++linear_fallbacks_;
      Eigen::MatrixXd L = A.leftCols(3);
      rows = (L.transpose() * L).inverse() * L.transpose();
    }
    for (int r = 0; r < n; ++r) {
      neighbours_.push_back(ring2[r]);
      for (int d = 0; d < 3; ++d) weights_.push_back(rows(d, r) / h);
    }
    offset_.push_back(neighbours_.size());
  }
}

void QuadraticFitGradient::compute(const double* velocity, std::vector<double>& grad) const {
  grad.assign(at_.size() * 9, 0.0);
  for (size_t a = 0; a < at_.size(); ++a) {
    const long long p = at_[a];
    double* g = &grad[9 * a];
    for (size_t r = offset_[a]; r < offset_[a + 1]; ++r) {
      const long long q = neighbours_[r];
      const double* w = &weights_[3 * r];
      for (int i = 0; i < 3; ++i) {
        const double du = velocity[3 * q + i] - velocity[3 * p + i];
        for (int j = 0; j < 3; ++j) g[3 * i + j] += w[j] * du;
      }
    }
  }
}

double q_criterion(const double* g) {
  return -0.5 * (g[0] * g[0] + g[4] * g[4] + g[8] * g[8]) - (g[1] * g[3] + g[2] * g[6] + g[5] * g[7]);
}

std::vector<double> q_criterion_field(const std::vector<double>& grad) {
  std::vector<double> q(grad.size() / 9);
  for (size_t p = 0; p < q.size(); ++p) q[p] = q_criterion(&grad[9 * p]);
  return q;
}

}  // namespace pulmo::post
