// Reading, checking and writing the valve surface (pipeline/README.md, valve surface).
#include <array>
#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/valve/surface_curvature.hpp"
#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::valve_geometry {
namespace {

// A valve in metres spans a few centimetres; outside these bounds the file is almost
// certainly in another unit (a 25 mm valve read as metres spans 25 "m").
constexpr double min_plausible_span = 1e-3;  // m
constexpr double max_plausible_span = 0.5;   // m

vtkDataArray* require_array(vtkPolyData* data, const std::string& source, const char* name,
                            int components) {
  vtkDataArray* a = data->GetPointData()->GetArray(name);
  if (!a)
    throw InputError(fmt::format("valve '{}' has no point array '{}' (pipeline/README.md, valve surface)",
                                 source, name));
  if (a->GetNumberOfComponents() != components)
    throw InputError(fmt::format("valve '{}': point array '{}' has {} components, expected {}",
                                 source, name, a->GetNumberOfComponents(), components));
  return a;
}

std::vector<Eigen::Vector3d> vectors_of(vtkDataArray* a, const std::string& source, const char* name) {
  std::vector<Eigen::Vector3d> out(a->GetNumberOfTuples());
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) {
    double v[3];
    a->GetTuple(i, v);
    out[i] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (!out[i].allFinite())
      throw InputError(fmt::format("valve '{}': point array '{}' is not finite at point {}", source,
                                   name, i));
  }
  return out;
}

template <class T>
std::vector<T> scalars_of(vtkDataArray* a, const std::string& source, const char* name) {
  std::vector<T> out(a->GetNumberOfTuples());
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) {
    const double v = a->GetTuple1(i);
    if (!std::isfinite(v))
      throw InputError(fmt::format("valve '{}': point array '{}' is not finite at point {}", source,
                                   name, i));
    out[i] = static_cast<T>(v);
  }
  return out;
}

double span_of(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d lo = points.front(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

// Re-winds each triangle whose winding normal disagrees with the mean of its vertices'
// Normals, then checks that neighbouring triangles now agree (each interior edge is run
// through in opposite directions), which fails only if the Normals themselves flip.
void orient_by_normals(ValveSurface& s) {
  int flipped = 0;
  for (auto& t : s.triangles) {
    const Eigen::Vector3d& a = s.closed_points[t[0]];
    const Eigen::Vector3d winding = (s.closed_points[t[1]] - a).cross(s.closed_points[t[2]] - a);
    const Eigen::Vector3d given = s.closed_normals[t[0]] + s.closed_normals[t[1]] + s.closed_normals[t[2]];
    if (winding.dot(given) < 0) {
      std::swap(t[1], t[2]);
      ++flipped;
    }
  }
  if (flipped > 0)
    log::verbose("valve '{}': {} of {} triangles re-wound to agree with Normals", s.source, flipped,
                 s.triangles.size());
  // Per undirected edge: how often it is run through from its lower to its higher vertex
  // and back. Only edges shared by exactly two triangles can be judged.
  std::map<std::pair<int, int>, std::array<int, 2>> runs;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++runs[std::minmax(a, b)][a < b ? 0 : 1];
    }
  int clashes = 0;
  for (const auto& [edge, r] : runs)
    if (r[0] + r[1] == 2 && r[0] != 1) ++clashes;
  if (clashes > 0)
    throw InputError(fmt::format(
        "valve '{}': the point Normals are not consistently oriented ({} edges where neighbouring "
        "triangles face opposite ways); they must all point downstream",
        s.source, clashes));
}

}  // namespace

void check_valve_surface(const ValveSurface& s, bool need_opening_field) {
  const std::string& f = s.source;
  const size_t n = s.closed_points.size();
  if (n == 0 || s.triangles.empty())
    throw InputError(fmt::format("valve '{}' has no triangles", f));
  for (const auto& p : s.closed_points)
    if (!p.allFinite()) throw InputError(fmt::format("valve '{}' has non-finite point coordinates", f));
  auto sized = [&](size_t size, const char* what, bool required) {
    if ((required || size != 0) && size != n)
      throw InputError(fmt::format("valve '{}': {} has {} values for {} points", f, what, size, n));
  };
  sized(s.opening_field.size(), "OpenDisplacement", need_opening_field);
  sized(s.leaflet_id.size(), "LeafletId", false);
  sized(s.free_edge.size(), "FreeEdge", false);
  sized(s.attachment.size(), "Attachment", false);
  sized(s.closed_normals.size(), "Normals", false);
  for (const auto& g : s.opening_field)
    if (!g.allFinite()) throw InputError(fmt::format("valve '{}': OpenDisplacement is not finite", f));
  if (need_opening_field) {
    double largest = 0;
    for (const auto& g : s.opening_field) largest = std::max(largest, g.norm());
    if (largest == 0)
      throw InputError(fmt::format(
          "valve '{}': OpenDisplacement is zero everywhere, so the valve cannot open", f));
  }
  const double span = span_of(s.closed_points);
  int degenerate = 0, first_degenerate = -1;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& tri = s.triangles[t];
    for (int v : tri)
      if (v < 0 || static_cast<size_t>(v) >= n)
        throw InputError(fmt::format("valve '{}': triangle {} refers to point {}, which does not exist", f, t, v));
    const Eigen::Vector3d& a = s.closed_points[tri[0]];
    const double twice_area = (s.closed_points[tri[1]] - a).cross(s.closed_points[tri[2]] - a).norm();
    if (!(twice_area > 1e-14 * span * span)) {
      if (degenerate++ == 0) first_degenerate = static_cast<int>(t);
    }
  }
  if (degenerate > 0)
    throw InputError(fmt::format("valve '{}' has {} degenerate (zero-area) triangles, the first is "
                                 "triangle {}: clean the surface first",
                                 f, degenerate, first_degenerate));
}

ValveSurface valve_surface_from_polydata(vtkPolyData* data, const std::string& source,
                                         bool need_opening_field, ValveArrays arrays) {
  ValveSurface s;
  s.source = source;
  if (!data || data->GetNumberOfPoints() == 0 || data->GetNumberOfPolys() == 0)
    throw InputError(fmt::format("valve '{}' has no triangles", source));
  if (data->GetNumberOfStrips() > 0)
    throw InputError(fmt::format("valve '{}' holds triangle strips; only triangles are accepted", source));
  if (const auto unit = length_unit_of(data)) {
    if (*unit != "m")
      throw InputError(fmt::format("valve '{}' is in '{}' (field data LengthUnit); pulmo-fsi reads "
                                   "valves in metres, as pulmo's valve stages write them",
                                   source, *unit));
    log::verbose("valve '{}': length unit m (field data LengthUnit)", source);
  } else {
    log::info("valve '{}' has no LengthUnit field data: assuming metres", source);
  }
  if (arrays == ValveArrays::schema) schema::check_valve_surface(data, source, need_opening_field);

  const vtkIdType n = data->GetNumberOfPoints();
  s.closed_points.resize(n);
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    data->GetPoint(i, p);
    s.closed_points[i] = Eigen::Vector3d(p[0], p[1], p[2]);
    if (!s.closed_points[i].allFinite())
      throw InputError(fmt::format("valve '{}': point {} has non-finite coordinates", source, i));
  }
  vtkCellArray* polys = data->GetPolys();
  s.triangles.reserve(polys->GetNumberOfCells());
  for (vtkIdType cell = 0; cell < polys->GetNumberOfCells(); ++cell) {
    vtkIdType count = 0;
    const vtkIdType* ids = nullptr;
    polys->GetCellAtId(cell, count, ids);
    if (count != 3)
      throw InputError(fmt::format("valve '{}': polygon {} has {} vertices; only triangles are "
                                   "accepted (triangulate it first)",
                                   source, cell, count));
    s.triangles.push_back({static_cast<int>(ids[0]), static_cast<int>(ids[1]), static_cast<int>(ids[2])});
  }

  // The shape alone needs none of these three: the free-edge rule of the signed distance
  // follows the surface's own boundary edges, and a missing LeafletId puts every triangle
  // in one search tree.
  const auto optional_array = [&](const char* name) -> vtkDataArray* {
    if (arrays == ValveArrays::schema) return require_array(data, source, name, 1);
    vtkDataArray* a = data->GetPointData()->GetArray(name);
    return a && a->GetNumberOfComponents() == 1 ? a : nullptr;
  };
  if (vtkDataArray* a = optional_array(schema::leaflet_id)) s.leaflet_id = scalars_of<int>(a, source, schema::leaflet_id);
  if (vtkDataArray* a = optional_array(schema::attachment)) s.attachment = scalars_of<char>(a, source, schema::attachment);
  if (vtkDataArray* a = optional_array(schema::free_edge)) s.free_edge = scalars_of<char>(a, source, schema::free_edge);
  for (auto* flags : {&s.attachment, &s.free_edge})
    for (char& v : *flags) v = v != 0 ? 1 : 0;
  // A step's valve-NNNNNN.vtp keeps the triangles' winding of the solver's own surface
  // (re-wound once, when valve.vtp was read); an open valve whose shape folds has Normals that
  // disagree with it, so the shape alone is taken as written.
  if (arrays == ValveArrays::schema) {
    s.closed_normals = vectors_of(require_array(data, source, schema::normals, 3), source, schema::normals);
    for (vtkIdType i = 0; i < n; ++i) {
      const double len = s.closed_normals[i].norm();
      if (!(len > 0))
        throw InputError(fmt::format("valve '{}': point Normals are zero at point {}", source, i));
      s.closed_normals[i] /= len;
    }
  }
  if (vtkDataArray* g = data->GetPointData()->GetArray(schema::open_displacement)) {
    if (g->GetNumberOfComponents() != 3)
      throw InputError(fmt::format("valve '{}': point array '{}' has {} components, expected 3",
                                   source, schema::open_displacement, g->GetNumberOfComponents()));
    s.opening_field = vectors_of(g, source, schema::open_displacement);
  } else {
    s.opening_field.assign(n, Eigen::Vector3d::Zero());
  }

  check_valve_surface(s, need_opening_field);
  const double span = span_of(s.closed_points);
  if (span < min_plausible_span || span > max_plausible_span)
    throw InputError(fmt::format("valve '{}' spans {:.4g} m, implausible for a valve in metres (a "
                                 "file in mm or cm must be converted first)",
                                 source, span));
  if (arrays == ValveArrays::schema) orient_by_normals(s);
  return s;
}

ValveSurface read_valve_surface(const std::string& path, bool need_opening_field) {
  silence_vtk_output();
  vtkSmartPointer<vtkPolyData> data = read_surface(path);
  return valve_surface_from_polydata(data, path, need_opening_field);
}

vtkSmartPointer<vtkPolyData> valve_polydata(const ValveSurface& s, double c) {
  const size_t n = s.closed_points.size();
  const bool has_g = s.opening_field.size() == n;
  std::vector<Eigen::Vector3d> current(n);
  for (size_t i = 0; i < n; ++i)
    current[i] = has_g ? Eigen::Vector3d(s.closed_points[i] + c * s.opening_field[i]) : s.closed_points[i];
  std::vector<Eigen::Vector3d> normals, face_normals;
  std::vector<double> areas;
  angle_weighted_normals(current, s.triangles, normals, face_normals, areas);

  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(n));
  for (size_t i = 0; i < n; ++i) points->SetPoint(static_cast<vtkIdType>(i), current[i].data());
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (const auto& t : s.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(points);
  out->SetPolys(polys);

  auto int_array = [&](const char* name, auto values) {
    auto a = vtkSmartPointer<vtkIntArray>::New();
    a->SetName(name);
    a->SetNumberOfValues(static_cast<vtkIdType>(n));
    for (size_t i = 0; i < n; ++i)
      a->SetValue(static_cast<vtkIdType>(i), i < values.size() ? static_cast<int>(values[i]) : 0);
    out->GetPointData()->AddArray(a);
  };
  int_array(schema::leaflet_id, s.leaflet_id);
  int_array(schema::attachment, s.attachment);
  int_array(schema::free_edge, s.free_edge);
  auto vector_array = [&](const char* name, const std::vector<Eigen::Vector3d>& values) {
    auto a = vtkSmartPointer<vtkDoubleArray>::New();
    a->SetName(name);
    a->SetNumberOfComponents(3);
    a->SetNumberOfTuples(static_cast<vtkIdType>(n));
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < n; ++i)
      a->SetTuple(static_cast<vtkIdType>(i), (i < values.size() ? values[i] : zero).data());
    return a;
  };
  out->GetPointData()->AddArray(vector_array(schema::open_displacement, s.opening_field));
  out->GetPointData()->SetNormals(vector_array(schema::normals, normals));
  set_length_unit(out, "m");
  return out;
}

void write_valve_surface(const ValveSurface& s, double c, const std::string& path) {
  vtkSmartPointer<vtkPolyData> data = valve_polydata(s, c);
  write_surface(data, path);
}

}  // namespace pulmo::valve_geometry
