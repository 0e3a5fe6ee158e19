#include "preprocess/surface/surface.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "preprocess/surface/quality.hpp"
#include "preprocess/surface/radius.hpp"
#include "preprocess/surface/remesh.hpp"
#include "preprocess/surface/repair.hpp"

namespace pulmo::surface {

// ------------------------------------------------------------------ parameters
void declare_surface_parameters(Parameters& p) {
  p.real("input/merge_tolerance", 1e-7, "",
         "points closer than this fraction of the bounding-box diagonal are merged", 0, 1e-3)
      .boolean("input/keep_all_components", false,
               "keep pieces not connected to the largest one (default: drop them, and report it)")
      .text("input/drop_cells_array", "",
            "cell array selecting cells to drop before anything else (e.g. ModelFaceID to uncap a SimVascular model)")
      .real_list("input/drop_cell_values", "", "", "values of input/drop_cells_array whose cells are dropped")
      .boolean("input/uncap_flat_faces", true,
               "without input/drop_cells_array: drop the flat faces of a ModelFaceID cell array, the caps of a "
               "model exported capped (SimVascular)")
      .integer("input/max_open_ends", 0, "refuse an input with more open ends than this (0: no limit)", 0)
      .boolean("input/check_size", true,
               "refuse a surface whose size in metres is implausible for an artery (a unit mistake)")
      .real_list("input/plausible_size", "0.005, 1", "m",
                 "range of plausible bounding-box diagonals: below or above it the length unit is wrong", 0)
      .boolean("input/check_self_intersections", true, "refuse a self-intersecting input (CGAL PMP)")
      .integer("smoothing/iterations", 0,
               "windowed-sinc (Taubin) smoothing iterations, 0 = off; open rims stay fixed", 0, 1000)
      .real("smoothing/pass_band", 0.1, "", "pass band of the windowed-sinc filter (smaller smooths more)", 1e-4, 2)
      .real_list("clip/planes", "", "m",
                 "clipping planes, 6 numbers each: point x,y,z then normal x,y,z; the point lies inside the section to cut")
      .real_list("clip/branches", "", "m",
                 "branch clips, 7 numbers each: bifurcation x,y,z, a point near the branch's open end x,y,z, distance "
                 "from the bifurcation along the branch")
      .selection("extensions/ends", "none", {"none", "outlets", "all", "points"},
                 "open ends given flow extensions: none, every outlet, all ends, or those nearest extensions/points")
      .real_list("extensions/points", "", "m", "points x,y,z,...: the open end nearest each is extended")
      .real("extensions/length", 2.0, "", "flow extension length in diameters of the end", 0, 50)
      .integer("caps/expected_ends", 0,
               "number of open ends expected after clipping (0: any, at least 2); more or fewer is refused", 0)
      .real_list("caps/inlet_point", "", "m",
                 "the inlet is the cap nearest this point (same as --inlet); empty: the largest cap")
      .real_list("caps/outlet_points", "", "m",
                 "optional points x,y,z,...: outlets 3, 4, ... are the caps nearest them, in this order")
      .text("caps/outlet_names", "", "comma-separated names of outlets 3, 4, ... (e.g. rpa,lpa -> outlet_rpa, outlet_lpa)")
      .boolean("remesh/enabled", true, "remesh isotropically (off: cap only, keeping the input triangles)")
      .selection("remesh/preset", "none", {"none", "thesis", "demo"},
                 "sizing preset (radius sizing with the valve band, see README): thesis or demo resolution; none: "
                 "remesh/sizing")
      .selection("remesh/sizing", "constant", {"constant", "array", "valve_distance", "expression", "radius"},
                 "target edge length: constant, a point array on the input, valve distance, an expression, or the "
                 "local vessel radius / remesh/cells_per_radius (with the valve band)")
      .real("remesh/edge_length", 0.0, "m", "constant target edge length (0: the input's mean edge length)", 0)
      .text("remesh/array", "edgelength", "point array holding the target edge length, in the input's length unit")
      .text("remesh/expression", "", "muparser expression of x, y, z [m] giving the target edge length [m]")
      .real_list("remesh/valve_point", "", "m", "a point of the valve plane (empty: the inlet centroid)")
      .real_list("remesh/valve_normal", "", "", "normal of the valve plane (empty: the inlet's normal)")
      .real("remesh/valve_edge_length", 3.4e-3, "m", "target edge length within remesh/valve_half_width of the valve plane",
            1e-6)
      .real("remesh/far_edge_length", 8e-3, "m", "target edge length far from the valve", 1e-6)
      .real("remesh/valve_half_width", 0.020, "m", "half width of the fine band around the valve plane", 0)
      .real("remesh/cells_per_radius", 2.0, "",
            "radius sizing: target edge = local vessel radius / this (presets: thesis 1.7, demo 1.3)", 0.5, 20)
      .real("remesh/min_edge_length", 2e-4, "m",
            "radius sizing: shortest target edge; an outlet that would need less is refused before remeshing", 1e-6)
      .real("remesh/max_edge_length", 8e-3, "m", "radius sizing: longest target edge (presets: 8 mm, thesis 3.1)", 1e-6)
      .real("remesh/gradation", 0.5, "",
            "radius sizing: the target edge grows by at most this per unit distance along the surface (presets: thesis "
            "0.45, demo 1)",
            0.01, 10)
      .integer("remesh/radius_rays", 15, "radius sizing: Shape Diameter Function rays per triangle", 3, 100)
      .real("remesh/ramp_length", 0.012, "m", "distance over which the length grows linearly to the far length", 0)
      .integer("remesh/target_hexahedra", 0,
               "presets only: every length (valve band, max edge, radius / cells per radius) scaled down by one "
               "factor until the preset predicts this many hexahedra after pulmo-tetmesh and pulmo-tet2hex (55000: "
               "thesis Table 3.1's count on an artery smaller than the thesis's); never scaled up; 0: the preset's "
               "lengths as they are",
               0)
      .integer("remesh/iterations", 10, "split/collapse/flip/relax/project iterations", 1, 100)
      .integer("remesh/min_rim_edges", 12, "each cap rim keeps at least this many edges", 3, 10000);
}

SizingSpec preset_sizing(const std::string& preset) {
  // Radius sizing with the valve band. The band covers the leaflets (annulus to ring
  // plane, about 18 mm in the synthetic patients) on both sides of the valve plane; away
  // from it the edge follows the vessel, so that every branch, whatever its size, gets
  // cells_per_radius cells across its radius. README 'Presets' gives the meshes these make.
  SizingSpec s;
  s.kind = SizingKind::radius;
  ValveSizing& v = s.valve;
  v.fine_half_width = 0.020;
  // 2.7 mm, not the thesis's 3.6 mm: with Pulmo's TetGen settings it gives Table 3.1's
  // smallest cell diameter (1.28 / 1.33 mm against 1.22 mm) and hexahedra of about
  // 1.1 mm (cube root of the volume) at the valve, where eps >= 1.5 h must hold.
  v.h_valve = 2.7e-3;
  RadiusSizing& r = s.radius;
  r.max_length = 8e-3;  // thesis 3.1: 8 mm at the bifurcation
  r.min_length = 2e-4;
  // Gradation: the thesis ramps from the band to 8 mm over 12 mm (0.45 per unit length);
  // the demo in 3 mm, so that fewer cells lie outside the band.
  if (preset == "thesis") {
    v.ramp = 0.012;
    r.cells_per_radius = kThesisCellsPerRadius;
    r.gradation = 0.45;
  } else if (preset == "demo") {
    v.ramp = 0.003;
    r.cells_per_radius = kDemoCellsPerRadius;
    r.gradation = 1.0;
  } else {
    throw InternalError("unknown sizing preset " + preset);
  }
  v.h_far = r.max_length;
  return s;
}

namespace {

std::vector<Vec3> points_of(const std::vector<double>& v, const std::string& key, size_t group = 3) {
  require_input(v.size() % group == 0,
                fmt::format("parameter '{}' needs {} numbers per entry, has {} numbers", key, group, v.size()));
  std::vector<Vec3> out;
  for (size_t i = 0; i + 2 < v.size(); i += group) out.emplace_back(v[i], v[i + 1], v[i + 2]);
  return out;
}

std::vector<std::string> split_names(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item = trim(item);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

SurfaceConfig read_surface_config(const Parameters& p) {
  SurfaceConfig c;
  c.merge_tolerance_rel = p.get_real("input/merge_tolerance");
  c.keep_all_components = p.get_bool("input/keep_all_components");
  c.drop_cells_array = p.get_text("input/drop_cells_array");
  for (double v : p.get_real_list("input/drop_cell_values")) c.drop_cell_values.push_back(static_cast<int>(std::lround(v)));
  c.uncap_flat_faces = p.get_bool("input/uncap_flat_faces");
  c.max_open_ends = static_cast<int>(p.get_int("input/max_open_ends"));
  c.check_size = p.get_bool("input/check_size");
  const auto size = p.get_real_list("input/plausible_size");
  require_input(size.size() == 2 && size[0] < size[1], "parameter 'input/plausible_size' needs two increasing numbers");
  c.size_min = size[0];
  c.size_max = size[1];
  c.check_self_intersections = p.get_bool("input/check_self_intersections");
  c.smoothing_iterations = static_cast<int>(p.get_int("smoothing/iterations"));
  c.smoothing_pass_band = p.get_real("smoothing/pass_band");
  const auto planes = p.get_real_list("clip/planes");
  require_input(planes.size() % 6 == 0,
                fmt::format("parameter 'clip/planes' needs 6 numbers per plane (point, normal), has {}", planes.size()));
  for (size_t i = 0; i < planes.size(); i += 6) {
    ClipPlane cp;
    cp.point = Vec3(planes[i], planes[i + 1], planes[i + 2]);
    cp.normal = Vec3(planes[i + 3], planes[i + 4], planes[i + 5]);
    require_input(cp.normal.norm() > 0, fmt::format("clip/planes: plane {} has a zero normal", i / 6 + 1));
    c.planes.push_back(cp);
  }
  const auto branches = p.get_real_list("clip/branches");
  require_input(branches.size() % 7 == 0,
                fmt::format("parameter 'clip/branches' needs 7 numbers per branch clip, has {}", branches.size()));
  for (size_t i = 0; i < branches.size(); i += 7) {
    BranchClip b;
    b.bifurcation = Vec3(branches[i], branches[i + 1], branches[i + 2]);
    b.branch_end = Vec3(branches[i + 3], branches[i + 4], branches[i + 5]);
    b.distance = branches[i + 6];
    require_input(b.distance > 0, "clip/branches: the distance along the branch must be positive");
    c.branch_clips.push_back(b);
  }
  const std::string ends = p.get_text("extensions/ends");
  c.extension_ends = ends == "outlets" ? ExtensionEnds::outlets
                     : ends == "all"   ? ExtensionEnds::all
                     : ends == "points" ? ExtensionEnds::points
                                        : ExtensionEnds::none;
  c.extension_points = points_of(p.get_real_list("extensions/points"), "extensions/points");
  require_input(c.extension_ends != ExtensionEnds::points || !c.extension_points.empty(),
                "extensions/ends = points needs extensions/points");
  c.extension_diameters = p.get_real("extensions/length");
  c.expected_ends = static_cast<int>(p.get_int("caps/expected_ends"));
  const auto inlet = points_of(p.get_real_list("caps/inlet_point"), "caps/inlet_point");
  require_input(inlet.size() <= 1, "parameter 'caps/inlet_point' is one point x,y,z");
  if (!inlet.empty()) c.tags.inlet_point = inlet[0];
  c.tags.outlet_points = points_of(p.get_real_list("caps/outlet_points"), "caps/outlet_points");
  c.tags.outlet_names = split_names(p.get_text("caps/outlet_names"));

  c.remesh = p.get_bool("remesh/enabled");
  c.preset = p.get_text("remesh/preset");
  c.iterations = static_cast<int>(p.get_int("remesh/iterations"));
  c.min_rim_edges = static_cast<int>(p.get_int("remesh/min_rim_edges"));
  if (p.get_text("remesh/preset") == "demo" && !p.was_set("remesh/min_rim_edges")) c.min_rim_edges = kDemoMinRimEdges;
  const std::string kind = p.get_text("remesh/sizing");
  SizingSpec& s = c.sizing;
  s.kind = kind == "array" ? SizingKind::array
           : kind == "valve_distance" ? SizingKind::valve_distance
           : kind == "expression" ? SizingKind::expression
           : kind == "radius" ? SizingKind::radius
                                  : SizingKind::constant;
  s.h = p.get_real("remesh/edge_length");
  c.sizing_auto = s.kind == SizingKind::constant && s.h == 0;
  s.array_name = p.get_text("remesh/array");
  s.expression = p.get_text("remesh/expression");
  require_input(s.kind != SizingKind::expression || !s.expression.empty(),
                "remesh/sizing = expression needs remesh/expression");
  if (c.preset != "none") {
    require_input(!p.was_set("remesh/sizing") || kind == "radius",
                  fmt::format("remesh/preset = {} is a radius sizing; it cannot be combined with remesh/sizing = {}",
                              c.preset, kind));
    const SizingSpec preset = preset_sizing(c.preset);
    s.kind = preset.kind;
    s.valve = preset.valve;
    s.radius = preset.radius;
    c.sizing_auto = false;
  }
  // Explicit values override the preset's.
  auto take = [&](const char* key, double& field) {
    if (c.preset == "none" || p.was_set(key)) field = p.get_real(key);
  };
  ValveSizing& v = s.valve;
  RadiusSizing& r = s.radius;
  c.target_hexahedra = c.preset == "none" ? 0 : static_cast<int>(p.get_int("remesh/target_hexahedra"));
  c.valve_length_given = p.was_set("remesh/valve_edge_length");
  c.far_length_given = p.was_set("remesh/far_edge_length") || p.was_set("remesh/max_edge_length");
  take("remesh/valve_edge_length", v.h_valve);
  take("remesh/far_edge_length", v.h_far);
  take("remesh/valve_half_width", v.fine_half_width);
  take("remesh/ramp_length", v.ramp);
  take("remesh/cells_per_radius", r.cells_per_radius);
  take("remesh/min_edge_length", r.min_length);
  take("remesh/max_edge_length", r.max_length);
  take("remesh/gradation", r.gradation);
  r.radius.rays = static_cast<int>(p.get_int("remesh/radius_rays"));
  require_input(r.min_length < r.max_length,
                fmt::format("remesh/min_edge_length ({} m) must be below remesh/max_edge_length ({} m)", r.min_length,
                            r.max_length));
  const auto vp = p.get_real_list("remesh/valve_point");
  const auto vn = p.get_real_list("remesh/valve_normal");
  require_input(vp.size() == vn.size() && (vp.empty() || vp.size() == 3),
                "remesh/valve_point and remesh/valve_normal are given together, 3 numbers each");
  c.valve_plane_given = !vp.empty();
  if (c.valve_plane_given) {
    v.point = Vec3(vp[0], vp[1], vp[2]);
    v.normal = Vec3(vn[0], vn[1], vn[2]);
    require_input(v.normal.norm() > 0, "remesh/valve_normal must not be zero");
  }
  return c;
}

// ------------------------------------------------------------------ stage steps
namespace {

// Cells of the input whose `array` value is listed are dropped (uncapping a model).
constexpr const char* kModelFaceArray = "ModelFaceID";  // SimVascular's face ids

// The values of `face_ids` whose cells all lie in one plane (within 1e-4 of the face's
// size): the flat caps of a model exported capped (SimVascular's ModelFaceID). The
// vessel wall is never flat. Empty when every face is flat (nothing would be left).
std::vector<int> flat_faces(vtkPolyData* in, vtkDataArray* face_ids) {
  std::map<int, std::vector<vtkIdType>> cells_of;
  for (vtkIdType i = 0; i < in->GetNumberOfCells(); ++i)
    cells_of[static_cast<int>(std::lround(face_ids->GetTuple1(i)))].push_back(i);
  std::vector<int> flat;
  for (const auto& [id, cells] : cells_of) {
    std::vector<Vec3> pts;
    Vec3 normal = Vec3::Zero(), centre = Vec3::Zero();
    for (vtkIdType cell : cells) {
      vtkIdType n = 0;
      const vtkIdType* ids = nullptr;
      in->GetCellPoints(cell, n, ids);
      std::vector<Vec3> corner(n);
      for (vtkIdType k = 0; k < n; ++k) {
        double x[3];
        in->GetPoint(ids[k], x);
        corner[k] = Vec3(x[0], x[1], x[2]);
        pts.push_back(corner[k]);
        centre += corner[k];
      }
      for (vtkIdType k = 1; k + 1 < n; ++k) normal += (corner[k] - corner[0]).cross(corner[k + 1] - corner[0]);
    }
    if (pts.empty() || normal.norm() == 0) continue;
    centre /= static_cast<double>(pts.size());
    normal.normalize();
    Vec3 lo = pts.front(), hi = pts.front();
    double off_plane = 0;
    for (const Vec3& x : pts) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
      off_plane = std::max(off_plane, std::abs((x - centre).dot(normal)));
    }
    if (off_plane <= 1e-4 * (hi - lo).norm()) flat.push_back(id);
  }
  if (flat.size() == cells_of.size()) flat.clear();
  return flat;
}

vtkSmartPointer<vtkPolyData> drop_cells(vtkPolyData* in, const SurfaceConfig& config, const std::string& file) {
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->DeepCopy(in);
  SurfaceConfig c = config;
  if (c.drop_cells_array.empty()) {
    // A model exported capped: its flat faces are the caps, dropped without being asked.
    vtkDataArray* ids = c.uncap_flat_faces ? in->GetCellData()->GetArray(kModelFaceArray) : nullptr;
    if (!ids) return out;
    c.drop_cell_values = flat_faces(in, ids);
    if (c.drop_cell_values.empty()) return out;
    c.drop_cells_array = kModelFaceArray;
    log::info("pulmo-surface: '{}' is a capped model: its flat faces {} {{{}}} are taken as caps and dropped "
              "(input/uncap_flat_faces = false keeps them)",
              file, kModelFaceArray, fmt::join(c.drop_cell_values, ", "));
  }
  vtkDataArray* a = in->GetCellData()->GetArray(c.drop_cells_array.c_str());
  require_input(a != nullptr, fmt::format("surface '{}' has no cell array '{}' (input/drop_cells_array)", file,
                                          c.drop_cells_array));
  out->BuildLinks();
  long dropped = 0;
  for (vtkIdType i = 0; i < in->GetNumberOfCells(); ++i) {
    const int v = static_cast<int>(std::lround(a->GetTuple1(i)));
    if (std::find(c.drop_cell_values.begin(), c.drop_cell_values.end(), v) != c.drop_cell_values.end()) {
      out->DeleteCell(i);
      ++dropped;
    }
  }
  out->RemoveDeletedCells();
  log::info("pulmo-surface: dropped {} cells with {} in {{{}}}", dropped, c.drop_cells_array,
            fmt::join(c.drop_cell_values, ", "));
  return out;
}

std::string describe_ends(const TriMesh& m, const std::vector<Loop>& loops, const MessageUnit& mu) {
  std::vector<std::string> items;
  for (const Loop& l : loops) {
    const LoopGeometry g = loop_geometry(m, l);
    items.push_back(fmt::format("{} diameter {:.3g} {}", format_point(g.centroid, mu.metres_per_unit, mu.unit),
                                g.diameter / mu.metres_per_unit, mu.unit));
  }
  return fmt::format("{}", fmt::join(items, "; "));
}

void check_plausible_size(const TriMesh& m, const SurfaceConfig& c, const std::string& unit, const std::string& file) {
  const double diag = bounding_box_size(m).norm();
  log::info("pulmo-surface: the surface is {:.4g} m across (bounding-box diagonal) with length unit {}", diag, unit);
  if (!c.check_size || (diag >= c.size_min && diag <= c.size_max)) return;
  const std::string hint = diag > c.size_max ? "is it in mm or cm?" : "is it in a larger unit?";
  throw InputError(fmt::format("surface '{}' is {:.4g} m across with length unit '{}': implausible for an artery "
                               "(expected {:.3g} to {:.3g} m; {}); give the right --length-unit, or set "
                               "input/check_size = false",
                               file, diag, unit, c.size_min, c.size_max, hint));
}

double smooth(TriMesh& m, const SurfaceConfig& c, nlohmann::json& report, const MessageUnit& mu) {
  const auto loops_before = boundary_loops(m, "surface '" + mu.file + "'");
  const double v0 = enclosed_volume(m, loops_before);
  auto poly = to_polydata(m);
  auto f = vtkSmartPointer<vtkWindowedSincPolyDataFilter>::New();
  f->SetInputData(poly);
  f->SetNumberOfIterations(c.smoothing_iterations);
  f->SetPassBand(c.smoothing_pass_band);
  f->BoundarySmoothingOff();
  f->FeatureEdgeSmoothingOff();
  f->NonManifoldSmoothingOn();
  f->NormalizeCoordinatesOn();
  f->Update();
  vtkPolyData* out = f->GetOutput();
  require_internal(out->GetNumberOfPoints() == static_cast<vtkIdType>(m.points.size()), "smoothing changed the points");
  for (size_t i = 0; i < m.points.size(); ++i) {
    double x[3];
    out->GetPoint(static_cast<vtkIdType>(i), x);
    m.points[i] = Vec3(x[0], x[1], x[2]);
  }
  const double v1 = enclosed_volume(m, boundary_loops(m, "surface '" + mu.file + "'"));
  const double rel = (v1 - v0) / v0;
  log::info("pulmo-surface: smoothing ({} windowed-sinc iterations, pass band {}) changed the volume by {:+.3f} %",
            c.smoothing_iterations, c.smoothing_pass_band, 100 * rel);
  report["smoothing"] = {{"iterations", c.smoothing_iterations}, {"pass_band", c.smoothing_pass_band},
                         {"volume_before_m3", v0}, {"volume_after_m3", v1}, {"volume_change_rel", rel}};
  return rel;
}

// The open end containing vertex v.
int loop_with_vertex(const std::vector<Loop>& loops, int v) {
  for (size_t i = 0; i < loops.size(); ++i)
    if (std::find(loops[i].vertices.begin(), loops[i].vertices.end(), v) != loops[i].vertices.end())
      return static_cast<int>(i);
  return -1;
}

void clip_all(TriMesh& m, const SurfaceConfig& c, int& inlet_vertex, nlohmann::json& report, const MessageUnit& mu) {
  std::vector<std::pair<ClipPlane, std::string>> planes;
  for (size_t i = 0; i < c.planes.size(); ++i)
    planes.emplace_back(c.planes[i], fmt::format("clipping plane {} (clip/planes)", i + 1));
  for (size_t i = 0; i < c.branch_clips.size(); ++i) {
    const BranchClip& b = c.branch_clips[i];
    planes.emplace_back(branch_plane(m, b.bifurcation, b.branch_end, b.distance, mu),
                        fmt::format("branch clip {} (clip/branches)", i + 1));
  }
  report["clipping"] = nlohmann::json::array();
  for (const auto& [plane, name] : planes) {
    const ClipReport r = clip_with_plane(m, plane, inlet_vertex, mu, name);
    log::info("pulmo-surface: {} cut a section of diameter {:.3g} {} at {}, removing {} triangles", name,
              r.section_diameter / mu.metres_per_unit, mu.unit,
              format_point(r.section_centroid, mu.metres_per_unit, mu.unit), r.triangles_removed);
    report["clipping"].push_back({{"plane", name},
                                  {"point_m", {plane.point.x(), plane.point.y(), plane.point.z()}},
                                  {"normal", {plane.normal.x(), plane.normal.y(), plane.normal.z()}},
                                  {"section_diameter_m", r.section_diameter},
                                  {"triangles_removed", r.triangles_removed}});
  }
}

void extend_ends(TriMesh& m, const SurfaceConfig& c, int& inlet_vertex, nlohmann::json& report, const MessageUnit& mu) {
  if (c.extension_ends == ExtensionEnds::none) return;
  const auto loops = boundary_loops(m, "surface '" + mu.file + "'");
  const int inlet = loop_with_vertex(loops, inlet_vertex);
  std::vector<char> chosen(loops.size(), 0);
  for (size_t i = 0; i < loops.size(); ++i)
    chosen[i] = c.extension_ends == ExtensionEnds::all || (c.extension_ends == ExtensionEnds::outlets && static_cast<int>(i) != inlet);
  if (c.extension_ends == ExtensionEnds::points)
    for (const Vec3& p : c.extension_points) {
      size_t best = 0;
      for (size_t i = 1; i < loops.size(); ++i)
        if ((loop_geometry(m, loops[i]).centroid - p).norm() < (loop_geometry(m, loops[best]).centroid - p).norm()) best = i;
      chosen[best] = 1;
    }
  report["flow_extensions"] = nlohmann::json::array();
  for (size_t i = 0; i < loops.size(); ++i) {
    if (!chosen[i]) continue;
    const LoopGeometry g = loop_geometry(m, loops[i]);
    const double length = c.extension_diameters * g.diameter;
    const Loop end = extend_end(m, loops[i], length);
    if (static_cast<int>(i) == inlet) inlet_vertex = end.vertices.front();
    log::info("pulmo-surface: flow extension of {:.3g} {} ({} diameters) at the end {}", length / mu.metres_per_unit,
              mu.unit, c.extension_diameters, format_point(g.centroid, mu.metres_per_unit, mu.unit));
    report["flow_extensions"].push_back({{"end_centroid_m", {g.centroid.x(), g.centroid.y(), g.centroid.z()}},
                                         {"length_m", length}});
  }
}

// Valve-distance sizing: the hexahedra it predicts.
void report_valve_distance_prediction(const TriMesh& capped, const ValveSizing& v, nlohmann::json& report) {
  const double predicted = predicted_hexahedra(capped, v);
  report["predicted_hexahedra"] = predicted;
  log::info("pulmo-surface: valve {:.3g} mm, far {:.3g} mm: about {:.0f} hexahedra expected after pulmo-tetmesh and "
            "pulmo-tet2hex", 1e3 * v.h_valve, 1e3 * v.h_far, predicted);
}

// Presets with remesh/target_hexahedra: every length shrinks by one factor (never grows)
// until the predicted count reaches the target, so that a small artery still gets a
// thesis-size mesh. Returns the factor.
double fit_radius_sizing_to_target(const SurfaceConfig& c, double predicted, SizingSpec& spec, nlohmann::json& report) {
  if (c.target_hexahedra <= 0) return 1.0;
  const double scale = std::min(1.0, std::cbrt(predicted / c.target_hexahedra));
  if (!c.valve_length_given) spec.valve.h_valve *= scale;
  if (!c.far_length_given) spec.radius.max_length *= scale;
  spec.radius.cells_per_radius /= scale;
  report["preset_scale"] = scale;
  report["predicted_hexahedra_at_preset_lengths"] = predicted;
  log::info("pulmo-surface: preset {} lengths x {:.3f} (remesh/target_hexahedra = {}; its own lengths would give about "
            "{:.0f})", c.preset, scale, c.target_hexahedra, predicted);
  return scale;
}

// Radius sizing: the target length at each point of the capped surface (the remesher
// interpolates them, as for the array kind), after the outlets were found resolvable.
std::vector<double> radius_sizing_lengths(const SurfaceConfig& c, const TriMesh& m, const std::vector<CapInfo>& caps,
                                          SizingSpec& spec, const MessageUnit& mu, nlohmann::json& report) {
  const auto radius = local_radius(m, caps, spec.radius.radius);
  const auto [rmin, rmax] = std::minmax_element(radius.begin(), radius.end());
  check_outlets_resolvable(caps, spec.radius, mu.file, mu.metres_per_unit, mu.unit);
  auto lengths = radius_target_lengths(m, radius, spec.radius, &spec.valve);
  double predicted = predicted_hexahedra_of_lengths(m, radius, lengths);
  if (fit_radius_sizing_to_target(c, predicted, spec, report) < 1.0) {
    lengths = radius_target_lengths(m, radius, spec.radius, &spec.valve);
    predicted = predicted_hexahedra_of_lengths(m, radius, lengths);
  }
  const auto [hmin, hmax] = std::minmax_element(lengths.begin(), lengths.end());
  report["radius"] = {{"cells_per_radius", spec.radius.cells_per_radius}, {"min_edge_length_m", spec.radius.min_length},
                      {"max_edge_length_m", spec.radius.max_length},      {"gradation", spec.radius.gradation},
                      {"rays", spec.radius.radius.rays},                  {"local_radius_min_m", *rmin},
                      {"local_radius_max_m", *rmax},                      {"target_min_m", *hmin},
                      {"target_max_m", *hmax}};
  report["predicted_hexahedra"] = predicted;
  log::info("pulmo-surface: local radius {:.3g} to {:.3g} {} (Shape Diameter Function); target edge {:.3g} to {:.3g} {} "
            "({:.3g} cells per radius, valve band {:.3g} {}): about {:.0f} hexahedra expected after pulmo-tetmesh and "
            "pulmo-tet2hex",
            *rmin / mu.metres_per_unit, *rmax / mu.metres_per_unit, mu.unit, *hmin / mu.metres_per_unit,
            *hmax / mu.metres_per_unit, mu.unit, spec.radius.cells_per_radius, spec.valve.h_valve / mu.metres_per_unit,
            mu.unit, predicted);
  return lengths;
}

// Remeshing, retried with a finer target (x 0.85) when the result intersects itself: a
// coarse target next to a narrow gap (a branch near the trunk) can fold the surface.
TriMesh remesh_checked(const TriMesh& capped, const RemeshOptions& options, const MessageUnit& mu,
                       nlohmann::json& report) {
  const int attempts = 3;
  double scale = 1.0;
  for (int attempt = 1;; ++attempt) {
    RemeshOptions o = options;
    TriMesh input = capped;
    if (scale != 1.0) {
      if (o.sizing) {
        const auto base = options.sizing;
        o.sizing = [base, scale](const Vec3& x) { return scale * base(x); };
      }
      for (double& h : input.sizing) h *= scale;
    }
    TriMesh out = remesh(input, o);
    const auto pairs = self_intersecting_pairs(out);
    report["remesh_attempts"] = attempt;
    report["remesh_target_scale"] = scale;
    if (pairs.empty() || attempt == attempts) return out;
    const Tri& f = out.tris[pairs.front().first];
    log::warning("pulmo-surface: the remeshed surface intersects itself ({} pairs, one near {}); remeshing again with "
                 "the target length x {:.2f}",
                 pairs.size(), format_point((out.points[f[0]] + out.points[f[1]] + out.points[f[2]]) / 3.0,
                                            mu.metres_per_unit, mu.unit),
                 scale * 0.85);
    scale *= 0.85;
  }
}

// A file that does not say its unit (an STL): the unit that makes its largest open end
// (the trunk's inlet, the widest vessel of any segmentation) closest to 12.6 mm across,
// the middle of the 4-40 mm of human great vessels, among those whose bounding box is
// plausible. mm and cm differ tenfold, so the choice is unambiguous for openings between
// 4 and 40 mm. A closed surface falls back to its bounding box (middle of the window).
struct InferredUnit {
  std::string unit, reason;
};

InferredUnit infer_length_unit(vtkPolyData* input, const std::string& file, const SurfaceConfig& c) {
  TriMesh m = from_polydata(input, file);
  require_input(!m.tris.empty(), fmt::format("surface '{}' has no triangles", file));
  const MessageUnit file_units{1.0, "file units", file};
  repair_surface(m, c.merge_tolerance_rel, c.keep_all_components, file_units);
  double widest = 0;
  try {
    for (const Loop& loop : boundary_loops(m, "surface '" + file + "'"))
      widest = std::max(widest, loop_geometry(m, loop).diameter);
  } catch (const InputError&) {
    widest = 0;  // touching open ends: the repair stage names them later, in metres
  }
  const double diag = bounding_box_size(m).norm();
  const double target = widest > 0 ? 0.0126 : std::sqrt(c.size_min * c.size_max);
  const double measure = widest > 0 ? widest : diag;
  std::string best;
  double best_miss = std::numeric_limits<double>::infinity();
  for (const char* unit : {"mm", "cm", "m"}) {
    const double f = metres_per(unit, "--length-unit");
    if (c.check_size && (diag * f < c.size_min || diag * f > c.size_max)) continue;
    const double miss = std::abs(std::log10(measure * f / target));
    if (miss < best_miss) best_miss = miss, best = unit;
  }
  if (best.empty())
    throw InputError(fmt::format("surface '{}' does not say its length unit, and it is {:.4g} units across: no "
                                 "unit among mm, cm and m makes that {:.3g} to {:.3g} m; give --length-unit",
                                 file, diag, c.size_min, c.size_max));
  const double f = metres_per(best, "--length-unit");
  const std::string reason =
      widest > 0 ? fmt::format("its largest open end is then {:.3g} mm across", widest * f * 1e3)
                 : fmt::format("it is closed, and is then {:.3g} m across", diag * f);
  return {best, reason};
}

// Units first (every message after gives places in the user's unit), the dropped cells,
// the triangles in metres.
TriMesh read_in_metres(vtkPolyData* input, const std::string& file, const SurfaceConfig& c, MessageUnit& mu,
                       nlohmann::json& rep) {
  auto poly = drop_cells(input, c, file);
  std::string unit, source;
  if (!c.length_unit_cli.empty() || length_unit_of(input)) {
    unit = resolve_length_unit(c.length_unit_cli, input, file);
    source = c.length_unit_cli.empty() ? "the file's LengthUnit" : "--length-unit";
  } else {
    const InferredUnit inferred = infer_length_unit(poly, file, c);
    unit = inferred.unit;
    source = "inferred: the file gives none and " + inferred.reason + "; give --length-unit to override";
  }
  mu = MessageUnit{metres_per(unit, "--length-unit"), unit, file};
  log::info("pulmo-surface: '{}' read with length unit {} ({})", file, unit, source);
  rep["length_unit_assumed"] = unit;
  rep["length_unit_source"] = source;
  const bool array_sizing = c.remesh && c.sizing.kind == SizingKind::array;
  TriMesh m = from_polydata(poly, file, array_sizing ? c.sizing.array_name : "", mu.metres_per_unit);
  require_input(!m.tris.empty(), fmt::format("surface '{}' has no triangles", file));
  for (Vec3& x : m.points) x *= mu.metres_per_unit;
  check_plausible_size(m, c, unit, file);
  return m;
}

// Repairs that keep the shape, and refusals; returns the open ends.
std::vector<Loop> repair_and_check(TriMesh& m, const SurfaceConfig& c, const std::string& file, const MessageUnit& mu,
                                   nlohmann::json& rep) {
  const RepairReport rr = repair_surface(m, c.merge_tolerance_rel, c.keep_all_components, mu);
  log::info("pulmo-surface: repaired: {} coincident points merged, {} degenerate and {} duplicate triangles removed, "
            "{} zero-area triangles flipped ({} left), {} triangles re-oriented{}, {} stray pieces dropped",
            rr.merged_points, rr.degenerate_removed, rr.duplicate_removed, rr.zero_area_flipped, rr.zero_area_left,
            rr.orientation_flipped, rr.turned_outward ? " and the whole surface turned to face outward" : "",
            rr.components_dropped);
  rep["repairs"] = {{"merged_points", rr.merged_points},           {"degenerate_removed", rr.degenerate_removed},
                    {"duplicate_removed", rr.duplicate_removed},   {"zero_area_flipped", rr.zero_area_flipped},
                    {"zero_area_left", rr.zero_area_left},         {"orientation_flipped", rr.orientation_flipped},
                    {"components_dropped", rr.components_dropped}, {"merge_tolerance_m", rr.merge_tolerance},
                    {"turned_outward", rr.turned_outward}};
  if (c.check_self_intersections) require_no_self_intersections(m, mu, "", false);
  auto loops = boundary_loops(m, "surface '" + file + "'");
  require_input(!loops.empty(), fmt::format("surface '{}' is closed: it has no open ends where the inlet and outlets "
                                            "are expected (give the open segmentation, or drop its caps with "
                                            "input/drop_cells_array)",
                                            file));
  if (c.max_open_ends > 0 && static_cast<int>(loops.size()) > c.max_open_ends)
    throw InputError(fmt::format("surface '{}' has {} open ends, more than the {} expected (input/max_open_ends): {}",
                                 file, loops.size(), c.max_open_ends, describe_ends(m, loops, mu)));
  rep["input_triangles"] = m.tris.size();
  rep["input_open_ends"] = loops.size();
  rep["input_area_m2"] = surface_area(m);
  rep["input_volume_m3"] = enclosed_volume(m, loops);
  return loops;
}

// Smoothing, clipping and flow extensions; returns the open ends left and, in
// inlet_vertex, a vertex of the inlet's.
std::vector<Loop> shape_ends(TriMesh& m, const std::vector<Loop>& input_loops, const SurfaceConfig& c,
                             const std::string& file, const MessageUnit& mu, int& inlet_vertex, nlohmann::json& rep) {
  if (c.smoothing_iterations > 0) smooth(m, c, rep, mu);
  // The inlet, chosen on the input: clipping keeps what is connected to it.
  std::vector<LoopGeometry> geo;
  for (const Loop& l : input_loops) geo.push_back(loop_geometry(m, l));
  inlet_vertex = input_loops[choose_inlet(geo, c.tags.inlet_point)].vertices.front();
  clip_all(m, c, inlet_vertex, rep, mu);
  if (!c.planes.empty() || !c.branch_clips.empty()) require_manifold(m, mu, " after clipping");
  extend_ends(m, c, inlet_vertex, rep, mu);
  auto loops = boundary_loops(m, "surface '" + file + "'");
  if (c.expected_ends > 0 && static_cast<int>(loops.size()) != c.expected_ends)
    throw InputError(fmt::format("surface '{}' has {} open ends after clipping where {} are expected "
                                 "(caps/expected_ends): {}",
                                 file, loops.size(), c.expected_ends, describe_ends(m, loops, mu)));
  return loops;
}

// Caps and tags (inlet 2, outlets 3.. by decreasing area); returns the capped volume.
double cap_ends(TriMesh& m, const std::vector<Loop>& loops, int inlet_vertex, const SurfaceConfig& c,
                const MessageUnit& mu, SurfaceResult& res) {
  nlohmann::json& rep = res.report;
  const double open_volume = enclosed_volume(m, loops);
  TagRule rule = c.tags;
  rule.inlet_point = loop_geometry(m, loops[loop_with_vertex(loops, inlet_vertex)]).centroid;
  res.caps = cap_and_tag(m, rule, mu);
  const double capped_volume = enclosed_volume(m, {});
  rep["capped_volume_m3"] = capped_volume;
  rep["capped_area_m2"] = surface_area(m);
  rep["cap_volume_vs_fan_rel"] = (capped_volume - open_volume) / open_volume;
  for (const CapInfo& cap : res.caps)
    log::info("pulmo-surface: tag {} {}: area {:.4g} {}^2, diameter {:.3g} {}, centre {}", cap.tag, cap.name,
              cap.area / (mu.metres_per_unit * mu.metres_per_unit), mu.unit, cap.diameter / mu.metres_per_unit, mu.unit,
              format_point(cap.centroid, mu.metres_per_unit, mu.unit));
  return capped_volume;
}

// The sizing's description in quality.json.
void report_sizing(const SurfaceConfig& c, const SizingSpec& spec, nlohmann::json& s) {
  s["kind"] = spec.kind == SizingKind::constant ? "constant" : spec.kind == SizingKind::array ? "array"
             : spec.kind == SizingKind::valve_distance ? "valve_distance"
             : spec.kind == SizingKind::radius ? "radius" : "expression";
  s["preset"] = c.preset;
  if (spec.kind == SizingKind::constant) s["edge_length_m"] = spec.h;
  if (spec.kind == SizingKind::array) s["array"] = spec.array_name;
  if (spec.kind == SizingKind::expression) s["expression"] = spec.expression;
  if (spec.kind == SizingKind::valve_distance || spec.kind == SizingKind::radius)
    s["valve"] = {{"point_m", {spec.valve.point.x(), spec.valve.point.y(), spec.valve.point.z()}},
                  {"normal", {spec.valve.normal.x(), spec.valve.normal.y(), spec.valve.normal.z()}},
                  {"valve_edge_length_m", spec.valve.h_valve}, {"far_edge_length_m", spec.valve.h_far},
                  {"valve_half_width_m", spec.valve.fine_half_width}, {"ramp_length_m", spec.valve.ramp}};
}

// Sizing and remeshing of the capped surface.
TriMesh remesh_capped(const TriMesh& m, const SurfaceConfig& c, const MessageUnit& mu, SurfaceResult& res) {
  nlohmann::json& rep = res.report;
  RemeshOptions o;
  o.iterations = c.iterations;
  o.min_rim_edges = c.min_rim_edges;
  SizingSpec spec = c.sizing;
  if (c.sizing_auto) {
    spec.h = mean_edge_length(m);
    log::info("pulmo-surface: target edge length {:.4g} m, the input's mean edge length (remesh/edge_length = 0)", spec.h);
  }
  const bool valve_band = spec.kind == SizingKind::valve_distance || spec.kind == SizingKind::radius;
  if (valve_band && !c.valve_plane_given) {
    spec.valve.point = res.caps.front().centroid;
    spec.valve.normal = res.caps.front().normal;
    log::info("pulmo-surface: valve plane assumed at the inlet cap {} (remesh/valve_point not given)",
              format_point(spec.valve.point, mu.metres_per_unit, mu.unit));
  }
  nlohmann::json& s = rep["sizing"];
  TriMesh input = m;
  if (spec.kind == SizingKind::valve_distance) report_valve_distance_prediction(m, spec.valve, s);
  if (spec.kind == SizingKind::radius) input.sizing = radius_sizing_lengths(c, m, res.caps, spec, mu, s);
  if (spec.kind != SizingKind::array && spec.kind != SizingKind::radius) o.sizing = position_sizing(spec, m.points.front());
  if (s.contains("predicted_hexahedra")) rep["predicted_hexahedra"] = s["predicted_hexahedra"];
  report_sizing(c, spec, s);
  log::info("pulmo-surface: remeshing ({} iterations, sizing {})", c.iterations, s["kind"].get<std::string>());
  return remesh_checked(input, o, mu, rep);
}

// Checks of the result: closed, manifold, no self-intersection, tags kept.
void check_result(const SurfaceResult& res, const std::string& file, const MessageUnit& mu) {
  const TriMesh& out = res.mesh;
  require_internal(boundary_loops(out, "the capped surface").empty(), "the capped surface has open ends");
  MessageUnit out_mu = mu;
  out_mu.file = file + " (remeshed)";
  try {
    require_manifold(out, out_mu, " after remeshing");
  } catch (const InputError& e) {
    throw NumericalError(e.what());
  }
  require_no_self_intersections(out, out_mu, "", true);
  std::vector<int> tag_set(out.tags);
  std::sort(tag_set.begin(), tag_set.end());
  tag_set.erase(std::unique(tag_set.begin(), tag_set.end()), tag_set.end());
  require_internal(static_cast<int>(tag_set.size()) == 1 + static_cast<int>(res.caps.size()),
                   "remeshing lost a tagged patch");
}

// quality.json's volume, caps and quality, and the log lines that summarise them.
void report_result(SurfaceResult& res, const SurfaceConfig& c, double capped_volume) {
  const TriMesh& out = res.mesh;
  nlohmann::json& rep = res.report;
  const double volume = enclosed_volume(out, {});
  rep["volume_m3"] = volume;
  rep["area_m2"] = surface_area(out);
  rep["volume_change_by_remeshing_rel"] = (volume - capped_volume) / capped_volume;
  rep["caps"] = nlohmann::json::array();
  for (const CapInfo& cap : res.caps) {
    double area = 0;
    for (size_t t = 0; t < out.tris.size(); ++t)
      if (out.tags[t] == cap.tag) area += triangle_area(out, static_cast<int>(t));
    rep["caps"].push_back({{"tag", cap.tag},
                           {"name", cap.name},
                           {"area_m2", area},
                           {"area_before_remeshing_m2", cap.area},
                           {"diameter_m", cap.diameter},
                           {"centroid_m", {cap.centroid.x(), cap.centroid.y(), cap.centroid.z()}},
                           {"normal", {cap.normal.x(), cap.normal.y(), cap.normal.z()}}});
  }
  rep["outlet_order"] = "tag 2 the inlet (nearest caps/inlet_point, else the largest); then caps/outlet_points in order; "
                        "then decreasing cap area, ties by smallest centroid x, y, z";
  rep["cells_across"] = cells_across_caps(out, res.caps);
  if (rep["cells_across"].contains("narrowest")) {
    const auto& n = rep["cells_across"]["narrowest"];
    log::info("pulmo-surface: narrowest outlet {} ({:.3g} mm across): {:.1f} cells across; fewest cells across any "
              "cap: {:.1f} ({})",
              n["name"].get<std::string>(), 1e3 * n["diameter_m"].get<double>(), n["cells_across"].get<double>(),
              rep["cells_across"]["fewest"]["cells_across"].get<double>(),
              rep["cells_across"]["fewest"]["name"].get<std::string>());
  }
  rep["quality"] = quality_report(out);
  const auto& q = rep["quality"];
  log::info("pulmo-surface: {} triangles, {} points; volume {:.5g} m^3 (remeshing changed it by {:+.3f} %); "
            "triangle quality min {:.3f} mean {:.3f}",
            out.tris.size(), out.points.size(), volume, 100 * rep["volume_change_by_remeshing_rel"].get<double>(),
            q["quality"]["min"].get<double>(), q["quality"]["mean"].get<double>());
  if (q.contains("target_edge_length") && c.remesh)
    log::info("pulmo-surface: edge length {:.3g} to {:.3g} m (mean {:.3g}) against a target {:.3g} to {:.3g} m; "
              "length/target mean {:.3f}, {:.1f} % within [0.8, 1.33]",
              q["edge_length"]["min"].get<double>(), q["edge_length"]["max"].get<double>(),
              q["edge_length"]["mean"].get<double>(), q["target_edge_length"]["min"].get<double>(),
              q["target_edge_length"]["max"].get<double>(),
              q["edge_length"]["ratio_to_target"]["mean"].get<double>(),
              100 * q["edge_length"]["ratio_to_target"]["fraction_within_0.8_1.33"].get<double>());
  log::info("pulmo-surface: quality histogram (10 bins over [0, 1]): {}",
            fmt::join(q["quality"]["histogram"]["counts"].get<std::vector<long>>(), " "));
}

}  // namespace

SurfaceResult process_surface(vtkPolyData* input, const std::string& file, const SurfaceConfig& c) {
  SurfaceResult res;
  nlohmann::json& rep = res.report;
  rep["unit"] = "m";
  rep["input"] = file;
  MessageUnit mu{1.0, "m", file};
  TriMesh m = read_in_metres(input, file, c, mu, rep);
  const auto input_loops = repair_and_check(m, c, file, mu, rep);
  int inlet_vertex = -1;
  const auto loops = shape_ends(m, input_loops, c, file, mu, inlet_vertex, rep);
  const double capped_volume = cap_ends(m, loops, inlet_vertex, c, mu, res);
  res.mesh = c.remesh ? remesh_capped(m, c, mu, res) : m;
  check_result(res, file, mu);
  report_result(res, c, capped_volume);
  return res;
}

vtkSmartPointer<vtkPolyData> result_polydata(const SurfaceResult& r) {
  auto poly = to_polydata(r.mesh);
  set_cell_tags(poly, r.mesh.tags);
  set_boundary_names(poly, boundary_names_of(r.caps));
  set_length_unit(poly, "m");
  if (r.mesh.has_sizing()) {
    auto h = vtkSmartPointer<vtkDoubleArray>::New();
    h->SetName("TargetEdgeLength");
    h->SetNumberOfTuples(static_cast<vtkIdType>(r.mesh.sizing.size()));
    for (size_t i = 0; i < r.mesh.sizing.size(); ++i) h->SetValue(static_cast<vtkIdType>(i), r.mesh.sizing[i]);
    poly->GetPointData()->AddArray(h);
  }
  return poly;
}

std::string quality_report_path(const std::string& output) {
  std::filesystem::path p(output);
  p.replace_extension("");
  return p.string() + ".quality.json";
}

}  // namespace pulmo::surface
