// pulmo-tet2hex's library: splits a tetrahedral mesh into hexahedra (vmtkmesh2hex, thesis
// 3.1), because lifex works with hexahedra.
//
// Each tetrahedron (a, b, c, d) becomes four hexahedra, one per vertex, with corners the
// vertex, the midpoints of its three edges, the centroids of its three faces and the
// tetrahedron's centroid; each boundary triangle becomes three quadrilaterals that keep
// its CellEntityIds. New points are shared through keys (sorted vertex ids of the edge or
// face), never by comparing coordinates, so the result does not depend on rounding.
#pragma once
#include <map>
#include <string>

#include <nlohmann/json.hpp>
#include <vtkSmartPointer.h>

#include "pipeline/table.hpp"

class vtkUnstructuredGrid;

namespace pulmo {
class Parameters;

namespace tet2hex {

void declare_parameters(Parameters& p);

// Tetrahedra (CellEntityIds 0) and tagged boundary triangles (>= 1) in, hexahedra
// (CellEntityIds 0) then boundary quadrilaterals (outward, tags kept) out, on shared
// points; LengthUnit and BoundaryNames carried over. InputError naming `file` when the
// input holds other cells, a triangle that bounds no tetrahedron, or a flat tetrahedron.
vtkSmartPointer<vtkUnstructuredGrid> split_tets_to_hexes(vtkUnstructuredGrid* tets,
                                                         const std::string& file);

// The numbers of thesis Table 3.1, and the checks behind them.
struct MeshStatistics {
  long hexahedra = 0, boundary_quads = 0, points = 0;
  long dofs_q1q1 = 0;  // 4 per node: three velocity components and the pressure
  double diameter_min = 0, diameter_max = 0, diameter_mean = 0;  // [m], max vertex distance
  double min_scaled_jacobian = 0;  // over the 8 corners of every hexahedron (verdict's)
  double min_corner_jacobian = 0;  // smallest corner determinant [m^3]: > 0 is valid
  double volume = 0;               // [m^3]
  std::map<int, double> boundary_area;  // [m^2] per CellEntityIds
  std::map<int, long> boundary_quads_per_tag;
};

// Measures `hex` (the output of split_tets_to_hexes). Throws InternalError when a
// hexahedron has a corner with a non-positive Jacobian: the split guarantees it never does.
MeshStatistics compute_statistics(vtkUnstructuredGrid* hex);
// Corner scaled Jacobians of one hexahedron (VTK order), for the tests.
double min_corner_scaled_jacobian(const double x[8][3], double* min_determinant = nullptr);
// Largest distance between two vertices of cell `cell`.
double cell_diameter(vtkUnstructuredGrid* grid, long cell);
// Adds a cell array CellDiameter [m] (0 on the boundary quads), for ParaView.
void add_cell_diameter_array(vtkUnstructuredGrid* hex);

nlohmann::json statistics_json(const MeshStatistics& s);
Table statistics_table(const MeshStatistics& s);  // one row, for golden comparisons
std::string statistics_text(const MeshStatistics& s);  // Table 3.1's rows, for the log

// Gmsh 2.2 ASCII (.msh): hexahedra (type 5) and quadrilaterals (type 3) with physical tag =
// CellEntityIds, $PhysicalNames from BoundaryNames; coordinates multiplied by `scale`
// (1: metres). Written atomically.
void write_gmsh22(vtkUnstructuredGrid* hex, const std::string& path, double scale = 1.0);

}  // namespace tet2hex
}  // namespace pulmo
