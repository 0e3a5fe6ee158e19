#include "preprocess/valve-place/opening.hpp"

#include <cmath>

#include <fmt/format.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/params.hpp"
#include "pipeline/schemas.hpp"
#include "preprocess/valve-place/placement.hpp"

namespace pulmo::valve {

void declare_open_parameters(Parameters& p) {
  const OpenOptions d;
  p.real("open/wall_gap", d.wall_gap, "m", "the open leaflets are brought to this distance inside the wall", 0);
  p.real("open/pull", d.pull, "", "fraction of a leaflet's stand-off from the wall removed per adaptation round",
         0, 1);
  p.integer("open/adapt_iterations", d.adapt_iterations, "adapt-to-wall then smooth rounds", 0, 1000);
  p.integer("smoothing/iterations", d.smoothing_iterations,
            "Jacobi sweeps smoothing the displacement per round (attachment pinned at zero)", 0, 100000);
  p.real("smoothing/relaxation", d.smoothing_relaxation, "", "relaxation of each Jacobi sweep", 0, 1);
  p.real("open/interior_margin", d.interior_margin, "m", "open points are kept at least this far inside the wall", 0);
  p.integer("open/unfold_rounds", d.unfold_rounds,
            "local repair rounds for triangles of the open valve that the opening folded; a fold left after them "
            "is an error, and 0 makes any fold an error", 0, 1000);
}

OpenOptions open_options_from(const Parameters& p) {
  OpenOptions o;
  o.wall_gap = p.get_real("open/wall_gap");
  o.pull = p.get_real("open/pull");
  o.adapt_iterations = int(p.get_int("open/adapt_iterations"));
  o.smoothing_iterations = int(p.get_int("smoothing/iterations"));
  o.smoothing_relaxation = p.get_real("smoothing/relaxation");
  o.interior_margin = p.get_real("open/interior_margin");
  o.unfold_rounds = int(p.get_int("open/unfold_rounds"));
  return o;
}

Similarity read_placement_transform(vtkPolyData* closed, const std::string& file) {
  vtkDataArray* a = closed->GetFieldData() ? closed->GetFieldData()->GetArray(field_transform) : nullptr;
  require_input(a != nullptr && a->GetNumberOfTuples() * a->GetNumberOfComponents() == 16,
                fmt::format("closed valve '{}' has no field data '{}' (the placement transform): make it with "
                            "pulmo-valve-place", file, field_transform));
  Eigen::Matrix4d m;
  for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = a->GetComponent(k / a->GetNumberOfComponents(), k % a->GetNumberOfComponents());
  require_input(m.allFinite(), fmt::format("closed valve '{}': field data '{}' holds a NaN", file, field_transform));
  return Similarity::from_matrix(m);
}

namespace {

// Folded triangles of the open valve are repaired locally, else refused (pulmo-fsi would
// find its normals inconsistent once the valve opens).
void unfold_open(const std::vector<Triangle>& triangles, const SurfaceGraph& graph, vtkPolyData* closed, Points& y,
                 const std::vector<char>& pinned, const Lumen& lumen, const OpenOptions& o, Opening& out) {
  const std::vector<int> folded = folded_triangles(triangles, y);
  out.folded_before_repair = int(folded.size());
  if (folded.empty()) return;
  const std::string where = describe_triangles(closed, y, triangles, folded);
  if (o.unfold_rounds == 0)
    throw NumericalError(fmt::format("the opening folded {} triangle(s) of the open valve ({}) and "
                                     "open/unfold_rounds = 0 forbids repairing them", folded.size(), where));
  const std::vector<int> left =
      unfold_triangles(triangles, graph, y, pinned, lumen, o.interior_margin, o.unfold_rounds, &out.unfolded_points);
  if (!left.empty())
    throw NumericalError(fmt::format("the open valve has {} folded triangle(s) ({}) that {} repair rounds "
                                     "(open/unfold_rounds) could not unfold: its normals would be inconsistent",
                                     left.size(), describe_triangles(closed, y, triangles, left), o.unfold_rounds));
  log::warning("the opening folded {} triangle(s) of the open valve ({}): unfolded by moving {} point(s) locally",
               folded.size(), where, out.unfolded_points);
}

}  // namespace

Opening open_valve(vtkPolyData* closed, const Points& carried, const Lumen& lumen, const OpenOptions& o,
                   const std::string& file) {
  const Points x = points_of(closed);
  const std::vector<Triangle> triangles = triangles_of(closed);
  const std::vector<int> folded_closed = folded_triangles(triangles, x);
  require_input(folded_closed.empty(),
                fmt::format("closed valve '{}' has {} folded triangle(s) ({}): its normals are inconsistent; place "
                            "it again with pulmo-valve-place", file, folded_closed.size(),
                            describe_triangles(closed, x, triangles, folded_closed)));
  require_internal(carried.size() == x.size(), "open_valve: displacement and valve differ in size");
  vtkDataArray* att = closed->GetPointData()->GetArray(schema::attachment);
  require_internal(att != nullptr, "open_valve: the closed valve has no Attachment");
  std::vector<char> pinned(x.size());
  Points g = carried;
  for (size_t i = 0; i < x.size(); ++i) {
    pinned[i] = att->GetComponent(vtkIdType(i), 0) > 0.5;
    if (pinned[i]) g[i] = Vec3::Zero();  // the attachment line does not move
  }
  const SurfaceGraph graph = build_graph(closed);
  Opening out;
  for (int round = 0; round < o.adapt_iterations; ++round) {
    out.pulled = out.pushed = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      if (pinned[i]) continue;
      const Vec3 y = x[i] + g[i];
      const double sd = lumen.signed_distance(y);
      const double excess = sd + o.wall_gap;  // > 0: closer than the gap or outside
      if (excess > 0) {
        g[i] -= excess * lumen.outward_normal(y);
        ++out.pushed;
      } else if (o.pull > 0) {
        g[i] -= o.pull * excess * lumen.outward_normal(y);
        ++out.pulled;
      }
    }
    g = smooth_field(graph, g, pinned, o.smoothing_iterations, o.smoothing_relaxation);
  }
  // Smoothing may have moved points across the wall again: push those back, no smoothing after.
  Points y(x.size());
  for (size_t i = 0; i < x.size(); ++i) y[i] = x[i] + g[i];
  const int last_push = keep_inside(y, pinned, lumen, o.interior_margin);
  unfold_open(triangles, graph, closed, y, pinned, lumen, o, out);
  out.folded_open = int(folded_triangles(triangles, y).size());
  for (double c : {0.25, 0.5, 0.75}) {
    Points mid(x.size());
    for (size_t i = 0; i < x.size(); ++i) mid[i] = x[i] + c * (y[i] - x[i]);
    out.folded_midway = std::max(out.folded_midway, int(folded_triangles(triangles, mid).size()));
  }
  if (out.folded_midway > 0)
    log::warning("{} triangle(s) fold on the way from closed to open (closed + c g, c = 1/4, 1/2 or 3/4), though "
                 "neither end is folded", out.folded_midway);
  out.max_open_signed_distance = -1e30;
  double gap_sum = 0;
  size_t gap_count = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    g[i] = y[i] - x[i];
    const double sd = lumen.signed_distance(y[i]);
    out.max_open_signed_distance = std::max(out.max_open_signed_distance, sd);
    if (!pinned[i]) {
      gap_sum += -sd;
      ++gap_count;
    }
  }
  out.mean_wall_gap = gap_count ? gap_sum / double(gap_count) : 0;
  out.displacement = g;
  log::info("opening: {} adaptation rounds ({} points pulled to the wall, {} pushed inside in the last), {} "
            "pushed back after smoothing; mean distance to the wall {:.3g} mm",
            o.adapt_iterations, out.pulled, out.pushed, last_push, out.mean_wall_gap * 1e3);
  return out;
}

nlohmann::json Opening::report() const {
  return {{"pulled", pulled},
          {"pushed", pushed},
          {"max_open_signed_distance_m", max_open_signed_distance},
          {"mean_wall_gap_m", mean_wall_gap},
          {"folded_before_repair", folded_before_repair},
          {"unfolded_points", unfolded_points},
          {"folded_triangles", folded_open},
          {"folded_midway", folded_midway}};
}

}  // namespace pulmo::valve
