#include "solver/fsi/io/checkpoint.hpp"

#include <algorithm>

#include <hdf5.h>

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/xdmf.hpp"
#include "solver/fsi/dofs/dof_map.hpp"
#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::io {
namespace {

void write_dataset(hid_t file, const char* name, const std::vector<double>& v, hsize_t rows, hsize_t cols) {
  hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t set = H5Dcreate2(file, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t s = H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(set);
  H5Sclose(space);
  if (s < 0) throw InputError(fmt::format("cannot write dataset {} of a checkpoint", name));
}

bool has_dataset(const std::string& path, const std::string& name) {
  const auto datasets = h5_dataset_names(path);
  return std::find(datasets.begin(), datasets.end(), name) != datasets.end();
}

// A solution in input order (u, v, w, p per node) into the ghosted vector v (ghosts too).
void scatter_solution(const mesh::LocalMesh& mesh, const std::vector<double>& u, const std::vector<double>& p, Vec v) {
  Vec local;
  PULMO_PETSC(VecGhostGetLocalForm(v, &local));
  PetscScalar* x = nullptr;
  PULMO_PETSC(VecGetArray(local, &x));
  for (LocalIndex l = 0; l < mesh.n_local(); ++l) {
    const auto i = static_cast<size_t>(mesh.input_id[l]);
    for (int c = 0; c < 3; ++c) x[4 * l + c] = u[3 * i + c];
    x[4 * l + 3] = p[i];
  }
  PULMO_PETSC(VecRestoreArray(local, &x));
  PULMO_PETSC(VecGhostRestoreLocalForm(v, &local));
}

}  // namespace

std::vector<double> gather_solution(MPI_Comm comm, const mesh::LocalMesh& mesh, Vec solution) {
  const PetscScalar* x = nullptr;
  PULMO_PETSC(VecGetArrayRead(solution, &x));
  std::vector<double> mine(5 * static_cast<size_t>(mesh.n_owned));
  for (LocalIndex l = 0; l < mesh.n_owned; ++l) {
    mine[5 * l] = static_cast<double>(mesh.input_id[l]);
    for (int c = 0; c < 4; ++c) mine[5 * l + 1 + c] = x[4 * l + c];
  }
  PULMO_PETSC(VecRestoreArrayRead(solution, &x));
  int size = 1;
  MPI_Comm_size(comm, &size);
  const int count = static_cast<int>(mine.size());
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<double> all(static_cast<size_t>(displs.back() + counts.back()));
  MPI_Allgatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, comm);
  std::vector<double> ordered(4 * static_cast<size_t>(mesh.n_global_nodes));
  for (size_t k = 0; k < all.size(); k += 5) {
    const auto id = static_cast<size_t>(all[k]);
    for (int c = 0; c < 4; ++c) ordered[4 * id + c] = all[k + 1 + c];
  }
  return ordered;
}

void write_checkpoint(MPI_Comm comm, const std::string& folder, const mesh::LocalMesh& mesh, Vec solution,
                      const CheckpointState& s, const std::vector<Vec>& history) {
  const auto all = gather_solution(comm, mesh, solution);
  std::vector<std::vector<double>> earlier;
  for (Vec h : history) earlier.push_back(gather_solution(comm, mesh, h));
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) {
    ensure_directory(folder);
    const std::string final_path = folder + "/state.h5";
    AtomicFile out(final_path);
    hid_t file = H5Fcreate(out.temp_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) throw InputError(fmt::format("cannot create checkpoint '{}'", final_path));
    const size_t n = static_cast<size_t>(mesh.n_global_nodes);
    std::vector<double> u(3 * n), p(n);
    for (size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) u[3 * i + c] = all[4 * i + c];
      p[i] = all[4 * i + 3];
    }
    write_dataset(file, "/velocity", u, n, 3);
    write_dataset(file, "/pressure", p, n, 1);
    std::vector<double> scalars = {s.t,
                                         s.dt,
                                         s.t0,
                                         static_cast<double>(s.step),
                                         s.c,
                                         s.dc_dt,
                                         s.c_previous,
                                         static_cast<double>(s.outputs_written),
                                         static_cast<double>(s.n_nodes),
                                         static_cast<double>(s.n_cells)};
    scalars.insert(scalars.end(), s.outlet_capacitors.begin(), s.outlet_capacitors.end());
    write_dataset(file, "/state", scalars, scalars.size(), 1);
    if (!s.circulation.empty()) write_dataset(file, "/circulation", s.circulation, s.circulation.size(), 1);
    if (!s.time_steps.empty()) write_dataset(file, "/time_steps", s.time_steps, s.time_steps.size(), 1);
    if (!s.time_control.empty()) write_dataset(file, "/time_control", s.time_control, s.time_control.size(), 1);
    for (size_t k = 0; k < earlier.size(); ++k)
      write_dataset(file, fmt::format("/history_{}", k + 1).c_str(), earlier[k], n, 4);
    H5Fclose(file);
    out.commit();
  }
  MPI_Barrier(comm);
}

CheckpointState read_checkpoint(const std::string& folder, const mesh::LocalMesh& mesh, Vec solution,
                                const std::vector<Vec>& history) {
  const std::string path = folder + "/checkpoint/state.h5";
  require_input(std::filesystem::exists(path),
                fmt::format("--restart {}: no checkpoint '{}' (a run writes one every 'output/checkpoint every' "
                            "steps and at its end)",
                            folder, path));
  const auto st = h5_read_doubles(path, "/state");
  require_input(st.size() >= 10, fmt::format("'{}': not a pulmo-fsi checkpoint", path));
  CheckpointState s;
  s.t = st[0];
  s.dt = st[1];
  s.t0 = st[2];
  s.step = static_cast<long>(st[3]);
  s.c = st[4];
  s.dc_dt = st[5];
  s.c_previous = st[6];
  s.outputs_written = static_cast<long>(st[7]);
  s.n_nodes = static_cast<long>(st[8]);
  s.n_cells = static_cast<long>(st[9]);
  s.outlet_capacitors.assign(st.begin() + 10, st.end());
  if (has_dataset(path, "/circulation")) s.circulation = h5_read_doubles(path, "/circulation");
  if (has_dataset(path, "/time_steps")) s.time_steps = h5_read_doubles(path, "/time_steps");
  if (has_dataset(path, "/time_control")) s.time_control = h5_read_doubles(path, "/time_control");
  require_input(s.n_nodes == mesh.n_global_nodes,
                fmt::format("'{}': the checkpoint has {} nodes but the mesh has {}; restart with the same mesh",
                            path, s.n_nodes, mesh.n_global_nodes));
  scatter_solution(mesh, h5_read_doubles(path, "/velocity"), h5_read_doubles(path, "/pressure"), solution);
  for (size_t k = 0; k < history.size(); ++k) {
    const std::string name = fmt::format("/history_{}", k + 1);
    if (!has_dataset(path, name)) break;
    const auto all = h5_read_doubles(path, name);
    require_input(all.size() == 4 * static_cast<size_t>(mesh.n_global_nodes),
                  fmt::format("'{}': dataset {} has {} values, not 4 per node", path, name, all.size()));
    std::vector<double> u(3 * static_cast<size_t>(mesh.n_global_nodes)), p(static_cast<size_t>(mesh.n_global_nodes));
    for (size_t i = 0; i < p.size(); ++i) {
      for (int c = 0; c < 3; ++c) u[3 * i + c] = all[4 * i + c];
      p[i] = all[4 * i + 3];
    }
    scatter_solution(mesh, u, p, history[k]);
    s.history_count = static_cast<int>(k + 1);
  }
  return s;
}

}  // namespace pulmo::fsi::io
