// The synthetic pulmonary artery of pulmo-synth (thesis 1.2 and 3.1): an implicit lumen
// (a smooth union of sphere-swept tubes along centrelines, plus three sinus bulges),
// contoured, opened by three planes, decimated and roughened like a segmentation export.
//
// Everything here is in millimetres (the one place Pulmo writes geometry in mm). The
// shape is built in a local "valve frame" (z = valve axis, origin at the RVOT inlet
// centre, x = reference direction of the commissure angles) and moved into the patient
// frame by a rigid transform (rotation + origin), so the valve axis is not a coordinate
// axis of the output.
#pragma once
#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

class vtkPolyData;
class vtkImageData;

namespace pulmo::synth {

using Vec3 = Eigen::Vector3d;

// Dimensions of the artery [mm, degrees]. Every one is a parameter (artery/...).
struct ArteryShape {
  double rvot_diameter = 26, rvot_length = 12;
  double annulus_diameter = 24;
  double sinus_height = 16;       // annulus to the sino-tubular junction, along the axis
  double sinus_bulge = 3;         // radial depth of each sinus beyond the root
  double commissure_height = 15;  // annulus to the top of the commissures
  double ring_offset = 2;         // sino-tubular junction to the ring (stent) plane
  double trunk_diameter = 27, trunk_length = 50;  // length: annulus to bifurcation
  double trunk_bend_deg = 25;                     // total turn of the trunk centreline
  double rpa_diameter = 19, lpa_diameter = 17;
  double rpa_length = 40, lpa_length = 30;        // bifurcation point to outlet
  double bifurcation_angle_deg = 95;              // between the two branch directions
  double rpa_angle_share = 0.55;                  // fraction of that angle on the RPA side
  double branch_plane_deg = 90;  // bifurcation plane about the trunk tangent, from the bend plane
  double blend_radius = 4;       // smooth-union radius at the bifurcation and carina
  double commissure_angle_deg = 20;  // azimuth of commissure 0 from the reference direction
  std::array<double, 3> rotation_deg{{20, -30, 10}};  // patient frame: Z, then Y, then X
  Vec3 origin{10, -40, 120};                           // RVOT inlet centre, patient frame
};

struct ArteryMeshing {
  double grid_spacing = 0.5;      // voxel size of the contoured implicit function [mm]
  long target_triangles = 24000;  // after decimation (approximate)
  double surface_noise = 0.15;    // standard deviation of the normal displacement [mm]
  long seed = 1;
};

struct LandmarkOptions {
  double noise = 0.5;  // RMS length of each landmark's random displacement [mm]
  long seed = 2;
};

ArteryShape preset_shape(const std::string& name);  // "patient-a" | "patient-b"
// InputError with one sentence for a shape that cannot be built (negative sizes, a
// branch wider than the trunk, noise comparable with a radius, ...).
void validate(const ArteryShape& shape, const ArteryMeshing& meshing, const LandmarkOptions& lm);

// What the thesis picks by hand in the CT (section 3.2.2), in the patient frame [mm].
struct Landmarks {
  std::array<Vec3, 6> stent_vertices;  // on the wall in the ring plane, 60 degrees apart
  std::array<Vec3, 3> commissures;     // on the wall at the commissure height
  Vec3 ring_point, ring_normal;        // centre of the ring plane; normal points downstream
};
nlohmann::json landmarks_json(const Landmarks& lm, double noise, long seed);
// Each point moved by a random vector of RMS length `noise` (components N(0, noise^2/3));
// the normal tilted by a random vector of RMS length noise / ring_radius.
Landmarks perturb_landmarks(const Landmarks& exact, double noise, double ring_radius, long seed);

// A cross-section where the lumen is a circle of known diameter (for the tests).
struct Section {
  std::string name;  // "trunk", "rpa", "lpa"
  Vec3 centre, tangent;
  double diameter;
};
struct OpenBoundary {
  std::string name;  // "inlet", "outlet_rpa", "outlet_lpa"
  Vec3 centre, outward_normal;
  double diameter;
};

class ArteryModel {
 public:
  explicit ArteryModel(const ArteryShape& shape);

  // Signed lumen function in the LOCAL frame [mm]: negative inside, the distance to
  // the wall away from the blends.
  double lumen_local(const Vec3& x) const;
  // The implicit function sampled on a grid covering the lumen (local frame), plus a
  // smooth random field of standard deviation `noise` [mm] near the wall.
  vtkSmartPointer<vtkImageData> sample_local(double spacing, double noise, long seed) const;
  static constexpr double noise_length = 2.0;  // correlation length of the roughness [mm]
  // Contour, open, decimate, roughen: the segmentation-like surface, patient frame.
  vtkSmartPointer<vtkPolyData> build_surface(const ArteryMeshing& meshing) const;

  Landmarks exact_landmarks() const;  // patient frame
  std::vector<Section> mid_sections() const;
  std::vector<OpenBoundary> boundaries() const;
  nlohmann::json truth(const Landmarks& exact) const;

  Vec3 to_patient(const Vec3& local) const { return rotation_ * local + shape_.origin; }
  Vec3 dir_to_patient(const Vec3& local) const { return rotation_ * local; }
  double annulus_z() const { return shape_.rvot_length; }
  double ring_z() const { return shape_.rvot_length + shape_.sinus_height + shape_.ring_offset; }
  double ring_radius() const;  // wall radius in the ring plane

 private:
  struct Sphere {
    Vec3 centre;
    double radius;
  };
  struct Curve {  // a sampled centreline with its radius
    std::vector<Vec3> points, tangents;
    std::vector<double> arclength, radius;
    Vec3 at(double s) const;
    Vec3 tangent_at(double s) const;
  };
  void build_trunk();
  void build_branches();
  void build_sinuses();
  static std::vector<Sphere> spheres_along(const Curve& c);
  void calibrate_roughness(vtkPolyData* surface_local, double sigma) const;
  Vec3 wall_point_local(const Vec3& from, const Vec3& direction) const;
  // > 0 where the open surface is kept; `gradient` receives the active plane's normal.
  double clip_scalar_local(const Vec3& x, Vec3* gradient = nullptr) const;
  vtkSmartPointer<vtkPolyData> in_patient_frame(vtkPolyData* local) const;

  ArteryShape shape_;
  Eigen::Matrix3d rotation_;
  Curve trunk_, rpa_, lpa_;
  std::vector<Sphere> trunk_spheres_, rpa_spheres_, lpa_spheres_, sinus_spheres_;
  double extension_ = 6;  // the tubes go on past the cut planes by this much [mm]
};

// Writes artery-open.stl, artery-open.vtp, landmarks.json and truth.json into `dir`, all
// or nothing. Returns the surface.
struct ArteryOutputs {
  vtkSmartPointer<vtkPolyData> surface;
  Landmarks exact, noisy;
  nlohmann::json truth;
};
ArteryOutputs generate_artery(const ArteryShape& shape, const ArteryMeshing& meshing,
                              const LandmarkOptions& lm);

}  // namespace pulmo::synth
