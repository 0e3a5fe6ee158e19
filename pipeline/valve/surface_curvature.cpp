#include "pipeline/valve/surface_curvature.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace pulmo::valve_geometry {
namespace {

// Fewest points (vertex included) a two-ring must hold before the three-ring is used:
// six unknowns, and a margin so that the fit is an average, not an interpolation.
constexpr int min_fit_points = 10;
// A one-ring with this many neighbours surrounds the vertex (interior of a mesh).
constexpr int min_ring_for_divergence = 5;

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace

void angle_weighted_normals(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::array<int, 3>>& triangles,
                            std::vector<Eigen::Vector3d>& vertex_normals,
                            std::vector<Eigen::Vector3d>& face_normals,
                            std::vector<double>& face_areas) {
  vertex_normals.assign(points.size(), Eigen::Vector3d::Zero());
  face_normals.resize(triangles.size());
  face_areas.resize(triangles.size());
  for (size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    const Eigen::Vector3d& a = points[tri[0]];
    const Eigen::Vector3d& b = points[tri[1]];
    const Eigen::Vector3d& c = points[tri[2]];
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double twice_area = cross.norm();
    face_areas[t] = 0.5 * twice_area;
    face_normals[t] = twice_area > 0 ? Eigen::Vector3d(cross / twice_area) : Eigen::Vector3d::Zero();
    vertex_normals[tri[0]] += angle_between(b - a, c - a) * face_normals[t];
    vertex_normals[tri[1]] += angle_between(c - b, a - b) * face_normals[t];
    vertex_normals[tri[2]] += angle_between(a - c, b - c) * face_normals[t];
  }
  for (auto& n : vertex_normals) {
    const double len = n.norm();
    if (len > 0) n /= len;
  }
}

SurfaceCurvature::SurfaceCurvature(int number_of_points,
                                   const std::vector<std::array<int, 3>>& triangles) {
  // One-ring adjacency (CSR, sorted, unique).
  std::vector<std::vector<int>> ring(number_of_points);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) {
      ring[t[k]].push_back(t[(k + 1) % 3]);
      ring[t[k]].push_back(t[(k + 2) % 3]);
    }
  one_ring_offsets_.assign(1, 0);
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    one_ring_.insert(one_ring_.end(), r.begin(), r.end());
    one_ring_offsets_.push_back(static_cast<int>(one_ring_.size()));
  }
  // Two-ring (three-ring where the two-ring is too small) by breadth-first growth.
  offsets_.assign(1, 0);
  std::vector<int> mark(number_of_points, -1);
  std::vector<int> hood, frontier, next;
  for (int i = 0; i < number_of_points; ++i) {
    hood.clear();
    frontier.assign(1, i);
    mark[i] = i;
    for (int depth = 0; depth < 3; ++depth) {
      if (depth == 2 && static_cast<int>(hood.size()) + 1 >= min_fit_points) break;
      next.clear();
      for (int v : frontier)
        for (int k = one_ring_offsets_[v]; k < one_ring_offsets_[v + 1]; ++k) {
          const int w = one_ring_[k];
          if (mark[w] == i) continue;
          mark[w] = i;
          hood.push_back(w);
          next.push_back(w);
        }
      frontier.swap(next);
    }
    neighbours_.insert(neighbours_.end(), hood.begin(), hood.end());
    offsets_.push_back(static_cast<int>(neighbours_.size()));
  }
}

namespace {

// Stage 1: the unit normal at vertex i from the quadric jet fitted to its neighbourhood.
// The linear coefficients of the fit (the slope, hence the normal) are free of the bias
// that the surface's quartic terms put into the quadratic ones on a symmetric stencil.
bool fit_normal(const std::vector<Eigen::Vector3d>& points, int i, const Eigen::Vector3d& nr,
                const int* hood, int count, Eigen::Vector3d& normal) {
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  if (nr.squaredNorm() == 0 || count + 1 < 6) return false;
  const Eigen::Vector3d t1 = nr.unitOrthogonal();
  const Eigen::Vector3d t2 = nr.cross(t1);
  double scale = 0;
  for (int k = 0; k < count; ++k) scale = std::max(scale, (points[hood[k]] - points[i]).norm());
  if (scale <= 0) return false;
  const double inv = 1.0 / scale;
  // Normal equations in coordinates scaled by the neighbourhood size (conditioning).
  Matrix6d a = Matrix6d::Zero();
  Vector6d rhs = Vector6d::Zero();
  auto add = [&](const Eigen::Vector3d& d) {
    const double u = d.dot(t1) * inv, v = d.dot(t2) * inv, w = d.dot(nr) * inv;
    Vector6d row;
    row << 1, u, v, u * u, u * v, v * v;
    a.selfadjointView<Eigen::Lower>().rankUpdate(row);
    rhs += w * row;
  };
  add(Eigen::Vector3d::Zero());
  for (int k = 0; k < count; ++k) add(points[hood[k]] - points[i]);
  const Eigen::LDLT<Matrix6d, Eigen::Lower> ldlt(a.selfadjointView<Eigen::Lower>());
  const Vector6d d = ldlt.vectorD().cwiseAbs();
  if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-10 * d.maxCoeff()) return false;
  const Vector6d c = ldlt.solve(rhs);
  normal = (nr - c[1] * t1 - c[2] * t2).normalized();  // slope is scale-free
  return true;
}

// Stage 2: H = -div_S n from a least-squares linear fit n(u, v) = n0 + B (u, v) of the
// fitted normals over the neighbourhood, div_S n = t1 . dn/du + t2 . dn/dv. Exact where
// the normal field is linear in position (sphere, cylinder: n = (x - centre) / R).
bool fit_divergence(const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& normals, int i, const int* hood, int count,
                    double& curvature) {
  const Eigen::Vector3d& n0 = normals[i];
  if (count + 1 < 3) return false;
  const Eigen::Vector3d t1 = n0.unitOrthogonal();
  const Eigen::Vector3d t2 = n0.cross(t1);
  double scale = 0;
  for (int k = 0; k < count; ++k) scale = std::max(scale, (points[hood[k]] - points[i]).norm());
  if (scale <= 0) return false;
  const double inv = 1.0 / scale;
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d rhs = Eigen::Matrix3d::Zero();  // row r: (1, u, v)_r summed against n
  auto add = [&](const Eigen::Vector3d& d, const Eigen::Vector3d& n) {
    const Eigen::Vector3d row(1, d.dot(t1) * inv, d.dot(t2) * inv);
    a += row * row.transpose();
    rhs += row * n.transpose();
  };
  add(Eigen::Vector3d::Zero(), n0);
  for (int k = 0; k < count; ++k) add(points[hood[k]] - points[i], normals[hood[k]]);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(a);
  const Eigen::Vector3d d = ldlt.vectorD().cwiseAbs();
  if (ldlt.info() != Eigen::Success || d.minCoeff() <= 1e-10 * d.maxCoeff()) return false;
  const Eigen::Matrix3d coef = ldlt.solve(rhs);  // rows: n0, dn/du * scale, dn/dv * scale
  const double div = (coef.row(1).dot(t1.transpose()) + coef.row(2).dot(t2.transpose())) * inv;
  curvature = -div;
  return std::isfinite(curvature);
}

}  // namespace

void SurfaceCurvature::compute(const std::vector<Eigen::Vector3d>& points,
                               const std::vector<Eigen::Vector3d>& orientation,
                               std::vector<double>& curvature,
                               std::vector<Eigen::Vector3d>& normals) const {
  const int n = static_cast<int>(points.size());
  curvature.assign(n, 0.0);
  normals = orientation;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d fitted;
    if (fit_normal(points, i, orientation[i], neighbours_.data() + offsets_[i],
                   offsets_[i + 1] - offsets_[i], fitted))
      normals[i] = fitted;
  }
  std::vector<char> fitted(n, 0);
  for (int i = 0; i < n; ++i) {
    if (orientation[i].squaredNorm() == 0) continue;
    // The one-ring where it surrounds the vertex (smaller stencil, smaller bias), else the
    // fitting neighbourhood.
    const int ring = one_ring_offsets_[i + 1] - one_ring_offsets_[i];
    const bool use_ring = ring >= min_ring_for_divergence;
    fitted[i] = use_ring ? fit_divergence(points, normals, i, one_ring_.data() + one_ring_offsets_[i],
                                          ring, curvature[i])
                         : fit_divergence(points, normals, i, neighbours_.data() + offsets_[i],
                                          offsets_[i + 1] - offsets_[i], curvature[i]);
  }
  // Singular fits (degenerate neighbourhoods): the mean of the fitted one-ring neighbours.
  for (int i = 0; i < n; ++i) {
    if (fitted[i]) continue;
    double sum = 0;
    int count = 0;
    for (int k = one_ring_offsets_[i]; k < one_ring_offsets_[i + 1]; ++k)
      if (fitted[one_ring_[k]]) {
        sum += curvature[one_ring_[k]];
        ++count;
      }
    if (count > 0) curvature[i] = sum / count;
  }
}

}  // namespace pulmo::valve_geometry
