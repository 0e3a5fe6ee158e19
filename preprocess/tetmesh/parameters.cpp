// pulmo-tetmesh's parameters, each declared once; options_from() reads them back.
#include <sstream>

#include <fmt/format.h>

#include "pipeline/params.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"

namespace pulmo::tetmesh {

void declare_parameters(Parameters& p) {
  const Options d;
  p.real("tetgen/max_radius_edge_ratio", d.max_radius_edge_ratio, "",
         "quality bound (TetGen -q): largest circumradius / shortest edge of a tetrahedron; "
         "below about 1.1 TetGen may not terminate", 1.05, 10.0)
      .real("tetgen/min_dihedral_angle", d.min_dihedral_deg, "deg",
            "quality bound (TetGen -q): smallest dihedral angle; above about 18 TetGen may not "
            "terminate", 0.0, 18.0)
      .real("tetgen/max_volume", d.max_volume, "m^3",
            "largest tetrahedron volume (TetGen -a); 0: no bound", 0.0)
      .boolean("tetgen/preserve_boundary", d.preserve_boundary,
               "keep the input triangles as the boundary (TetGen -Y): the surface mesher's sizes "
               "and the caps' rims survive unchanged")
      .boolean("tetgen/isolate", d.isolate_tetgen,
               "run TetGen in a child process, so an abort inside it becomes a diagnosed input error")
      .real("tetgen/timeout", d.timeout_s, "s",
            "stop TetGen after this long (isolated runs only): a surface it cannot finish is "
            "reported, not waited for", 1.0)
      .boolean("tetgen/verbose", d.verbose_tetgen, "let TetGen print its own log")
      .boolean("sizing/from_surface", d.size_from_surface,
               "interior size follows the surface edge length at the input points (TetGen -m)")
      .real("sizing/factor", d.size_factor, "",
            "multiplies the surface edge length to give the target edge length inside", 0.1, 10.0)
      .text("sizing/array", d.size_array,
            "point array of the surface holding the target edge length (input length unit, e.g. "
            "vmtk's 'edgelength'); empty: the mean length of the edges at each point")
      .boolean("checks/self_intersections", d.check_self_intersections,
               "look for intersecting triangles (CGAL) before TetGen")
      .boolean("checks/tetgen_detection", d.tetgen_detection,
               "also run TetGen's own intersection check (-d) before meshing")
      .real("checks/min_size", d.min_plausible_size, "m",
            "smallest plausible bounding-box diagonal of a vessel surface", 0.0)
      .real("checks/max_size", d.max_plausible_size, "m",
            "largest plausible bounding-box diagonal of a vessel surface", 0.0)
      .text("input/tag_array", d.tag_array,
            "cell array holding the boundary tags (SimVascular surfaces: ModelFaceID)")
      .text("input/tag_map", "",
            "input tag -> CellEntityIds, as 'from:to' pairs separated by commas (e.g. '2:1, 4:2, "
            "1:3, 3:4'); empty: the tags are CellEntityIds already (wall 1, inlet 2, outlets 3..)");
}

std::map<int, int> parse_tag_map(const std::string& text, const std::string& where) {
  std::map<int, int> map;
  std::stringstream all(text);
  std::string item;
  while (std::getline(all, item, ',')) {
    if (trim(item).empty()) continue;
    int from = 0, to = 0;
    char colon = 0, extra = 0;
    std::stringstream one(item);
    if (!(one >> from >> colon >> to) || colon != ':' || (one >> extra) || to < 1)
      throw InputError(fmt::format("{}: '{}' is not a 'from:to' pair with to >= 1", where, trim(item)));
    map[from] = to;
  }
  return map;
}

Options options_from(const Parameters& p) {
  Options o;
  o.max_radius_edge_ratio = p.get_real("tetgen/max_radius_edge_ratio");
  o.min_dihedral_deg = p.get_real("tetgen/min_dihedral_angle");
  o.max_volume = p.get_real("tetgen/max_volume");
  o.preserve_boundary = p.get_bool("tetgen/preserve_boundary");
  o.isolate_tetgen = p.get_bool("tetgen/isolate");
  o.verbose_tetgen = p.get_bool("tetgen/verbose");
  o.timeout_s = p.get_real("tetgen/timeout");
  o.size_from_surface = p.get_bool("sizing/from_surface");
  o.size_factor = p.get_real("sizing/factor");
  o.size_array = p.get_text("sizing/array");
  o.check_self_intersections = p.get_bool("checks/self_intersections");
  o.tetgen_detection = p.get_bool("checks/tetgen_detection");
  o.min_plausible_size = p.get_real("checks/min_size");
  o.max_plausible_size = p.get_real("checks/max_size");
  o.tag_array = p.get_text("input/tag_array");
  o.tag_map = parse_tag_map(p.get_text("input/tag_map"), "parameter input/tag_map");
  return o;
}

}  // namespace pulmo::tetmesh
