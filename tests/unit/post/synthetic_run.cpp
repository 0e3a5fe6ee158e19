#include "synthetic_run.hpp"

#include <mpi.h>

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/xdmf.hpp"

namespace pulmo::post::testing {

PipeMesh make_pipe(const PipeSpec& s) {
  PipeMesh m;
  m.spec = s;
  const int n = s.cells_across, L = s.layers;
  auto id = [&](int i, int j, int k) { return static_cast<long long>(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= L; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const double a = -1 + 2.0 * i / n, b = -1 + 2.0 * j / n;
        m.points.insert(m.points.end(), {s.radius * a * std::sqrt(1 - b * b / 2), s.radius * b * std::sqrt(1 - a * a / 2),
                                         s.length * k / L});
      }
  for (int k = 0; k < L; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.hexes.insert(m.hexes.end(), {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                       id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  auto quad = [&](std::array<long long, 4> q, int tag) {
    m.quads.push_back(q);
    m.tags.push_back(tag);
  };
  for (int k = 0; k < L; ++k)
    for (int t = 0; t < n; ++t) {
      quad({id(t, 0, k), id(t + 1, 0, k), id(t + 1, 0, k + 1), id(t, 0, k + 1)}, 1);
      quad({id(t, n, k), id(t, n, k + 1), id(t + 1, n, k + 1), id(t + 1, n, k)}, 1);
      quad({id(0, t, k), id(0, t, k + 1), id(0, t + 1, k + 1), id(0, t + 1, k)}, 1);
      quad({id(n, t, k), id(n, t + 1, k), id(n, t + 1, k + 1), id(n, t, k + 1)}, 1);
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      quad({id(i, j, 0), id(i, j + 1, 0), id(i + 1, j + 1, 0), id(i + 1, j, 0)}, 2);
      quad({id(i, j, L), id(i + 1, j, L), id(i + 1, j + 1, L), id(i, j + 1, L)}, 2 * i < n ? 3 : 4);
    }
  return m;
}

void write_mesh_vtu(const PipeMesh& m, const std::string& path) {
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  for (size_t i = 0; i < m.points.size() / 3; ++i) pts->InsertNextPoint(&m.points[3 * i]);
  grid->SetPoints(pts);
  std::vector<int> tags;
  vtkIdType ids[8];
  for (size_t c = 0; c < m.hexes.size() / 8; ++c) {
    for (int k = 0; k < 8; ++k) ids[k] = m.hexes[8 * c + k];
    grid->InsertNextCell(VTK_HEXAHEDRON, 8, ids);
    tags.push_back(0);
  }
  for (size_t q = 0; q < m.quads.size(); ++q) {
    for (int k = 0; k < 4; ++k) ids[k] = m.quads[q][k];
    grid->InsertNextCell(VTK_QUAD, 4, ids);
    tags.push_back(m.tags[q]);
  }
  set_cell_tags(grid, tags);
  set_boundary_names(grid, {{1, "wall"}, {2, "inlet"}, {3, "outlet_lpa"}, {4, "outlet_rpa"}});
  set_length_unit(grid, "m");
  write_volume_mesh(grid, path);
}

namespace {
void write_valve_disc(const Disc& disc, const std::string& path) {
  const double radius = disc.radius;
  const auto& n = disc.normal;
  std::array<double, 3> e{1, 0, 0};
  if (std::abs(n[0]) > 0.9) e = {0, 1, 0};
  std::array<double, 3> a{n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};
  const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (double& x : a) x /= la;
  const std::array<double, 3> b{n[1] * a[2] - n[2] * a[1], n[2] * a[0] - n[0] * a[2], n[0] * a[1] - n[1] * a[0]};
  auto at_polar = [&](double rr, double ang) {
    return std::array<double, 3>{disc.centre[0] + rr * (std::cos(ang) * a[0] + std::sin(ang) * b[0]),
                                 disc.centre[1] + rr * (std::cos(ang) * a[1] + std::sin(ang) * b[1]),
                                 disc.centre[2] + rr * (std::cos(ang) * a[2] + std::sin(ang) * b[2])};
  };
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto tris = vtkSmartPointer<vtkCellArray>::New();
  const int rings = 4, sectors = 24;
  pts->InsertNextPoint(disc.centre.data());
  for (int r = 1; r <= rings; ++r)
    for (int s = 0; s < sectors; ++s) pts->InsertNextPoint(at_polar(radius * r / rings, 2 * M_PI * s / sectors).data());
  auto at = [&](int r, int s) { return static_cast<vtkIdType>(r == 0 ? 0 : 1 + (r - 1) * sectors + (s % sectors)); };
  for (int s = 0; s < sectors; ++s) {
    vtkIdType t[3] = {0, at(1, s), at(1, s + 1)};
    tris->InsertNextCell(3, t);
  }
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      vtkIdType t1[3] = {at(r, s), at(r + 1, s), at(r + 1, s + 1)}, t2[3] = {at(r, s), at(r + 1, s + 1), at(r, s + 1)};
      tris->InsertNextCell(3, t1);
      tris->InsertNextCell(3, t2);
    }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetPolys(tris);
  auto normals = vtkSmartPointer<vtkDoubleArray>::New();
  normals->SetName("Normals");
  normals->SetNumberOfComponents(3);
  auto leaflet = vtkSmartPointer<vtkIntArray>::New();
  leaflet->SetName("LeafletId");
  for (vtkIdType p = 0; p < pts->GetNumberOfPoints(); ++p) {
    normals->InsertNextTuple3(n[0], n[1], n[2]);
    double x[3];
    pts->GetPoint(p, x);
    const double u = (x[0] - disc.centre[0]) * a[0] + (x[1] - disc.centre[1]) * a[1] + (x[2] - disc.centre[2]) * a[2];
    const double v = (x[0] - disc.centre[0]) * b[0] + (x[1] - disc.centre[1]) * b[1] + (x[2] - disc.centre[2]) * b[2];
    leaflet->InsertNextValue(static_cast<int>(std::floor((std::atan2(v, u) + M_PI) / (2 * M_PI / 3))) % 3);
  }
  poly->GetPointData()->AddArray(normals);
  poly->GetPointData()->AddArray(leaflet);
  set_length_unit(poly, "m");
  write_surface(poly, path);
}
}  // namespace

void write_run_folder(const PipeMesh& m, const Fields& fields, const RunSpec& spec, const std::string& folder) {
  ensure_directory(folder);
  XdmfWriter writer(MPI_COMM_SELF, folder, "fields");
  writer.write_mesh({m.points, m.hexes, "Hexahedron", 8});
  std::string monitor = "t,c,dc_dt,Q_inlet,p_inlet,krylov_its,step_s,ode_fluid,ode_elastic,ode_mass,ode_rhs\n";
  for (size_t s = 0; s < spec.times.size(); ++s) {
    const double t = spec.times[s];
    XdmfField u{"velocity", 3, false, {}}, p{"pressure", 1, false, {}};
    for (size_t i = 0; i < m.points.size() / 3; ++i) {
      double v[3], pr;
      fields(t, &m.points[3 * i], v, pr);
      u.data.insert(u.data.end(), {v[0], v[1], v[2]});
      p.data.push_back(pr);
    }
    writer.write_step(t, static_cast<long>(s), {u, p});
    if (spec.valve.radius > 0)
      write_valve_disc(spec.valve, fmt::format("{}/valve-{:06d}.vtp", folder, s));
    else if (spec.valve_z >= 0)
      write_valve_disc({{0, 0, spec.valve_z}, {0, 0, 1}, 0.9 * m.spec.radius}, fmt::format("{}/valve-{:06d}.vtp", folder, s));
    const double c = 0.5 * (1 - std::cos(2 * M_PI * t / 0.8));
    monitor += fmt::format("{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},12,0.5,{:.9g},{:.9g},1e-3,{:.9g}\n", t, c,
                           M_PI / 0.8 * std::sin(2 * M_PI * t / 0.8), -1e-4 * c, 2000.0, 0.01 * std::sin(6 * t), -0.005,
                           3 * std::sin(6 * t));
  }
  write_text_file(folder + "/monitor.csv", monitor);
  write_text_file(folder + "/summary.json",
                  "{\"unit\": \"SI\", \"steps\": " + std::to_string(spec.times.size()) +
                      ", \"final_time\": " + fmt::format("{}", spec.times.back()) +
                      ", \"wall_time_s\": 1.5, \"valve_events\": [{\"kind\": \"opening\", \"start\": 0.1783, \"end\": "
                      "0.2426, \"jump_at_start_Pa\": 213.3}, {\"kind\": \"closing\", \"start\": 0.4496, \"end\": 0.492, "
                      "\"jump_at_start_Pa\": -20.0}]}\n");
  write_text_file(folder + "/fsi.used.prm", fmt::format("subsection physics\n  set viscosity = {}\nend\n", spec.viscosity));
  write_text_file(folder + "/fsi.provenance.json",
                  fmt::format("{{\"stage\": \"pulmo-fsi\", \"pulmo_version\": \"synthetic\", \"git_commit\": \"none\", "
                              "\"command_line\": \"synthetic run (tests/unit/post)\", \"inputs\": [{{\"path\": \"{}\", "
                              "\"sha256\": \"\"}}]}}\n",
                              std::filesystem::absolute(spec.mesh_path).string()));
}

PipeMesh read_hex_mesh(const std::string& vtu) {
  auto grid = read_volume_mesh(vtu);
  const auto tags = read_cell_tags(grid, vtu);
  PipeMesh m;
  for (vtkIdType i = 0; i < grid->GetNumberOfPoints(); ++i) {
    double x[3];
    grid->GetPoint(i, x);
    m.points.insert(m.points.end(), {x[0], x[1], x[2]});
  }
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    const vtkIdType* ids = nullptr;
    vtkIdType n = 0;
    grid->GetCellPoints(c, n, ids);
    if (grid->GetCellType(c) == VTK_HEXAHEDRON) {
      for (int k = 0; k < 8; ++k) m.hexes.push_back(ids[k]);
    } else if (grid->GetCellType(c) == VTK_QUAD && tags[c] > 0) {
      m.quads.push_back({ids[0], ids[1], ids[2], ids[3]});
      m.tags.push_back(tags[c]);
    }
  }
  const Disc d = valve_disc_above_inlet(m);
  m.spec.radius = d.radius / 0.9;
  return m;
}

Disc valve_disc_above_inlet(const PipeMesh& m) {
  std::array<double, 3> c{0, 0, 0}, n{0, 0, 0};
  double area = 0;
  for (size_t q = 0; q < m.quads.size(); ++q) {
    if (m.tags[q] != 2) continue;
    const double* p[4];
    for (int k = 0; k < 4; ++k) p[k] = &m.points[3 * m.quads[q][k]];
    const double d1[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double d2[3] = {p[3][0] - p[1][0], p[3][1] - p[1][1], p[3][2] - p[1][2]};
    const double cr[3] = {0.5 * (d1[1] * d2[2] - d1[2] * d2[1]), 0.5 * (d1[2] * d2[0] - d1[0] * d2[2]),
                          0.5 * (d1[0] * d2[1] - d1[1] * d2[0])};
    const double a = std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    for (int d = 0; d < 3; ++d) c[d] += a * (p[0][d] + p[1][d] + p[2][d] + p[3][d]) / 4;
    // orient every quad like the first: the caps are flat enough for that
    const double s = (n[0] * cr[0] + n[1] * cr[1] + n[2] * cr[2]) < 0 ? -1 : 1;
    for (int d = 0; d < 3; ++d) n[d] += s * cr[d];
    area += a;
  }
  for (double& x : c) x /= area;
  const double ln = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x /= ln;
  // inward: towards the mesh's centroid
  std::array<double, 3> g{0, 0, 0};
  for (size_t i = 0; i < m.points.size() / 3; ++i)
    for (int d = 0; d < 3; ++d) g[d] += m.points[3 * i + d] / (m.points.size() / 3);
  if ((g[0] - c[0]) * n[0] + (g[1] - c[1]) * n[1] + (g[2] - c[2]) * n[2] < 0)
    for (double& x : n) x = -x;
  const double r = std::sqrt(area / M_PI);
  return {{c[0] + 1.5 * r * n[0], c[1] + 1.5 * r * n[1], c[2] + 1.5 * r * n[2]}, n, 0.9 * r};
}

Fields swirling_jet(const Disc& v) {
  return [=](double t, const double* x, double* u, double& p) {
    const double r[3] = {x[0] - v.centre[0], x[1] - v.centre[1], x[2] - v.centre[2]};
    const double along = r[0] * v.normal[0] + r[1] * v.normal[1] + r[2] * v.normal[2];
    const double w = 60 * (1 + std::sin(2 * M_PI * t / 0.8));  // swirl about the axis [1/s]
    const double a = 0.2 + 0.8 * std::pow(std::sin(M_PI * t / 0.8), 2);
    const double cr[3] = {v.normal[1] * r[2] - v.normal[2] * r[1], v.normal[2] * r[0] - v.normal[0] * r[2],
                          v.normal[0] * r[1] - v.normal[1] * r[0]};
    const double radial2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - along * along;
    const double profile = std::exp(-radial2 / (v.radius * v.radius));
    for (int d = 0; d < 3; ++d) u[d] = a * profile * v.normal[d] + w * profile * cr[d];
    p = 1500 + 500 * std::sin(2 * M_PI * t / 0.8) - 2000 * along + 300 * a * std::tanh(-along / 0.0025);
  };
}

Fields poiseuille(double R, double umax, double mu, double p0) {
  return [=](double, const double* x, double* u, double& p) {
    const double r2 = x[0] * x[0] + x[1] * x[1];
    u[0] = u[1] = 0;
    u[2] = umax * (1 - r2 / (R * R));
    p = p0 - 4 * mu * umax / (R * R) * x[2];
  };
}

Fields pulsatile_swirl(double R, double valve_z) {
  return [=](double t, const double* x, double* u, double& p) {
    const double r2 = (x[0] * x[0] + x[1] * x[1]) / (R * R);
    const double a = 0.2 + 0.8 * std::pow(std::sin(M_PI * t / 0.8), 2);  // axial amplitude [m/s]
    const double w = 80 * (1 + std::sin(2 * M_PI * t / 0.8));             // swirl [1/s]
    const double shape = 1 - r2;
    u[0] = -w * x[1] * shape;
    u[1] = w * x[0] * shape;
    u[2] = a * shape * (1 + 0.3 * std::sin(40 * x[2]));
    p = 1500 + 500 * std::sin(2 * M_PI * t / 0.8) - 2000 * x[2] + 300 * a * std::tanh((valve_z - x[2]) / 0.0025);
  };
}

}  // namespace pulmo::post::testing
