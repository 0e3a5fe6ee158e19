// The resistive terms of the immersed valves on this rank's cells (thesis 2.2, 2.5.2):
// at each Gauss point of a cell near a valve, sigma = sum_k (R/eps) delta_k and
// sigma u_Gamma = sum_k (R/eps) delta_k eta c' g_k (several valves or leaflet surfaces ADD,
// model-notes 3). Only cells whose box meets a valve's box grown by eps are evaluated
// (narrow band); the geometry is recomputed only when the surface moves.
#pragma once
#include <memory>
#include <vector>

#include "solver/fsi/kernels/vms_element.hpp"
#include "solver/fsi/mesh/partition.hpp"
#include "solver/fsi/riis/immersed_surface.hpp"

namespace pulmo::fsi::riis {

struct BandParameters {
  double resistance = 1e4;      // R [kg/(m s)]
  double half_thickness = 2.5e-3;  // eps [m]
  double velocity_fraction = 0;    // eta
  // f ('valve/open fraction'): the surface moves by f g per unit c, so the leaflet
  // velocity is u_Gamma = eta c' f g; the surfaces themselves are updated at f c.
  double open_fraction = 1;
  bool band_shortcuts = true;      // near() per cell + evaluate_in_band (same band, faster)
};

class ValveBand {
 public:
  ValveBand(const mesh::LocalMesh& mesh, std::vector<std::unique_ptr<ImmersedSurface>> surfaces,
            BandParameters p);
  // Moves the surfaces to opening `geometric_c` (present = false: no resistive term) and
  // recomputes the band if anything changed; returns true when it did (then the level set
  // cost counts). dc_dt scales u_Gamma.
  bool update(double geometric_c, bool present, double dc_dt);
  // nullptr for a cell away from every valve.
  const kernels::ResistiveData* cell(LocalIndex c) const {
    return slot_.empty() || slot_[c] < 0 ? nullptr : &data_[slot_[c]];
  }
  // Cell c's valve data for a unit leaflet velocity (c' = 1: sigma u_Gamma = eta (R/eps)
  // delta g), for the leaflet-velocity part of the rhs (implicit coupling). c in the band.
  kernels::ResistiveData unit_velocity(LocalIndex c) const;
  long cells_in_band() const { return static_cast<long>(data_.size()); }
  bool empty() const { return surfaces_.empty(); }
  const std::vector<std::unique_ptr<ImmersedSurface>>& surfaces() const { return surfaces_; }
  const BandParameters& parameters() const { return p_; }
  // phi (nearest surface; NaN away from all boxes) and sum of delta at the local nodes.
  void node_fields(std::vector<double>& phi, std::vector<double>& delta) const;
  // Per band Gauss point: sign(phi) and delta of the nearest surface, for the valve ODE.
  struct PointSample {
    LocalIndex cell;
    int q;
    double delta, sign, g_dot_n;
    BandSample sample;  // the level set's sample there (one per surface in band at the point)
  };
  const std::vector<PointSample>& samples() const { return samples_; }
  // Incremented by every rebuild: what depends on the band's geometry can be cached by it.
  long geometry_version() const { return version_; }

 private:
  void rebuild();
  const mesh::LocalMesh& mesh_;
  std::vector<std::unique_ptr<ImmersedSurface>> surfaces_;
  BandParameters p_;
  double c_ = -1, dc_dt_ = 0;
  long version_ = 0;
  bool present_ = true, built_ = false;
  std::vector<int> slot_;
  std::vector<kernels::ResistiveData> data_;
  std::vector<std::array<Vec3, 8>> sigma_g_;  // sum (R/eps) delta g per slot and point
  std::vector<PointSample> samples_;
};

}  // namespace pulmo::fsi::riis
