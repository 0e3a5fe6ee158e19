// Writes a structured hex box as an XDMF + HDF5 time series on however many ranks it runs:
// each rank owns a slab of point layers and of cell layers. Fields: pressure = x + 2y + 3z
// (+ t), velocity = (y, -x, t). The test reads it back with ParaView's own Python.
#include <mpi.h>

#include <string>

#include "pipeline/atomic_file.hpp"
#include "pipeline/xdmf.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const std::string folder = argc > 1 ? argv[1] : ".";
  if (rank == 0) pulmo::ensure_directory(folder);
  MPI_Barrier(MPI_COMM_WORLD);
  const int n = 6;  // cells per direction
  const double h = 0.01;
  auto layer_range = [&](int layers, int r) { return std::pair<int, int>{layers * r / size, layers * (r + 1) / size}; };
  const auto [p0, p1] = layer_range(n + 1, rank);
  const auto [c0, c1] = layer_range(n, rank);
  pulmo::XdmfMesh mesh;
  auto id = [&](int i, int j, int k) { return static_cast<long long>(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = p0; k < p1; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) mesh.points.insert(mesh.points.end(), {i * h, j * h, k * h});
  for (int k = c0; k < c1; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        mesh.cells.insert(mesh.cells.end(), {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                             id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                                             id(i, j + 1, k + 1)});
  pulmo::XdmfWriter writer(MPI_COMM_WORLD, folder, "fields");
  writer.write_mesh(mesh);
  for (int step = 0; step < 2; ++step) {
    const double t = 0.1 * step;
    pulmo::XdmfField p{"pressure", 1, false, {}}, u{"velocity", 3, false, {}};
    for (size_t a = 0; a < mesh.points.size(); a += 3) {
      const double x = mesh.points[a], y = mesh.points[a + 1], z = mesh.points[a + 2];
      p.data.push_back(x + 2 * y + 3 * z + t);
      u.data.insert(u.data.end(), {y, -x, t});
    }
    writer.write_step(t, step, {p, u});
  }
  MPI_Finalize();
  return 0;
}
