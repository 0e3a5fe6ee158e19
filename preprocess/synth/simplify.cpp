#include "preprocess/synth/simplify.hpp"

#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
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

}  // namespace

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
