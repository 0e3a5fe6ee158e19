// Index types of pulmo-fsi (DOLFINx's rule): 32-bit indices for what a rank holds
// locally, 64-bit for numbers that count the whole mesh. PETSc's own PetscInt (32-bit in
// Debian's build) is reached only through to_petsc(), which refuses an overflow.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pipeline/errors.hpp"

namespace pulmo::fsi {

using LocalIndex = std::int32_t;
using GlobalIndex = std::int64_t;
using Vec3 = Eigen::Vector3d;

constexpr int dofs_per_node = 4;  // u, v, w, p interleaved
constexpr int nodes_per_hex = 8;
constexpr int nodes_per_quad = 4;

template <class PetscIntT>
PetscIntT to_petsc(GlobalIndex i) {
  require_internal(i >= 0 && i <= static_cast<GlobalIndex>(std::numeric_limits<PetscIntT>::max()),
                   "pulmo-fsi: index " + std::to_string(i) + " does not fit PETSc's integer type");
  return static_cast<PetscIntT>(i);
}

}  // namespace pulmo::fsi
