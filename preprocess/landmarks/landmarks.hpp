// pulmo-landmarks: the valve landmarks of landmarks.json (ring plane, six stent vertices,
// three commissures) found automatically on a capped, tagged artery (pulmo-surface's output):
// the centreline from the inlet (CGAL mean curvature flow skeleton, then refined through the
// centroids of surface sections normal to it), the diameter profile D(s) and the sinus lobes
// along it, the sino-tubular junction, and the ring plane `ring_offset` past it (or, without
// sinuses, `ring_distance` inlet diameters from the inlet). See preprocess/landmarks/README.md.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

#include "pipeline/params.hpp"
#include "preprocess/landmarks/sections.hpp"

class vtkPolyData;

namespace pulmo::landmarks {

struct Options {
  // centreline/
  long skeleton_triangles = 4000;  // the surface copy the skeleton flows on
  double step = 0.5e-3;            // section spacing along the centreline [m]
  double smoothing = 2e-3;         // Gaussian width of the centroid line [m]
  // landmarks/
  double sinus_ratio = 1.07;       // lobe radius / commissure radius that means "sinuses"
  double sinus_search = 2.0;       // sinuses are looked for this many inlet diameters from the inlet
  double lobe_fraction = 0.1;      // the sinus extent: lobe amplitude above this fraction of its peak
  double ring_offset = 2e-3;       // STJ to the ring plane [m]
  double ring_distance = 1.15;     // without sinuses: inlet to ring plane [inlet diameters]
  double commissure_azimuth = 0;   // without sinuses: commissure 0 from the largest outlet [deg]
  std::string commissure_fit = "three_lobe";  // or "harmonics"
  double commissure_height = 3e-3; // commissure points this far upstream of the ring plane [m]
  double axis_window = 0.75;       // axis fitted over this many ring diameters upstream of the ring
  double loop_clearance = 2.0;     // another loop within this many ring radii of the centre: refused
};

void declare_parameters(Parameters& p);
Options options_from(const Parameters& p);

// One section of the surface normal to the centreline.
struct Section {
  double s = 0;                       // arc length from the inlet centre [m]
  Vec3 point, normal;                 // the plane
  Vec3 centroid = Vec3::Zero();       // area centroid of the loop around the centreline
  double area = 0, diameter = 0;      // equivalent diameter sqrt(4 A / pi)
  double mean_radius = 0, lobe = 0;   // r(theta) about the centroid: mean and cos(3 theta) amplitude
  double min_radius = 0, max_radius = 0;  // of the six-harmonic fit of r(theta)
  bool valid = false;                 // a loop surrounds the centreline point
  bool star = false;                  // ... and is star-shaped about its centroid
  double lobe_ratio() const { return mean_radius > lobe ? (mean_radius + lobe) / (mean_radius - lobe) : 0; }
};

struct SinusDetection {
  bool detected = false;
  double peak_lobe_ratio = 0;   // largest (mean + A3) / (mean - A3) within the search window
  double s_peak = 0;            // where [m]
  double s_annulus = 0, s_widest = 0, s_stj = 0;  // [m]
  double d_annulus = 0, d_widest = 0, d_stj = 0;  // equivalent diameters [m]
  double lobe_start = 0, lobe_end = 0;            // where the lobe amplitude exceeds half its peak [m]
  double extent_start = 0, extent_end = 0;        // ... exceeds landmarks/lobe_fraction of it [m]
  std::string criterion;
};

struct Result {
  // The landmarks (metres, patient frame).
  std::array<Vec3, 6> stent_vertices;
  std::array<Vec3, 3> commissures;
  Vec3 ring_point, ring_normal;
  std::array<double, 3> commissure_azimuths_deg;  // from `reference`, right-handed about the normal
  Vec3 reference;                                  // the largest outlet's direction in the ring plane
  std::string commissure_method;                   // "sinus lobes" | "largest outlet"
  // How they were found.
  SinusDetection sinus;
  double s_ring = 0, ring_diameter = 0, inlet_diameter = 0;
  Vec3 inlet_centre;
  int largest_outlet_tag = 0;
  std::vector<Section> profile;
  std::vector<Vec3> skeleton_path;  // the skeleton nodes walked (before refinement)
  std::vector<Vec3> centreline;     // the refined centreline, from the inlet (profile[i].point)
  Loop ring_loop, commissure_loop;
  long skeleton_nodes = 0, input_triangles = 0, skeleton_triangles = 0;
  double skeleton_s = 0, decimation_s = 0, sections_s = 0;
};

// The whole search on a capped surface in metres. InputError (one sentence naming `file`)
// for no inlet tag, a ring plane outside the vessel, or a ring plane that cuts the wall in
// more than one loop near the centreline.
Result find_landmarks(vtkPolyData* capped, const Options& options, const std::string& file);

// landmarks.json (unit mm, the schema of pipeline/README.md, plus method, sinus detection
// and the diameter profile summary).
nlohmann::json landmarks_json(const Result& r, const Options& o);
// The profile as CSV (s, diameter, centroid, lobe amplitude, ..., millimetres).
std::string profile_csv(const Result& r);

}  // namespace pulmo::landmarks
