#include "preprocess/surface/clip.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <unordered_map>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::surface {
namespace {

int sign_of(double s) { return s > 0 ? 1 : (s < 0 ? -1 : 0); }

// Splits every edge whose end points lie strictly on opposite sides, so that each new
// triangle lies on one side (its points on that side or on the plane).
void split_along_plane(TriMesh& m, std::vector<double>& s) {
  std::unordered_map<std::uint64_t, int> cut_point;
  auto point_on = [&](int a, int b) {
    const auto key = edge_key(a, b);
    const auto it = cut_point.find(key);
    if (it != cut_point.end()) return it->second;
    // Interpolate from the lower index so both triangles get the same coordinates.
    const int lo = std::min(a, b), hi = std::max(a, b);
    const double t = s[lo] / (s[lo] - s[hi]);
    m.points.push_back(m.points[lo] + t * (m.points[hi] - m.points[lo]));
    if (m.has_sizing()) m.sizing.push_back(m.sizing[lo] + t * (m.sizing[hi] - m.sizing[lo]));
    s.push_back(0.0);
    const int id = static_cast<int>(m.points.size()) - 1;
    cut_point.emplace(key, id);
    return id;
  };
  std::vector<Tri> tris;
  std::vector<int> tags;
  auto emit = [&](int a, int b, int c, int tag) {
    tris.push_back({a, b, c});
    tags.push_back(tag);
  };
  const size_t n = m.tris.size();
  for (size_t t = 0; t < n; ++t) {
    const Tri f = m.tris[t];
    const int tag = m.tags[t];
    int crossing = 0;
    for (int k = 0; k < 3; ++k) crossing += sign_of(s[f[k]]) * sign_of(s[f[(k + 1) % 3]]) < 0;
    if (crossing == 0) {
      emit(f[0], f[1], f[2], tag);
      continue;
    }
    // Rotate so that the lone vertex (the one on the plane, or the one alone on its side)
    // comes first.
    int r = 0;
    if (crossing == 1) {
      for (int k = 0; k < 3; ++k)
        if (sign_of(s[f[k]]) == 0) r = k;
    } else {
      for (int k = 0; k < 3; ++k)
        if (sign_of(s[f[k]]) != sign_of(s[f[(k + 1) % 3]]) && sign_of(s[f[k]]) != sign_of(s[f[(k + 2) % 3]]))
          r = k;
    }
    const int a = f[r], b = f[(r + 1) % 3], c = f[(r + 2) % 3];
    if (crossing == 1) {  // a on the plane, b and c on opposite sides
      const int p = point_on(b, c);
      emit(a, b, p, tag);
      emit(a, p, c, tag);
    } else {  // a alone on its side
      const int p = point_on(a, b), q = point_on(c, a);
      emit(a, p, q, tag);
      emit(p, b, c, tag);
      emit(p, c, q, tag);
    }
  }
  m.tris.swap(tris);
  m.tags.swap(tags);
}

}  // namespace

ClipReport clip_with_plane(TriMesh& m, const ClipPlane& plane, int& inlet_vertex, const MessageUnit& mu,
                           const std::string& plane_name) {
  require_input(plane.normal.norm() > 0, fmt::format("{}: the normal is zero", plane_name));
  const Vec3 n = plane.normal.normalized();
  const double diag = bounding_box_size(m).norm();
  const double snap = 1e-9 * diag;
  std::vector<double> s(m.points.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < m.points.size(); ++i) {
    s[i] = n.dot(m.points[i] - plane.point);
    lo = std::min(lo, s[i]);
    hi = std::max(hi, s[i]);
    if (std::abs(s[i]) <= snap) {
      m.points[i] -= s[i] * n;  // onto the plane: no sliver triangles
      s[i] = 0;
    }
  }
  if (lo >= 0 || hi <= 0)
    throw InputError(fmt::format("surface '{}': {} misses the surface (all of it lies on one side, signed "
                                 "distances {:.4g} to {:.4g} {})",
                                 mu.file, plane_name, lo / mu.metres_per_unit, hi / mu.metres_per_unit, mu.unit));
  split_along_plane(m, s);

  // Plane edges that separate a triangle on one side from one on the other.
  std::unordered_map<std::uint64_t, std::vector<int>> et;
  for (size_t t = 0; t < m.tris.size(); ++t)
    for (int k = 0; k < 3; ++k) et[edge_key(m.tris[t][k], m.tris[t][(k + 1) % 3])].push_back(static_cast<int>(t));
  auto side = [&](int t) {
    int sg = 0;
    for (int v : m.tris[t]) sg = sg != 0 ? sg : sign_of(s[v]);
    return sg;
  };
  std::vector<std::uint64_t> section_edges;
  for (const auto& [key, list] : et) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    if (s[a] != 0 || s[b] != 0 || list.size() != 2) continue;
    if (side(list[0]) * side(list[1]) < 0) section_edges.push_back(key);
  }
  require_input(!section_edges.empty(),
                fmt::format("surface '{}': {} touches the surface without cutting through it", mu.file, plane_name));
  std::sort(section_edges.begin(), section_edges.end());
  // Sections: connected chains of plane edges (union-find on their points).
  std::map<int, int> parent;
  std::function<int(int)> find = [&](int x) {
    auto it = parent.find(x);
    if (it == parent.end()) return parent[x] = x;
    return it->second == x ? x : it->second = find(it->second);
  };
  for (auto key : section_edges) {
    const int a = find(static_cast<int>(key >> 32)), b = find(static_cast<int>(key & 0xffffffffu));
    if (a != b) parent[a] = b;
  }
  // The section nearest the plane point.
  int best_root = -1;
  double best = std::numeric_limits<double>::infinity();
  for (auto key : section_edges) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    const double d = std::min((m.points[a] - plane.point).norm(), (m.points[b] - plane.point).norm());
    if (d < best) best = d, best_root = find(a);
  }
  std::unordered_map<std::uint64_t, char> barrier;
  Vec3 centroid = Vec3::Zero();
  double length = 0, max_r = 0;
  for (auto key : section_edges) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    if (find(a) != best_root) continue;
    barrier[key] = 1;
    const double l = (m.points[a] - m.points[b]).norm();
    centroid += 0.5 * l * (m.points[a] + m.points[b]);
    length += l;
  }
  centroid /= length;
  for (auto& [key, flag] : barrier) {
    const int a = static_cast<int>(key >> 32);
    max_r = std::max(max_r, (m.points[a] - centroid).norm());
  }
  if ((plane.point - centroid).norm() > max_r)
    throw InputError(fmt::format("surface '{}': the point of {} lies outside the section it cuts (the nearest section "
                                 "is centred at {}, radius {:.3g} {}); put the point inside the vessel",
                                 mu.file, plane_name, format_point(centroid, mu.metres_per_unit, mu.unit),
                                 max_r / mu.metres_per_unit, mu.unit));

  // Keep what the inlet reaches without crossing the section.
  std::vector<char> keep(m.tris.size(), 0);
  std::queue<int> q;
  for (size_t t = 0; t < m.tris.size(); ++t)
    for (int v : m.tris[t])
      if (v == inlet_vertex && !keep[t]) keep[t] = 1, q.push(static_cast<int>(t));
  require_internal(!q.empty(), "clip: the inlet vertex has no triangle");
  while (!q.empty()) {
    const int t = q.front();
    q.pop();
    for (int k = 0; k < 3; ++k) {
      const auto key = edge_key(m.tris[t][k], m.tris[t][(k + 1) % 3]);
      if (barrier.count(key)) continue;
      for (int u : et[key])
        if (!keep[u]) keep[u] = 1, q.push(u);
    }
  }
  ClipReport r;
  r.section_centroid = centroid;
  r.section_diameter = 2 * max_r;
  std::vector<Tri> tris;
  std::vector<int> tags;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    if (keep[t]) {
      tris.push_back(m.tris[t]);
      tags.push_back(m.tags[t]);
    } else {
      ++r.triangles_removed;
    }
  }
  if (r.triangles_removed == 0)
    throw InputError(fmt::format("surface '{}': {} cuts nothing off: the inlet is connected around the section at {}; "
                                 "the plane must separate a branch from the inlet",
                                 mu.file, plane_name, format_point(centroid, mu.metres_per_unit, mu.unit)));
  m.tris.swap(tris);
  m.tags.swap(tags);
  // Renumber, following the inlet vertex.
  std::vector<char> used(m.points.size(), 0);
  for (const Tri& f : m.tris)
    for (int v : f) used[v] = 1;
  int new_inlet = 0;
  for (int i = 0; i < inlet_vertex; ++i) new_inlet += used[i];
  remove_unused_points(m);
  inlet_vertex = new_inlet;
  return r;
}

ClipPlane branch_plane(const TriMesh& m, const Vec3& bifurcation, const Vec3& branch_end, double distance,
                       const MessageUnit& mu) {
  const auto loops = boundary_loops(m, "surface '" + mu.file + "'");
  require_input(!loops.empty(), fmt::format("surface '{}': a branch clip needs open ends, and the surface has none", mu.file));
  double best = std::numeric_limits<double>::infinity();
  Vec3 end = Vec3::Zero();
  for (const Loop& l : loops) {
    const LoopGeometry g = loop_geometry(m, l);
    const double d = (g.centroid - branch_end).norm();
    if (d < best) best = d, end = g.centroid;
  }
  const Vec3 axis = end - bifurcation;
  require_input(axis.norm() > distance,
                fmt::format("surface '{}': the branch clip distance {:.4g} {} is longer than the branch ({:.4g} {} from "
                            "the bifurcation to its open end)",
                            mu.file, distance / mu.metres_per_unit, mu.unit, axis.norm() / mu.metres_per_unit, mu.unit));
  ClipPlane p;
  p.normal = axis.normalized();
  p.point = bifurcation + distance * p.normal;
  return p;
}

}  // namespace pulmo::surface
