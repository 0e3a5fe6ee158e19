#include "preprocess/synth/simplify.hpp"

#include <algorithm>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"

namespace pulmo::synth {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;
namespace PMP = CGAL::Polygon_mesh_processing;

// Where a collapsed edge's new vertex goes: the open ends are planar loops, so a border
// edge collapses to its midpoint and an edge touching the border to its border end
// (both stay in the loop's plane); any other edge where Lindstrom-Turk puts it.
class BorderKeepingPlacement {
 public:
  template <typename Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile) const {
    const auto& mesh = profile.surface_mesh();
    if (profile.is_v0_v1_a_border() || profile.is_v1_v0_a_border())
      return CGAL::midpoint(profile.p0(), profile.p1());
    if (CGAL::is_border(profile.v0(), mesh)) return profile.p0();
    if (CGAL::is_border(profile.v1(), mesh)) return profile.p1();
    return base_(profile);
  }

 private:
  SMS::LindstromTurk_placement<Mesh> base_;
};

// As BorderKeepingPlacement, but a border edge collapses onto one of its end points (so
// the loop's vertices stay where the cut put them, on the wall: on a loop of a dozen
// vertices, collapsing to chord midpoints would shrink the opening by several per cent).
class BorderVertexPlacement {
 public:
  template <typename Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile) const {
    const auto& mesh = profile.surface_mesh();
    if (profile.is_v0_v1_a_border() || profile.is_v1_v0_a_border()) return profile.p0();
    if (CGAL::is_border(profile.v0(), mesh)) return profile.p0();
    if (CGAL::is_border(profile.v1(), mesh)) return profile.p1();
    return base_(profile);
  }

 private:
  SMS::LindstromTurk_placement<Mesh> base_;
};

// Refuses a collapse whose new vertex would lie farther than the edge's length cap from
// any vertex of the edge's link (the new vertex's neighbours).
class EdgeLengthCap {
 public:
  explicit EdgeLengthCap(Mesh::Property_map<Mesh::Vertex_index, double> cap) : cap_(cap) {}
  template <typename Profile>
  boost::optional<typename Profile::Point> operator()(const Profile& profile,
                                                      boost::optional<typename Profile::Point> op) const {
    if (!op) return op;
    const double cap = std::min(cap_[profile.v0()], cap_[profile.v1()]);
    const double cap2 = cap * cap;
    for (auto v : profile.link())
      if (CGAL::squared_distance(*op, profile.surface_mesh().point(v)) > cap2) return boost::none;
    return op;
  }

 private:
  Mesh::Property_map<Mesh::Vertex_index, double> cap_;
};

// Gives the vertex a collapse leaves the smaller cap of the two it replaces.
struct CapVisitor : SMS::Edge_collapse_visitor_base<Mesh> {
  explicit CapVisitor(Mesh::Property_map<Mesh::Vertex_index, double> cap) : cap_(cap) {}
  template <typename Profile, typename Point>
  void OnCollapsing(const Profile& profile, const Point&) {
    pending_ = std::min(cap_[profile.v0()], cap_[profile.v1()]);
  }
  template <typename Profile>
  void OnCollapsed(const Profile&, Mesh::Vertex_index v) {
    cap_[v] = pending_;
  }
  Mesh::Property_map<Mesh::Vertex_index, double> cap_;
  double pending_ = 0;
};

vtkSmartPointer<vtkPolyData> to_vtk(const Mesh& mesh) {
  auto out_points = vtkSmartPointer<vtkPoints>::New();
  out_points->SetDataTypeToFloat();  // as a segmentation export writes them
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    out_points->InsertNextPoint(p.x(), p.y(), p.z());
  }
  auto out_polys = vtkSmartPointer<vtkCellArray>::New();
  for (auto f : mesh.faces()) {
    vtkIdType tri[3];
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) tri[k++] = static_cast<vtkIdType>(v.idx());
    out_polys->InsertNextCell(3, tri);
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(out_points);
  out->SetPolys(out_polys);
  return out;
}

}  // namespace

vtkSmartPointer<vtkPolyData> simplify_surface(vtkPolyData* surface, double keep_ratio,
                                              const std::vector<double>& max_edge_length) {
  if (max_edge_length.size() != static_cast<size_t>(surface->GetNumberOfPoints()))
    throw InternalError("simplify: one edge-length cap per point is needed");
  // Only the points the triangles use, in their order (so vertex i of the mesh is point used[i]).
  std::vector<std::vector<std::size_t>> faces;
  std::vector<long> new_id(static_cast<size_t>(surface->GetNumberOfPoints()), -1);
  std::vector<Kernel::Point_3> points;
  std::vector<double> caps;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  auto* polys = surface->GetPolys();
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) throw InternalError("simplify: a polygon is not a triangle");
    std::vector<std::size_t> f;
    for (vtkIdType k = 0; k < 3; ++k) {
      const auto old = static_cast<size_t>(ids->GetId(k));
      if (new_id[old] < 0) {
        double p[3];
        surface->GetPoint(static_cast<vtkIdType>(old), p);
        new_id[old] = static_cast<long>(points.size());
        points.emplace_back(p[0], p[1], p[2]);
        caps.push_back(max_edge_length[old]);
      }
      f.push_back(static_cast<size_t>(new_id[old]));
    }
    faces.push_back(f);
  }
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces))
    throw InternalError("simplify: the contoured surface is not an oriented manifold");
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  if (mesh.number_of_vertices() != points.size()) throw InternalError("simplify: vertices lost building the mesh");
  auto cap = mesh.add_property_map<Mesh::Vertex_index, double>("v:edge_cap", 0.0).first;
  for (auto v : mesh.vertices()) cap[v] = caps[v.idx()];
  if (keep_ratio < 1.0) {
    SMS::Count_ratio_stop_predicate<Mesh> stop(keep_ratio);
    SMS::Bounded_normal_change_filter<EdgeLengthCap> filter{EdgeLengthCap(cap)};
    CapVisitor visitor(cap);
    SMS::edge_collapse(mesh, stop,
                       CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                           .get_placement(BorderVertexPlacement())
                           .filter(filter)
                           .visitor(visitor));
    mesh.collect_garbage();
  }
  return to_vtk(mesh);
}

vtkSmartPointer<vtkPolyData> simplify_surface(vtkPolyData* surface, double keep_ratio) {
  std::vector<Kernel::Point_3> points;
  for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) {
    double p[3];
    surface->GetPoint(i, p);
    points.emplace_back(p[0], p[1], p[2]);
  }
  std::vector<std::vector<std::size_t>> faces;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  auto* polys = surface->GetPolys();
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) throw InternalError("simplify: a polygon is not a triangle");
    faces.push_back({static_cast<size_t>(ids->GetId(0)), static_cast<size_t>(ids->GetId(1)),
                     static_cast<size_t>(ids->GetId(2))});
  }
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces))
    throw InternalError("simplify: the contoured surface is not an oriented manifold");
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);

  if (keep_ratio < 1.0) {
    SMS::Count_ratio_stop_predicate<Mesh> stop(keep_ratio);
    SMS::Bounded_normal_change_filter<> filter;
    SMS::edge_collapse(mesh, stop,
                       CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                           .get_placement(BorderKeepingPlacement())
                           .filter(filter));
    mesh.collect_garbage();
  }

  auto out_points = vtkSmartPointer<vtkPoints>::New();
  out_points->SetDataTypeToFloat();  // as a segmentation export writes them
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    out_points->InsertNextPoint(p.x(), p.y(), p.z());
  }
  auto out_polys = vtkSmartPointer<vtkCellArray>::New();
  for (auto f : mesh.faces()) {
    vtkIdType tri[3];
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) tri[k++] = static_cast<vtkIdType>(v.idx());
    out_polys->InsertNextCell(3, tri);
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(out_points);
  out->SetPolys(out_polys);
  return out;
}

}  // namespace pulmo::synth
