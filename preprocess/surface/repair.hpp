// Repairs that cannot change the shape (thesis 3.1: the segmentation is cleaned before
// capping), and refusals, with the reason and the place, of what cannot be repaired.
#pragma once
#include <string>

#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

struct RepairReport {
  int merged_points = 0;          // coincident points merged (within the tolerance)
  int degenerate_removed = 0;     // triangles with a repeated point, removed
  int duplicate_removed = 0;      // the same three points twice, removed
  int zero_area_flipped = 0;      // zero-area triangles fixed by flipping their long edge
  int zero_area_left = 0;         // zero-area triangles no flip could fix
  int orientation_flipped = 0;    // triangles turned to agree with their neighbours
  int components_dropped = 0;     // small pieces not connected to the largest one
  bool turned_outward = false;    // every triangle reversed so that the surface faces out
  double merge_tolerance = 0;     // [m]
};

// Where to put locations in messages: the user's unit.
struct MessageUnit {
  double metres_per_unit = 1.0;
  std::string unit = "m";
  std::string file;  // names the input in every message
};

// Merges coincident points (distance <= tolerance_rel * bounding-box diagonal), removes
// triangles with a repeated point and duplicated triangles, flips the long edge of
// zero-area triangles, drops pieces not connected to the largest, and orients every
// triangle consistently (outward: positive volume with the open ends closed).
// InputError for what it refuses: non-manifold edges or vertices, a non-orientable piece.
RepairReport repair_surface(TriMesh& m, double tolerance_rel, bool keep_all_components,
                            const MessageUnit& mu);

// InputError when an edge has more than two triangles or a vertex joins two sheets.
void require_manifold(const TriMesh& m, const MessageUnit& mu, const std::string& when);

// InputError (or NumericalError when `after_remeshing`) when two non-adjacent triangles
// intersect; names how many pairs and where the first one is.
void require_no_self_intersections(const TriMesh& m, const MessageUnit& mu, const std::string& when,
                                   bool after_remeshing);
// The intersecting pairs (triangle indices), for tests and diagnostics.
std::vector<std::pair<int, int>> self_intersecting_pairs(const TriMesh& m);

}  // namespace pulmo::surface
