#include "preprocess/valve-place/valve_template.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <fmt/format.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/valve-place/surface_tools.hpp"

namespace pulmo::valve {

namespace {

Points field_points(vtkPolyData* s, const char* name, const std::string& file, double factor) {
  vtkDataArray* a = s->GetFieldData() ? s->GetFieldData()->GetArray(name) : nullptr;
  if (!a) return {};
  const vtkIdType values = a->GetNumberOfTuples() * a->GetNumberOfComponents();
  require_input(values % 3 == 0 && values >= 9,
                fmt::format("template '{}': field data '{}' must hold n x 3 coordinates (has {} values)",
                            file, name, values));
  Points p;
  for (vtkIdType k = 0; k < values; k += 3) {
    Vec3 x;
    for (int c = 0; c < 3; ++c) {
      const vtkIdType v = k + c;
      x[c] = a->GetComponent(v / a->GetNumberOfComponents(), int(v % a->GetNumberOfComponents()));
    }
    require_input(x.allFinite(), fmt::format("template '{}': field data '{}' holds a NaN", file, name));
    p.push_back(factor * x);
  }
  return p;
}

std::vector<int> int_array(vtkPolyData* s, const char* name) {
  vtkDataArray* a = s->GetPointData()->GetArray(name);
  std::vector<int> v(size_t(s->GetNumberOfPoints()), 0);
  if (a)
    for (vtkIdType i = 0; i < s->GetNumberOfPoints(); ++i) v[size_t(i)] = int(std::lround(a->GetComponent(i, 0)));
  return v;
}

void require_point_array(vtkPolyData* s, const char* name, int comps, const std::string& file,
                         const std::string& why) {
  vtkDataArray* a = s->GetPointData()->GetArray(name);
  require_input(a != nullptr, fmt::format("template '{}' has no point array '{}' ({})", file, name, why));
  require_input(a->GetNumberOfComponents() == comps,
                fmt::format("template '{}': point array '{}' has {} components, expected {}", file,
                            name, a->GetNumberOfComponents(), comps));
}

void set_int_array(vtkPolyData* s, const char* name, const std::vector<int>& v) {
  vtkNew<vtkIntArray> a;
  a->SetName(name);
  a->SetNumberOfValues(vtkIdType(v.size()));
  for (size_t i = 0; i < v.size(); ++i) a->SetValue(vtkIdType(i), v[i]);
  s->GetPointData()->AddArray(a);
}

}  // namespace

void derive_template_frame(ValveTemplate& t) {
  vtkPolyData* s = t.surface;
  const Points x = points_of(s);
  const std::vector<int> leaflet = int_array(s, schema::leaflet_id);
  const std::vector<int> attach = int_array(s, schema::attachment);
  std::set<int> ids(leaflet.begin(), leaflet.end());
  t.leaflets = int(ids.size());
  require_input(t.leaflets == 3, fmt::format("template '{}' has {} leaflets (LeafletId); the placement "
                                             "needs a trileaflet valve", t.file, t.leaflets));
  std::vector<Points> att(3);
  Points all_att;
  for (size_t i = 0; i < x.size(); ++i)
    if (attach[i] && leaflet[i] >= 0 && leaflet[i] < 3) {
      att[size_t(leaflet[i])].push_back(x[i]);
      all_att.push_back(x[i]);
    }
  for (int l = 0; l < 3; ++l)
    require_input(att[size_t(l)].size() >= 3,
                  fmt::format("template '{}': leaflet {} has fewer than 3 Attachment points", t.file, l));
  // The commissure of two leaflets: where their attachment lines come closest.
  t.commissures.clear();
  const int pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};
  for (const auto& pr : pairs) {
    double best = std::numeric_limits<double>::infinity();
    Vec3 mid = Vec3::Zero();
    for (const auto& p : att[size_t(pr[0])])
      for (const auto& q : att[size_t(pr[1])]) {
        const double d = (p - q).squaredNorm();
        if (d < best) {
          best = d;
          mid = 0.5 * (p + q);
        }
      }
    t.commissures.push_back(mid);
  }
  Vec3 axis = t.stent_vertices.size() >= 3 ? t.stent_circle.normal : fit_plane(all_att).normal;
  // Downstream: the commissures stand above the mean of the attachment line (the cusp
  // nadirs lie upstream), whatever the orientation of the file's triangles.
  const double h_comm = (centroid(t.commissures) - centroid(all_att)).dot(axis);
  if (h_comm < 0) axis = -axis;
  t.axis = axis.normalized();
  t.stent_circle.normal = t.axis;
}

ValveTemplate read_template(const std::string& path, const std::string& cli_unit, bool need_open) {
  ValveTemplate t;
  t.file = path;
  t.surface = read_surface(path);
  t.unit = resolve_length_unit(cli_unit, t.surface, path);
  const double factor = metres_per(t.unit, path);
  require_point_array(t.surface, schema::leaflet_id, 1, path, "which leaflet each point is on");
  require_point_array(t.surface, schema::attachment, 1, path, "1 on the attachment line");
  require_point_array(t.surface, schema::free_edge, 1, path, "1 on the free edge");
  t.has_open_displacement = t.surface->GetPointData()->GetArray(schema::open_displacement) != nullptr;
  if (need_open)
    require_point_array(t.surface, schema::open_displacement, 3, path,
                        "the closed-to-open displacement the open valve is built from");
  t.stent_vertices = field_points(t.surface, schema::stent_vertices, path, factor);
  require_input(t.stent_vertices.size() == 6,
                fmt::format("template '{}' needs field data '{}' with 6 x 3 coordinates (has {} points)",
                            path, schema::stent_vertices, t.stent_vertices.size()));
  t.stent_ring = field_points(t.surface, schema::stent_ring, path, factor);
  if (t.stent_ring.empty()) t.stent_ring = t.stent_vertices;
  scale_to_metres(t.surface, factor, {schema::open_displacement});
  t.stent_circle = fit_circle(t.stent_vertices);
  derive_template_frame(t);
  return t;
}

ValveTemplate template_from_surfaces(const std::string& closed_path, const std::string& open_path,
                                     const std::string& cli_unit, const UserValveOptions& options) {
  ValveTemplate t;
  t.file = closed_path;
  t.surface = read_surface(closed_path);
  auto open = read_surface(open_path);
  t.unit = resolve_length_unit(cli_unit, t.surface, closed_path);
  const std::string open_unit = resolve_length_unit(cli_unit, open, open_path);
  const double factor = metres_per(t.unit, closed_path);
  const double open_factor = metres_per(open_unit, open_path);
  // Same connectivity: same counts and the same point ids cell by cell.
  const auto mismatch = [&](const std::string& what) {
    return InputError(fmt::format("user valve: closed '{}' and open '{}' differ in connectivity ({}); "
                                  "export both configurations from the same mesh", closed_path,
                                  open_path, what));
  };
  if (t.surface->GetNumberOfPoints() != open->GetNumberOfPoints())
    throw mismatch(fmt::format("{} points against {}", t.surface->GetNumberOfPoints(),
                               open->GetNumberOfPoints()));
  if (t.surface->GetNumberOfCells() != open->GetNumberOfCells())
    throw mismatch(fmt::format("{} cells against {}", t.surface->GetNumberOfCells(), open->GetNumberOfCells()));
  vtkNew<vtkIdList> a, b;
  for (vtkIdType c = 0; c < t.surface->GetNumberOfCells(); ++c) {
    t.surface->GetCellPoints(c, a);
    open->GetCellPoints(c, b);
    bool same = a->GetNumberOfIds() == b->GetNumberOfIds();
    for (vtkIdType k = 0; same && k < a->GetNumberOfIds(); ++k) same = a->GetId(k) == b->GetId(k);
    if (!same) throw mismatch(fmt::format("cell {} has other points", c));
  }
  t.stent_vertices = field_points(t.surface, schema::stent_vertices, closed_path, factor);
  scale_to_metres(t.surface, factor);
  scale_to_metres(open, open_factor);
  const Points xc = points_of(t.surface), xo = points_of(open);

  // LeafletId from connectivity.
  const SurfaceGraph graph = build_graph(t.surface);
  int count = 0;
  const std::vector<int> leaflet = connected_components(graph, &count);
  require_input(count == 3, fmt::format("user valve '{}' has {} connected surfaces; a trileaflet valve "
                                        "has 3 (one per leaflet)", closed_path, count));
  set_int_array(t.surface, schema::leaflet_id, leaflet);

  // Attachment and FreeEdge from the boundary edges: an edge that runs around the valve
  // axis near the ring radius is on the attachment line; one that runs towards the axis
  // (or lies well inside the ring) is on the free edge. Commissures touch both.
  const std::vector<char> boundary = boundary_points(t.surface);
  Points bpts;
  for (size_t i = 0; i < xc.size(); ++i)
    if (boundary[i]) bpts.push_back(xc[i]);
  require_input(bpts.size() >= 6, fmt::format("user valve '{}' has no open boundary (leaflets must be open "
                                              "surfaces)", closed_path));
  const Plane plane = fit_plane(bpts);
  auto radial_dir = [&](const Vec3& p) {
    const Vec3 d = p - plane.point;
    return Vec3(d - d.dot(plane.normal) * plane.normal);
  };
  double rmax = 0;
  for (const auto& p : bpts) rmax = std::max(rmax, radial_dir(p).norm());
  std::vector<int> attach(xc.size(), 0), free_edge(xc.size(), 0);
  for (const auto& [ea, eb] : boundary_edges(t.surface)) {
    const Vec3 mid = 0.5 * (xc[size_t(ea)] + xc[size_t(eb)]);
    const Vec3 er = radial_dir(mid);
    const Vec3 tangent = (xc[size_t(eb)] - xc[size_t(ea)]).normalized();
    const bool runs_around = er.norm() > 0 && std::abs(tangent.dot(er.normalized())) < 0.5;
    const bool near_ring = er.norm() >= options.attachment_radius_fraction * rmax;
    auto& flag = runs_around && near_ring ? attach : free_edge;
    flag[size_t(ea)] = flag[size_t(eb)] = 1;
  }
  int n_att = 0, n_free = 0;
  for (size_t i = 0; i < xc.size(); ++i) {
    n_att += attach[i];
    n_free += free_edge[i];
  }
  set_int_array(t.surface, schema::attachment, attach);
  set_int_array(t.surface, schema::free_edge, free_edge);

  vtkNew<vtkDoubleArray> g;
  g->SetName(schema::open_displacement);
  g->SetNumberOfComponents(3);
  g->SetNumberOfTuples(vtkIdType(xc.size()));
  double gmax = 0;
  for (size_t i = 0; i < xc.size(); ++i) {
    const Vec3 d = xo[i] - xc[i];
    gmax = std::max(gmax, d.norm());
    g->SetTuple(vtkIdType(i), d.data());
  }
  t.surface->GetPointData()->AddArray(g);
  t.has_open_displacement = true;

  // Without a stent in the file: the circle through the commissures, in their plane.
  if (t.stent_vertices.size() == 6) {
    t.stent_circle = fit_circle(t.stent_vertices);
    derive_template_frame(t);
  } else {
    derive_template_frame(t);
    const Vec3 c_comm = centroid(t.commissures);
    const Vec3 centre = plane.point + (c_comm - plane.point).dot(t.axis) * t.axis;
    Vec3 e1, e2;
    plane_basis(t.axis, e1, e2);
    const Vec3 d0 = t.commissures[0] - centre;
    const double phi0 = std::atan2(d0.dot(e2), d0.dot(e1));
    double radius = 0;
    for (const auto& c : t.commissures) radius += (c - centre).norm() / 3.0;
    t.stent_vertices.clear();
    for (int k = 0; k < 6; ++k) {
      const double phi = phi0 + k * M_PI / 3.0;
      t.stent_vertices.push_back(centre + radius * (std::cos(phi) * e1 + std::sin(phi) * e2));
    }
    t.stent_circle = fit_circle(t.stent_vertices);
    t.stent_circle.normal = t.axis;
  }
  t.stent_ring = t.stent_vertices;
  log::info("user valve: {} leaflets from connectivity, {} Attachment and {} FreeEdge points (circumferential boundary "
            "radius >= {} of {:.4g} m), OpenDisplacement = open - closed (largest {:.4g} m)",
            count, n_att, n_free, options.attachment_radius_fraction, rmax, gmax);
  return t;
}

}  // namespace pulmo::valve
