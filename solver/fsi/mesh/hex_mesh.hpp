// The volume mesh as pulmo-fsi reads it (pipeline/README.md, volume mesh): trilinear
// hexahedra (CellEntityIds 0) and tagged boundary quadrilaterals (tags >= 1, named by
// BoundaryNames). Every rank holds the whole mesh (60 thousand hexahedra take a few MB);
// partition.hpp decides what each rank assembles. Node and cell numbers here are the
// mesh file's own ("input order"): checkpoints use them, so a restart works on any rank
// count.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include "solver/fsi/fsi_types.hpp"

namespace pulmo::fsi::mesh {

struct BoundaryFace {
  std::array<GlobalIndex, nodes_per_quad> nodes;  // ordered so that the normal points out
  int tag = 0;
  GlobalIndex cell = -1;  // the hexahedron it bounds
};

struct HexMesh {
  std::vector<Vec3> points;                                  // [m]
  std::vector<std::array<GlobalIndex, nodes_per_hex>> hexes;  // VTK_HEXAHEDRON node order
  std::vector<BoundaryFace> faces;
  std::map<int, std::string> boundary_names;  // tag -> name (BoundaryNames)
  std::string source;                         // file, for messages

  GlobalIndex n_nodes() const { return static_cast<GlobalIndex>(points.size()); }
  GlobalIndex n_cells() const { return static_cast<GlobalIndex>(hexes.size()); }
  // The name of a tag ("wall", or "tag5" where BoundaryNames has none).
  std::string name_of(int tag) const;
  // Tag by name or number ("inlet" or "2"); InputError naming `where` if absent.
  int tag_of(const std::string& name_or_number, const std::string& where) const;
  std::vector<int> tags() const;  // boundary tags present, sorted
};

// Reads a .vtu, checks it (hexahedra only, positive Jacobians, LengthUnit metres and a
// plausible artery size, boundary faces matching hexahedron faces) and orients the
// boundary faces outwards. InputError naming the file on any violation.
HexMesh read_hex_mesh(const std::string& path);

// The checks of read_hex_mesh on a mesh built in memory (tests build pipes this way).
void check_and_orient(HexMesh& mesh);

// Minimum over a hexahedron's 8 corners of det(dx/dxi) on the unit reference cube [m^3].
double min_corner_jacobian(const std::array<Vec3, nodes_per_hex>& x);

// Node -> hexahedra incidence in CSR form (offsets has n_nodes + 1 entries).
struct NodeCells {
  std::vector<GlobalIndex> offsets, cells;
};
NodeCells node_to_cells(const HexMesh& mesh);

// Axis-aligned bounding box: xmin, xmax, ymin, ymax, zmin, zmax [m].
std::array<double, 6> bounding_box(const HexMesh& mesh);

// Per node, the shortest edge of the hexahedra that share it [m] (infinite for a node of
// no hexahedron).
std::vector<double> shortest_edge_at_nodes(const HexMesh& mesh);

}  // namespace pulmo::fsi::mesh
