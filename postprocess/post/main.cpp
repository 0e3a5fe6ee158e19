// pulmo-post: hemodynamic quantities, plots, images and a report from a pulmo-fsi run.
//
// Purpose: what thesis 4.3-4.5 read in ParaView by hand -- wall shear stress and its
// time-averaged indices, Q-criterion isosurfaces, the pressure jump between spherical
// control volumes across the valve, the maximum velocity on a slice upstream of the
// valve, the mean pressure at the bifurcation, flow rates and forces per boundary -- plus
// the solver's own c(t), valve events and fluid stress jump, as CSV, .vtu/.vtp/XDMF, PNG
// and POST/report.html.
//
// Sample runs:
//   pulmo-post --run RUN --mesh hex.vtu -o POST
//   pulmo-post --run RUN -o POST --set steps/interval=0.1,0.5 --set images/times=0.25,0.35
//
// Images need an X display (Debian's VTK 9.1 renders through X only): without DISPLAY
// the stage re-executes itself once under `xvfb-run -a`.
#include <mpi.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pipeline/provenance.hpp"
#include "pipeline/stage.hpp"
#include "postprocess/post/postprocess.hpp"

namespace {

bool wants_info_only(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    for (const char* f : {"-h", "--help", "--version", "--print-parameters"})
      if (std::strcmp(argv[i], f) == 0) return true;
  return false;
}

// Without a display, run again under xvfb-run (once: PULMO_POST_XVFB marks the child).
void reexec_under_xvfb_if_needed(int argc, char** argv) {
  const char* display = std::getenv("DISPLAY");
  if ((display && *display) || std::getenv("PULMO_POST_XVFB") || wants_info_only(argc, argv)) return;
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) return;  // images will report the problem
  setenv("PULMO_POST_XVFB", "1", 1);
  std::vector<char*> args{const_cast<char*>("xvfb-run"), const_cast<char*>("-a"),
                          const_cast<char*>("-s"), const_cast<char*>("-screen 0 1920x1200x24")};
  for (int i = 0; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execvp("xvfb-run", args.data());
}

}  // namespace

int main(int argc, char** argv) {
  reexec_under_xvfb_if_needed(argc, argv);
  MPI_Init(&argc, &argv);
  pulmo::Stage stage({"pulmo-post",
                      "WSS, TAWSS/OSI/RRT, Q-criterion, control-volume pressure jumps, slices, plots, images, report",
                      "Reads a pulmo-fsi run folder (fields.xdmf + HDF5 steps, valve-NNNNNN.vtp, monitor.csv,\n"
                      "summary.json) and the hex mesh the solver read, and computes over every output step (or\n"
                      "steps/interval, steps/stride) the quantities of thesis 4.3-4.5. See postprocess/post/README.md.",
                      "  pulmo-post --run RUN --mesh hex.vtu -o POST\n"
                      "  pulmo-post --run RUN -o POST --set steps/interval=0.1,0.5 --set images/times=0.3"});
  pulmo::post::declare_post_parameters(stage.parameters());
  pulmo::post::PostPaths paths;
  // A folder, so not a Stage::input (those are files); its files go into provenance.
  stage.cli().add_option("--run", paths.run, "the pulmo-fsi run folder")->required();
  stage.input("--mesh", paths.mesh, "the hex .vtu the solver read (default: named in RUN/fsi.provenance.json)", false);
  stage.input("--circulation", paths.circulation,
              "the 0D model alone, pulmo-circulation's circulation.csv: its Q_PV beside the 3D inflow", false);
  stage.output("-o,--output", paths.out, "output folder");
  const int code = stage.run(argc, argv, [&] {
    pulmo::post::ProvenanceHooks hooks;
    hooks.add_input = [&](const std::string& f) { stage.add_input_file(f); };
    hooks.record_facts = [&](const nlohmann::json& facts) { stage.facts().update(facts); };
    hooks.write_sidecars = [&](const std::string& out) { stage.write_provenance(out); };
    hooks.provenance = [&] { return pulmo::provenance_json(stage.provenance()); };
    hooks.used_prm = [&] { return stage.used_prm(); };
    pulmo::post::postprocess_run(stage.parameters(), paths, hooks);
    return 0;
  });
  MPI_Finalize();
  return code;
}
