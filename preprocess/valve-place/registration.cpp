#include "preprocess/valve-place/registration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStaticPointLocator.h>

#include "pipeline/errors.hpp"

namespace pulmo::valve {

Eigen::Matrix4d Similarity::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * R;
  m.topRightCorner<3, 1>() = target - scale * (R * origin);
  return m;
}

Similarity Similarity::from_matrix(const Eigen::Matrix4d& m) {
  Similarity s;
  const Mat3 A = m.topLeftCorner<3, 3>();
  s.scale = std::cbrt(A.determinant());
  require_internal(s.scale > 0, "a valve transform with a non-positive scale");
  s.R = A / s.scale;
  s.origin = Vec3::Zero();
  s.target = m.topRightCorner<3, 1>();
  return s;
}

Vec3 centroid(const Points& p) {
  Vec3 c = Vec3::Zero();
  for (const auto& x : p) c += x;
  return p.empty() ? c : Vec3(c / double(p.size()));
}

Plane fit_plane(const Points& p) {
  require_internal(p.size() >= 3, "fit_plane needs three points");
  Plane plane;
  plane.point = centroid(p);
  Eigen::MatrixXd A(p.size(), 3);
  for (size_t i = 0; i < p.size(); ++i) A.row(i) = (p[i] - plane.point).transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  plane.normal = svd.matrixV().col(2).normalized();
  return plane;
}

void plane_basis(const Vec3& n, Vec3& e1, Vec3& e2) {
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = (helper - helper.dot(n) * n).normalized();
  e2 = n.cross(e1);
}

Circle3 fit_circle(const Points& p) {
  const Plane plane = fit_plane(p);
  Vec3 e1, e2;
  plane_basis(plane.normal, e1, e2);
  const size_t n = p.size();
  std::vector<Eigen::Vector2d> q(n);
  for (size_t i = 0; i < n; ++i) q[i] = {(p[i] - plane.point).dot(e1), (p[i] - plane.point).dot(e2)};
  // Kasa: x^2 + y^2 + D x + E y + F = 0 in least squares.
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n);
  for (size_t i = 0; i < n; ++i) {
    A.row(i) << q[i].x(), q[i].y(), 1.0;
    b(i) = -q[i].squaredNorm();
  }
  const Eigen::Vector3d def = A.colPivHouseholderQr().solve(b);
  Eigen::Vector2d c(-def(0) / 2, -def(1) / 2);
  double r = std::sqrt(std::max(0.0, c.squaredNorm() - def(2)));
  require_input(std::isfinite(r) && r > 0, "the points do not determine a circle (collinear?)");
  // Gauss-Newton on r_i = |q_i - c| - r: the algebraic fit is biased for noisy arcs.
  for (int it = 0; it < 20; ++it) {
    Eigen::MatrixXd J(n, 3);
    Eigen::VectorXd res(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d d = q[i] - c;
      const double len = std::max(d.norm(), 1e-300);
      res(i) = len - r;
      J.row(i) << -d.x() / len, -d.y() / len, -1.0;
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-res);
    c += step.head<2>();
    r += step(2);
    if (step.norm() < 1e-14 * std::max(1.0, r)) break;
  }
  Circle3 circle;
  circle.centre = plane.point + c.x() * e1 + c.y() * e2;
  circle.normal = plane.normal;
  circle.radius = std::abs(r);
  double sum = 0;
  for (const auto& x : p) {
    const Vec3 d = x - circle.centre;
    const double h = d.dot(circle.normal);
    const double rho = (d - h * circle.normal).norm();
    sum += h * h + (rho - circle.radius) * (rho - circle.radius);
  }
  circle.rms = std::sqrt(sum / double(n));
  return circle;
}

Mat3 rotation_between(const Vec3& a, const Vec3& b) {
  const Vec3 u = a.normalized(), v = b.normalized();
  const double c = u.dot(v);
  if (c > 1 - 1e-15) return Mat3::Identity();
  if (c < -1 + 1e-15) {  // half turn about any axis perpendicular to u
    Vec3 e1, e2;
    plane_basis(u, e1, e2);
    return Eigen::AngleAxisd(M_PI, e1).toRotationMatrix();
  }
  const Vec3 axis = u.cross(v).normalized();
  return Eigen::AngleAxisd(std::acos(std::clamp(c, -1.0, 1.0)), axis).toRotationMatrix();
}

Mat3 rotation_about(const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Rigid best_rigid_motion(const Points& source, const Points& target) {
  require_internal(source.size() == target.size() && source.size() >= 3,
                   "best_rigid_motion needs paired point sets of three or more points");
  const Vec3 cs = centroid(source), ct = centroid(target);
  Mat3 H = Mat3::Zero();
  for (size_t i = 0; i < source.size(); ++i) H += (source[i] - cs) * (target[i] - ct).transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  // A reflection fits better for degenerate (planar, noisy) sets; a valve may not mirror.
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  Rigid m;
  m.R = svd.matrixV() * D * svd.matrixU().transpose();
  m.t = ct - m.R * cs;
  return m;
}

IcpResult icp(const Points& source, const Points& target, const Rigid& initial,
              const IcpOptions& options) {
  require_internal(source.size() >= 3 && target.size() >= 3, "ICP needs three points on each side");
  vtkNew<vtkPoints> tp;
  tp->SetDataTypeToDouble();
  for (const auto& x : target) tp->InsertNextPoint(x.data());
  vtkNew<vtkPolyData> cloud;
  cloud->SetPoints(tp);
  vtkNew<vtkStaticPointLocator> locator;
  locator->SetDataSet(cloud);
  locator->BuildLocator();

  // The size of the source: an RMS this small relative to it is an exact fit.
  const Vec3 cs = centroid(source);
  double size = 0;
  for (const auto& x : source) size += (x - cs).squaredNorm();
  size = std::sqrt(size / double(source.size()));
  IcpResult result;
  result.motion = initial;
  Points moved(source.size()), matched(source.size());
  double previous = std::numeric_limits<double>::infinity();
  for (int it = 1; it <= options.max_iterations; ++it) {
    double sum = 0;
    for (size_t i = 0; i < source.size(); ++i) {
      moved[i] = result.motion(source[i]);
      const vtkIdType j = locator->FindClosestPoint(moved[i].data());
      matched[i] = target[size_t(j)];
      sum += (moved[i] - matched[i]).squaredNorm();
    }
    const double rms_before = std::sqrt(sum / double(source.size()));
    // Motion of the moved points onto their matches, composed with the current one.
    result.motion = result.motion.then(best_rigid_motion(moved, matched));
    result.iterations = it;
    result.rms = rms_before;
    if (std::abs(previous - rms_before) <= options.tolerance * rms_before || rms_before <= 1e-12 * size) {
      result.converged = true;
      break;
    }
    previous = rms_before;
  }
  // The RMS of the final motion with its final matches.
  double sum = 0;
  for (size_t i = 0; i < source.size(); ++i) {
    const Vec3 x = result.motion(source[i]);
    sum += (x - target[size_t(locator->FindClosestPoint(x.data()))]).squaredNorm();
  }
  result.rms = std::sqrt(sum / double(source.size()));
  return result;
}

namespace {
double wrap_angle(double a) { return std::remainder(a, 2 * M_PI); }
}  // namespace

double best_axial_rotation(const Points& from, const Points& to, const Vec3& centre,
                           const Vec3& axis, double* rms_residual, int* shift) {
  require_internal(from.size() == to.size() && !from.empty(), "axial rotation needs paired sets");
  Vec3 e1, e2;
  const Vec3 n = axis.normalized();
  plane_basis(n, e1, e2);
  auto angle_of = [&](const Vec3& x) {
    const Vec3 d = x - centre;
    return std::atan2(d.dot(e2), d.dot(e1));
  };
  const size_t k = from.size();
  double best_rms = std::numeric_limits<double>::infinity(), best_angle = 0;
  int best_shift = 0;
  // A rotation keeps the cyclic order of the directions: only k shifts are candidates.
  std::vector<double> a(k), b(k);
  for (size_t i = 0; i < k; ++i) a[i] = angle_of(from[i]);
  for (size_t i = 0; i < k; ++i) b[i] = angle_of(to[i]);
  std::vector<size_t> order_a(k), order_b(k);
  for (size_t i = 0; i < k; ++i) order_a[i] = order_b[i] = i;
  std::sort(order_a.begin(), order_a.end(), [&](size_t x, size_t y) { return a[x] < a[y]; });
  std::sort(order_b.begin(), order_b.end(), [&](size_t x, size_t y) { return b[x] < b[y]; });
  for (size_t s = 0; s < k; ++s) {
    // Circular mean of the differences: the least-squares angle for small residuals.
    double sx = 0, sy = 0;
    for (size_t i = 0; i < k; ++i) {
      const double d = b[order_b[(i + s) % k]] - a[order_a[i]];
      sx += std::cos(d);
      sy += std::sin(d);
    }
    const double angle = std::atan2(sy, sx);
    double sum = 0;
    for (size_t i = 0; i < k; ++i) {
      const double r = wrap_angle(b[order_b[(i + s) % k]] - a[order_a[i]] - angle);
      sum += r * r;
    }
    const double rms = std::sqrt(sum / double(k));
    if (rms < best_rms) {
      best_rms = rms;
      best_angle = angle;
      best_shift = int(s);
    }
  }
  if (rms_residual) *rms_residual = best_rms;
  if (shift) *shift = best_shift;
  return best_angle;
}

}  // namespace pulmo::valve
