// Self-intersection test through CGAL's Polygon Mesh Processing (box intersection of
// triangle bounding boxes, then exact predicates): kept in its own file because CGAL is
// slow to compile.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "preprocess/surface/repair.hpp"

namespace pulmo::surface {

std::vector<std::pair<int, int>> self_intersecting_pairs(const TriMesh& m) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  Mesh sm;
  std::vector<Mesh::Vertex_index> vs;
  vs.reserve(m.points.size());
  for (const Vec3& p : m.points) vs.push_back(sm.add_vertex(K::Point_3(p.x(), p.y(), p.z())));
  std::vector<int> face_to_tri;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    const Tri& f = m.tris[t];
    const auto fi = sm.add_face(vs[f[0]], vs[f[1]], vs[f[2]]);
    require_internal(fi != Mesh::null_face(), "self-intersection test: a triangle could not be added (non-manifold)");
    face_to_tri.push_back(static_cast<int>(t));
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(faces(sm), sm, std::back_inserter(pairs));
  std::vector<std::pair<int, int>> out;
  for (const auto& [a, b] : pairs) {
    int ta = face_to_tri[static_cast<size_t>(a)], tb = face_to_tri[static_cast<size_t>(b)];
    if (ta > tb) std::swap(ta, tb);
    out.emplace_back(ta, tb);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void require_no_self_intersections(const TriMesh& m, const MessageUnit& mu, const std::string& when,
                                   bool after_remeshing) {
  const auto pairs = self_intersecting_pairs(m);
  if (pairs.empty()) return;
  const Tri& f = m.tris[pairs.front().first];
  const Vec3 c = (m.points[f[0]] + m.points[f[1]] + m.points[f[2]]) / 3.0;
  const std::string where = format_point(c, mu.metres_per_unit, mu.unit);
  if (after_remeshing)
    throw NumericalError(fmt::format("surface '{}': the remeshed surface intersects itself ({} triangle pair(s), "
                                     "one near {}); use a smaller edge length there",
                                     mu.file, pairs.size(), where));
  throw InputError(fmt::format("surface '{}' intersects itself{}: {} triangle pair(s) cross, one near {}; "
                               "fix the segmentation there",
                               mu.file, when, pairs.size(), where));
}

}  // namespace pulmo::surface
