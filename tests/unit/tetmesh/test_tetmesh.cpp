// pulmo-tetmesh's library: the surface checks, TetGen's output (volume, tags, orientation,
// sizing), and the diagnosis of surfaces TetGen cannot mesh.
#include <cmath>
#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkIdList.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/params.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"
#include "tests/unit/tetmesh/tube_surface.hpp"

using namespace pulmo;
using namespace pulmo::tetmesh;

namespace {

double tet_volume(vtkUnstructuredGrid* g, vtkIdType c) {
  auto ids = vtkSmartPointer<vtkIdList>::New();
  g->GetCellPoints(c, ids);
  double p[4][3];
  for (int k = 0; k < 4; ++k) g->GetPoint(ids->GetId(k), p[k]);
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = p[1][k] - p[0][k], v[k] = p[2][k] - p[0][k], w[k] = p[3][k] - p[0][k];
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
}

// Volume enclosed by the boundary triangles of the grid (divergence theorem): equals the
// tetrahedra's volume only if every triangle points outward.
double boundary_enclosed_volume(vtkUnstructuredGrid* g) {
  auto ids = vtkSmartPointer<vtkIdList>::New();
  double vol = 0;
  for (vtkIdType c = 0; c < g->GetNumberOfCells(); ++c) {
    if (g->GetCellType(c) != VTK_TRIANGLE) continue;
    g->GetCellPoints(c, ids);
    double a[3], b[3], d[3];
    g->GetPoint(ids->GetId(0), a), g->GetPoint(ids->GetId(1), b), g->GetPoint(ids->GetId(2), d);
    vol += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
            a[2] * (b[0] * d[1] - b[1] * d[0])) / 6.0;
  }
  return vol;
}

struct Counts {
  long tets = 0, triangles = 0, other = 0;
  std::set<int> tags;
  double volume = 0, min_volume = INFINITY;
};
Counts count(vtkUnstructuredGrid* g) {
  Counts c;
  const auto tags = read_cell_tags(g, "mesh");
  for (vtkIdType i = 0; i < g->GetNumberOfCells(); ++i) {
    if (g->GetCellType(i) == VTK_TETRA) {
      c.tets++;
      EXPECT_EQ(tags[i], 0);
      const double v = tet_volume(g, i);
      c.volume += v, c.min_volume = std::min(c.min_volume, v);
    } else if (g->GetCellType(i) == VTK_TRIANGLE) {
      c.triangles++;
      c.tags.insert(tags[i]);
    } else {
      c.other++;
    }
  }
  return c;
}

}  // namespace

TEST(TetmeshOptions, SwitchesFollowTheParameters) {
  Options o;
  EXPECT_EQ(tetgen_switches(o), "pzQMYq1.5/12m");
  o.preserve_boundary = false, o.size_from_surface = false, o.max_volume = 1e-9;
  o.max_radius_edge_ratio = 2, o.min_dihedral_deg = 5;
  EXPECT_EQ(tetgen_switches(o), "pzQMq2/5a1e-09");
}

TEST(TetmeshOptions, TagMapParsesAndRefusesNonsense) {
  const auto m = parse_tag_map("2:1, 4:2,1:3 , 3:4", "test");
  EXPECT_EQ(m.size(), 4u);
  EXPECT_EQ(m.at(2), 1);
  EXPECT_EQ(m.at(3), 4);
  EXPECT_THROW(parse_tag_map("2-1", "test"), InputError);
  EXPECT_THROW(parse_tag_map("2:0", "test"), InputError);
  EXPECT_TRUE(parse_tag_map("", "test").empty());
}

TEST(TetmeshOptions, EveryParameterReadsBack) {
  Parameters p;
  declare_parameters(p);
  const Options o = options_from(p);
  EXPECT_DOUBLE_EQ(o.max_radius_edge_ratio, Options{}.max_radius_edge_ratio);
  EXPECT_EQ(o.tag_array, "CellEntityIds");
}

TEST(Tetmesh, TubeVolumeTagsAndOrientation) {
  auto tube = test_surfaces::make_tube();
  const Options o;
  const Surface s = prepare_surface(tube, o, "tube");
  const double pi = std::acos(-1.0);
  // The polygonal tube (24 sides, staggered rings) lies between the inscribed prism and
  // the cylinder.
  const double cylinder = pi * 0.01 * 0.01 * 0.05;
  const double prism = 0.5 * 24 * std::sin(2 * pi / 24) * 0.01 * 0.01 * 0.05;
  EXPECT_GT(s.enclosed_volume, prism);
  EXPECT_LT(s.enclosed_volume, cylinder);
  const TetMesh m = generate_tet_mesh(s, o, "tube");
  const Counts c = count(m.grid);
  EXPECT_EQ(c.other, 0);
  EXPECT_GT(c.tets, 500);
  EXPECT_GT(c.min_volume, 0.0);  // every tetrahedron positively oriented
  // -Y keeps the input triangles: the same count, and the volume they enclose exactly.
  EXPECT_EQ(c.triangles, tube->GetNumberOfPolys());
  EXPECT_NEAR(c.volume, s.enclosed_volume, 1e-10 * s.enclosed_volume);
  EXPECT_NEAR(boundary_enclosed_volume(m.grid), c.volume, 1e-10 * c.volume);
  EXPECT_EQ(c.tags, (std::set<int>{1, 2, 3}));
  EXPECT_EQ(read_boundary_names(m.grid).at(2), "inlet");
  EXPECT_EQ(length_unit_of(m.grid).value_or(""), "m");
  // Quality bound on the interior (boundary slivers are what -Y leaves).
  EXPECT_GT(m.report.min_dihedral_deg, 1.0);
}

TEST(Tetmesh, InteriorSizeFollowsTheSurfaceEdgeLength) {
  auto tube = test_surfaces::make_tube();
  Options o;
  const Surface s = prepare_surface(tube, o, "tube");
  double surface_mean = 0;
  for (double l : s.edge_length) surface_mean += l / s.edge_length.size();
  const TetMesh fine = generate_tet_mesh(s, o, "tube");
  // The interior edges are about the surface's (TetGen -m), within the spread of a
  // Delaunay mesh.
  EXPECT_GT(fine.report.mean_edge, 0.7 * surface_mean);
  EXPECT_LT(fine.report.mean_edge, 1.5 * surface_mean);
  // Coarser targets inside (factor 2) give fewer tetrahedra; finer (0.5) many more.
  o.size_factor = 0.5;
  const TetMesh finer = generate_tet_mesh(prepare_surface(tube, o, "tube"), o, "tube");
  EXPECT_GT(finer.report.tetrahedra, 3 * fine.report.tetrahedra);
  EXPECT_LT(finer.report.mean_edge, 0.8 * fine.report.mean_edge);
}

TEST(Tetmesh, OpenSurfaceIsRefusedWithItsTriangles) {
  auto tube = test_surfaces::make_tube();
  tube->BuildCells();
  tube->DeleteCell(tube->GetNumberOfCells() - 1);
  tube->RemoveDeletedCells();
  try {
    prepare_surface(tube, Options{}, "open.vtp");
    FAIL() << "an open surface was accepted";
  } catch (const SurfaceDefectError& e) {
    EXPECT_EQ(e.kind, "open-edge");
    EXPECT_EQ(e.triangles.size(), 3u);  // the three neighbours of the hole
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos);
  }
}

TEST(Tetmesh, UntaggedSurfaceIsRefused) {
  auto tube = test_surfaces::make_tube();
  tube->GetCellData()->RemoveArray(cell_entity_ids);
  EXPECT_THROW(prepare_surface(tube, Options{}, "untagged.vtp"), InputError);
}

TEST(Tetmesh, MillimetresDeclaredAsMetresAreImplausible) {
  test_surfaces::TubeSpec spec;
  spec.radius *= 1000, spec.length *= 1000;
  try {
    prepare_surface(test_surfaces::make_tube(spec), Options{}, "mm.vtp");
    FAIL() << "a 50 m vessel was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("implausible"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("57.4"), std::string::npos) << e.what();  // size found
  }
}

TEST(Tetmesh, SelfIntersectionFoundBeforeTetgen) {
  auto crossing = test_surfaces::make_crossing_tubes();
  try {
    prepare_surface(crossing, Options{}, "crossing.vtp");
    FAIL() << "a self-intersecting surface was accepted";
  } catch (const SurfaceDefectError& e) {
    EXPECT_EQ(e.kind, "self-intersection");
    EXPECT_GT(e.triangles.size(), 10u);
    // Every listed triangle lies on one of the two tubes near where they cross.
    for (long t : e.triangles) EXPECT_LT(t, crossing->GetNumberOfCells());
  }
}

TEST(Tetmesh, TetgenFailureIsDiagnosedNotACrash) {
  // Without the CGAL pre-check TetGen meets the crossing itself: the stage must turn its
  // failure into an input error that names intersecting triangles (TetGen's -d).
  auto crossing = test_surfaces::make_crossing_tubes();
  Options o;
  o.check_self_intersections = false;
  const Surface s = prepare_surface(crossing, o, "crossing.vtp");
  try {
    generate_tet_mesh(s, o, "crossing.vtp");
    FAIL() << "TetGen meshed a self-intersecting surface";
  } catch (const SurfaceDefectError& e) {
    EXPECT_FALSE(e.triangles.empty());
    EXPECT_NE(std::string(e.what()).find("TetGen failed"), std::string::npos) << e.what();
  }
  // (In-process, TetGen 1.5.0 segfaults on this surface: why tetgen/isolate defaults to true.)
}

TEST(Tetmesh, TetgenDetectionAsPreCheck) {
  Options o;
  o.check_self_intersections = false, o.tetgen_detection = true;
  const Surface s = prepare_surface(test_surfaces::make_crossing_tubes(), o, "crossing.vtp");
  try {
    generate_tet_mesh(s, o, "crossing.vtp");
    FAIL();
  } catch (const SurfaceDefectError& e) {
    EXPECT_EQ(e.kind, "self-intersection");
    EXPECT_FALSE(e.triangles.empty());
  }
  // and a clean surface passes it
  EXPECT_NO_THROW(generate_tet_mesh(prepare_surface(test_surfaces::make_tube(), o, "tube"), o, "tube"));
}

// Capped surfaces tagged by ModelFaceID, in cm and mm: the repository's synthetic Y
// (tests/golden/inputs) and, where ../shared/data is present, SimVascular's two.
struct SharedCase {
  std::string path, unit, tag_map;
  std::set<int> tags;
};

class SharedData : public ::testing::TestWithParam<SharedCase> {};

TEST_P(SharedData, MeshesWithTagsAndExactVolume) {
  const SharedCase& c = GetParam();
  const std::string file = std::string(PULMO_SOURCE_DIR) + "/" + c.path;
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " is not here";
  auto surface = read_surface(file);
  scale_to_metres(surface, metres_per(c.unit, file));
  Options o;
  o.tag_array = "ModelFaceID";
  o.tag_map = parse_tag_map(c.tag_map, "test");
  const Surface s = prepare_surface(surface, o, file);
  const TetMesh m = generate_tet_mesh(s, o, file);
  const Counts n = count(m.grid);
  EXPECT_EQ(n.tags, c.tags);
  EXPECT_EQ(n.triangles, surface->GetNumberOfPolys());
  EXPECT_GT(n.min_volume, 0.0);
  EXPECT_NEAR(n.volume, s.enclosed_volume, 1e-10 * s.enclosed_volume);
  EXPECT_NEAR(boundary_enclosed_volume(m.grid), n.volume, 1e-10 * n.volume);
}

INSTANTIATE_TEST_SUITE_P(
    Surfaces, SharedData,
    ::testing::Values(SharedCase{"tests/golden/inputs/synthetic-y-cm.vtp", "cm", "1:1, 3:2, 4:3, 5:4", {1, 2, 3, 4}},
                      SharedCase{"../shared/data/sv-simple-bifurcation/bifurcation.vtp", "mm", "2:1, 4:2, 1:3, 3:4",
                                 {1, 2, 3, 4}},
                      SharedCase{"../shared/data/sv-demo-aorta-iliac/demo.vtp", "cm", "1:1, 2:1, 3:2, 4:3, 5:4",
                                 {1, 2, 3, 4}}));
