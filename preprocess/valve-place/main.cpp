// pulmo-valve-place: puts the generic valve into a patient's artery (thesis 3.2.2).
//
// Sample runs:
//   pulmo-valve-place --template data/valve/template.vtp --artery capped.vtp
//       --landmarks data/cases/patient-a/landmarks.json -o valve-closed.vtp
//   pulmo-valve-place --template my-closed.stl --template-open my-open.stl --template-unit mm
//       --artery capped.vtp --landmarks landmarks.json -o valve-closed.vtp
//
// Description: reads the landmarks (six stent vertices, three commissures, the ring plane,
// with their unit), fits the circle through the stent vertices (scale against the
// template's stent circle), takes the valve axis from the lumen, extracts the ring (the
// wall's cross-section in the stent plane), registers the template's stent ring to it by
// ICP, turns the valve about its axis to match the commissures, moves the perimeter onto
// the wall with a 0-to-1 weight, smooths, orients the normals downstream and writes the
// closed valve in metres with the placement transform in its field data.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <vtkPolyData.h>

#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/valve_checks.hpp"

int main(int argc, char** argv) {
  using namespace pulmo;
  Stage stage({"pulmo-valve-place", "place the generic valve in the artery: ICP, rotation, resizing (thesis 3.2.2)",
               "Landmarks (JSON, with \"unit\" or --length-unit) -> ring section of the wall -> stent-circle\n"
               "scale -> ICP of the template stent onto the ring (own Besl-McKay ICP, Kabsch SVD) ->\n"
               "least-squares rotation matching the commissures -> resizing with a weight 1 on the\n"
               "attachment line, 0 in the central part -> Jacobi smoothing -> normals downstream.\n"
               "Never reads truth.json. A user's own valve: --template CLOSED --template-open OPEN.",
               "  pulmo-valve-place --template template.vtp --artery capped.vtp --landmarks landmarks.json "
               "-o valve-closed.vtp"});
  valve::declare_place_parameters(stage.parameters());
  stage.parameters().real("user_template/attachment_radius_fraction", 0.5, "",
                          "user valve: boundary edges running around the axis at least this fraction of the largest radius out are the "
                          "attachment line, the others the free edge", 0, 1);
  std::string tpl_path, tpl_open, artery, landmarks, out, lm_unit, tpl_unit, artery_unit;
  stage.input("--template", tpl_path, "valve template (.vtp of pulmo-synth), or a user's closed valve surface");
  stage.input("--template-open", tpl_open, "a user's open valve surface, same connectivity as --template", false);
  stage.input("--artery", artery, "capped artery surface (.vtp, CellEntityIds wall 1, inlet 2, outlets 3..)");
  stage.input("--landmarks", landmarks, "landmarks.json: stent_vertices, commissures, ring_plane, unit");
  stage.output("-o,--output", out, "closed valve (.vtp, metres)");
  stage.cli().add_option("--length-unit", lm_unit, "unit of the landmarks (default: their \"unit\")");
  stage.cli().add_option("--template-unit", tpl_unit, "unit of the template (default: its LengthUnit)");
  stage.cli().add_option("--artery-unit", artery_unit, "unit of the artery (default: its LengthUnit)");
  return stage.run(argc, argv, [&] {
    using namespace pulmo::valve;
    const PlaceOptions options = place_options_from(stage.parameters());
    const Landmarks lm = read_landmarks(landmarks, lm_unit);
    ValveTemplate tpl;
    if (tpl_open.empty()) {
      tpl = read_template(tpl_path, tpl_unit, true);
    } else {
      UserValveOptions uo;
      uo.attachment_radius_fraction = stage.parameters().get_real("user_template/attachment_radius_fraction");
      tpl = template_from_surfaces(tpl_path, tpl_open, tpl_unit, uo);
    }
    auto capped = read_surface(artery);
    const std::string a_unit = resolve_length_unit(artery_unit, capped, artery);
    scale_to_metres(capped, metres_per(a_unit, artery));
    log::info("length units assumed: landmarks {}, template {}, artery {}", lm.unit, tpl.unit, a_unit);
    const Lumen lumen(capped, artery);
    const Placement p = place_valve(tpl, lumen, lm, options, artery, landmarks);
    log::info("scale {:.5f} (stent circle {:.3f} mm against the template's {:.3f} mm)", p.scale,
              p.patient_stent_radius * 1e3, p.template_stent_radius * 1e3);
    log::info("ICP: RMS {:.4f} mm after {} iterations ({})", p.icp.rms * 1e3, p.icp.iterations,
              p.icp.converged ? "converged" : "iteration limit");
    log::info("commissures: RMS angular residual {:.2f} degrees; centre ({:.5g} {:.5g} {:.5g}) m, axis ({:.4f} "
              "{:.4f} {:.4f})", p.commissure_rms_deg, p.centre.x(), p.centre.y(), p.centre.z(), p.axis.x(),
              p.axis.y(), p.axis.z());
    const double gap = widest_gap(p.valve, lumen, p.centre, p.axis, 5e-4);
    log::info("attachment line within {:.4f} mm of the wall; largest signed distance {:.4f} mm (negative: inside); "
              "widest gap of the closed leaflets {:.3f} mm", p.max_attachment_wall_distance * 1e3,
              p.max_signed_distance * 1e3, gap * 1e3);
    stage.facts()["length_unit_assumed"] = {{"landmarks", lm.unit}, {"template", tpl.unit}, {"artery", a_unit}};
    stage.facts()["placement"] = p.report();
    stage.facts()["placement"]["widest_closed_gap_m"] = gap;
    write_surface(p.valve, out);
    stage.write_provenance(out);
    return 0;
  });
}
