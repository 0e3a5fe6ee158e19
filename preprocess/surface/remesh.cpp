#include "preprocess/surface/remesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"

namespace pulmo::surface {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using V = Mesh::Vertex_index;
using H = Mesh::Halfedge_index;
using E = Mesh::Edge_index;
using F = Mesh::Face_index;
using Triangles = std::vector<K::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<K, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

Vec3 vec(const Point& p) { return Vec3(p.x(), p.y(), p.z()); }
Point pt(const Vec3& v) { return Point(v.x(), v.y(), v.z()); }

// One patch of the input (the wall, or one cap) for projection.
struct Patch {
  Triangles triangles;
  std::vector<int> source;  // input triangle of each
  std::unique_ptr<Tree> tree;
  void build() {
    tree = std::make_unique<Tree>(triangles.begin(), triangles.end());
    tree->accelerate_distance_queries();
  }
};

// A cap rim of the input as segments, and its length.
struct Rim {
  std::vector<std::pair<Vec3, Vec3>> segments;
  double perimeter = 0;
};

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return a + t * d;
}

class Remesher {
 public:
  Remesher(const TriMesh& input, const RemeshOptions& o) : in_(input), opt_(o) {
    build_reference();
    build_mesh();
  }

  TriMesh run() {
    log::Progress progress("remeshing", opt_.iterations);
    for (int it = 0; it < opt_.iterations; ++it) {
      split_long_edges();
      collapse_short_edges();
      flip_edges();
      relax_tangentially();
      project_and_size();
      if (opt_.show_progress) progress.step();
    }
    flip_for_quality();
    progress.finish();
    return to_trimesh();
  }

 private:
  // ---- reference: the input patches, rims and sizing ----
  void build_reference() {
    for (size_t t = 0; t < in_.tris.size(); ++t) {
      const Tri& f = in_.tris[t];
      Patch& p = patches_[in_.tags[t]];
      p.triangles.emplace_back(pt(in_.points[f[0]]), pt(in_.points[f[1]]), pt(in_.points[f[2]]));
      p.source.push_back(static_cast<int>(t));
      if (!opt_.sizing) {
        all_.triangles.push_back(p.triangles.back());
        all_.source.push_back(static_cast<int>(t));
      }
    }
    for (auto& [tag, p] : patches_) p.build();
    if (!opt_.sizing) {
      require_internal(in_.has_sizing(), "remesh: array sizing without a sizing array");
      all_.build();
    }
    // Rims: edges whose two triangles have different tags, kept by the cap's tag.
    std::map<std::uint64_t, std::vector<int>> et;
    for (size_t t = 0; t < in_.tris.size(); ++t)
      for (int k = 0; k < 3; ++k) et[edge_key(in_.tris[t][k], in_.tris[t][(k + 1) % 3])].push_back(static_cast<int>(t));
    for (const auto& [key, list] : et) {
      if (list.size() != 2 || in_.tags[list[0]] == in_.tags[list[1]]) continue;
      const int cap = std::max(in_.tags[list[0]], in_.tags[list[1]]);
      const Vec3 a = in_.points[key >> 32], b = in_.points[key & 0xffffffffu];
      Rim& r = rims_[cap];
      r.segments.emplace_back(a, b);
      r.perimeter += (b - a).norm();
    }
  }

  double target_at(const Vec3& x, int cap) const {
    double h;
    if (opt_.sizing) {
      h = opt_.sizing(x);
    } else {
      // Barycentric interpolation of the input's point array at the closest point.
      const auto [q, id] = all_.tree->closest_point_and_primitive(pt(x));
      const int t = all_.source[static_cast<size_t>(id - all_.triangles.begin())];
      const Tri& f = in_.tris[t];
      const Vec3 a = in_.points[f[0]], b = in_.points[f[1]], c = in_.points[f[2]], p = vec(q);
      const Vec3 n = (b - a).cross(c - a);
      const double n2 = n.squaredNorm();
      double wa = 1.0 / 3, wb = 1.0 / 3, wc = 1.0 / 3;
      if (n2 > 0) {
        wa = (c - b).cross(p - b).dot(n) / n2;
        wb = (a - c).cross(p - c).dot(n) / n2;
        wc = 1 - wa - wb;
      }
      h = wa * in_.sizing[f[0]] + wb * in_.sizing[f[1]] + wc * in_.sizing[f[2]];
    }
    if (!(h > 0) || !std::isfinite(h))
      throw InputError(fmt::format("the target edge length is {} m at ({:.4g}, {:.4g}, {:.4g}) m: it must be positive",
                                   h, x.x(), x.y(), x.z()));
    if (cap >= tag_inlet) {
      const auto it = rims_.find(cap);
      if (it != rims_.end()) h = std::min(h, it->second.perimeter / opt_.min_rim_edges);
    }
    return h;
  }

  // ---- the working mesh ----
  void build_mesh() {
    std::vector<V> vs;
    for (const Vec3& p : in_.points) vs.push_back(sm_.add_vertex(pt(p)));
    tag_ = sm_.add_property_map<F, int>("f:tag", 0).first;
    h_ = sm_.add_property_map<V, double>("v:h", 0.0).first;
    for (size_t t = 0; t < in_.tris.size(); ++t) {
      const Tri& f = in_.tris[t];
      const F face = sm_.add_face(vs[f[0]], vs[f[1]], vs[f[2]]);
      require_internal(face != Mesh::null_face(), "remesh: the capped surface is not manifold");
      tag_[face] = in_.tags[t];
    }
    for (V v : sm_.vertices()) require_internal(!sm_.is_border(v), "remesh: the capped surface has a hole");
    for (V v : sm_.vertices()) h_[v] = target_at(vec(sm_.point(v)), cap_of(v));
  }

  bool is_rim(H h) const { return tag_[sm_.face(h)] != tag_[sm_.face(sm_.opposite(h))]; }
  bool is_rim(V v) const {
    for (H h : CGAL::halfedges_around_target(v, sm_))
      if (is_rim(h)) return true;
    return false;
  }
  // The cap a point belongs to (rim or inside), or tag_wall.
  int cap_of(V v) const {
    int cap = tag_wall;
    for (F f : CGAL::faces_around_target(sm_.halfedge(v), sm_))
      if (f != Mesh::null_face()) cap = std::max(cap, tag_[f]);
    return cap;
  }
  int patch_of(V v) const { return tag_[sm_.face(sm_.halfedge(v))]; }
  double length(H h) const { return std::sqrt(CGAL::squared_distance(sm_.point(sm_.source(h)), sm_.point(sm_.target(h)))); }
  double target(H h) const { return 0.5 * (h_[sm_.source(h)] + h_[sm_.target(h)]); }

  void split_long_edges() {
    for (int pass = 0; pass < 20; ++pass) {
      std::vector<H> todo;
      for (E e : sm_.edges()) {
        const H h = sm_.halfedge(e);
        if (length(h) > 4.0 / 3.0 * target(h)) todo.push_back(h);
      }
      if (todo.empty()) return;
      for (H h : todo) split(h);
    }
  }

  void split(H h) {
    const int t1 = tag_[sm_.face(h)], t2 = tag_[sm_.face(sm_.opposite(h))];
    const V a = sm_.source(h), b = sm_.target(h);
    const Point mid = CGAL::midpoint(sm_.point(a), sm_.point(b));
    const double hmid = 0.5 * (h_[a] + h_[b]);
    const H hnew = CGAL::Euler::split_edge(h, sm_);
    const V v = sm_.target(hnew);
    sm_.point(v) = mid;
    h_[v] = hmid;
    const H r1 = CGAL::Euler::split_face(hnew, sm_.next(h), sm_);
    tag_[sm_.face(r1)] = t1;
    tag_[sm_.face(sm_.opposite(r1))] = t1;
    const H oh = sm_.opposite(h), ohnew = sm_.opposite(hnew);
    const H r2 = CGAL::Euler::split_face(oh, sm_.next(ohnew), sm_);
    tag_[sm_.face(r2)] = t2;
    tag_[sm_.face(sm_.opposite(r2))] = t2;
  }

  int rim_points(int cap) const {
    const auto it = rim_count_.find(cap);
    return it == rim_count_.end() ? 0 : it->second;
  }

  void count_rim_points() {
    rim_count_.clear();
    for (V v : sm_.vertices())
      if (is_rim(v)) rim_count_[cap_of(v)]++;
  }

  // Would moving a and b to x fold or flatten a triangle around them?
  bool collapse_keeps_triangles(V a, V b, const Vec3& x, bool onto_rim) const {
    for (V end : {a, b})
      for (H h : CGAL::halfedges_around_target(end, sm_)) {
        const V p = sm_.source(h), q = sm_.target(sm_.next(h));  // the other two corners
        if (p == a || p == b || q == a || q == b) continue;    // a face that disappears
        const Vec3 vp = vec(sm_.point(p)), vq = vec(sm_.point(q)), ve = vec(sm_.point(end));
        const Vec3 before = (vp - ve).cross(vq - ve);
        const Vec3 after = (vp - x).cross(vq - x);
        if (after.dot(before) <= 0.2 * before.norm() * after.norm()) return false;
        // No sliver: a collapse onto a rim next to a chord would make one.
        if (onto_rim && quality(x, vp, vq) < std::min(0.3, quality(ve, vp, vq))) return false;
      }
    return true;
  }

  void collapse_short_edges() {
    count_rim_points();
    std::vector<E> edges(sm_.edges().begin(), sm_.edges().end());
    for (E e : edges) {
      if (sm_.is_removed(e)) continue;
      H h = sm_.halfedge(e);
      if (length(h) >= 0.8 * target(h)) continue;
      const V a = sm_.source(h), b = sm_.target(h);
      const bool rim_edge = is_rim(h), ra = is_rim(a), rb = is_rim(b);
      Vec3 x;
      int rim_cap = -1;
      if (rim_edge) {
        rim_cap = cap_of(a);
        if (rim_points(rim_cap) <= opt_.min_rim_edges) continue;
        x = project_on_rim(0.5 * (vec(sm_.point(a)) + vec(sm_.point(b))), rim_cap);
      } else if (ra && rb) {
        continue;  // a chord between two rim points
      } else if (ra) {
        x = vec(sm_.point(a));
      } else if (rb) {
        x = vec(sm_.point(b));
      } else {
        x = 0.5 * (vec(sm_.point(a)) + vec(sm_.point(b)));
      }
      const double hx = 0.5 * (h_[a] + h_[b]);
      bool too_long = false;
      for (V end : {a, b})
        for (V w : CGAL::vertices_around_target(sm_.halfedge(end), sm_)) {
          if (w == a || w == b) continue;
          if ((vec(sm_.point(w)) - x).norm() > 4.0 / 3.0 * 0.5 * (hx + h_[w])) too_long = true;
        }
      if (too_long) continue;
      if (!CGAL::Euler::does_satisfy_link_condition(e, sm_)) continue;
      if (!collapse_keeps_triangles(a, b, x, !rim_edge && (ra || rb))) continue;
      // The two points opposite the edge lose an edge each: keep them at valence 3 or more.
      if (sm_.degree(sm_.target(sm_.next(h))) <= 3 || sm_.degree(sm_.target(sm_.next(sm_.opposite(h)))) <= 3) continue;
      const V kept = CGAL::Euler::collapse_edge(e, sm_);
      sm_.point(kept) = pt(x);
      h_[kept] = hx;
      if (rim_edge) rim_count_[rim_cap]--;
    }
    sm_.collect_garbage();
  }

  void flip_edges() {
    auto deviation = [](int val) { return (val - 6) * (val - 6); };
    for (E e : sm_.edges()) {
      const H h = sm_.halfedge(e);
      if (is_rim(h)) continue;
      const H o = sm_.opposite(h);
      const V a = sm_.source(h), b = sm_.target(h), c = sm_.target(sm_.next(h)), d = sm_.target(sm_.next(o));
      if (c == d || sm_.halfedge(c, d) != Mesh::null_halfedge()) continue;
      const int va = static_cast<int>(sm_.degree(a)), vb = static_cast<int>(sm_.degree(b));
      const int vc = static_cast<int>(sm_.degree(c)), vd = static_cast<int>(sm_.degree(d));
      if (va <= 3 || vb <= 3) continue;
      const int before = deviation(va) + deviation(vb) + deviation(vc) + deviation(vd);
      const int after = deviation(va - 1) + deviation(vb - 1) + deviation(vc + 1) + deviation(vd + 1);
      if (after >= before) continue;
      const Vec3 pa = vec(sm_.point(a)), pb = vec(sm_.point(b)), pc = vec(sm_.point(c)), pd = vec(sm_.point(d));
      const Vec3 n1 = (pb - pa).cross(pc - pa), n2 = (pa - pb).cross(pd - pb);
      const Vec3 n3 = (pa - pc).cross(pd - pc).normalized();  // new triangle (c, a, d)
      const Vec3 n4 = (pb - pd).cross(pc - pd).normalized();  // new triangle (d, b, c)
      const Vec3 u1 = n1.normalized(), u2 = n2.normalized();
      const Vec3 avg = (u1 + u2).normalized();
      if (n3.dot(avg) <= 0.2 || n4.dot(avg) <= 0.2) continue;
      if (n3.dot(n4) < std::min(u1.dot(u2), 0.94)) continue;  // no worse than 20 degrees
      CGAL::Euler::flip_edge(h, sm_);
    }
  }

  static double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double l2 = (a - b).squaredNorm() + (b - c).squaredNorm() + (c - a).squaredNorm();
    return l2 > 0 ? 2 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / l2 : 0.0;
  }

  // Flips that raise the worse of the two triangles' quality (Delaunay-like), for the
  // slivers the valence rule leaves, e.g. beside a rim.
  void flip_for_quality() {
    for (E e : sm_.edges()) {
      const H h = sm_.halfedge(e);
      if (is_rim(h)) continue;
      const H o = sm_.opposite(h);
      const V a = sm_.source(h), b = sm_.target(h), c = sm_.target(sm_.next(h)), d = sm_.target(sm_.next(o));
      if (c == d || sm_.halfedge(c, d) != Mesh::null_halfedge()) continue;
      if (sm_.degree(a) <= 3 || sm_.degree(b) <= 3) continue;
      const Vec3 pa = vec(sm_.point(a)), pb = vec(sm_.point(b)), pc = vec(sm_.point(c)), pd = vec(sm_.point(d));
      const double before = std::min(quality(pa, pb, pc), quality(pb, pa, pd));
      const double after = std::min(quality(pc, pa, pd), quality(pd, pb, pc));
      if (after <= before + 0.05) continue;
      const Vec3 u1 = (pb - pa).cross(pc - pa).normalized(), u2 = (pa - pb).cross(pd - pb).normalized();
      const Vec3 n3 = (pa - pc).cross(pd - pc).normalized(), n4 = (pb - pd).cross(pc - pd).normalized();
      const Vec3 avg = (u1 + u2).normalized();
      if (n3.dot(avg) <= 0.5 || n4.dot(avg) <= 0.5) continue;
      if (n3.dot(n4) < std::min(u1.dot(u2), 0.94)) continue;
      CGAL::Euler::flip_edge(h, sm_);
    }
  }

  Vec3 vertex_normal(V v) const {
    Vec3 n = Vec3::Zero();
    for (H h : CGAL::halfedges_around_target(v, sm_)) {
      const Vec3 p = vec(sm_.point(v)), q = vec(sm_.point(sm_.target(sm_.next(h)))), r = vec(sm_.point(sm_.source(h)));
      n += (q - p).cross(r - p);
    }
    return n.normalized();
  }

  void relax_tangentially() {
    std::vector<std::pair<V, Vec3>> moves;
    for (V v : sm_.vertices()) {
      const Vec3 p = vec(sm_.point(v));
      if (is_rim(v)) {
        std::vector<Vec3> along;
        for (H h : CGAL::halfedges_around_target(v, sm_))
          if (is_rim(h)) along.push_back(vec(sm_.point(sm_.source(h))));
        if (along.size() != 2) continue;
        const Vec3 t = (along[1] - along[0]).normalized();
        const Vec3 q = 0.5 * (along[0] + along[1]);
        moves.emplace_back(v, p + t * t.dot(q - p));
        continue;
      }
      // Centroid of the one-ring triangles' centres, weighted by area and by the inverse
      // square target (Dunyach et al.): points drift towards where the mesh is finer.
      Vec3 q = Vec3::Zero();
      double w = 0;
      for (H h : CGAL::halfedges_around_target(v, sm_)) {
        const V b = sm_.source(h), c = sm_.target(sm_.next(h));
        const Vec3 pb = vec(sm_.point(b)), pc = vec(sm_.point(c));
        const double area = 0.5 * (pb - p).cross(pc - p).norm();
        const double hc = (h_[v] + h_[b] + h_[c]) / 3.0;
        const double wt = area / (hc * hc);
        q += wt * (p + pb + pc) / 3.0;
        w += wt;
      }
      if (w <= 0) continue;
      q /= w;
      const Vec3 n = vertex_normal(v);
      moves.emplace_back(v, q - n * n.dot(q - p));
    }
    for (const auto& [v, x] : moves) sm_.point(v) = pt(x);
  }

  Vec3 project_on_rim(const Vec3& x, int cap) const {
    const auto it = rims_.find(cap);
    require_internal(it != rims_.end(), "remesh: a rim point without a rim");
    Vec3 best = x;
    double best_d = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : it->second.segments) {
      const Vec3 c = closest_on_segment(x, a, b);
      const double d = (c - x).squaredNorm();
      if (d < best_d) best_d = d, best = c;
    }
    return best;
  }

  void project_and_size() {
    for (V v : sm_.vertices()) {
      const Vec3 x = vec(sm_.point(v));
      const int cap = cap_of(v);
      Vec3 y;
      if (is_rim(v)) {
        y = project_on_rim(x, cap);
      } else {
        const auto it = patches_.find(patch_of(v));
        require_internal(it != patches_.end(), "remesh: a point in no patch");
        y = vec(it->second.tree->closest_point(pt(x)));
      }
      sm_.point(v) = pt(y);
      h_[v] = target_at(y, cap);
    }
  }

  TriMesh to_trimesh() {
    sm_.collect_garbage();
    TriMesh out;
    std::map<V, int> id;
    for (V v : sm_.vertices()) {
      id[v] = static_cast<int>(out.points.size());
      out.points.push_back(vec(sm_.point(v)));
      out.sizing.push_back(h_[v]);
    }
    for (F f : sm_.faces()) {
      Tri t;
      int k = 0;
      for (V v : CGAL::vertices_around_face(sm_.halfedge(f), sm_)) t[k++] = id[v];
      out.tris.push_back(t);
      out.tags.push_back(tag_[f]);
    }
    return out;
  }

  const TriMesh& in_;
  RemeshOptions opt_;
  std::map<int, Patch> patches_;
  Patch all_;
  std::map<int, Rim> rims_;
  std::map<int, int> rim_count_;
  Mesh sm_;
  Mesh::Property_map<F, int> tag_;
  Mesh::Property_map<V, double> h_;
};

}  // namespace

TriMesh remesh(const TriMesh& input, const RemeshOptions& options) {
  Remesher r(input, options);
  return r.run();
}

}  // namespace pulmo::surface
