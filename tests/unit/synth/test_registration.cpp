// The two products of pulmo-synth fit each other: the template, moved into a patient by
// the similarity that takes its StentVertices onto the exact landmark stent vertices
// (what valve placement does first, thesis 3.2.2), lies inside the lumen, with its
// commissures at the landmark commissures' azimuths and its annulus on the patient's.
#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>

#include "pipeline/schemas.hpp"
#include "preprocess/synth/artery.hpp"
#include "preprocess/synth/valve_template.hpp"

namespace {

using pulmo::synth::Vec3;

Eigen::Matrix3Xd rows_of(vtkDataArray* a) {
  Eigen::Matrix3Xd m(3, a->GetNumberOfTuples());
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    for (int c = 0; c < 3; ++c) m(c, i) = a->GetComponent(i, c);
  return m;
}

class Registration : public ::testing::TestWithParam<std::string> {};

TEST_P(Registration, TemplateMovedByTheStentLiesInsideTheArtery) {
  const auto shape = pulmo::synth::preset_shape(GetParam());
  const pulmo::synth::ArteryModel artery(shape);
  const auto landmarks = artery.exact_landmarks();
  auto valve = pulmo::synth::build_valve_template({});
  Eigen::Matrix3Xd target(3, 6);
  for (int k = 0; k < 6; ++k) target.col(k) = landmarks.stent_vertices[size_t(k)];
  const Eigen::Matrix3Xd source = rows_of(valve->GetFieldData()->GetArray(pulmo::schema::stent_vertices));
  const Eigen::Matrix4d similarity = Eigen::umeyama(source, target, true);
  auto move = [&](const Vec3& p) { return Vec3((similarity * p.homogeneous()).head<3>()); };
  // Patient -> local frame of the artery, where its lumen function lives.
  Eigen::Matrix3d r;
  for (int c = 0; c < 3; ++c) r.col(c) = artery.dir_to_patient(Vec3::Unit(c));
  auto lumen = [&](const Vec3& patient) { return artery.lumen_local(r.transpose() * (patient - shape.origin)); };

  const double scale = std::cbrt(similarity.topLeftCorner<3, 3>().determinant());
  EXPECT_NEAR(scale * 10.0, 0.5 * shape.annulus_diameter, 0.02 * 0.5 * shape.annulus_diameter);
  // The stent vertices land on the landmarks (they are a regular hexagon in both).
  for (int k = 0; k < 6; ++k) EXPECT_LT((move(source.col(k)) - target.col(k)).norm(), 0.05);
  // Every leaflet point is inside the lumen; the attachment within 5 mm of the wall.
  auto* attachment = valve->GetPointData()->GetArray(pulmo::schema::attachment);
  double deepest_attachment = 0;
  for (vtkIdType i = 0; i < valve->GetNumberOfPoints(); ++i) {
    double p[3];
    valve->GetPoint(i, p);
    const double f = lumen(move(Vec3(p[0], p[1], p[2])));
    EXPECT_LT(f, 0.0) << "point " << i;
    if (attachment->GetTuple1(i) > 0) deepest_attachment = std::min(deepest_attachment, f);
  }
  EXPECT_GT(deepest_attachment, -5.0);
  // Template commissures at the landmark commissures' azimuths (about the ring normal).
  const Eigen::Matrix3Xd comm = rows_of(valve->GetFieldData()->GetArray("Commissures"));
  const Vec3 centre = landmarks.ring_point, axis = landmarks.ring_normal;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = move(comm.col(k)) - centre, b = landmarks.commissures[size_t(k)] - centre;
    a -= a.dot(axis) * axis, b -= b.dot(axis) * axis;
    EXPECT_GT(a.normalized().dot(b.normalized()), std::cos(0.5 * M_PI / 180)) << "commissure " << k;
    EXPECT_NEAR((move(comm.col(k)) - centre).dot(axis), (landmarks.commissures[size_t(k)] - centre).dot(axis), 0.3);
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, Registration, ::testing::Values("patient-a", "patient-b"));

}  // namespace
