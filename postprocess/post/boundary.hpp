// Integrals over the tagged boundary and the wall shear stress (thesis 4.5).
//
// Wall shear stress, with n the unit normal pointing out of the fluid and mu the dynamic
// viscosity:
//   tau_w = -(I - n n^T) mu (G + G^T) n,   WSS = |tau_w|,
// the tangential part of the viscous traction the fluid exerts on the wall (it points
// along the near-wall flow). On a no-slip wall (G + G^T) n and G n have the same
// tangential part, so |tau_w| equals the thesis's mu sqrt(sum_j ((grad u n) . tau_j)^2).
#pragma once
#include <array>
#include <map>
#include <vector>

#include <vtkSmartPointer.h>

#include "postprocess/post/run_folder.hpp"

class vtkPolyData;

namespace pulmo::post {

// 2 x 2 Gauss quadrature on each boundary quad (bilinear map), factored once.
class BoundaryIntegrator {
 public:
  BoundaryIntegrator(const std::vector<double>& points, const BoundaryFaces& faces);

  const std::vector<long long>& nodes() const { return nodes_; }  // boundary points, sorted
  double area(int tag) const;                                      // [m^2]
  // Flow rate out of the domain through `tag`: int u . n dA [m^3/s].
  std::map<int, double> flow_rates(const std::vector<double>& velocity) const;
  // Area-weighted mean pressure on each tag [Pa].
  std::map<int, double> mean_pressures(const std::vector<double>& pressure) const;
  // Force the fluid exerts on each tagged surface [N]: pressure part int p n dA and viscous
  // part -int mu (G + G^T) n dA; `node_grad` holds 9 values per entry of nodes().
  struct Force {
    std::array<double, 3> pressure{}, viscous{};
  };
  std::map<int, Force> forces(const std::vector<double>& pressure, const std::vector<double>& node_grad,
                              double viscosity) const;
  // Unit outward normal at each wall (tag 1) point of nodes(): area-weighted over the wall
  // quads that share it (zero vector for non-wall points).
  const std::vector<double>& wall_normals() const { return wall_normals_; }
  // Position of a global point id in nodes() (or -1).
  long local_of(long long global) const;

 private:
  const BoundaryFaces& faces_;
  std::vector<long long> nodes_;
  std::vector<double> shape_;    // 4 quadrature points x 4 shape values per quad
  std::vector<double> ndA_;      // 4 quadrature points x 3 per quad
  std::vector<double> wall_normals_;
};

// The wall as a surface of its own (points renumbered), for WSS output and images.
struct WallSurface {
  vtkSmartPointer<vtkPolyData> surface;  // quads, point ids into `nodes`
  std::vector<long long> nodes;          // global point ids
  std::vector<long> boundary_local;      // position of each wall point in BoundaryIntegrator::nodes()
};
WallSurface make_wall_surface(const std::vector<double>& points, const BoundaryFaces& faces,
                              const BoundaryIntegrator& integrator);

// tau_w at each wall point (3 per point) from the boundary gradients (9 per entry of
// BoundaryIntegrator::nodes()).
std::vector<double> wall_shear_stress(const WallSurface& wall, const BoundaryIntegrator& integrator,
                                      const std::vector<double>& node_grad, double viscosity);

// Time integrals over output steps (trapezoidal rule) giving, per wall point,
//   TAWSS = 1/T int |tau_w| dt,  OSI = 1/2 (1 - |int tau_w dt| / int |tau_w| dt),
//   RRT = 1 / ((1 - 2 OSI) TAWSS) = T / |int tau_w dt|.
class WallShearIndices {
 public:
  explicit WallShearIndices(size_t n_points) : sum_vec_(3 * n_points, 0.0), sum_mag_(n_points, 0.0) {}
  void add(double t, const std::vector<double>& tau);
  double interval() const { return last_t_ - first_t_; }
  double first_time() const { return first_t_; }
  double last_time() const { return last_t_; }
  size_t samples() const { return samples_; }
  // TAWSS [Pa], OSI [-], RRT [1/Pa], and the time-averaged WSS vector (3 per point).
  void result(std::vector<double>& tawss, std::vector<double>& osi, std::vector<double>& rrt,
              std::vector<double>& mean_vector) const;

 private:
  std::vector<double> sum_vec_, sum_mag_, prev_;
  double first_t_ = 0, last_t_ = 0;
  size_t samples_ = 0;
};

}  // namespace pulmo::post
