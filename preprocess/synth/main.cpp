// pulmo-synth: synthetic inputs with a known right answer.
//
// Purpose:     a segmentation-like pulmonary artery with its hand-picked landmarks and
//              ground truth (`artery`), and a generic trileaflet valve template in its
//              own frame (`valve`), the stand-in for the Zygote model of thesis 3.2.1.
// Sample runs: pulmo-synth artery --preset patient-a -o data/cases/patient-a
//              pulmo-synth artery --preset patient-b --set landmarks/noise=0 -o /tmp/b
//              pulmo-synth artery --preset tree -o data/cases/tree
//              pulmo-synth valve -o data/valve/template.vtp
// Description: see preprocess/synth/README.md; anatomy after thesis 1.2, 3.1 and 3.2.
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/synth_parameters.hpp"
#include "preprocess/synth/valve_template.hpp"

#include <vtkPolyData.h>

namespace {

const char* usage =
    "pulmo-synth: synthetic patients and the generic valve template\n"
    "Usage:\n"
    "  pulmo-synth artery --preset patient-a|patient-b|tree -o DIR [options]\n"
    "  pulmo-synth valve -o template.vtp [options]\n"
    "Run `pulmo-synth artery --help` or `pulmo-synth valve --help` for the options and parameters.\n";

int run_artery(int argc, char** argv) {
  pulmo::Stage stage({"pulmo-synth", "synthetic pulmonary artery (mm, open, rough) with landmarks and ground truth",
                      "Writes DIR/artery-open.stl, DIR/artery-open.vtp (millimetres, three open ends: RVOT\n"
                      "inlet, RPA, LPA), DIR/landmarks.json (six stent vertices, three commissures, ring\n"
                      "plane; with hand-picking noise) and DIR/truth.json (the generator's ground truth,\n"
                      "read by tests only). Anatomy after thesis 1.2 and 3.1; landmarks after 3.2.2.\n"
                      "--preset tree (or artery/generations > 1): patient-a's root, then uneven Murray\n"
                      "bifurcations below the RPA and LPA, 2^generations outlets each opened by its own\n"
                      "plane (16 by default, down to 1.5 mm across).",
                      "  pulmo-synth artery --preset patient-a -o data/cases/patient-a\n"
                      "  pulmo-synth artery --preset patient-b --set landmarks/noise=0 -o /tmp/b\n"
                      "  pulmo-synth artery --preset tree -o data/cases/tree\n"
                      "  pulmo-synth artery --preset tree --set artery/generations=7 --set mesh/target_triangles=150000 -o /tmp/t"});
  stage.cli().name("pulmo-synth artery");
  pulmo::synth::declare_artery_parameters(stage.parameters());
  std::string dir, preset = "patient-a";
  stage.output("-o,--output", dir, "output folder (created if missing)");
  stage.cli().add_option("--preset", preset, "patient-a, patient-b or tree: the defaults of every artery/ key");
  return stage.run(argc, argv, [&] {
    const auto request = pulmo::synth::read_artery_parameters(stage.parameters(), preset);
    pulmo::log::info("preset {}; writing millimetres (a segmentation export's unit)", preset);
    const auto result = pulmo::synth::generate_artery(request.shape, request.meshing, request.landmarks);
    pulmo::ensure_directory(dir);
    const std::string names[] = {"artery-open.stl", "artery-open.vtp", "landmarks.json", "truth.json"};
    pulmo::OutputSet outputs;
    std::vector<std::string> temp;
    for (const auto& n : names) temp.push_back(outputs.add(dir + "/" + n));
    pulmo::write_surface(result.surface, temp[0]);
    pulmo::write_surface(result.surface, temp[1]);
    pulmo::write_text_file(temp[2], pulmo::synth::landmarks_json(result.noisy, request.landmarks.noise,
                                                                 request.landmarks.seed).dump(2) + "\n");
    pulmo::write_text_file(temp[3], result.truth.dump(2) + "\n");
    outputs.commit_all();
    stage.facts()["length_unit_written"] = "mm";
    stage.facts()["preset"] = preset;
    for (const auto& n : names) stage.write_provenance(dir + "/" + n);
    pulmo::log::info("wrote {}/{{artery-open.stl, artery-open.vtp, landmarks.json, truth.json}}", dir);
    return 0;
  });
}

int run_valve(int argc, char** argv) {
  pulmo::Stage stage({"pulmo-synth", "generic trileaflet valve template in its own frame (mm)",
                      "Writes a .vtp with the three closed leaflets (point data LeafletId, Attachment,\n"
                      "FreeEdge, OpenDisplacement, Normals pointing downstream) and the stent in field\n"
                      "data (StentVertices 6x3, StentRing nx3, Commissures 3x3, AnnulusRadius, LengthUnit).\n"
                      "Frame: z = valve axis downstream, origin = annulus centre (thesis 3.2.1-3.2.3).",
                      "  pulmo-synth valve -o data/valve/template.vtp"});
  stage.cli().name("pulmo-synth valve");
  pulmo::synth::declare_valve_parameters(stage.parameters());
  std::string out;
  stage.output("-o,--output", out, "the template surface (.vtp)");
  return stage.run(argc, argv, [&] {
    if (pulmo::lowercase_extension(out) != ".vtp")
      throw pulmo::InputError(out + ": the valve template is written as .vtp (it carries point and field data)");
    const auto shape = pulmo::synth::read_valve_parameters(stage.parameters());
    auto valve = pulmo::synth::build_valve_template(shape);
    pulmo::log::info("valve template: {} points, {} triangles, annulus radius {} mm (template frame, mm)",
                     valve->GetNumberOfPoints(), valve->GetNumberOfCells(), shape.annulus_radius);
    pulmo::write_surface(valve, out);
    stage.facts()["length_unit_written"] = "mm";
    stage.write_provenance(out);
    return 0;
  });
}

}  // namespace

int main(int argc, char** argv) {
  const std::string sub = argc > 1 ? argv[1] : "";
  if (sub == "artery" || sub == "valve") {
    // The subcommand's stage sees "pulmo-synth <sub>" as its program name.
    std::string program = std::string("pulmo-synth ") + sub;
    std::vector<char*> args{program.data()};
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    const int n = static_cast<int>(args.size());
    return sub == "artery" ? run_artery(n, args.data()) : run_valve(n, args.data());
  }
  if (sub == "-h" || sub == "--help") {
    std::cout << usage;
    return 0;
  }
  if (sub == "--version") {
    std::vector<char*> args{argv[0], argv[1]};
    return run_valve(2, args.data());
  }
  std::cerr << "pulmo-synth: error: command line: expected the subcommand 'artery' or 'valve'"
            << (sub.empty() ? "" : ", not '" + sub + "'") << " (see pulmo-synth --help)\n";
  return 1;
}
