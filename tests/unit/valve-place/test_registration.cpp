// Circle fit, Kabsch and ICP (Besl-McKay) against known motions.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "preprocess/valve-place/registration.hpp"

using namespace pulmo::valve;

namespace {

Mat3 random_rotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0.3 * max_angle, max_angle);
  return rotation_about(Vec3(n(rng), n(rng), n(rng)).normalized(), u(rng));
}

// An asymmetric shape: points on an ellipsoid (3, 2, 1) with a bump on one side.
Points asymmetric_cloud(std::mt19937& rng, int n) {
  std::normal_distribution<double> g(0, 1);
  Points p;
  for (int i = 0; i < n; ++i) {
    Vec3 d(g(rng), g(rng), g(rng));
    d.normalize();
    Vec3 x(3 * d.x(), 2 * d.y(), d.z());
    x += 0.8 * std::exp(-4 * (d - Vec3(0.6, 0.6, 0.5).normalized()).squaredNorm()) * d;
    p.push_back(x);
  }
  return p;
}

double rotation_error(const Mat3& a, const Mat3& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

}  // namespace

TEST(CircleFit, RecoversAnExactCircleIn3D) {
  const Vec3 c(0.3, -1.2, 4.0), n = Vec3(1, 2, 2).normalized();
  Vec3 e1, e2;
  plane_basis(n, e1, e2);
  Points p;
  for (int k = 0; k < 6; ++k) p.push_back(c + 2.5 * (std::cos(k * 1.047) * e1 + std::sin(k * 1.047) * e2));
  const Circle3 f = fit_circle(p);
  EXPECT_NEAR((f.centre - c).norm(), 0, 1e-10);
  EXPECT_NEAR(f.radius, 2.5, 1e-10);
  EXPECT_NEAR(std::abs(f.normal.dot(n)), 1, 1e-12);
  EXPECT_LT(f.rms, 1e-10);
}

TEST(Kabsch, RecoversAMotionFromPairs) {
  std::mt19937 rng(3);
  const Points src = asymmetric_cloud(rng, 50);
  Rigid m{random_rotation(rng, 2.5), Vec3(1, -2, 3)};
  Points dst;
  for (const auto& x : src) dst.push_back(m(x));
  const Rigid r = best_rigid_motion(src, dst);
  EXPECT_LT(rotation_error(r.R, m.R), 1e-12);
  EXPECT_LT((r.t - m.t).norm(), 1e-12);
}

TEST(Icp, RecoversRandomRigidMotionsOfANoiseFreeSetTo1em6) {
  std::mt19937 rng(7);
  const Points src = asymmetric_cloud(rng, 600);
  for (int trial = 0; trial < 10; ++trial) {
    const Rigid truth{random_rotation(rng, 30 * M_PI / 180), Vec3(0.3, -0.2, 0.1) * (trial % 3)};
    Points dst;
    for (const auto& x : src) dst.push_back(truth(x));
    // The initial alignment the stage uses: centroids.
    const Rigid start{Mat3::Identity(), centroid(dst) - centroid(src)};
    const IcpResult r = icp(src, dst, start, {500, 1e-12});
    EXPECT_TRUE(r.converged) << "trial " << trial;
    EXPECT_LT(rotation_error(r.motion.R, truth.R), 1e-6) << "trial " << trial;
    EXPECT_LT((r.motion.t - truth.t).norm(), 1e-6) << "trial " << trial;
    EXPECT_LT(r.rms, 1e-6);
  }
}

TEST(Icp, ConvergesFromAStartRotatedBy60Degrees) {
  std::mt19937 rng(11);
  const Points src = asymmetric_cloud(rng, 600);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 8; ++trial) {
    const Mat3 R = rotation_about(Vec3(n(rng), n(rng), n(rng)).normalized(), 60 * M_PI / 180);
    const Rigid truth{R, Vec3(1, 2, -1)};
    Points dst;
    for (const auto& x : src) dst.push_back(truth(x));
    const Rigid start{Mat3::Identity(), centroid(dst) - centroid(src)};
    const IcpResult r = icp(src, dst, start, {1000, 1e-12});
    EXPECT_LT(rotation_error(r.motion.R, truth.R), 1e-6) << "trial " << trial << " rms " << r.rms;
    EXPECT_LT((r.motion.t - truth.t).norm(), 1e-6) << "trial " << trial;
  }
}

TEST(Icp, RecoversANoisyMotionToTheNoiseLevel) {
  std::mt19937 rng(5);
  const Points src = asymmetric_cloud(rng, 2000);
  const double sigma = 0.02;  // size of the shape: about 3
  std::normal_distribution<double> noise(0, sigma / std::sqrt(3.0));
  for (int trial = 0; trial < 4; ++trial) {
    const Rigid truth{random_rotation(rng, 25 * M_PI / 180), Vec3(0.5, 0.1, -0.3)};
    Points dst;
    for (const auto& x : src) dst.push_back(truth(x) + Vec3(noise(rng), noise(rng), noise(rng)));
    const Rigid start{Mat3::Identity(), centroid(dst) - centroid(src)};
    const IcpResult r = icp(src, dst, start, {500, 1e-10});
    EXPECT_LT((r.motion.t - truth.t).norm(), sigma);
    EXPECT_LT(3.0 * rotation_error(r.motion.R, truth.R), sigma);  // displacement at the tip
    EXPECT_LT(r.rms, 1.5 * sigma);
  }
}

TEST(AxialRotation, FindsTheAngleWhateverTheOrder) {
  const Vec3 c(1, 2, 3), axis = Vec3(0, 1, 1).normalized();
  Vec3 e1, e2;
  plane_basis(axis, e1, e2);
  Points from, to;
  const double angle = 37 * M_PI / 180;
  for (int k = 0; k < 3; ++k) {
    const double a = 0.3 + k * 2 * M_PI / 3;
    from.push_back(c + 5 * (std::cos(a) * e1 + std::sin(a) * e2) + 0.7 * axis);
  }
  for (int k : {2, 0, 1}) to.push_back(c + rotation_about(axis, angle) * (from[size_t(k)] - c));
  double rms = 1;
  EXPECT_NEAR(best_axial_rotation(from, to, c, axis, &rms), angle, 1e-12);
  EXPECT_LT(rms, 1e-12);
}
