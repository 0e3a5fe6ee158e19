// Synthetic pulmo-fsi run folders for pulmo-post's tests and benchmark: a straight hex
// pipe (radius R along z, inlet z = 0 tag 2, outlet z = L split in two halves, tags 3 and
// 4, wall tag 1) and analytic fields written exactly as the solver writes a run folder
// (pipeline/xdmf.hpp's XdmfWriter, valve-NNNNNN.vtp, monitor.csv, summary.json,
// fsi.used.prm, fsi.provenance.json naming the mesh).
#pragma once
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace pulmo::post::testing {

struct PipeSpec {
  double radius = 0.01, length = 0.06;  // [m]
  int cells_across = 8, layers = 24;
};

struct PipeMesh {
  PipeSpec spec;
  std::vector<double> points;      // 3 x N
  std::vector<long long> hexes;    // 8 x M (VTK order)
  std::vector<std::array<long long, 4>> quads;
  std::vector<int> tags;           // per quad: 1 wall, 2 inlet, 3/4 outlet halves
};

// Cross-section: the square [-1,1]^2 mapped to the disc by x = R a sqrt(1 - b^2/2),
// y = R b sqrt(1 - a^2/2), so boundary points lie exactly on the circle.
PipeMesh make_pipe(const PipeSpec& spec);
// The solver's input mesh: hexahedra (CellEntityIds 0) and tagged quads, BoundaryNames.
void write_mesh_vtu(const PipeMesh& mesh, const std::string& path);

// u(t, x) [m/s] and p(t, x) [Pa] at a point.
using Fields = std::function<void(double t, const double* x, double* u, double& p)>;

// Hexahedra and tagged quads of any volume mesh (.vtu with CellEntityIds), e.g. a
// patient mesh from pulmo-tet2hex; spec.radius is set to the inlet's radius.
PipeMesh read_hex_mesh(const std::string& vtu);

struct Disc {
  std::array<double, 3> centre{}, normal{0, 0, 1};
  double radius = 0;
};
// The valve stand-in of a general mesh: a disc 1.5 inlet radii inside the inlet, normal
// along the inlet's inward normal, radius 0.9 inlet radius.
Disc valve_disc_above_inlet(const PipeMesh& mesh);

struct RunSpec {
  std::vector<double> times;       // output times
  double valve_z = 0.02;           // valve disc plane [m]; < 0: no valve files
  Disc valve;                      // used instead of valve_z when radius > 0
  double viscosity = 3.5e-3;
  std::string mesh_path;           // written into fsi.provenance.json
};
// Writes the run folder (MPI must be initialised).
void write_run_folder(const PipeMesh& mesh, const Fields& fields, const RunSpec& spec, const std::string& folder);

// Steady Poiseuille flow along z: u_z = umax (1 - r^2/R^2), p = p0 - 4 mu umax z / R^2.
Fields poiseuille(double radius, double umax, double viscosity, double p0 = 1000);
// A pulsating Poiseuille flow with a swirl (Q > 0 near the axis) and a pressure step
// across the valve plane: the benchmark's and the ParaView test's field.
Fields pulsatile_swirl(double radius, double valve_z);
// A jet along the disc's axis with a swirl about it and a pressure step at its plane.
Fields swirling_jet(const Disc& valve);

}  // namespace pulmo::post::testing
