// The preconditioner for an operator A + U diag(c) U^T (PETSc MATLRC: the resistance and
// RCR outlets' implicit term, U's columns the outlets' flux vectors): the SIMPLE
// preconditioner P of A alone, corrected by Woodbury's identity,
//   M^-1 = P^-1 - W (diag(1/c) + U^T W)^-1 U^T P^-1,   W = P^-1 U,
// which is exact where P^-1 is A^-1. Without it GMRES meets every outlet's rank-one term
// unpreconditioned (measured on the 16-outlet tree: issue 21). W takes one application of
// P per outlet whenever P is rebuilt; each application then adds two small dense products.
#pragma once
#include <petscksp.h>

namespace pulmo::fsi::solve {

// Replaces `ksp`'s preconditioner (already configured, e.g. the fieldsplit of the options)
// by a PCSHELL that applies it with the correction for the low-rank part of `op` (a
// MATLRC). The original PC becomes the inner one. Collective.
void wrap_low_rank_preconditioner(KSP ksp, Mat op);

}  // namespace pulmo::fsi::solve
