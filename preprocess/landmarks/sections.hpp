// Plane sections of a closed triangle surface (the capped artery): the loops where a plane
// cuts it, chained through the crossed edges (on a closed manifold every crossed edge is
// shared by two crossed triangles, so every loop closes), and what is measured on a loop:
// enclosed area, area centroid, whether it winds around a point, where a ray from a point
// inside leaves it, and the wall radius as a function of azimuth.
#pragma once
#include <array>
#include <vector>

#include <Eigen/Dense>

class vtkPolyData;

namespace pulmo::landmarks {

using Vec3 = Eigen::Vector3d;

struct Plane {
  Vec3 point, normal;  // normal: unit
};

// A closed planar loop (the last point joins the first).
using Loop = std::vector<Vec3>;

class SurfaceCutter {
 public:
  explicit SurfaceCutter(vtkPolyData* closed);  // polygons are fanned into triangles
  // Every closed loop of the surface in the plane (open chains, which a closed manifold
  // surface never gives, are dropped).
  std::vector<Loop> cut(const Plane& plane) const;
  const std::vector<Vec3>& points() const { return x_; }
  const std::vector<std::array<int, 3>>& triangles() const { return tri_; }

 private:
  std::vector<Vec3> x_;
  std::vector<std::array<int, 3>> tri_;
};

// Orthonormal e1, e2 with e1 x e2 = n; e1 is `reference` projected into the plane when it
// is not (nearly) along n, else any perpendicular.
std::pair<Vec3, Vec3> plane_frame(const Vec3& n, const Vec3& reference);

double loop_area(const Loop& loop, const Vec3& normal);      // enclosed area (positive)
Vec3 loop_centroid(const Loop& loop, const Vec3& normal);    // area centroid, in the plane
bool loop_encloses(const Loop& loop, const Vec3& p, const Vec3& normal);  // winding number != 0
double loop_distance(const Loop& loop, const Vec3& p);       // to the nearest point of the loop
// The loop that winds around `p`; the smallest such when several do. -1 when none.
int enclosing_loop(const std::vector<Loop>& loops, const Vec3& p, const Vec3& normal);
// Where the ray from `origin` (inside the loop, in its plane) along `direction` (in the
// plane) crosses the loop last; false when it does not cross it.
bool ray_exit(const Loop& loop, const Vec3& origin, const Vec3& direction, Vec3* hit);
// The loop's radius about `centre` at n equally spaced azimuths theta_k = 2 pi k / n from
// e1 towards e2 (the farthest crossing of each ray); NaN where a ray misses the loop.
std::vector<double> radius_by_azimuth(const Loop& loop, const Vec3& centre, const Vec3& e1, const Vec3& e2,
                                      int n);
// True when every ray from `centre` crosses the loop exactly once (the loop is star-shaped
// about it), tested at n azimuths.
bool star_shaped(const Loop& loop, const Vec3& centre, const Vec3& e1, const Vec3& e2, int n = 72);

}  // namespace pulmo::landmarks
