// The artery's curve skeleton by CGAL 5.5's mean curvature flow skeletonization
// (Tagliasacchi et al. 2012; CGAL::Mean_curvature_flow_skeletonization on a
// CGAL::Surface_mesh), on a copy of the closed surface decimated to a few thousand
// triangles first (Lindstrom-Turk edge collapse), and the skeleton's path between two points.
#pragma once
#include <vector>

#include <Eigen/Dense>

class vtkPolyData;

namespace pulmo::landmarks {

using Vec3 = Eigen::Vector3d;

struct Skeleton {
  std::vector<Vec3> nodes;                 // same unit as the surface
  std::vector<std::vector<int>> adjacent;  // undirected edges
  long input_triangles = 0, triangles_used = 0;
  double decimation_s = 0, skeleton_s = 0;
};

// `closed`: a closed, manifold, consistently oriented triangle surface. Decimated to at most
// `max_triangles` (0: never) before the flow. InputError naming `file` when CGAL cannot make
// a closed manifold mesh of it.
Skeleton mcf_skeleton(vtkPolyData* closed, long max_triangles, const std::string& file);

// The skeleton node nearest to `p`.
int nearest_node(const Skeleton& skeleton, const Vec3& p);
// Shortest path (Dijkstra, edge lengths) from node `from` to node `to`; empty when not
// connected.
std::vector<int> skeleton_path(const Skeleton& skeleton, int from, int to);
// The node farthest (along the skeleton) from `from`.
int farthest_node(const Skeleton& skeleton, int from);

}  // namespace pulmo::landmarks
