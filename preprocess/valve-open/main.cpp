// pulmo-valve-open: the open configuration of a placed valve (thesis 3.2.3).
//
// Sample runs:
//   pulmo-valve-open --valve valve-closed.vtp --template data/valve/template.vtp
//       --artery capped.vtp -o valve.vtp            (also writes valve.open.vtp)
//
// Description: carries the template's OpenDisplacement through the placement's rotation
// and scale (field data TemplateToPatient of the closed valve), brings the open leaflets
// to the wall without crossing it (pulled where they stand off, pushed back where they
// cross), smooths the displacement on the surface with simultaneous (Jacobi) sweeps with
// the attachment pinned at zero, and writes the closed valve with OpenDisplacement g
// (closed + 1.0 g = open) and the open valve for viewing.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/opening.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/valve_checks.hpp"
#include "preprocess/valve-place/valve_template.hpp"

namespace {
std::string default_open_path(const std::string& out) {
  const auto dot = out.rfind('.');
  const auto slash = out.find_last_of('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? out.substr(0, dot) : out) + ".open.vtp";
}
}  // namespace

int main(int argc, char** argv) {
  using namespace pulmo;
  Stage stage({"pulmo-valve-open", "build the open valve and the opening field g (thesis 3.2.3)",
               "Template OpenDisplacement -> placement rotation and scale -> open leaflets brought along\n"
               "the wall (pulled where they stand off, pushed inside where they cross) -> Jacobi smoothing\n"
               "with the attachment pinned -> closed valve with OpenDisplacement, and the open valve.",
               "  pulmo-valve-open --valve valve-closed.vtp --template template.vtp --artery capped.vtp -o valve.vtp"});
  valve::declare_open_parameters(stage.parameters());
  std::string closed_path, tpl_path, tpl_open, artery, out, open_out, tpl_unit, artery_unit;
  stage.input("--valve", closed_path, "closed valve of pulmo-valve-place (.vtp, metres)");
  stage.input("--template", tpl_path, "the template the closed valve was placed from");
  stage.input("--template-open", tpl_open, "a user's open valve surface (when the template was a user's valve)", false);
  stage.input("--artery", artery, "capped artery surface (.vtp)");
  stage.output("-o,--output", out, "closed valve with OpenDisplacement (.vtp)");
  stage.output("--open-output", open_out, "the open valve for viewing (default: <output stem>.open.vtp)", false);
  stage.cli().add_option("--template-unit", tpl_unit, "unit of the template (default: its LengthUnit)");
  stage.cli().add_option("--artery-unit", artery_unit, "unit of the artery (default: its LengthUnit)");
  return stage.run(argc, argv, [&] {
    using namespace pulmo::valve;
    const OpenOptions options = open_options_from(stage.parameters());
    if (open_out.empty()) open_out = default_open_path(out);
    auto closed = read_surface(closed_path);
    const std::string c_unit = resolve_length_unit("", closed, closed_path);
    require_input(c_unit == "m", closed_path + ": the closed valve must be in metres (LengthUnit m), as "
                                               "pulmo-valve-place writes it");
    schema::check_valve_surface(closed, closed_path, false);
    const Similarity S = read_placement_transform(closed, closed_path);
    ValveTemplate tpl = tpl_open.empty() ? read_template(tpl_path, tpl_unit, true)
                                         : template_from_surfaces(tpl_path, tpl_open, tpl_unit, {});
    require_input(tpl.surface->GetNumberOfPoints() == closed->GetNumberOfPoints(),
                  fmt::format("template '{}' has {} points but the closed valve '{}' {}: the valve was not "
                              "placed from this template", tpl_path, tpl.surface->GetNumberOfPoints(),
                              closed_path, closed->GetNumberOfPoints()));
    auto capped = read_surface(artery);
    const std::string a_unit = resolve_length_unit(artery_unit, capped, artery);
    scale_to_metres(capped, metres_per(a_unit, artery));
    log::info("length units assumed: template {}, artery {}, closed valve m", tpl.unit, a_unit);
    const Lumen lumen(capped, artery);

    vtkDataArray* g_t = tpl.surface->GetPointData()->GetArray(schema::open_displacement);
    Points carried(size_t(closed->GetNumberOfPoints()));
    for (vtkIdType i = 0; i < closed->GetNumberOfPoints(); ++i) {
      Vec3 g;
      g_t->GetTuple(i, g.data());
      carried[size_t(i)] = S.linear(g);
    }
    const Opening opening = open_valve(closed, carried, lumen, options, closed_path);

    vtkNew<vtkDoubleArray> g;
    g->SetName(schema::open_displacement);
    g->SetNumberOfComponents(3);
    g->SetNumberOfTuples(closed->GetNumberOfPoints());
    for (vtkIdType i = 0; i < closed->GetNumberOfPoints(); ++i) g->SetTuple(i, opening.displacement[size_t(i)].data());
    closed->GetPointData()->AddArray(g);

    vtkNew<vtkPolyData> open;
    open->DeepCopy(closed);
    Points y = points_of(closed);
    for (size_t i = 0; i < y.size(); ++i) y[i] += opening.displacement[i];
    set_points(open, y);
    Vec3 axis = Vec3::UnitZ(), centre = Vec3::Zero();
    if (auto* a = closed->GetFieldData()->GetArray(field_axis))
      for (int c = 0; c < 3; ++c) axis[c] = a->GetComponent(c, 0);
    if (auto* a = closed->GetFieldData()->GetArray(field_centre))
      for (int c = 0; c < 3; ++c) centre[c] = a->GetComponent(c, 0);
    orient_downstream(open, axis);
    const Orifice orifice = orifice_area(open, lumen, centre, axis, 2.5e-4);
    log::info("open valve: largest signed distance {:.4f} mm (negative: inside); orifice {:.1f} % of the lumen "
              "area ({:.1f} of {:.1f} mm^2) at {:.2f} mm from the centre",
              opening.max_open_signed_distance * 1e3, 100 * orifice.fraction(), orifice.open_area * 1e6,
              orifice.lumen_area * 1e6, orifice.level * 1e3);
    stage.facts()["length_unit_assumed"] = {{"template", tpl.unit}, {"artery", a_unit}};
    stage.facts()["opening"] = opening.report();
    stage.facts()["opening"]["orifice_fraction"] = orifice.fraction();
    OutputSet outputs;
    write_surface(closed, outputs.add(out));
    write_surface(open, outputs.add(open_out));
    outputs.commit_all();
    stage.write_provenance(out);
    stage.write_provenance(open_out);
    return 0;
  });
}
