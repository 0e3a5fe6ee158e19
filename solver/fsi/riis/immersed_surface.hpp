// What the RIIS terms need from an immersed valve surface: its narrow-band signed
// distance, normal and opening field at a point, for the current opening coefficient.
// Two implementations: ValveLevelSet on a triangulated valve.vtp (pipeline/valve, the
// valve geometry pulmo-post measures with too), and an analytic flat disc (tests, and a
// check of the resistive terms that needs no valve file).
#pragma once
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "solver/fsi/fsi_types.hpp"
#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::fsi::riis {

using valve_geometry::BandSample;

class ImmersedSurface {
 public:
  virtual ~ImmersedSurface() = default;
  virtual void update(double c) = 0;  // move to closed + c g
  virtual std::array<double, 6> bounding_box(double margin) const = 0;
  virtual BandSample evaluate(const Vec3& x, double eps) const = 0;
  // The narrow-band shortcuts: whether any surface point is closer to x than
  // `radius` (false: a cell with centre x and half-diagonal radius - eps has no band
  // point), and evaluate for a point that may be out of the band, which then needs no
  // exact distance (in_band = false, phi unspecified). Defaults: the exact evaluate.
  virtual bool near(const Vec3& x, double radius) const { return std::abs(evaluate(x, radius).phi) <= radius; }
  virtual BandSample evaluate_in_band(const Vec3& x, double eps) const { return evaluate(x, eps); }
  // evaluate_in_band at several nearby points (a cell's Gauss points): the valve library
  // starts each search from the previous point's closest triangle.
  virtual void evaluate_in_band_many(const std::vector<Vec3>& x, double eps, std::vector<BandSample>& out) const {
    out.resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) out[i] = evaluate_in_band(x[i], eps);
  }
  // Area-weighted mean of the oriented normal and the centroid of the closed surface.
  virtual Vec3 mean_normal() const = 0;
  virtual Vec3 centroid() const = 0;
  virtual std::string source() const = 0;
};

// A flat disc of radius `radius` through `centre` with unit normal `normal` (downstream),
// opening field g constant. phi = (x - centre).n over the disc; past its rim |phi| is the
// distance to the rim with the sign of (x - centre).n, as for the leaflets' free edge.
class FlatDisc : public ImmersedSurface {
 public:
  FlatDisc(const Vec3& centre, const Vec3& normal, double radius, const Vec3& g);
  void update(double c) override { c_ = c; }
  std::array<double, 6> bounding_box(double margin) const override;
  BandSample evaluate(const Vec3& x, double eps) const override;
  Vec3 mean_normal() const override { return normal_; }
  Vec3 centroid() const override { return centre_; }
  std::string source() const override { return "flat disc"; }

 private:
  Vec3 centre_, normal_, g_;
  double radius_, c_ = 0;
};

// True when the valve dynamics library (solver/fsi/valve: the Full FSI ODE) was built
// into this pulmo-fsi.
bool have_valve_library();
// A valve.vtp through the valve geometry (pipeline/valve).
std::unique_ptr<ImmersedSurface> load_valve_surface(const std::string& path, bool need_opening_field);

// Smeared Dirac delta of half-thickness eps (thesis eq. 2.4) [1/m]: the valve geometry's.
using valve_geometry::smeared_delta;

}  // namespace pulmo::fsi::riis
