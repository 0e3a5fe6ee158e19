// The local vessel radius on a capped, tagged surface, and the target edge length that
// follows from it (remesh/sizing = radius): h = radius / cells_per_radius, clamped to
// [min, max], never coarser than the valve band's length near the valve plane.
//
// The radius comes from CGAL's Shape Diameter Function (Surface_mesh_segmentation): for
// each wall triangle the robust mean length of rays cast inwards within a cone about its
// inward normal, which on a tube is its diameter. Cap triangles shoot along the vessel and
// are left out: a cap's points take the cap's own equivalent radius. The per-triangle
// values are averaged to the points, smoothed over the surface (Jacobi steps of the
// vertex graph's mean, so one noisy triangle does not make a fine spot), and each rim is
// held to at most its cap's radius, so that every outlet gets its cells across.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "preprocess/surface/ends.hpp"
#include "preprocess/surface/sizing.hpp"
#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

// Radius [m] at every point of `capped` (wall tag 1, caps as `caps`).
std::vector<double> local_radius(const TriMesh& capped, const std::vector<CapInfo>& caps, const RadiusOptions& options);

// Target edge length at every point: radius / cells_per_radius clamped to [min, max],
// the smaller of that and `valve`'s length where a valve plane is given (its far length
// then no longer caps the result), limited to grow by `gradation` per unit length.
std::vector<double> radius_target_lengths(const TriMesh& capped, const std::vector<double>& radius,
                                          const RadiusSizing& sizing, const ValveSizing* valve);

// Refuses, before remeshing, an outlet whose radius / cells_per_radius is below
// min_length: one sentence naming it, its diameter and the edge length it needs.
void check_outlets_resolvable(const std::vector<CapInfo>& caps, const RadiusSizing& sizing, const std::string& file,
                              double metres_per_unit, const std::string& unit);

// Hexahedra that pulmo-tetmesh and pulmo-tet2hex make from a surface remeshed to `lengths`:
// kHexahedraPerInverseCube x the integral of h^-3 over the volume, the volume taken slab by
// slab as each wall triangle's area times half its local radius (exact for a tube).
double predicted_hexahedra_of_lengths(const TriMesh& capped, const std::vector<double>& radius,
                                      const std::vector<double>& lengths);

// The cells across each cap of a remeshed surface (its diameter over the mean length of its
// triangles' edges) as JSON: every cap's, "narrowest" (the smallest outlet) and "fewest".
nlohmann::json cells_across_caps(const TriMesh& remeshed, const std::vector<CapInfo>& caps);

}  // namespace pulmo::surface
