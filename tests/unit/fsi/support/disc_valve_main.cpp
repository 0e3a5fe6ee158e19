// fsi-disc-valve: writes the three-leaflet flat valve of disc_valve.hpp across the test
// pipe of fsi-pipe-mesh, for benchmarks and scripts (not a pipeline stage).
// Usage: fsi-disc-valve OUT.vtp RADIUS Z [RINGS SEGMENTS]
#include <cstdio>
#include <cstdlib>

#include "disc_valve.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: fsi-disc-valve OUT.vtp RADIUS Z [RINGS SEGMENTS]\n");
    return 1;
  }
  const double radius = std::atof(argv[2]), z = std::atof(argv[3]);
  const int rings = argc > 4 ? std::atoi(argv[4]) : 20, segments = argc > 5 ? std::atoi(argv[5]) : 25;
  auto s = pulmo::fsi::testing::three_sector_disc_valve(radius, z, rings, segments);
  s.source = argv[1];
  pulmo::valve_geometry::write_valve_surface(s, 0.0, argv[1]);
  std::printf("%s: %zu triangles, radius %g m at z = %g m\n", argv[1], s.triangles.size(), radius, z);
  return 0;
}
