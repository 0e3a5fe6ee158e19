// The short quality report of pulmo-surface: triangle quality and edge length achieved
// against the target.
#pragma once
#include <nlohmann/json.hpp>

#include "preprocess/surface/trimesh.hpp"

namespace pulmo::surface {

// q = 4 sqrt(3) A / (l1^2 + l2^2 + l3^2): 1 for an equilateral triangle, 0 degenerate.
double triangle_quality(const TriMesh& m, int t);

// {"triangles", "points", "quality": {"min", "mean", "histogram": {"edges", "counts"}},
//  "edge_length": {"min", "mean", "max" [m], "ratio_to_target": {"min", "mean", "max",
//  "fraction_within_0.8_1.33"}}, "target_edge_length": {"min", "mean", "max" [m]}}.
// The ratio needs m.sizing (the target at each point); without it only lengths.
nlohmann::json quality_report(const TriMesh& m);

}  // namespace pulmo::surface
