#include "pipeline/valve/triangle_bvh.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

#include "pipeline/errors.hpp"

namespace pulmo::valve_geometry {
namespace {

constexpr int leaf_size = 4;
constexpr int max_stack = 128;

// Squared distance from p to the box [lo, hi] (0 inside).
inline double point_box_distance_squared(const Eigen::Vector3d& p, const double* lo, const double* hi) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double below = lo[k] - p[k];
    const double above = p[k] - hi[k];
    const double d = below > 0 ? below : (above > 0 ? above : 0.0);
    d2 += d * d;
  }
  return d2;
}

TrianglePoint at(const Eigen::Vector3d& point, double u, double v, double w, TriangleFeature f) {
  TrianglePoint r;
  r.point = point;
  r.barycentric = Eigen::Vector3d(u, v, w);
  r.feature = f;
  return r;
}

}  // namespace

TrianglePoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                        const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return at(a, 1, 0, 0, TriangleFeature::vertex_a);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return at(b, 0, 1, 0, TriangleFeature::vertex_b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return at(a + v * ab, 1 - v, v, 0, TriangleFeature::edge_ab);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return at(c, 0, 0, 1, TriangleFeature::vertex_c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return at(a + w * ac, 1 - w, 0, w, TriangleFeature::edge_ca);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(b + w * (c - b), 0, 1 - w, w, TriangleFeature::edge_bc);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return at(a + ab * v + ac * w, 1 - v - w, v, w, TriangleFeature::face);
}

void TriangleBvh::build(const std::vector<Eigen::Vector3d>& points,
                        const std::vector<std::array<int, 3>>& triangles) {
  require_internal(!triangles.empty(), "TriangleBvh::build: no triangles");
  triangles_ = triangles;
  const int n = static_cast<int>(triangles.size());
  std::vector<Eigen::Vector3d> centroids(n);
  for (int t = 0; t < n; ++t)
    centroids[t] = (points[triangles[t][0]] + points[triangles[t][1]] + points[triangles[t][2]]) / 3.0;
  slot_triangle_.resize(n);
  std::iota(slot_triangle_.begin(), slot_triangle_.end(), 0);
  nodes_.clear();
  nodes_.reserve(2 * (n / leaf_size + 1));
  build_range(0, n, centroids);
  triangle_slot_.assign(n, -1);
  for (int s = 0; s < n; ++s) triangle_slot_[slot_triangle_[s]] = s;
  packed_.resize(n);
  refit(points);
}

// Median split of the centroids on the longest axis of their box; nodes in preorder, so a
// node's children always come after it (refit walks the array backwards).
int TriangleBvh::build_range(int begin, int end, const std::vector<Eigen::Vector3d>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  if (end - begin <= leaf_size) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return index;
  }
  Eigen::Vector3d lo = centroids[slot_triangle_[begin]], hi = lo;
  for (int s = begin + 1; s < end; ++s) {
    lo = lo.cwiseMin(centroids[slot_triangle_[s]]);
    hi = hi.cwiseMax(centroids[slot_triangle_[s]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(slot_triangle_.begin() + begin, slot_triangle_.begin() + mid,
                   slot_triangle_.begin() + end, [&](int a, int b) {
                     return centroids[a][axis] < centroids[b][axis];
                   });
  build_range(begin, mid, centroids);
  const int right = build_range(mid, end, centroids);
  nodes_[index].first = right;
  nodes_[index].count = 0;
  return index;
}

void TriangleBvh::refit(const std::vector<Eigen::Vector3d>& points) {
  const int n = static_cast<int>(slot_triangle_.size());
  for (int s = 0; s < n; ++s) {
    const auto& t = triangles_[slot_triangle_[s]];
    packed_[s] = {points[t[0]], points[t[1]], points[t[2]]};
  }
  refit_slots();
}

void TriangleBvh::refit_slots() {
  for (int i = static_cast<int>(nodes_.size()) - 1; i >= 0; --i) {
    Node& node = nodes_[i];
    if (node.count > 0) {
      Eigen::Vector3d lo = packed_[node.first][0], hi = lo;
      for (int s = node.first; s < node.first + node.count; ++s)
        for (const auto& v : packed_[s]) {
          lo = lo.cwiseMin(v);
          hi = hi.cwiseMax(v);
        }
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = lo[k];
        node.hi[k] = hi[k];
      }
    } else {
      const Node& l = nodes_[i + 1];
      const Node& r = nodes_[node.first];
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = std::min(l.lo[k], r.lo[k]);
        node.hi[k] = std::max(l.hi[k], r.hi[k]);
      }
    }
  }
}

std::array<Eigen::Vector3d, 2> TriangleBvh::bounds() const {
  require_internal(!nodes_.empty(), "TriangleBvh::bounds before build");
  const Node& r = nodes_[0];
  return {Eigen::Vector3d(r.lo[0], r.lo[1], r.lo[2]), Eigen::Vector3d(r.hi[0], r.hi[1], r.hi[2])};
}

double TriangleBvh::box_distance_squared(const Eigen::Vector3d& p) const {
  if (nodes_.empty()) return std::numeric_limits<double>::infinity();
  return point_box_distance_squared(p, nodes_[0].lo, nodes_[0].hi);
}

inline void TriangleBvh::test_slot(const Eigen::Vector3d& p, int slot, BvhHit& best) const {
  const auto& v = packed_[slot];
  const TrianglePoint cp = closest_point_on_triangle(p, v[0], v[1], v[2]);
  const double d2 = (cp.point - p).squaredNorm();
  if (d2 < best.distance_squared) {
    best.distance_squared = d2;
    best.triangle = slot_triangle_[slot];
    best.closest = cp;
  }
}

BvhHit TriangleBvh::closest(const Eigen::Vector3d& p, double max_distance_squared,
                            int hint_triangle) const {
  BvhHit best;
  best.distance_squared = max_distance_squared;
  if (nodes_.empty()) return best;
  const int hint_slot =
      hint_triangle >= 0 && hint_triangle < static_cast<int>(triangle_slot_.size())
          ? triangle_slot_[hint_triangle]
          : -1;
  if (hint_slot >= 0) test_slot(p, hint_slot, best);

  // Depth-first, nearer child first; each entry carries its box distance so that a node
  // whose box has fallen outside the shrinking search radius is dropped unvisited.
  struct Entry {
    int node;
    double distance_squared;
  };
  Entry stack[max_stack];
  int top = 0;
  const double root = point_box_distance_squared(p, nodes_[0].lo, nodes_[0].hi);
  if (root < best.distance_squared) stack[top++] = {0, root};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.distance_squared >= best.distance_squared) continue;
    const Node& node = nodes_[e.node];
    if (node.count > 0) {
      for (int s = node.first; s < node.first + node.count; ++s)
        if (s != hint_slot) test_slot(p, s, best);
      continue;
    }
    const int l = e.node + 1, r = node.first;
    const double dl = point_box_distance_squared(p, nodes_[l].lo, nodes_[l].hi);
    const double dr = point_box_distance_squared(p, nodes_[r].lo, nodes_[r].hi);
    if (top + 2 > max_stack) throw InternalError("TriangleBvh: stack overflow (degenerate tree)");
    // Nearer child on top of the stack: it is searched first and tightens the bound.
    if (dl <= dr) {
      if (dr < best.distance_squared) stack[top++] = {r, dr};
      if (dl < best.distance_squared) stack[top++] = {l, dl};
    } else {
      if (dl < best.distance_squared) stack[top++] = {l, dl};
      if (dr < best.distance_squared) stack[top++] = {r, dr};
    }
  }
  return best;
}

bool TriangleBvh::any_within(const Eigen::Vector3d& p, double distance_squared) const {
  if (nodes_.empty()) return false;
  int stack[max_stack];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (point_box_distance_squared(p, node.lo, node.hi) >= distance_squared) continue;
    if (node.count > 0) {
      for (int s = node.first; s < node.first + node.count; ++s) {
        const auto& v = packed_[s];
        if ((closest_point_on_triangle(p, v[0], v[1], v[2]).point - p).squaredNorm() < distance_squared)
          return true;
      }
      continue;
    }
    if (top + 2 > max_stack) throw InternalError("TriangleBvh: stack overflow (degenerate tree)");
    stack[top++] = node.first;
    stack[top++] = static_cast<int>(&node - nodes_.data()) + 1;
  }
  return false;
}

}  // namespace pulmo::valve_geometry
