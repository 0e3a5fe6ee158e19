#include "support/pipe_mesh.hpp"

#include <cmath>
#include <map>

#include <vtkCellType.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"

namespace pulmo::fsi::testing {
namespace {

struct Section {
  std::vector<Eigen::Vector2d> points;
  std::vector<std::array<int, 4>> quads;         // counter-clockwise
  std::vector<std::array<int, 2>> rim_edges;     // on the circle
};

Section make_section(const PipeSpec& s) {
  Section sec;
  std::map<std::pair<long, long>, int> index;
  auto node = [&](const Eigen::Vector2d& p) {
    const auto key = std::make_pair(std::lround(p[0] * 1e9 / s.radius), std::lround(p[1] * 1e9 / s.radius));
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const int id = static_cast<int>(sec.points.size());
    sec.points.push_back(p);
    index.emplace(key, id);
    return id;
  };
  const int n = s.core, m = s.ring;
  const double c = s.core_fraction * s.radius;
  // Core.
  std::vector<std::vector<int>> core(n + 1, std::vector<int>(n + 1));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) core[i][j] = node({-c + 2 * c * i / n, -c + 2 * c * j / n});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) sec.quads.push_back({core[i][j], core[i + 1][j], core[i + 1][j + 1], core[i][j + 1]});
  // Ring blocks: side k spans angles theta_k - 45 .. theta_k + 45 degrees.
  for (int k = 0; k < 4; ++k) {
    const double th0 = M_PI / 2 * k;
    const Eigen::Matrix2d rot = (Eigen::Matrix2d() << std::cos(th0), -std::sin(th0), std::sin(th0), std::cos(th0)).finished();
    std::vector<std::vector<int>> ids(n + 1, std::vector<int>(m + 1));
    for (int a = 0; a <= n; ++a) {
      const Eigen::Vector2d inner = rot * Eigen::Vector2d(c, -c + 2 * c * a / n);
      const double th = th0 - M_PI / 4 + M_PI / 2 * a / n;
      const Eigen::Vector2d outer(s.radius * std::cos(th), s.radius * std::sin(th));
      for (int r = 0; r <= m; ++r) ids[a][r] = node(inner + (outer - inner) * (static_cast<double>(r) / m));
    }
    for (int a = 0; a < n; ++a) {
      for (int r = 0; r < m; ++r) sec.quads.push_back({ids[a][r], ids[a][r + 1], ids[a + 1][r + 1], ids[a + 1][r]});
      sec.rim_edges.push_back({ids[a][m], ids[a + 1][m]});
    }
  }
  return sec;
}

}  // namespace

mesh::HexMesh make_pipe(const PipeSpec& s) {
  const Section sec = make_section(s);
  mesh::HexMesh mesh;
  mesh.source = "pipe (test)";
  const long np = static_cast<long>(sec.points.size());
  for (int l = 0; l <= s.layers; ++l)
    for (const auto& p : sec.points) mesh.points.push_back(Vec3(p[0], p[1], s.length * l / s.layers));
  auto id = [&](int layer, int p) { return static_cast<GlobalIndex>(layer) * np + p; };
  for (int l = 0; l < s.layers; ++l)
    for (const auto& q : sec.quads)
      mesh.hexes.push_back({id(l, q[0]), id(l, q[1]), id(l, q[2]), id(l, q[3]), id(l + 1, q[0]), id(l + 1, q[1]),
                            id(l + 1, q[2]), id(l + 1, q[3])});
  for (const auto& q : sec.quads) {
    mesh.faces.push_back({{id(0, q[0]), id(0, q[3]), id(0, q[2]), id(0, q[1])}, 2, -1});
    mesh.faces.push_back({{id(s.layers, q[0]), id(s.layers, q[1]), id(s.layers, q[2]), id(s.layers, q[3])}, 3, -1});
  }
  for (int l = 0; l < s.layers; ++l)
    for (const auto& e : sec.rim_edges)
      mesh.faces.push_back({{id(l, e[0]), id(l, e[1]), id(l + 1, e[1]), id(l + 1, e[0])}, 1, -1});
  mesh.boundary_names = {{1, "wall"}, {2, "inlet"}, {3, "outlet"}};
  mesh::check_and_orient(mesh);
  return mesh;
}

void write_vtu(const mesh::HexMesh& mesh, const std::string& path, const std::string& length_unit, double scale) {
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  for (const auto& p : mesh.points) pts->InsertNextPoint(scale * p[0], scale * p[1], scale * p[2]);
  grid->SetPoints(pts);
  std::vector<int> tags;
  for (const auto& h : mesh.hexes) {
    vtkIdType ids[8];
    for (int a = 0; a < 8; ++a) ids[a] = h[a];
    grid->InsertNextCell(VTK_HEXAHEDRON, 8, ids);
    tags.push_back(0);
  }
  for (const auto& f : mesh.faces) {
    vtkIdType ids[4];
    for (int a = 0; a < 4; ++a) ids[a] = f.nodes[a];
    grid->InsertNextCell(VTK_QUAD, 4, ids);
    tags.push_back(f.tag);
  }
  set_cell_tags(grid, tags);
  set_boundary_names(grid, mesh.boundary_names);
  set_length_unit(grid, length_unit);
  write_volume_mesh(grid, path);
}

namespace {
PipeSpec pipe_10_by_40_mm(int core, int ring, int layers) {
  PipeSpec s;
  s.radius = 0.01;
  s.length = 0.04;
  s.core = core;
  s.ring = ring;
  s.layers = layers;
  return s;
}
}  // namespace

PipeSpec valve_test_pipe() { return pipe_10_by_40_mm(4, 2, 16); }

mesh::HexMesh outlet_test_pipe() { return make_pipe(pipe_10_by_40_mm(8, 3, 12)); }

}  // namespace pulmo::fsi::testing
