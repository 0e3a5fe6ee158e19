#include "preprocess/surface/radius.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/mesh_segmentation.h>
#include <fmt/format.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"

namespace pulmo::surface {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;

// The Shape Diameter Function of every triangle [m] (-1 where no ray came back).
std::vector<double> triangle_sdf(const TriMesh& m, const RadiusOptions& o) {
  Mesh mesh;
  std::vector<Mesh::Vertex_index> v;
  v.reserve(m.points.size());
  for (const Vec3& p : m.points) v.push_back(mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  for (const Tri& t : m.tris) mesh.add_face(v[t[0]], v[t[1]], v[t[2]]);
  require_internal(mesh.number_of_faces() == m.tris.size(), "radius: the capped surface is not a valid triangle mesh");
  auto sdf = mesh.add_property_map<Mesh::Face_index, double>("f:sdf", -1.0).first;
  CGAL::sdf_values(mesh, sdf, o.cone_angle_deg * CGAL_PI / 180.0, static_cast<std::size_t>(o.rays), false);
  std::vector<double> out(m.tris.size());
  for (size_t t = 0; t < m.tris.size(); ++t) out[t] = sdf[Mesh::Face_index(static_cast<Mesh::size_type>(t))];
  return out;
}

// Each point's neighbours (the vertex graph).
std::vector<std::vector<int>> point_neighbours(const TriMesh& m) {
  std::vector<std::vector<int>> nb(m.points.size());
  for (const Tri& t : m.tris)
    for (int k = 0; k < 3; ++k) {
      nb[t[k]].push_back(t[(k + 1) % 3]);
      nb[t[(k + 1) % 3]].push_back(t[k]);
    }
  for (auto& n : nb) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return nb;
}

double cap_radius(const std::vector<CapInfo>& caps, int tag) {
  for (const CapInfo& c : caps)
    if (c.tag == tag) return 0.5 * c.diameter;
  return std::numeric_limits<double>::infinity();
}

}  // namespace

std::vector<double> local_radius(const TriMesh& m, const std::vector<CapInfo>& caps, const RadiusOptions& o) {
  const std::vector<double> sdf = triangle_sdf(m, o);
  const size_t n = m.points.size();
  std::vector<double> sum(n, 0), weight(n, 0), cap_limit(n, std::numeric_limits<double>::infinity());
  std::vector<char> on_wall(n, 0);
  for (size_t t = 0; t < m.tris.size(); ++t) {
    for (int v : m.tris[t]) {
      if (m.tags[t] != tag_wall) {
        cap_limit[v] = std::min(cap_limit[v], cap_radius(caps, m.tags[t]));
        continue;
      }
      on_wall[v] = 1;
      if (sdf[t] <= 0) continue;
      const double a = triangle_area(m, static_cast<int>(t));
      sum[v] += a * 0.5 * sdf[t];
      weight[v] += a;
    }
  }
  // Points of a cap's interior keep the cap's radius; rims and wall points are smoothed,
  // a rim never above its cap's radius.
  std::vector<double> r(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> pinned(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!on_wall[i]) r[i] = cap_limit[i], pinned[i] = 1;
    else if (weight[i] > 0) r[i] = std::min(sum[i] / weight[i], cap_limit[i]);
  }
  const auto nb = point_neighbours(m);
  for (int it = 0; it < o.smoothing_iterations || std::any_of(r.begin(), r.end(), [](double x) { return std::isnan(x); });
       ++it) {
    require_internal(it < o.smoothing_iterations + 1000, "radius: points without a radius remain after smoothing");
    std::vector<double> next(r);
    for (size_t i = 0; i < n; ++i) {
      if (pinned[i]) continue;
      double s = 0;
      int c = 0;
      for (int j : nb[i])
        if (!std::isnan(r[j])) s += r[j], ++c;
      if (c == 0) continue;
      next[i] = std::min(std::isnan(r[i]) ? s / c : 0.5 * r[i] + 0.5 * s / c, cap_limit[i]);
    }
    r.swap(next);
  }
  return r;
}

std::vector<double> radius_target_lengths(const TriMesh& m, const std::vector<double>& radius,
                                          const RadiusSizing& s, const ValveSizing* valve) {
  std::vector<double> h(m.points.size());
  ValveSizing band;
  if (valve) {
    band = *valve;
    band.h_far = std::max(s.max_length, band.h_valve);  // only the band and its ramp cap the radius length
  }
  for (size_t i = 0; i < h.size(); ++i) {
    h[i] = std::clamp(radius[i] / s.cells_per_radius, s.min_length, s.max_length);
    if (valve) h[i] = std::min(h[i], valve_distance_length(band, m.points[i]));
  }
  // Gradation: h_j <= h_i + g |x_j - x_i| along the edges, from the finest point outwards.
  const auto nb = point_neighbours(m);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (size_t i = 0; i < h.size(); ++i) queue.push({h[i], static_cast<int>(i)});
  while (!queue.empty()) {
    const auto [hi, i] = queue.top();
    queue.pop();
    if (hi > h[i]) continue;
    for (int j : nb[i]) {
      const double limit = hi + s.gradation * (m.points[j] - m.points[i]).norm();
      if (limit < h[j]) {
        h[j] = limit;
        queue.push({limit, j});
      }
    }
  }
  return h;
}

void check_outlets_resolvable(const std::vector<CapInfo>& caps, const RadiusSizing& s, const std::string& file,
                              double metres_per_unit, const std::string& unit) {
  for (const CapInfo& c : caps) {
    const double needed = 0.5 * c.diameter / s.cells_per_radius;
    if (needed >= s.min_length) continue;
    throw InputError(fmt::format(
        "surface '{}': {} (tag {}) is {:.3g} {} across and needs an edge length of {:.3g} {} for {} cells per radius, "
        "below remesh/min_edge_length = {:.3g} {}: lower remesh/min_edge_length or remesh/cells_per_radius, or clip "
        "that branch",
        file, c.name, c.tag, c.diameter / metres_per_unit, unit, needed / metres_per_unit, unit, s.cells_per_radius,
        s.min_length / metres_per_unit, unit));
  }
}

double predicted_hexahedra_of_lengths(const TriMesh& m, const std::vector<double>& radius,
                                      const std::vector<double>& lengths) {
  double sum = 0;
  for (size_t t = 0; t < m.tris.size(); ++t) {
    if (m.tags[t] != tag_wall) continue;
    double r = 0, h = 0;
    for (int v : m.tris[t]) r += radius[v] / 3, h += lengths[v] / 3;
    sum += triangle_area(m, static_cast<int>(t)) * 0.5 * r / (h * h * h);
  }
  return kHexahedraPerInverseCube * sum;
}

nlohmann::json cells_across_caps(const TriMesh& m, const std::vector<CapInfo>& caps) {
  std::map<int, std::pair<double, int>> edges;  // tag -> summed edge length, count
  for (size_t t = 0; t < m.tris.size(); ++t) {
    if (m.tags[t] == tag_wall) continue;
    auto& e = edges[m.tags[t]];
    for (int k = 0; k < 3; ++k) e.first += (m.points[m.tris[t][k]] - m.points[m.tris[t][(k + 1) % 3]]).norm(), ++e.second;
  }
  nlohmann::json out = {{"caps", nlohmann::json::array()}};
  double smallest = std::numeric_limits<double>::infinity(), fewest = smallest;
  for (const CapInfo& c : caps) {
    const auto it = edges.find(c.tag);
    if (it == edges.end() || it->second.second == 0) continue;
    const double h = it->second.first / it->second.second, across = c.diameter / h;
    const nlohmann::json entry = {{"tag", c.tag}, {"name", c.name}, {"diameter_m", c.diameter}, {"mean_edge_m", h},
                                  {"cells_across", across}};
    out["caps"].push_back(entry);
    if (c.tag >= tag_first_outlet && c.diameter < smallest) smallest = c.diameter, out["narrowest"] = entry;
    if (across < fewest) fewest = across, out["fewest"] = entry;
  }
  return out;
}

}  // namespace pulmo::surface
