// The numbers of thesis Table 3.1 (cells, Q1-Q1 degrees of freedom, cell diameters) and the
// validity checks behind them; the Gmsh 2.2 writer for lifex / deal.II users.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"
#include "pipeline/tags.hpp"
#include "preprocess/tet2hex/tet2hex.hpp"

namespace pulmo::tet2hex {
namespace {

// The three edges at each corner of a VTK hexahedron, ordered so that their triple product
// is positive for a valid cell (verdict's convention).
constexpr int kCornerEdges[8][3] = {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7},
                                    {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}};

double distance(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

// Volume of a hexahedron with planar faces (the split's are): 24 tetrahedra from the cell
// centre to each face's centre and edges, exact for planar faces.
double hex_volume(const double x[8][3]) {
  static constexpr int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                      {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  double c[3] = {0, 0, 0};
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) c[k] += x[i][k] / 8.0;
  double vol = 0;
  for (const auto& f : faces) {
    double fc[3] = {0, 0, 0};
    for (int i : f)
      for (int k = 0; k < 3; ++k) fc[k] += x[i][k] / 4.0;
    for (int e = 0; e < 4; ++e) {
      const double* p = x[f[e]];
      const double* q = x[f[(e + 1) % 4]];
      double u[3], v[3], w[3];
      // Faces listed with outward normals: (c, fc, p, q) is positive.
      for (int k = 0; k < 3; ++k) u[k] = fc[k] - c[k], v[k] = p[k] - c[k], w[k] = q[k] - c[k];
      vol += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
              u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
    }
  }
  return vol;
}

double quad_area(const double x[4][3]) {
  // Half the cross product of the diagonals: exact for a planar quadrilateral.
  double d1[3], d2[3];
  for (int k = 0; k < 3; ++k) d1[k] = x[2][k] - x[0][k], d2[k] = x[3][k] - x[1][k];
  const double cx = d1[1] * d2[2] - d1[2] * d2[1], cy = d1[2] * d2[0] - d1[0] * d2[2],
               cz = d1[0] * d2[1] - d1[1] * d2[0];
  return 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
}

}  // namespace

void declare_parameters(Parameters& p) {
  p.boolean("output/cell_diameter_array", false,
            "add a cell array CellDiameter [m] (largest vertex distance) to the mesh, for ParaView")
      .selection("gmsh/length_unit", "m", {"m", "mm"},
                 "length unit of the coordinates in the optional Gmsh .msh export");
}

double min_corner_scaled_jacobian(const double x[8][3], double* min_determinant) {
  double lo = 1.0, lo_det = INFINITY;
  for (int c = 0; c < 8; ++c) {
    double e[3][3], len[3];
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) e[j][k] = x[kCornerEdges[c][j]][k] - x[c][k];
      len[j] = std::sqrt(e[j][0] * e[j][0] + e[j][1] * e[j][1] + e[j][2] * e[j][2]);
    }
    const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                       e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                       e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
    lo_det = std::min(lo_det, det);
    const double scale = len[0] * len[1] * len[2];
    lo = std::min(lo, scale > 0 ? det / scale : -1.0);
  }
  if (min_determinant) *min_determinant = lo_det;
  return lo;
}

double cell_diameter(vtkUnstructuredGrid* grid, long cell) {
  auto ids = vtkSmartPointer<vtkIdList>::New();
  grid->GetCellPoints(cell, ids);
  double d = 0;
  for (vtkIdType i = 0; i < ids->GetNumberOfIds(); ++i) {
    double p[3];
    grid->GetPoint(ids->GetId(i), p);
    for (vtkIdType j = i + 1; j < ids->GetNumberOfIds(); ++j) {
      double q[3];
      grid->GetPoint(ids->GetId(j), q);
      d = std::max(d, distance(p, q));
    }
  }
  return d;
}

void add_cell_diameter_array(vtkUnstructuredGrid* hex) {
  auto arr = vtkSmartPointer<vtkDoubleArray>::New();
  arr->SetName("CellDiameter");
  arr->SetNumberOfValues(hex->GetNumberOfCells());
  for (vtkIdType c = 0; c < hex->GetNumberOfCells(); ++c)
    arr->SetValue(c, hex->GetCellType(c) == VTK_HEXAHEDRON ? cell_diameter(hex, c) : 0.0);
  hex->GetCellData()->AddArray(arr);
}

MeshStatistics compute_statistics(vtkUnstructuredGrid* hex) {
  MeshStatistics s;
  const std::vector<int> tags = read_cell_tags(hex, "hexahedral mesh");
  std::vector<char> used(static_cast<size_t>(hex->GetNumberOfPoints()), 0);
  auto ids = vtkSmartPointer<vtkIdList>::New();
  s.diameter_min = INFINITY, s.min_scaled_jacobian = INFINITY, s.min_corner_jacobian = INFINITY;
  double diameter_sum = 0;
  long bad = 0, first_bad = -1;
  for (vtkIdType c = 0; c < hex->GetNumberOfCells(); ++c) {
    hex->GetCellPoints(c, ids);
    const int type = hex->GetCellType(c);
    if (type == VTK_HEXAHEDRON) {
      double x[8][3];
      for (int k = 0; k < 8; ++k) {
        hex->GetPoint(ids->GetId(k), x[k]);
        used[ids->GetId(k)] = 1;
      }
      double det = 0;
      const double sj = min_corner_scaled_jacobian(x, &det);
      if (!(det > 0)) bad++, first_bad = first_bad < 0 ? c : first_bad;
      s.min_scaled_jacobian = std::min(s.min_scaled_jacobian, sj);
      s.min_corner_jacobian = std::min(s.min_corner_jacobian, det);
      const double d = cell_diameter(hex, c);
      s.diameter_min = std::min(s.diameter_min, d), s.diameter_max = std::max(s.diameter_max, d);
      diameter_sum += d;
      s.volume += hex_volume(x);
      s.hexahedra++;
    } else if (type == VTK_QUAD) {
      double x[4][3];
      for (int k = 0; k < 4; ++k) hex->GetPoint(ids->GetId(k), x[k]);
      s.boundary_area[tags[c]] += quad_area(x);
      s.boundary_quads_per_tag[tags[c]]++;
      s.boundary_quads++;
    }
  }
  require_internal(s.hexahedra > 0, "compute_statistics: no hexahedra");
  require_internal(bad == 0, fmt::format("{} hexahedra have a corner with a non-positive Jacobian "
                                         "(first: cell {})", bad, first_bad));
  s.points = std::count(used.begin(), used.end(), 1);
  s.dofs_q1q1 = 4 * s.points;
  s.diameter_mean = diameter_sum / static_cast<double>(s.hexahedra);
  return s;
}

nlohmann::json statistics_json(const MeshStatistics& s) {
  nlohmann::json area = nlohmann::json::object(), quads = nlohmann::json::object();
  for (const auto& [tag, a] : s.boundary_area) area[std::to_string(tag)] = a;
  for (const auto& [tag, n] : s.boundary_quads_per_tag) quads[std::to_string(tag)] = n;
  return {{"unit", "SI"},
          {"active_cells", s.hexahedra},
          {"boundary_quads", s.boundary_quads},
          {"points", s.points},
          {"dofs_q1_q1", s.dofs_q1q1},
          {"cell_diameter_max_m", s.diameter_max},
          {"cell_diameter_min_m", s.diameter_min},
          {"cell_diameter_mean_m", s.diameter_mean},
          {"min_scaled_jacobian", s.min_scaled_jacobian},
          {"min_corner_jacobian_m3", s.min_corner_jacobian},
          {"volume_m3", s.volume},
          {"boundary_area_m2", area},
          {"boundary_quads_per_tag", quads}};
}

Table statistics_table(const MeshStatistics& s) {
  std::vector<std::string> columns = {"active_cells", "boundary_quads", "points", "dofs_q1_q1",
                                      "cell_diameter_max", "cell_diameter_min",
                                      "cell_diameter_mean", "min_scaled_jacobian", "volume"};
  std::vector<double> row = {double(s.hexahedra), double(s.boundary_quads), double(s.points),
                             double(s.dofs_q1q1), s.diameter_max, s.diameter_min,
                             s.diameter_mean, s.min_scaled_jacobian, s.volume};
  for (const auto& [tag, a] : s.boundary_area) {
    columns.push_back(fmt::format("area_{}", tag));
    row.push_back(a);
  }
  Table t(columns);
  t.add_row(row);
  return t;
}

std::string statistics_text(const MeshStatistics& s) {
  return fmt::format(
      "hexahedral mesh (thesis Table 3.1):\n"
      "  number of degrees of freedom (Q1-Q1) {}\n"
      "  number of active cells               {}\n"
      "  maximum cell diameter [m]            {:.6g}\n"
      "  minimum cell diameter [m]            {:.6g}\n"
      "  average cell diameter [m]            {:.6g}\n"
      "  minimum scaled Jacobian              {:.4f}\n"
      "  points {}, boundary quadrilaterals {}, volume {:.6g} m^3",
      s.dofs_q1q1, s.hexahedra, s.diameter_max, s.diameter_min, s.diameter_mean,
      s.min_scaled_jacobian, s.points, s.boundary_quads, s.volume);
}

void write_gmsh22(vtkUnstructuredGrid* hex, const std::string& path, double scale) {
  const std::vector<int> tags = read_cell_tags(hex, path);
  const auto names = read_boundary_names(hex);
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path());
    if (!out) throw InputError(fmt::format("cannot write '{}'", path));
    out << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
    std::map<int, std::string> physical;
    physical[tag_volume] = "volume";
    for (int t : tags) {
      if (t == tag_volume) continue;
      physical[t] = names.count(t) ? names.at(t) : fmt::format("boundary_{}", t);
    }
    out << "$PhysicalNames\n" << physical.size() << "\n";
    for (const auto& [t, name] : physical) out << (t == tag_volume ? 3 : 2) << " " << t << " \"" << name << "\"\n";
    out << "$EndPhysicalNames\n$Nodes\n" << hex->GetNumberOfPoints() << "\n";
    char buffer[128];
    for (vtkIdType i = 0; i < hex->GetNumberOfPoints(); ++i) {
      double p[3];
      hex->GetPoint(i, p);
      std::snprintf(buffer, sizeof buffer, "%lld %.17g %.17g %.17g\n", static_cast<long long>(i + 1),
                    p[0] * scale, p[1] * scale, p[2] * scale);
      out << buffer;
    }
    out << "$EndNodes\n$Elements\n";
    long count = 0;
    for (vtkIdType c = 0; c < hex->GetNumberOfCells(); ++c) {
      const int type = hex->GetCellType(c);
      if (type == VTK_HEXAHEDRON || type == VTK_QUAD) count++;
    }
    out << count << "\n";
    auto ids = vtkSmartPointer<vtkIdList>::New();
    long number = 0;
    // Gmsh's hexahedron (5) and quadrilateral (3) number their corners as VTK does.
    for (vtkIdType c = 0; c < hex->GetNumberOfCells(); ++c) {
      const int type = hex->GetCellType(c);
      if (type != VTK_HEXAHEDRON && type != VTK_QUAD) continue;
      hex->GetCellPoints(c, ids);
      out << ++number << " " << (type == VTK_HEXAHEDRON ? 5 : 3) << " 2 " << tags[c] << " " << tags[c];
      for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) out << " " << ids->GetId(k) + 1;
      out << "\n";
    }
    out << "$EndElements\n";
    if (!out) throw InputError(fmt::format("cannot write '{}' (disk full?)", path));
  }
  file.commit();
}

}  // namespace pulmo::tet2hex
