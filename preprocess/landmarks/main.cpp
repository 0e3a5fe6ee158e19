// pulmo-landmarks: the valve landmarks (landmarks.json) found on a capped artery, so that no
// one has to pick them by hand (issue 20).
//
// Sample runs:
//   pulmo-landmarks -i capped.vtp -o landmarks.json            (also writes landmarks.png)
//   pulmo-landmarks -i capped.vtp -o lm.json --profile lm.csv --set landmarks/ring_offset=0.0025
//
// Description: CGAL mean curvature flow skeleton from the inlet cap towards the largest
// outlet, refined through the centroids of sections of the surface normal to it; the
// equivalent diameter and the three-lobe amplitude along it; the sinuses and the
// sino-tubular junction, the ring plane ring_offset past it (ring_distance inlet diameters
// from the inlet without sinuses), normal to the valve axis; commissures at the minima
// between the lobes (or at fixed azimuths from the largest outlet); stent vertices and
// commissure points on the wall. See preprocess/landmarks/README.md.
#include <cstring>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <vtkPolyData.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/landmarks/landmarks.hpp"
#include "preprocess/landmarks/render.hpp"

namespace {
std::string png_path_of(const std::string& out) {
  const std::filesystem::path p(out);
  return (p.extension() == ".json" ? p.parent_path() / p.stem() : p).string() + ".png";
}
}  // namespace

int main(int argc, char** argv) {
  // Hidden mode: the child process that draws the PNG (render.hpp).
  if (argc > 1 && std::strcmp(argv[1], "--render-png") == 0) return pulmo::landmarks::render_png_main(argc, argv);
  using namespace pulmo;
  Stage stage({"pulmo-landmarks", "find the valve landmarks (ring plane, stent vertices, commissures) on a capped artery",
               "Centreline from the inlet (CGAL mean curvature flow skeleton, refined through section centroids),\n"
               "diameter and three-lobe profile along it, sinuses and sino-tubular junction, ring plane\n"
               "landmarks/ring_offset past the junction (without sinuses: landmarks/ring_distance inlet diameters\n"
               "from the inlet), commissures at the minima between the sinus lobes (without sinuses: at\n"
               "landmarks/commissure_azimuth + 120 k from the largest outlet), stent vertices and commissure points\n"
               "on the wall. Writes landmarks.json (mm, pipeline/README.md) and a PNG beside it.",
               "  pulmo-landmarks -i capped.vtp -o landmarks.json\n"
               "  pulmo-landmarks -i capped.vtp -o landmarks.json --profile profile.csv --set image/enabled=false"});
  landmarks::declare_parameters(stage.parameters());
  stage.parameters()
      .boolean("image/enabled", true, "draw <output without .json>.png (skipped with a warning when no X server "
                                      "can be had)")
      .integer("image/width", 1600, "width of the PNG (two views side by side) in pixels", 200, 8000)
      .integer("image/height", 800, "height of the PNG in pixels", 200, 8000);
  std::string in, out, profile, unit;
  stage.input("-i,--input", in, "capped, tagged artery surface (pulmo-surface's .vtp: wall 1, inlet 2, outlets 3..)");
  stage.output("-o,--output", out, "landmarks.json");
  stage.output("--profile", profile, "the sections along the centreline as CSV (mm)", false);
  stage.cli().add_option("--length-unit", unit, "unit of the input (default: its LengthUnit field data)");
  return stage.run(argc, argv, [&] {
    auto capped = read_surface(in);
    const std::string u = resolve_length_unit(unit, capped, in);
    const double factor = metres_per(u, in);
    scale_to_metres(capped, factor);
    log::info("length unit assumed for {}: {}", in, u);
    const landmarks::Options options = landmarks::options_from(stage.parameters());
    const landmarks::Result r = landmarks::find_landmarks(capped, options, in);
    const auto& sd = r.sinus;
    log::info("centreline: {} triangles -> {} for the skeleton ({:.1f} s), {} skeleton nodes, {} sections ({:.1f} s)",
              r.input_triangles, r.skeleton_triangles, r.decimation_s + r.skeleton_s, r.skeleton_nodes,
              r.profile.size(), r.sections_s);
    if (sd.detected)
      log::info("sinuses: lobe ratio {:.3f} (>= {:.3f}); annulus {:.1f} mm from the inlet (D {:.1f} mm), widest "
                "{:.1f} mm (D {:.1f} mm), sino-tubular junction {:.1f} mm (D {:.1f} mm)",
                sd.peak_lobe_ratio, options.sinus_ratio, sd.s_annulus * 1e3, sd.d_annulus * 1e3, sd.s_widest * 1e3,
                sd.d_widest * 1e3, sd.s_stj * 1e3, sd.d_stj * 1e3);
    else
      log::info("no sinuses: largest lobe ratio {:.3f} < landmarks/sinus_ratio {:.3f}; ring plane at {} inlet "
                "diameters ({:.1f} mm)", sd.peak_lobe_ratio, options.sinus_ratio, options.ring_distance,
                options.ring_distance * r.inlet_diameter * 1e3);
    log::info("ring plane {:.1f} mm along the centreline: centre {:.2f}, {:.2f}, {:.2f} mm, normal {:.4f}, {:.4f}, "
              "{:.4f}, diameter {:.1f} mm; commissures ({}) at {:.1f}, {:.1f}, {:.1f} degrees",
              r.s_ring * 1e3, r.ring_point.x() * 1e3, r.ring_point.y() * 1e3, r.ring_point.z() * 1e3,
              r.ring_normal.x(), r.ring_normal.y(), r.ring_normal.z(), r.ring_diameter * 1e3, r.commissure_method,
              r.commissure_azimuths_deg[0], r.commissure_azimuths_deg[1], r.commissure_azimuths_deg[2]);
    const auto json = landmarks::landmarks_json(r, options);
    stage.facts()["length_unit_assumed"] = u;
    stage.facts()["sinus"] = json["sinus"];
    stage.facts()["ring"] = json["ring"];
    stage.facts()["centreline"] = json["centreline"];
    OutputSet outputs;
    write_text_file(outputs.add(out), json.dump(2) + "\n");
    if (!profile.empty()) write_text_file(outputs.add(profile), landmarks::profile_csv(r));
    outputs.commit_all();
    stage.write_provenance(out);
    if (stage.parameters().get_bool("image/enabled")) {
      const std::string png = png_path_of(out);
      AtomicFile image(png);
      const std::string why = landmarks::render_png(r, in, factor, image.temp_path(),
                                                    int(stage.parameters().get_int("image/width")),
                                                    int(stage.parameters().get_int("image/height")));
      if (why.empty()) {
        image.commit();
        log::info("image: {}", png);
      } else {
        std::error_code ec;
        std::filesystem::remove(png, ec);  // an older picture would not show these landmarks
        log::warning("no image {}: {}", png, why);
      }
    }
    return 0;
  });
}
