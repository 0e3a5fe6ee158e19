// Jacobi smoothing of a point field on a surface (the job vmtk's array smoothing did in
// place, so that its result depended on the point order and could not pin points).
#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "preprocess/valve-place/surface_tools.hpp"
#include "synthetic_valve.hpp"

using namespace pulmo::valve;

namespace {

// The same mesh with point i renamed perm[i].
vtkSmartPointer<vtkPolyData> renumbered(vtkPolyData* s, const std::vector<vtkIdType>& perm) {
  vtkNew<vtkPoints> pts;
  pts->SetNumberOfPoints(s->GetNumberOfPoints());
  for (vtkIdType i = 0; i < s->GetNumberOfPoints(); ++i) pts->SetPoint(perm[size_t(i)], s->GetPoint(i));
  vtkNew<vtkCellArray> polys;
  vtkNew<vtkIdList> ids;
  // Cells in reverse order too: nothing may depend on it.
  for (vtkIdType c = s->GetNumberOfCells() - 1; c >= 0; --c) {
    s->GetCellPoints(c, ids);
    vtkNew<vtkIdList> mapped;
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) mapped->InsertNextId(perm[size_t(ids->GetId(k))]);
    polys->InsertNextCell(mapped);
  }
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(pts);
  out->SetPolys(polys);
  return out;
}

struct Fixture {
  vtkSmartPointer<vtkPolyData> mesh = synthetic::make_test_valve({});
  SurfaceGraph graph = build_graph(mesh);
  Points field;
  std::vector<char> pinned;
  Fixture() {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1, 1);
    for (size_t i = 0; i < graph.size(); ++i) {
      field.emplace_back(u(rng), u(rng), u(rng));
      pinned.push_back(i % 7 == 0);
    }
  }
};

}  // namespace

TEST(Smoothing, SameResultForAShuffledPointOrder) {
  Fixture f;
  const Points a = smooth_field(f.graph, f.field, f.pinned, 25, 0.6);
  std::vector<vtkIdType> perm(f.graph.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(4));
  auto shuffled = renumbered(f.mesh, perm);
  Points field2(f.field.size());
  std::vector<char> pinned2(f.field.size());
  for (size_t i = 0; i < perm.size(); ++i) {
    field2[size_t(perm[i])] = f.field[i];
    pinned2[size_t(perm[i])] = f.pinned[i];
  }
  const Points b = smooth_field(build_graph(shuffled), field2, pinned2, 25, 0.6);
  double worst = 0;
  for (size_t i = 0; i < perm.size(); ++i) worst = std::max(worst, (a[i] - b[size_t(perm[i])]).norm());
  EXPECT_LT(worst, 1e-13);
}

TEST(Smoothing, PinnedPointsDoNotMove) {
  Fixture f;
  const Points a = smooth_field(f.graph, f.field, f.pinned, 50, 0.8);
  int changed = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (f.pinned[i]) {
      EXPECT_EQ((a[i] - f.field[i]).norm(), 0.0);
    }
    changed += !f.pinned[i] && (a[i] - f.field[i]).norm() > 1e-6;
  }
  EXPECT_GT(changed, int(a.size()) / 2);  // and the others did
}

TEST(Smoothing, AConstantFieldIsUnchanged) {
  Fixture f;
  const Points c(f.graph.size(), Vec3(0.25, -3, 7));
  const Points a = smooth_field(f.graph, c, f.pinned, 40, 0.5);
  for (const auto& v : a) EXPECT_LT((v - Vec3(0.25, -3, 7)).norm(), 1e-14);
}

TEST(Smoothing, ReducesRoughness) {
  Fixture f;
  std::vector<char> none(f.graph.size(), 0);
  const Points a = smooth_field(f.graph, f.field, none, 30, 0.5);
  auto roughness = [&](const Points& p) {
    double s = 0;
    for (size_t i = 0; i < p.size(); ++i)
      for (int j : f.graph.neighbours[i]) s += (p[i] - p[size_t(j)]).squaredNorm();
    return s;
  };
  EXPECT_LT(roughness(a), 0.05 * roughness(f.field));
}
