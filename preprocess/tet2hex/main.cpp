// pulmo-tet2hex: splits pulmo-tetmesh's tetrahedra into hexahedra for lifex (vmtkmesh2hex,
// thesis 3.1).
//
// Sample runs:
//   pulmo-tet2hex -i tet.vtu -o hex.vtu
//   pulmo-tet2hex -i tet.vtu -o hex.vtu --msh hex.msh --summary hex.csv
//
// Description: each tetrahedron becomes four hexahedra (vertex, three edge midpoints,
// three face centroids, centroid), each boundary triangle three quadrilaterals with its
// CellEntityIds; every hexahedron is checked to have positive Jacobians at its eight
// corners. Writes one .vtu (hexahedra with CellEntityIds 0, then the tagged boundary
// quadrilaterals, outward), <output>.report.json with the numbers of thesis Table 3.1
// (also printed), and on request a Gmsh 2.2 .msh (physical tags = CellEntityIds) and a
// one-row CSV of the same numbers.
#include <CLI/CLI.hpp>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/tet2hex/tet2hex.hpp"

int main(int argc, char** argv) {
  using namespace pulmo;
  Stage stage({"pulmo-tet2hex", "split tetrahedra into hexahedra and boundary triangles into quadrilaterals",
               "Thesis 3.1 (vmtkmesh2hex). Input: pulmo-tetmesh's .vtu (tetrahedra with CellEntityIds 0\n"
               "and tagged boundary triangles). Output: hexahedra (CellEntityIds 0) and the tagged\n"
               "boundary quadrilaterals in one .vtu, the numbers of thesis Table 3.1 in\n"
               "<output>.report.json; optionally a Gmsh 2.2 .msh and a one-row CSV of the numbers.",
               "  pulmo-tet2hex -i tet.vtu -o hex.vtu\n"
               "  pulmo-tet2hex -i tet.vtu -o hex.vtu --msh hex.msh --summary hex.csv"});
  tet2hex::declare_parameters(stage.parameters());
  std::string input, output, msh, summary, length_unit;
  stage.input("-i,--input", input, "tetrahedral mesh (.vtu) from pulmo-tetmesh");
  stage.output("-o,--output", output, "hexahedral mesh (.vtu)");
  stage.output("--msh", msh, "also write the mesh as Gmsh 2.2 ASCII (.msh)", false);
  stage.output("--summary", summary, "also write the Table 3.1 numbers as a one-row CSV", false);
  stage.cli().add_option("--length-unit", length_unit,
                         "length unit of the input (mm, cm, m); default: its LengthUnit field");
  return stage.run(argc, argv, [&] {
    require_input(lowercase_extension(output) == ".vtu",
                  "output '" + output + "': the hexahedral mesh is written as .vtu");
    require_input(msh.empty() || lowercase_extension(msh) == ".msh",
                  "--msh '" + msh + "': the Gmsh file must end in .msh");
    require_input(summary.empty() || lowercase_extension(summary) == ".csv",
                  "--summary '" + summary + "': the summary is a .csv file");
    auto tets = read_volume_mesh(input);
    const std::string unit = resolve_length_unit(length_unit, tets, input);
    log::info("{}: length unit assumed: {}", input, unit);
    stage.facts()["length_unit_assumed"] = unit;
    scale_to_metres(tets, metres_per(unit, input));

    auto hex = tet2hex::split_tets_to_hexes(tets, input);
    const tet2hex::MeshStatistics stats = tet2hex::compute_statistics(hex);
    log::info("{}", tet2hex::statistics_text(stats));
    if (stage.parameters().get_bool("output/cell_diameter_array")) tet2hex::add_cell_diameter_array(hex);

    OutputSet outputs;
    write_volume_mesh(hex, outputs.add(output));
    nlohmann::json report = tet2hex::statistics_json(stats);
    report["input"] = input;
    write_text_file(outputs.add(output + ".report.json"), report.dump(2) + "\n");
    if (!summary.empty()) write_csv(tet2hex::statistics_table(stats), outputs.add(summary));
    if (!msh.empty())
      tet2hex::write_gmsh22(hex, outputs.add(msh),
                            stage.parameters().get_text("gmsh/length_unit") == "mm" ? 1e3 : 1.0);
    outputs.commit_all();
    stage.write_provenance(output);
    log::info("wrote {}{}{}", output, msh.empty() ? "" : ", " + msh, summary.empty() ? "" : ", " + summary);
    return 0;
  });
}
