#include "preprocess/surface/trimesh.hpp"

#include <cmath>
#include <unordered_map>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkIdList.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTriangleFilter.h>

#include "pipeline/errors.hpp"

namespace pulmo::surface {

double triangle_area(const TriMesh& m, int t) { return 0.5 * triangle_normal(m, t).norm(); }

Vec3 triangle_normal(const TriMesh& m, int t) {
  const Tri& f = m.tris[t];
  return (m.points[f[1]] - m.points[f[0]]).cross(m.points[f[2]] - m.points[f[0]]);
}

double surface_area(const TriMesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.tris.size(); ++t) a += triangle_area(m, static_cast<int>(t));
  return a;
}

Vec3 bounding_box_size(const TriMesh& m) {
  if (m.points.empty()) return Vec3::Zero();
  Vec3 lo = m.points[0], hi = m.points[0];
  for (const Vec3& p : m.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return hi - lo;
}

double mean_edge_length(const TriMesh& m) {
  double sum = 0;
  for (const Tri& f : m.tris)
    for (int k = 0; k < 3; ++k) sum += (m.points[f[k]] - m.points[f[(k + 1) % 3]]).norm();
  return m.tris.empty() ? 0.0 : sum / (3.0 * static_cast<double>(m.tris.size()));
}

std::vector<Loop> boundary_loops(const TriMesh& m, const std::string& what) {
  // Directed halfedges; a boundary halfedge is one whose reverse is absent.
  std::unordered_map<std::uint64_t, int> directed;  // (a,b) ordered key -> count
  auto dkey = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
  };
  directed.reserve(m.tris.size() * 3);
  for (const Tri& f : m.tris)
    for (int k = 0; k < 3; ++k) directed[dkey(f[k], f[(k + 1) % 3])]++;
  std::unordered_map<int, int> next;  // boundary: a -> b
  for (const Tri& f : m.tris)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (directed.count(dkey(b, a))) continue;
      if (!next.emplace(a, b).second)
        throw InputError(fmt::format("{}: two open ends touch at one point (a non-manifold vertex)", what));
    }
  std::vector<Loop> loops;
  std::unordered_map<int, bool> used;
  // Start loops at their smallest vertex id so the result does not depend on hashing.
  std::vector<int> starts;
  for (const auto& [a, b] : next) starts.push_back(a);
  std::sort(starts.begin(), starts.end());
  for (int s : starts) {
    if (used[s]) continue;
    Loop loop;
    int v = s;
    while (!used[v]) {
      used[v] = true;
      loop.vertices.push_back(v);
      const auto it = next.find(v);
      if (it == next.end()) throw InternalError("boundary loop is not closed");
      v = it->second;
    }
    if (v != s) throw InputError(fmt::format("{}: an open end does not close on itself (a non-manifold vertex)", what));
    loops.push_back(std::move(loop));
  }
  return loops;
}

LoopGeometry loop_geometry(const TriMesh& m, const Loop& loop) {
  LoopGeometry g;
  const auto& v = loop.vertices;
  const size_t n = v.size();
  // Length-weighted centroid: independent of how finely the rim is sampled.
  double perimeter = 0;
  Vec3 c = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Vec3& a = m.points[v[i]];
    const Vec3& b = m.points[v[(i + 1) % n]];
    const double l = (b - a).norm();
    perimeter += l;
    c += 0.5 * l * (a + b);
  }
  c /= std::max(perimeter, 1e-300);
  // The cap closing the loop runs against the boundary halfedges: its area vector,
  // reversed-loop Newell sum, points out of an outward-oriented surface.
  Vec3 area_vec = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Vec3& a = m.points[v[i]];
    const Vec3& b = m.points[v[(i + 1) % n]];
    area_vec += 0.5 * (b - c).cross(a - c);
  }
  g.centroid = c;
  g.perimeter = perimeter;
  g.area = area_vec.norm();
  g.normal = g.area > 0 ? Vec3(area_vec / g.area) : Vec3::UnitZ();
  g.diameter = 2.0 * std::sqrt(g.area / M_PI);
  for (int i : v) g.max_radius = std::max(g.max_radius, (m.points[i] - c).norm());
  return g;
}

double enclosed_volume(const TriMesh& m, const std::vector<Loop>& loops) {
  // Divergence theorem with tetrahedra from a reference point (the first point) to
  // reduce round-off.
  if (m.points.empty()) return 0;
  const Vec3 o = m.points[0];
  double six_v = 0;
  for (const Tri& f : m.tris)
    six_v += (m.points[f[0]] - o).dot((m.points[f[1]] - o).cross(m.points[f[2]] - o));
  for (const Loop& loop : loops) {
    const LoopGeometry g = loop_geometry(m, loop);
    const size_t n = loop.vertices.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec3& a = m.points[loop.vertices[i]];
      const Vec3& b = m.points[loop.vertices[(i + 1) % n]];
      six_v += (b - o).dot((a - o).cross(g.centroid - o));
    }
  }
  return six_v / 6.0;
}

void remove_unused_points(TriMesh& m) {
  std::vector<int> map(m.points.size(), -1);
  int n = 0;
  for (Tri& f : m.tris)
    for (int& v : f) {
      if (map[v] < 0) map[v] = n++;
      v = map[v];
    }
  std::vector<Vec3> pts(n);
  std::vector<double> sz(m.has_sizing() ? n : 0);
  for (size_t i = 0; i < map.size(); ++i) {
    if (map[i] < 0) continue;
    pts[map[i]] = m.points[i];
    if (m.has_sizing()) sz[map[i]] = m.sizing[i];
  }
  m.points.swap(pts);
  m.sizing.swap(sz);
}

TriMesh from_polydata(vtkPolyData* poly, const std::string& file, const std::string& sizing_array,
                      double sizing_factor) {
  auto tri = vtkSmartPointer<vtkTriangleFilter>::New();
  tri->SetInputData(poly);
  tri->PassVertsOff();
  tri->PassLinesOff();
  tri->Update();
  vtkPolyData* t = tri->GetOutput();
  TriMesh m;
  m.points.resize(t->GetNumberOfPoints());
  for (vtkIdType i = 0; i < t->GetNumberOfPoints(); ++i) {
    double p[3];
    t->GetPoint(i, p);
    m.points[i] = Vec3(p[0], p[1], p[2]);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw InputError(fmt::format("surface '{}': point {} has a non-finite coordinate", file, i));
  }
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkCellArray* polys = t->GetPolys();
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) continue;
    m.tris.push_back({static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)),
                      static_cast<int>(ids->GetId(2))});
  }
  m.tags.assign(m.tris.size(), 0);
  if (!sizing_array.empty()) {
    vtkDataArray* a = t->GetPointData()->GetArray(sizing_array.c_str());
    if (!a || a->GetNumberOfComponents() != 1)
      throw InputError(fmt::format("surface '{}' has no one-component point array '{}' for the edge length",
                                   file, sizing_array));
    m.sizing.resize(m.points.size());
    for (size_t i = 0; i < m.points.size(); ++i) {
      const double h = a->GetTuple1(static_cast<vtkIdType>(i)) * sizing_factor;
      if (!(h > 0) || !std::isfinite(h))
        throw InputError(fmt::format("surface '{}': point array '{}' holds {} at point {}: an edge length must be positive",
                                     file, sizing_array, a->GetTuple1(static_cast<vtkIdType>(i)), i));
      m.sizing[i] = h;
    }
  }
  return m;
}

vtkSmartPointer<vtkPolyData> to_polydata(const TriMesh& m) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(m.points.size()));
  for (size_t i = 0; i < m.points.size(); ++i)
    pts->SetPoint(static_cast<vtkIdType>(i), m.points[i].data());
  auto cells = vtkSmartPointer<vtkCellArray>::New();
  for (const Tri& f : m.tris) {
    const vtkIdType ids[3] = {f[0], f[1], f[2]};
    cells->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetPolys(cells);
  return poly;
}

std::string format_point(const Vec3& x, double metres_per_unit, const std::string& unit) {
  const Vec3 u = x / metres_per_unit;
  return fmt::format("({:.4g}, {:.4g}, {:.4g}) {}", u.x(), u.y(), u.z(), unit);
}

}  // namespace pulmo::surface
