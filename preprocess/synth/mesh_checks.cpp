#include "preprocess/synth/mesh_checks.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <numeric>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"

namespace pulmo::synth {

namespace {

using Tri = std::array<vtkIdType, 3>;

std::vector<Tri> triangles_of(vtkPolyData* surface) {
  std::vector<Tri> out;
  auto* polys = surface->GetPolys();
  if (surface->GetNumberOfStrips() > 0 || surface->GetNumberOfLines() > 0 || surface->GetNumberOfVerts() > 0)
    throw InternalError("surface check: the surface holds cells that are not triangles");
  auto ids = vtkSmartPointer<vtkIdList>::New();
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) throw InternalError("surface check: a polygon is not a triangle");
    out.push_back({ids->GetId(0), ids->GetId(1), ids->GetId(2)});
  }
  return out;
}

struct EdgeUse {
  int count = 0, forward = 0;  // uses; uses as (smaller id -> larger id)
};

std::map<std::pair<vtkIdType, vtkIdType>, EdgeUse> edge_uses(const std::vector<Tri>& tris) {
  std::map<std::pair<vtkIdType, vtkIdType>, EdgeUse> edges;
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      const vtkIdType a = t[static_cast<size_t>(e)], b = t[static_cast<size_t>((e + 1) % 3)];
      auto& use = edges[{std::min(a, b), std::max(a, b)}];
      ++use.count;
      if (a < b) ++use.forward;
    }
  return edges;
}

struct UnionFind {
  std::vector<size_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), size_t{0}); }
  size_t find(size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); }
  void unite(size_t a, size_t b) { parent[find(a)] = find(b); }
};

Eigen::Vector3d point_of(vtkPolyData* s, vtkIdType i) {
  double p[3];
  s->GetPoint(i, p);
  return {p[0], p[1], p[2]};
}

}  // namespace

bool does_self_intersect(vtkPolyData* surface) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<K::Point_3> points;
  for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) {
    const auto p = point_of(surface, i);
    points.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<std::vector<std::size_t>> faces;
  for (const auto& t : triangles_of(surface))
    faces.push_back({static_cast<size_t>(t[0]), static_cast<size_t>(t[1]), static_cast<size_t>(t[2])});
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces))
    throw InternalError("self-intersection check: the surface is not an oriented manifold");
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  return PMP::does_self_intersect(mesh);
}

std::vector<Eigen::Vector3d> self_intersection_points(vtkPolyData* surface) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<K::Point_3> points;
  for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) {
    const auto p = point_of(surface, i);
    points.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<std::vector<std::size_t>> faces;
  for (const auto& t : triangles_of(surface))
    faces.push_back({static_cast<size_t>(t[0]), static_cast<size_t>(t[1]), static_cast<size_t>(t[2])});
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces))
    throw InternalError("self-intersection check: the surface is not an oriented manifold");
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(mesh, std::back_inserter(pairs));
  std::vector<Eigen::Vector3d> out;
  for (const auto& pair : pairs)
    for (auto f : {pair.first, pair.second}) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
        const auto& p = mesh.point(v);
        c += Eigen::Vector3d(p.x(), p.y(), p.z()) / 3.0;
      }
      out.push_back(c);
    }
  return out;
}

SurfaceCheck check_surface(vtkPolyData* surface, bool self_intersections) {
  SurfaceCheck c;
  const auto tris = triangles_of(surface);
  c.points = surface->GetNumberOfPoints();
  c.triangles = static_cast<long>(tris.size());
  for (const auto& t : tris) {
    const auto a = point_of(surface, t[0]), b = point_of(surface, t[1]), d = point_of(surface, t[2]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || (b - a).cross(d - a).norm() <= 1e-14)
      ++c.degenerate_triangles;
  }
  const auto edges = edge_uses(tris);
  for (const auto& [e, use] : edges) {
    if (use.count > 2 && c.nonmanifold_edges++ == 0)
      c.first_problem = 0.5 * (point_of(surface, e.first) + point_of(surface, e.second));
    if (use.count == 2 && use.forward != 1) ++c.inconsistent_edges;
  }
  // A vertex is manifold when its triangles form one fan: connect two of them when they
  // share an edge through the vertex, and count the groups.
  std::vector<std::vector<size_t>> incident(static_cast<size_t>(c.points));
  for (size_t i = 0; i < tris.size(); ++i)
    for (auto v : tris[i]) incident[static_cast<size_t>(v)].push_back(i);
  for (size_t v = 0; v < incident.size(); ++v) {
    const auto& fan = incident[v];
    if (fan.size() < 2) continue;
    UnionFind groups(fan.size());
    for (size_t a = 0; a < fan.size(); ++a)
      for (size_t b = a + 1; b < fan.size(); ++b) {
        int shared = 0;
        for (auto x : tris[fan[a]])
          for (auto y : tris[fan[b]]) shared += (x == y);
        if (shared >= 2) groups.unite(a, b);
      }
    size_t roots = 0;
    for (size_t a = 0; a < fan.size(); ++a) roots += groups.find(a) == a;
    if (roots > 1) ++c.nonmanifold_vertices;
  }
  c.boundary_loops = static_cast<long>(boundary_loops(surface).size());
  if (self_intersections && c.nonmanifold_edges == 0 && c.nonmanifold_vertices == 0 &&
      c.inconsistent_edges == 0)
    c.self_intersects = does_self_intersect(surface);
  return c;
}

std::vector<std::vector<vtkIdType>> boundary_loops(vtkPolyData* surface) {
  const auto edges = edge_uses(triangles_of(surface));
  std::map<vtkIdType, std::vector<vtkIdType>> next;
  for (const auto& [e, use] : edges)
    if (use.count == 1) {
      next[e.first].push_back(e.second);
      next[e.second].push_back(e.first);
    }
  std::vector<std::vector<vtkIdType>> loops;
  std::map<vtkIdType, bool> seen;
  for (const auto& [start, nbrs] : next) {
    if (seen[start]) continue;
    std::vector<vtkIdType> loop;
    std::vector<vtkIdType> stack{start};
    while (!stack.empty()) {  // a connected component of the boundary-edge graph
      const vtkIdType v = stack.back();
      stack.pop_back();
      if (seen[v]) continue;
      seen[v] = true;
      loop.push_back(v);
      for (auto w : next[v])
        if (!seen[w]) stack.push_back(w);
    }
    loops.push_back(loop);
  }
  return loops;
}

std::vector<Eigen::Vector3d> point_normals(vtkPolyData* surface) {
  std::vector<Eigen::Vector3d> n(static_cast<size_t>(surface->GetNumberOfPoints()), Eigen::Vector3d::Zero());
  for (const auto& t : triangles_of(surface)) {
    const auto a = point_of(surface, t[0]), b = point_of(surface, t[1]), c = point_of(surface, t[2]);
    const Eigen::Vector3d area_normal = 0.5 * (b - a).cross(c - a);
    for (auto v : t) n[static_cast<size_t>(v)] += area_normal;
  }
  for (auto& v : n)
    if (v.norm() > 0) v.normalize();
  return n;
}

void orient_outward(vtkPolyData* surface, const std::function<double(const Eigen::Vector3d&)>& inside) {
  const auto tris = triangles_of(surface);
  long votes = 0;
  const size_t stride = std::max<size_t>(1, tris.size() / 500);
  for (size_t i = 0; i < tris.size(); i += stride) {
    const auto& t = tris[i];
    const auto a = point_of(surface, t[0]), b = point_of(surface, t[1]), c = point_of(surface, t[2]);
    const Eigen::Vector3d centre = (a + b + c) / 3.0, n = (b - a).cross(c - a).normalized();
    votes += inside(centre + 0.2 * n) > inside(centre - 0.2 * n) ? 1 : -1;
  }
  if (votes >= 0) return;
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (const auto& t : tris) {
    const vtkIdType reversed[3] = {t[0], t[2], t[1]};
    polys->InsertNextCell(3, reversed);
  }
  surface->SetPolys(polys);
}

}  // namespace pulmo::synth
