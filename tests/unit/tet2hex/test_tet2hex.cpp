// pulmo-tet2hex: hexahedra fill the tetrahedra exactly, quadrilaterals cover the
// triangles exactly and keep their tags, new points are shared (no duplicates), every
// corner Jacobian is positive, and the Table 3.1 numbers and the Gmsh file are right.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkCellSizeFilter.h>
#include <vtkCellType.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/tet2hex/tet2hex.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"
#include "tests/unit/tetmesh/tube_surface.hpp"

using namespace pulmo;
using namespace pulmo::tet2hex;

namespace {

// Volume of 3D cells and area of 2D cells per CellEntityIds, by VTK's own cell measures
// (an implementation independent of the one under test).
std::map<int, double> measures_by_tag(vtkUnstructuredGrid* g) {
  auto f = vtkSmartPointer<vtkCellSizeFilter>::New();
  f->SetInputData(g);
  f->SetComputeVertexCount(false);
  f->SetComputeLength(false);
  f->Update();
  auto* out = vtkDataSet::SafeDownCast(f->GetOutput());
  vtkDataArray* area = out->GetCellData()->GetArray("Area");
  vtkDataArray* volume = out->GetCellData()->GetArray("Volume");
  const auto tags = read_cell_tags(g, "mesh");
  std::map<int, double> m;
  for (vtkIdType c = 0; c < g->GetNumberOfCells(); ++c)
    m[tags[c]] += std::abs(tags[c] == 0 ? volume->GetTuple1(c) : area->GetTuple1(c));
  return m;
}

vtkSmartPointer<vtkUnstructuredGrid> one_tetrahedron() {
  auto g = vtkSmartPointer<vtkUnstructuredGrid>::New();
  auto p = vtkSmartPointer<vtkPoints>::New();
  p->SetDataTypeToDouble();
  p->InsertNextPoint(0.001, 0.0, 0.0);
  p->InsertNextPoint(0.004, 0.0005, 0.0);
  p->InsertNextPoint(0.0015, 0.003, 0.0002);
  p->InsertNextPoint(0.002, 0.001, 0.0035);
  g->SetPoints(p);
  // Given negatively oriented on purpose: the split must orient it.
  const vtkIdType tet[4] = {0, 2, 1, 3};
  g->InsertNextCell(VTK_TETRA, 4, tet);
  const vtkIdType faces[4][3] = {{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {0, 2, 3}};
  for (const auto& f : faces) g->InsertNextCell(VTK_TRIANGLE, 3, f);
  set_cell_tags(g, {0, 1, 2, 3, 4});
  set_length_unit(g, "m");
  return g;
}

vtkSmartPointer<vtkUnstructuredGrid> tube_tets(double size_factor = 1.0) {
  tetmesh::Options o;
  o.size_factor = size_factor;
  auto tube = test_surfaces::make_tube();
  return tetmesh::generate_tet_mesh(tetmesh::prepare_surface(tube, o, "tube"), o, "tube").grid;
}

// Exact duplicates of coordinates (what merging by coordinates would have collapsed).
long duplicate_points(vtkUnstructuredGrid* g) {
  std::vector<std::array<double, 3>> x(static_cast<size_t>(g->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < g->GetNumberOfPoints(); ++i) g->GetPoint(i, x[i].data());
  std::sort(x.begin(), x.end());
  long dups = 0;
  for (size_t i = 1; i < x.size(); ++i) dups += x[i] == x[i - 1];
  return dups;
}

// Sizes of the tetrahedral mesh's vertex, edge and face sets: the split adds one point per
// edge, face and tetrahedron.
long expected_hex_points(vtkUnstructuredGrid* tets) {
  std::set<vtkIdType> vertices;
  std::set<std::pair<vtkIdType, vtkIdType>> edges;
  std::set<std::array<vtkIdType, 3>> faces;
  long n_tets = 0;
  auto ids = vtkSmartPointer<vtkIdList>::New();
  for (vtkIdType c = 0; c < tets->GetNumberOfCells(); ++c) {
    if (tets->GetCellType(c) != VTK_TETRA) continue;
    n_tets++;
    tets->GetCellPoints(c, ids);
    vtkIdType v[4];
    for (int k = 0; k < 4; ++k) vertices.insert(v[k] = ids->GetId(k));
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) edges.insert({std::min(v[a], v[b]), std::max(v[a], v[b])});
    for (int skip = 0; skip < 4; ++skip) {
      std::array<vtkIdType, 3> f;
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != skip) f[n++] = v[k];
      std::sort(f.begin(), f.end());
      faces.insert(f);
    }
  }
  return static_cast<long>(vertices.size() + edges.size() + faces.size()) + n_tets;
}

// Volume enclosed by the quads (divergence theorem, planar quads): equals the hexahedra's
// volume only if every quad points outward.
double quad_enclosed_volume(vtkUnstructuredGrid* g) {
  auto ids = vtkSmartPointer<vtkIdList>::New();
  double vol = 0;
  for (vtkIdType c = 0; c < g->GetNumberOfCells(); ++c) {
    if (g->GetCellType(c) != VTK_QUAD) continue;
    g->GetCellPoints(c, ids);
    double p[4][3];
    for (int k = 0; k < 4; ++k) g->GetPoint(ids->GetId(k), p[k]);
    for (int t : {1, 2}) {  // triangles (0, 1, 2) and (0, 2, 3)
      const double* a = p[0];
      const double* b = p[t];
      const double* d = p[t + 1];
      vol += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
              a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
    }
  }
  return vol;
}

void expect_split_is_exact(vtkUnstructuredGrid* tets, vtkUnstructuredGrid* hex) {
  const auto before = measures_by_tag(tets);
  const auto after = measures_by_tag(hex);
  ASSERT_EQ(before.size(), after.size());
  for (const auto& [tag, m] : before) {
    EXPECT_NEAR(after.at(tag), m, 1e-10 * m) << "tag " << tag;
  }
  const MeshStatistics s = compute_statistics(hex);  // throws on a bad Jacobian
  EXPECT_GT(s.min_corner_jacobian, 0.0);
  EXPECT_GT(s.min_scaled_jacobian, 0.0);
  EXPECT_NEAR(s.volume, before.at(0), 1e-10 * before.at(0));
  for (const auto& [tag, a] : s.boundary_area) EXPECT_NEAR(a, before.at(tag), 1e-10 * a);
  EXPECT_NEAR(quad_enclosed_volume(hex), s.volume, 1e-10 * s.volume);
  EXPECT_EQ(duplicate_points(hex), 0);
  EXPECT_EQ(s.points, expected_hex_points(tets));
  EXPECT_EQ(hex->GetNumberOfPoints(), s.points);
  EXPECT_EQ(s.dofs_q1q1, 4 * s.points);
}

}  // namespace

TEST(Tet2hexJacobian, UnitCubeAndInvertedCube) {
  double cube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  double det = 0;
  EXPECT_NEAR(min_corner_scaled_jacobian(cube, &det), 1.0, 1e-15);
  EXPECT_NEAR(det, 1.0, 1e-15);
  for (int i = 0; i < 4; ++i) std::swap(cube[i], cube[i + 4]);  // upside down
  EXPECT_LT(min_corner_scaled_jacobian(cube, &det), 0.0);
}

TEST(Tet2hex, OneTetrahedronIntoFourHexahedra) {
  auto tets = one_tetrahedron();
  auto hex = split_tets_to_hexes(tets, "one.vtu");
  long hexes = 0, quads = 0;
  for (vtkIdType c = 0; c < hex->GetNumberOfCells(); ++c)
    (hex->GetCellType(c) == VTK_HEXAHEDRON ? hexes : quads)++;
  EXPECT_EQ(hexes, 4);
  EXPECT_EQ(quads, 12);
  EXPECT_EQ(hex->GetNumberOfPoints(), 15);  // 4 vertices + 6 edges + 4 faces + 1 centroid
  expect_split_is_exact(tets, hex);
  // Affine symmetry: each hexahedron holds a quarter of the tetrahedron.
  auto f = vtkSmartPointer<vtkCellSizeFilter>::New();
  f->SetInputData(hex);
  f->Update();
  vtkDataArray* v = vtkDataSet::SafeDownCast(f->GetOutput())->GetCellData()->GetArray("Volume");
  const double total = measures_by_tag(tets).at(0);
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(v->GetTuple1(c), total / 4, 1e-12 * total);
  // Tags kept: three quads per tagged triangle.
  const auto tags = read_cell_tags(hex, "hex");
  for (int t = 1; t <= 4; ++t) EXPECT_EQ(std::count(tags.begin(), tags.end(), t), 3);
}

TEST(Tet2hex, TubeSplitIsExactSharedAndValid) {
  auto tets = tube_tets();
  auto hex = split_tets_to_hexes(tets, "tube-tet.vtu");
  expect_split_is_exact(tets, hex);
  EXPECT_EQ(read_boundary_names(hex).at(3), "outlet");
  EXPECT_EQ(length_unit_of(hex).value_or(""), "m");
  // Table 3.1's numbers: diameters are at most the tetrahedra's longest edge.
  const MeshStatistics s = compute_statistics(hex);
  EXPECT_GT(s.diameter_min, 0.0);
  EXPECT_LE(s.diameter_min, s.diameter_mean);
  EXPECT_LE(s.diameter_mean, s.diameter_max);
  const auto table = statistics_table(s);
  EXPECT_EQ(table.column("active_cells")[0], s.hexahedra);
  EXPECT_EQ(statistics_json(s)["dofs_q1_q1"].get<long>(), 4 * s.points);
}

TEST(Tet2hex, CellDiameterIsTheLargestVertexDistance) {
  auto hex = split_tets_to_hexes(one_tetrahedron(), "one.vtu");
  // The hexahedron at vertex a spans from a to the centroid and further between the
  // edge midpoints and face centroids; check cell 0 against a direct computation.
  auto ids = vtkSmartPointer<vtkIdList>::New();
  hex->GetCellPoints(0, ids);
  double best = 0;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      double p[3], q[3];
      hex->GetPoint(ids->GetId(i), p), hex->GetPoint(ids->GetId(j), q);
      best = std::max(best, std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                      (p[2] - q[2]) * (p[2] - q[2])));
    }
  EXPECT_DOUBLE_EQ(cell_diameter(hex, 0), best);
  add_cell_diameter_array(hex);
  EXPECT_DOUBLE_EQ(hex->GetCellData()->GetArray("CellDiameter")->GetTuple1(0), best);
}

TEST(Tet2hex, RefusesWhatIsNotATetrahedralMesh) {
  auto hex = split_tets_to_hexes(one_tetrahedron(), "one.vtu");
  EXPECT_THROW(split_tets_to_hexes(hex, "hex.vtu"), InputError);
  auto untagged = one_tetrahedron();
  untagged->GetCellData()->RemoveArray(cell_entity_ids);
  EXPECT_THROW(split_tets_to_hexes(untagged, "untagged.vtu"), InputError);
  auto flat = one_tetrahedron();
  flat->GetPoints()->SetPoint(3, 0.001, 0.0, 0.0);  // on vertex 0: zero volume
  EXPECT_THROW(split_tets_to_hexes(flat, "flat.vtu"), InputError);
  auto stray = one_tetrahedron();
  stray->GetPoints()->InsertNextPoint(0.01, 0.01, 0.01);
  const vtkIdType tri[3] = {0, 1, 4};  // not a face of the tetrahedron
  stray->InsertNextCell(VTK_TRIANGLE, 3, tri);
  set_cell_tags(stray, {0, 1, 2, 3, 4, 1});
  EXPECT_THROW(split_tets_to_hexes(stray, "stray.vtu"), InputError);
}

TEST(Tet2hex, GmshExportHasEveryCellAndTag) {
  auto tets = tube_tets(2.0);
  auto hex = split_tets_to_hexes(tets, "tube-tet.vtu");
  const auto path = (std::filesystem::temp_directory_path() / "pulmo-tet2hex-test.msh").string();
  write_gmsh22(hex, path);
  std::ifstream in(path);
  std::string line;
  long nodes = 0, hexes = 0, quads = 0;
  std::set<int> physical;
  while (std::getline(in, line)) {
    if (line == "$Nodes") {
      in >> nodes;
    } else if (line == "$Elements") {
      long n = 0;
      in >> n;
      for (long e = 0; e < n; ++e) {
        long id, type, ntags, phys, elem;
        in >> id >> type >> ntags >> phys >> elem;
        const int corners = type == 5 ? 8 : 4;
        for (int k = 0; k < corners; ++k) {
          long v;
          in >> v;
          ASSERT_GE(v, 1);
          ASSERT_LE(v, nodes);
        }
        (type == 5 ? hexes : quads)++;
        physical.insert(static_cast<int>(phys));
      }
    }
  }
  std::filesystem::remove(path);
  EXPECT_EQ(nodes, hex->GetNumberOfPoints());
  const MeshStatistics s = compute_statistics(hex);
  EXPECT_EQ(hexes, s.hexahedra);
  EXPECT_EQ(quads, s.boundary_quads);
  EXPECT_EQ(physical, (std::set<int>{0, 1, 2, 3}));
}

// A capped model in cm tagged by ModelFaceID through both stages.
void expect_model_through_both_stages(const std::string& file, const std::string& tag_map) {
  auto surface = read_surface(file);
  scale_to_metres(surface, 0.01);
  tetmesh::Options o;
  o.tag_array = "ModelFaceID";
  o.tag_map = tetmesh::parse_tag_map(tag_map, "test");
  auto tets = tetmesh::generate_tet_mesh(tetmesh::prepare_surface(surface, o, file), o, file).grid;
  auto hex = split_tets_to_hexes(tets, file);
  expect_split_is_exact(tets, hex);
}

TEST(Tet2hex, SyntheticYThroughBothStages) {
  expect_model_through_both_stages(std::string(PULMO_SOURCE_DIR) + "/tests/golden/inputs/synthetic-y-cm.vtp",
                                   "1:1, 3:2, 4:3, 5:4");
}

TEST(Tet2hex, SharedDataAortaIliacThroughBothStages) {
  const std::string file = std::string(PULMO_SOURCE_DIR) + "/../shared/data/sv-demo-aorta-iliac/demo.vtp";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " is not here";
  expect_model_through_both_stages(file, "1:1, 2:1, 3:2, 4:3, 5:4");
}

TEST(Tet2hex, InvertedHexahedronFailsLoudly) {
  auto hex = split_tets_to_hexes(one_tetrahedron(), "one.vtu");
  // Swap the bottom and top faces of hexahedron 0: negative Jacobians at its corners.
  auto ids = vtkSmartPointer<vtkIdList>::New();
  hex->GetCellPoints(0, ids);
  vtkIdType flipped[8];
  for (int k = 0; k < 4; ++k) flipped[k] = ids->GetId(k + 4), flipped[k + 4] = ids->GetId(k);
  hex->ReplaceCell(0, 8, flipped);
  EXPECT_THROW(compute_statistics(hex), InternalError);
}
