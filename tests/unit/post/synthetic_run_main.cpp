// post-synthetic-run: writes a synthetic pulmo-fsi run folder (a hex pipe with a pulsating
// swirling flow, or steady Poiseuille) for pulmo-post's script tests and benchmark.
//   post-synthetic-run OUT_DIR [cells_across layers steps [poiseuille]]
// writes OUT_DIR/hex.vtu and OUT_DIR/run/;
//   post-synthetic-run OUT_DIR --mesh hex.vtu [steps]
// writes OUT_DIR/run/ on a given tagged hex mesh (a swirling jet through a valve disc
// placed 1.5 inlet radii inside the inlet).
#include <mpi.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include "pipeline/atomic_file.hpp"
#include "synthetic_run.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  if (argc < 2) {
    std::cerr << "usage: post-synthetic-run OUT_DIR [cells_across layers steps [poiseuille]]\n";
    return 1;
  }
  const std::string out = argv[1];
  if (argc >= 4 && std::string(argv[2]) == "--mesh") {  // a given hex mesh, swirling jet
    const auto mesh = pulmo::post::testing::read_hex_mesh(argv[3]);
    pulmo::post::testing::RunSpec spec;
    spec.mesh_path = argv[3];
    spec.valve = pulmo::post::testing::valve_disc_above_inlet(mesh);
    const int steps = argc >= 5 ? std::atoi(argv[4]) : 6;
    for (int s = 0; s < steps; ++s) spec.times.push_back(steps > 1 ? 0.8 * s / (steps - 1) : 0.0);
    pulmo::post::testing::write_run_folder(mesh, pulmo::post::testing::swirling_jet(spec.valve), spec, out + "/run");
    MPI_Finalize();
    return 0;
  }
  pulmo::post::testing::PipeSpec pipe;
  int steps = 6;
  if (argc >= 5) {
    pipe.cells_across = std::atoi(argv[2]);
    pipe.layers = std::atoi(argv[3]);
    steps = std::atoi(argv[4]);
  }
  const bool steady = argc >= 6 && std::string(argv[5]) == "poiseuille";
  pulmo::ensure_directory(out);
  const auto mesh = pulmo::post::testing::make_pipe(pipe);
  pulmo::post::testing::write_mesh_vtu(mesh, out + "/hex.vtu");
  pulmo::post::testing::RunSpec spec;
  spec.mesh_path = out + "/hex.vtu";
  for (int s = 0; s < steps; ++s) spec.times.push_back(steps > 1 ? 0.8 * s / (steps - 1) : 0.0);
  const auto fields = steady ? pulmo::post::testing::poiseuille(pipe.radius, 0.5, spec.viscosity)
                             : pulmo::post::testing::pulsatile_swirl(pipe.radius, spec.valve_z);
  pulmo::post::testing::write_run_folder(mesh, fields, spec, out + "/run");
  MPI_Finalize();
  return 0;
}
