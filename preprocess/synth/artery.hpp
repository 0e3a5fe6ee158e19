// The synthetic pulmonary artery of pulmo-synth (thesis 1.2 and 3.1): an implicit lumen
// (a smooth union of sphere-swept tubes along centrelines, plus three sinus bulges),
// contoured, opened by three planes, decimated and roughened like a segmentation export.
// With artery/generations > 1 the RPA and LPA split further into a tree of uneven Murray
// bifurcations (artery_tree.cpp), contoured zone by zone on sparse grids whose spacing
// follows the local radius, each outlet opened by its own plane.
//
// Everything here is in millimetres (the one place Pulmo writes geometry in mm). The
// shape is built in a local "valve frame" (z = valve axis, origin at the RVOT inlet
// centre, x = reference direction of the commissure angles) and moved into the patient
// frame by a rigid transform (rotation + origin), so the valve axis is not a coordinate
// axis of the output.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

class vtkPoints;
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
  // The tree (preset "tree"). generations = 1: the RPA and LPA are the outlets
  // (the patients). generations = G > 1: every vessel of generation g < G (the RPA and LPA
  // are generation 1) splits into a major and a minor daughter by Murray's law,
  // r_parent^3 = r_major^3 + r_minor^3, r_minor = split_ratio * r_major, at Murray's
  // optimal angles; 2^G outlets.
  long generations = 1;
  double split_ratio = 0;          // r_minor / r_major; 0: chosen so that the narrowest outlet is outlet_diameter
  double outlet_diameter = 1.5;    // the narrowest outlet when split_ratio = 0 [mm]
  double branch_length_ratio = 5;  // a daughter's length: ratio * r + 1.5 r_parent (inside the junction)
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

ArteryShape preset_shape(const std::string& name);  // "patient-a" | "patient-b" | "tree"
// The split ratio (r_minor / r_major) a tree is built with, and the narrowest outlet it gives
// [mm]: artery/split_ratio, or with 0 the ratio that makes the narrowest outlet (the minor
// daughter's minor daughter ..., from the narrower of the RPA and LPA) outlet_diameter,
// kept within [0.3, 0.85].
struct TreeSplit {
  double ratio, major_factor, minor_factor;  // r_major = major_factor r_parent, r_minor = minor_factor r_parent
  double narrowest_outlet;                   // diameter [mm]
};
TreeSplit tree_split(const ArteryShape& shape);
constexpr double min_tree_outlet_diameter = 1.0;  // [mm]: a narrower branch is refused
// InputError with one sentence for a shape that cannot be built (negative sizes, a
// branch wider than the trunk, noise comparable with a radius, ...).
void validate(const ArteryShape& shape, const ArteryMeshing& meshing, const LandmarkOptions& lm);
// The tree's own checks (called by validate when generations > 1): split ratio, narrowest
// outlet (at least min_tree_outlet_diameter), and an estimate of the contouring work.
void validate_tree(const ArteryShape& shape, const ArteryMeshing& meshing);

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
  std::string name;  // "inlet", "outlet_rpa", "outlet_lpa" (tree: "outlet_<branch>")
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
  // smooth random field of standard deviation `noise` [mm] near the wall. The patients
  // only: a tree is sampled zone by zone on sparse grids inside build_surface.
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

  bool is_tree() const { return tree_ != nullptr; }
  long outlet_count() const;  // 2 for the patients, 2^generations for a tree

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
  void move_along_lumen_gradient(vtkPoints* points, const std::vector<double>& offset, double factor) const;
  Vec3 wall_point_local(const Vec3& from, const Vec3& direction) const;
  // > 0 where the open surface is kept; `gradient` receives the active plane's normal.
  double clip_scalar_local(const Vec3& x, Vec3* gradient = nullptr) const;
  vtkSmartPointer<vtkPolyData> in_patient_frame(vtkPolyData* local) const;

  // The tree (artery_tree.cpp); null for the patients.
  struct Tree;
  std::shared_ptr<const Tree> tree_;
  Vec3 bifurcation_plane_e_ = Vec3::Zero();  // the RPA/LPA plane's in-plane direction (build_branches)
  void build_tree();
  double tree_lumen(const Vec3& x, double* noise_scale) const;
  vtkSmartPointer<vtkPolyData> build_tree_surface(const ArteryMeshing& meshing) const;
  void calibrate_tree_roughness(vtkPolyData* surface_local, double sigma) const;
  std::vector<OpenBoundary> tree_boundaries() const;
  void add_tree_truth(nlohmann::json& truth) const;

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
