// Point-set geometry for placing a valve: plane and circle fits, the best rigid motion
// between paired points (Kabsch), and rigid ICP (Besl and McKay 1992).
//
// Pulmo uses its own ICP rather than vtkIterativeClosestPointTransform because it needs
// (a) a given initial motion (VTK's starts from the identity or from centroids only),
// (b) the RMS and iteration count reported exactly as its stopping test sees them, and
// (c) an SVD that handles reflections explicitly (Eigen's JacobiSVD with the det fix);
// VTK's uses a landmark transform whose mean-distance stopping test depends on the order
// of points. Closest points come from a vtkStaticPointLocator (a uniform-bin k-d search).
// All lengths are in whatever unit the points are given; nothing here assumes metres.
#pragma once
#include <vector>

#include <Eigen/Dense>

namespace pulmo::valve {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Points = std::vector<Vec3>;

struct Plane {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // unit
};

struct Circle3 {
  Vec3 centre = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // unit, sign arbitrary
  double radius = 0;
  double rms = 0;  // RMS distance of the points to the fitted circle (in 3D)
};

// A rigid motion x -> R x + t.
struct Rigid {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  Vec3 operator()(const Vec3& x) const { return R * x + t; }
  Rigid then(const Rigid& next) const { return {next.R * R, next.R * t + next.t}; }
};

// A similarity x -> s R (x - origin) + target: what maps the template to the patient.
struct Similarity {
  Mat3 R = Mat3::Identity();
  double scale = 1;
  Vec3 origin = Vec3::Zero();
  Vec3 target = Vec3::Zero();
  Vec3 operator()(const Vec3& x) const { return scale * (R * (x - origin)) + target; }
  Vec3 linear(const Vec3& v) const { return scale * (R * v); }  // for displacements
  Eigen::Matrix4d matrix() const;                               // homogeneous 4x4
  static Similarity from_matrix(const Eigen::Matrix4d& m);      // inverse of matrix()
};

Vec3 centroid(const Points& p);
// Least-squares plane (smallest singular vector of the centred points). Needs 3 points.
Plane fit_plane(const Points& p);
// Least-squares circle in 3D: plane fit, algebraic (Kasa) fit in the plane, then
// Gauss-Newton on the geometric distances. Needs 3 points not on one line.
Circle3 fit_circle(const Points& p);
// Any two unit vectors completing `n` to a right-handed orthonormal basis (e1, e2, n).
void plane_basis(const Vec3& n, Vec3& e1, Vec3& e2);
// The rotation taking unit vector a to unit vector b by the shortest arc.
Mat3 rotation_between(const Vec3& a, const Vec3& b);
Mat3 rotation_about(const Vec3& axis, double angle);  // right-hand rule, radians
double angle_between(const Vec3& a, const Vec3& b);   // radians, in [0, pi]

// The rigid motion minimising sum |R src_i + t - dst_i|^2 (Kabsch, SVD, no reflection).
Rigid best_rigid_motion(const Points& source, const Points& target);

struct IcpOptions {
  int max_iterations = 200;
  double tolerance = 1e-10;  // stop when the RMS changes by less than this (relative)
};
struct IcpResult {
  Rigid motion;  // maps source points onto the target
  double rms = 0;
  int iterations = 0;
  bool converged = false;
};
// Rigid ICP: closest target point to each moved source point, then the best rigid motion
// of the pairs, until the RMS stops decreasing. `initial` is the starting motion.
IcpResult icp(const Points& source, const Points& target, const Rigid& initial = {},
              const IcpOptions& options = {});

// Least-squares rotation angle about `axis` (through `centre`) taking the directions of
// `from` onto those of `to`, matched by the cyclic shift that fits best. Returns the
// angle (radians) and writes the RMS angular residual (radians) and the shift used.
double best_axial_rotation(const Points& from, const Points& to, const Vec3& centre,
                           const Vec3& axis, double* rms_residual = nullptr,
                           int* shift = nullptr);

}  // namespace pulmo::valve
