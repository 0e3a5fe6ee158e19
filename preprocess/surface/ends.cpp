#include "preprocess/surface/ends.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <unordered_set>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"

namespace pulmo::surface {
namespace {

// Orthonormal (u, v) with u x v = n.
void plane_basis(const Vec3& n, Vec3& u, Vec3& v) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  u = n.cross(a).normalized();
  v = n.cross(u);
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& d) {
  const double d1 = cross2(a, b, c), d2 = cross2(a, b, d), d3 = cross2(c, d, a), d4 = cross2(c, d, b);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

bool simple_polygon(const std::vector<Eigen::Vector2d>& p) {
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segments_cross(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])) return false;
    }
  return true;
}

// Ear clipping of a counter-clockwise simple polygon; false if it gets stuck.
// `is_edge(i, j)`: the mesh already joins rim points i and j (a wall triangle with three
// rim points); such a diagonal would give an edge three triangles.
bool ear_clip(const std::vector<Eigen::Vector2d>& p, const std::function<bool(int, int)>& is_edge,
              std::vector<std::array<int, 3>>& out) {
  std::vector<int> idx(p.size());
  std::iota(idx.begin(), idx.end(), 0);
  size_t guard = 0;
  while (idx.size() > 3) {
    if (++guard > 4 * p.size() * p.size()) return false;
    // Choose the best ear (largest minimum angle proxy) for rounder cap triangles.
    int best = -1;
    double best_q = -1;
    const size_t n = idx.size();
    for (size_t i = 0; i < n; ++i) {
      const int a = idx[(i + n - 1) % n], b = idx[i], c = idx[(i + 1) % n];
      const double area2 = cross2(p[a], p[b], p[c]);
      if (area2 <= 0 || is_edge(a, c)) continue;
      bool inside = false;
      for (size_t j = 0; j < n && !inside; ++j) {
        const int d = idx[j];
        if (d == a || d == b || d == c) continue;
        inside = cross2(p[a], p[b], p[d]) >= 0 && cross2(p[b], p[c], p[d]) >= 0 && cross2(p[c], p[a], p[d]) >= 0;
      }
      if (inside) continue;
      const double l2 = (p[a] - p[b]).squaredNorm() + (p[b] - p[c]).squaredNorm() + (p[c] - p[a]).squaredNorm();
      const double q = 2 * std::sqrt(3.0) * area2 / l2;
      if (q > best_q) best_q = q, best = static_cast<int>(i);
    }
    if (best < 0) return false;
    const size_t i = static_cast<size_t>(best);
    out.push_back({idx[(i + n - 1) % n], idx[i], idx[(i + 1) % n]});
    idx.erase(idx.begin() + best);
  }
  if (cross2(p[idx[0]], p[idx[1]], p[idx[2]]) <= 0) return false;
  if (p.size() > 3 && (is_edge(idx[0], idx[1]) || is_edge(idx[1], idx[2]) || is_edge(idx[2], idx[0]))) return false;
  out.push_back({idx[0], idx[1], idx[2]});
  return true;
}

}  // namespace

bool outlet_before(const LoopGeometry& a, const LoopGeometry& b) {
  const double tol = 1e-6 * std::max(a.area, b.area);
  if (std::abs(a.area - b.area) > tol) return a.area > b.area;
  for (int k = 0; k < 3; ++k) {
    const double ta = a.centroid[k], tb = b.centroid[k];
    if (std::abs(ta - tb) > 1e-9 * (1 + std::abs(ta))) return ta < tb;
  }
  return false;
}

int choose_inlet(const std::vector<LoopGeometry>& ends, const std::optional<Vec3>& inlet_point) {
  require_internal(!ends.empty(), "choose_inlet without ends");
  int best = 0;
  for (size_t i = 1; i < ends.size(); ++i) {
    const bool better = inlet_point ? (ends[i].centroid - *inlet_point).norm() < (ends[best].centroid - *inlet_point).norm()
                                    : outlet_before(ends[i], ends[best]);
    if (better) best = static_cast<int>(i);
  }
  return best;
}

Loop extend_end(TriMesh& m, const Loop& loop, double length) {
  const LoopGeometry g = loop_geometry(m, loop);
  const size_t n = loop.vertices.size();
  const double spacing = g.perimeter / static_cast<double>(n);
  const int rings = std::max(1, static_cast<int>(std::ceil(length / spacing)));
  std::vector<int> prev = loop.vertices;
  for (int k = 1; k <= rings; ++k) {
    const double f = static_cast<double>(k) / rings;
    const double w = std::min(1.0, 2.0 * f);  // planar from half the extension on
    std::vector<int> ring(n);
    for (size_t i = 0; i < n; ++i) {
      const Vec3& x = m.points[loop.vertices[i]];
      const Vec3 flat = x - (x - g.centroid).dot(g.normal) * g.normal;
      m.points.push_back((1 - w) * x + w * flat + f * length * g.normal);
      if (m.has_sizing()) m.sizing.push_back(m.sizing[loop.vertices[i]]);
      ring[i] = static_cast<int>(m.points.size()) - 1;
    }
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (i + 1) % n;
      // The boundary runs prev[i] -> prev[j] in its triangle: the strip runs against it.
      m.tris.push_back({prev[j], prev[i], ring[i]});
      m.tris.push_back({prev[j], ring[i], ring[j]});
      m.tags.push_back(tag_wall);
      m.tags.push_back(tag_wall);
    }
    prev = ring;
  }
  Loop out;
  out.vertices = prev;
  return out;
}

std::vector<CapInfo> cap_and_tag(TriMesh& m, const TagRule& rule, const MessageUnit& mu) {
  const auto loops = boundary_loops(m, "surface '" + mu.file + "'");
  std::vector<LoopGeometry> geo;
  for (const Loop& l : loops) geo.push_back(loop_geometry(m, l));
  require_input(loops.size() >= 2, fmt::format("surface '{}' has {} open end(s) after clipping: capping needs an inlet "
                                               "and at least one outlet", mu.file, loops.size()));
  // Tag order: inlet, listed outlets, the rest by the area rule.
  std::vector<int> order;
  std::vector<char> taken(loops.size(), 0);
  const int inlet = choose_inlet(geo, rule.inlet_point);
  order.push_back(inlet);
  taken[inlet] = 1;
  for (const Vec3& p : rule.outlet_points) {
    int best = -1;
    for (size_t i = 0; i < loops.size(); ++i)
      if (!taken[i] && (best < 0 || (geo[i].centroid - p).norm() < (geo[best].centroid - p).norm()))
        best = static_cast<int>(i);
    require_input(best >= 0, fmt::format("surface '{}': more outlet points than open ends", mu.file));
    order.push_back(best);
    taken[best] = 1;
  }
  std::vector<int> rest;
  for (size_t i = 0; i < loops.size(); ++i)
    if (!taken[i]) rest.push_back(static_cast<int>(i));
  std::sort(rest.begin(), rest.end(), [&](int a, int b) { return outlet_before(geo[a], geo[b]); });
  order.insert(order.end(), rest.begin(), rest.end());

  std::fill(m.tags.begin(), m.tags.end(), tag_wall);
  std::vector<CapInfo> caps;
  for (size_t k = 0; k < order.size(); ++k) {
    const Loop& loop = loops[order[k]];
    const LoopGeometry& g = geo[order[k]];
    const int tag = tag_inlet + static_cast<int>(k);
    // The cap runs against the boundary halfedges: reverse the rim.
    std::vector<int> rim(loop.vertices.rbegin(), loop.vertices.rend());
    Vec3 u, v;
    plane_basis(g.normal, u, v);
    std::vector<Eigen::Vector2d> p2;
    for (int id : rim) {
      const Vec3 d = m.points[id] - g.centroid;
      p2.emplace_back(d.dot(u), d.dot(v));
    }
    // Existing edges between rim points (rim edges themselves are consecutive, allowed).
    std::unordered_set<std::uint64_t> rim_chords;
    {
      std::unordered_set<int> on_rim(rim.begin(), rim.end());
      for (const Tri& f : m.tris)
        for (int e = 0; e < 3; ++e)
          if (on_rim.count(f[e]) && on_rim.count(f[(e + 1) % 3])) rim_chords.insert(edge_key(f[e], f[(e + 1) % 3]));
    }
    const size_t nr = rim.size();
    auto is_edge = [&](int i, int j) {
      const size_t d = static_cast<size_t>(std::abs(i - j));
      if (d == 1 || d == nr - 1) return false;  // along the rim
      return rim_chords.count(edge_key(rim[i], rim[j])) > 0;
    };
    std::vector<std::array<int, 3>> tri2;
    const bool clipped = simple_polygon(p2) && ear_clip(p2, is_edge, tri2);
    if (!clipped)
      log::info("pulmo-surface: the rim of an open end does not project to a simple polygon: capped with a centre fan");
    const size_t first = m.tris.size();
    if (clipped) {
      for (const auto& t : tri2) m.tris.push_back({rim[t[0]], rim[t[1]], rim[t[2]]});
    } else {

      m.points.push_back(g.centroid);
      if (m.has_sizing()) {
        double mean = 0;
        for (int id : rim) mean += m.sizing[id];
        m.sizing.push_back(mean / static_cast<double>(rim.size()));
      }
      const int c = static_cast<int>(m.points.size()) - 1;
      for (size_t i = 0; i < rim.size(); ++i) m.tris.push_back({c, rim[i], rim[(i + 1) % rim.size()]});
    }
    m.tags.resize(m.tris.size(), tag);
    CapInfo cap;
    cap.tag = tag;
    cap.normal = g.normal;
    cap.diameter = g.diameter;
    cap.rim_points = static_cast<int>(rim.size());
    Vec3 c = Vec3::Zero();
    for (size_t t = first; t < m.tris.size(); ++t) {
      const double a = triangle_area(m, static_cast<int>(t));
      const Tri& f = m.tris[t];
      cap.area += a;
      c += a * (m.points[f[0]] + m.points[f[1]] + m.points[f[2]]) / 3.0;
    }
    cap.centroid = c / cap.area;
    if (k == 0) {
      cap.name = "inlet";
    } else {
      const size_t j = k - 1;
      const std::string given = j < rule.outlet_names.size() ? rule.outlet_names[j] : std::to_string(k);
      cap.name = given.rfind("outlet", 0) == 0 ? given : "outlet_" + given;
    }
    caps.push_back(cap);
  }
  return caps;
}

std::map<int, std::string> boundary_names_of(const std::vector<CapInfo>& caps) {
  std::map<int, std::string> names{{tag_wall, "wall"}};
  for (const CapInfo& c : caps) names[c.tag] = c.name;
  return names;
}

}  // namespace pulmo::surface
