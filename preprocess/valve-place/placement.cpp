#include "preprocess/valve-place/placement.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/params.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"

namespace pulmo::valve {

namespace {

constexpr double deg = M_PI / 180.0;

Vec3 json_point(const nlohmann::json& j, const std::string& what, const std::string& file) {
  require_input(j.is_array() && j.size() == 3,
                fmt::format("landmarks '{}': {} must be [x, y, z]", file, what));
  Vec3 p;
  for (int c = 0; c < 3; ++c) {
    require_input(j[size_t(c)].is_number(), fmt::format("landmarks '{}': {} holds a non-number", file, what));
    p[c] = j[size_t(c)].get<double>();
  }
  require_input(p.allFinite(), fmt::format("landmarks '{}': {} is not finite", file, what));
  return p;
}

Points json_points(const nlohmann::json& j, const char* key, size_t count, const std::string& file) {
  require_input(j.contains(key) && j[key].is_array() && j[key].size() == count,
                fmt::format("landmarks '{}' needs \"{}\": a list of {} points [x, y, z]", file, key, count));
  Points p;
  for (size_t k = 0; k < count; ++k) p.push_back(json_point(j[key][k], fmt::format("{}[{}]", key, k), file));
  return p;
}

double smoothstep01(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// The valve axis as the line through the area centroids of lumen cross-sections about the
// stent plane (between the sinuses and the trunk the lumen is a near-circular tube):
// unlike a normal from a few noisy landmarks it averages the wall, so it does not grow
// with the landmark noise. Sections deep in the sinuses are avoided: on pulmo-synth's
// patients they tilted the axis by about 3 degrees.
Vec3 lumen_axis(const Lumen& lumen, const Vec3& centre, Vec3 axis, double radius,
                const PlaceOptions& o, const std::string& artery_file, int* used) {
  *used = 0;
  for (int pass = 0; pass < 3; ++pass) {
    Points centres;
    for (int k = 0; k < o.axis_sections; ++k) {
      const double f = o.axis_sections == 1 ? o.axis_section_near
                                            : o.axis_section_near + (o.axis_section_far - o.axis_section_near) *
                                                                        k / double(o.axis_sections - 1);
      try {
        const Points loop = cross_section_loop(lumen.wall(), {centre - f * radius * axis, axis}, artery_file);
        centres.push_back(loop_centroid(loop));
      } catch (const InputError&) {
        // A section that leaves the artery (a short root) is simply not used.
      }
    }
    if (centres.size() < 3) {
      log::warning("only {} lumen sections about the stent plane: the axis comes from the stent vertices",
                   centres.size());
      return axis;
    }
    const Vec3 c0 = centroid(centres);
    Eigen::MatrixXd A(centres.size(), 3);
    for (size_t i = 0; i < centres.size(); ++i) A.row(Eigen::Index(i)) = (centres[i] - c0).transpose();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    Vec3 line = svd.matrixV().col(0).normalized();
    if (line.dot(axis) < 0) line = -line;
    axis = line;
    *used = int(centres.size());
  }
  return axis;
}

// Angle about `axis` (through `centre`) that best takes the placed template's commissures
// (and, optionally, its stent vertices) onto the landmarks'.
double axial_angle(const Similarity& S, const ValveTemplate& tpl, const Landmarks& lm, const Vec3& centre,
                   const Vec3& axis, bool use_stent, double* rms_deg) {
  Points placed_comm;
  for (const auto& c : tpl.commissures) placed_comm.push_back(S(c));
  double rms = 0;
  const double alpha_c = best_axial_rotation(placed_comm, lm.commissures, centre, axis, &rms);
  if (rms_deg) *rms_deg = rms / deg;
  if (!use_stent) return alpha_c;
  Vec3 e1, e2;
  plane_basis(axis, e1, e2);
  auto azimuth = [&](const Vec3& x) {
    const Vec3 d = x - centre;
    return std::atan2(d.dot(e2), d.dot(e1));
  };
  // Each rotated template stent vertex against the landmark stent vertex nearest in angle.
  double sum = 0, worst = 0;
  for (const auto& v : tpl.stent_vertices) {
    const double a = azimuth(S(v)) + alpha_c;
    double best = 1e9;
    for (const auto& w : lm.stent_vertices) {
      const double d = std::remainder(azimuth(w) - a, 2 * M_PI);
      if (std::abs(d) < std::abs(best)) best = d;
    }
    sum += best;
    worst = std::max(worst, std::abs(best));
  }
  if (worst > 15 * deg) {
    log::warning("the template's stent vertices sit {:.1f} degrees from the landmarks' once the commissures "
                 "match: the rotation uses the commissures only", worst / deg);
    return alpha_c;
  }
  // The commissure residuals sum to about zero at alpha_c: the mean over all nine.
  return alpha_c + sum / double(tpl.stent_vertices.size() + tpl.commissures.size());
}

Similarity rotate_about_axis(Similarity S, const Vec3& axis, double angle) {
  // Rotation about the line through S.target (the image of the stent centre).
  S.R = rotation_about(axis, angle) * S.R;
  return S;
}

void set_vector_field(vtkFieldData* fd, const char* name, const double* v, int n) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(1);
  a->SetNumberOfTuples(n);
  for (int i = 0; i < n; ++i) a->SetValue(i, v[i]);
  fd->AddArray(a);
}

void set_points_field(vtkFieldData* fd, const char* name, const Points& p) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(3);
  a->SetNumberOfTuples(vtkIdType(p.size()));
  for (size_t i = 0; i < p.size(); ++i) a->SetTuple(vtkIdType(i), p[i].data());
  fd->AddArray(a);
}

// Where an attachment point goes on the wall: along the ray from the valve axis through
// it (outwards when it is inside the lumen, inwards when outside), `inset` short of the
// wall. Moving each point in its own half-plane through the axis keeps the order of the
// attachment line (its azimuth and height do not change), so neighbouring points cannot
// swap places. The closest wall point did not: seen from about 1 mm inside a coarse
// faceted wall, it jumps between facets by tenths of a millimetre, more than the spacing
// of the attachment points near a commissure, and folded the triangles there. The
// closest wall point is the fallback when the ray meets no wall (an outlet opening).
Vec3 attachment_target(const Lumen& lumen, const Vec3& x, const Vec3& centre, const Vec3& axis, double inset,
                       double reach, bool* by_ray) {
  const Vec3 d = x - centre;
  Vec3 radial = d - d.dot(axis) * axis;
  *by_ray = false;
  if (radial.norm() > 0) {
    radial.normalize();
    const Vec3 dir = lumen.signed_distance(x) <= 0 ? radial : Vec3(-radial);
    Vec3 hit;
    if (lumen.first_wall_crossing(x, x + reach * dir, &hit)) {
      *by_ray = true;
      return hit - inset * radial;
    }
  }
  const Vec3 wall = lumen.closest_wall_point(x);
  return wall - inset * lumen.outward_normal(wall);
}

}  // namespace

Landmarks read_landmarks(const std::string& path, const std::string& cli_unit) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("landmarks '{}' is not valid JSON ({})", path, e.what()));
  }
  require_input(j.is_object(), fmt::format("landmarks '{}' must hold a JSON object", path));
  Landmarks lm;
  if (!cli_unit.empty()) {
    lm.unit = cli_unit;
  } else {
    require_input(j.contains("unit") && j["unit"].is_string(),
                  fmt::format("landmarks '{}' does not say its length unit: add \"unit\": \"mm\" (or cm, m) "
                              "or give --length-unit", path));
    lm.unit = j["unit"].get<std::string>();
  }
  const double f = metres_per(lm.unit, path);
  lm.stent_vertices = json_points(j, "stent_vertices", 6, path);
  lm.commissures = json_points(j, "commissures", 3, path);
  require_input(j.contains("ring_plane") && j["ring_plane"].is_object(),
                fmt::format("landmarks '{}' needs \"ring_plane\": {{\"point\": [..], \"normal\": [..]}}", path));
  lm.ring.point = json_point(j["ring_plane"].value("point", nlohmann::json()), "ring_plane.point", path);
  lm.ring.normal = json_point(j["ring_plane"].value("normal", nlohmann::json()), "ring_plane.normal", path);
  require_input(lm.ring.normal.norm() > 0, fmt::format("landmarks '{}': ring_plane.normal is zero", path));
  lm.ring.normal.normalize();
  for (auto& p : lm.stent_vertices) p *= f;
  for (auto& p : lm.commissures) p *= f;
  lm.ring.point *= f;
  return lm;
}

void declare_place_parameters(Parameters& p) {
  const PlaceOptions d;
  p.real("landmarks/max_wall_distance", d.max_landmark_distance, "m",
         "a stent vertex or commissure farther than this from the artery wall is an input error", 0);
  p.selection("placement/axis", d.axis_source, {"lumen", "stent", "ring"},
              "valve axis: line through lumen section centroids about the stent plane (lumen), normal of "
              "the stent-vertex circle (stent) or the landmark ring normal (ring)");
  p.real("placement/axis_section_near", d.axis_section_near, "",
         "first lumen section for the axis, in stent radii upstream of the stent plane (negative: downstream)");
  p.real("placement/axis_section_far", d.axis_section_far, "",
         "last lumen section for the axis, in stent radii upstream of the stent plane");
  p.integer("placement/axis_sections", d.axis_sections, "number of lumen sections for the axis", 1, 100);
  p.boolean("placement/rotation_uses_stent_vertices", d.rotation_uses_stent,
            "the stent vertices join the commissures in the least-squares rotation about the axis");
  p.integer("placement/ring_points", d.ring_points, "points of the resampled ring loop (ICP target)", 12, 100000);
  p.integer("icp/max_iterations", d.icp.max_iterations, "ICP iteration limit", 1, 100000);
  p.real("icp/tolerance", d.icp.tolerance, "", "ICP stops when the RMS changes by less than this (relative)", 0);
  p.real("resize/transition_width", d.transition_width, "",
         "the resize weight falls from 1 on the attachment line to 0 over this geodesic distance, in stent radii",
         1e-3);
  p.real("resize/attachment_inset", d.attachment_inset, "m", "the attachment line is placed this far inside the wall", 0);
  p.real("resize/interior_margin", d.interior_margin, "m", "other valve points are kept at least this far inside", 0);
  p.integer("resize/smoothing_iterations", d.smoothing_iterations,
            "Jacobi sweeps smoothing the resizing displacement (attachment and central part pinned)", 0, 100000);
  p.real("resize/smoothing_relaxation", d.smoothing_relaxation, "", "relaxation of each Jacobi sweep", 0, 1);
  p.selection("resize/interior_target", d.interior_target, {"wall", "attachment"},
              "what the points between the attachment line and the central part move by, times the weight: their "
              "own vector to the nearest wall point (wall, thesis 3.2.2) or the displacement of their nearest "
              "attachment point (attachment)");
  p.integer("resize/unfold_rounds", d.unfold_rounds,
            "local repair rounds for triangles the resizing folded (Laplacian steps on the folded triangles' "
            "points and their neighbours); a fold left after them is an error, and 0 makes any fold an error",
            0, 1000);
}

PlaceOptions place_options_from(const Parameters& p) {
  PlaceOptions o;
  o.max_landmark_distance = p.get_real("landmarks/max_wall_distance");
  o.axis_source = p.get_text("placement/axis");
  o.axis_section_near = p.get_real("placement/axis_section_near");
  o.axis_section_far = p.get_real("placement/axis_section_far");
  o.axis_sections = int(p.get_int("placement/axis_sections"));
  o.rotation_uses_stent = p.get_bool("placement/rotation_uses_stent_vertices");
  o.ring_points = int(p.get_int("placement/ring_points"));
  o.icp.max_iterations = int(p.get_int("icp/max_iterations"));
  o.icp.tolerance = p.get_real("icp/tolerance");
  o.transition_width = p.get_real("resize/transition_width");
  o.attachment_inset = p.get_real("resize/attachment_inset");
  o.interior_margin = p.get_real("resize/interior_margin");
  o.smoothing_iterations = int(p.get_int("resize/smoothing_iterations"));
  o.smoothing_relaxation = p.get_real("resize/smoothing_relaxation");
  o.interior_target = p.get_text("resize/interior_target");
  o.unfold_rounds = int(p.get_int("resize/unfold_rounds"));
  return o;
}

int orient_downstream(vtkPolyData* valve, const Vec3& downstream) {
  vtkDataArray* ids = valve->GetPointData()->GetArray(schema::leaflet_id);
  require_internal(ids != nullptr, "orient_downstream: no LeafletId");
  auto leaflet_of_cell = [&](vtkIdList* pts) { return int(std::lround(ids->GetComponent(pts->GetId(0), 0))); };
  Points n = point_normals(valve);
  std::map<int, double> flux;
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i)
    flux[int(std::lround(ids->GetComponent(i, 0)))] += n[size_t(i)].dot(downstream);
  std::set<int> flip;
  for (const auto& [leaflet, f] : flux)
    if (f < 0) flip.insert(leaflet);
  if (!flip.empty()) {
    vtkNew<vtkCellArray> polys;
    vtkNew<vtkIdList> pts;
    for (vtkIdType c = 0; c < valve->GetNumberOfCells(); ++c) {
      valve->GetCellPoints(c, pts);
      if (flip.count(leaflet_of_cell(pts))) {
        vtkNew<vtkIdList> reversed;
        for (vtkIdType k = pts->GetNumberOfIds() - 1; k >= 0; --k) reversed->InsertNextId(pts->GetId(k));
        polys->InsertNextCell(reversed);
      } else {
        polys->InsertNextCell(pts);
      }
    }
    valve->SetPolys(polys);
    valve->BuildCells();
    n = point_normals(valve);
  }
  vtkNew<vtkDoubleArray> normals;
  normals->SetName(schema::normals);
  normals->SetNumberOfComponents(3);
  normals->SetNumberOfTuples(valve->GetNumberOfPoints());
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i) normals->SetTuple(i, n[size_t(i)].data());
  valve->GetPointData()->RemoveArray(schema::normals);
  valve->GetPointData()->SetNormals(normals);
  return int(flip.size());
}

int keep_inside(Points& x, const std::vector<char>& pinned, const Lumen& lumen, double margin) {
  int moved = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (pinned[i]) continue;
    bool was_moved = false;
    for (int pass = 0; pass < 4; ++pass) {
      const double sd = lumen.signed_distance(x[i]);
      if (sd <= -margin) break;
      x[i] -= (sd + margin) * lumen.outward_normal(x[i]);
      was_moved = true;
    }
    moved += was_moved;
  }
  return moved;
}

std::vector<int> unfold_triangles(const std::vector<Triangle>& triangles, const SurfaceGraph& graph, Points& x,
                                  const std::vector<char>& pinned, const Lumen& lumen, double margin, int rounds,
                                  int* moved) {
  std::vector<char> ever_moved(x.size(), 0);
  std::vector<int> folded = folded_triangles(triangles, x);
  for (int round = 0; round < rounds && !folded.empty(); ++round) {
    // The folded triangles' points, grown by one ring of neighbours every third round (a
    // fold that one ring cannot undo usually needs room around it).
    std::vector<char> region(x.size(), 0);
    for (int t : folded)
      for (auto i : triangles[size_t(t)]) region[size_t(i)] = 1;
    for (int ring = 0; ring < 1 + round / 3; ++ring) {
      std::vector<char> grown = region;
      for (size_t i = 0; i < x.size(); ++i)
        if (region[i])
          for (int j : graph.neighbours[i]) grown[size_t(j)] = 1;
      region.swap(grown);
    }
    Points next = x;
    std::vector<char> fixed(x.size(), 1);
    for (size_t i = 0; i < x.size(); ++i) {
      if (!region[i] || pinned[i] || graph.neighbours[i].empty()) continue;
      Vec3 mean = Vec3::Zero();
      for (int j : graph.neighbours[i]) mean += x[size_t(j)];
      next[i] = mean / double(graph.neighbours[i].size());
      fixed[i] = 0;
      ever_moved[i] = 1;
    }
    keep_inside(next, fixed, lumen, margin);
    x.swap(next);
    folded = folded_triangles(triangles, x);
  }
  if (moved) *moved = int(std::count(ever_moved.begin(), ever_moved.end(), 1));
  return folded;
}

std::string describe_triangles(vtkPolyData* surface, const Points& x, const std::vector<Triangle>& triangles,
                               const std::vector<int>& which, size_t limit) {
  vtkDataArray* leaflet = surface->GetPointData()->GetArray(schema::leaflet_id);
  std::string text;
  for (size_t k = 0; k < which.size() && k < limit; ++k) {
    const Triangle& t = triangles[size_t(which[k])];
    const Vec3 c = (x[size_t(t[0])] + x[size_t(t[1])] + x[size_t(t[2])]) / 3.0 * 1e3;
    text += fmt::format("{}triangle {} (points {} {} {}{}, at {:.2f} {:.2f} {:.2f} mm)", k ? ", " : "", which[k],
                        t[0], t[1], t[2],
                        leaflet ? fmt::format(", leaflet {}", std::lround(leaflet->GetComponent(t[0], 0))) : "",
                        c.x(), c.y(), c.z());
  }
  if (which.size() > limit) text += fmt::format(" and {} more", which.size() - limit);
  return text;
}

namespace {

// Step 1: the landmarks must lie on this artery's wall.
void check_landmarks_on_wall(const Lumen& lumen, const Landmarks& lm, const PlaceOptions& o,
                             const std::string& artery_file, const std::string& landmarks_file) {
  auto check_on_wall = [&](const Points& pts, const char* what) {
    for (size_t k = 0; k < pts.size(); ++k) {
      double d = 0;
      lumen.closest_wall_point(pts[k], &d);
      require_input(d <= o.max_landmark_distance,
                    fmt::format("landmarks '{}': {} {} lies {:.3g} mm from the wall of '{}' (at most {:.3g} mm "
                                "allowed): are they from this artery and in the right unit?",
                                landmarks_file, what, k, d * 1e3, artery_file, o.max_landmark_distance * 1e3));
    }
  };
  check_on_wall(lm.stent_vertices, "stent vertex");
  check_on_wall(lm.commissures, "commissure");
}

// Step 2: the valve axis, pointing away from the inlet (the valve sits downstream of the
// RVOT inlet): the lumen's, the stent circle's or the ring plane's normal. `ring_normal`
// gets the ring plane's normal turned the same way.
Vec3 valve_axis(const Lumen& lumen, const Landmarks& lm, const Circle3& stent, const PlaceOptions& o,
                const std::string& artery_file, int& sections, Vec3& ring_normal) {
  Vec3 downstream = lm.ring.point - lumen.inlet_centre();
  if (downstream.norm() < 1e-9) downstream = lumen.outlets_centre() - lumen.inlet_centre();
  ring_normal = lm.ring.normal.dot(downstream) < 0 ? Vec3(-lm.ring.normal) : lm.ring.normal;
  Vec3 stent_normal = stent.normal.dot(ring_normal) < 0 ? Vec3(-stent.normal) : stent.normal;
  Vec3 axis = o.axis_source == "ring" ? ring_normal : stent_normal;
  sections = 0;
  if (o.axis_source == "lumen") axis = lumen_axis(lumen, stent.centre, axis, stent.radius, o, artery_file, &sections);
  return axis;
}

// Step 3: the ring, the wall's cross-section in the stent plane (through the stent-vertex
// centre, normal to the axis), the ICP target. A plane that misses the wall is an error,
// and so is a ring point the ring plane's own section does not enclose.
Points wall_ring(const Lumen& lumen, const Landmarks& lm, const Circle3& stent, const Vec3& axis,
                 const Vec3& ring_normal, const PlaceOptions& o, const std::string& artery_file,
                 const std::string& landmarks_file) {
  cross_section_loop(lumen.wall(), {lm.ring.point, ring_normal},
                     artery_file + " (ring plane of " + landmarks_file + ")");
  return resample_loop(cross_section_loop(lumen.wall(), Plane{stent.centre, axis}, artery_file), o.ring_points);
}

// Steps 4-6: the template's stent onto the ring (initial alignment, ICP) and its
// commissures onto the landmarks' by a rotation about the registered axis.
Similarity register_template(const ValveTemplate& tpl, const Landmarks& lm, const Points& ring, const Vec3& axis,
                             const PlaceOptions& o, Placement& out) {
  const Vec3 ring_centre = loop_centroid(ring);
  // Initial alignment: template axis onto the patient axis, stent centre onto the ring
  // centre, commissures onto the landmarks' (so ICP starts near the right minimum).
  Similarity S;
  S.scale = out.scale;
  S.R = rotation_between(tpl.axis, axis);
  S.origin = tpl.stent_circle.centre;
  S.target = ring_centre;
  S = rotate_about_axis(S, axis, axial_angle(S, tpl, lm, ring_centre, axis, o.rotation_uses_stent, nullptr));
  // ICP of the (scaled, aligned) template stent ring onto the wall ring.
  Points source;
  for (const auto& p : tpl.stent_ring) source.push_back(S(p));
  out.icp = icp(source, ring, Rigid{}, o.icp);
  if (!out.icp.converged)
    log::warning("ICP stopped at its iteration limit ({}) with RMS {:.3g} mm", out.icp.iterations, out.icp.rms * 1e3);
  S.R = out.icp.motion.R * S.R;
  S.target = out.icp.motion(S.target);
  out.axis = (S.R * tpl.axis).normalized();
  out.centre = S.target;
  log::info("ICP turned the valve axis by {:.3f} degrees and moved the centre by {:.3f} mm",
            angle_between(axis, out.axis) / deg, (out.centre - ring_centre).norm() * 1e3);
  // Rotation about the registered axis matching the commissures (least squares).
  S = rotate_about_axis(S, out.axis, axial_angle(S, tpl, lm, out.centre, out.axis, o.rotation_uses_stent, nullptr));
  axial_angle(S, tpl, lm, out.centre, out.axis, false, &out.commissure_rms_deg);
  return S;
}

// The placed template's points and what the resizing needs of its surface.
struct ResizeInput {
  Points x0;  // S(template) [m]
  SurfaceGraph graph;
  std::vector<char> attachment;
  double stent_radius = 0;
};

// Step 7: the resizing displacement u. The attachment line moves onto the wall along rays
// from the axis; each other point by weight * (its own vector to the nearest wall point,
// or the displacement of its nearest attachment point), weight 1 on the attachment line,
// 0 beyond transition_width of geodesic distance; then Jacobi smoothing of that field.
Points resize_displacement(const ResizeInput& in, const Lumen& lumen, const PlaceOptions& o, Placement& out,
                           std::vector<double>& weight) {
  const Points& x0 = in.x0;
  std::vector<int> nearest_attachment;
  const std::vector<double> dist = graph_distance(in.graph, x0, in.attachment, &nearest_attachment);
  const double width = o.transition_width * in.stent_radius;
  Points on_wall(x0.size(), Vec3::Zero());  // the attachment points' displacement onto the wall
  for (size_t i = 0; i < x0.size(); ++i) {
    if (!in.attachment[i]) continue;
    bool by_ray = false;
    on_wall[i] =
        attachment_target(lumen, x0[i], out.centre, out.axis, o.attachment_inset, in.stent_radius, &by_ray) - x0[i];
    out.attachment_ray_misses += !by_ray;
  }
  weight.assign(x0.size(), 0.0);
  std::vector<char> pinned(x0.size());
  Points u(x0.size(), Vec3::Zero());
  for (size_t i = 0; i < x0.size(); ++i) {
    weight[i] = smoothstep01(1.0 - dist[i] / width);
    if (in.attachment[i]) {
      u[i] = on_wall[i];
    } else if (weight[i] > 0 && o.interior_target == "wall") {
      const Vec3 wall = lumen.closest_wall_point(x0[i]);
      u[i] = weight[i] * (wall - o.attachment_inset * lumen.outward_normal(wall) - x0[i]);
    } else if (weight[i] > 0 && nearest_attachment[i] >= 0) {
      u[i] = weight[i] * on_wall[size_t(nearest_attachment[i])];
    }
    // The attachment line stays on the wall and the central part stays as the template's.
    pinned[i] = in.attachment[i] || weight[i] == 0;
  }
  if (out.attachment_ray_misses > 0)
    log::warning("{} attachment point(s) met no wall along their ray from the axis: moved to the closest wall "
                 "point instead", out.attachment_ray_misses);
  return smooth_field(in.graph, u, pinned, o.smoothing_iterations, o.smoothing_relaxation);
}

// A triangle turned over makes the valve's normals inconsistent, which pulmo-fsi refuses:
// repair it locally, and refuse to write a valve that is still folded.
void repair_folds(vtkPolyData* valve, const std::vector<Triangle>& triangles, const ResizeInput& in,
                  const Lumen& lumen, const PlaceOptions& o, Points& x, Placement& out) {
  const std::vector<int> folded = folded_triangles(triangles, x);
  out.folded_before_repair = int(folded.size());
  if (folded.empty()) return;
  const std::string where = describe_triangles(valve, x, triangles, folded);
  if (o.unfold_rounds == 0)
    throw NumericalError(fmt::format("the resizing folded {} triangle(s) of the valve ({}) and "
                                     "resize/unfold_rounds = 0 forbids repairing them", folded.size(), where));
  const std::vector<int> left = unfold_triangles(triangles, in.graph, x, in.attachment, lumen, o.interior_margin,
                                                 o.unfold_rounds, &out.unfolded_points);
  if (!left.empty())
    throw NumericalError(fmt::format("the placed valve has {} folded triangle(s) ({}) that {} repair rounds "
                                     "(resize/unfold_rounds) could not unfold: its normals would be "
                                     "inconsistent; try a larger resize/transition_width or more "
                                     "resize/smoothing_iterations", left.size(),
                                     describe_triangles(valve, x, triangles, left), o.unfold_rounds));
  log::warning("the resizing folded {} triangle(s) ({}): unfolded by moving {} point(s) locally",
               folded.size(), where, out.unfolded_points);
}

// Step 8: the resize weight, downstream orientation, and the field data pulmo-valve-open
// reads back.
void write_placement_arrays(vtkPolyData* valve, const ValveTemplate& tpl, const Similarity& S,
                            const std::vector<double>& weight, const Points& x, Placement& out) {
  vtkNew<vtkDoubleArray> w;
  w->SetName(schema::resize_weight);
  w->SetNumberOfValues(vtkIdType(x.size()));
  for (size_t i = 0; i < x.size(); ++i) w->SetValue(vtkIdType(i), weight[i]);
  valve->GetPointData()->RemoveArray(schema::open_displacement);
  valve->GetPointData()->AddArray(w);
  out.flipped_leaflets = orient_downstream(valve, out.axis);
  out.folded_triangles = int(folded_triangles(triangles_of(valve), x).size());
  require_internal(out.folded_triangles == 0, "orienting the leaflets downstream folded triangles");
  vtkNew<vtkFieldData> fd;
  valve->SetFieldData(fd);
  set_length_unit(valve, "m");
  Points stent_placed, ring_placed;
  for (const auto& p : tpl.stent_vertices) stent_placed.push_back(S(p));
  for (const auto& p : tpl.stent_ring) ring_placed.push_back(S(p));
  set_points_field(fd, schema::stent_vertices, stent_placed);
  set_points_field(fd, schema::stent_ring, ring_placed);
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = S.matrix();
  set_vector_field(fd, field_transform, m.data(), 16);
  set_vector_field(fd, field_centre, out.centre.data(), 3);
  set_vector_field(fd, field_axis, out.axis.data(), 3);
  set_vector_field(fd, field_scale, &out.scale, 1);
}

// The placement checks' numbers: how far the attachment line is from the wall, how far
// inside the lumen the valve stays.
void measure_placement(const Lumen& lumen, const std::vector<char>& attachment, const Points& x, Placement& out) {
  for (size_t i = 0; i < x.size(); ++i) {
    if (attachment[i]) {
      double d = 0;
      lumen.closest_wall_point(x[i], &d);
      out.max_attachment_wall_distance = std::max(out.max_attachment_wall_distance, d);
    }
  }
  out.max_signed_distance = -1e30;
  for (const auto& p : x) out.max_signed_distance = std::max(out.max_signed_distance, lumen.signed_distance(p));
}

}  // namespace

Placement place_valve(const ValveTemplate& tpl, const Lumen& lumen, const Landmarks& lm,
                      const PlaceOptions& o, const std::string& artery_file, const std::string& landmarks_file) {
  Placement out;
  check_landmarks_on_wall(lumen, lm, o, artery_file, landmarks_file);
  // Scale: circle through the six stent vertices against the template's.
  const Circle3 stent = fit_circle(lm.stent_vertices);
  out.patient_stent_radius = stent.radius;
  out.template_stent_radius = tpl.stent_circle.radius;
  out.scale = stent.radius / tpl.stent_circle.radius;
  int sections = 0;
  Vec3 ring_normal;
  const Vec3 axis = valve_axis(lumen, lm, stent, o, artery_file, sections, ring_normal);
  const Points ring = wall_ring(lumen, lm, stent, axis, ring_normal, o, artery_file, landmarks_file);
  const Similarity S = register_template(tpl, lm, ring, axis, o, out);
  out.transform = S;
  for (const auto& c : tpl.commissures) out.commissures.push_back(S(c));

  vtkNew<vtkPolyData> valve;
  valve->DeepCopy(tpl.surface);
  ResizeInput in;
  for (const auto& p : points_of(valve)) in.x0.push_back(S(p));
  in.graph = build_graph(valve);
  in.stent_radius = stent.radius;
  vtkDataArray* att = valve->GetPointData()->GetArray(schema::attachment);
  in.attachment.resize(in.x0.size());
  for (size_t i = 0; i < in.x0.size(); ++i) in.attachment[i] = att->GetComponent(vtkIdType(i), 0) > 0.5;
  const std::vector<Triangle> triangles = triangles_of(valve);
  std::vector<double> weight;
  const Points u = resize_displacement(in, lumen, o, out, weight);
  Points x(in.x0.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = in.x0[i] + u[i];
  const int pushed = keep_inside(x, in.attachment, lumen, o.interior_margin);
  repair_folds(valve, triangles, in, lumen, o, x, out);
  set_points(valve, x);
  write_placement_arrays(valve, tpl, S, weight, x, out);
  measure_placement(lumen, in.attachment, x, out);
  out.valve = valve;
  log::info("axis from {} ({} lumen sections); ring: {} points, centre ({:.4g} {:.4g} {:.4g}) m",
            o.axis_source, sections, ring.size(), loop_centroid(ring).x(), loop_centroid(ring).y(),
            loop_centroid(ring).z());
  log::info("resizing: {} points pushed back inside; {} leaflet(s) flipped to point downstream", pushed,
            out.flipped_leaflets);
  return out;
}

nlohmann::json Placement::report() const {
  auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json j;
  j["centre_m"] = vec(centre);
  j["axis"] = vec(axis);
  j["scale"] = scale;
  j["patient_stent_radius_m"] = patient_stent_radius;
  j["template_stent_radius_m"] = template_stent_radius;
  j["icp"] = {{"rms_m", icp.rms}, {"iterations", icp.iterations}, {"converged", icp.converged}};
  j["commissure_rms_deg"] = commissure_rms_deg;
  j["max_attachment_wall_distance_m"] = max_attachment_wall_distance;
  j["max_signed_distance_m"] = max_signed_distance;
  j["flipped_leaflets"] = flipped_leaflets;
  j["attachment_ray_misses"] = attachment_ray_misses;
  j["folded_before_repair"] = folded_before_repair;
  j["unfolded_points"] = unfolded_points;
  j["folded_triangles"] = folded_triangles;
  return j;
}

}  // namespace pulmo::valve
