#include "solver/fsi/assembly/fluid_system.hpp"

#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::assembly {

FluidSystem::FluidSystem(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs)
    : mesh_(mesh), dofs_(dofs), bcs_(bcs) {
  const PetscInt n_local = to_petsc<PetscInt>(dofs_per_node * static_cast<GlobalIndex>(mesh.n_owned));
  PULMO_PETSC(MatCreate(dofs.comm(), &matrix_));
  PULMO_PETSC(MatSetSizes(matrix_, n_local, n_local, PETSC_DETERMINE, PETSC_DETERMINE));
  PULMO_PETSC(MatSetType(matrix_, MATAIJ));
  PULMO_PETSC(MatSetBlockSize(matrix_, dofs_per_node));
  std::vector<PetscInt> d(mesh.diagonal_blocks.begin(), mesh.diagonal_blocks.end());
  std::vector<PetscInt> o(mesh.off_diagonal_blocks.begin(), mesh.off_diagonal_blocks.end());
  PULMO_PETSC(MatXAIJSetPreallocation(matrix_, dofs_per_node, d.data(), o.data(), nullptr, nullptr));
  PULMO_PETSC(MatSetLocalToGlobalMapping(matrix_, dofs.block_mapping(), dofs.block_mapping()));
  PULMO_PETSC(MatSetOption(matrix_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  PULMO_PETSC(MatSetOption(matrix_, MAT_KEEP_NONZERO_PATTERN, PETSC_TRUE));
  rhs_ = dofs.create_ghosted_vector();
  const auto& dn = bcs.dirichlet_nodes();
  for (LocalIndex l = 0; l < mesh.n_owned; ++l)
    if (dn.count(mesh.input_id[l])) {
      dirichlet_nodes_.push_back(l);
      for (int c = 0; c < 3; ++c) dirichlet_rows_.push_back(to_petsc<PetscInt>(dofs.global_dof(l, c)));
    }
}

FluidSystem::~FluidSystem() {
  MatDestroy(&matrix_);
  VecDestroy(&rhs_);
}

void FluidSystem::assemble(double t, Vec previous, const kernels::FluidCoefficients& k,
                           const riis::ValveBand* band, Vec guess) {
  PULMO_PETSC(MatZeroEntries(matrix_));
  Vec rhs_local;
  PULMO_PETSC(VecGhostGetLocalForm(rhs_, &rhs_local));
  PULMO_PETSC(VecSet(rhs_local, 0.0));
  PetscScalar* b = nullptr;
  PULMO_PETSC(VecGetArray(rhs_local, &b));
  {
    dofs::GhostedArray prev(previous, true);
    kernels::ElementSystem es;
    std::array<Vec3, 8> x, u;
    PetscInt idx[8];
    for (size_t c = 0; c < mesh_.cells.size(); ++c) {
      const auto& cell = mesh_.cells[c];
      for (int a = 0; a < 8; ++a) {
        x[a] = mesh_.points[cell[a]];
        u[a] = prev.velocity(cell[a]);
        idx[a] = cell[a];
      }
      kernels::assemble_vms_element(x, u, k, band ? band->cell(static_cast<LocalIndex>(c)) : nullptr, es);
      PULMO_PETSC(MatSetValuesBlockedLocal(matrix_, 8, idx, 8, idx, es.matrix.data(), ADD_VALUES));
      for (int a = 0; a < 8; ++a)
        for (int i = 0; i < 4; ++i) b[4 * cell[a] + i] += es.rhs[4 * a + i];
    }
    // Neumann faces: traction -p n and backflow stabilisation.
    kernels::FaceSystem fs;
    std::array<Vec3, 4> fx, fu;
    PetscInt fidx[4];
    for (const auto& f : mesh_.faces) {
      if (!bcs_.is_neumann(f.tag)) continue;
      for (int a = 0; a < 4; ++a) {
        fx[a] = mesh_.points[f.nodes[a]];
        fu[a] = prev.velocity(f.nodes[a]);
        fidx[a] = f.nodes[a];
      }
      kernels::assemble_neumann_face(fx, fu, bcs_.pressure(f.tag, t), bcs_.backflow_beta(), k.density, fs);
      PULMO_PETSC(MatSetValuesBlockedLocal(matrix_, 4, fidx, 4, fidx, fs.matrix.data(), ADD_VALUES));
      for (int a = 0; a < 4; ++a)
        for (int i = 0; i < 4; ++i) b[4 * f.nodes[a] + i] += fs.rhs[4 * a + i];
    }
  }
  PULMO_PETSC(VecRestoreArray(rhs_local, &b));
  PULMO_PETSC(VecGhostRestoreLocalForm(rhs_, &rhs_local));
  PULMO_PETSC(VecGhostUpdateBegin(rhs_, ADD_VALUES, SCATTER_REVERSE));
  PULMO_PETSC(VecGhostUpdateEnd(rhs_, ADD_VALUES, SCATTER_REVERSE));
  PULMO_PETSC(MatAssemblyBegin(matrix_, MAT_FINAL_ASSEMBLY));
  PULMO_PETSC(MatAssemblyEnd(matrix_, MAT_FINAL_ASSEMBLY));
  // Dirichlet rows: identity, value in the rhs and in the initial guess.
  std::vector<PetscScalar> values;
  values.reserve(dirichlet_rows_.size());
  for (auto l : dirichlet_nodes_) {
    const Vec3 v = bcs_.dirichlet_velocity(mesh_.input_id[l], mesh_.points[l], t);
    for (int c = 0; c < 3; ++c) values.push_back(v[c]);
  }
  const PetscInt nd = static_cast<PetscInt>(dirichlet_rows_.size());
  PULMO_PETSC(MatZeroRows(matrix_, nd, dirichlet_rows_.data(), 1.0, nullptr, nullptr));
  PULMO_PETSC(VecSetValues(rhs_, nd, dirichlet_rows_.data(), values.data(), INSERT_VALUES));
  PULMO_PETSC(VecAssemblyBegin(rhs_));
  PULMO_PETSC(VecAssemblyEnd(rhs_));
  PULMO_PETSC(VecSetValues(guess, nd, dirichlet_rows_.data(), values.data(), INSERT_VALUES));
  PULMO_PETSC(VecAssemblyBegin(guess));
  PULMO_PETSC(VecAssemblyEnd(guess));
}

std::map<int, FluidSystem::BoundaryMeasures> FluidSystem::measure_boundaries(Vec x) const {
  std::map<int, BoundaryMeasures> m;
  for (const auto& b : bcs_.boundaries()) m[b.tag] = {};
  {
    dofs::GhostedArray u(x, true);
    for (const auto& f : mesh_.faces) {
      std::array<Vec3, 4> fx;
      for (int a = 0; a < 4; ++a) fx[a] = mesh_.points[f.nodes[a]];
      auto& bm = m[f.tag];
      for (const auto& qp : kernels::quad_gauss_2x2()) {
        const auto g = kernels::quad_geometry(fx, qp.xi[0], qp.xi[1]);
        const double da = g.area_jac * qp.weight;
        Vec3 uq = Vec3::Zero();
        double pq = 0;
        for (int a = 0; a < 4; ++a) {
          uq += g.n[a] * u.velocity(f.nodes[a]);
          pq += g.n[a] * u.pressure(f.nodes[a]);
        }
        bm.flow_rate += da * uq.dot(g.normal);
        bm.mean_pressure += da * pq;
        bm.area += da;
      }
    }
  }
  std::vector<double> local, global;
  for (const auto& [tag, bm] : m) local.insert(local.end(), {bm.flow_rate, bm.mean_pressure, bm.area});
  global.resize(local.size());
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, dofs_.comm());
  size_t i = 0;
  for (auto& [tag, bm] : m) {
    bm.flow_rate = global[i];
    bm.mean_pressure = global[i + 1] / std::max(global[i + 2], 1e-300);
    bm.area = global[i + 2];
    i += 3;
  }
  return m;
}

}  // namespace pulmo::fsi::assembly
