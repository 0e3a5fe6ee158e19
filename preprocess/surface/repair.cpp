#include "preprocess/surface/repair.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <functional>
#include <queue>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::surface {
namespace {

// Union of coincident points through a hash grid of cell `tol`.
int merge_coincident_points(TriMesh& m, double tol) {
  if (tol <= 0) return 0;
  struct Key {
    long x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      return static_cast<size_t>(k.x * 73856093L ^ k.y * 19349663L ^ k.z * 83492791L);
    }
  };
  auto key_of = [&](const Vec3& p) {
    return Key{static_cast<long>(std::floor(p.x() / tol)), static_cast<long>(std::floor(p.y() / tol)),
               static_cast<long>(std::floor(p.z() / tol))};
  };
  std::unordered_map<Key, std::vector<int>, Hash> grid;
  std::vector<int> rep(m.points.size());
  int merged = 0;
  // Points in index order: the representative is the lowest index, so the result does
  // not depend on the order of the file beyond which copy's coordinates are kept.
  for (size_t i = 0; i < m.points.size(); ++i) {
    const Key k = key_of(m.points[i]);
    int found = -1;
    for (long dx = -1; dx <= 1 && found < 0; ++dx)
      for (long dy = -1; dy <= 1 && found < 0; ++dy)
        for (long dz = -1; dz <= 1 && found < 0; ++dz) {
          const auto it = grid.find(Key{k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((m.points[j] - m.points[i]).norm() <= tol) {
              found = j;
              break;
            }
        }
    if (found >= 0) {
      rep[i] = found;
      ++merged;
    } else {
      rep[i] = static_cast<int>(i);
      grid[k].push_back(static_cast<int>(i));
    }
  }
  for (Tri& f : m.tris)
    for (int& v : f) v = rep[v];
  return merged;
}

int remove_repeated_point_triangles(TriMesh& m) {
  int removed = 0;
  std::vector<Tri> tris;
  std::vector<int> tags;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    const Tri& f = m.tris[t];
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
      ++removed;
      continue;
    }
    tris.push_back(f);
    tags.push_back(m.tags[t]);
  }
  m.tris.swap(tris);
  m.tags.swap(tags);
  return removed;
}

// Two copies of a triangle: with the same orientation one is kept; with opposite
// orientations they form a zero-thickness fin and both go.
int remove_duplicate_triangles(TriMesh& m) {
  std::map<std::array<int, 3>, std::vector<int>> by_set;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    Tri s = m.tris[t];
    std::sort(s.begin(), s.end());
    by_set[s].push_back(static_cast<int>(t));
  }
  std::vector<char> drop(m.tris.size(), 0);
  int removed = 0;
  auto same_orientation = [&](int a, int b) {
    const Tri& fa = m.tris[a];
    const Tri& fb = m.tris[b];
    for (int k = 0; k < 3; ++k)
      if (fb[k] == fa[0]) return fb[(k + 1) % 3] == fa[1];
    return false;
  };
  for (const auto& [set, list] : by_set) {
    if (list.size() < 2) continue;
    if (list.size() == 2 && !same_orientation(list[0], list[1])) {
      drop[list[0]] = drop[list[1]] = 1;
      removed += 2;
      continue;
    }
    for (size_t i = 1; i < list.size(); ++i) {
      drop[list[i]] = 1;
      ++removed;
    }
  }
  std::vector<Tri> tris;
  std::vector<int> tags;
  for (size_t t = 0; t < m.tris.size(); ++t)
    if (!drop[t]) {
      tris.push_back(m.tris[t]);
      tags.push_back(m.tags[t]);
    }
  m.tris.swap(tris);
  m.tags.swap(tags);
  return removed;
}

bool has_directed(const Tri& f, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (f[k] == a && f[(k + 1) % 3] == b) return true;
  return false;
}

// Undirected edge -> the triangles on it.
std::unordered_map<std::uint64_t, std::vector<int>> edge_triangles(const TriMesh& m) {
  std::unordered_map<std::uint64_t, std::vector<int>> et;
  et.reserve(m.tris.size() * 2);
  for (size_t t = 0; t < m.tris.size(); ++t)
    for (int k = 0; k < 3; ++k)
      et[edge_key(m.tris[t][k], m.tris[t][(k + 1) % 3])].push_back(static_cast<int>(t));
  return et;
}

// A zero-area triangle whose third point lies on its long edge ("cap") becomes two good
// triangles by flipping that edge with the neighbour across it.
void flip_zero_area_triangles(TriMesh& m, double tol, RepairReport& r) {
  const double tiny = tol * tol;
  for (int pass = 0; pass < 3; ++pass) {
    auto et = edge_triangles(m);
    bool changed = false;
    for (size_t t = 0; t < m.tris.size(); ++t) {
      if (triangle_area(m, static_cast<int>(t)) > tiny) continue;
      const Tri f = m.tris[t];
      int kl = 0;  // the long edge f[kl] -> f[kl+1]
      double best = -1;
      for (int k = 0; k < 3; ++k) {
        const double l = (m.points[f[k]] - m.points[f[(k + 1) % 3]]).norm();
        if (l > best) best = l, kl = k;
      }
      const int a = f[kl], b = f[(kl + 1) % 3], c = f[(kl + 2) % 3];
      const auto& list = et[edge_key(a, b)];
      if (list.size() != 2) continue;
      const int u = list[0] == static_cast<int>(t) ? list[1] : list[0];
      const Tri g = m.tris[u];
      if (!has_directed(g, b, a)) continue;
      int d = -1;
      for (int k = 0; k < 3; ++k)
        if (g[k] != a && g[k] != b) d = g[k];
      if (d < 0 || et.count(edge_key(c, d))) continue;
      m.tris[t] = {a, d, c};
      m.tris[u] = {d, b, c};
      et = edge_triangles(m);
      changed = true;
      ++r.zero_area_flipped;
    }
    if (!changed) break;
  }
  for (size_t t = 0; t < m.tris.size(); ++t)
    if (triangle_area(m, static_cast<int>(t)) <= tiny) ++r.zero_area_left;
}

// Connected components through shared edges.
std::vector<int> triangle_components(const TriMesh& m, int& count) {
  const auto et = edge_triangles(m);
  std::vector<int> comp(m.tris.size(), -1);
  count = 0;
  for (size_t s = 0; s < m.tris.size(); ++s) {
    if (comp[s] >= 0) continue;
    std::queue<int> q;
    q.push(static_cast<int>(s));
    comp[s] = count;
    while (!q.empty()) {
      const int t = q.front();
      q.pop();
      for (int k = 0; k < 3; ++k)
        for (int u : et.at(edge_key(m.tris[t][k], m.tris[t][(k + 1) % 3])))
          if (comp[u] < 0) comp[u] = count, q.push(u);
    }
    ++count;
  }
  return comp;
}

int keep_largest_component(TriMesh& m) {
  int count = 0;
  const auto comp = triangle_components(m, count);
  if (count <= 1) return 0;
  std::vector<double> area(count, 0.0);
  for (size_t t = 0; t < m.tris.size(); ++t) area[comp[t]] += triangle_area(m, static_cast<int>(t));
  const int keep = static_cast<int>(std::max_element(area.begin(), area.end()) - area.begin());
  std::vector<Tri> tris;
  std::vector<int> tags;
  for (size_t t = 0; t < m.tris.size(); ++t)
    if (comp[t] == keep) tris.push_back(m.tris[t]), tags.push_back(m.tags[t]);
  m.tris.swap(tris);
  m.tags.swap(tags);
  return count - 1;
}

// Breadth-first orientation of each component; the minority is the one flipped, so the
// count reported is what was wrong, whichever triangle the search started from.
int orient_consistently(TriMesh& m, const MessageUnit& mu) {
  const auto et = edge_triangles(m);
  std::vector<int> flip(m.tris.size(), -1);
  int flipped = 0;
  for (size_t s = 0; s < m.tris.size(); ++s) {
    if (flip[s] >= 0) continue;
    std::vector<int> members;
    std::queue<int> q;
    q.push(static_cast<int>(s));
    flip[s] = 0;
    while (!q.empty()) {
      const int t = q.front();
      q.pop();
      members.push_back(t);
      for (int k = 0; k < 3; ++k) {
        int a = m.tris[t][k], b = m.tris[t][(k + 1) % 3];
        if (flip[t]) std::swap(a, b);  // the edge as t will be after its flip
        for (int u : et.at(edge_key(a, b))) {
          if (u == t) continue;
          // u agrees when it holds b -> a once its own flip is applied.
          const bool u_needs = has_directed(m.tris[u], a, b);
          if (flip[u] < 0) {
            flip[u] = u_needs ? 1 : 0;
            q.push(u);
          } else if ((flip[u] == 1) != u_needs) {
            const Vec3 where = 0.5 * (m.points[a] + m.points[b]);
            throw InputError(fmt::format("surface '{}' cannot be oriented consistently (a Moebius-like twist) near {}",
                                         mu.file, format_point(where, mu.metres_per_unit, mu.unit)));
          }
        }
      }
    }
    int n_flip = 0;
    for (int t : members) n_flip += flip[t];
    const bool invert = 2 * n_flip > static_cast<int>(members.size());
    for (int t : members) {
      const bool f = (flip[t] == 1) != invert;
      flip[t] = f ? 1 : 0;
    }
    flipped += invert ? static_cast<int>(members.size()) - n_flip : n_flip;
  }
  for (size_t t = 0; t < m.tris.size(); ++t)
    if (flip[t] == 1) std::swap(m.tris[t][1], m.tris[t][2]);
  return flipped;
}

}  // namespace

void require_manifold(const TriMesh& m, const MessageUnit& mu, const std::string& when) {
  const auto et = edge_triangles(m);
  int bad = 0;
  Vec3 first = Vec3::Zero();
  std::uint64_t first_key = ~0ull;
  for (const auto& [key, list] : et)
    if (list.size() > 2) {
      ++bad;
      if (key < first_key) {
        first_key = key;
        const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
        first = 0.5 * (m.points[a] + m.points[b]);
      }
    }
  if (bad > 0)
    throw InputError(fmt::format("surface '{}' is not manifold{}: {} edge(s) shared by more than two triangles, "
                                 "one at {}; fix the segmentation there",
                                 mu.file, when, bad, format_point(first, mu.metres_per_unit, mu.unit)));
  // A vertex whose triangles form more than one fan joins two sheets at a point.
  std::vector<std::vector<int>> vt(m.points.size());
  for (size_t t = 0; t < m.tris.size(); ++t)
    for (int v : m.tris[t]) vt[v].push_back(static_cast<int>(t));
  for (size_t v = 0; v < vt.size(); ++v) {
    if (vt[v].size() < 2) continue;
    // Union the triangles around v that share an edge through v.
    std::map<int, int> parent;
    for (int t : vt[v]) parent[t] = t;
    std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
    for (int t : vt[v])
      for (int k = 0; k < 3; ++k) {
        const int w = m.tris[t][k];
        if (w == static_cast<int>(v)) continue;
        for (int u : et.at(edge_key(static_cast<int>(v), w))) parent[find(u)] = find(t);
      }
    std::set<int> roots;
    for (int t : vt[v]) roots.insert(find(t));
    if (roots.size() > 1)
      throw InputError(fmt::format("surface '{}' is not manifold{}: two sheets touch at the single point {}; "
                                   "fix the segmentation there",
                                   mu.file, when, format_point(m.points[v], mu.metres_per_unit, mu.unit)));
  }
}

RepairReport repair_surface(TriMesh& m, double tolerance_rel, bool keep_all_components,
                            const MessageUnit& mu) {
  RepairReport r;
  if (m.tris.empty()) throw InputError(fmt::format("surface '{}' has no triangles", mu.file));
  r.merge_tolerance = tolerance_rel * bounding_box_size(m).norm();
  r.merged_points = merge_coincident_points(m, r.merge_tolerance);
  r.degenerate_removed = remove_repeated_point_triangles(m);
  r.duplicate_removed = remove_duplicate_triangles(m);
  require_manifold(m, mu, "");
  if (!keep_all_components) r.components_dropped = keep_largest_component(m);
  remove_unused_points(m);
  if (m.tris.empty()) throw InputError(fmt::format("surface '{}' has no valid triangles", mu.file));
  r.orientation_flipped = orient_consistently(m, mu);
  flip_zero_area_triangles(m, r.merge_tolerance, r);
  // Outward: the volume with open ends closed by fans must be positive.
  const auto loops = boundary_loops(m, "surface '" + mu.file + "'");
  if (enclosed_volume(m, loops) < 0) {
    for (Tri& f : m.tris) std::swap(f[1], f[2]);
    r.turned_outward = true;
  }
  return r;
}

}  // namespace pulmo::surface
