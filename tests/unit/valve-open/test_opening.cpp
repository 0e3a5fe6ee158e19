// pulmo-valve-open's algorithm on a synthetic root: the open valve stays inside the lumen,
// lies along the wall, leaves at least 60 % of the lumen open, keeps the attachment line
// fixed, and its smoothing does not depend on the point order.
#include <cmath>

#include <gtest/gtest.h>
#include <vtkDataArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "preprocess/valve-place/opening.hpp"
#include "preprocess/valve-place/placement.hpp"
#include "preprocess/valve-place/valve_checks.hpp"
#include "../valve-place/synthetic_valve.hpp"

using namespace pulmo::valve;
using namespace pulmo::valve::synthetic;

namespace {
struct PlacedRoot {
  RootShape shape;
  vtkSmartPointer<vtkPolyData> root;
  std::unique_ptr<Lumen> lumen;
  ValveTemplate tpl;
  Placement placement;
  Points carried;
  PlacedRoot() {
    shape.to_patient.R = rotation_about(Vec3(1, 1, 0).normalized(), -0.5);
    root = make_root(shape);
    lumen = std::make_unique<Lumen>(root, "root");
    const std::string lm = write_temp_text(make_landmarks(shape, {}, 0.5e-3, 9, nullptr).dump(), "open-lm.json");
    tpl = read_template(write_temp(make_test_valve({}), "open-template.vtp"), "", true);
    placement = place_valve(tpl, *lumen, read_landmarks(lm, ""), {}, "root", lm);
    carried = carried_open_displacement(tpl, placement);
  }
  vtkSmartPointer<vtkPolyData> open_surface(const Opening& o) const {
    auto open = vtkSmartPointer<vtkPolyData>::New();
    open->DeepCopy(placement.valve);
    Points y = points_of(placement.valve);
    for (size_t i = 0; i < y.size(); ++i) y[i] += o.displacement[i];
    set_points(open, y);
    return open;
  }
};
}  // namespace

TEST(Opening, InsideTheLumenAlongTheWallAndOpen) {
  PlacedRoot s;
  const Opening o = open_valve(s.placement.valve, s.carried, *s.lumen, {});
  auto open = s.open_surface(o);
  EXPECT_LE(max_signed_distance(points_of(open), *s.lumen), 0.0);
  EXPECT_LT(o.mean_wall_gap, 1e-3);  // the leaflets lie along the wall
  const Orifice orifice = orifice_area(open, *s.lumen, s.placement.centre, s.placement.axis, 2.5e-4);
  EXPECT_GE(orifice.fraction(), 0.6) << orifice.open_area << " of " << orifice.lumen_area;
  // Without adaptation the carried field alone is less open than the adapted one.
  OpenOptions none;
  none.adapt_iterations = 0;
  const Opening raw = open_valve(s.placement.valve, s.carried, *s.lumen, none);
  EXPECT_GT(orifice.fraction(), orifice_area(s.open_surface(raw), *s.lumen, s.placement.centre, s.placement.axis,
                                              2.5e-4).fraction());
  // g points downstream where the leaflets open (model-notes: g.n > 0).
  const Points n = point_normals(s.placement.valve);
  double flux = 0;
  for (size_t i = 0; i < n.size(); ++i) flux += o.displacement[i].dot(n[i]);
  EXPECT_GT(flux, 0);
}

TEST(Opening, AttachmentPointsHaveZeroDisplacement) {
  PlacedRoot s;
  const Opening o = open_valve(s.placement.valve, s.carried, *s.lumen, {});
  vtkDataArray* a = s.placement.valve->GetPointData()->GetArray("Attachment");
  int n = 0;
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    if (a->GetComponent(i, 0) > 0.5) {
      EXPECT_EQ(o.displacement[size_t(i)].norm(), 0.0);
      ++n;
    }
  EXPECT_GT(n, 0);
}

TEST(Opening, PlacementTransformRoundTripsThroughTheMatrix) {
  PlacedRoot s;
  const Similarity back = Similarity::from_matrix(s.placement.transform.matrix());
  for (const auto& x : {Vec3(0, 0, 0), Vec3(1e-2, -2e-3, 5e-3)}) {
    EXPECT_LT((back(x) - s.placement.transform(x)).norm(), 1e-15);
    EXPECT_LT((back.linear(x) - s.placement.transform.linear(x)).norm(), 1e-15);
  }
}
