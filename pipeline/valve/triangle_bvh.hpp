// Closest point on a moving triangle soup: a bounding-volume hierarchy of axis-aligned
// boxes whose topology is built once and whose boxes are refitted when the vertices move
// (the valve moves every time step; a refit is O(n), a rebuild O(n log n)).
#pragma once
#include <array>
#include <vector>

#include <Eigen/Core>

namespace pulmo::valve_geometry {

// Which part of a triangle holds the closest point.
enum class TriangleFeature : int {
  face = 0,
  edge_ab = 1,  // edge 0: vertices a, b
  edge_bc = 2,  // edge 1: vertices b, c
  edge_ca = 3,  // edge 2: vertices c, a
  vertex_a = 4,
  vertex_b = 5,
  vertex_c = 6
};

struct TrianglePoint {
  Eigen::Vector3d point{0, 0, 0};
  Eigen::Vector3d barycentric{0, 0, 0};  // weights of a, b, c
  TriangleFeature feature = TriangleFeature::face;
};

// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
TrianglePoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                        const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct BvhHit {
  int triangle = -1;  // -1: nothing within the search radius
  double distance_squared = 0;
  TrianglePoint closest;
};

class TriangleBvh {
 public:
  // Builds the tree on the given vertex positions (triangles index into points).
  void build(const std::vector<Eigen::Vector3d>& points,
             const std::vector<std::array<int, 3>>& triangles);
  // Same triangles, moved vertices: recomputes the boxes bottom-up, keeps the tree.
  void refit(const std::vector<Eigen::Vector3d>& points);

  // Closest triangle to p with squared distance < max_distance_squared (infinity: all).
  // hint_triangle (>= 0) is tested first, which tightens the search when p is near the
  // previous query point. Thread-safe (reads only).
  BvhHit closest(const Eigen::Vector3d& p, double max_distance_squared,
                 int hint_triangle = -1) const;

  // Whether some triangle lies closer to p than sqrt(distance_squared): stops at the
  // first one found (cheaper than closest). Thread-safe.
  bool any_within(const Eigen::Vector3d& p, double distance_squared) const;

  // Squared distance from p to the box of everything (0 inside).
  double box_distance_squared(const Eigen::Vector3d& p) const;

  bool empty() const { return nodes_.empty(); }
  // Box of everything: lo, hi.
  std::array<Eigen::Vector3d, 2> bounds() const;

 private:
  struct Node {
    double lo[3], hi[3];
    int first = 0;  // leaf: first slot; inner: index of the right child (left is next)
    int count = 0;  // leaf: number of triangles (> 0); inner: 0
  };
  int build_range(int begin, int end, const std::vector<Eigen::Vector3d>& centroids);
  void refit_slots();
  void test_slot(const Eigen::Vector3d& p, int slot, BvhHit& best) const;

  std::vector<Node> nodes_;
  std::vector<int> slot_triangle_;                     // tree order -> triangle index
  std::vector<int> triangle_slot_;                     // triangle index -> tree order
  std::vector<std::array<int, 3>> triangles_;          // in triangle-index order
  std::vector<std::array<Eigen::Vector3d, 3>> packed_;  // vertices per slot (cache-friendly)
};

}  // namespace pulmo::valve_geometry
