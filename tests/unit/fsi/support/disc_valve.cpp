#include "disc_valve.hpp"

#include <cmath>

namespace pulmo::fsi::testing {

std::vector<std::unique_ptr<riis::ImmersedSurface>> flat_disc_valve(double g_z) {
  std::vector<std::unique_ptr<riis::ImmersedSurface>> v;
  v.push_back(std::make_unique<riis::FlatDisc>(Vec3(0, 0, 0.016), Vec3(0, 0, 1), 0.012, Vec3(0, 0, g_z)));
  return v;
}

valve_geometry::ValveSurface three_sector_disc_valve(double radius, double z, int rings, int segments) {
  valve_geometry::ValveSurface s;
  s.source = "three-sector disc valve";
  for (int k = 0; k < 3; ++k) {
    const double first = 2 * M_PI * k / 3, mid = first + M_PI / 3;
    const int centre = static_cast<int>(s.closed_points.size());
    auto add = [&](double r, double theta, bool free_edge, bool attachment) {
      const Eigen::Vector3d er(std::cos(theta), std::sin(theta), 0);
      s.closed_points.push_back(Eigen::Vector3d(0, 0, z) + r * er);
      const Eigen::Vector3d out = r > 0 ? er : Eigen::Vector3d(std::cos(mid), std::sin(mid), 0);
      s.opening_field.push_back(0.8 * (radius - r) * Eigen::Vector3d::UnitZ() + (0.85 * radius - r) * out);
      s.leaflet_id.push_back(k);
      s.free_edge.push_back(free_edge);
      s.attachment.push_back(attachment);
      s.closed_normals.push_back(Eigen::Vector3d::UnitZ());
    };
    add(0.0, mid, true, false);
    for (int i = 1; i <= rings; ++i)
      for (int j = 0; j <= segments; ++j)
        add(radius * i / rings, first + (2 * M_PI / 3) * j / segments, j == 0 || j == segments, i == rings);
    auto at = [&](int i, int j) { return i == 0 ? centre : centre + 1 + (i - 1) * (segments + 1) + j; };
    for (int j = 0; j < segments; ++j) s.triangles.push_back({at(0, 0), at(1, j), at(1, j + 1)});
    for (int i = 1; i < rings; ++i)
      for (int j = 0; j < segments; ++j) {
        s.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
        s.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      }
  }
  return s;
}

}  // namespace pulmo::fsi::testing
