#include "postprocess/post/probes.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <set>

#include <fmt/format.h>
#include <vtkCell.h>
#include <vtkDataArray.h>
#include <vtkGenericCell.h>
#include <vtkIdList.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPoints.h>
#include <vtkStaticCellLocator.h>
#include <vtkStaticPointLocator.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/errors.hpp"

namespace pulmo::post {
namespace {

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre polynomial).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p1 = z, p0 = 1;
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

std::string point_text(const Vec3& x) { return fmt::format("({:.4g}, {:.4g}, {:.4g}) m", x[0], x[1], x[2]); }

}  // namespace

SphereMean::SphereMean(vtkUnstructuredGrid* mesh, vtkStaticCellLocator* locator, const Sphere& s,
                       double max_outside_fraction, const std::string& what)
    : sphere_(s) {
  require_input(s.radius > 0, fmt::format("{}: sphere radius must be positive (got {} m)", what, s.radius));
  auto cell = vtkSmartPointer<vtkGenericCell>::New();
  double pcoords[3], w8[8];
  Vec3 c = s.centre;
  require_input(locator->FindCell(c.data(), 0, cell, pcoords, w8) >= 0,
                fmt::format("{}: the sphere's centre {} lies outside the fluid domain", what, point_text(c)));
  std::vector<double> xr, wr, xm, wm;
  gauss_legendre(6, xr, wr);
  gauss_legendre(8, xm, wm);
  const int n_phi = 16;
  double outside = 0, total = 0;
  for (size_t i = 0; i < xr.size(); ++i) {
    const double r = 0.5 * (xr[i] + 1) * s.radius, wrad = 0.5 * s.radius * wr[i] * r * r;
    for (size_t j = 0; j < xm.size(); ++j) {
      const double ct = xm[j], st = std::sqrt(1 - ct * ct);
      for (int k = 0; k < n_phi; ++k) {
        const double ph = 2 * M_PI * (k + 0.5) / n_phi, w = wrad * wm[j] * 2 * M_PI / n_phi;
        double x[3] = {s.centre[0] + r * st * std::cos(ph), s.centre[1] + r * st * std::sin(ph),
                       s.centre[2] + r * ct};
        total += w;
        const vtkIdType id = locator->FindCell(x, 0, cell, pcoords, w8);
        if (id < 0) {
          outside += w;
          continue;
        }
        vtkIdList* pts = mesh->GetCell(id)->GetPointIds();
        for (int a = 0; a < 8; ++a) {
          ids_.push_back(pts->GetId(a));
          weights_.push_back(w * w8[a]);
        }
        total_weight_ += w;
      }
    }
  }
  outside_fraction_ = outside / total;
  require_input(outside_fraction_ <= max_outside_fraction,
                fmt::format("{}: the sphere at {} with radius {:.4g} m extends outside the fluid domain ({:.0f}% of "
                            "its volume, more than the {:.0f}% allowed): choose a smaller radius or another centre",
                            what, point_text(c), s.radius, 100 * outside_fraction_, 100 * max_outside_fraction));
}

double SphereMean::mean(const std::vector<double>& f) const {
  double sum = 0;
  for (size_t k = 0; k < ids_.size(); ++k) sum += weights_[k] * f[ids_[k]];
  return sum / total_weight_;
}

SliceMax::SliceMax(const std::vector<double>& P, const std::vector<long long>& hexes, const Vec3& o, const Vec3& n,
                   double radius, const std::string& what) {
  static constexpr int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  require_input(len > 0, what + ": the slice normal is zero");
  auto dist = [&](long long p) {
    return ((P[3 * p] - o[0]) * n[0] + (P[3 * p + 1] - o[1]) * n[1] + (P[3 * p + 2] - o[2]) * n[2]) / len;
  };
  std::set<std::pair<long long, long long>> seen;
  for (size_t c = 0; c < hexes.size() / 8; ++c)
    for (const auto& e : edges) {
      long long a = hexes[8 * c + e[0]], b = hexes[8 * c + e[1]];
      if (a > b) std::swap(a, b);
      const double da = dist(a), db = dist(b);
      if ((da > 0 && db > 0) || (da < 0 && db < 0) || da == db) continue;
      const double t = da / (da - db);
      double r2 = 0;
      for (int d = 0; d < 3; ++d) r2 += std::pow(P[3 * a + d] + t * (P[3 * b + d] - P[3 * a + d]) - o[d], 2);
      if (r2 > radius * radius || !seen.insert({a, b}).second) continue;
      a_.push_back(a);
      b_.push_back(b);
      t_.push_back(t);
    }
  require_input(!a_.empty(), fmt::format("{}: the plane through {} does not cut the mesh within {:.4g} m", what,
                                         point_text(o), radius));
}

double SliceMax::max_speed(const std::vector<double>& u) const {
  double best = 0;
  for (size_t k = 0; k < a_.size(); ++k) {
    double s = 0;
    for (int d = 0; d < 3; ++d) s += std::pow(u[3 * a_[k] + d] + t_[k] * (u[3 * b_[k] + d] - u[3 * a_[k] + d]), 2);
    best = std::max(best, s);
  }
  return std::sqrt(best);
}

ValveFrame valve_frame(vtkPolyData* valve, const std::string& file) {
  require_input(valve && valve->GetNumberOfPolys() > 0, fmt::format("'{}': the valve surface has no triangles", file));
  ValveFrame f;
  double area = 0;
  Vec3 tri_normal = Vec3::Zero();
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < valve->GetNumberOfCells(); ++c) {
    valve->GetCellPoints(c, ids);
    if (ids->GetNumberOfIds() < 3) continue;
    double p0[3], p1[3], p2[3];
    valve->GetPoint(ids->GetId(0), p0);
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k) {  // fan of the polygon
      valve->GetPoint(ids->GetId(k), p1);
      valve->GetPoint(ids->GetId(k + 1), p2);
      const double u[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
      const double v[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
      const double cr[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const double a = 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
      for (int d = 0; d < 3; ++d) {
        f.centre[d] += a * (p0[d] + p1[d] + p2[d]) / 3;
        tri_normal[d] += 0.5 * cr[d];
      }
      area += a;
    }
  }
  require_input(area > 0, fmt::format("'{}': the valve surface has zero area", file));
  for (int d = 0; d < 3; ++d) f.centre[d] /= area;
  Vec3 n = tri_normal;
  if (vtkDataArray* normals = valve->GetPointData()->GetArray("Normals"); normals && normals->GetNumberOfComponents() == 3) {
    n.setZero();
    for (vtkIdType p = 0; p < normals->GetNumberOfTuples(); ++p)
      for (int d = 0; d < 3; ++d) n[d] += normals->GetComponent(p, d);
  }
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  require_input(len > 0, fmt::format("'{}': the valve's mean normal vanishes; give valve/normal", file));
  for (int d = 0; d < 3; ++d) f.normal[d] = n[d] / len;
  for (vtkIdType p = 0; p < valve->GetNumberOfPoints(); ++p) {
    double x[3];
    valve->GetPoint(p, x);
    const double r[3] = {x[0] - f.centre[0], x[1] - f.centre[1], x[2] - f.centre[2]};
    const double along = r[0] * f.normal[0] + r[1] * f.normal[1] + r[2] * f.normal[2];
    f.radius = std::max(f.radius, std::sqrt(std::max(0.0, r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - along * along)));
  }
  return f;
}

namespace {
std::vector<double> graph_distance(const std::vector<std::vector<std::pair<long long, double>>>& adj,
                                   const std::vector<long long>& sources) {
  std::vector<double> d(adj.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, long long>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (long long s : sources) {
    d[s] = 0;
    q.push({0, s});
  }
  while (!q.empty()) {
    const auto [dist, p] = q.top();
    q.pop();
    if (dist > d[p]) continue;
    for (const auto& [nb, w] : adj[p])
      if (dist + w < d[nb]) {
        d[nb] = dist + w;
        q.push({d[nb], nb});
      }
  }
  return d;
}
}  // namespace

Bifurcation find_bifurcation(const std::vector<double>& P, const std::vector<long long>& hexes,
                             const std::vector<long long>& inlet, const std::vector<std::vector<long long>>& outlets,
                             const std::vector<long long>& boundary) {
  require_input(outlets.size() >= 2, "bifurcation: the mesh has fewer than two outlets; give bifurcation/centre");
  static constexpr int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  const size_t n = P.size() / 3;
  std::vector<std::vector<std::pair<long long, double>>> adj(n);
  auto length = [&](long long a, long long b) {
    return std::sqrt(std::pow(P[3 * a] - P[3 * b], 2) + std::pow(P[3 * a + 1] - P[3 * b + 1], 2) +
                     std::pow(P[3 * a + 2] - P[3 * b + 2], 2));
  };
  for (size_t c = 0; c < hexes.size() / 8; ++c)
    for (const auto& e : edges) {
      const long long a = hexes[8 * c + e[0]], b = hexes[8 * c + e[1]];
      adj[a].push_back({b, length(a, b)});
      adj[b].push_back({a, length(a, b)});
    }
  std::vector<double> score = graph_distance(adj, inlet);
  for (size_t k = 0; k < 2; ++k) {
    const auto d = graph_distance(adj, outlets[k]);
    for (size_t p = 0; p < n; ++p) score[p] += d[p];
  }
  std::vector<char> on_boundary(n, 0);
  for (long long b : boundary) on_boundary[b] = 1;
  long long best = -1;
  for (size_t p = 0; p < n; ++p)
    if (!on_boundary[p] && std::isfinite(score[p]) && (best < 0 || score[p] < score[best])) best = static_cast<long long>(p);
  require_input(best >= 0, "bifurcation: no interior mesh point is connected to the inlet and two outlets");
  // The discrete minimiser can sit next to the wall (the score is nearly flat across the
  // junction): among the points scoring within one inlet radius of it, take the one
  // farthest from the wall, the centre of the junction.
  double inlet_radius = 0;
  Vec3 ic = Vec3::Zero();
  for (long long p : inlet)
    for (int d = 0; d < 3; ++d) ic[d] += P[3 * p + d] / inlet.size();
  for (long long p : inlet)
    inlet_radius = std::max(inlet_radius, std::sqrt(std::pow(P[3 * p] - ic[0], 2) + std::pow(P[3 * p + 1] - ic[1], 2) +
                                                    std::pow(P[3 * p + 2] - ic[2], 2)));
  auto wall_points = vtkSmartPointer<vtkPoints>::New();
  for (long long w : boundary) wall_points->InsertNextPoint(&P[3 * w]);  // wall and caps
  auto wall_set = vtkSmartPointer<vtkPolyData>::New();
  wall_set->SetPoints(wall_points);
  auto locator = vtkSmartPointer<vtkStaticPointLocator>::New();
  locator->SetDataSet(wall_set);
  locator->BuildLocator();
  auto wall_distance = [&](long long p) {
    double x[3] = {P[3 * p], P[3 * p + 1], P[3 * p + 2]}, y[3];
    wall_points->GetPoint(locator->FindClosestPoint(x), y);
    return std::sqrt(std::pow(x[0] - y[0], 2) + std::pow(x[1] - y[1], 2) + std::pow(x[2] - y[2], 2));
  };
  std::vector<std::pair<long long, double>> candidates;  // point, wall distance
  double farthest = 0;
  for (size_t p = 0; p < n; ++p)
    if (!on_boundary[p] && score[p] <= score[best] + inlet_radius) {
      candidates.push_back({static_cast<long long>(p), wall_distance(static_cast<long long>(p))});
      farthest = std::max(farthest, candidates.back().second);
    }
  // Ties in wall distance (within 5%) go to the lower score: the junction, not the stem.
  long long centre = best;
  double centre_distance = wall_distance(best);
  for (const auto& [p, d] : candidates)
    if (d >= 0.95 * farthest && (centre_distance < 0.95 * farthest || score[p] < score[centre]))
      centre = p, centre_distance = d;
  Bifurcation b;
  for (int d = 0; d < 3; ++d) b.centre[d] = P[3 * centre + d];
  b.wall_distance = centre_distance;
  return b;
}

}  // namespace pulmo::post
