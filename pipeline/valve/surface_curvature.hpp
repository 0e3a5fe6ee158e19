// Normals and mean curvature of a triangulated surface, per vertex.
//
// Sign: H = -div n, n the oriented normal (a sphere with outward normal has H = -2/R).
//
// Method, two least-squares fits in a frame (t1, t2, n) at each vertex:
//  1. normal: a quadric height field h(u, v) = c0 + c1 u + c2 v + c3 u^2 + c4 uv + c5 v^2
//     fitted over the vertex's two-ring (three-ring where the two-ring has too few points,
//     e.g. at corners) in the frame of the angle-weighted normal; n = (-c1, -c2, 1) / W. The slope
//     terms are free of the bias the surface's quartic terms put into c3..c5.
//  2. curvature: the fitted normals of the one-ring (the fitting neighbourhood where the
//     one-ring does not surround the vertex, at boundaries) fitted linearly,
//     n(u, v) = n0 + B (u, v), and H = -div_S n = -(t1 . dn/du + t2 . dn/dv). This is exact
//     where n is linear in position (sphere, cylinder) and second-order accurate
//     otherwise; far less biased than the curvature of the quadric of step 1 (2.8 % vs
//     0.06 % on a level-3 icosphere). On a torus (normal not linear in position) the error
//     is 2.8 % of max |H| at 24 points around the tube and 0.7 % at 48.
// Neither fit needs a closed one-ring (unlike the cotangent Laplacian), so the leaflets'
// free edges and attachment lines get one-sided fits of the same kind.
#pragma once
#include <array>
#include <vector>

#include <Eigen/Core>

namespace pulmo::valve_geometry {

// Angle-weighted vertex normals (Thuermer and Wuethrich), unit, oriented by the triangles'
// winding (counter-clockwise seen from the normal's side); face unit normals and areas.
// A vertex in no triangle gets a zero normal.
void angle_weighted_normals(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<std::array<int, 3>>& triangles,
                            std::vector<Eigen::Vector3d>& vertex_normals,
                            std::vector<Eigen::Vector3d>& face_normals,
                            std::vector<double>& face_areas);

class SurfaceCurvature {
 public:
  // Precomputes each vertex's fitting neighbourhood (the topology never changes).
  SurfaceCurvature(int number_of_points, const std::vector<std::array<int, 3>>& triangles);

  // H [1/m] and fitted unit normals per vertex for the vertex positions `points`;
  // `orientation` are oriented unit vertex normals (angle_weighted_normals) that fix the
  // frame and the sign. A vertex whose fit is singular keeps its orientation normal and
  // gets the mean H of its neighbours.
  void compute(const std::vector<Eigen::Vector3d>& points,
               const std::vector<Eigen::Vector3d>& orientation, std::vector<double>& curvature,
               std::vector<Eigen::Vector3d>& normals) const;

 private:
  std::vector<int> offsets_;     // CSR: neighbours of vertex i in
  std::vector<int> neighbours_;  // neighbours_[offsets_[i] .. offsets_[i+1]) (i excluded)
  std::vector<int> one_ring_offsets_, one_ring_;
};

}  // namespace pulmo::valve_geometry
