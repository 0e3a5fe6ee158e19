// A straight pipe meshed by Pulmo's own stages, for pulmo-fsi's Poiseuille checks:
// an open tube surface (written here, as a segmentation would export it) -> pulmo-surface
// (caps, tags wall 1 / inlet 2 / outlet 3, uniform remeshing) -> pulmo-tetmesh ->
// pulmo-tet2hex; then pulmo-fsi run as an executable, its last state read back from
// RUN/checkpoint/state.h5. Also the measures the checks compare against Hagen-Poiseuille:
// point values by Q1 interpolation, L2 errors by Gauss quadrature, pressure slopes.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/fsi/mesh/hex_mesh.hpp"

namespace pulmo::fsi::testing {

struct OpenTubeSpec {
  double radius = 0.01, length = 0.05;  // [m], axis z from 0 to length
  int around = 256;                      // points per ring: the faceting of the input is negligible
  int rings = 26;
};
// Writes an open tube (two open ends, no caps, outward triangles, LengthUnit m) as .vtp.
void write_open_tube(const OpenTubeSpec& spec, const std::string& path);

struct StagePipe {
  std::string folder, hex_file;
  mesh::HexMesh mesh;
  double surface_edge = 0;  // target edge length given to pulmo-surface [m]
  double volume = 0;        // of the hexahedra [m^3]
  double length = 0;        // z extent [m]
  double mean_cell = 0;     // (volume / cells)^(1/3) [m]
  double effective_radius() const;  // sqrt(volume / (pi length)): the circle of the mesh's mean section
};

// Runs pulmo-surface, pulmo-tetmesh and pulmo-tet2hex (PULMO_BIN) in `folder` (emptied) on
// the open tube with the given target edge length. Throws std::runtime_error with the
// stage's output if one fails.
StagePipe mesh_pipe_with_stages(const OpenTubeSpec& tube, double edge_length, const std::string& folder);

// Runs pulmo-tetmesh (with `tetmesh_args`, e.g. "-i y.vtp --length-unit cm ...") and
// pulmo-tet2hex in `folder` (emptied); returns the hexahedral mesh file. Throws like
// mesh_pipe_with_stages.
std::string mesh_surface_with_stages(const std::string& tetmesh_args, const std::string& folder);

// Runs pulmo-fsi (under `launcher`, e.g. "mpirun -np 2", if not empty) on `hex_file` with
// "--set" assignments; returns the last state, 4 values per node (u, v, w, p) in the mesh
// file's node order, and fills `summary` with RUN/summary.json.
std::vector<double> run_pulmo_fsi(const std::string& hex_file, const std::vector<std::string>& settings,
                                  const std::string& run_folder, nlohmann::json& summary,
                                  const std::string& launcher = "");

// Runs pulmo-post on a run folder with "--set" assignments (images off); returns its exit
// code and fills `output` with what it printed.
int run_pulmo_post(const std::string& run_folder, const std::string& hex_file, const std::vector<std::string>& settings,
                   const std::string& post_folder, std::string& output);

// Q1 interpolation of node values (stride `stride`, component `component`) at x; throws if
// x lies in no hexahedron.
double interpolate_at(const mesh::HexMesh& mesh, const std::vector<double>& values, int stride, int component,
                      const Vec3& x);

// Relative L2 error of the velocity over the cells whose centroid has z in [z0, z1]:
// ||u_h - u_exact|| / ||u_exact|| (2 x 2 x 2 Gauss points).
double relative_velocity_l2_error(const mesh::HexMesh& mesh, const std::vector<double>& solution,
                                  const std::function<Vec3(const Vec3&)>& exact, double z0, double z1);

// -dp/dz by least squares over the nodes with z in [z0, z1] (pressure = component 3).
double pressure_gradient(const mesh::HexMesh& mesh, const std::vector<double>& solution, double z0, double z1);

double hex_volume(const mesh::HexMesh& mesh);

}  // namespace pulmo::fsi::testing
