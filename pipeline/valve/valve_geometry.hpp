// Valve geometry for the Resistive Immersed Implicit Surface method (thesis 2.2, 2.4,
// 2.5.2): the leaflet surface at opening coefficient c, its narrow-band signed distance,
// the smeared delta, the normal, the closest-point extension of the opening field g, and
// the curvature. No PETSc and no MPI here: pure functions of the surface and a point.
// One definition for both wings: pulmo-fsi's resistive band and pulmo-post's band probe
// (the share of the pressure drop within the leaflets' layer) measure the same phi.
//
// Conventions (model-notes sections 3 and 4): lengths in metres; the valve's normals point
// downstream, so phi > 0 downstream; where the closest point lies on the leaflet's free
// boundary, |phi| is the distance to that edge and the sign comes from the normal of the
// triangle that holds the closest point, so phi jumps sign across the surface extending
// the leaflet past its edge.
//
// Curvature sign: H = -div n with n the oriented (downstream) normal, i.e. H is minus the
// sum of the principal curvatures measured along n. A sphere of radius R whose normal
// points OUTWARD has div n = 2/R, so H = -2/R; with the normal pointing inward H = +2/R.
// A cylinder of radius R with outward normal has H = -1/R. A flat surface has H = 0.
// H is computed on the discrete surface (a quadric fitted over each vertex's two-ring,
// see surface_curvature.hpp) and interpolated barycentrically at the closest point.
#pragma once
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <vtkSmartPointer.h>

class vtkPolyData;

namespace pulmo::valve_geometry {

// The valve as read from valve.vtp (pipeline/README.md, valve surface).
struct ValveSurface {
  std::vector<Eigen::Vector3d> closed_points;     // reference configuration [m]
  std::vector<std::array<int, 3>> triangles;      // consistently oriented (normals downstream)
  std::vector<Eigen::Vector3d> opening_field;     // g = OpenDisplacement [m]
  std::vector<int> leaflet_id;                    // LeafletId
  std::vector<char> free_edge;                    // FreeEdge
  std::vector<char> attachment;                   // Attachment
  std::string source;                             // file, for messages
  // The file's unit point normals (downstream) of the closed surface.
  // read_valve_surface orients every triangle so that its winding normal agrees with them.
  std::vector<Eigen::Vector3d> closed_normals;
};

// Reads and checks a valve surface (InputError naming the file for a missing array,
// non-triangles, a zero opening field where one is needed, NaN coordinates).
ValveSurface read_valve_surface(const std::string& path, bool need_opening_field);

// What a reader needs of a valve polydata: the whole valve.vtp schema (pulmo-fsi's input,
// its triangles re-wound to agree with Normals), or the shape only (a step's
// valve-NNNNNN.vtp that pulmo-post measures distances to): points and triangles with the
// winding pulmo-fsi wrote them in, LeafletId, Attachment and FreeEdge where present.
enum class ValveArrays { schema, shape };

// The same checks on a surface already in memory (`source` names it in messages): arrays
// LeafletId, Attachment, FreeEdge (schema only), Normals (3) and, when
// need_opening_field, OpenDisplacement (3, not zero everywhere); triangles only; finite
// values; no degenerate triangles; LengthUnit "m" (absent: metres assumed, logged) and
// a plausible size in metres. Triangles are re-wound to agree with Normals.
ValveSurface valve_surface_from_polydata(vtkPolyData* data, const std::string& source,
                                         bool need_opening_field,
                                         ValveArrays arrays = ValveArrays::schema);

// The checks of valve_surface_from_polydata on a ValveSurface built
// in code (tests, synthetic valves): sizes agree, indices valid, values finite, triangles
// not degenerate. Throws InputError naming surface.source.
void check_valve_surface(const ValveSurface& surface, bool need_opening_field);

// The valve at opening coefficient c as a polydata ready to write
// (points closed + c g, the schema's point arrays, Normals of the current shape,
// LengthUnit "m"); write_valve_surface writes it atomically (valve-NNNNNN.vtp).
vtkSmartPointer<vtkPolyData> valve_polydata(const ValveSurface& surface, double c);
void write_valve_surface(const ValveSurface& surface, double c, const std::string& path);

// What the solver needs at one point x near the valve.
struct BandSample {
  bool in_band = false;                 // |phi| <= eps
  double phi = 0;                       // signed distance [m]
  Eigen::Vector3d normal{0, 0, 0};      // unit normal of the surface at the closest point
  Eigen::Vector3d g{0, 0, 0};           // closest-point extension of the opening field [m]
  double curvature = 0;                 // H = -div n at the closest point, current shape [1/m]
  double reference_curvature = 0;       // H-hat at the same material point, closed shape [1/m]
  // Where the closest point is.
  Eigen::Vector3d closest_point{0, 0, 0};  // on the current surface [m]
  int triangle = -1;                    // index into ValveSurface::triangles (-1: none found)
  int leaflet = -1;                     // LeafletId of the nearest vertex of that triangle
  bool on_boundary = false;             // closest point on the surface's boundary (free edge)
};

// What ValveLevelSet computes at each update.
struct ValveLevelSetOptions {
  // Curvature of the current shape at every update (needed by the elastic term of the
  // full-FSI ODE only; prescribed-motion runs may switch it off to save the fit, and then
  // BandSample::curvature is NaN, so that a misuse shows). The reference curvature of the
  // closed shape is computed once, always.
  bool curvature = true;
  // The search tree is refitted at each update (cheap); it is rebuilt from scratch when
  // c has drifted by more than this from the c it was last built at (tree quality).
  double rebuild_drift = 0.25;
};

// The surface at one opening coefficient c: points = closed + c g, with a search
// structure built once per update. Thread-safe for concurrent evaluate() calls.
//
// Cost, valve of ~3000 triangles: update() ~1.6 ms (refit of one box tree per
// leaflet, normals, curvature fit); evaluate_in_band / evaluate_many ~0.6 us per band
// point. evaluate() computes the exact distance even far from the valve: in the bounding
// box of an open valve, where most points are out of the band, use near() per cell and
// evaluate_in_band() (README.md).
class ValveLevelSet {
 public:
  explicit ValveLevelSet(const ValveSurface& surface);
  ~ValveLevelSet();
  ValveLevelSet(ValveLevelSet&&) noexcept;
  ValveLevelSet& operator=(ValveLevelSet&&) noexcept;

  void update(double c);  // moves the surface; rebuilds the search structure
  double opening() const;
  // Axis-aligned box of the current surface grown by `margin` (only points inside it
  // can be in the band; the solver skips every cell outside it).
  std::array<double, 6> bounding_box(double margin) const;  // xmin, xmax, ymin, ymax, zmin, zmax
  BandSample evaluate(const Eigen::Vector3d& x, double eps) const;

  ValveLevelSet(const ValveSurface& surface, const ValveLevelSetOptions& options);

  // Like evaluate, but only searches within eps: for a point farther than eps from the
  // surface it returns in_band = false, triangle = -1 and phi = +infinity (the distance
  // is NOT computed). Several times faster for points outside the band. Thread-safe.
  BandSample evaluate_in_band(const Eigen::Vector3d& x, double eps) const;

  // Many points at once (e.g. the quadrature points of the cells in the bounding box),
  // warm-started from the previous point's closest triangle, which pays off when
  // consecutive points are close. band_only selects evaluate_in_band semantics.
  // out is resized to x.size(). Thread-safe (no shared mutable state).
  void evaluate_many(const std::vector<Eigen::Vector3d>& x, double eps, bool band_only,
                     std::vector<BandSample>& out) const;

  // Whether the surface comes closer to x than `radius`: with x a cell's centre and
  // radius = eps + the cell's half-diagonal, false means no point of the cell is in the
  // band, so its quadrature points need no evaluate (most cells of the bounding box of an
  // open valve). Stops at the first triangle found. Thread-safe.
  bool near(const Eigen::Vector3d& x, double radius) const;

  const ValveSurface& surface() const;
  const std::vector<Eigen::Vector3d>& current_points() const;     // closed + c g [m]
  const std::vector<Eigen::Vector3d>& vertex_normals() const;     // unit, current shape
  const std::vector<double>& vertex_curvature() const;            // H per vertex, current [1/m]
  const std::vector<double>& reference_vertex_curvature() const;  // H-hat per vertex [1/m]
  double area() const;                                            // of the current surface [m^2]

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Smeared Dirac delta of half-thickness eps (thesis eq. 2.4), [1/m]; integrates to 1 across.
double smeared_delta(double phi, double eps);

// With several valve surfaces, a point's phi is that of the nearest one: the smaller
// |phi| of `current` (NaN: none yet) and `candidate`; on a tie the current one stays.
inline double nearer_phi(double current, double candidate) {
  return current != current || std::abs(candidate) < std::abs(current) ? candidate : current;
}

}  // namespace pulmo::valve_geometry
