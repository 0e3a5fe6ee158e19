// Clipping (thesis 3.1: "cutting the geometry just before the secondary branches"): a
// plane given by a point and a normal cuts the surface along the section nearest the
// point; the piece connected to the inlet is kept, the rest is dropped.
#pragma once
#include <string>
#include <vector>

#include "preprocess/surface/repair.hpp"
#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

struct ClipPlane {
  Vec3 point = Vec3::Zero();   // [m], inside the section to cut
  Vec3 normal = Vec3::UnitZ(); // any length; the side it points to is not needed
};

struct ClipReport {
  int triangles_removed = 0;
  double section_diameter = 0;  // [m], equivalent diameter of the cut section
  Vec3 section_centroid = Vec3::Zero();
};

// Cuts `m` along the intersection with `plane` nearest plane.point and keeps the part
// that contains the vertex `inlet_vertex` (a point of the inlet's open end). Returns the
// new index of that vertex through `inlet_vertex`. InputError naming the plane when it
// misses the surface, when the point lies outside the section it cuts, or when the cut
// separates nothing.
ClipReport clip_with_plane(TriMesh& m, const ClipPlane& plane, int& inlet_vertex, const MessageUnit& mu,
                           const std::string& plane_name);

// "At a distance along a branch from the bifurcation": the plane through
// bifurcation + distance * a, normal a, where a is the unit vector from the bifurcation
// point to the centroid of the open end nearest `branch_end`.
ClipPlane branch_plane(const TriMesh& m, const Vec3& bifurcation, const Vec3& branch_end, double distance,
                       const MessageUnit& mu);

}  // namespace pulmo::surface
