// The opening coefficient c(t) of the valve (thesis 2.3, 4.3). Prescribed modes
// (Scenario Trial): instantaneous opening and closing at given times (thesis Table 4.2),
// or a (t, c) table, linearly interpolated; optionally the "on-off" behaviour of the
// sensitivity study: the closed surface vanishes once c reaches 0.5. The full-fsi mode
// advances c with the valve ODE from integrals of step n-1 (Algorithm 1); the
// hook is ValveMotion::advance, which receives those integrals.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "solver/fsi/valve/valve_dynamics.hpp"

namespace pulmo::fsi::riis {

void declare_parameters(Parameters& prm);

// The integrals of eq. 2.9 from step n-1 (computed by the solver at the band's
// quadrature points; see time/simulation.cpp).
struct ValveIntegrals {
  double fluid = 0;    // int sign(phi) (sigma n).n delta [N]
  double elastic = 0;  // int (H - H_hat - H0) delta [m]
  double mass = 0;     // int rho_Gamma g.n delta [kg]
  double area = 0;     // int delta [m^2]
};

struct ValveState {
  double c = 0, dc_dt = 0;
  double c_previous = 0;  // c^{n-1}
};

class ValveMotion {
 public:
  enum class Mode { none, instantaneous, table, full_fsi };
  explicit ValveMotion(const Parameters& prm);
  Mode mode() const { return mode_; }
  bool on_off() const { return on_off_; }
  bool needs_integrals() const { return mode_ == Mode::full_fsi; }
  // full-fsi with 'valve/coupling' = implicit: the solver advances c itself
  // (valve::implicit_valve_position / implicit_valve_velocity) instead of advance().
  bool implicit_coupling() const { return implicit_; }
  double elasticity() const { return gamma_; }
  double valve_damping() const { return ode_.valve_damping; }
  double open_fraction() const { return open_fraction_; }
  // What multiplies c' in u_Gamma = eta c' g: 0 where c jumps (instantaneous: a jump has no
  // leaflet velocity, and eta (c^n - c^{n-1})/dt would be a spike of 1/dt) or the surface
  // does not follow c (on-off), else 1.
  double leaflet_velocity_scale() const { return mode_ == Mode::instantaneous || on_off_ ? 0.0 : 1.0; }
  // c at time t for the prescribed modes.
  double prescribed(double t) const;
  // The prescribed modes' instants where c jumps or changes slope (instantaneous: the
  // opening and closing times; table: its rows' times), sorted; adaptive steps land on them.
  std::vector<double> instants() const;
  // Advance the state from t^{n-1} to t^n = t_prev + dt.
  ValveState advance(const ValveState& s, double t_prev, double dt, const ValveIntegrals& integrals) const;
  // The geometry the surface takes for state c: the fraction f c of the template's opening
  // ('valve/open fraction'; on-off: closed while visible).
  double geometric_opening(double c) const { return on_off_ ? 0.0 : open_fraction_ * c; }
  bool surface_present(double c) const { return !on_off_ || c < 0.5; }
  double last_forcing() const { return last_forcing_; }

 private:
  Mode mode_ = Mode::none;
  bool on_off_ = false;
  double open_fraction_ = 1;
  double t_open_ = 0, t_close_ = 0;
  Table table_;
  valve::ValveOdeParameters ode_;
  double gamma_ = 0;
  bool implicit_ = false;
  mutable double last_forcing_ = 0;
};

}  // namespace pulmo::fsi::riis
