// pulmo-surface: caps, tags and remeshes a segmented artery surface (thesis 3.1;
// vmtksurfacecapper + vmtksurfaceremeshing done so that ids follow from geometry).
//
// Sample runs:
//   pulmo-surface -i artery-open.stl --length-unit mm -o surface.vtp --set remesh/preset=thesis
//   pulmo-surface -i tree.vtp -o surface.vtp --inlet 0,0,0.01
//       --set clip/planes=0.02,0.01,0.05,1,0,0 --set caps/expected_ends=3   (one line)
//
// Description: reads the surface, assumes the length unit given (or the file's), repairs
// what is safe, refuses what is not (non-manifold, self-intersecting, too many holes),
// optionally smooths, clips, adds flow extensions, caps every open end, tags wall 1,
// inlet 2, outlets 3, 4, ..., remeshes to the target edge length, and writes the surface
// in metres with a quality report beside it (<output>.quality.json).
#include <fstream>

#include <nlohmann/json.hpp>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/surface/surface.hpp"

#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  pulmo::Stage stage(
      {"pulmo-surface", "cap, tag and remesh a segmented artery surface (thesis 3.1)",
       "Reads .stl/.vtp/.ply/.obj (--length-unit, default the file's LengthUnit), repairs duplicate points,\n"
       "degenerate triangles and orientation, refuses non-manifold or self-intersecting surfaces, optionally\n"
       "smooths (windowed sinc), clips with planes keeping the piece connected to the inlet, extends chosen\n"
       "ends, caps every open end flat, tags wall 1, inlet 2, outlets 3, 4, ... (outlets by decreasing cap\n"
       "area, ties by centroid x, y, z), remeshes to a constant, array or valve-distance edge length, and\n"
       "writes the surface in metres with <output>.quality.json beside it. All points are in metres.",
       "  pulmo-surface -i artery-open.stl --length-unit mm -o surface.vtp --set remesh/preset=thesis\n"
       "  pulmo-surface -i demo.vtp --length-unit cm -o out.vtp --set input/drop_cells_array=ModelFaceID \\\n"
       "      --set input/drop_cell_values=3,4,5"});
  pulmo::surface::declare_surface_parameters(stage.parameters());
  std::string input, output, unit, inlet;
  stage.input("-i,--input", input, "the segmented surface (.stl .vtp .ply .obj)");
  stage.output("-o,--output", output, "the capped, tagged surface (.vtp, metres)");
  stage.cli().add_option("--length-unit", unit, "length unit of the input: mm, cm or m (default: the file's LengthUnit, else inferred from its largest opening)");
  stage.cli().add_option("--inlet", inlet, "x,y,z [m]: the inlet is the cap nearest this point (caps/inlet_point)");
  return stage.run(argc, argv, [&] {
    if (!inlet.empty()) stage.parameters().set("caps/inlet_point", inlet, "--inlet");
    pulmo::require_input(pulmo::lowercase_extension(output) == ".vtp",
                         "output '" + output + "' must be a .vtp file (it carries CellEntityIds and BoundaryNames)");
    auto config = pulmo::surface::read_surface_config(stage.parameters());
    config.length_unit_cli = unit;
    pulmo::silence_vtk_output();
    auto surface = pulmo::read_surface(input);
    const auto result = pulmo::surface::process_surface(surface, input, config);
    stage.facts()["length_unit_assumed"] = result.report["length_unit_assumed"];
    stage.facts()["triangles"] = result.mesh.tris.size();
    stage.facts()["caps"] = result.caps.size();

    // Both outputs appear together or not at all.
    const std::string report_path = pulmo::surface::quality_report_path(output);
    pulmo::OutputSet outputs;
    const std::string tmp_vtp = outputs.add(output);
    const std::string tmp_json = outputs.add(report_path);
    auto poly = pulmo::surface::result_polydata(result);
    auto writer = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    writer->SetInputData(poly);
    writer->SetFileName(tmp_vtp.c_str());
    writer->SetDataModeToAppended();
    writer->SetCompressorTypeToZLib();
    writer->EncodeAppendedDataOff();
    if (writer->Write() != 1) throw pulmo::InputError("cannot write '" + output + "'");
    {
      std::ofstream json(tmp_json);
      json << result.report.dump(2) << "\n";
      if (!json) throw pulmo::InputError("cannot write '" + report_path + "'");
    }
    outputs.commit_all();
    stage.write_provenance(output);
    pulmo::log::info("pulmo-surface: wrote {} and {}", output, report_path);
    return 0;
  });
}
