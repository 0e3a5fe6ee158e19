#include "solver/fsi/dofs/dof_map.hpp"

#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::dofs {

DofMap::DofMap(MPI_Comm comm, const mesh::LocalMesh& local)
    : comm_(comm), n_owned_(local.n_owned), n_global_nodes_(local.n_global_nodes), global_nodes_(local.global_id) {
  std::vector<PetscInt> blocks(global_nodes_.size());
  for (size_t i = 0; i < blocks.size(); ++i) blocks[i] = to_petsc<PetscInt>(global_nodes_[i]);
  for (size_t i = n_owned_; i < blocks.size(); ++i) ghost_blocks_.push_back(blocks[i]);
  to_petsc<PetscInt>(n_global_dofs());
  PULMO_PETSC(ISLocalToGlobalMappingCreate(comm, dofs_per_node, static_cast<PetscInt>(blocks.size()), blocks.data(),
                                           PETSC_COPY_VALUES, &mapping_));
}

DofMap::~DofMap() { ISLocalToGlobalMappingDestroy(&mapping_); }

Vec DofMap::create_ghosted_vector() const {
  Vec v;
  PULMO_PETSC(VecCreateGhostBlock(comm_, dofs_per_node, dofs_per_node * n_owned_, PETSC_DECIDE,
                                  static_cast<PetscInt>(ghost_blocks_.size()), ghost_blocks_.data(), &v));
  PULMO_PETSC(VecSet(v, 0.0));
  return v;
}

void DofMap::field_index_sets(IS& velocity, IS& pressure) const {
  std::vector<PetscInt> u, p;
  u.reserve(3 * n_owned_);
  p.reserve(n_owned_);
  for (LocalIndex n = 0; n < n_owned_; ++n) {
    for (int c = 0; c < 3; ++c) u.push_back(to_petsc<PetscInt>(global_dof(n, c)));
    p.push_back(to_petsc<PetscInt>(global_dof(n, 3)));
  }
  PULMO_PETSC(ISCreateGeneral(comm_, static_cast<PetscInt>(u.size()), u.data(), PETSC_COPY_VALUES, &velocity));
  PULMO_PETSC(ISCreateGeneral(comm_, static_cast<PetscInt>(p.size()), p.data(), PETSC_COPY_VALUES, &pressure));
}

GhostedArray::GhostedArray(Vec v, bool update_ghosts) : global_(v) {
  if (update_ghosts) {
    PULMO_PETSC(VecGhostUpdateBegin(v, INSERT_VALUES, SCATTER_FORWARD));
    PULMO_PETSC(VecGhostUpdateEnd(v, INSERT_VALUES, SCATTER_FORWARD));
  }
  PULMO_PETSC(VecGhostGetLocalForm(v, &local_));
  PULMO_PETSC(VecGetArrayRead(local_, &data_));
}

GhostedArray::~GhostedArray() {
  VecRestoreArrayRead(local_, &data_);
  VecGhostRestoreLocalForm(global_, &local_);
}

}  // namespace pulmo::fsi::dofs
