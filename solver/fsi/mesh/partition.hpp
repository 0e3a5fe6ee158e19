// Distribution of the hexahedra over the ranks and the rank's local view of the mesh.
// The cells are partitioned by Scotch on rank 0, in its deterministic mode, on the dual
// graph (cells sharing a face), so that a run on N ranks is the same every time. A node is
// owned by the lowest rank among the cells that hold it; the global (PETSc) node numbers
// run rank by rank, in input order within a rank. Every rank computes the same maps from
// the whole mesh, so no numbering needs communication.
#pragma once
#include <mpi.h>

#include <vector>

#include "solver/fsi/mesh/hex_mesh.hpp"

namespace pulmo::fsi::mesh {

// Rank of every cell (collective). With one rank, all zeros.
std::vector<int> partition_cells(MPI_Comm comm, const HexMesh& mesh);

// Face-neighbour graph of the hexahedra in CSR form.
void dual_graph(const HexMesh& mesh, std::vector<GlobalIndex>& offsets, std::vector<GlobalIndex>& adjacency);

struct LocalMesh {
  int rank = 0, size = 1;
  // Local nodes: the owned ones first (in global order), then the ghosts (in global order).
  LocalIndex n_owned = 0;
  std::vector<GlobalIndex> input_id;    // local node -> mesh input number
  std::vector<GlobalIndex> global_id;   // local node -> global (PETSc) node number
  std::vector<Vec3> points;             // local node coordinates [m]
  std::vector<GlobalIndex> cells_input;  // local cell -> mesh input number
  std::vector<std::array<LocalIndex, nodes_per_hex>> cells;  // local node numbers
  struct Face {
    std::array<LocalIndex, nodes_per_quad> nodes;  // local, outward orientation
    int tag;
  };
  std::vector<Face> faces;  // boundary faces of this rank's cells
  GlobalIndex n_global_nodes = 0;
  GlobalIndex owned_offset = 0;  // global number of the first owned node
  std::vector<GlobalIndex> owned_per_rank;
  // Preallocation (in 4 x 4 blocks) of each owned node's matrix row.
  std::vector<int> diagonal_blocks, off_diagonal_blocks;
  LocalIndex n_local() const { return static_cast<LocalIndex>(input_id.size()); }
};

// Builds this rank's view from a cell partition (collective only through `comm` size/rank).
LocalMesh distribute(MPI_Comm comm, const HexMesh& mesh, const std::vector<int>& cell_rank);

}  // namespace pulmo::fsi::mesh
