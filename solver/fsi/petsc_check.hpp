// Every PETSc call is checked (PETSc's own rule): a failure becomes an InternalError that
// names the call, so Stage::run prints one line and aborts every rank.
#pragma once
#include <petscsys.h>

#include <string>

#include "pipeline/errors.hpp"

namespace pulmo::fsi {
inline void petsc_check(PetscErrorCode ierr, const char* call) {
  if (ierr) throw InternalError(std::string("pulmo-fsi: PETSc call failed: ") + call + " (error " + std::to_string(static_cast<int>(ierr)) + ")");
}
}  // namespace pulmo::fsi
#define PULMO_PETSC(call) ::pulmo::fsi::petsc_check((call), #call)
