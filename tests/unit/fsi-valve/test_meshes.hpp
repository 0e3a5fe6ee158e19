// Triangulated surfaces with known geometry for the valve tests: a sphere (icosphere),
// an open cylinder, a flat disc, a flat rectangle, and a three-leaflet valve-like surface.
#pragma once
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::valve_geometry::test {

constexpr double pi = 3.14159265358979323846;

// Fills the schema arrays of a surface given points and triangles: LeafletId 0, no flags,
// zero g, and the winding normals as closed_normals.
inline ValveSurface make_surface(std::vector<Eigen::Vector3d> points,
                                 std::vector<std::array<int, 3>> triangles) {
  ValveSurface s;
  s.source = "test-surface";
  s.closed_points = std::move(points);
  s.triangles = std::move(triangles);
  const size_t n = s.closed_points.size();
  s.opening_field.assign(n, Eigen::Vector3d::Zero());
  s.leaflet_id.assign(n, 0);
  s.free_edge.assign(n, 0);
  s.attachment.assign(n, 0);
  s.closed_normals.assign(n, Eigen::Vector3d::Zero());
  for (const auto& t : s.triangles) {
    const Eigen::Vector3d w = (s.closed_points[t[1]] - s.closed_points[t[0]])
                                  .cross(s.closed_points[t[2]] - s.closed_points[t[0]]);
    for (int v : t) s.closed_normals[v] += w;
  }
  for (auto& nrm : s.closed_normals) nrm.normalize();
  return s;
}

// Sphere of radius r about the origin, `level` midpoint subdivisions of an icosahedron,
// wound so that the normals point outward.
inline ValveSurface icosphere(double r, int level) {
  const double p = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                                    {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                                    {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& x : v) x.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& t : f) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      g.push_back({t[0], a, c});
      g.push_back({t[1], b, a});
      g.push_back({t[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  for (auto& x : v) x *= r;
  return make_surface(v, f);
}

// Open cylinder of radius r about the z axis, z in [0, length], outward normals.
// jitter (fraction of the spacing) moves the vertices randomly ON the cylinder.
inline ValveSurface cylinder(double r, double length, int n_theta, int n_z, double jitter = 0,
                             unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> v;
  const double dt = 2 * pi / n_theta, dz = length / n_z;
  for (int k = 0; k <= n_z; ++k)
    for (int j = 0; j < n_theta; ++j) {
      double theta = j * dt + jitter * dt * u(rng);
      double z = k * dz;
      if (k > 0 && k < n_z) z += jitter * dz * u(rng);
      v.emplace_back(r * std::cos(theta), r * std::sin(theta), z);
    }
  std::vector<std::array<int, 3>> f;
  auto id = [&](int j, int k) { return k * n_theta + (j % n_theta); };
  for (int k = 0; k < n_z; ++k)
    for (int j = 0; j < n_theta; ++j) {
      // Counter-clockwise seen from outside: theta increases, then z.
      f.push_back({id(j, k), id(j + 1, k), id(j + 1, k + 1)});
      f.push_back({id(j, k), id(j + 1, k + 1), id(j, k + 1)});
    }
  return make_surface(v, f);
}

// Torus about the z axis (major radius big_r, minor r), outward normals: a surface whose
// normal is NOT linear in position, with H = -(1/r + cos v / (big_r + r cos v)), v the
// angle around the tube (v = 0 on the outer equator).
inline ValveSurface torus(double big_r, double r, int n_u, int n_v) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < n_u; ++i)
    for (int j = 0; j < n_v; ++j) {
      const double a = 2 * pi * i / n_u, b = 2 * pi * j / n_v;
      v.emplace_back((big_r + r * std::cos(b)) * std::cos(a), (big_r + r * std::cos(b)) * std::sin(a),
                     r * std::sin(b));
    }
  std::vector<std::array<int, 3>> f;
  auto id = [&](int i, int j) { return (i % n_u) * n_v + (j % n_v); };
  for (int i = 0; i < n_u; ++i)
    for (int j = 0; j < n_v; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return make_surface(v, f);
}

// Flat rectangle [-a, a] x [-b, b] at z = 0, normal +z, n_x by n_y squares of 2 triangles.
inline ValveSurface rectangle(double a, double b, int n_x, int n_y) {
  std::vector<Eigen::Vector3d> v;
  for (int k = 0; k <= n_y; ++k)
    for (int j = 0; j <= n_x; ++j) v.emplace_back(-a + 2 * a * j / n_x, -b + 2 * b * k / n_y, 0);
  std::vector<std::array<int, 3>> f;
  auto id = [&](int j, int k) { return k * (n_x + 1) + j; };
  for (int k = 0; k < n_y; ++k)
    for (int j = 0; j < n_x; ++j) {
      f.push_back({id(j, k), id(j + 1, k), id(j + 1, k + 1)});
      f.push_back({id(j, k), id(j + 1, k + 1), id(j, k + 1)});
    }
  auto s = make_surface(v, f);
  for (int k = 0; k <= n_y; ++k)
    for (int j = 0; j <= n_x; ++j)
      if (j == 0 || k == 0 || j == n_x || k == n_y) s.free_edge[id(j, k)] = 1;
  return s;
}

// Flat disc of radius r at z = 0, normal +z: `rings` concentric rings, ring k holding 6k
// points, zipped together; the outer ring is the Attachment line.
inline ValveSurface disc(double r, int rings) {
  std::vector<Eigen::Vector3d> v = {{0, 0, 0}};
  std::vector<int> first = {0};
  for (int k = 1; k <= rings; ++k) {
    first.push_back(static_cast<int>(v.size()));
    const int n = 6 * k;
    for (int j = 0; j < n; ++j) {
      const double th = 2 * pi * j / n;
      v.emplace_back(r * k / rings * std::cos(th), r * k / rings * std::sin(th), 0);
    }
  }
  std::vector<std::array<int, 3>> f;
  for (int j = 0; j < 6; ++j) f.push_back({0, 1 + j, 1 + (j + 1) % 6});
  for (int k = 2; k <= rings; ++k) {
    const int ni = 6 * (k - 1), no = 6 * k, bi = first[k - 1], bo = first[k];
    int i = 0, o = 0;
    while (i < ni || o < no) {
      // Advance on the ring whose next point comes first in angle.
      const double ai = 2 * pi * (i + 1) / ni, ao = 2 * pi * (o + 1) / no;
      if (o < no && (i >= ni || ao <= ai)) {
        f.push_back({bi + i % ni, bo + o, bo + (o + 1) % no});
        ++o;
      } else {
        f.push_back({bi + i % ni, bo + o % no, bi + (i + 1) % ni});
        ++i;
      }
    }
  }
  auto s = make_surface(v, f);
  for (int j = 0; j < 6 * rings; ++j) s.attachment[first[rings] + j] = 1;
  return s;
}

// A valve-like surface: three leaflets (LeafletId 0, 1, 2), each a sector of a disc of
// radius r in the plane z = 0 (normal +z, downstream), with a gap `gap` between the
// leaflets (their free edges); opening field g rotating each leaflet about its
// attachment chord towards the wall by 80 degrees at c = 1 (g.n > 0). n_radial x
// n_angular quads per leaflet, 2 triangles each.
inline ValveSurface three_leaflets(double r, int n_radial, int n_angular, double gap) {
  std::vector<Eigen::Vector3d> v, g;
  std::vector<std::array<int, 3>> f;
  std::vector<int> leaflet;
  std::vector<char> free_edge, attachment;
  for (int l = 0; l < 3; ++l) {
    const double mid = 2 * pi * l / 3 + pi / 3;
    const Eigen::Vector3d radial(std::cos(mid), std::sin(mid), 0);
    const int base = static_cast<int>(v.size());
    for (int i = 0; i <= n_radial; ++i)
      for (int j = 0; j <= n_angular; ++j) {
        const double rho = gap + (r - gap) * i / n_radial;
        const double half = pi / 3 - gap / std::max(rho, gap);
        const double th = mid - half + 2 * half * j / n_angular;
        const Eigen::Vector3d x(rho * std::cos(th), rho * std::sin(th), 0);
        v.push_back(x);
        // Rotation about the tangent line at the rim (distance r from the centre along
        // `radial`) by 80 degrees, lifting the leaflet downstream (+z).
        const double s = r - x.dot(radial);  // distance from the hinge line
        const double a = 80.0 * pi / 180.0;
        const Eigen::Vector3d opened = x + radial * (s * (1 - std::cos(a))) + Eigen::Vector3d(0, 0, s * std::sin(a));
        g.push_back(opened - x);
        leaflet.push_back(l);
        free_edge.push_back(i == 0 || j == 0 || j == n_angular ? 1 : 0);
        attachment.push_back(i == n_radial ? 1 : 0);
      }
    auto id = [&](int i, int j) { return base + i * (n_angular + 1) + j; };
    for (int i = 0; i < n_radial; ++i)
      for (int j = 0; j < n_angular; ++j) {
        f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
  }
  // Wind every triangle counter-clockwise seen from +z.
  for (auto& t : f) {
    const Eigen::Vector3d w = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    if (w.z() < 0) std::swap(t[1], t[2]);
  }
  auto s = make_surface(v, f);
  s.opening_field = g;
  s.leaflet_id = leaflet;
  s.free_edge = free_edge;
  s.attachment = attachment;
  return s;
}

}  // namespace pulmo::valve_geometry::test
