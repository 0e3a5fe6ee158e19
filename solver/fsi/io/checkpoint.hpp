// Checkpoints: everything the next step needs, stored by mesh INPUT node number so a
// restart works on any rank count: the solution (u, p) of the last step (u^{n-1} of the
// next one and its GMRES initial guess), the valve state (c, c', c^{n-1}), the time, the
// step number and the output counter. One HDF5 file written by rank 0, atomically.
#pragma once
#include <petscvec.h>

#include <string>
#include <vector>

#include "solver/fsi/mesh/partition.hpp"

namespace pulmo::fsi::io {

struct CheckpointState {
  double t = 0, dt = 0, t0 = 0;
  long step = 0;
  double c = 0, dc_dt = 0, c_previous = 0;
  long outputs_written = 0;
  long n_nodes = 0, n_cells = 0;
  // The RCR outlets' capacitor pressures P_C [Pa], in tag order (after the ten scalars of
  // /state, so that a checkpoint without RCR outlets reads as before).
  std::vector<double> outlet_capacitors;
  // Two-way coupling: the 0D state and its running figures (CirculationLink::checkpoint),
  // the dataset /circulation; empty (no dataset) in one-way runs.
  std::vector<double> circulation;
  // The accepted time steps of the run so far, the latest last (/time_steps), and the step
  // controller's state (/time_control: the next step's proposal, c' two steps back); empty
  // in checkpoints written before adaptive steps existed.
  std::vector<double> time_steps, time_control;
  // How many earlier solutions (u^{n-2}, u^{n-3}: BDF2 and the error estimate) the
  // checkpoint holds (/history_1, /history_2), set by read_checkpoint.
  int history_count = 0;
};

// Collective. Writes `folder`/state.h5 (folder created), with the earlier solutions
// `history` (u^{n-2} first).
void write_checkpoint(MPI_Comm comm, const std::string& folder, const mesh::LocalMesh& mesh, Vec solution,
                      const CheckpointState& state, const std::vector<Vec>& history = {});
// Collective. Reads `folder`/state.h5 into `solution` and as many of the earlier solutions
// as it holds into `history` (ghosted vectors); InputError if it belongs to another mesh.
CheckpointState read_checkpoint(const std::string& folder, const mesh::LocalMesh& mesh, Vec solution,
                                const std::vector<Vec>& history = {});

// The whole solution in input order, on every rank: 4 values per node (u, v, w, p).
std::vector<double> gather_solution(MPI_Comm comm, const mesh::LocalMesh& mesh, Vec solution);

}  // namespace pulmo::fsi::io
