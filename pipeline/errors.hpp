// Errors every stage raises. A stage's main turns them into one sentence and an exit
// code (pulmo::run_stage): the type says whose fault it was, the message says what.
#pragma once
#include <stdexcept>
#include <string>

namespace pulmo {

enum ExitCode : int {
  exit_success = 0,
  exit_input_error = 1,     // the user's input is wrong: a file, a parameter, a geometry
  exit_internal_error = 2,  // a bug in Pulmo: an invariant did not hold
  exit_numerical_error = 3  // the computation failed: divergence, NaN, no convergence
};

// The user's input is wrong. The message names the file and the bad value.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A numerical failure (NaN, divergence). The stage saves what it can before throwing.
struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An invariant of Pulmo's own code failed.
struct InternalError : std::logic_error {
  using std::logic_error::logic_error;
};

// Input checks are always on (MFEM_VERIFY's rule): throw an InputError with `message`.
inline void require_input(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

inline void require_internal(bool condition, const std::string& message) {
  if (!condition) throw InternalError(message);
}

}  // namespace pulmo
