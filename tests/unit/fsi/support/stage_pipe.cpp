#include "support/stage_pipe.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/xdmf.hpp"
#include "solver/fsi/kernels/q1_hex.hpp"
#include "support/exe.hpp"

namespace pulmo::fsi::testing {

void write_open_tube(const OpenTubeSpec& s, const std::string& path) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  for (int j = 0; j < s.rings; ++j)
    for (int i = 0; i < s.around; ++i) {
      const double a = 2 * M_PI * i / s.around;
      pts->InsertNextPoint(s.radius * std::cos(a), s.radius * std::sin(a), s.length * j / (s.rings - 1));
    }
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (int j = 0; j + 1 < s.rings; ++j)
    for (int i = 0; i < s.around; ++i) {
      // a, b on ring j, c, d above them: counter-clockwise seen from outside
      const vtkIdType a = j * s.around + i, b = j * s.around + (i + 1) % s.around, c = a + s.around, d = b + s.around;
      const vtkIdType t1[3] = {a, b, d}, t2[3] = {a, d, c};
      polys->InsertNextCell(3, t1);
      polys->InsertNextCell(3, t2);
    }
  auto tube = vtkSmartPointer<vtkPolyData>::New();
  tube->SetPoints(pts);
  tube->SetPolys(polys);
  set_length_unit(tube, "m");
  write_surface(tube, path);
}

double StagePipe::effective_radius() const { return std::sqrt(volume / (M_PI * length)); }

namespace {

std::string bin(const std::string& stage) {
  const char* dir = std::getenv("PULMO_BIN");
  return std::string(dir ? dir : PULMO_BINARY_DIR "/bin") + "/" + stage;
}

// Runs one command line; throws with its output on a non-zero exit.
void run_stage(const std::string& what, const std::string& command, const std::string& log) {
  const auto r = run_command(command, log);
  if (r.code != 0)
    throw std::runtime_error(fmt::format("{} failed (exit {}):\n{}\n{}", what, r.code, command, r.output));
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

StagePipe mesh_pipe_with_stages(const OpenTubeSpec& tube, double edge_length, const std::string& folder) {
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  StagePipe p;
  p.folder = folder;
  p.surface_edge = edge_length;
  const std::string open = folder + "/tube-open.vtp", surface = folder + "/surface.vtp", tet = folder + "/tet.vtu";
  p.hex_file = folder + "/hex.vtu";
  write_open_tube(tube, open);
  // The inlet is the cap at z = 0 (tag 2), the outlet the one at z = L (tag 3, outlet_1).
  run_stage("pulmo-surface",
            fmt::format("{} -i {} -o {} --quiet --inlet 0,0,0 --set caps/expected_ends=2 --set remesh/sizing=constant "
                        "--set remesh/edge_length={:.9g}",
                        bin("pulmo-surface"), open, surface, edge_length),
            folder + "/surface.log");
  run_stage("pulmo-tetmesh", fmt::format("{} -i {} -o {} --quiet", bin("pulmo-tetmesh"), surface, tet),
            folder + "/tetmesh.log");
  run_stage("pulmo-tet2hex", fmt::format("{} -i {} -o {} --quiet", bin("pulmo-tet2hex"), tet, p.hex_file),
            folder + "/tet2hex.log");
  p.mesh = mesh::read_hex_mesh(p.hex_file);
  p.volume = hex_volume(p.mesh);
  const auto box = mesh::bounding_box(p.mesh);
  p.length = box[5] - box[4];
  p.mean_cell = std::cbrt(p.volume / static_cast<double>(p.mesh.n_cells()));
  return p;
}

std::string mesh_surface_with_stages(const std::string& tetmesh_args, const std::string& folder) {
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const std::string tet = folder + "/tet.vtu", hex = folder + "/hex.vtu";
  run_stage("pulmo-tetmesh", fmt::format("{} {} -o {} --quiet", bin("pulmo-tetmesh"), tetmesh_args, tet),
            folder + "/tetmesh.log");
  run_stage("pulmo-tet2hex", fmt::format("{} -i {} -o {} --quiet", bin("pulmo-tet2hex"), tet, hex), folder + "/tet2hex.log");
  return hex;
}

int run_pulmo_post(const std::string& run_folder, const std::string& hex_file, const std::vector<std::string>& settings,
                   const std::string& post_folder, std::string& output) {
  std::filesystem::remove_all(post_folder);
  std::string command = bin("pulmo-post") + " --run " + run_folder + " --mesh " + hex_file + " -o " + post_folder +
                        " --set images/enabled=false";
  for (const auto& s : settings) command += " --set " + quoted(s);
  const auto r = run_command(command, post_folder + ".log");
  output = r.output;
  return r.code;
}

std::vector<double> run_pulmo_fsi(const std::string& hex_file, const std::vector<std::string>& settings,
                                  const std::string& run_folder, nlohmann::json& summary,
                                  const std::string& launcher) {
  std::filesystem::remove_all(run_folder);
  std::string command = (launcher.empty() ? "" : launcher + " ") + bin("pulmo-fsi") + " --mesh " + hex_file +
                        " -o " + run_folder + " --set output/progress=false";
  for (const auto& s : settings) command += " --set " + quoted(s);
  run_stage("pulmo-fsi", command, run_folder + ".log");
  std::ifstream in(run_folder + "/summary.json");
  summary = nlohmann::json::parse(in);
  const std::string state = run_folder + "/checkpoint/state.h5";
  const auto u = h5_read_doubles(state, "/velocity"), pr = h5_read_doubles(state, "/pressure");
  std::vector<double> sol(4 * pr.size());
  for (size_t i = 0; i < pr.size(); ++i) {
    for (int c = 0; c < 3; ++c) sol[4 * i + c] = u[3 * i + c];
    sol[4 * i + 3] = pr[i];
  }
  return sol;
}

namespace {

std::array<Vec3, nodes_per_hex> corners(const mesh::HexMesh& mesh, size_t cell) {
  std::array<Vec3, nodes_per_hex> x;
  for (int a = 0; a < nodes_per_hex; ++a) x[a] = mesh.points[mesh.hexes[cell][a]];
  return x;
}

// Reference coordinates of x in the cell by Newton's method; false if outside.
bool locate(const std::array<Vec3, nodes_per_hex>& x, const Vec3& target, Vec3& xi) {
  xi = Vec3(0.5, 0.5, 0.5);
  for (int it = 0; it < 30; ++it) {
    const auto g = kernels::hex_geometry(x, xi);
    const Vec3 step = g.jacobian.lu().solve(g.x - target);
    xi -= step;
    if (step.norm() < 1e-13) break;
  }
  const double tol = 1e-9;
  return (xi.array() >= -tol).all() && (xi.array() <= 1 + tol).all();
}

}  // namespace

double interpolate_at(const mesh::HexMesh& mesh, const std::vector<double>& values, int stride, int component,
                      const Vec3& target) {
  for (size_t c = 0; c < mesh.hexes.size(); ++c) {
    const auto x = corners(mesh, c);
    Vec3 lo = x[0], hi = x[0];
    for (const auto& p : x) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    if ((target.array() < lo.array() - 1e-12).any() || (target.array() > hi.array() + 1e-12).any()) continue;
    Vec3 xi;
    if (!locate(x, target, xi)) continue;
    const auto n = kernels::hex_shape(xi);
    double v = 0;
    for (int a = 0; a < nodes_per_hex; ++a) v += n[a] * values[stride * mesh.hexes[c][a] + component];
    return v;
  }
  throw std::runtime_error(fmt::format("point ({}, {}, {}) lies in no hexahedron", target[0], target[1], target[2]));
}

double relative_velocity_l2_error(const mesh::HexMesh& mesh, const std::vector<double>& solution,
                                  const std::function<Vec3(const Vec3&)>& exact, double z0, double z1) {
  double err2 = 0, norm2 = 0;
  for (size_t c = 0; c < mesh.hexes.size(); ++c) {
    const auto x = corners(mesh, c);
    double zc = 0;
    for (const auto& p : x) zc += p[2] / nodes_per_hex;
    if (zc < z0 || zc > z1) continue;
    for (const auto& q : kernels::hex_gauss_2x2x2()) {
      const auto g = kernels::hex_geometry(x, q.xi);
      Vec3 uh = Vec3::Zero();
      for (int a = 0; a < nodes_per_hex; ++a)
        for (int k = 0; k < 3; ++k) uh[k] += g.n[a] * solution[4 * mesh.hexes[c][a] + k];
      const Vec3 ue = exact(g.x);
      err2 += (uh - ue).squaredNorm() * g.det_j * q.weight;
      norm2 += ue.squaredNorm() * g.det_j * q.weight;
    }
  }
  return std::sqrt(err2 / norm2);
}

double pressure_gradient(const mesh::HexMesh& mesh, const std::vector<double>& solution, double z0, double z1) {
  double sz = 0, sp = 0, szz = 0, szp = 0;
  long n = 0;
  for (size_t i = 0; i < mesh.points.size(); ++i) {
    const double z = mesh.points[i][2];
    if (z < z0 || z > z1) continue;
    const double p = solution[4 * i + 3];
    sz += z, sp += p, szz += z * z, szp += z * p, ++n;
  }
  const double nn = static_cast<double>(n);
  return -(nn * szp - sz * sp) / (nn * szz - sz * sz);
}

double hex_volume(const mesh::HexMesh& mesh) {
  double v = 0;
  for (size_t c = 0; c < mesh.hexes.size(); ++c) {
    const auto x = corners(mesh, c);
    for (const auto& q : kernels::hex_gauss_2x2x2()) v += kernels::hex_geometry(x, q.xi).det_j * q.weight;
  }
  return v;
}

}  // namespace pulmo::fsi::testing
