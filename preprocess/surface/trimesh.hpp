// The working surface of pulmo-surface: an indexed triangle mesh with a tag per triangle
// and an optional target edge length per point. Positions are metres.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pulmo::surface {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<int, 3>;

struct TriMesh {
  std::vector<Vec3> points;   // [m]
  std::vector<Tri> tris;      // counter-clockwise seen from outside, once oriented
  std::vector<int> tags;      // per triangle: 0 before capping, then CellEntityIds
  std::vector<double> sizing; // per point target edge length [m]; empty when not used

  bool has_sizing() const { return !sizing.empty(); }
};

// An open end: the boundary vertices in the order of the boundary halfedges (a -> b as
// they appear in their triangle).
struct Loop {
  std::vector<int> vertices;
};

// Plane, centroid and size of an open end. `normal` points out of the domain (away from
// the surface next to the loop); `area` is that of the loop closed by a fan at its
// centroid; `diameter` = 2 sqrt(area / pi).
struct LoopGeometry {
  Vec3 centroid = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double area = 0, perimeter = 0, diameter = 0, max_radius = 0;
};

inline std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

double triangle_area(const TriMesh& m, int t);
Vec3 triangle_normal(const TriMesh& m, int t);  // area-weighted (|n| = 2 area)
double surface_area(const TriMesh& m);
Vec3 bounding_box_size(const TriMesh& m);
double mean_edge_length(const TriMesh& m);

// Boundary loops of an edge-manifold mesh. InputError (naming `what`) at a vertex where
// two open ends touch.
std::vector<Loop> boundary_loops(const TriMesh& m, const std::string& what);
LoopGeometry loop_geometry(const TriMesh& m, const Loop& loop);
// Volume enclosed by the surface with each open end closed by a fan at its centroid
// (exact for a closed surface). Positive for an outward-oriented surface.
double enclosed_volume(const TriMesh& m, const std::vector<Loop>& loops);
// Drops points no triangle uses, renumbering triangles (sizing follows).
void remove_unused_points(TriMesh& m);

// Conversion. `sizing_array`: point array copied into `sizing` (scaled by
// `sizing_factor`), or "" for none. InputError if the named array is absent.
TriMesh from_polydata(vtkPolyData* poly, const std::string& file,
                      const std::string& sizing_array = "", double sizing_factor = 1.0);
vtkSmartPointer<vtkPolyData> to_polydata(const TriMesh& m);

// "(x, y, z) mm": a location for a message, in the user's length unit.
std::string format_point(const Vec3& x_metres, double metres_per_unit, const std::string& unit);

}  // namespace pulmo::surface
