// Surface operations the valve stages share: the point graph of a triangle mesh, Jacobi
// smoothing of a point field with pinned points, graph-geodesic distances, boundary and
// component labels, and the artery wall as a distance field.
#pragma once
#include <array>
#include <string>
#include <utility>
#include <vector>

#include <vtkSmartPointer.h>
#include <vtkType.h>

#include "preprocess/valve-place/registration.hpp"

class vtkPolyData;
class vtkCellLocator;
class vtkImplicitPolyDataDistance;

namespace pulmo::valve {

// Triangles of a surface as point-id triples (polygons are fanned), in cell order.
using Triangle = std::array<vtkIdType, 3>;
std::vector<Triangle> triangles_of(vtkPolyData* surface);

// Neighbours of each point through triangle edges (sorted, unique).
struct SurfaceGraph {
  std::vector<std::vector<int>> neighbours;
  size_t size() const { return neighbours.size(); }
};
SurfaceGraph build_graph(vtkPolyData* surface);

Points points_of(vtkPolyData* surface);
void set_points(vtkPolyData* surface, const Points& p);

// Jacobi (simultaneous) Laplacian smoothing of a 3-vector field:
//   f_i <- f_i + relaxation * (mean of f over the neighbours of i - f_i)
// for `iterations` sweeps, each computed from the previous sweep only, so the result does
// not depend on the point order. Pinned points (pinned[i] != 0) keep their value.
Points smooth_field(const SurfaceGraph& graph, const Points& field, const std::vector<char>& pinned,
                    int iterations, double relaxation);

// Shortest-path length along mesh edges from the nearest source point (Dijkstra).
// Points not connected to a source get +infinity. `nearest`, when given, receives the id
// of each point's nearest source (-1 when not connected).
std::vector<double> graph_distance(const SurfaceGraph& graph, const Points& x,
                                   const std::vector<char>& sources, std::vector<int>* nearest = nullptr);

// 1 on points of edges used by exactly one triangle.
std::vector<char> boundary_points(vtkPolyData* surface);
std::vector<std::pair<vtkIdType, vtkIdType>> boundary_edges(vtkPolyData* surface);
// Connected components of the point graph, numbered 0.. by their lowest point id.
std::vector<int> connected_components(const SurfaceGraph& graph, int* count = nullptr);

// Per-point normals averaged from the triangles (area-weighted), unit length; the
// orientation is the triangles' own.
Points point_normals(vtkPolyData* surface);

// Folded triangles of a surface whose points are `x` (same numbering as `triangles`):
// those whose winding normal points against the sum of their three points' area-weighted
// normals. On a surface with one consistent winding this is exactly what pulmo-fsi
// re-winds and then finds facing its neighbours the opposite way (its "inconsistently
// oriented normals"): a triangle turned over by a displacement. Indices into `triangles`.
std::vector<int> folded_triangles(const std::vector<Triangle>& triangles, const Points& x);

// The lumen of a capped artery (CellEntityIds: wall 1, inlet 2, outlets 3..).
class Lumen {
 public:
  Lumen(vtkPolyData* capped, const std::string& file);
  // Closest point on the wall (tag 1) and its distance.
  Vec3 closest_wall_point(const Vec3& x, double* distance = nullptr) const;
  // Signed distance to the closed surface: negative inside the lumen.
  double signed_distance(const Vec3& x) const;
  // Unit gradient of the signed distance (points out of the lumen).
  Vec3 outward_normal(const Vec3& x) const;
  // First crossing of the wall (tag 1) on the segment from `from` to `to`, if any.
  bool first_wall_crossing(const Vec3& from, const Vec3& to, Vec3* hit) const;
  vtkPolyData* wall() const { return wall_; }
  vtkPolyData* closed() const { return closed_; }
  Vec3 inlet_centre() const { return inlet_centre_; }
  Vec3 outlets_centre() const { return outlets_centre_; }

 private:
  vtkSmartPointer<vtkPolyData> wall_, closed_;
  vtkSmartPointer<vtkCellLocator> wall_locator_;
  vtkSmartPointer<vtkImplicitPolyDataDistance> distance_;
  Vec3 inlet_centre_ = Vec3::Zero(), outlets_centre_ = Vec3::Zero();
};

// The wall's cross-section with a plane: the closed loop that surrounds `point` (in the
// plane), as an ordered list of points. InputError naming `file` if the plane misses the
// wall or no loop surrounds the point.
Points cross_section_loop(vtkPolyData* wall, const Plane& plane, const std::string& file);
// Area enclosed by a planar closed loop (shoelace on the projection on `normal`).
double loop_area(const Points& loop, const Vec3& normal);
// Area centroid of a planar closed loop.
Vec3 loop_centroid(const Points& loop);
// The loop resampled to `n` points equally spaced in arc length.
Points resample_loop(const Points& loop, int n);

}  // namespace pulmo::valve
