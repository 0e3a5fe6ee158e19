// The checks a surface passes before TetGen sees it. TetGen's own failures on real
// segmentations (model-notes 6) come mostly from open, non-manifold or self-intersecting
// surfaces; finding them here lets the stage name the triangles instead of crashing.
#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"

namespace pulmo::tetmesh {
namespace {

using Edge = std::pair<long, long>;
struct EdgeHash {
  size_t operator()(const Edge& e) const {
    return std::hash<long>()(e.first) * 1000003u ^ std::hash<long>()(e.second);
  }
};
Edge edge_key(long a, long b) { return a < b ? Edge{a, b} : Edge{b, a}; }

std::string first_few(const std::vector<long>& ids) {
  std::string s;
  for (size_t i = 0; i < ids.size() && i < 8; ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  if (ids.size() > 8) s += fmt::format(", ... ({} in all)", ids.size());
  return s;
}

std::vector<long> unique_sorted(std::vector<long> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// Reads the triangles of `surface`, compacting the points to those used.
void read_triangles(vtkPolyData* surface, const std::string& file, Surface& s) {
  const vtkIdType offset = surface->GetNumberOfVerts() + surface->GetNumberOfLines();
  require_input(surface->GetNumberOfStrips() == 0,
                fmt::format("'{}' holds triangle strips: give a surface of triangles", file));
  std::vector<long> new_id(static_cast<size_t>(surface->GetNumberOfPoints()), -1);
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkCellArray* polys = surface->GetPolys();
  polys->InitTraversal();
  for (long t = 0; polys->GetNextCell(ids); ++t) {
    require_input(ids->GetNumberOfIds() == 3,
                  fmt::format("'{}': polygon {} has {} vertices: only triangles can be meshed", file,
                              t + offset, ids->GetNumberOfIds()));
    std::array<long, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      const vtkIdType p = ids->GetId(k);
      if (new_id[p] < 0) {
        new_id[p] = static_cast<long>(s.points.size());
        double x[3];
        surface->GetPoint(p, x);
        s.points.push_back({x[0], x[1], x[2]});
        s.source_point.push_back(p);
      }
      tri[k] = new_id[p];
    }
    s.triangles.push_back(tri);
    s.source_triangle.push_back(t + offset);
  }
}

void read_tags(vtkPolyData* surface, const Options& o, const std::string& file, Surface& s) {
  vtkDataArray* a = surface->GetCellData()->GetArray(o.tag_array.c_str());
  require_input(a != nullptr,
                fmt::format("'{}' has no cell array '{}': the boundaries are not tagged (pulmo-surface "
                            "writes CellEntityIds; name another array with input/tag_array)",
                            file, o.tag_array));
  std::vector<long> untagged;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    int tag = static_cast<int>(std::lround(a->GetTuple1(s.source_triangle[t])));
    if (!o.tag_map.empty()) {
      auto it = o.tag_map.find(tag);
      tag = it == o.tag_map.end() ? -1 : it->second;
    }
    if (tag < tag_wall) untagged.push_back(s.source_triangle[t]);
    s.tags.push_back(tag);
  }
  if (!untagged.empty())
    throw SurfaceDefectError(
        fmt::format("'{}': {} triangles have no boundary tag >= 1 in '{}'{} (triangles {})", file,
                    untagged.size(), o.tag_array, o.tag_map.empty() ? "" : " after input/tag_map",
                    first_few(untagged)),
        untagged, "untagged");
}

void check_size(const Options& o, const std::string& file, Surface& s) {
  std::array<double, 3> lo = s.points.front(), hi = s.points.front();
  for (const auto& p : s.points)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  s.bbox_diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                              (hi[2] - lo[2]) * (hi[2] - lo[2]));
  require_input(std::isfinite(s.bbox_diagonal),
                fmt::format("'{}' has points that are not finite numbers", file));
  if (s.bbox_diagonal < o.min_plausible_size || s.bbox_diagonal > o.max_plausible_size)
    throw InputError(fmt::format(
        "'{}': the surface measures {:.4g} m across (bounding-box diagonal), implausible for a "
        "vessel (expected {:.3g} m to {:.3g} m): is its length unit right? (a surface in mm "
        "declared in m looks 1000 times too large; give --length-unit)",
        file, s.bbox_diagonal, o.min_plausible_size, o.max_plausible_size));
}

// Every edge in exactly two triangles: the surface encloses a volume TetGen can fill.
void check_closed_manifold(const std::string& file, const Surface& s) {
  std::unordered_map<Edge, std::vector<long>, EdgeHash> edges;
  std::vector<long> degenerate;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& v = s.triangles[t];
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) degenerate.push_back(s.source_triangle[t]);
    for (int k = 0; k < 3; ++k) edges[edge_key(v[k], v[(k + 1) % 3])].push_back(static_cast<long>(t));
  }
  if (!degenerate.empty())
    throw SurfaceDefectError(fmt::format("'{}': {} triangles repeat a vertex (triangles {})", file,
                                         degenerate.size(), first_few(degenerate)),
                             degenerate, "degenerate");
  std::vector<long> open, non_manifold;
  long open_edges = 0, non_manifold_edges = 0;
  for (const auto& [e, tris] : edges) {
    if (tris.size() == 2) continue;
    auto& list = tris.size() == 1 ? open : non_manifold;
    (tris.size() == 1 ? open_edges : non_manifold_edges)++;
    for (long t : tris) list.push_back(s.source_triangle[t]);
  }
  if (!open.empty()) {
    open = unique_sorted(open);
    throw SurfaceDefectError(
        fmt::format("'{}' is not closed: {} edges belong to one triangle only (triangles {}); cap "
                    "every open end first (pulmo-surface)",
                    file, open_edges, first_few(open)),
        open, "open-edge");
  }
  if (!non_manifold.empty()) {
    non_manifold = unique_sorted(non_manifold);
    throw SurfaceDefectError(
        fmt::format("'{}' is not manifold: {} edges belong to more than two triangles (triangles {})",
                    file, non_manifold_edges, first_few(non_manifold)),
        non_manifold, "non-manifold");
  }
}

// Orients every triangle consistently with its neighbours (breadth first over shared
// edges), then outward: TetGen does not need it, but the volume and CGAL's checks do.
void orient_outward(Surface& s) {
  std::unordered_map<Edge, std::array<long, 2>, EdgeHash> edge_tris;
  for (size_t t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      auto& slot = edge_tris.try_emplace(edge_key(s.triangles[t][k], s.triangles[t][(k + 1) % 3]),
                                         std::array<long, 2>{-1, -1})
                       .first->second;
      slot[slot[0] < 0 ? 0 : 1] = static_cast<long>(t);
    }
  std::vector<char> done(s.triangles.size(), 0);
  auto has_directed = [&](long t, long a, long b) {
    const auto& v = s.triangles[t];
    for (int k = 0; k < 3; ++k)
      if (v[k] == a && v[(k + 1) % 3] == b) return true;
    return false;
  };
  double volume = 0;
  for (size_t seed = 0; seed < s.triangles.size(); ++seed) {
    if (done[seed]) continue;
    std::vector<long> component;
    std::queue<long> queue;
    queue.push(static_cast<long>(seed));
    done[seed] = 1;
    while (!queue.empty()) {
      const long t = queue.front();
      queue.pop();
      component.push_back(t);
      const auto v = s.triangles[t];
      for (int k = 0; k < 3; ++k) {
        const auto& pair = edge_tris.at(edge_key(v[k], v[(k + 1) % 3]));
        const long n = pair[0] == t ? pair[1] : pair[0];
        if (n < 0 || done[n]) continue;
        // A consistent neighbour runs the shared edge the other way.
        if (has_directed(n, v[k], v[(k + 1) % 3])) std::swap(s.triangles[n][1], s.triangles[n][2]);
        done[n] = 1;
        queue.push(n);
      }
    }
    double component_volume = 0;
    for (long t : component) {
      const auto& a = s.points[s.triangles[t][0]];
      const auto& b = s.points[s.triangles[t][1]];
      const auto& c = s.points[s.triangles[t][2]];
      component_volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                           a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
    }
    if (component_volume < 0) {
      for (long t : component) std::swap(s.triangles[t][1], s.triangles[t][2]);
      component_volume = -component_volume;
    }
    volume += component_volume;
  }
  s.enclosed_volume = volume;
}

void compute_edge_lengths(vtkPolyData* surface, const Options& o, const std::string& file,
                          Surface& s) {
  s.edge_length.assign(s.points.size(), 0.0);
  if (!o.size_array.empty()) {
    vtkDataArray* a = surface->GetPointData()->GetArray(o.size_array.c_str());
    require_input(a != nullptr, fmt::format("'{}' has no point array '{}' (sizing/array)", file,
                                            o.size_array));
    for (size_t i = 0; i < s.points.size(); ++i) {
      s.edge_length[i] = a->GetTuple1(s.source_point[i]) * o.size_factor;
      require_input(std::isfinite(s.edge_length[i]) && s.edge_length[i] > 0,
                    fmt::format("'{}': point array '{}' holds {} at point {}: edge lengths must be "
                                "positive [m]", file, o.size_array, s.edge_length[i], s.source_point[i]));
    }
    return;
  }
  std::vector<int> count(s.points.size(), 0);
  for (const auto& v : s.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto& p = s.points[v[k]];
      const auto& q = s.points[v[(k + 1) % 3]];
      const double l = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                 (p[2] - q[2]) * (p[2] - q[2]));
      s.edge_length[v[k]] += l, s.edge_length[v[(k + 1) % 3]] += l;
      count[v[k]]++, count[v[(k + 1) % 3]]++;
    }
  for (size_t i = 0; i < s.points.size(); ++i) s.edge_length[i] *= o.size_factor / count[i];
}

}  // namespace

std::vector<std::pair<long, long>> find_self_intersections(const Surface& s) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  Mesh mesh;
  std::vector<Mesh::Vertex_index> vertex;
  vertex.reserve(s.points.size());
  for (const auto& p : s.points) vertex.push_back(mesh.add_vertex(Kernel::Point_3(p[0], p[1], p[2])));
  std::vector<long> triangle_of_face;
  std::vector<long> pinched;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& v = s.triangles[t];
    const auto f = mesh.add_face(vertex[v[0]], vertex[v[1]], vertex[v[2]]);
    if (f == Mesh::null_face()) {
      pinched.push_back(s.source_triangle[t]);
      continue;
    }
    triangle_of_face.push_back(s.source_triangle[t]);
  }
  if (!pinched.empty())
    throw SurfaceDefectError(
        fmt::format("the surface is not manifold at a vertex: {} triangles meet other sheets at a "
                    "single point (triangles {})",
                    pinched.size(), first_few(pinched)),
        pinched, "non-manifold");
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(faces(mesh), mesh, std::back_inserter(pairs));
  std::vector<std::pair<long, long>> out;
  for (const auto& [f, g] : pairs)
    out.emplace_back(triangle_of_face[static_cast<size_t>(f)], triangle_of_face[static_cast<size_t>(g)]);
  return out;
}

Surface prepare_surface(vtkPolyData* surface, const Options& o, const std::string& file) {
  Surface s;
  read_triangles(surface, file, s);
  require_input(!s.triangles.empty(), fmt::format("'{}' has no triangles", file));
  read_tags(surface, o, file, s);
  check_size(o, file, s);
  check_closed_manifold(file, s);
  orient_outward(s);
  compute_edge_lengths(surface, o, file, s);
  s.names = read_boundary_names(surface);
  if (s.names.empty()) {
    std::vector<int> tags = s.tags;
    std::sort(tags.begin(), tags.end());
    for (int t : tags)
      s.names[t] = t == tag_wall ? "wall" : t == tag_inlet ? "inlet" : fmt::format("outlet_{}", t - 2);
  }
  if (o.check_self_intersections) {
    const auto pairs = find_self_intersections(s);
    if (!pairs.empty()) {
      std::vector<long> tris;
      for (const auto& [a, b] : pairs) tris.push_back(a), tris.push_back(b);
      tris = unique_sorted(tris);
      throw SurfaceDefectError(
          fmt::format("'{}' intersects itself: {} pairs of triangles cross (triangles {}); repair "
                      "the surface (pulmo-surface) before meshing",
                      file, pairs.size(), first_few(tris)),
          tris, "self-intersection");
    }
  }
  log::verbose("{}: {} points, {} triangles, {:.4g} m across, encloses {:.6g} m^3", file,
               s.points.size(), s.triangles.size(), s.bbox_diagonal, s.enclosed_volume);
  return s;
}

}  // namespace pulmo::tetmesh
