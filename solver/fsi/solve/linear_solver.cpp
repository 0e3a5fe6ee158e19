#include "solver/fsi/solve/linear_solver.hpp"

#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "solver/fsi/petsc_check.hpp"
#include "solver/fsi/solve/low_rank_pc.hpp"

namespace pulmo::fsi::solve {

void declare_parameters(Parameters& prm) {
  prm.integer("linear solver/max iterations", 1000, "GMRES iteration limit (thesis 4.1)", 1, 100000)
      .real("linear solver/relative tolerance", 1e-5, "", "GMRES relative residual tolerance (thesis 4.1)", 1e-16,
            0.5)
      .real("linear solver/absolute tolerance", 1e-50, "", "GMRES absolute residual tolerance", 0.0)
      .integer("linear solver/gmres restart", 200, "GMRES restart length", 1, 10000)
      .selection("linear solver/schur complement", "selfp", {"selfp", "pcd", "lsc"},
                 "approximation of the Schur complement in the SIMPLE preconditioner: selfp (Sigma22 + B diag(F)^-1 "
                 "B^T under BoomerAMG, the thesis's), pcd (pressure convection-diffusion M_p^-1 F_p A_p^-1, "
                 "solve/pcd_pc.hpp) or lsc (PETSc's least-squares commutator); make bench compares them")
      .selection("linear solver/schur factorisation", "full", {"full", "lower", "upper", "diag"},
                 "PCFIELDSPLIT Schur factorisation of the SIMPLE preconditioner")
      .text("linear solver/petsc options", "",
            "more PETSc options, e.g. '-ksp_monitor -fieldsplit_1_pc_hypre_boomeramg_strong_threshold 0.5'; the "
            "command line overrides them")
      .integer("linear solver/preconditioner rebuild every", 20,
               "rebuild the SIMPLE preconditioner (selfp Schur matrix and its AMG hierarchy) at least every N "
               "steps and reuse it in between, where the matrix changes little (dt small); 1 = every step",
               1, 1000000)
      .real("linear solver/preconditioner rebuild growth", 1.5, "",
            "rebuild the preconditioner at the next step once GMRES needs more than this factor times the "
            "iterations of the step that built it",
            1.0)
      .real("linear solver/preconditioner rebuild dt change", 1.0, "",
            "rebuild the preconditioner once the time step's mass term a0 / dt (time/adaptive, BDF2) has changed by "
            "more than this fraction since it was built (1: by a factor 2; smaller changes are left to the "
            "'rebuild growth' test of the iterations)",
            0.0)
      .real("linear solver/preconditioner rebuild opening change", 0.05, "",
            "rebuild the preconditioner once the valve opening has moved by more than this since it was built, "
            "or the valve appeared or vanished (the resistive term changes the matrix most)",
            0.0)
      .text("linear solver/amg options",
            "-fieldsplit_1_pc_hypre_boomeramg_coarsen_type HMIS -fieldsplit_1_pc_hypre_boomeramg_interp_type ext+i "
            "-fieldsplit_1_pc_hypre_boomeramg_P_max 4 -fieldsplit_1_pc_hypre_boomeramg_strong_threshold 0.5 "
            "-fieldsplit_1_pc_hypre_boomeramg_agg_nl 1 "
            "-fieldsplit_1_pc_hypre_boomeramg_relax_type_down SOR/Jacobi "
            "-fieldsplit_1_pc_hypre_boomeramg_grid_sweeps_up 0",
            "BoomerAMG options of the Schur block (fieldsplit_1): HMIS coarsening with ext+i interpolation "
            "and one level of aggressive coarsening keep the operator complexity of the 125-point selfp "
            "matrix low; a V(1,0) cycle with one forward Gauss-Seidel sweep reads each level's matrix "
            "a quarter as often as hypre's symmetric V(1,1) for a few more GMRES iterations; empty = "
            "hypre's defaults")
      .boolean("linear solver/extrapolated initial guess", true,
               "start GMRES from the line through x^n and x^(n-1) at the new time (2 x^n - x^(n-1) at a fixed "
               "step; x^n + dt_(n+1)/dt_n (x^n - x^(n-1)) with adaptive steps) instead of x^n: GMRES's "
               "tolerance is relative to the right-hand side, so a closer start needs fewer iterations for the same accuracy; the first "
               "step of a run and the step after a checkpoint start from x^n (so a restart repeats it); with "
               "the implicit valve coupling x0 starts from the line less c' x1 and x1 from the line through "
               "the last two x1")
      .boolean("linear solver/direct matrix insertion", true,
               "add element matrices straight into PETSc's CSR arrays at positions found once (the pattern is "
               "fixed); false: MatSetValuesBlockedLocal for every cell (same values, slower)")
      .boolean("linear solver/cached cell geometry", true,
               "compute each cell's Jacobians and shape-function gradients at its Gauss points once and keep them "
               "(2.2 kB a cell; the element kernel takes a fifth less time); false: recompute them at every "
               "assembly (the same matrix bit for bit)")
      .boolean("linear solver/outlet correction", true,
               "with resistance or RCR outlets, correct the SIMPLE preconditioner for their low-rank term by "
               "Woodbury's identity (solve/low_rank_pc.hpp); false: GMRES meets that term unpreconditioned")
      .boolean("linear solver/fail on no convergence", true,
               "a step whose solve stops short is solved again once with a rebuilt preconditioner; if that stops "
               "short too, true: stop with exit 3, the last good state checkpointed and the likely cause named; "
               "false: accept the step with a warning (counted in summary.json unconverged_steps, monitor.csv "
               "converged = 0)");
}

namespace {
void insert_unless_set(const std::string& name, const std::string& value) {
  PetscBool set = PETSC_FALSE;
  PULMO_PETSC(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set));
  if (!set) PULMO_PETSC(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
}

bool option_set(const char* name) {
  PetscBool set = PETSC_FALSE;
  PULMO_PETSC(PetscOptionsHasName(nullptr, nullptr, name, &set));
  return set == PETSC_TRUE;
}

// "-a 1 -b -c x" -> {(-a, 1), (-b, ""), (-c, x)}
std::vector<std::pair<std::string, std::string>> parse_options(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream ss(text);
  std::string tok;
  while (ss >> tok) {
    if (tok.size() > 1 && tok[0] == '-' && !(std::isdigit(static_cast<unsigned char>(tok[1])) || tok[1] == '.'))
      out.push_back({tok, ""});
    else if (!out.empty() && out.back().second.empty())
      out.back().second = tok;
    else
      throw InputError(fmt::format("PETSc options '{}': value '{}' follows no option name", text, tok));
  }
  return out;
}
}  // namespace

void insert_petsc_options(const Parameters& prm, const std::string& command_line_options) {
  // The command line first: what it sets wins.
  for (const auto& [name, value] : parse_options(command_line_options))
    PULMO_PETSC(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
  for (const auto& [name, value] : parse_options(prm.get_text("linear solver/petsc options")))
    insert_unless_set(name, value);
  // PETSc was initialised without arguments: -log_view from here (the command line or the
  // parameter) must start the log, or PetscFinalize fails on it.
  PetscBool log_view = PETSC_FALSE;
  PULMO_PETSC(PetscOptionsHasName(nullptr, nullptr, "-log_view", &log_view));
  if (log_view) PULMO_PETSC(PetscLogDefaultBegin());
  insert_unless_set("-ksp_type", "gmres");
  insert_unless_set("-ksp_gmres_restart", std::to_string(prm.get_int("linear solver/gmres restart")));
  insert_unless_set("-ksp_max_it", std::to_string(prm.get_int("linear solver/max iterations")));
  insert_unless_set("-ksp_rtol", fmt::format("{:.17g}", prm.get_real("linear solver/relative tolerance")));
  insert_unless_set("-ksp_atol", fmt::format("{:.17g}", prm.get_real("linear solver/absolute tolerance")));
  insert_unless_set("-pc_type", "fieldsplit");
  insert_unless_set("-pc_fieldsplit_type", "schur");
  insert_unless_set("-pc_fieldsplit_schur_fact_type", prm.get_text("linear solver/schur factorisation"));
  insert_unless_set("-fieldsplit_0_ksp_type", "preonly");
  insert_unless_set("-fieldsplit_0_pc_type", "jacobi");
  insert_unless_set("-fieldsplit_1_ksp_type", "preonly");
  // The AMG options name the selfp block's prefix; PCD's Laplacian and LSC's inner solve
  // take the same ones under their own prefix.
  const auto amg_options = [&](const std::string& prefix) {
    for (auto [name, value] : parse_options(prm.get_text("linear solver/amg options"))) {
      if (name.rfind("-fieldsplit_1_", 0) == 0) name = "-" + prefix + name.substr(14);
      insert_unless_set(name, value);
    }
  };
  const std::string schur = prm.get_text("linear solver/schur complement");
  if (schur == "pcd") {
    // A11 is only the Schur KSP's nominal preconditioning matrix: the shell ignores it,
    // and selfp's product B diag(F)^-1 B^T is not formed.
    insert_unless_set("-pc_fieldsplit_schur_precondition", "a11");
    insert_unless_set("-fieldsplit_1_pc_type", "none");  // replaced by the shell after the first set-up
    amg_options("pcd_laplacian_");
  } else if (schur == "lsc") {
    insert_unless_set("-pc_fieldsplit_schur_precondition", "self");
    insert_unless_set("-fieldsplit_1_pc_type", "lsc");
    insert_unless_set("-fieldsplit_1_lsc_pc_type", "hypre");
    amg_options("fieldsplit_1_lsc_");
  } else {
    insert_unless_set("-pc_fieldsplit_schur_precondition", "selfp");
    insert_unless_set("-fieldsplit_1_pc_type", "hypre");
    insert_unless_set("-fieldsplit_1_pc_hypre_type", "boomeramg");
    amg_options("fieldsplit_1_");
  }
}

LinearSolver::LinearSolver(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs,
                           const Parameters& prm)
    : outlet_correction_(prm.get_bool("linear solver/outlet correction")),
      outlet_models_(!prm.get_text("boundary conditions/resistance").empty() ||
                     !prm.get_text("boundary conditions/rcr").empty()) {
  PULMO_PETSC(KSPCreate(dofs.comm(), &ksp_));
  dofs.field_index_sets(velocity_, pressure_);
  if (prm.get_text("linear solver/schur complement") == "pcd")
    pcd_ = std::make_unique<PressureConvectionDiffusion>(mesh, dofs, bcs);
}

void LinearSolver::set_step_state(Vec convecting, const kernels::FluidCoefficients& k, const riis::ValveBand* band) {
  if (pcd_) pcd_->set_state(convecting, k, band);
}

void LinearSolver::install_pressure_convection_diffusion(PC fieldsplit) {
  // The fieldsplit's sub-KSPs exist after its set-up: [A00's inside S, S's own].
  PetscInt n = 0;
  KSP* sub = nullptr;
  PULMO_PETSC(PCFieldSplitGetSubKSP(fieldsplit, &n, &sub));
  PC schur = nullptr;
  PULMO_PETSC(KSPGetPC(sub[n - 1], &schur));
  PULMO_PETSC(PetscFree(sub));
  PetscBool shell = PETSC_FALSE;
  PULMO_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(schur), PCSHELL, &shell));
  if (!shell) pcd_->install(schur);
}

LinearSolver::~LinearSolver() {
  KSPDestroy(&ksp_);
  ISDestroy(&velocity_);
  ISDestroy(&pressure_);
}

LinearSolver::Result LinearSolver::solve(Mat op, Mat pmat, Vec b, Vec x, bool rebuild_preconditioner,
                                        double relative_tolerance) {
  Result r;
  double t0 = MPI_Wtime();
  // Reuse keeps the PC (and inside it the fieldsplit sub-matrices, selfp and BoomerAMG)
  // built from an earlier matrix; GMRES itself always applies the current operator `op`,
  // so the solution still meets the tolerance of this step's system.
  const bool rebuild = rebuild_preconditioner || !configured_;
  PULMO_PETSC(KSPSetReusePreconditioner(ksp_, rebuild ? PETSC_FALSE : PETSC_TRUE));
  PULMO_PETSC(KSPSetOperators(ksp_, op, pmat));
  if (!configured_) {
    PULMO_PETSC(KSPSetInitialGuessNonzero(ksp_, PETSC_TRUE));
    PULMO_PETSC(KSPSetFromOptions(ksp_));
    // The splits after the options: PCFieldSplitSetIS acts only once the type is fieldsplit.
    PC pc;
    PULMO_PETSC(KSPGetPC(ksp_, &pc));
    PetscBool fieldsplit = PETSC_FALSE;
    PULMO_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(pc), PCFIELDSPLIT, &fieldsplit));
    if (fieldsplit) {
      PULMO_PETSC(PCFieldSplitSetIS(pc, "0", velocity_));
      PULMO_PETSC(PCFieldSplitSetIS(pc, "1", pressure_));
      fieldsplit_ = pc;
    }
    require_input(!pcd_ || fieldsplit_,
                  "parameter 'linear solver/schur complement' = pcd needs the fieldsplit preconditioner, but "
                  "-pc_type is not fieldsplit");
    // Resistance or RCR outlets: their low-rank term gets Woodbury's correction.
    PetscBool low_rank = PETSC_FALSE;
    PULMO_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(op), MATLRC, &low_rank));
    if (low_rank && outlet_correction_) {
      wrap_low_rank_preconditioner(ksp_, op);
      PULMO_PETSC(KSPSetOperators(ksp_, op, pmat));
    }
    // With that term, GMRES preconditions from the right and stops on the true residual:
    // left-preconditioned, the outlets' large R_k weigh the preconditioned residual so that
    // steps whose true residual already met the tolerance kept iterating (the tree at steady
    // state: 12 iterations a step where pressure outlets took none). The options win. The
    // two-way coupling's own columns are small (E_RV dt, dt / C_AR): alone they keep the
    // left preconditioning, which took 42 iterations a step where the right one took 97
    // (patient-a, demo, 0.15-0.25 s).
    if (low_rank && outlet_models_ && !option_set("-ksp_pc_side") && !option_set("-ksp_norm_type")) {
      PULMO_PETSC(KSPSetPCSide(ksp_, PC_RIGHT));
      PULMO_PETSC(KSPSetNormType(ksp_, KSP_NORM_UNPRECONDITIONED));
    }
    configured_ = true;
  }
  PULMO_PETSC(KSPSetUp(ksp_));
  if (pcd_ && rebuild) install_pressure_convection_diffusion(fieldsplit_);
  double t1 = MPI_Wtime();
  PetscReal rtol = 0, abstol = 0, dtol = 0;
  PetscInt max_its = 0;
  PULMO_PETSC(KSPGetTolerances(ksp_, &rtol, &abstol, &dtol, &max_its));
  if (relative_tolerance > 0) PULMO_PETSC(KSPSetTolerances(ksp_, relative_tolerance, abstol, dtol, max_its));
  PULMO_PETSC(KSPSolve(ksp_, b, x));
  if (relative_tolerance > 0) PULMO_PETSC(KSPSetTolerances(ksp_, rtol, abstol, dtol, max_its));
  r.setup_s = t1 - t0;
  r.solve_s = MPI_Wtime() - t1;
  PetscInt its = 0;
  PULMO_PETSC(KSPGetIterationNumber(ksp_, &its));
  KSPConvergedReason reason;
  PULMO_PETSC(KSPGetConvergedReason(ksp_, &reason));
  r.iterations = static_cast<int>(its);
  r.preconditioner_rebuilt = rebuild;
  r.converged = reason > 0;
  r.reason = KSPConvergedReasons[reason];
  return r;
}

}  // namespace pulmo::fsi::solve
