// Pressure convection-diffusion (PCD) approximation of the Schur complement, the
// alternative to selfp in the SIMPLE preconditioner ('linear solver/schur complement' =
// pcd; Elman, Silvester and Wathen, Finite elements and fast iterative solvers, 2014, ch. 9).
// The Schur complement S = C + B F^-1 B^T of the step's matrix is approximated by
//   S ~ A_p F_p^-1 M_p,   so   S^-1 ~ M_p^-1 F_p A_p^-1,
// with the velocity operator F (mass m = rho a0/dt, convection by w, viscosity) written on
// the Q1 pressure space:
//   F_p = m M_p + mu L_p + rho N_p(w),
// L_p the pressure Laplacian, M_p the lumped pressure mass, and A_p the Laplacian weighted
// by m / (m + sigma), sigma the valve's resistance (= L_p away from the valves; why in
// set_up), solved by one BoomerAMG V-cycle (options prefix pcd_laplacian_). Boundary conditions as Elman et al.: Neumann on walls and velocity
// inlets (natural), Dirichlet on pressure boundaries, where the traction fixes p; the
// Dirichlet rows keep their own diagonal so that the operator's scale is the same there.
// PETSc has no built-in PCD: this is a PCSHELL installed on the Schur block's PC of the
// fieldsplit (fieldsplit_1), which PETSc sets up (F_p assembled from the step's state)
// whenever the preconditioner is rebuilt. Collective.
#pragma once
#include <petscksp.h>

#include <vector>

#include "solver/fsi/bc/boundary_conditions.hpp"
#include "solver/fsi/dofs/dof_map.hpp"
#include "solver/fsi/kernels/vms_element.hpp"
#include "solver/fsi/mesh/partition.hpp"
#include "solver/fsi/riis/valve_band.hpp"

namespace pulmo::fsi::solve {

class PressureConvectionDiffusion {
 public:
  // Builds A_p and M_p (fixed); names the pressure boundaries' nodes. Throws InputError
  // when the mesh has no pressure boundary (A_p would be singular).
  PressureConvectionDiffusion(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs,
                              const bc::BoundaryConditions& bcs);
  ~PressureConvectionDiffusion();
  PressureConvectionDiffusion(const PressureConvectionDiffusion&) = delete;
  PressureConvectionDiffusion& operator=(const PressureConvectionDiffusion&) = delete;

  // The state F_p is built from at the next set-up: the convecting velocity (a ghosted
  // vector of the fluid system's layout, kept by handle), the step's coefficients (rho, mu,
  // dt, a0) and the valve band (null: none).
  void set_state(Vec convecting, const kernels::FluidCoefficients& k, const riis::ValveBand* band);
  // Makes `pc` a PCSHELL that applies this (its set-up assembles F_p).
  void install(PC pc);
  void set_up();                        // assembles F_p from the state
  void apply(Vec x, Vec y) const;       // y = M_p^-1 F_p A_p^-1 x

 private:
  void mark_pressure_boundary(const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs);
  Mat create_pressure_matrix() const;
  void set_inverse_lumped_mass();  // inverse_mass_: 1 / the row sums of M_p
  void create_laplacian_solve();   // one BoomerAMG V-cycle on A_p
  // Adds the element matrices combine(e) into m, the pressure boundaries' off-diagonal
  // couplings left out (their Dirichlet rows and columns).
  template <class Combine>
  void add_elements(Mat m, const dofs::GhostedArray* convecting, double mass_coefficient, Combine combine) const;

  const mesh::LocalMesh& mesh_;
  const riis::ValveBand* band_ = nullptr;
  Vec convecting_ = nullptr;
  kernels::FluidCoefficients k_;
  ISLocalToGlobalMapping mapping_ = nullptr;
  std::vector<char> on_pressure_boundary_;  // per local node
  Mat laplacian_ = nullptr, convection_diffusion_ = nullptr;
  Vec inverse_mass_ = nullptr, work_a_ = nullptr, work_b_ = nullptr;
  KSP laplacian_solve_ = nullptr;
  bool weighted_ = false;  // A_p holds a valve's weights
};

}  // namespace pulmo::fsi::solve
