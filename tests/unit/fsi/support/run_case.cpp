#include "support/run_case.hpp"

#include <petscsys.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "pipeline/log.hpp"
#include "solver/fsi/fsi_parameters.hpp"
#include "solver/fsi/solve/linear_solver.hpp"
#include "solver/fsi/time/simulation.hpp"

namespace pulmo::fsi::testing {

std::string scratch_folder(const std::string& name) {
  const std::string dir = std::string(PULMO_BINARY_DIR) + "/tests/fsi-scratch/" + name;
  int rank = 0, initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  if (initialised) MPI_Barrier(MPI_COMM_WORLD);
  return dir;
}

std::vector<double> monitor_column(const std::string& folder, const std::string& name) {
  std::ifstream in(folder + "/monitor.csv");
  std::string line, cell;
  std::getline(in, line);
  int index = -1, i = 0;
  for (std::stringstream ss(line); std::getline(ss, cell, ','); ++i)
    if (cell == name) index = i;
  if (index < 0) throw std::runtime_error(folder + "/monitor.csv has no column " + name);
  std::vector<double> v;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    for (int k = 0; std::getline(ss, cell, ','); ++k)
      if (k == index) v.push_back(std::stod(cell));
  }
  return v;
}

double max_relative_difference(const std::vector<double>& a, const std::vector<double>& reference) {
  double scale = 0, diff = 0;
  for (size_t i = 0; i < reference.size(); ++i) {
    scale = std::max(scale, std::abs(reference[i]));
    diff = std::max(diff, std::abs(a.at(i) - reference[i]));
  }
  return diff / scale;
}

CaseResult run_case(mesh::HexMesh mesh, const std::vector<std::string>& settings, const std::string& output,
                    std::vector<std::unique_ptr<riis::ImmersedSurface>> surfaces, const std::string& petsc_options,
                    const std::string& restart) {
  Parameters prm;
  declare_fsi_parameters(prm);
  prm.set("output/progress", "false", "test");
  for (const auto& s : settings) prm.set_assignment(s, "test");
  PetscOptionsClear(nullptr);
  solve::insert_petsc_options(prm, petsc_options);
  log::set_level(log::Level::quiet);
  time::SimulationInputs in;
  in.mesh = std::move(mesh);
  in.surfaces = std::move(surfaces);
  in.output_folder = output;
  in.restart_folder = restart;
  time::Simulation sim(MPI_COMM_WORLD, prm, std::move(in));
  CaseResult r;
  r.summary = sim.run();
  r.solution = sim.solution();
  return r;
}

}  // namespace pulmo::fsi::testing
