// pulmo-surface as a library: from a segmented surface (.stl .vtp .ply .obj, any length
// unit) to the capped, tagged, remeshed surface in metres that pulmo-tetmesh fills
// (thesis 3.1: vmtksurfacecapper + vmtksurfaceremeshing). The stage's main only parses,
// calls process_surface and writes.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

#include "pipeline/params.hpp"
#include "preprocess/surface/clip.hpp"
#include "preprocess/surface/ends.hpp"
#include "preprocess/surface/sizing.hpp"
#include "preprocess/surface/trimesh.hpp"

class vtkPolyData;

namespace pulmo::surface {

enum class ExtensionEnds { none, outlets, all, points };

struct BranchClip {
  Vec3 bifurcation = Vec3::Zero(), branch_end = Vec3::Zero();
  double distance = 0;
};

struct SurfaceConfig {
  std::string length_unit_cli;  // --length-unit ("" = the file's LengthUnit)
  // input
  double merge_tolerance_rel = 1e-7;
  bool keep_all_components = false;
  std::string drop_cells_array;     // e.g. ModelFaceID: drop the cells with these values
  std::vector<int> drop_cell_values;
  bool uncap_flat_faces = true;     // no drop_cells_array: drop ModelFaceID's flat faces
  int max_open_ends = 0;            // 0: no limit
  bool check_size = true;
  double size_min = 0.005, size_max = 1.0;  // plausible bounding-box diagonal [m]
  bool check_self_intersections = true;
  // smoothing
  int smoothing_iterations = 0;
  double smoothing_pass_band = 0.1;
  // clipping
  std::vector<ClipPlane> planes;
  std::vector<BranchClip> branch_clips;
  // flow extensions
  ExtensionEnds extension_ends = ExtensionEnds::none;
  std::vector<Vec3> extension_points;
  double extension_diameters = 2.0;
  // caps and tags
  int expected_ends = 0;            // 0: any number >= 2
  TagRule tags;
  // remeshing
  bool remesh = true;
  SizingSpec sizing;
  bool sizing_auto = false;         // constant h = the input's mean edge length
  bool valve_plane_given = true;    // else: the inlet's plane
  std::string preset = "none";
  // Presets only: the valve and far lengths shrink together (never grow) until the
  // predicted hexahedron count of the thesis preset reaches this (0: the lengths as given).
  int target_hexahedra = 0;
  bool valve_length_given = false, far_length_given = false;
  int iterations = 10;
  int min_rim_edges = 12;
};

// Declares every parameter of pulmo-surface, once.
void declare_surface_parameters(Parameters& p);
// Reads them into a config; InputError for inconsistent values (a plane list whose
// length is not a multiple of 6, ...).
SurfaceConfig read_surface_config(const Parameters& p);

// The demo preset's cap rims: 8 edges (12 by default) let the far length act near small outlets.
inline constexpr int kDemoMinRimEdges = 8;
// The presets' cells across a vessel radius (README 'Presets': the counts they give).
inline constexpr double kThesisCellsPerRadius = 1.7;
inline constexpr double kDemoCellsPerRadius = 1.3;
// The radius sizing of a preset ("thesis", "demo") with its valve band; README.md.
SizingSpec preset_sizing(const std::string& preset);

struct SurfaceResult {
  TriMesh mesh;                  // tagged, closed, metres; sizing = target length
  std::vector<CapInfo> caps;     // in tag order
  nlohmann::json report;         // everything logged, for the .quality.json
};

// The whole stage on a surface read from `file`. InputError for bad input, with the
// reason and the place; NumericalError when the remeshed surface fails its checks.
SurfaceResult process_surface(vtkPolyData* input, const std::string& file, const SurfaceConfig& config);

// The output dataset: triangles, CellEntityIds, BoundaryNames, LengthUnit = m, point
// array TargetEdgeLength [m].
vtkSmartPointer<vtkPolyData> result_polydata(const SurfaceResult& r);

// "<out without .vtp>.quality.json"
std::string quality_report_path(const std::string& output);

}  // namespace pulmo::surface
