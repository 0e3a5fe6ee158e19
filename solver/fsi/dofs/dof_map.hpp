// Degrees of freedom: 4 per node, interleaved (u, v, w, p), so the matrix is made of 4 x 4
// node blocks (PETSc block size 4). Global dof = 4 x global node + component; local dof =
// 4 x local node + component, with the local nodes of mesh::LocalMesh (owned, then ghosts).
// Collective: creating the map and the vectors.
#pragma once
#include <petscis.h>
#include <petscvec.h>

#include <vector>

#include "solver/fsi/mesh/partition.hpp"

namespace pulmo::fsi::dofs {

class DofMap {
 public:
  DofMap(MPI_Comm comm, const mesh::LocalMesh& local);
  ~DofMap();
  DofMap(const DofMap&) = delete;
  DofMap& operator=(const DofMap&) = delete;

  MPI_Comm comm() const { return comm_; }
  LocalIndex n_owned_nodes() const { return n_owned_; }
  LocalIndex n_local_nodes() const { return static_cast<LocalIndex>(global_nodes_.size()); }
  GlobalIndex n_global_dofs() const { return dofs_per_node * n_global_nodes_; }
  static LocalIndex local_dof(LocalIndex node, int component) { return dofs_per_node * node + component; }
  GlobalIndex global_dof(LocalIndex node, int component) const {
    return dofs_per_node * global_nodes_[node] + component;
  }
  ISLocalToGlobalMapping block_mapping() const { return mapping_; }
  // A vector with ghost entries for the ghost nodes (VecCreateGhostBlock). Caller destroys.
  Vec create_ghosted_vector() const;
  // Index sets of the owned velocity and pressure dofs (for PCFIELDSPLIT). Caller destroys.
  void field_index_sets(IS& velocity, IS& pressure) const;

 private:
  MPI_Comm comm_;
  LocalIndex n_owned_;
  GlobalIndex n_global_nodes_;
  std::vector<GlobalIndex> global_nodes_;
  std::vector<PetscInt> ghost_blocks_;
  ISLocalToGlobalMapping mapping_ = nullptr;
};

// Local (ghosted) array access: a RAII view of a ghosted vector's local form.
class GhostedArray {
 public:
  GhostedArray(Vec v, bool update_ghosts);  // update_ghosts: scatter owned -> ghosts first
  ~GhostedArray();
  const PetscScalar* data() const { return data_; }
  Vec3 velocity(LocalIndex node) const {
    return Vec3(data_[4 * node], data_[4 * node + 1], data_[4 * node + 2]);
  }
  double pressure(LocalIndex node) const { return data_[4 * node + 3]; }

 private:
  Vec global_, local_ = nullptr;
  const PetscScalar* data_ = nullptr;
};

}  // namespace pulmo::fsi::dofs
