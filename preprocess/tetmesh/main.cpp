// pulmo-tetmesh: fills a capped, tagged surface with TetGen tetrahedra (vmtkmeshgenerator,
// thesis 3.1).
//
// Sample runs:
//   pulmo-tetmesh -i surface.vtp -o tet.vtu
//   pulmo-tetmesh -i demo.vtp --length-unit cm --set input/tag_array=ModelFaceID
//       --set "input/tag_map=1:1, 2:1, 3:2, 4:3, 5:4" -o tet.vtu
//
// Description: the surface (pulmo-surface's output: metres, CellEntityIds wall 1, inlet 2,
// outlets 3.., BoundaryNames) is checked (closed, manifold, tagged, plausible size, no
// self-intersections), then TetGen meshes it with the quality bounds of the parameters;
// the interior size follows the surface edge length at each input point (TetGen -m).
// Output: tetrahedra (CellEntityIds 0) and the tagged boundary triangles in one .vtu,
// plus <output>.report.json. A surface TetGen cannot mesh is an input error (exit 1) whose
// offending triangles go to the defects file (.vtp).
#include <filesystem>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/table.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"

namespace {

std::string defects_path_for(const std::string& output) {
  std::filesystem::path p(output);
  return (p.parent_path() / (p.stem().string() + ".defects.vtp")).string();
}

nlohmann::json report_json(const pulmo::tetmesh::TetMeshReport& r, const std::string& unit) {
  return {{"unit", "SI"},
          {"length_unit_assumed", unit},
          {"tetgen_switches", r.switches},
          {"points", r.points},
          {"tetrahedra", r.tetrahedra},
          {"boundary_triangles", r.boundary_triangles},
          {"volume_m3", r.volume},
          {"surface_enclosed_volume_m3", r.surface_volume},
          {"min_dihedral_angle_deg", r.min_dihedral_deg},
          {"max_dihedral_angle_deg", r.max_dihedral_deg},
          {"edge_length_min_m", r.min_edge},
          {"edge_length_mean_m", r.mean_edge},
          {"edge_length_max_m", r.max_edge},
          {"tetgen_seconds", r.seconds}};
}

pulmo::Table report_table(const pulmo::tetmesh::TetMeshReport& r) {
  pulmo::Table t({"points", "tetrahedra", "boundary_triangles", "volume", "surface_volume",
                  "min_dihedral_angle", "edge_length_min", "edge_length_mean", "edge_length_max"});
  t.add_row({double(r.points), double(r.tetrahedra), double(r.boundary_triangles), r.volume,
             r.surface_volume, r.min_dihedral_deg, r.min_edge, r.mean_edge, r.max_edge});
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pulmo;
  Stage stage({"pulmo-tetmesh", "fill a capped, tagged surface with TetGen tetrahedra",
               "Thesis 3.1 (vmtkmeshgenerator). Input: a closed surface with CellEntityIds (wall 1,\n"
               "inlet 2, outlets 3..), as pulmo-surface writes it. Output: tetrahedra (CellEntityIds 0)\n"
               "and the tagged boundary triangles in one .vtu (metres), and <output>.report.json.\n"
               "The interior edge length follows the surface edge length (TetGen -m). A surface\n"
               "TetGen cannot mesh is reported with its offending triangles (written to --defects).",
               "  pulmo-tetmesh -i surface.vtp -o tet.vtu\n"
               "  pulmo-tetmesh -i demo.vtp --length-unit cm --set input/tag_array=ModelFaceID \\\n"
               "      --set \"input/tag_map=1:1, 2:1, 3:2, 4:3, 5:4\" -o tet.vtu"});
  tetmesh::declare_parameters(stage.parameters());
  std::string input, output, defects, summary, length_unit;
  stage.input("-i,--input", input, "capped, tagged surface (.vtp; .stl/.ply/.obj need input/tag_array)");
  stage.output("-o,--output", output, "tetrahedral mesh (.vtu)");
  stage.output("--defects", defects,
               "where the offending triangles go when the surface cannot be meshed (default: "
               "<output stem>.defects.vtp)", false);
  stage.output("--summary", summary, "also write the report's numbers as a one-row CSV", false);
  stage.cli().add_option("--length-unit", length_unit,
                         "length unit of the input (mm, cm, m); default: its LengthUnit field");
  return stage.run(argc, argv, [&] {
    require_input(lowercase_extension(output) == ".vtu",
                  "output '" + output + "': the tetrahedral mesh is written as .vtu");
    require_input(summary.empty() || lowercase_extension(summary) == ".csv",
                  "--summary '" + summary + "': the summary is a .csv file");
    const tetmesh::Options options = tetmesh::options_from(stage.parameters());
    auto surface = read_surface(input);
    const std::string unit = resolve_length_unit(length_unit, surface, input);
    log::info("{}: length unit assumed: {}", input, unit);
    stage.facts()["length_unit_assumed"] = unit;
    std::vector<std::string> length_arrays;
    if (!options.size_array.empty()) length_arrays.push_back(options.size_array);
    scale_to_metres(surface, metres_per(unit, input), length_arrays);

    tetmesh::TetMesh mesh;
    try {
      const tetmesh::Surface s = tetmesh::prepare_surface(surface, options, input);
      mesh = tetmesh::generate_tet_mesh(s, options, input);
    } catch (const tetmesh::SurfaceDefectError& e) {
      const std::string where = defects.empty() ? defects_path_for(output) : defects;
      write_vtk_xml(tetmesh::defect_surface(surface, e.triangles), where);
      throw InputError(std::string(e.what()) + "; offending triangles written to '" + where + "'");
    }
    const auto& r = mesh.report;
    log::info("{} tetrahedra, {} points, {} boundary triangles; volume {:.6g} m^3 (surface encloses "
              "{:.6g} m^3); dihedral angles {:.1f} to {:.1f} deg; edges {:.3g} / {:.3g} / {:.3g} mm "
              "(min / mean / max); {:.2f} s",
              r.tetrahedra, r.points, r.boundary_triangles, r.volume, r.surface_volume,
              r.min_dihedral_deg, r.max_dihedral_deg, 1e3 * r.min_edge, 1e3 * r.mean_edge,
              1e3 * r.max_edge, r.seconds);
    OutputSet outputs;
    write_volume_mesh(mesh.grid, outputs.add(output));
    write_text_file(outputs.add(output + ".report.json"), report_json(r, unit).dump(2) + "\n");
    if (!summary.empty()) write_csv(report_table(r), outputs.add(summary));
    outputs.commit_all();
    stage.write_provenance(output);
    log::info("wrote {}", output);
    return 0;
  });
}
