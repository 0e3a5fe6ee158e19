#include "preprocess/landmarks/sections.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"

namespace pulmo::landmarks {

SurfaceCutter::SurfaceCutter(vtkPolyData* closed) {
  x_.resize(size_t(closed->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < closed->GetNumberOfPoints(); ++i) closed->GetPoint(i, x_[size_t(i)].data());
  vtkCellArray* polys = closed->GetPolys();
  auto ids = vtkSmartPointer<vtkIdList>::New();
  polys->InitTraversal();
  while (polys->GetNextCell(ids))
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k)
      tri_.push_back({int(ids->GetId(0)), int(ids->GetId(k)), int(ids->GetId(k + 1))});
}

std::vector<Loop> SurfaceCutter::cut(const Plane& plane) const {
  const Vec3 n = plane.normal.normalized();
  std::vector<double> d(x_.size());
  for (size_t i = 0; i < x_.size(); ++i) {
    d[i] = n.dot(x_[i] - plane.point);
    if (d[i] == 0) d[i] = 1e-300;  // a point on the plane counts as above it
  }
  // Crossing points, one per crossed edge, and the two crossings each crossed triangle joins.
  std::unordered_map<uint64_t, int> crossing_of;
  std::vector<Vec3> crossing;
  std::vector<std::array<int, 2>> links;  // up to two neighbouring crossings each
  auto crossing_id = [&](int a, int b) {
    const uint64_t key = (uint64_t(std::min(a, b)) << 32) | uint64_t(std::max(a, b));
    auto [it, fresh] = crossing_of.emplace(key, int(crossing.size()));
    if (fresh) {
      const double w = d[size_t(a)] / (d[size_t(a)] - d[size_t(b)]);
      crossing.push_back(x_[size_t(a)] + w * (x_[size_t(b)] - x_[size_t(a)]));
      links.push_back({-1, -1});
    }
    return it->second;
  };
  auto link = [&](int i, int j) {
    auto& li = links[size_t(i)];
    (li[0] < 0 ? li[0] : li[1]) = j;
  };
  for (const auto& t : tri_) {
    const bool s0 = d[size_t(t[0])] > 0, s1 = d[size_t(t[1])] > 0, s2 = d[size_t(t[2])] > 0;
    if (s0 == s1 && s1 == s2) continue;
    int e[2], m = 0;
    if (s0 != s1) e[m++] = crossing_id(t[0], t[1]);
    if (s1 != s2) e[m++] = crossing_id(t[1], t[2]);
    if (s2 != s0) e[m++] = crossing_id(t[2], t[0]);
    if (m != 2) continue;
    link(e[0], e[1]);
    link(e[1], e[0]);
  }
  std::vector<Loop> loops;
  std::vector<char> used(crossing.size(), 0);
  for (size_t start = 0; start < crossing.size(); ++start) {
    if (used[start]) continue;
    Loop loop;
    int prev = -1, cur = int(start);
    bool closed = false;
    while (true) {
      used[size_t(cur)] = 1;
      loop.push_back(crossing[size_t(cur)]);
      const auto& l = links[size_t(cur)];
      const int next = l[0] != prev ? l[0] : l[1];
      if (next < 0) break;  // an open chain (not a closed manifold here)
      if (next == int(start)) {
        closed = true;
        break;
      }
      if (used[size_t(next)]) break;
      prev = cur;
      cur = next;
    }
    if (closed && loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

std::pair<Vec3, Vec3> plane_frame(const Vec3& n_in, const Vec3& reference) {
  const Vec3 n = n_in.normalized();
  Vec3 e1 = reference - reference.dot(n) * n;
  if (e1.norm() < 1e-6 * std::max(1e-300, reference.norm())) {
    const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    e1 = a - a.dot(n) * n;
  }
  e1.normalize();
  return {e1, n.cross(e1)};
}

namespace {
// Loop in plane coordinates about its first point.
std::vector<Eigen::Vector2d> flat(const Loop& loop, const Vec3& origin, const Vec3& e1, const Vec3& e2) {
  std::vector<Eigen::Vector2d> q(loop.size());
  for (size_t i = 0; i < loop.size(); ++i) q[i] = {e1.dot(loop[i] - origin), e2.dot(loop[i] - origin)};
  return q;
}
double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

double loop_area(const Loop& loop, const Vec3& normal) {
  if (loop.size() < 3) return 0;
  const auto [e1, e2] = plane_frame(normal, Vec3::UnitX());
  const auto q = flat(loop, loop[0], e1, e2);
  double a = 0;
  for (size_t i = 0; i < q.size(); ++i) a += cross2(q[i], q[(i + 1) % q.size()]);
  return 0.5 * std::abs(a);
}

Vec3 loop_centroid(const Loop& loop, const Vec3& normal) {
  require_internal(!loop.empty(), "loop_centroid of an empty loop");
  const auto [e1, e2] = plane_frame(normal, Vec3::UnitX());
  const auto q = flat(loop, loop[0], e1, e2);
  double a = 0;
  Eigen::Vector2d c(0, 0);
  for (size_t i = 0; i < q.size(); ++i) {
    const auto& p = q[i];
    const auto& r = q[(i + 1) % q.size()];
    const double w = cross2(p, r);
    a += w;
    c += w * (p + r);
  }
  if (std::abs(a) < 1e-300) return loop[0];
  c /= 3 * a;
  return loop[0] + c.x() * e1 + c.y() * e2;
}

bool loop_encloses(const Loop& loop, const Vec3& p, const Vec3& normal) {
  const auto [e1, e2] = plane_frame(normal, Vec3::UnitX());
  const auto q = flat(loop, p, e1, e2);
  int winding = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    const auto& a = q[i];
    const auto& b = q[(i + 1) % q.size()];
    if (a.y() <= 0) {
      if (b.y() > 0 && cross2(b - a, -a) > 0) ++winding;
    } else if (b.y() <= 0 && cross2(b - a, -a) < 0) {
      --winding;
    }
  }
  return winding != 0;
}

double loop_distance(const Loop& loop, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = loop[i];
    const Vec3 ab = loop[(i + 1) % loop.size()] - a;
    const double t = std::clamp(ab.squaredNorm() > 0 ? (p - a).dot(ab) / ab.squaredNorm() : 0.0, 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

int enclosing_loop(const std::vector<Loop>& loops, const Vec3& p, const Vec3& normal) {
  int best = -1;
  double best_area = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < loops.size(); ++i)
    if (loop_encloses(loops[i], p, normal)) {
      const double a = loop_area(loops[i], normal);
      if (a < best_area) best = int(i), best_area = a;
    }
  return best;
}

namespace {
// Ray parameters (in units of |direction|) of every crossing of the ray with the loop.
std::vector<double> ray_crossings(const Loop& loop, const Vec3& origin, const Vec3& direction, const Vec3& e1,
                                  const Vec3& e2) {
  const Eigen::Vector2d u(e1.dot(direction), e2.dot(direction));
  const auto q = flat(loop, origin, e1, e2);
  std::vector<double> ts;
  for (size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d& a = q[i];
    const Eigen::Vector2d ab = q[(i + 1) % q.size()] - a;
    const double den = cross2(u, ab);
    if (std::abs(den) < 1e-300) continue;
    const double t = cross2(a, ab) / den;   // along the ray
    const double s = cross2(a, u) / den;    // along the segment
    if (t > 0 && s >= 0 && s < 1) ts.push_back(t);
  }
  return ts;
}
}  // namespace

bool ray_exit(const Loop& loop, const Vec3& origin, const Vec3& direction, Vec3* hit) {
  if (loop.size() < 3) return false;
  const Vec3 n = (loop[1] - loop[0]).cross(loop[2] - loop[0]);
  // The loop's own plane normal from its area vector (robust to collinear first points).
  Vec3 area = Vec3::Zero();
  for (size_t i = 0; i < loop.size(); ++i) area += (loop[i] - origin).cross(loop[(i + 1) % loop.size()] - origin);
  const Vec3 normal = area.norm() > 0 ? area.normalized() : n.normalized();
  const auto [e1, e2] = plane_frame(normal, direction);
  const auto ts = ray_crossings(loop, origin, direction, e1, e2);
  if (ts.empty()) return false;
  *hit = origin + *std::max_element(ts.begin(), ts.end()) * direction;
  return true;
}

std::vector<double> radius_by_azimuth(const Loop& loop, const Vec3& centre, const Vec3& e1, const Vec3& e2, int n) {
  std::vector<double> r(size_t(n), std::numeric_limits<double>::quiet_NaN());
  for (int k = 0; k < n; ++k) {
    const double th = 2 * M_PI * k / n;
    const Vec3 dir = std::cos(th) * e1 + std::sin(th) * e2;
    const auto ts = ray_crossings(loop, centre, dir, e1, e2);
    if (!ts.empty()) r[size_t(k)] = *std::max_element(ts.begin(), ts.end());
  }
  return r;
}

bool star_shaped(const Loop& loop, const Vec3& centre, const Vec3& e1, const Vec3& e2, int n) {
  for (int k = 0; k < n; ++k) {
    const double th = 2 * M_PI * (k + 0.5) / n;
    if (ray_crossings(loop, centre, std::cos(th) * e1 + std::sin(th) * e2, e1, e2).size() != 1) return false;
  }
  return true;
}

}  // namespace pulmo::landmarks
