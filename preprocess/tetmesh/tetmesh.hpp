// pulmo-tetmesh's library: fills a capped, tagged surface with TetGen tetrahedra
// (vmtkmeshgenerator, thesis 3.1). The stage's main and the tests call these functions.
//
//   Options o = options_from(parameters);
//   Surface s = prepare_surface(polydata, o, file);   // checks; InputError with defects
//   TetMesh m = generate_tet_mesh(s, o, file);        // TetGen; InputError with defects
//
// Every failure a user can fix (open surface, self-intersections, untagged triangles,
// TetGen refusing the input) is a SurfaceDefectError: an InputError that also carries the
// offending triangles, which the stage writes to a .vtp for ParaView.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include "pipeline/errors.hpp"

class vtkPolyData;
class vtkUnstructuredGrid;

namespace pulmo {
class Parameters;

namespace tetmesh {

// Declares every pulmo-tetmesh parameter (once).
void declare_parameters(Parameters& p);

struct Options {
  // Quality bounds (TetGen -q): largest radius-edge ratio and smallest dihedral angle.
  double max_radius_edge_ratio = 1.5;
  double min_dihedral_deg = 12.0;
  double max_volume = 0.0;          // [m^3], TetGen -a; 0: no bound
  bool size_from_surface = true;    // TetGen -m with the surface edge length at each point
  double size_factor = 1.0;         // multiplies the surface edge length inside
  std::string size_array;           // point array with the target edge length [m]; "" measures
  bool preserve_boundary = true;    // TetGen -Y: the boundary triangles are the input ones
  bool check_self_intersections = true;  // CGAL pre-check before TetGen
  bool tetgen_detection = false;         // also TetGen's own -d check before meshing
  bool isolate_tetgen = true;            // run TetGen in a child process (it may abort)
  double timeout_s = 600;                // the child is stopped after this long
  double min_plausible_size = 2e-3;      // [m] bounding-box diagonal
  double max_plausible_size = 1.0;       // [m]
  std::string tag_array = "CellEntityIds";
  std::map<int, int> tag_map;            // input tag -> CellEntityIds; empty: identity
  bool verbose_tetgen = false;
};
Options options_from(const Parameters& p);
// "2:1, 4:2, 1:3" -> {2->1, 4->2, 1->3}; InputError naming `where` otherwise.
std::map<int, int> parse_tag_map(const std::string& text, const std::string& where);

// The offending triangles (ids in the input surface) of a surface TetGen cannot mesh.
struct SurfaceDefectError : InputError {
  SurfaceDefectError(const std::string& message, std::vector<long> triangles_,
                     std::string kind_)
      : InputError(message), triangles(std::move(triangles_)), kind(std::move(kind_)) {}
  std::vector<long> triangles;
  std::string kind;  // "open-edge", "non-manifold", "self-intersection", "tetgen"
};

// A closed, tagged triangle surface in metres, compacted (only used points).
struct Surface {
  std::vector<std::array<double, 3>> points;
  std::vector<std::array<long, 3>> triangles;
  std::vector<int> tags;             // CellEntityIds per triangle (>= 1)
  std::vector<long> source_triangle; // index of each triangle in the input polydata
  std::vector<long> source_point;    // index of each point in the input polydata
  std::vector<double> edge_length;   // target edge length at each point [m]
  std::map<int, std::string> names;  // BoundaryNames
  double enclosed_volume = 0;        // [m^3], divergence theorem, orientation-corrected
  double bbox_diagonal = 0;          // [m]
};

// Reads triangles, tags, names and sizes from `surface` (already in metres) and checks
// it: triangles only, every triangle tagged >= 1, plausible size, closed and manifold,
// no self-intersections. `file` names the input in messages.
Surface prepare_surface(vtkPolyData* surface, const Options& o, const std::string& file);

// Pairs of intersecting triangles (CGAL PMP); the surface must be closed and manifold.
std::vector<std::pair<long, long>> find_self_intersections(const Surface& s);

// The TetGen command line built from the options ("pzQMYq1.5/12m" ...).
std::string tetgen_switches(const Options& o);

struct TetMeshReport {
  long points = 0, tetrahedra = 0, boundary_triangles = 0;
  double volume = 0;               // sum of the tetrahedra [m^3]
  double surface_volume = 0;       // enclosed by the input surface [m^3]
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double min_edge = 0, max_edge = 0, mean_edge = 0;  // [m]
  std::string switches;
  double seconds = 0;
};

// Tetrahedra (CellEntityIds 0, positively oriented) and the tagged boundary triangles
// (oriented outward) in one grid, LengthUnit m, BoundaryNames kept.
struct TetMesh {
  vtkSmartPointer<vtkUnstructuredGrid> grid;
  TetMeshReport report;
};
TetMesh generate_tet_mesh(const Surface& s, const Options& o, const std::string& file);

// The input triangles listed in `triangles`, with their tags and a DefectKind array, for
// ParaView.
vtkSmartPointer<vtkPolyData> defect_surface(vtkPolyData* input, const std::vector<long>& triangles);

}  // namespace tetmesh
}  // namespace pulmo
