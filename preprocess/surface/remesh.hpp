// Isotropic remeshing with a local target edge length (Botsch and Kobbelt 2004, "A
// remeshing approach to multiresolution modeling", with the adaptive target of Dunyach
// et al. 2013): split edges longer than 4/3 h, collapse edges shorter than 4/5 h, flip
// edges towards valence 6, relax points tangentially, project them back onto the input.
// CGAL 5.5's isotropic_remeshing takes one uniform length only, hence this loop, on
// CGAL's Surface_mesh and Euler operations with an AABB tree per tagged patch.
//
// Cap rims (edges between triangles of different tags) stay sharp: rim points move only
// along their rim and are projected back onto the input rim; rim edges are never
// flipped; an edge from the rim inwards collapses onto the rim point. Every triangle
// keeps the tag of the patch it lies in.
#pragma once
#include <functional>

#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

struct RemeshOptions {
  // Target length at a position [m]; empty: interpolate input.sizing (the array kind).
  std::function<double(const Vec3&)> sizing;
  int iterations = 10;
  int min_rim_edges = 12;   // each cap rim keeps at least this many edges: h <= perimeter / n
  bool show_progress = true;
};

// Remeshes the tagged, closed `input`; returns the new mesh with `sizing` holding the
// target length at each point.
TriMesh remesh(const TriMesh& input, const RemeshOptions& options);

}  // namespace pulmo::surface
