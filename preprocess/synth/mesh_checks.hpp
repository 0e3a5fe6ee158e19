// Topology and geometry checks of a triangulated surface (used by pulmo-synth before it
// writes anything, and by its tests): manifold edges and vertices, consistent
// orientation, the number of boundary loops, self-intersections (CGAL).
#pragma once
#include <functional>
#include <vector>

#include <Eigen/Dense>
#include <vtkType.h>

class vtkPolyData;

namespace pulmo::synth {

struct SurfaceCheck {
  long points = 0, triangles = 0;
  long nonmanifold_edges = 0;     // edges shared by more than two triangles
  long nonmanifold_vertices = 0;  // vertices whose triangles form more than one fan
  long inconsistent_edges = 0;    // interior edges traversed twice in the same direction
  long boundary_loops = 0;        // connected chains of edges used by one triangle
  long degenerate_triangles = 0;  // zero area or repeated vertex
  bool self_intersects = false;   // only computed when asked (CGAL)
  Eigen::Vector3d first_problem = Eigen::Vector3d::Zero();  // where the first defect lies
  bool clean() const {
    return nonmanifold_edges == 0 && nonmanifold_vertices == 0 && inconsistent_edges == 0 &&
           degenerate_triangles == 0 && !self_intersects;
  }
};

// The surface must hold triangles only (InternalError otherwise).
SurfaceCheck check_surface(vtkPolyData* surface, bool self_intersections);
bool does_self_intersect(vtkPolyData* surface);
// The centroids of the triangles that intersect another (non-adjacent) one.
std::vector<Eigen::Vector3d> self_intersection_points(vtkPolyData* surface);

// Boundary loops as ordered point ids.
std::vector<std::vector<vtkIdType>> boundary_loops(vtkPolyData* surface);

// Helpers for the generators.
// Area-weighted point normals from the triangles' vertex order (unit length).
std::vector<Eigen::Vector3d> point_normals(vtkPolyData* surface);
// Reverses every triangle if most of them face into the region where `inside` < 0
// (the lumen), so the normals point out of it.
void orient_outward(vtkPolyData* surface, const std::function<double(const Eigen::Vector3d&)>& inside);

}  // namespace pulmo::synth
