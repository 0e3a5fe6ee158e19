#include "postprocess/post/run_folder.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStaticPointLocator.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLUtilities.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/xdmf.hpp"

namespace fs = std::filesystem;

namespace pulmo::post {
namespace {

std::vector<vtkXMLDataElement*> children_named(vtkXMLDataElement* e, const std::string& name) {
  std::vector<vtkXMLDataElement*> out;
  for (int i = 0; i < e->GetNumberOfNestedElements(); ++i) {
    vtkXMLDataElement* c = e->GetNestedElement(i);
    if (c->GetName() && name == c->GetName()) out.push_back(c);
  }
  return out;
}

std::string trimmed(const char* s) {
  std::string t = s ? s : "";
  const auto a = t.find_first_not_of(" \t\r\n");
  const auto b = t.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : t.substr(a, b - a + 1);
}

// "fields-000012.h5:/velocity" -> "fields-000012.h5"
std::string file_of_data_item(vtkXMLDataElement* item) {
  const std::string text = trimmed(item->GetCharacterData());
  return text.substr(0, text.find(':'));
}

long index_of_step_file(const std::string& name, const std::string& where) {
  const auto dash = name.rfind('-'), dot = name.rfind(".h5");
  try {
    if (dash != std::string::npos && dot != std::string::npos && dot > dash + 1)
      return std::stol(name.substr(dash + 1, dot - dash - 1));
  } catch (const std::exception&) {
  }
  throw InputError(fmt::format("{}: step file name '{}' is not <name>-NNNNNN.h5", where, name));
}

}  // namespace

RunFolder::RunFolder(const std::string& folder) : folder_(fs::absolute(folder).lexically_normal().string()) {
  require_input(fs::is_directory(folder_), fmt::format("run folder '{}' does not exist", folder));
  while (folder_.size() > 1 && folder_.back() == '/') folder_.pop_back();
  parse_index();
  read_mesh();
}

void RunFolder::parse_index() {
  const std::string index = file("fields.xdmf");
  require_readable_file(index, "XDMF index of the run folder");
  vtkSmartPointer<vtkXMLDataElement> root;
  root.TakeReference(vtkXMLUtilities::ReadElementFromFile(index.c_str()));
  require_input(root && root->GetName() && std::string(root->GetName()) == "Xdmf",
                fmt::format("'{}' is not an XDMF file", index));
  auto domains = children_named(root, "Domain");
  require_input(!domains.empty(), fmt::format("'{}' has no <Domain>", index));
  auto series = children_named(domains[0], "Grid");
  require_input(!series.empty(), fmt::format("'{}' has no time series <Grid>", index));
  for (vtkXMLDataElement* grid : children_named(series[0], "Grid")) {
    RunStep step;
    auto times = children_named(grid, "Time");
    require_input(!times.empty() && times[0]->GetAttribute("Value"),
                  fmt::format("'{}': a step <Grid> has no <Time Value=...>", index));
    step.t = std::stod(times[0]->GetAttribute("Value"));
    auto topo = children_named(grid, "Topology");
    require_input(!topo.empty() && topo[0]->GetAttribute("TopologyType") &&
                      std::string(topo[0]->GetAttribute("TopologyType")) == "Hexahedron",
                  fmt::format("'{}': pulmo-post reads hexahedral runs only (Topology is not Hexahedron)", index));
    std::string step_file;
    for (vtkXMLDataElement* attr : children_named(grid, "Attribute")) {
      auto items = children_named(attr, "DataItem");
      if (items.empty() || !attr->GetAttribute("Name")) continue;
      step.fields.push_back(attr->GetAttribute("Name"));
      step_file = file_of_data_item(items[0]);
    }
    require_input(!step_file.empty(), fmt::format("'{}': the step at t = {} lists no fields", index, step.t));
    step.index = index_of_step_file(step_file, index);
    step.file = file(step_file);
    require_input(fs::exists(step.file),
                  fmt::format("run folder '{}': step file '{}' (t = {} s) listed in fields.xdmf is missing",
                              folder_, step_file, step.t));
    for (const char* needed : {"velocity", "pressure"})
      require_input(std::find(step.fields.begin(), step.fields.end(), needed) != step.fields.end(),
                    fmt::format("'{}': the step at t = {} s has no '{}' field", index, step.t, needed));
    steps_.push_back(std::move(step));
  }
  require_input(!steps_.empty(), fmt::format("'{}' lists no output steps", index));
  for (size_t i = 1; i < steps_.size(); ++i)
    require_input(steps_[i].t > steps_[i - 1].t,
                  fmt::format("'{}': step times are not increasing (t = {} after {})", index, steps_[i].t,
                              steps_[i - 1].t));
}

void RunFolder::read_mesh() {
  const std::string mesh = file("fields-mesh.h5");
  std::vector<unsigned long long> pdims, cdims;
  points_ = h5_read_doubles(mesh, "/points", &pdims);
  const auto cells = h5_read_doubles(mesh, "/cells", &cdims);
  require_input(pdims.size() == 2 && pdims[1] == 3, fmt::format("'{}': /points is not N x 3", mesh));
  require_input(cdims.size() == 2 && cdims[1] == 8, fmt::format("'{}': /cells is not M x 8 (hexahedra)", mesh));
  const auto n = static_cast<long long>(pdims[0]);
  hexes_.resize(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    hexes_[i] = static_cast<long long>(std::llround(cells[i]));
    require_input(hexes_[i] >= 0 && hexes_[i] < n,
                  fmt::format("'{}': /cells refers to point {} of {}", mesh, hexes_[i], n));
  }
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(n);
  for (long long i = 0; i < n; ++i) pts->SetPoint(i, &points_[3 * i]);
  auto conn = vtkSmartPointer<vtkCellArray>::New();
  conn->AllocateExact(static_cast<vtkIdType>(n_cells()), static_cast<vtkIdType>(hexes_.size()));
  vtkIdType ids[8];
  for (size_t c = 0; c < n_cells(); ++c) {
    for (int k = 0; k < 8; ++k) ids[k] = static_cast<vtkIdType>(hexes_[8 * c + k]);
    conn->InsertNextCell(8, ids);
  }
  grid_ = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid_->SetPoints(pts);
  grid_->SetCells(VTK_HEXAHEDRON, conn);
}

StepFields RunFolder::read_fields(size_t step) const {
  const RunStep& s = steps_.at(step);
  StepFields f;
  std::vector<unsigned long long> dims;
  f.velocity = h5_read_doubles(s.file, "/velocity", &dims);
  require_input(dims.size() == 2 && dims[0] == n_points() && dims[1] == 3,
                fmt::format("'{}': /velocity is not {} x 3", s.file, n_points()));
  f.pressure = h5_read_doubles(s.file, "/pressure", &dims);
  require_input(f.pressure.size() == n_points(), fmt::format("'{}': /pressure is not {} x 1", s.file, n_points()));
  if (std::find(s.fields.begin(), s.fields.end(), "phi") != s.fields.end()) {
    f.phi = h5_read_doubles(s.file, "/phi", &dims);
    if (f.phi.size() != n_points()) f.phi.clear();
  }
  for (double v : f.velocity)
    if (!std::isfinite(v)) throw InputError(fmt::format("'{}': velocity holds NaN or Inf", s.file));
  for (double v : f.pressure)
    if (!std::isfinite(v)) throw InputError(fmt::format("'{}': pressure holds NaN or Inf", s.file));
  return f;
}

vtkSmartPointer<vtkDoubleArray> point_array(const std::string& name, int comps, const std::vector<double>& v) {
  auto a = vtkSmartPointer<vtkDoubleArray>::New();
  a->SetName(name.c_str());
  a->SetNumberOfComponents(comps);
  a->SetNumberOfTuples(static_cast<vtkIdType>(v.size() / comps));
  std::copy(v.begin(), v.end(), a->GetPointer(0));
  return a;
}

vtkSmartPointer<vtkUnstructuredGrid> RunFolder::read_step(size_t step) const {
  const StepFields f = read_fields(step);
  auto g = vtkSmartPointer<vtkUnstructuredGrid>::New();
  g->ShallowCopy(grid_);
  g->GetPointData()->AddArray(point_array("velocity", 3, f.velocity));
  g->GetPointData()->AddArray(point_array("pressure", 1, f.pressure));
  if (!f.phi.empty()) g->GetPointData()->AddArray(point_array("phi", 1, f.phi));
  return g;
}

std::vector<std::string> RunFolder::valve_files(size_t step) const {
  const long index = steps_.at(step).index;
  const std::string one = file(fmt::format("valve-{:06d}.vtp", index));
  if (fs::exists(one)) return {one};
  std::vector<std::string> several;  // valveK-NNNNNN.vtp, K = 0, 1, ... (several valves)
  for (int k = 0;; ++k) {
    const std::string v = file(fmt::format("valve{}-{:06d}.vtp", k, index));
    if (!fs::exists(v)) break;
    several.push_back(v);
  }
  return several;
}

std::string RunFolder::valve_file(size_t step) const {
  const auto v = valve_files(step);
  return v.empty() ? "" : v.front();
}

std::vector<int> BoundaryFaces::tag_set() const {
  std::vector<int> t = tags;
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

std::string BoundaryFaces::name(int tag) const {
  auto it = names.find(tag);
  return it != names.end() ? it->second : fmt::format("tag{}", tag);
}

namespace {
struct FaceKey {
  std::array<long long, 4> ids;
  bool operator==(const FaceKey& o) const { return ids == o.ids; }
};
struct FaceHash {
  size_t operator()(const FaceKey& k) const {
    size_t h = 0;
    for (long long v : k.ids) h = h * 1000003u ^ std::hash<long long>()(v);
    return h;
  }
};
FaceKey key_of(std::array<long long, 4> ids) {
  std::sort(ids.begin(), ids.end());
  return {ids};
}
// VTK hexahedron faces (vtkHexahedron's table).
constexpr int hex_faces[6][4] = {{0, 4, 7, 3}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}, {0, 3, 2, 1}, {4, 5, 6, 7}};

std::array<double, 3> sub(const double* a, const double* b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// Run point id of each mesh-file point: the identity when the coordinates agree in order,
// else the coincident run point (InputError when a point has none).
std::vector<long long> match_points(vtkUnstructuredGrid* mesh, const std::string& mesh_file, const RunFolder& run) {
  const auto n = static_cast<vtkIdType>(run.n_points());
  double scale = 1e-3, worst = 0;
  for (vtkIdType i = 0; i < n; ++i) {
    double x[3];
    mesh->GetPoint(i, x);
    for (int k = 0; k < 3; ++k) {
      scale = std::max(scale, std::abs(x[k]));
      worst = std::max(worst, std::abs(x[k] - run.points()[3 * i + k]));
    }
  }
  const double tol = 1e-9 * scale;
  std::vector<long long> id(static_cast<size_t>(n));
  if (worst <= tol) {
    for (vtkIdType i = 0; i < n; ++i) id[i] = i;
    return id;
  }
  log::info("{}: its point order differs from the run's; matching points by coordinates", mesh_file);
  auto pts = vtkSmartPointer<vtkPolyData>::New();
  pts->SetPoints(run.grid()->GetPoints());
  auto locator = vtkSmartPointer<vtkStaticPointLocator>::New();
  locator->SetDataSet(pts);
  locator->BuildLocator();
  std::vector<char> taken(static_cast<size_t>(n), 0);
  for (vtkIdType i = 0; i < n; ++i) {
    double x[3], y[3];
    mesh->GetPoint(i, x);
    const vtkIdType j = locator->FindClosestPoint(x);
    run.grid()->GetPoint(j, y);
    const double d = std::sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
    require_input(j >= 0 && d <= 10 * tol && !taken[j],
                  fmt::format("'{}': point {} ({:.6g}, {:.6g}, {:.6g}) m is no point of the run's mesh: --mesh must be "
                              "the mesh the solver read",
                              mesh_file, i, x[0], x[1], x[2]));
    taken[j] = 1;
    id[i] = j;
  }
  return id;
}
}  // namespace

BoundaryFaces read_boundary_faces(const std::string& mesh_file, const RunFolder& run) {
  auto mesh = read_volume_mesh(mesh_file);
  const auto n = static_cast<vtkIdType>(run.n_points());
  require_input(mesh->GetNumberOfPoints() == n,
                fmt::format("'{}' has {} points but the run's fields-mesh.h5 has {}: pass the mesh the solver read",
                            mesh_file, mesh->GetNumberOfPoints(), n));
  // The run's points should be the mesh file's points in the same order (pipeline/
  // README.md). A run written in another order (e.g. a partitioned solver numbering its
  // points rank by rank) is matched by coordinates instead.
  const std::vector<long long> run_id = match_points(mesh, mesh_file, run);
  const auto tags = read_cell_tags(mesh, mesh_file);
  BoundaryFaces b;
  b.names = read_boundary_names(mesh);
  std::unordered_map<FaceKey, size_t, FaceHash> index;
  for (vtkIdType c = 0; c < mesh->GetNumberOfCells(); ++c) {
    if (tags[c] <= 0) continue;
    require_input(mesh->GetCellType(c) == VTK_QUAD,
                  fmt::format("'{}': boundary cell {} (tag {}) is not a quadrilateral", mesh_file, c, tags[c]));
    const vtkIdType* ids = nullptr;
    vtkIdType np = 0;
    mesh->GetCellPoints(c, np, ids);
    std::array<long long, 4> q{run_id[ids[0]], run_id[ids[1]], run_id[ids[2]], run_id[ids[3]]};
    index.emplace(key_of(q), b.quads.size());
    b.quads.push_back(q);
    b.tags.push_back(tags[c]);
  }
  require_input(!b.quads.empty(), fmt::format("'{}' holds no tagged boundary quadrilaterals", mesh_file));
  b.owner.assign(b.quads.size(), -1);
  const auto& hx = run.hexes();
  const auto& P = run.points();
  for (size_t c = 0; c < run.n_cells(); ++c)
    for (const auto& f : hex_faces) {
      const std::array<long long, 4> q{hx[8 * c + f[0]], hx[8 * c + f[1]], hx[8 * c + f[2]], hx[8 * c + f[3]]};
      auto it = index.find(key_of(q));
      if (it != index.end()) b.owner[it->second] = static_cast<long long>(c);
    }
  for (size_t q = 0; q < b.quads.size(); ++q) {
    require_input(b.owner[q] >= 0, fmt::format("'{}': boundary quad {} is not a face of any hexahedron of the run",
                                               mesh_file, q));
    // Orient outward: the normal must point away from the owning cell's centroid.
    double centre[3] = {0, 0, 0}, fc[3] = {0, 0, 0};
    for (int k = 0; k < 8; ++k)
      for (int d = 0; d < 3; ++d) centre[d] += P[3 * hx[8 * b.owner[q] + k] + d] / 8;
    auto& ids = b.quads[q];
    for (int k = 0; k < 4; ++k)
      for (int d = 0; d < 3; ++d) fc[d] += P[3 * ids[k] + d] / 4;
    const auto d1 = sub(&P[3 * ids[2]], &P[3 * ids[0]]), d2 = sub(&P[3 * ids[3]], &P[3 * ids[1]]);
    const double nrm[3] = {d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]};
    const double out = nrm[0] * (fc[0] - centre[0]) + nrm[1] * (fc[1] - centre[1]) + nrm[2] * (fc[2] - centre[2]);
    if (out < 0) std::swap(ids[1], ids[3]);
  }
  for (int t : b.tag_set())
    if (!b.names.count(t)) b.names[t] = fmt::format("tag{}", t);
  return b;
}

std::string resolve_mesh_file(const std::string& cli_choice, const RunFolder& run) {
  if (!cli_choice.empty()) return cli_choice;
  const std::string prov = run.file("fsi.provenance.json");
  if (fs::exists(prov)) {
    try {
      const auto j = nlohmann::json::parse(read_text_file(prov));
      for (const auto& in : j.value("inputs", nlohmann::json::array())) {
        const std::string p = in.value("path", "");
        if (lowercase_extension(p) == ".vtu" && fs::exists(p)) return p;
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(fmt::format("'{}' is not valid JSON: {}", prov, e.what()));
    }
  }
  throw InputError(fmt::format("run folder '{}': no --mesh given and fsi.provenance.json names no readable .vtu "
                               "input; pass --mesh hex.vtu (the mesh the solver read)",
                               run.folder()));
}

}  // namespace pulmo::post
