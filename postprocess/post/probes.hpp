// Sampling the fields where thesis 4.3-4.4 read them by hand: means over spherical
// control volumes, the maximum velocity magnitude on a slice, and the landmarks (valve
// frame, bifurcation) that place them automatically.
#pragma once
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vtkSmartPointer.h>

class vtkUnstructuredGrid;
class vtkStaticCellLocator;
class vtkPolyData;

namespace pulmo::post {

using Vec3 = Eigen::Vector3d;

struct Sphere {
  Vec3 centre = Vec3::Zero();
  double radius = 0;  // [m]
};

// Volume mean of a point field over a sphere, by a product Gauss rule in spherical
// coordinates (Gauss-Legendre in r with weight r^2 and in cos(theta), uniform in phi):
// exact for fields linear in space, so a linear pressure gives its value at the centre.
// Quadrature points outside the mesh are dropped (the mean is over sphere and domain,
// as a ParaView clip would take it); an InputError if the centre is outside, or if more
// than `max_outside_fraction` of the sphere's volume is.
class SphereMean {
 public:
  SphereMean(vtkUnstructuredGrid* mesh, vtkStaticCellLocator* locator, const Sphere& sphere,
             double max_outside_fraction, const std::string& what);
  double mean(const std::vector<double>& scalar) const;
  double outside_fraction() const { return outside_fraction_; }
  const Sphere& sphere() const { return sphere_; }

 private:
  Sphere sphere_;
  std::vector<long long> ids_;   // 8 mesh points per quadrature point
  std::vector<double> weights_;  // 8 interpolation weights x quadrature weight
  double total_weight_ = 0, outside_fraction_ = 0;
};

// Maximum velocity magnitude on the part of a plane within `radius` of `origin` (a disc
// across the vessel): the plane cuts the mesh edges once, each cut point interpolates
// the velocity linearly along its edge.
class SliceMax {
 public:
  SliceMax(const std::vector<double>& points, const std::vector<long long>& hexes, const Vec3& origin,
           const Vec3& normal, double radius, const std::string& what);
  double max_speed(const std::vector<double>& velocity) const;
  size_t cut_points() const { return a_.size(); }

 private:
  std::vector<long long> a_, b_;
  std::vector<double> t_;
};

// The valve's frame from its surface: area-weighted centroid, mean downstream normal
// (the Normals point array, or the area-weighted triangle normals), and radius (largest
// distance of a valve point from the axis through the centroid).
struct ValveFrame {
  Vec3 centre = Vec3::Zero(), normal = Vec3::Zero();
  double radius = 0;
};
ValveFrame valve_frame(vtkPolyData* valve, const std::string& file);

// Where the centreline splits: the interior mesh point minimising the sum of the graph
// distances (along mesh edges) to the inlet and to the two largest outlets, i.e. the
// discrete Fermat-Steiner point of the three ends of a Y; then, among the points scoring
// within one inlet radius of that minimum, the one farthest from the wall (the minimiser
// itself may sit next to the wall where the score is flat across the junction; ties within
// 5% go to the lower score). Returns
// it with its distance to the nearest boundary point, wall or cap (for a default sphere
// radius). "Farthest from the wall" above means from any boundary point too.
struct Bifurcation {
  Vec3 centre = Vec3::Zero();
  double wall_distance = 0;  // to the nearest boundary point [m]
};
Bifurcation find_bifurcation(const std::vector<double>& points, const std::vector<long long>& hexes,
                             const std::vector<long long>& inlet_nodes,
                             const std::vector<std::vector<long long>>& outlet_nodes,
                             const std::vector<long long>& boundary_nodes);

}  // namespace pulmo::post
