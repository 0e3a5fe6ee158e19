#include "solver/fsi/solve/pcd_pc.hpp"

#include <exception>

#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::solve {
namespace {
// PETSc calls the shell from C: an exception must not cross it.
PetscErrorCode shell_set_up(PC pc) {
  PetscFunctionBeginUser;
  void* context = nullptr;
  PetscCall(PCShellGetContext(pc, &context));
  try {
    static_cast<PressureConvectionDiffusion*>(context)->set_up();
  } catch (const std::exception& e) {
    SETERRQ(PetscObjectComm(reinterpret_cast<PetscObject>(pc)), PETSC_ERR_LIB, "PCD set-up: %s", e.what());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode shell_apply(PC pc, Vec x, Vec y) {
  PetscFunctionBeginUser;
  void* context = nullptr;
  PetscCall(PCShellGetContext(pc, &context));
  try {
    static_cast<const PressureConvectionDiffusion*>(context)->apply(x, y);
  } catch (const std::exception& e) {
    SETERRQ(PetscObjectComm(reinterpret_cast<PetscObject>(pc)), PETSC_ERR_LIB, "PCD apply: %s", e.what());
  }
  PetscFunctionReturn(0);
}
}  // namespace

PressureConvectionDiffusion::PressureConvectionDiffusion(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs,
                                                         const bc::BoundaryConditions& bcs)
    : mesh_(mesh), on_pressure_boundary_(mesh.n_local(), 0) {
  std::vector<PetscInt> global(mesh.global_id.begin(), mesh.global_id.end());
  PULMO_PETSC(ISLocalToGlobalMappingCreate(dofs.comm(), 1, static_cast<PetscInt>(global.size()), global.data(),
                                           PETSC_COPY_VALUES, &mapping_));
  mark_pressure_boundary(dofs, bcs);
  long local_boundary_nodes = 0, boundary_nodes = 0;
  for (LocalIndex n = 0; n < mesh.n_owned; ++n) local_boundary_nodes += on_pressure_boundary_[n];
  MPI_Allreduce(&local_boundary_nodes, &boundary_nodes, 1, MPI_LONG, MPI_SUM, dofs.comm());
  require_input(boundary_nodes > 0,
                "parameter 'linear solver/schur complement' = pcd needs a pressure boundary (it fixes the pressure of "
                "the PCD Laplacian); this mesh has none: use selfp");
  laplacian_ = create_pressure_matrix();
  add_elements(laplacian_, nullptr, 1.0, [](const kernels::PressureElement& e, int i) { return e.laplacian[i]; });
  PULMO_PETSC(MatAssemblyBegin(laplacian_, MAT_FINAL_ASSEMBLY));
  PULMO_PETSC(MatAssemblyEnd(laplacian_, MAT_FINAL_ASSEMBLY));
  convection_diffusion_ = create_pressure_matrix();
  PULMO_PETSC(MatCreateVecs(laplacian_, &inverse_mass_, &work_a_));
  PULMO_PETSC(VecDuplicate(work_a_, &work_b_));
  set_inverse_lumped_mass();
  create_laplacian_solve();
}

void PressureConvectionDiffusion::set_inverse_lumped_mass() {
  // The lumped mass: row sums of M_p.
  PULMO_PETSC(VecSetLocalToGlobalMapping(inverse_mass_, mapping_));
  PULMO_PETSC(VecSet(inverse_mass_, 0.0));
  std::array<Vec3, nodes_per_hex> x, w;
  for (auto& v : w) v = Vec3::Zero();
  for (const auto& cell : mesh_.cells) {
    for (int a = 0; a < 8; ++a) x[a] = mesh_.points[cell[a]];
    const auto e = kernels::pressure_element(x, w, nullptr, 1.0);
    PetscInt idx[8];
    PetscScalar row_sum[8] = {};
    for (int a = 0; a < 8; ++a) {
      idx[a] = cell[a];
      for (int b = 0; b < 8; ++b) row_sum[a] += e.mass[8 * a + b];
    }
    PULMO_PETSC(VecSetValuesLocal(inverse_mass_, 8, idx, row_sum, ADD_VALUES));
  }
  PULMO_PETSC(VecAssemblyBegin(inverse_mass_));
  PULMO_PETSC(VecAssemblyEnd(inverse_mass_));
  PULMO_PETSC(VecReciprocal(inverse_mass_));
}

void PressureConvectionDiffusion::create_laplacian_solve() {
  PULMO_PETSC(KSPCreate(PetscObjectComm(reinterpret_cast<PetscObject>(laplacian_)), &laplacian_solve_));
  PULMO_PETSC(KSPSetOptionsPrefix(laplacian_solve_, "pcd_laplacian_"));
  PULMO_PETSC(KSPSetType(laplacian_solve_, KSPPREONLY));
  PC pc = nullptr;
  PULMO_PETSC(KSPGetPC(laplacian_solve_, &pc));
  PULMO_PETSC(PCSetType(pc, PCHYPRE));
  PULMO_PETSC(PCHYPRESetType(pc, "boomeramg"));
  PULMO_PETSC(KSPSetOperators(laplacian_solve_, laplacian_, laplacian_));
  PULMO_PETSC(KSPSetFromOptions(laplacian_solve_));
  PULMO_PETSC(KSPSetUp(laplacian_solve_));
}

void PressureConvectionDiffusion::mark_pressure_boundary(const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs) {
  // A rank sees the boundary faces of its own cells only: a ghost node on a pressure
  // boundary may lie on none of them. Its owner's mark, sent back to every rank that holds
  // it, makes the Dirichlet couplings the same whatever the partition.
  Vec marks = dofs.create_ghosted_vector();
  Vec local = nullptr;
  PetscScalar* m = nullptr;
  PULMO_PETSC(VecGhostGetLocalForm(marks, &local));
  PULMO_PETSC(VecSet(local, 0.0));
  PULMO_PETSC(VecGetArray(local, &m));
  for (const auto& f : mesh_.faces)
    if (bcs.is_neumann(f.tag))
      for (auto n : f.nodes) m[dofs::DofMap::local_dof(n, 3)] = 1.0;
  PULMO_PETSC(VecRestoreArray(local, &m));
  PULMO_PETSC(VecGhostRestoreLocalForm(marks, &local));
  PULMO_PETSC(VecGhostUpdateBegin(marks, ADD_VALUES, SCATTER_REVERSE));
  PULMO_PETSC(VecGhostUpdateEnd(marks, ADD_VALUES, SCATTER_REVERSE));
  {
    dofs::GhostedArray all(marks, true);
    for (LocalIndex n = 0; n < mesh_.n_local(); ++n) on_pressure_boundary_[n] = all.pressure(n) > 0 ? 1 : 0;
  }
  PULMO_PETSC(VecDestroy(&marks));
}

PressureConvectionDiffusion::~PressureConvectionDiffusion() {
  KSPDestroy(&laplacian_solve_);
  MatDestroy(&laplacian_);
  MatDestroy(&convection_diffusion_);
  VecDestroy(&inverse_mass_);
  VecDestroy(&work_a_);
  VecDestroy(&work_b_);
  ISLocalToGlobalMappingDestroy(&mapping_);
}

Mat PressureConvectionDiffusion::create_pressure_matrix() const {
  // The node graph of the fluid matrix, one dof per node: its 4 x 4 block counts are the
  // scalar counts here.
  std::vector<PetscInt> d(mesh_.diagonal_blocks.begin(), mesh_.diagonal_blocks.end());
  std::vector<PetscInt> o(mesh_.off_diagonal_blocks.begin(), mesh_.off_diagonal_blocks.end());
  const PetscInt n = static_cast<PetscInt>(mesh_.n_owned);
  Mat m = nullptr;
  PULMO_PETSC(MatCreate(PetscObjectComm(reinterpret_cast<PetscObject>(mapping_)), &m));
  PULMO_PETSC(MatSetSizes(m, n, n, PETSC_DETERMINE, PETSC_DETERMINE));
  PULMO_PETSC(MatSetType(m, MATAIJ));
  PULMO_PETSC(MatSeqAIJSetPreallocation(m, 0, d.data()));
  PULMO_PETSC(MatMPIAIJSetPreallocation(m, 0, d.data(), 0, o.data()));
  PULMO_PETSC(MatSetLocalToGlobalMapping(m, mapping_, mapping_));
  PULMO_PETSC(MatSetOption(m, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  return m;
}

template <class Combine>
void PressureConvectionDiffusion::add_elements(Mat m, const dofs::GhostedArray* convecting, double mass_coefficient,
                                               Combine combine) const {
  std::array<Vec3, nodes_per_hex> x, w;
  for (auto& v : w) v = Vec3::Zero();
  PetscInt idx[8];
  PetscScalar values[64];
  for (size_t c = 0; c < mesh_.cells.size(); ++c) {
    const auto& cell = mesh_.cells[c];
    for (int a = 0; a < 8; ++a) {
      x[a] = mesh_.points[cell[a]];
      if (convecting) w[a] = convecting->velocity(cell[a]);
      idx[a] = cell[a];
    }
    const auto e = kernels::pressure_element(x, w, band_ ? band_->cell(static_cast<LocalIndex>(c)) : nullptr,
                                             mass_coefficient);
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b) {
        const bool dirichlet_coupling =
            a != b && (on_pressure_boundary_[cell[a]] != 0 || on_pressure_boundary_[cell[b]] != 0);
        values[8 * a + b] = dirichlet_coupling ? 0.0 : combine(e, 8 * a + b);
      }
    PULMO_PETSC(MatSetValuesLocal(m, 8, idx, 8, idx, values, ADD_VALUES));
  }
}

void PressureConvectionDiffusion::set_state(Vec convecting, const kernels::FluidCoefficients& k,
                                            const riis::ValveBand* band) {
  convecting_ = convecting;
  k_ = k;
  band_ = band;
}

void PressureConvectionDiffusion::set_up() {
  require_internal(convecting_ != nullptr, "PressureConvectionDiffusion: set_up before set_state");
  const double mass = k_.density * k_.mass_factor / k_.dt, mu = k_.viscosity, rho = k_.density;
  PULMO_PETSC(MatZeroEntries(convection_diffusion_));
  dofs::GhostedArray w(convecting_, true);
  add_elements(convection_diffusion_, &w, mass, [&](const kernels::PressureElement& e, int i) {
    return mass * e.mass[i] + mu * e.laplacian[i] + rho * e.convection[i];
  });
  PULMO_PETSC(MatAssemblyBegin(convection_diffusion_, MAT_FINAL_ASSEMBLY));
  PULMO_PETSC(MatAssemblyEnd(convection_diffusion_, MAT_FINAL_ASSEMBLY));
  // The valve's resistance sigma enters through A_p, not F_p: where sigma dominates, S is
  // B ((m + sigma) M)^-1 B^T, a Laplacian weighted by 1 / (m + sigma), which no commutator
  // with a constant-coefficient A_p reproduces across the leaflets' jump of sigma (sigma
  // in F_p: GMRES broke down on the closed demo valve; sigma left out: 400-1800
  // iterations). With A_p weighted by m / (m + sigma), M_p^-1 (m M_p) A_p^-1 is that
  // Laplacian's inverse in the band and the plain PCD elsewhere.
  if (band_ || weighted_) {
    PULMO_PETSC(MatZeroEntries(laplacian_));
    add_elements(laplacian_, nullptr, mass,
                 [](const kernels::PressureElement& e, int i) { return e.weighted_laplacian[i]; });
    PULMO_PETSC(MatAssemblyBegin(laplacian_, MAT_FINAL_ASSEMBLY));
    PULMO_PETSC(MatAssemblyEnd(laplacian_, MAT_FINAL_ASSEMBLY));
    PULMO_PETSC(KSPSetOperators(laplacian_solve_, laplacian_, laplacian_));
    PULMO_PETSC(KSPSetUp(laplacian_solve_));
    weighted_ = band_ != nullptr;
  }
}

// The order of Elman et al.; A_p^-1 F_p M_p^-1 took 1.2-6x the iterations on the demo's
// opening valve, and Neumann rows at the pressure inlet (Dirichlet at the outlets only) made
// the first solve stop (patient-a demo, 2026-12-21).
void PressureConvectionDiffusion::apply(Vec x, Vec y) const {
  PULMO_PETSC(KSPSolve(laplacian_solve_, x, work_a_));
  PULMO_PETSC(MatMult(convection_diffusion_, work_a_, work_b_));
  PULMO_PETSC(VecPointwiseMult(y, inverse_mass_, work_b_));
}

void PressureConvectionDiffusion::install(PC pc) {
  PULMO_PETSC(PCSetType(pc, PCSHELL));
  PULMO_PETSC(PCShellSetContext(pc, this));
  PULMO_PETSC(PCShellSetSetUp(pc, shell_set_up));
  PULMO_PETSC(PCShellSetApply(pc, shell_apply));
  PULMO_PETSC(PCShellSetName(pc, "pressure convection-diffusion (M_p^-1 F_p A_p^-1)"));
}

}  // namespace pulmo::fsi::solve
