#include "solver/fsi/riis/valve_band.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pulmo::fsi::riis {
namespace {
bool boxes_meet(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  for (int d = 0; d < 3; ++d)
    if (a[2 * d + 1] < b[2 * d] || b[2 * d + 1] < a[2 * d]) return false;
  return true;
}
bool inside(const std::array<double, 6>& box, const Vec3& x) {
  for (int d = 0; d < 3; ++d)
    if (x[d] < box[2 * d] || x[d] > box[2 * d + 1]) return false;
  return true;
}
}  // namespace

ValveBand::ValveBand(const mesh::LocalMesh& mesh, std::vector<std::unique_ptr<ImmersedSurface>> surfaces,
                     BandParameters p)
    : mesh_(mesh), surfaces_(std::move(surfaces)), p_(p) {}

bool ValveBand::update(double geometric_c, bool present, double dc_dt) {
  if (surfaces_.empty()) return false;
  const bool moved = !built_ || geometric_c != c_ || present != present_;
  c_ = geometric_c;
  present_ = present;
  dc_dt_ = dc_dt;
  if (moved) {
    for (auto& s : surfaces_) s->update(c_);
    rebuild();
    built_ = true;
  }
  // u_Gamma = eta c' g changes every step even when the surface does not.
  const double scale = p_.velocity_fraction * dc_dt_;
  for (size_t k = 0; k < data_.size(); ++k)
    for (int q = 0; q < 8; ++q) data_[k].sigma_u_gamma[q] = scale * sigma_g_[k][q];
  return moved;
}

kernels::ResistiveData ValveBand::unit_velocity(LocalIndex c) const {
  kernels::ResistiveData d = data_[slot_[c]];
  for (int q = 0; q < 8; ++q) d.sigma_u_gamma[q] = p_.velocity_fraction * sigma_g_[slot_[c]][q];
  return d;
}

void ValveBand::rebuild() {
  ++version_;
  slot_.assign(mesh_.cells.size(), -1);
  data_.clear();
  sigma_g_.clear();
  samples_.clear();
  if (!present_) return;
  const double eps = p_.half_thickness, r_over_eps = p_.resistance / eps;
  std::vector<std::array<double, 6>> boxes;
  for (const auto& s : surfaces_) boxes.push_back(s->bounding_box(eps));
  const auto& quad = kernels::hex_gauss_2x2x2();
  std::array<std::array<double, 8>, 8> shape;  // N_a at Gauss point q
  for (int q = 0; q < 8; ++q) shape[q] = kernels::hex_shape(quad[q].xi);
  std::vector<Vec3> gauss_points(8);
  std::vector<BandSample> band(8);
  for (size_t c = 0; c < mesh_.cells.size(); ++c) {
    std::array<Vec3, 8> x;
    std::array<double, 6> cb{1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
    for (int a = 0; a < 8; ++a) {
      x[a] = mesh_.points[mesh_.cells[c][a]];
      for (int d = 0; d < 3; ++d) {
        cb[2 * d] = std::min(cb[2 * d], x[a][d]);
        cb[2 * d + 1] = std::max(cb[2 * d + 1], x[a][d]);
      }
    }
    kernels::ResistiveData rd;
    std::array<Vec3, 8> sg;
    sg.fill(Vec3::Zero());
    bool any = false;
    Vec3 centre = Vec3::Zero();
    for (int a = 0; a < 8; ++a) centre += 0.125 * x[a];
    double half_diagonal = 0;
    for (int a = 0; a < 8; ++a) half_diagonal = std::max(half_diagonal, (x[a] - centre).norm());
    for (size_t k = 0; k < surfaces_.size(); ++k) {
      if (!boxes_meet(cb, boxes[k])) continue;
      // The Gauss points lie within half_diagonal of the centre: one cheap test per cell,
      // then the band-only evaluation (no exact distance for points out of the band).
      if (p_.band_shortcuts && !surfaces_[k]->near(centre, eps + half_diagonal)) continue;
      for (int q = 0; q < 8; ++q) {  // positions only: hex_geometry's Jacobian was a fifth of the update
        gauss_points[q] = Vec3::Zero();
        for (int a = 0; a < 8; ++a) gauss_points[q] += shape[q][a] * x[a];
      }
      if (p_.band_shortcuts) {
        surfaces_[k]->evaluate_in_band_many(gauss_points, eps, band);
      } else {
        for (int q = 0; q < 8; ++q) band[q] = surfaces_[k]->evaluate(gauss_points[q], eps);
      }
      for (int q = 0; q < 8; ++q) {
        const auto& s = band[q];
        if (!s.in_band) continue;
        const double delta = smeared_delta(s.phi, eps);
        if (delta <= 0) continue;
        any = true;
        rd.sigma[q] += r_over_eps * delta;
        sg[q] += r_over_eps * delta * p_.open_fraction * s.g;
        samples_.push_back({static_cast<LocalIndex>(c), q, delta, s.phi >= 0 ? 1.0 : -1.0,
                            p_.open_fraction * s.g.dot(s.normal), s});
      }
    }
    if (!any) continue;
    rd.active = true;
    slot_[c] = static_cast<int>(data_.size());
    data_.push_back(rd);
    sigma_g_.push_back(sg);
  }
}

void ValveBand::node_fields(std::vector<double>& phi, std::vector<double>& delta) const {
  const double eps = p_.half_thickness;
  const size_t n = mesh_.points.size();
  phi.assign(n, std::numeric_limits<double>::quiet_NaN());
  delta.assign(n, 0.0);
  if (!present_) return;
  for (const auto& s : surfaces_) {
    const auto box = s->bounding_box(2 * eps);
    for (size_t i = 0; i < n; ++i) {
      if (!inside(box, mesh_.points[i])) continue;
      const auto b = s->evaluate(mesh_.points[i], 2 * eps);
      phi[i] = valve_geometry::nearer_phi(phi[i], b.phi);
      delta[i] += smeared_delta(b.phi, eps);
    }
  }
}

}  // namespace pulmo::fsi::riis
