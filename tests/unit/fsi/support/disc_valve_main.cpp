// fsi-disc-valve: writes a three-leaflet flat valve across the test pipe of fsi-pipe-mesh
// (axis z), for benchmarks and scripts (not a pipeline stage). Each leaflet is a 120-degree
// sector of a disc of radius `radius` at z = `z`, with its own vertices (the sectors' radial
// edges are free edges, the arc is the attachment); normals +z (downstream); the opening field
// g swings a point at radius r downstream by 0.8 (R - r) and out towards 0.85 R, roughly a
// leaflet folding against the wall. Usage: fsi-disc-valve OUT.vtp RADIUS Z [RINGS SEGMENTS]
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "solver/fsi/valve/valve_geometry.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: fsi-disc-valve OUT.vtp RADIUS Z [RINGS SEGMENTS]\n");
    return 1;
  }
  const double radius = std::atof(argv[2]), z = std::atof(argv[3]);
  const int rings = argc > 4 ? std::atoi(argv[4]) : 20, segments = argc > 5 ? std::atoi(argv[5]) : 25;
  pulmo::fsi::valve::ValveSurface s;
  s.source = argv[1];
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
  pulmo::fsi::valve::write_valve_surface(s, 0.0, argv[1]);
  std::printf("%s: %zu triangles, radius %g m at z = %g m\n", argv[1], s.triangles.size(), radius, z);
  return 0;
}
