// Synthetic inputs for the valve-placement tests, independent of pulmo-synth: a capped
// straight root with three sinus bulges, a trileaflet test valve with a known open
// configuration, and landmarks picked on the wall with a known ground truth.
#pragma once
#include <random>
#include <string>

#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/registration.hpp"

class vtkPolyData;

namespace pulmo::valve::synthetic {

struct RootShape {
  double radius = 12e-3;          // m, tube radius
  double length = 60e-3;          // m
  double annulus_z = 15e-3;       // m, local z of the annulus (valve nadir level)
  double sinus_bulge = 2e-3;      // m
  double sinus_centre = 7e-3;     // m above the annulus
  double sinus_width = 4e-3;      // m (Gaussian in z)
  double commissure_deg = 20;     // azimuth of commissure 0
  int n_theta = 96, n_z = 121;
  Rigid to_patient;               // local -> patient
};

// Wall radius at local height z and azimuth theta (radians).
double wall_radius(const RootShape& s, double z, double theta);
// Capped root in metres: CellEntityIds wall 1, inlet 2 (z = 0), outlet 3 (z = length).
vtkSmartPointer<vtkPolyData> make_root(const RootShape& s);

struct TestValve {
  double radius = 10;         // mm, template frame
  double commissure_h = 10;   // mm above the nadir
  double stent_h = 12;        // mm, stent plane
  double commissure_deg = 0;  // azimuth of the template's commissure 0
  int rows = 14;              // rows of the triangular grid of each leaflet
};
// Template in mm (LengthUnit "mm") with LeafletId, Attachment, FreeEdge, OpenDisplacement,
// Normals and field data StentVertices / StentRing. With `open_only`, the open surface
// (same connectivity, no arrays), for the user-valve path.
vtkSmartPointer<vtkPolyData> make_test_valve(const TestValve& v, bool open_surface = false);

struct Truth {
  Vec3 centre, axis;       // ring-plane centre, downstream
  double commissure_deg[3];
  Vec3 angle_reference;    // patient direction of local x
  double ring_height;      // m, ring plane above the annulus
};
// Landmarks (JSON, unit mm) and the truth for the root and valve; `noise` m of RMS
// displacement per landmark (components N(0, noise^2/3)), the ring normal tilted by
// noise / radius.
nlohmann::json make_landmarks(const RootShape& s, const TestValve& v, double noise, unsigned seed, Truth* truth);

// Azimuth (degrees) of `x` about the truth axis from its angle reference.
double azimuth_deg(const Truth& t, const Vec3& x);

std::string write_temp(vtkPolyData* data, const std::string& name);  // under the test temp dir
std::string write_temp_text(const std::string& text, const std::string& name);

}  // namespace pulmo::valve::synthetic

namespace pulmo::valve::synthetic {
// The open artery of pulmo-synth (mm) capped for the tests, in metres: each boundary
// loop is closed by a fan about its centroid and tagged by the nearest boundary of
// truth.json (inlet 2, outlets 3, 4, ...). Test-only stand-in for pulmo-surface.
vtkSmartPointer<vtkPolyData> cap_synthetic_artery(const std::string& open_path, const nlohmann::json& truth);
nlohmann::json read_json(const std::string& path);

// The template's OpenDisplacement field carried into the patient by the placement's
// rotation (what pulmo-valve-place hands to the opening step), one vector per valve point.
Points carried_open_displacement(const ValveTemplate& tpl, const Placement& placement);
}  // namespace pulmo::valve::synthetic
