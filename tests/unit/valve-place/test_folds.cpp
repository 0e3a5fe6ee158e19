// Folded triangles (on 2026-12-13, before commit 0e836e3, the resizing folded 3 triangles of patient-b's valve next to a
// commissure, and pulmo-fsi refused its inconsistently oriented normals): the detector,
// the local repair, and the refusals of pulmo-valve-open (a folded closed valve is an input
// error; an opening that folds is repaired, or a numerical error when repair is off).
#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "preprocess/valve-place/opening.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {

constexpr int grid_n = 9;           // points per side
constexpr double grid_h = 0.5e-3;   // m, spacing
constexpr int centre_point = grid_n * (grid_n / 2) + grid_n / 2;

// A flat grid_n x grid_n grid across the middle of the straight test root (well inside its
// 12 mm lumen), two consistently wound triangles per square.
vtkSmartPointer<vtkPolyData> flat_grid() {
  Points x;
  for (int j = 0; j < grid_n; ++j)
    for (int i = 0; i < grid_n; ++i) x.emplace_back((i - grid_n / 2) * grid_h, (j - grid_n / 2) * grid_h, 30e-3);
  vtkNew<vtkCellArray> polys;
  for (int j = 0; j + 1 < grid_n; ++j)
    for (int i = 0; i + 1 < grid_n; ++i) {
      const vtkIdType a = j * grid_n + i, b = a + 1, c = a + grid_n, d = c + 1;
      const vtkIdType t1[3] = {a, b, d}, t2[3] = {a, d, c};
      polys->InsertNextCell(3, t1);
      polys->InsertNextCell(3, t2);
    }
  auto s = vtkSmartPointer<vtkPolyData>::New();
  set_points(s, x);
  s->SetPolys(polys);
  return s;
}

std::vector<char> boundary_of_grid() {
  std::vector<char> pinned(grid_n * grid_n, 0);
  for (int j = 0; j < grid_n; ++j)
    for (int i = 0; i < grid_n; ++i) pinned[size_t(j * grid_n + i)] = i == 0 || j == 0 || i == grid_n - 1 || j == grid_n - 1;
  return pinned;
}

}  // namespace

TEST(Folds, AFlatOrGentlyBumpyGridHasNone) {
  auto grid = flat_grid();
  Points x = points_of(grid);
  EXPECT_TRUE(folded_triangles(triangles_of(grid), x).empty());
  for (size_t i = 0; i < x.size(); ++i) x[i].z() += 0.3 * grid_h * std::sin(double(i));  // bumps, no fold
  EXPECT_TRUE(folded_triangles(triangles_of(grid), x).empty());
}

TEST(Folds, APointPushedPastItsNeighbourFoldsItsTrianglesAndTheRepairUnfoldsThem) {
  auto grid = flat_grid();
  const auto triangles = triangles_of(grid);
  Points x = points_of(grid);
  x[centre_point].x() += 1.6 * grid_h;  // beyond its right-hand neighbour
  const std::vector<int> folded = folded_triangles(triangles, x);
  ASSERT_FALSE(folded.empty());
  for (int t : folded) {
    bool has_centre = false;
    for (auto i : triangles[size_t(t)]) has_centre |= i == centre_point || i == centre_point + 1;
    EXPECT_TRUE(has_centre) << "triangle " << t << " is not next to the moved point";
  }
  RootShape shape;
  const Lumen lumen(make_root(shape), "root");
  const std::vector<char> pinned = boundary_of_grid();
  // No rounds: nothing moves, the folds are reported back.
  Points unchanged = x;
  EXPECT_EQ(unfold_triangles(triangles, build_graph(grid), unchanged, pinned, lumen, 1e-4, 0).size(), folded.size());
  EXPECT_EQ(unchanged, x);
  int moved = 0;
  EXPECT_TRUE(unfold_triangles(triangles, build_graph(grid), x, pinned, lumen, 1e-4, 20, &moved).empty());
  EXPECT_GT(moved, 0);
  const Points original = points_of(grid);
  for (size_t i = 0; i < x.size(); ++i)
    if (pinned[i]) {
      EXPECT_EQ(x[i], original[i]) << "pinned point " << i << " moved";
    }
}

namespace {
struct PlacedRoot {
  RootShape shape;
  std::unique_ptr<Lumen> lumen;
  ValveTemplate tpl;
  Placement placement;
  Points carried;
  PlacedRoot() {
    lumen = std::make_unique<Lumen>(make_root(shape), "root");
    const std::string lm = write_temp_text(make_landmarks(shape, {}, 0.5e-3, 5, nullptr).dump(), "fold-lm.json");
    tpl = read_template(write_temp(make_test_valve({}), "fold-template.vtp"), "", true);
    placement = place_valve(tpl, *lumen, read_landmarks(lm, ""), {}, "root", lm);
    carried = carried_open_displacement(tpl, placement);
  }
  // An interior leaflet point (neither attachment nor free edge) and one of its neighbours.
  std::pair<int, int> interior_pair() const {
    vtkDataArray* att = placement.valve->GetPointData()->GetArray("Attachment");
    vtkDataArray* fe = placement.valve->GetPointData()->GetArray("FreeEdge");
    const SurfaceGraph g = build_graph(placement.valve);
    for (size_t i = 0; i < g.size(); ++i)
      if (att->GetComponent(vtkIdType(i), 0) < 0.5 && fe->GetComponent(vtkIdType(i), 0) < 0.5 && g.neighbours[i].size() == 6)
        return {int(i), g.neighbours[i][0]};
    return {-1, -1};
  }
};
}  // namespace

TEST(Folds, TheTestRootsPlacedValveHasNone) {
  PlacedRoot s;
  EXPECT_EQ(s.placement.folded_before_repair, 0);
  EXPECT_EQ(s.placement.folded_triangles, 0);
  EXPECT_EQ(s.placement.report()["folded_triangles"], 0);
}

TEST(Folds, AFoldedClosedValveIsAnInputErrorOfValveOpenNamingTheTriangles) {
  PlacedRoot s;
  const auto [i, j] = s.interior_pair();
  ASSERT_GE(i, 0);
  Points x = points_of(s.placement.valve);
  x[size_t(i)] += 2.0 * (x[size_t(j)] - x[size_t(i)]);  // past its neighbour
  vtkNew<vtkPolyData> folded;
  folded->DeepCopy(s.placement.valve);
  set_points(folded, x);
  try {
    open_valve(folded, s.carried, *s.lumen, {}, "folded.vtp");
    FAIL() << "a folded closed valve was accepted";
  } catch (const pulmo::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("folded.vtp"), std::string::npos) << m;
    EXPECT_NE(m.find("folded triangle"), std::string::npos) << m;
    EXPECT_NE(m.find("points"), std::string::npos) << m;
  }
}

TEST(Folds, AnOpeningThatFoldsIsRepairedOrWithoutRepairANumericalError) {
  PlacedRoot s;
  const auto [i, j] = s.interior_pair();
  ASSERT_GE(i, 0);
  const Points x = points_of(s.placement.valve);
  Points g(x.size(), Vec3::Zero());
  g[size_t(i)] = 2.0 * (x[size_t(j)] - x[size_t(i)]);  // the open point lands past its neighbour
  OpenOptions o;
  o.adapt_iterations = 0;  // keep the field as given: no adaptation, no smoothing
  o.unfold_rounds = 0;
  try {
    open_valve(s.placement.valve, g, *s.lumen, o, "closed.vtp");
    FAIL() << "an opening that folds was accepted without repair";
  } catch (const pulmo::NumericalError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("folded"), std::string::npos) << m;
    EXPECT_NE(m.find("triangle(s) of the open valve (triangle"), std::string::npos) << m;
    EXPECT_NE(m.find("open/unfold_rounds = 0"), std::string::npos) << m;
  }
  o.unfold_rounds = 20;
  const Opening repaired = open_valve(s.placement.valve, g, *s.lumen, o, "closed.vtp");
  EXPECT_GT(repaired.folded_before_repair, 0);
  EXPECT_EQ(repaired.folded_open, 0);
  EXPECT_GT(repaired.unfolded_points, 0);
  Points y = x;
  for (size_t k = 0; k < y.size(); ++k) y[k] += repaired.displacement[k];
  EXPECT_TRUE(folded_triangles(triangles_of(s.placement.valve), y).empty());
}
