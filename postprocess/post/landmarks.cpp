#include "postprocess/post/landmarks.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <vtkAppendPolyData.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSphereSource.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/params.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "postprocess/post/boundary.hpp"
#include "postprocess/post/run_folder.hpp"

namespace pulmo::post {

Vec3 point_parameter(const Parameters& p, const std::string& key) {
  const auto v = p.get_point(key);
  return {v[0], v[1], v[2]};
}

std::string format_point(const Vec3& x) { return fmt::format("({:.5g}, {:.5g}, {:.5g})", x[0], x[1], x[2]); }

namespace {

Vec3 normalised(Vec3 v, const std::string& what) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  require_input(l > 0, what + " is the zero vector");
  for (int d = 0; d < 3; ++d) v[d] /= l;
  return v;
}

Vec3 along(const Vec3& c, const Vec3& n, double s) { return {c[0] + s * n[0], c[1] + s * n[1], c[2] + s * n[2]}; }

// The inlet's frame: area-weighted centre and normal of its quads, the axis pointing into
// the domain, the centre moved one equivalent radius inside.
bool inlet_frame(const RunFolder& run, const BoundaryFaces& faces, ValveFrame& f) {
  const auto& P = run.points();
  auto at = [&](long long i) { return Vec3(P[3 * i], P[3 * i + 1], P[3 * i + 2]); };
  Vec3 c = Vec3::Zero(), n = Vec3::Zero();
  double area = 0;
  for (size_t q = 0; q < faces.quads.size(); ++q) {
    if (faces.tags[q] != 2) continue;
    const auto& v = faces.quads[q];
    const Vec3 an = 0.5 * (at(v[2]) - at(v[0])).cross(at(v[3]) - at(v[1]));  // outward
    const double a = an.norm();
    c += a * 0.25 * (at(v[0]) + at(v[1]) + at(v[2]) + at(v[3]));
    n += an;
    area += a;
  }
  if (area <= 0 || n.norm() <= 0) return false;
  f.normal = -n.normalized();
  f.radius = std::sqrt(area / M_PI);
  f.centre = c / area + f.radius * f.normal;
  return true;
}

// The valve frame: from the first processed step's valve surface, each part overridden by
// valve/centre, valve/normal, valve/radius; with neither, the inlet's.
void place_valve_frame(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                       const BoundaryFaces& faces, Landmarks& L) {
  std::string valve_file;
  for (size_t s : steps)
    if (!(valve_file = run.valve_file(s)).empty()) break;
  if (!valve_file.empty()) {
    auto valve = read_surface(valve_file);
    L.valve = valve_frame(valve, valve_file);
    L.valve_source = valve_file;
  }
  const bool given = !p.get_real_list("valve/centre").empty();
  if (given) {
    L.valve.centre = point_parameter(p, "valve/centre");
    L.valve_source = "parameters";
  }
  if (!p.get_real_list("valve/normal").empty())
    L.valve.normal = normalised(point_parameter(p, "valve/normal"), "valve/normal");
  if (p.get_real("valve/radius") > 0) L.valve.radius = p.get_real("valve/radius");
  L.has_valve = !valve_file.empty() || given;
  if (L.has_valve) {
    require_input(!p.get_real_list("valve/normal").empty() || !valve_file.empty(),
                  "valve/centre is given without a valve surface: give valve/normal and valve/radius too");
    require_input(L.valve.radius > 0, "the valve radius is zero: give valve/radius");
    return;
  }
  if (inlet_frame(run, faces, L.valve)) {
    L.valve_source = "no valve in the run: the inlet's frame";
    log::info("run folder '{}' holds no valve-NNNNNN.vtp: no control volumes or valve band; the slice and the images "
              "use the inlet's frame",
              run.folder());
  } else {
    L.valve = ValveFrame{Vec3::Zero(), Vec3::UnitZ(), 0};
    L.valve_source = "no valve and no inlet";
    log::warning("run folder '{}' holds no valve and its mesh no inlet (CellEntityIds 2): no slice either",
                 run.folder());
  }
}

// The two control volumes a valve radius either side of the valve, and the velocity slice
// half a radius upstream of it (thesis 4.3).
void place_control_volumes(const Parameters& p, Landmarks& L) {
  const double R = L.valve.radius;
  const double offset = p.get_real("control_volumes/offset") > 0 ? p.get_real("control_volumes/offset") : R;
  const double radius = p.get_real("control_volumes/radius") > 0 ? p.get_real("control_volumes/radius") : 0.4 * R;
  L.upstream = {p.get_real_list("control_volumes/upstream_centre").empty()
                    ? along(L.valve.centre, L.valve.normal, -offset)
                    : point_parameter(p, "control_volumes/upstream_centre"),
                radius};
  L.downstream = {p.get_real_list("control_volumes/downstream_centre").empty()
                      ? along(L.valve.centre, L.valve.normal, offset)
                      : point_parameter(p, "control_volumes/downstream_centre"),
                  radius};
  const double slice_offset = p.get_real("slice/offset") > 0 ? p.get_real("slice/offset") : 0.5 * R;
  L.slice_origin = along(L.valve.centre, L.valve.normal, -slice_offset);
  L.slice_radius = p.get_real("slice/radius") > 0 ? p.get_real("slice/radius") : 1.5 * R;
}

// The bifurcation sphere: given, or at the Fermat-Steiner point of the inlet and the two
// largest outlets with half its distance to the boundary as radius; none for a mesh with
// fewer than two outlets.
void place_bifurcation(const Parameters& p, const RunFolder& run, const BoundaryFaces& faces,
                       const BoundaryIntegrator& integrator, Landmarks& L) {
  if (!p.get_real_list("bifurcation/centre").empty()) {
    L.bifurcation.centre = point_parameter(p, "bifurcation/centre");
    L.bifurcation_source = "parameters";
    L.bifurcation.radius = p.get_real("bifurcation/radius");
    require_input(L.bifurcation.radius > 0, "bifurcation/centre is given: give bifurcation/radius too");
    L.has_bifurcation = true;
    return;
  }
  std::vector<long long> inlet;
  std::vector<std::pair<double, std::vector<long long>>> outlets;
  for (int t : faces.tag_set()) {
    std::vector<long long> nodes;
    for (size_t f = 0; f < faces.quads.size(); ++f)
      if (faces.tags[f] == t) nodes.insert(nodes.end(), faces.quads[f].begin(), faces.quads[f].end());
    if (t == 2) inlet = nodes;
    if (t >= 3) outlets.push_back({integrator.area(t), nodes});
  }
  if (inlet.empty() || outlets.size() < 2) {
    L.bifurcation_source = inlet.empty() ? "none: the mesh has no inlet (CellEntityIds 2)"
                                         : "none: the mesh has fewer than two outlets";
    log::info("no bifurcation sphere ({})", L.bifurcation_source.substr(6));
    return;
  }
  std::sort(outlets.begin(), outlets.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::vector<long long>> ends;
  for (auto& o : outlets) ends.push_back(o.second);
  const auto b = find_bifurcation(run.points(), run.hexes(), inlet, ends, integrator.nodes());
  L.bifurcation.centre = b.centre;
  L.bifurcation.radius = p.get_real("bifurcation/radius") > 0 ? p.get_real("bifurcation/radius") : 0.5 * b.wall_distance;
  L.bifurcation_source = "automatic (Fermat-Steiner point of inlet and two largest outlets)";
  L.has_bifurcation = true;
}

}  // namespace

Landmarks place_landmarks(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                          const BoundaryFaces& faces, const BoundaryIntegrator& integrator) {
  Landmarks L;
  place_valve_frame(p, run, steps, faces, L);
  place_control_volumes(p, L);
  place_bifurcation(p, run, faces, integrator, L);
  return L;
}

void log_landmarks(const Landmarks& L) {
  log::info("{} centre {} m, axis {}, radius {:.4g} m (from {})", L.has_valve ? "valve" : "frame",
            format_point(L.valve.centre), format_point(L.valve.normal), L.valve.radius, L.valve_source);
}

vtkSmartPointer<vtkPolyData> landmark_spheres(const std::vector<std::pair<int, Sphere>>& spheres) {
  auto append = vtkSmartPointer<vtkAppendPolyData>::New();
  for (const auto& [id, s] : spheres) {
    auto src = vtkSmartPointer<vtkSphereSource>::New();
    src->SetCenter(s.centre[0], s.centre[1], s.centre[2]);
    src->SetRadius(s.radius);
    src->SetThetaResolution(24);
    src->SetPhiResolution(16);
    src->Update();
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->ShallowCopy(src->GetOutput());
    poly->GetPointData()->Initialize();
    std::vector<double> tag(poly->GetNumberOfPoints(), id);
    poly->GetPointData()->AddArray(point_array("LandmarkId", 1, tag));
    append->AddInputData(poly);
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  if (!spheres.empty()) {
    append->Update();
    out->ShallowCopy(append->GetOutput());
  }
  set_length_unit(out, "m");
  return out;
}

}  // namespace pulmo::post
