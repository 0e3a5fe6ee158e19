#include "postprocess/post/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <vtkCellArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"

namespace pulmo::post {
namespace {
constexpr double gauss = 0.57735026918962576451;  // 1/sqrt(3)
constexpr double gp[4][2] = {{-gauss, -gauss}, {gauss, -gauss}, {gauss, gauss}, {-gauss, gauss}};
constexpr double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
}  // namespace

BoundaryIntegrator::BoundaryIntegrator(const std::vector<double>& points, const BoundaryFaces& faces)
    : faces_(faces) {
  for (const auto& q : faces.quads) nodes_.insert(nodes_.end(), q.begin(), q.end());
  std::sort(nodes_.begin(), nodes_.end());
  nodes_.erase(std::unique(nodes_.begin(), nodes_.end()), nodes_.end());
  const size_t nq = faces.quads.size();
  shape_.resize(nq * 16);
  ndA_.resize(nq * 12);
  wall_normals_.assign(nodes_.size() * 3, 0.0);
  for (size_t f = 0; f < nq; ++f) {
    const auto& q = faces.quads[f];
    for (int g = 0; g < 4; ++g) {
      const double s = gp[g][0], t = gp[g][1];
      double ds[3] = {0, 0, 0}, dt[3] = {0, 0, 0};
      for (int a = 0; a < 4; ++a) {
        const double sa = corner[a][0], ta = corner[a][1];
        shape_[f * 16 + g * 4 + a] = 0.25 * (1 + sa * s) * (1 + ta * t);
        for (int d = 0; d < 3; ++d) {
          ds[d] += 0.25 * sa * (1 + ta * t) * points[3 * q[a] + d];
          dt[d] += 0.25 * ta * (1 + sa * s) * points[3 * q[a] + d];
        }
      }
      // Gauss weights are 1 on [-1,1]^2; ds x dt is the area element times the normal.
      double* n = &ndA_[f * 12 + g * 3];
      n[0] = ds[1] * dt[2] - ds[2] * dt[1];
      n[1] = ds[2] * dt[0] - ds[0] * dt[2];
      n[2] = ds[0] * dt[1] - ds[1] * dt[0];
      if (faces.tags[f] == 1)
        for (int a = 0; a < 4; ++a) {
          const long l = local_of(q[a]);
          for (int d = 0; d < 3; ++d) wall_normals_[3 * l + d] += shape_[f * 16 + g * 4 + a] * n[d];
        }
    }
  }
  for (size_t l = 0; l < nodes_.size(); ++l) {
    double* n = &wall_normals_[3 * l];
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0)
      for (int d = 0; d < 3; ++d) n[d] /= len;
  }
}

long BoundaryIntegrator::local_of(long long global) const {
  auto it = std::lower_bound(nodes_.begin(), nodes_.end(), global);
  return it != nodes_.end() && *it == global ? static_cast<long>(it - nodes_.begin()) : -1;
}

double BoundaryIntegrator::area(int tag) const {
  double a = 0;
  for (size_t f = 0; f < faces_.quads.size(); ++f)
    if (faces_.tags[f] == tag)
      for (int g = 0; g < 4; ++g) {
        const double* n = &ndA_[f * 12 + g * 3];
        a += std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      }
  return a;
}

std::map<int, double> BoundaryIntegrator::flow_rates(const std::vector<double>& u) const {
  std::map<int, double> q;
  for (int t : faces_.tag_set()) q[t] = 0;
  for (size_t f = 0; f < faces_.quads.size(); ++f) {
    double sum = 0;
    for (int g = 0; g < 4; ++g)
      for (int a = 0; a < 4; ++a) {
        const double N = shape_[f * 16 + g * 4 + a];
        const double* n = &ndA_[f * 12 + g * 3];
        const double* v = &u[3 * faces_.quads[f][a]];
        sum += N * (v[0] * n[0] + v[1] * n[1] + v[2] * n[2]);
      }
    q[faces_.tags[f]] += sum;
  }
  return q;
}

std::map<int, double> BoundaryIntegrator::mean_pressures(const std::vector<double>& p) const {
  std::map<int, double> num, den;
  for (size_t f = 0; f < faces_.quads.size(); ++f)
    for (int g = 0; g < 4; ++g) {
      const double* n = &ndA_[f * 12 + g * 3];
      const double dA = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      double pg = 0;
      for (int a = 0; a < 4; ++a) pg += shape_[f * 16 + g * 4 + a] * p[faces_.quads[f][a]];
      num[faces_.tags[f]] += pg * dA;
      den[faces_.tags[f]] += dA;
    }
  for (auto& [t, v] : num) v /= den[t];
  return num;
}

std::map<int, BoundaryIntegrator::Force> BoundaryIntegrator::forces(const std::vector<double>& p,
                                                                    const std::vector<double>& node_grad,
                                                                    double mu) const {
  std::map<int, Force> out;
  for (int t : faces_.tag_set()) out[t] = Force{};
  for (size_t f = 0; f < faces_.quads.size(); ++f) {
    Force& F = out[faces_.tags[f]];
    for (int g = 0; g < 4; ++g) {
      const double* n = &ndA_[f * 12 + g * 3];
      double pg = 0, S[9] = {0};
      for (int a = 0; a < 4; ++a) {
        const double N = shape_[f * 16 + g * 4 + a];
        pg += N * p[faces_.quads[f][a]];
        const double* G = &node_grad[9 * local_of(faces_.quads[f][a])];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) S[3 * i + j] += N * (G[3 * i + j] + G[3 * j + i]);
      }
      for (int i = 0; i < 3; ++i) {
        F.pressure[i] += pg * n[i];
        F.viscous[i] -= mu * (S[3 * i] * n[0] + S[3 * i + 1] * n[1] + S[3 * i + 2] * n[2]);
      }
    }
  }
  return out;
}

WallSurface make_wall_surface(const std::vector<double>& points, const BoundaryFaces& faces,
                              const BoundaryIntegrator& integrator) {
  WallSurface w;
  for (size_t f = 0; f < faces.quads.size(); ++f)
    if (faces.tags[f] == 1) w.nodes.insert(w.nodes.end(), faces.quads[f].begin(), faces.quads[f].end());
  std::sort(w.nodes.begin(), w.nodes.end());
  w.nodes.erase(std::unique(w.nodes.begin(), w.nodes.end()), w.nodes.end());
  require_input(!w.nodes.empty(), "the mesh has no wall faces (CellEntityIds 1)");
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  for (long long g : w.nodes) {
    pts->InsertNextPoint(&points[3 * g]);
    w.boundary_local.push_back(integrator.local_of(g));
  }
  auto quads = vtkSmartPointer<vtkCellArray>::New();
  for (size_t f = 0; f < faces.quads.size(); ++f) {
    if (faces.tags[f] != 1) continue;
    vtkIdType ids[4];
    for (int a = 0; a < 4; ++a)
      ids[a] = std::lower_bound(w.nodes.begin(), w.nodes.end(), faces.quads[f][a]) - w.nodes.begin();
    quads->InsertNextCell(4, ids);
  }
  w.surface = vtkSmartPointer<vtkPolyData>::New();
  w.surface->SetPoints(pts);
  w.surface->SetPolys(quads);
  return w;
}

std::vector<double> wall_shear_stress(const WallSurface& wall, const BoundaryIntegrator& integrator,
                                      const std::vector<double>& node_grad, double mu) {
  std::vector<double> tau(3 * wall.nodes.size());
  for (size_t k = 0; k < wall.nodes.size(); ++k) {
    const long l = wall.boundary_local[k];
    const double* G = &node_grad[9 * l];
    const double* n = &integrator.wall_normals()[3 * l];
    double t[3];
    for (int i = 0; i < 3; ++i) {
      t[i] = 0;
      for (int j = 0; j < 3; ++j) t[i] -= mu * (G[3 * i + j] + G[3 * j + i]) * n[j];
    }
    const double tn = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
    for (int i = 0; i < 3; ++i) tau[3 * k + i] = t[i] - tn * n[i];
  }
  return tau;
}

void WallShearIndices::add(double t, const std::vector<double>& tau) {
  if (samples_ == 0) {
    first_t_ = t;
  } else {
    const double dt = t - last_t_;
    for (size_t k = 0; k < sum_mag_.size(); ++k) {
      double m0 = 0, m1 = 0;
      for (int i = 0; i < 3; ++i) {
        sum_vec_[3 * k + i] += 0.5 * dt * (prev_[3 * k + i] + tau[3 * k + i]);
        m0 += prev_[3 * k + i] * prev_[3 * k + i];
        m1 += tau[3 * k + i] * tau[3 * k + i];
      }
      sum_mag_[k] += 0.5 * dt * (std::sqrt(m0) + std::sqrt(m1));
    }
  }
  prev_ = tau;
  last_t_ = t;
  ++samples_;
}

void WallShearIndices::result(std::vector<double>& tawss, std::vector<double>& osi, std::vector<double>& rrt,
                              std::vector<double>& mean_vector) const {
  const size_t n = sum_mag_.size();
  tawss.assign(n, 0);
  osi.assign(n, 0);
  rrt.assign(n, 0);
  mean_vector.assign(3 * n, 0);
  const double T = interval();
  for (size_t k = 0; k < n; ++k) {
    if (T <= 0) {  // one sample: the instantaneous values
      const double m = std::sqrt(prev_[3 * k] * prev_[3 * k] + prev_[3 * k + 1] * prev_[3 * k + 1] +
                                 prev_[3 * k + 2] * prev_[3 * k + 2]);
      tawss[k] = m;
      for (int i = 0; i < 3; ++i) mean_vector[3 * k + i] = prev_[3 * k + i];
      rrt[k] = m > 0 ? 1 / m : 0.0;  // undefined where WSS vanishes: 0
      continue;
    }
    const double* v = &sum_vec_[3 * k];
    const double vm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    tawss[k] = sum_mag_[k] / T;
    osi[k] = sum_mag_[k] > 0 ? 0.5 * (1 - vm / sum_mag_[k]) : 0.0;
    rrt[k] = vm > 0 ? T / vm : 0.0;  // undefined where the mean vector vanishes: 0
    for (int i = 0; i < 3; ++i) mean_vector[3 * k + i] = v[i] / T;
  }
}

}  // namespace pulmo::post
