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

// The valve frame: from the first processed step's valve surface, each part overridden by
// valve/centre, valve/normal, valve/radius.
void place_valve_frame(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps, Landmarks& L) {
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
  require_input(!valve_file.empty() || (given && !p.get_real_list("valve/normal").empty() && L.valve.radius > 0),
                fmt::format("run folder '{}' holds no valve-NNNNNN.vtp for the processed steps: give valve/centre, "
                            "valve/normal and valve/radius",
                            run.folder()));
  require_input(L.valve.radius > 0, "the valve radius is zero: give valve/radius");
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
// largest outlets with half its distance to the boundary as radius.
void place_bifurcation(const Parameters& p, const RunFolder& run, const BoundaryFaces& faces,
                       const BoundaryIntegrator& integrator, Landmarks& L) {
  if (!p.get_real_list("bifurcation/centre").empty()) {
    L.bifurcation.centre = point_parameter(p, "bifurcation/centre");
    L.bifurcation_source = "parameters";
    L.bifurcation.radius = p.get_real("bifurcation/radius");
    require_input(L.bifurcation.radius > 0, "bifurcation/centre is given: give bifurcation/radius too");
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
  require_input(!inlet.empty(), "the mesh has no inlet (CellEntityIds 2): give bifurcation/centre");
  std::sort(outlets.begin(), outlets.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::vector<long long>> ends;
  for (auto& o : outlets) ends.push_back(o.second);
  const auto b = find_bifurcation(run.points(), run.hexes(), inlet, ends, integrator.nodes());
  L.bifurcation.centre = b.centre;
  L.bifurcation.radius = p.get_real("bifurcation/radius") > 0 ? p.get_real("bifurcation/radius") : 0.5 * b.wall_distance;
  L.bifurcation_source = "automatic (Fermat-Steiner point of inlet and two largest outlets)";
}

}  // namespace

Landmarks place_landmarks(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                          const BoundaryFaces& faces, const BoundaryIntegrator& integrator) {
  Landmarks L;
  place_valve_frame(p, run, steps, L);
  place_control_volumes(p, L);
  place_bifurcation(p, run, faces, integrator, L);
  return L;
}

void log_landmarks(const Landmarks& L) {
  log::info("valve centre {} m, axis {}, radius {:.4g} m (from {})", format_point(L.valve.centre),
            format_point(L.valve.normal), L.valve.radius, L.valve_source);
  log::info("control volumes: upstream {} m, downstream {} m, radius {:.4g} m", format_point(L.upstream.centre),
            format_point(L.downstream.centre), L.upstream.radius);
  log::info("bifurcation sphere {} m, radius {:.4g} m ({})", format_point(L.bifurcation.centre), L.bifurcation.radius,
            L.bifurcation_source);
}

vtkSmartPointer<vtkPolyData> landmark_spheres(const Landmarks& L) {
  auto append = vtkSmartPointer<vtkAppendPolyData>::New();
  int id = 0;
  for (const Sphere* s : {&L.upstream, &L.downstream, &L.bifurcation}) {
    auto src = vtkSmartPointer<vtkSphereSource>::New();
    src->SetCenter(s->centre[0], s->centre[1], s->centre[2]);
    src->SetRadius(s->radius);
    src->SetThetaResolution(24);
    src->SetPhiResolution(16);
    src->Update();
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->ShallowCopy(src->GetOutput());
    poly->GetPointData()->Initialize();
    std::vector<double> tag(poly->GetNumberOfPoints(), id++);
    poly->GetPointData()->AddArray(point_array("LandmarkId", 1, tag));
    append->AddInputData(poly);
  }
  append->Update();
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->ShallowCopy(append->GetOutput());
  set_length_unit(out, "m");
  return out;
}

}  // namespace pulmo::post
