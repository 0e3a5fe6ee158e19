// pulmo-valve-place's algorithm (thesis 3.2.2): landmarks -> ring -> scale -> ICP ->
// rotation about the axis -> resizing onto the wall -> smoothing -> downstream normals.
#pragma once
#include <string>

#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

#include "preprocess/valve-place/registration.hpp"
#include "preprocess/valve-place/surface_tools.hpp"
#include "preprocess/valve-place/valve_template.hpp"

class vtkPolyData;

namespace pulmo {
class Parameters;
}

namespace pulmo::valve {

// What the thesis picks by hand in the CT, in metres, patient frame.
struct Landmarks {
  Points stent_vertices;  // 6, on the wall in the ring plane
  Points commissures;     // 3, on the wall at the commissure height
  Plane ring;             // a point of the ring plane and its normal
  std::string unit;       // the unit the file was given in
};
// Reads landmarks.json: {"unit": "mm", "stent_vertices": [[x,y,z] x6], "commissures":
// [[x,y,z] x3], "ring_plane": {"point": [..], "normal": [..]}}. `cli_unit` (from
// --length-unit) overrides "unit"; neither -> InputError.
Landmarks read_landmarks(const std::string& path, const std::string& cli_unit);

struct PlaceOptions {
  double max_landmark_distance = 2e-3;  // m: landmarks farther from the wall are an error
  std::string axis_source = "lumen";    // lumen | stent | ring
  double axis_section_near = -0.5;      // sections from near*R ...
  double axis_section_far = 0.5;        // ... to far*R upstream of the stent plane
  int axis_sections = 8;
  bool rotation_uses_stent = true;      // stent vertices join the commissures in the angle fit
  int ring_points = 360;                // the ring loop is resampled to this many points
  IcpOptions icp;
  double transition_width = 0.6;   // weight 1 -> 0 over this fraction of the stent radius
  double attachment_inset = 5e-5;  // m: the attachment line sits this far inside the wall
  double interior_margin = 1e-4;   // m: other points are kept at least this far inside
  int smoothing_iterations = 100;
  double smoothing_relaxation = 0.5;
  // Where the points between the attachment line and the central part are carried: "wall"
  // (their own vector to the nearest wall point, times the weight: thesis 3.2.2) or
  // "attachment" (the displacement of their nearest attachment point, times the weight).
  std::string interior_target = "wall";
  int unfold_rounds = 20;  // local repair rounds for folded triangles; 0: a fold is an error
};
void declare_place_parameters(Parameters& p);
PlaceOptions place_options_from(const Parameters& p);

struct Placement {
  vtkSmartPointer<vtkPolyData> valve;  // closed, metres, patient frame, all arrays
  Similarity transform;                // template (metres) -> patient, before resizing
  Vec3 centre, axis;                   // ring-plane centre on the axis; downstream
  Points commissures;                  // the placed template's commissures
  double scale = 1;
  double patient_stent_radius = 0, template_stent_radius = 0;
  IcpResult icp;
  double commissure_rms_deg = 0;       // residual of the axial rotation fit
  double max_attachment_wall_distance = 0;  // m
  double max_signed_distance = 0;           // m, of all valve points (negative: inside)
  int flipped_leaflets = 0;
  int attachment_ray_misses = 0;  // attachment points moved to the closest wall point instead
  int folded_before_repair = 0;   // triangles the resizing turned over (winding against Normals)
  int unfolded_points = 0;        // points the repair moved
  int folded_triangles = 0;       // left in the written valve: always 0 (else NumericalError)
  nlohmann::json report() const;
};

Placement place_valve(const ValveTemplate& tpl, const Lumen& lumen, const Landmarks& landmarks,
                      const PlaceOptions& options, const std::string& artery_file,
                      const std::string& landmarks_file);

// Field data keys of the closed valve that pulmo-valve-open reads back.
constexpr const char* field_transform = "TemplateToPatient";  // 16 values, row-major 4x4
constexpr const char* field_centre = "ValveCentre";
constexpr const char* field_axis = "ValveAxis";
constexpr const char* field_scale = "ValveScale";

// Triangle orientation and Normals of each leaflet so that they point along `downstream`.
// Returns the number of leaflets flipped.
int orient_downstream(vtkPolyData* valve, const Vec3& downstream);
// Pushes every point that is not pinned to at least `margin` inside the lumen.
int keep_inside(Points& x, const std::vector<char>& pinned, const Lumen& lumen, double margin);

// Unfolds folded triangles (folded_triangles) in place: each round moves the unpinned
// points of the folded triangles and of their neighbours to the mean of their neighbours
// (a simultaneous local Laplacian step on positions; the neighbourhood grows by one ring
// every third round), then back to at least `margin` inside `lumen`. Stops when nothing is
// folded or after `rounds`; returns the folded triangles left (empty on success), and in
// `moved` the number of distinct points it moved.
std::vector<int> unfold_triangles(const std::vector<Triangle>& triangles, const SurfaceGraph& graph, Points& x,
                                  const std::vector<char>& pinned, const Lumen& lumen, double margin, int rounds,
                                  int* moved = nullptr);

// One line naming folded triangles for an error message: "cells 12 (leaflet 1, at x y z
// mm), ..." for the first `limit` of them.
std::string describe_triangles(vtkPolyData* surface, const Points& x, const std::vector<Triangle>& triangles,
                               const std::vector<int>& which, size_t limit = 8);

}  // namespace pulmo::valve
