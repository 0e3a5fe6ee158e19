// pulmo-fsi: blood flow in the pulmonary artery with the pulmonary valve as a Resistive
// Immersed Implicit Surface (thesis 2.2, 2.5; Scenario Trial 4.3).
//
// Sample runs:
//   pulmo-fsi --mesh hex.vtu --valve valve.vtp --bc bc.csv --prm fsi.prm -o RUN
//   mpirun -np 2 pulmo-fsi --mesh hex.vtu --valve valve.vtp --bc bc.csv --prm fsi.prm -o RUN -ksp_monitor
//   pulmo-fsi --mesh hex.vtu --valve valve.vtp --bc bc.csv --prm fsi.prm -o RUN2 --restart RUN
//   pulmo-fsi --mesh hex.vtu --valve valve.vtp --prm fsi.prm --set circulation/coupling=two-way
//     --set "circulation/parameter file=circ/circulation.used.prm"
//     --set "boundary conditions/pressure=inlet: p_RV; outlet_1: p_AR_PUL; outlet_2: p_AR_PUL" -o RUN
//
// Description: a thin main over pulmo::fsi::time::Simulation (solver/fsi/time): parse,
// read and check the inputs, run the time loop, write provenance. PETSc options after the
// stage's own options (single dash) reach PETSc and override the parameter file's.
#include <petscsys.h>

#include <filesystem>

#include <CLI/CLI.hpp>

#include "pipeline/atomic_file.hpp"

#include "pipeline/log.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/stage.hpp"
#include "solver/fsi/fsi_parameters.hpp"
#include "solver/fsi/solve/linear_solver.hpp"
#include "solver/fsi/time/simulation.hpp"

namespace {

// PetscFinalize on the way out; skipped when an exception leaves with several ranks
// (Stage::run then aborts them all, and a collective finalize could hang).
struct PetscSession {
  PetscSession() {
    if (PetscInitializeNoArguments()) throw pulmo::InternalError("pulmo-fsi: PetscInitialize failed");
  }
  ~PetscSession() {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (std::uncaught_exceptions() == 0 || size == 1) PetscFinalize();
  }
};

}  // namespace

int main(int argc, char** argv) {
  pulmo::Stage stage({"pulmo-fsi", "3D blood flow with a resistive immersed valve (RIIS), prescribed or full-FSI motion",
                      "Q1-Q1 hexahedra, SUPG-PSPG (VMS, thesis eq. 2.17), BDF1 with semi-implicit convection,\n"
                      "backflow stabilisation, RIIS valve (thesis 2.2, 2.5), GMRES + SIMPLE (PCFIELDSPLIT) in\n"
                      "parallel (PETSc, Scotch partition). Outputs in RUN/: fields.xdmf (+ HDF5),\n"
                      "valve-NNNNNN.vtp, monitor.csv, summary.json, run.log, checkpoint/.",
                      "  pulmo-fsi --mesh hex.vtu --valve valve.vtp --bc bc.csv --prm fsi.prm -o RUN\n"
                      "  mpirun -np 2 pulmo-fsi ... -o RUN -ksp_monitor\n"
                      "  pulmo-fsi ... -o RUN2 --restart RUN"});
  pulmo::fsi::declare_fsi_parameters(stage.parameters());
  std::string mesh_file, bc_file, out, restart;
  std::vector<std::string> valves;
  stage.input("--mesh", mesh_file, "volume mesh (.vtu, hexahedra, metres)");
  stage.input("--bc", bc_file, "boundary pressures/flow rates over time (bc.csv)", false);
  stage.cli().add_option("--valve", valves, "valve surface (.vtp, pipeline/README.md); repeat for several")->type_name("FILE");
  stage.cli().add_option("--restart", restart, "continue from RUN/checkpoint of an earlier run")->type_name("RUN");
  long cycles = 0;
  stage.cli()
      .add_option("--cycles", cycles,
                   "two-way coupling: run N coupled beats (sets circulation/cycles; the window must be one period)")
      ->type_name("N");
  stage.output("-o,--output", out, "run folder");
  stage.cli().allow_extras();
  return stage.run(argc, argv, [&] {
    for (const auto& v : valves) {
      pulmo::require_readable_file(v, "valve surface");
      stage.add_input_file(v);
    }
    std::string petsc_options;
    for (const auto& a : stage.cli().remaining()) {
      if (a.size() > 1 && a[0] == '-' && a[1] == '-')
        throw pulmo::InputError("command line: unknown option '" + a + "' (see --help)");
      petsc_options += (petsc_options.empty() ? "" : " ") + a;
    }
    if (cycles != 0) stage.parameters().set("circulation/cycles", std::to_string(cycles), "--cycles");
    if (!stage.parameters().get_text("circulation/parameter file").empty())
      stage.add_input_file(stage.parameters().get_text("circulation/parameter file"));
    PetscSession petsc;
    pulmo::fsi::solve::insert_petsc_options(stage.parameters(), petsc_options);
    const auto& prm = stage.parameters();
    pulmo::fsi::time::SimulationInputs in;
    in.mesh = pulmo::fsi::mesh::read_hex_mesh(mesh_file);
    pulmo::Table bc;
    if (!bc_file.empty()) {
      bc = pulmo::read_csv(bc_file);
      pulmo::schema::check_bc_table(bc);
      in.bc_table = &bc;
    }
    const std::string motion = prm.get_text("valve/motion");
    for (const auto& v : valves)
      in.surfaces.push_back(pulmo::fsi::riis::load_valve_surface(v, motion != "none"));
    in.valve_files = valves;
    in.output_folder = out;
    in.restart_folder = restart;
    if (!restart.empty())
      pulmo::require_input(std::filesystem::is_directory(restart), "--restart " + restart + ": no such run folder");
    stage.facts()["length_unit_assumed"] = "m";
    int size = 1;
    MPI_Comm_size(PETSC_COMM_WORLD, &size);
    stage.facts()["ranks"] = size;
    {
      pulmo::fsi::time::Simulation sim(PETSC_COMM_WORLD, prm, std::move(in));
      if (pulmo::log::is_root()) pulmo::log::set_log_file(out + "/run.log");
      pulmo::log::info("pulmo-fsi: {} ranks; output in {}", size, out);
      const auto summary = sim.run();
      if (pulmo::log::is_root()) stage.write_provenance(out + "/fsi");
    }
    return 0;
  });
}
