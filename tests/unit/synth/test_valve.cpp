// pulmo-synth valve: the template's coaptation, orifice, normals, attachment and stent,
// both as generated and as committed in data/valve/template.vtp.
#include <cmath>
#include <iostream>
#include <string>

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include "pipeline/errors.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "preprocess/synth/mesh_checks.hpp"
#include "preprocess/synth/valve_template.hpp"

namespace {

using Vec3 = Eigen::Vector3d;

Vec3 point(vtkPolyData* s, vtkIdType i) {
  double p[3];
  s->GetPoint(i, p);
  return {p[0], p[1], p[2]};
}

double annulus_radius(vtkPolyData* v) { return v->GetFieldData()->GetArray("AnnulusRadius")->GetTuple1(0); }

vtkSmartPointer<vtkPolyData> opened(vtkPolyData* v) {
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->DeepCopy(v);
  auto* g = v->GetPointData()->GetArray(pulmo::schema::open_displacement);
  for (vtkIdType i = 0; i < v->GetNumberOfPoints(); ++i) {
    double d[3];
    g->GetTuple(i, d);
    const Vec3 p = point(v, i) + Vec3(d[0], d[1], d[2]);
    out->GetPoints()->SetPoint(i, p.data());
  }
  return out;
}

class Template : public ::testing::TestWithParam<std::string> {
 protected:
  vtkSmartPointer<vtkPolyData> valve() const {
    if (GetParam() == "generated") return pulmo::synth::build_valve_template({});
    return pulmo::read_surface(std::string(PULMO_SOURCE_DIR) + "/data/valve/template.vtp");
  }
};

TEST_P(Template, HasTheSchemaArraysAndAFewThousandTriangles) {
  auto v = valve();
  EXPECT_NO_THROW(pulmo::schema::check_valve_surface(v, "template", true));
  EXPECT_GT(v->GetNumberOfCells(), 2000);
  EXPECT_LT(v->GetNumberOfCells(), 10000);
  EXPECT_EQ(pulmo::length_unit_of(v).value_or(""), "mm");
  auto* fd = v->GetFieldData();
  ASSERT_NE(fd->GetArray(pulmo::schema::stent_vertices), nullptr);
  EXPECT_EQ(fd->GetArray(pulmo::schema::stent_vertices)->GetNumberOfTuples(), 6);
  EXPECT_EQ(fd->GetArray(pulmo::schema::stent_vertices)->GetNumberOfComponents(), 3);
  ASSERT_NE(fd->GetArray(pulmo::schema::stent_ring), nullptr);
  EXPECT_GE(fd->GetArray(pulmo::schema::stent_ring)->GetNumberOfTuples(), 12);
  EXPECT_EQ(fd->GetArray("Commissures")->GetNumberOfTuples(), 3);
}

TEST_P(Template, ClosedFreeEdgesMeetWithinOneMillimetreAtTwelveMillimetreRadius) {
  auto v = valve();
  const double gap = pulmo::synth::coaptation_gap(v) * 12.0 / annulus_radius(v);
  std::cout << "coaptation gap scaled to R = 12 mm: " << gap << " mm\n";
  EXPECT_LT(gap, 1.0);
  EXPECT_LT(gap, 2.5);  // the solver's eps
}

TEST_P(Template, OpenOrificeIsAtLeastSeventyPercentOfTheAnnulus) {
  auto v = valve();
  const double fraction = pulmo::synth::open_orifice_fraction(v, Vec3::Zero(), Vec3::UnitZ(), annulus_radius(v));
  std::cout << "open orifice / annulus area: " << fraction << "\n";
  EXPECT_GE(fraction, 0.70);
  // Closed, the valve leaves (almost) nothing open.
  auto closed = vtkSmartPointer<vtkPolyData>::New();
  closed->DeepCopy(v);
  closed->GetPointData()->GetArray(pulmo::schema::open_displacement)->Fill(0.0);
  EXPECT_LT(pulmo::synth::open_orifice_fraction(closed, Vec3::Zero(), Vec3::UnitZ(), annulus_radius(v)), 0.05);
}

TEST_P(Template, NormalsAreConsistentAndPointDownstream) {
  auto v = valve();
  const auto check = pulmo::synth::check_surface(v, true);
  EXPECT_EQ(check.inconsistent_edges, 0);
  EXPECT_EQ(check.nonmanifold_edges, 0);
  EXPECT_EQ(check.nonmanifold_vertices, 0);
  EXPECT_EQ(check.boundary_loops, 3);  // three separate leaflets, each a disc
  EXPECT_FALSE(check.self_intersects);
  auto* n = v->GetPointData()->GetArray(pulmo::schema::normals);
  const auto from_triangles = pulmo::synth::point_normals(v);
  for (vtkIdType i = 0; i < v->GetNumberOfPoints(); ++i) {
    double d[3];
    n->GetTuple(i, d);
    const Vec3 normal(d[0], d[1], d[2]);
    EXPECT_NEAR(normal.norm(), 1.0, 1e-6);
    EXPECT_GT(normal.z(), 0.0) << "point " << i;
    EXPECT_GT(normal.dot(from_triangles[static_cast<size_t>(i)]), 0.99) << "point " << i;
  }
  // The open configuration is a clean surface too.
  EXPECT_FALSE(pulmo::synth::check_surface(opened(v), true).self_intersects);
}

TEST_P(Template, AttachmentLiesOnTheAnnulusAndIsScalloped) {
  auto v = valve();
  const double R = annulus_radius(v);
  auto* att = v->GetPointData()->GetArray(pulmo::schema::attachment);
  auto* fe = v->GetPointData()->GetArray(pulmo::schema::free_edge);
  auto* id = v->GetPointData()->GetArray(pulmo::schema::leaflet_id);
  auto* comm = v->GetFieldData()->GetArray("Commissures");
  const double hc = comm->GetComponent(0, 2);
  int attached = 0, free_points = 0;
  double z_min = 1e9, z_max = -1e9;
  int per_leaflet[3] = {0, 0, 0};
  for (vtkIdType i = 0; i < v->GetNumberOfPoints(); ++i) {
    per_leaflet[static_cast<int>(id->GetTuple1(i))]++;
    if (fe->GetTuple1(i) > 0) ++free_points;
    if (att->GetTuple1(i) <= 0) continue;
    ++attached;
    const Vec3 p = point(v, i);
    EXPECT_NEAR(std::hypot(p.x(), p.y()), R, 1e-6 * R);
    z_min = std::min(z_min, p.z());
    z_max = std::max(z_max, p.z());
  }
  EXPECT_GT(attached, 60);
  EXPECT_GT(free_points, 60);
  EXPECT_NEAR(z_min, 0.0, 0.01 * hc);  // the nadirs
  EXPECT_NEAR(z_max, hc, 1e-9);        // the commissures
  EXPECT_EQ(per_leaflet[0], per_leaflet[1]);
  EXPECT_EQ(per_leaflet[1], per_leaflet[2]);
  // The stent: six vertices 60 degrees apart downstream of every closed point, vertex 2k
  // at commissure k's azimuth.
  auto* stent = v->GetFieldData()->GetArray(pulmo::schema::stent_vertices);
  double z_closed = -1e9;
  for (vtkIdType i = 0; i < v->GetNumberOfPoints(); ++i) z_closed = std::max(z_closed, point(v, i).z());
  for (int k = 0; k < 6; ++k) {
    const Vec3 s(stent->GetComponent(k, 0), stent->GetComponent(k, 1), stent->GetComponent(k, 2));
    EXPECT_GT(s.z(), z_closed);
    const Vec3 t(stent->GetComponent((k + 1) % 6, 0), stent->GetComponent((k + 1) % 6, 1), 0);
    const double angle = std::atan2(s.x() * t.y() - s.y() * t.x(), s.x() * t.x() + s.y() * t.y()) * 180 / M_PI;
    EXPECT_NEAR(angle, 60.0, 1e-9);
    if (k % 2 == 0) {
      const Vec3 c(comm->GetComponent(k / 2, 0), comm->GetComponent(k / 2, 1), 0);
      EXPECT_GT(c.normalized().dot(Vec3(s.x(), s.y(), 0).normalized()), 1 - 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sources, Template, ::testing::Values("generated", "committed"));

TEST(TemplateParameters, BadShapesAreRejected) {
  pulmo::synth::ValveTemplateShape s;
  s.annulus_radius = -1;
  EXPECT_THROW(pulmo::synth::validate(s), pulmo::InputError);
  s = {};
  s.commissure_height = 20;  // above the stent
  EXPECT_THROW(pulmo::synth::validate(s), pulmo::InputError);
  s = {};
  s.coaptation_gap = 3;
  EXPECT_THROW(pulmo::synth::validate(s), pulmo::InputError);
}

}  // namespace
