// The linear solve of every step, set up in one place: GMRES (at most 1000 iterations,
// relative tolerance 1e-5 by default, thesis 4.1) with the SIMPLE preconditioner of
// Deparis, Grandperrin and Quarteroni (2014) as PETSc's PCFIELDSPLIT: a Schur
// factorisation (full by default; lower/upper selectable) whose velocity block is
// D = diag(F) (fieldsplit_0: preonly + jacobi) and whose Schur complement is approximated
// by selfp, Sigma22 + B D^-1 B^T, solved by one hypre BoomerAMG cycle (fieldsplit_1).
// 'linear solver/schur complement' = pcd replaces selfp by the pressure convection-diffusion
// approximation (solve/pcd_pc.hpp), lsc by PETSc's least-squares commutator (PCLSC).
// Precedence of options: these defaults < the parameter file's 'linear solver/petsc
// options' < the command line (options after the stage's own, e.g. -ksp_monitor).
#pragma once
#include <petscksp.h>

#include <memory>
#include <string>

#include "pipeline/params.hpp"
#include "solver/fsi/dofs/dof_map.hpp"
#include "solver/fsi/solve/pcd_pc.hpp"

namespace pulmo::fsi::solve {

void declare_parameters(Parameters& prm);

// Inserts the default and parameter-file options into PETSc's database without
// overriding what the command line already set. Call after PetscInitialize.
void insert_petsc_options(const Parameters& prm, const std::string& command_line_options);

class LinearSolver {
 public:
  LinearSolver(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs,
               const Parameters& prm);
  ~LinearSolver();
  LinearSolver(const LinearSolver&) = delete;
  LinearSolver& operator=(const LinearSolver&) = delete;
  struct Result {
    int iterations = 0;
    bool converged = false;
    std::string reason;
    double setup_s = 0, solve_s = 0;
    bool preconditioner_rebuilt = false;
  };
  // Solves op x = b with x as the initial guess, the preconditioner built from `pmat`
  // (op = pmat, or pmat plus the outlets' low-rank term). Collective. With
  // rebuild_preconditioner = false the preconditioner of an earlier call is reused (the
  // first call always builds it). relative_tolerance > 0 replaces the configured one for
  // this solve only.
  Result solve(Mat op, Mat pmat, Vec b, Vec x, bool rebuild_preconditioner = true, double relative_tolerance = 0);
  // The step's state that a PCD Schur approximation is built from when the preconditioner
  // is rebuilt (see PressureConvectionDiffusion::set_state); nothing for selfp and lsc.
  void set_step_state(Vec convecting, const kernels::FluidCoefficients& k, const riis::ValveBand* band);

 private:
  void install_pressure_convection_diffusion(PC fieldsplit);
  KSP ksp_ = nullptr;
  PC fieldsplit_ = nullptr;  // held by ksp_ (inside the Woodbury shell when there is one)
  std::unique_ptr<PressureConvectionDiffusion> pcd_;
  IS velocity_ = nullptr, pressure_ = nullptr;
  bool configured_ = false;
  bool outlet_correction_ = true;  // Woodbury's correction for a MATLRC operator
  bool outlet_models_ = false;     // resistance or RCR outlets (right preconditioning)
};

}  // namespace pulmo::fsi::solve
