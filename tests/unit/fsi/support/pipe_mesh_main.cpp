// fsi-pipe-mesh: writes the structured test pipe (support/pipe_mesh.hpp) as a .vtu, for
// benchmarks and scripts. Usage: fsi-pipe-mesh OUT.vtu CORE RING LAYERS [RADIUS LENGTH]
#include <cstdio>
#include <cstdlib>

#include "support/pipe_mesh.hpp"

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: fsi-pipe-mesh OUT.vtu CORE RING LAYERS [RADIUS LENGTH]\n");
    return 1;
  }
  pulmo::fsi::testing::PipeSpec s;
  s.core = std::atoi(argv[2]);
  s.ring = std::atoi(argv[3]);
  s.layers = std::atoi(argv[4]);
  if (argc > 6) {
    s.radius = std::atof(argv[5]);
    s.length = std::atof(argv[6]);
  }
  const auto mesh = pulmo::fsi::testing::make_pipe(s);
  pulmo::fsi::testing::write_vtu(mesh, argv[1]);
  std::printf("%s: %lld hexahedra, %lld nodes\n", argv[1], static_cast<long long>(mesh.n_cells()),
              static_cast<long long>(mesh.n_nodes()));
  return 0;
}
