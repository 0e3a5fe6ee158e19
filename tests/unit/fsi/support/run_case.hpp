// Runs pulmo-fsi's Simulation in-process on a mesh built by the test (collective).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/fsi/mesh/hex_mesh.hpp"
#include "solver/fsi/riis/immersed_surface.hpp"

namespace pulmo::fsi::testing {

struct CaseResult {
  std::vector<double> solution;  // u, v, w, p per node, input order
  nlohmann::json summary;
};

// `settings`: "subsection/key=value" assignments over the defaults. PETSc's options are
// cleared first, so each case starts from the solver defaults.
CaseResult run_case(mesh::HexMesh mesh, const std::vector<std::string>& settings, const std::string& output,
                    std::vector<std::unique_ptr<riis::ImmersedSurface>> surfaces = {},
                    const std::string& petsc_options = "", const std::string& restart = "");

std::string scratch_folder(const std::string& name);  // under the build tree, emptied

// Column `name` of FOLDER/monitor.csv (runtime_error when it has none).
std::vector<double> monitor_column(const std::string& folder, const std::string& name);

// max_i |a_i - reference_i| / max_i |reference_i| (the restart tests' measure; same sizes).
double max_relative_difference(const std::vector<double>& a, const std::vector<double>& reference);

}  // namespace pulmo::fsi::testing
