#include "solver/fsi/riis/immersed_surface.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace pulmo::fsi::riis {

FlatDisc::FlatDisc(const Vec3& centre, const Vec3& normal, double radius, const Vec3& g)
    : centre_(centre), normal_(normal.normalized()), g_(g), radius_(radius) {}

std::array<double, 6> FlatDisc::bounding_box(double margin) const {
  const Vec3 c = centre_ + c_ * g_;
  std::array<double, 6> b;
  for (int d = 0; d < 3; ++d) {
    const double half = radius_ * std::sqrt(std::max(0.0, 1.0 - normal_[d] * normal_[d])) + margin;
    b[2 * d] = c[d] - half;
    b[2 * d + 1] = c[d] + half;
  }
  return b;
}

BandSample FlatDisc::evaluate(const Vec3& x, double eps) const {
  BandSample s;
  const Vec3 d = x - (centre_ + c_ * g_);
  const double h = d.dot(normal_);
  const Vec3 in_plane = d - h * normal_;
  const double r = in_plane.norm();
  const double dist = r <= radius_ ? std::abs(h) : std::hypot(r - radius_, h);
  s.phi = h >= 0 ? dist : -dist;
  s.in_band = std::abs(s.phi) <= eps;
  s.normal = normal_;
  s.g = g_;
  return s;
}

namespace {
class ValveLibrarySurface : public ImmersedSurface {
 public:
  ValveLibrarySurface(const std::string& path, bool need_g)
      : surface_(valve_geometry::read_valve_surface(path, need_g)), level_set_(surface_) {
    double area = 0;
    Vec3 n = Vec3::Zero(), c = Vec3::Zero();
    for (const auto& t : surface_.triangles) {
      const Vec3& a = surface_.closed_points[t[0]];
      const Vec3& b = surface_.closed_points[t[1]];
      const Vec3& d = surface_.closed_points[t[2]];
      const Vec3 an = 0.5 * (b - a).cross(d - a);
      n += an;
      area += an.norm();
      c += an.norm() * (a + b + d) / 3.0;
    }
    mean_normal_ = n.norm() > 0 ? Vec3(n / n.norm()) : Vec3::Zero();
    centroid_ = area > 0 ? Vec3(c / area) : Vec3::Zero();
    level_set_.update(0.0);
  }
  void update(double c) override { level_set_.update(c); }
  std::array<double, 6> bounding_box(double margin) const override { return level_set_.bounding_box(margin); }
  BandSample evaluate(const Vec3& x, double eps) const override { return level_set_.evaluate(x, eps); }
  bool near(const Vec3& x, double radius) const override { return level_set_.near(x, radius); }
  BandSample evaluate_in_band(const Vec3& x, double eps) const override { return level_set_.evaluate_in_band(x, eps); }
  void evaluate_in_band_many(const std::vector<Vec3>& x, double eps, std::vector<BandSample>& out) const override {
    level_set_.evaluate_many(x, eps, true, out);
  }
  Vec3 mean_normal() const override { return mean_normal_; }
  Vec3 centroid() const override { return centroid_; }
  std::string source() const override { return surface_.source; }

 private:
  valve_geometry::ValveSurface surface_;
  valve_geometry::ValveLevelSet level_set_;
  Vec3 mean_normal_, centroid_;
};
}  // namespace

std::unique_ptr<ImmersedSurface> load_valve_surface(const std::string& path, bool need_opening_field) {
  return std::make_unique<ValveLibrarySurface>(path, need_opening_field);
}

#ifdef PULMO_HAVE_FSI_VALVE
bool have_valve_library() { return true; }
#else
bool have_valve_library() { return false; }
#endif

}  // namespace pulmo::fsi::riis
