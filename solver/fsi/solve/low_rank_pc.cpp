#include "solver/fsi/solve/low_rank_pc.hpp"

#include <petscksp.h>

#include <algorithm>
#include <vector>

#include <Eigen/Dense>

#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::solve {
namespace {

struct Woodbury {
  PC inner = nullptr;
  std::vector<Vec> u, w;          // the columns of U and W = P^-1 U
  std::vector<double> c;          // diag(c) [Pa s/m^3]
  Eigen::MatrixXd utw;            // U^T W, the same on every rank
  Eigen::PartialPivLU<Eigen::MatrixXd> s;  // diag(1/c) + U^T W
  std::vector<PetscScalar> t;
};

// The current operator's diagonal c (a two-way coupling changes it every step while P is
// reused); refactors the small matrix when it changed.
PetscErrorCode update_diagonal(PC pc, Woodbury* wb, bool force) {
  PetscFunctionBeginUser;
  Mat amat = nullptr, pmat = nullptr, a = nullptr, u = nullptr, v = nullptr;
  Vec c = nullptr;
  PetscCall(PCGetOperators(pc, &amat, &pmat));
  PetscCall(MatLRCGetMats(amat, &a, &u, &c, &v));
  const PetscScalar* cv = nullptr;
  PetscCall(VecGetArrayRead(c, &cv));
  bool changed = force;
  for (size_t j = 0; j < wb->c.size(); ++j) {
    changed = changed || wb->c[j] != PetscRealPart(cv[j]);
    wb->c[j] = PetscRealPart(cv[j]);
  }
  PetscCall(VecRestoreArrayRead(c, &cv));
  if (changed) {
    Eigen::MatrixXd s = wb->utw;
    for (size_t j = 0; j < wb->c.size(); ++j) s(j, j) += 1.0 / std::max(wb->c[j], 1e-300);  // c = 0: no correction
    wb->s.compute(s);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode destroy(PC pc) {
  PetscFunctionBeginUser;
  Woodbury* wb = nullptr;
  PetscCall(PCShellGetContext(pc, &wb));
  for (auto& v : wb->u) PetscCall(VecDestroy(&v));
  for (auto& v : wb->w) PetscCall(VecDestroy(&v));
  PetscCall(PCDestroy(&wb->inner));
  delete wb;
  PetscFunctionReturn(0);
}

PetscErrorCode set_up(PC pc) {
  PetscFunctionBeginUser;
  Woodbury* wb = nullptr;
  PetscCall(PCShellGetContext(pc, &wb));
  Mat amat = nullptr, pmat = nullptr;
  PetscCall(PCGetOperators(pc, &amat, &pmat));
  // The inner PC is rebuilt here and only here: it must stay the P of W = P^-1 U. Left to
  // itself, its first PCApply after the matrix's values change rebuilds it (a new matrix
  // state, and it does not see the KSP's reuse flag): every step paid a full fieldsplit and
  // BoomerAMG set-up, and W belonged to an older P, so the correction was inconsistent.
  PetscCall(PCSetReusePreconditioner(wb->inner, PETSC_FALSE));
  PetscCall(PCSetOperators(wb->inner, pmat, pmat));
  PetscCall(PCSetUp(wb->inner));
  PetscCall(PCSetReusePreconditioner(wb->inner, PETSC_TRUE));
  const int m = static_cast<int>(wb->u.size());
  wb->utw.resize(m, m);
  for (int j = 0; j < m; ++j) {
    PetscCall(PCApply(wb->inner, wb->u[j], wb->w[j]));
    PetscCall(VecMDot(wb->w[j], m, wb->u.data(), wb->t.data()));
    for (int i = 0; i < m; ++i) wb->utw(i, j) = PetscRealPart(wb->t[i]);
  }
  // The outlets' diagonal from the current operator (R_k, an RCR outlet's dt-dependent
  // implicit resistance, or a coupled column's).
  PetscCall(update_diagonal(pc, wb, true));
  PetscFunctionReturn(0);
}

PetscErrorCode apply(PC pc, Vec x, Vec y) {
  PetscFunctionBeginUser;
  Woodbury* wb = nullptr;
  PetscCall(PCShellGetContext(pc, &wb));
  PetscCall(update_diagonal(pc, wb, false));
  PetscCall(PCApply(wb->inner, x, y));
  const int m = static_cast<int>(wb->u.size());
  PetscCall(VecMDot(y, m, wb->u.data(), wb->t.data()));
  Eigen::VectorXd t(m);
  for (int i = 0; i < m; ++i) t[i] = PetscRealPart(wb->t[i]);
  const Eigen::VectorXd z = wb->s.solve(t);
  for (int i = 0; i < m; ++i) wb->t[i] = -z[i];
  PetscCall(VecMAXPY(y, m, wb->t.data(), wb->w.data()));
  PetscFunctionReturn(0);
}

}  // namespace

void wrap_low_rank_preconditioner(KSP ksp, Mat op) {
  Mat a = nullptr, u = nullptr, v = nullptr;
  Vec c = nullptr;
  PULMO_PETSC(MatLRCGetMats(op, &a, &u, &c, &v));
  auto* wb = new Woodbury;
  PULMO_PETSC(KSPGetPC(ksp, &wb->inner));
  PULMO_PETSC(PetscObjectReference(reinterpret_cast<PetscObject>(wb->inner)));
  PetscInt m = 0;
  PULMO_PETSC(MatGetSize(u, nullptr, &m));
  wb->c.resize(static_cast<size_t>(m));  // filled from the operator at each set-up
  for (PetscInt j = 0; j < m; ++j) {
    Vec column = nullptr, copy = nullptr;
    PULMO_PETSC(MatDenseGetColumnVecRead(u, j, &column));
    PULMO_PETSC(VecDuplicate(column, &copy));
    PULMO_PETSC(VecCopy(column, copy));
    PULMO_PETSC(MatDenseRestoreColumnVecRead(u, j, &column));
    wb->u.push_back(copy);
    PULMO_PETSC(VecDuplicate(copy, &copy));
    wb->w.push_back(copy);
  }
  wb->t.resize(static_cast<size_t>(m));
  PC shell = nullptr;
  PULMO_PETSC(PCCreate(PetscObjectComm(reinterpret_cast<PetscObject>(ksp)), &shell));
  PULMO_PETSC(PCSetType(shell, PCSHELL));
  PULMO_PETSC(PCShellSetContext(shell, wb));
  PULMO_PETSC(PCShellSetSetUp(shell, set_up));
  PULMO_PETSC(PCShellSetApply(shell, apply));
  PULMO_PETSC(PCShellSetDestroy(shell, destroy));
  PULMO_PETSC(PCShellSetName(shell, "Woodbury correction of the outlets' low-rank term"));
  PULMO_PETSC(KSPSetPC(ksp, shell));
  PULMO_PETSC(PCDestroy(&shell));  // the KSP holds it
}

}  // namespace pulmo::fsi::solve
