#include "solver/fsi/mesh/hex_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellType.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "solver/fsi/kernels/q1_hex.hpp"

namespace pulmo::fsi::mesh {

std::string HexMesh::name_of(int tag) const {
  auto it = boundary_names.find(tag);
  return it != boundary_names.end() ? it->second : "tag" + std::to_string(tag);
}

std::vector<int> HexMesh::tags() const {
  std::vector<int> t;
  for (const auto& f : faces) t.push_back(f.tag);
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

int HexMesh::tag_of(const std::string& name_or_number, const std::string& where) const {
  const auto present = tags();
  for (int t : present)
    if (name_of(t) == name_or_number) return t;
  char* end = nullptr;
  const long number = std::strtol(name_or_number.c_str(), &end, 10);
  if (end && *end == '\0' && !name_or_number.empty() &&
      std::find(present.begin(), present.end(), static_cast<int>(number)) != present.end())
    return static_cast<int>(number);
  std::string known;
  for (int t : present) known += fmt::format("{}{} ({})", known.empty() ? "" : ", ", t, name_of(t));
  throw InputError(fmt::format("{}: boundary '{}' is not a tag of the mesh '{}' (its tags: {})", where,
                               name_or_number, source, known));
}

double min_corner_jacobian(const std::array<Vec3, nodes_per_hex>& x) {
  double m = std::numeric_limits<double>::infinity();
  for (int c = 0; c < nodes_per_hex; ++c) {
    const auto geo = kernels::hex_geometry(x, kernels::hex_corner(c));
    m = std::min(m, geo.det_j);
  }
  return m;
}

NodeCells node_to_cells(const HexMesh& mesh) {
  NodeCells nc;
  nc.offsets.assign(mesh.points.size() + 1, 0);
  for (const auto& h : mesh.hexes)
    for (auto n : h) ++nc.offsets[n + 1];
  for (size_t i = 1; i < nc.offsets.size(); ++i) nc.offsets[i] += nc.offsets[i - 1];
  nc.cells.resize(nc.offsets.back());
  std::vector<GlobalIndex> fill(nc.offsets.begin(), nc.offsets.end() - 1);
  for (GlobalIndex c = 0; c < mesh.n_cells(); ++c)
    for (auto n : mesh.hexes[c]) nc.cells[fill[n]++] = c;
  return nc;
}

std::array<double, 6> bounding_box(const HexMesh& mesh) {
  std::array<double, 6> b{1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  for (const auto& p : mesh.points)
    for (int d = 0; d < 3; ++d) {
      b[2 * d] = std::min(b[2 * d], p[d]);
      b[2 * d + 1] = std::max(b[2 * d + 1], p[d]);
    }
  return b;
}

namespace {

// A boundary quad must be a face of the hexahedron that shares its four nodes.
GlobalIndex find_bounding_cell(const HexMesh& mesh, const NodeCells& nc, const BoundaryFace& f) {
  for (GlobalIndex k = nc.offsets[f.nodes[0]]; k < nc.offsets[f.nodes[0] + 1]; ++k) {
    const auto c = nc.cells[k];
    const auto& h = mesh.hexes[c];
    bool all = true;
    for (auto n : f.nodes) all = all && std::find(h.begin(), h.end(), n) != h.end();
    if (all) return c;
  }
  return -1;
}

void orient_outwards(const HexMesh& mesh, BoundaryFace& f) {
  Vec3 centre = Vec3::Zero(), face_centre = Vec3::Zero();
  for (auto n : mesh.hexes[f.cell]) centre += mesh.points[n] / 8.0;
  for (auto n : f.nodes) face_centre += mesh.points[n] / 4.0;
  const Vec3 normal = (mesh.points[f.nodes[2]] - mesh.points[f.nodes[0]])
                          .cross(mesh.points[f.nodes[3]] - mesh.points[f.nodes[1]]);
  if (normal.dot(face_centre - centre) < 0) std::swap(f.nodes[1], f.nodes[3]);
}

}  // namespace

void check_and_orient(HexMesh& mesh) {
  const std::string& file = mesh.source;
  require_input(!mesh.hexes.empty(), fmt::format("{}: the mesh has no hexahedra", file));
  require_input(!mesh.faces.empty(),
                fmt::format("{}: the mesh has no tagged boundary quadrilaterals (CellEntityIds >= 1)", file));
  for (const auto& p : mesh.points)
    require_input(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]),
                  fmt::format("{}: a point coordinate is NaN or infinite", file));
  const auto box = bounding_box(mesh);
  const double diagonal = std::hypot(box[1] - box[0], box[3] - box[2], box[5] - box[4]);
  // A pulmonary artery spans centimetres: a diagonal of tens or hundreds means millimetres.
  require_input(diagonal > 1e-3 && diagonal < 2.0,
                fmt::format("{}: the mesh spans {:.4g} (bounding-box diagonal) which is not a plausible "
                            "artery size in metres (1 mm to 2 m); is it in millimetres? convert it to "
                            "metres (LengthUnit = m)",
                            file, diagonal));
  for (GlobalIndex c = 0; c < mesh.n_cells(); ++c) {
    std::array<Vec3, nodes_per_hex> x;
    for (int a = 0; a < nodes_per_hex; ++a) x[a] = mesh.points[mesh.hexes[c][a]];
    const double j = min_corner_jacobian(x);
    require_input(j > 0, fmt::format("{}: hexahedron {} is inverted or degenerate (corner Jacobian {:.3g} "
                                     "m^3 <= 0; VTK_HEXAHEDRON node order expected)",
                                     file, c, j));
  }
  const auto nc = node_to_cells(mesh);
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    auto& f = mesh.faces[i];
    f.cell = find_bounding_cell(mesh, nc, f);
    require_input(f.cell >= 0, fmt::format("{}: boundary quadrilateral {} (tag {}) is not a face of any "
                                           "hexahedron",
                                           file, i, f.tag));
    orient_outwards(mesh, f);
  }
}

HexMesh read_hex_mesh(const std::string& path) {
  auto grid = read_volume_mesh(path);
  HexMesh mesh;
  mesh.source = path;
  const auto unit = length_unit_of(grid);
  require_input(!unit || *unit == "m",
                fmt::format("{}: LengthUnit is '{}' but pulmo-fsi needs metres (convert the mesh; Pulmo's "
                            "meshing stages write metres)",
                            path, unit ? *unit : ""));
  const auto tags = read_cell_tags(grid, path);
  mesh.boundary_names = read_boundary_names(grid);
  const vtkIdType np = grid->GetNumberOfPoints();
  mesh.points.resize(np);
  for (vtkIdType i = 0; i < np; ++i) {
    double p[3];
    grid->GetPoint(i, p);
    mesh.points[i] = Vec3(p[0], p[1], p[2]);
  }
  long tets = 0, others = 0;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    const int type = grid->GetCellType(c);
    grid->GetCellPoints(c, ids);
    if (type == VTK_HEXAHEDRON && tags[c] == tag_volume) {
      std::array<GlobalIndex, nodes_per_hex> h;
      for (int a = 0; a < nodes_per_hex; ++a) h[a] = ids->GetId(a);
      mesh.hexes.push_back(h);
    } else if (type == VTK_QUAD && tags[c] > 0) {
      BoundaryFace f;
      for (int a = 0; a < nodes_per_quad; ++a) f.nodes[a] = ids->GetId(a);
      f.tag = tags[c];
      mesh.faces.push_back(f);
    } else if (type == VTK_TETRA || type == VTK_TRIANGLE) {
      ++tets;
    } else {
      ++others;
    }
  }
  require_input(tets == 0, fmt::format("{}: the mesh has {} tetrahedra or triangles; pulmo-fsi needs "
                                       "hexahedra (run pulmo-tet2hex on a tetrahedral mesh)",
                                       path, tets));
  require_input(others == 0, fmt::format("{}: {} cells are neither hexahedra tagged 0 nor boundary "
                                         "quadrilaterals tagged >= 1",
                                         path, others));
  check_and_orient(mesh);
  return mesh;
}

std::vector<double> shortest_edge_at_nodes(const HexMesh& mesh) {
  // The 12 edges of a VTK_HEXAHEDRON: the bottom and top quads, then the four uprights.
  static constexpr int edges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  std::vector<double> h(mesh.points.size(), std::numeric_limits<double>::infinity());
  for (const auto& hex : mesh.hexes)
    for (const auto& e : edges) {
      const GlobalIndex a = hex[e[0]], b = hex[e[1]];
      const double length = (mesh.points[a] - mesh.points[b]).norm();
      h[a] = std::min(h[a], length);
      h[b] = std::min(h[b], length);
    }
  return h;
}

}  // namespace pulmo::fsi::mesh
