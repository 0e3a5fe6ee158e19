// Structured hexahedral meshes of a straight circular pipe for pulmo-fsi's tests: an
// O-grid cross-section (a square core of n x n cells and four ring blocks of n x m cells,
// so no cell degenerates) extruded along z from 0 to L. Tags: wall 1, inlet 2 (z = 0),
// outlet 3 (z = L), named "wall", "inlet", "outlet". Lengths in metres.
#pragma once
#include <string>

#include "solver/fsi/mesh/hex_mesh.hpp"

namespace pulmo::fsi::testing {

struct PipeSpec {
  double radius = 0.01, length = 0.04;
  int core = 4;    // n: core cells per side
  int ring = 4;    // m: radial cells of the ring
  int layers = 8;  // cells along z
  double core_fraction = 0.5;  // half-side of the core / radius
};

mesh::HexMesh make_pipe(const PipeSpec& spec);
// The 10 mm x 40 mm pipe of the outlet and circulation-coupling tests: 8 x 8 core, 3 ring
// cells, 12 layers (Poiseuille's resistance to 2 %, unit.fsi.outlets).
mesh::HexMesh outlet_test_pipe();
// The coarser 10 mm x 40 mm pipe of the valve-on-a-pipe tests (optimisations, time
// stepping): 4 x 4 core, 2 ring layers, 16 layers along the axis.
PipeSpec valve_test_pipe();
// Writes the mesh as pulmo-fsi reads it (.vtu with CellEntityIds, BoundaryNames, LengthUnit).
void write_vtu(const mesh::HexMesh& mesh, const std::string& path, const std::string& length_unit = "m",
               double scale = 1.0);

}  // namespace pulmo::fsi::testing
