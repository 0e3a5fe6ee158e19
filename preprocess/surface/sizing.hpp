// Target edge length of the surface remeshing (thesis 3.1: vmtk's `edgelength` array,
// about 3.6 mm at the valve and 8 mm at the bifurcation, before the tet -> hex split
// halves every edge).
#pragma once
#include <functional>
#include <string>

#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

enum class SizingKind {
  constant,        // h everywhere
  array,           // a point array on the input (vmtk's `edgelength`), in the input's unit
  valve_distance,  // a function of the distance d from the valve plane (below)
  expression,      // a muparser expression of x, y, z [m] giving h [m]
  radius           // the local vessel radius / cells_per_radius, with the valve band (radius.hpp)
};

// valve_distance: with d = |n . (x - p)| the distance from the plane through p with
// normal n,
//   h(d) = h_valve                                          for d <= fine_half_width
//   h(d) = h_valve + (h_far - h_valve) (d - w) / ramp       for w < d < w + ramp
//   h(d) = h_far                                            for d >= w + ramp.
struct ValveSizing {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double h_valve = 3.4e-3, h_far = 8e-3, fine_half_width = 0.020, ramp = 0.012;
};

// radius: the local radius from CGAL's Shape Diameter Function (radius.hpp).
struct RadiusOptions {
  int rays = 15;                  // SDF rays per triangle
  double cone_angle_deg = 60;     // SDF cone opening angle
  int smoothing_iterations = 20;  // Jacobi steps of the point radius
};
struct RadiusSizing {
  double cells_per_radius = 2;
  double min_length = 2e-4, max_length = 8e-3;  // [m]
  double gradation = 0.25;  // the target length grows by at most this per unit distance along the surface
  RadiusOptions radius;
};

struct SizingSpec {
  SizingKind kind = SizingKind::constant;
  RadiusSizing radius;       // kind radius; its valve band is `valve` (h_far unused)
  double h = 0;              // constant [m]
  ValveSizing valve;
  std::string expression;    // muparser, variables x, y, z in metres
  std::string array_name = "edgelength";
};

// The target length as a function of position, for the kinds that are one (all but
// `array`, which the remesher interpolates on the input). InputError for an expression
// that does not parse or gives a non-positive length at `probe`.
std::function<double(const Vec3&)> position_sizing(const SizingSpec& spec, const Vec3& probe);

double valve_distance_length(const ValveSizing& s, const Vec3& x);

// The integral of h(x)^-3 over the volume a closed, outward-oriented surface encloses,
// for the valve-distance sizing: the number of cells of edge h that fill it, up to a
// shape constant. By the divergence theorem with F = G(z) n, G' = h(|z|)^-3, z the signed
// distance from the valve plane, it is a surface integral (G is piecewise analytic).
double inverse_cube_volume_integral(const TriMesh& closed, const ValveSizing& s);

// Hexahedra that pulmo-tetmesh (TetGen -q 1.414, sizes from the surface) and
// pulmo-tet2hex (4 per tetrahedron) make from a surface remeshed with this sizing:
// kHexahedraPerInverseCube x the integral above. The constant is measured on the
// synthetic patients (README: 'Sizing presets'); it predicts their counts within 10 %.
double predicted_hexahedra(const TriMesh& closed, const ValveSizing& s);
inline constexpr double kHexahedraPerInverseCube = 21.5;

}  // namespace pulmo::surface
