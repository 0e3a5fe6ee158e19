// The open ends: which one is the inlet, flow extensions (vmtkflowextensions), flat caps
// (vmtksurfacecapper) and the boundary tags of the capped surface.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "preprocess/surface/repair.hpp"
#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

// The inlet: the open end whose centroid is nearest `inlet_point`, otherwise the one
// with the largest area (ties: smallest centroid x, then y, then z).
int choose_inlet(const std::vector<LoopGeometry>& ends, const std::optional<Vec3>& inlet_point);

// Extrudes the open end `loop` along its outward normal by `length` [m] in rings spaced
// about one rim edge apart; the rim is blended into its own plane over the first half
// of the extension, so the new end is planar. Returns the new open end.
Loop extend_end(TriMesh& m, const Loop& loop, double length);

struct CapInfo {
  int tag = 0;
  std::string name;
  double area = 0;         // [m^2]
  Vec3 centroid = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // outward
  double diameter = 0;     // [m], equivalent
  int rim_points = 0;
};

struct TagRule {
  std::optional<Vec3> inlet_point;
  std::vector<Vec3> outlet_points;  // optional: outlets in this order, nearest cap each
  std::vector<std::string> outlet_names;  // optional: names of outlets 3, 4, ...
};

// Caps every open end with a flat triangulation of its rim (no new points: ear clipping
// in the end's plane, a centre fan where the rim does not project to a simple polygon)
// and tags the surface: wall 1, inlet 2, outlets 3, 4, ... by the rule of TagRule:
// outlets listed by point first, the rest by decreasing cap area, ties (relative 1e-6)
// broken by the smallest centroid x, then y, then z. Neither depends on triangle or
// point order. Returns the caps in tag order.
std::vector<CapInfo> cap_and_tag(TriMesh& m, const TagRule& rule, const MessageUnit& mu);

// BoundaryNames for the caps (entry k names tag k + 1).
std::map<int, std::string> boundary_names_of(const std::vector<CapInfo>& caps);

// Outlet order key: decreasing area, then centroid coordinates.
bool outlet_before(const LoopGeometry& a, const LoopGeometry& b);

}  // namespace pulmo::surface
