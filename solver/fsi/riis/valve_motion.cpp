#include "solver/fsi/riis/valve_motion.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo::fsi::riis {

void declare_parameters(Parameters& prm) {
  prm.selection("valve/motion", "instantaneous", {"none", "instantaneous", "table", "full-fsi"},
                "how c(t) is given: no valve, instantaneous opening/closing (thesis Table 4.2), a (t, c) table, "
                "or the valve ODE")
      .real("valve/opening time", 0.1718, "s", "instantaneous mode: time at which c jumps from 0 to 1")
      .real("valve/closing time", 0.4505, "s", "instantaneous mode: time at which c jumps from 1 to 0")
      .text("valve/opening table", "", "table mode: CSV file with columns t [s] and c, t strictly increasing")
      .boolean("valve/on-off", false,
               "sensitivity-study behaviour: the closed surface stays put and vanishes once c reaches 0.5")
      .real("valve/resistance", 1e4, "kg/(m s)", "resistance R of the leaflets (thesis 4.1)", 0.0)
      .real("valve/half thickness", 2.5e-3, "m", "half-thickness eps of the smeared leaflet (thesis 4.1)", 1e-6, 0.1)
      .real("valve/velocity fraction", 0.0, "",
            "eta: u_Gamma = eta c'(t) g in the resistive term (0 quasi-static, thesis 4.4; the instantaneous "
            "and on-off modes have no leaflet velocity)",
            0.0, 1.0)
      .boolean("valve/band shortcuts", true,
               "find the band with the valve library's near() per cell and evaluate_in_band() per point (same "
               "band, several times faster than the exact distance at every point of the valve's box)")
      .real("valve/initial opening", 0.0, "", "c at the start time (fresh runs)", 0.0, 1.0)
      .real("valve/open fraction", 1.0, "",
            "full-fsi: f, the surface at opening c is the closed shape displaced by f c OpenDisplacement, so c = 1 "
            "is the fraction f of the template's open configuration (the orifice the leaflets reach); the "
            "prescribed modes open fully",
            0.05, 1.0)
      .real("valve/valve damping", 0.0, "1/s", "full-fsi: damping beta of the valve ODE (not the backflow beta)",
            0.0)
      .real("valve/elasticity", 0.0, "N/m", "full-fsi: elasticity coefficient gamma", 0.0)
      .selection("valve/coupling", "explicit", {"explicit", "implicit"},
                 "full-fsi: explicit = thesis Algorithm 1 (integrals of step n-1, one RK4 step); implicit = the "
                 "fluid force's dependence on c' taken at the new step (one loose extra linear solve while the "
                 "valve moves; stable with eta > 0, valve_dynamics.hpp)")
      .real("valve/velocity solve tolerance", 1e-2, "",
            "implicit coupling: GMRES relative tolerance of A x1 = b1, the fluid's response to c' = 1 (x1 gives "
            "dF/dc' and the correction c' x1 of the solution; on patient-b 1e-2 moved Q_inlet by 1 % of its peak "
            "and c by 0.01 against 1e-5, the valve events not at all)",
            1e-12, 0.1);
}

ValveMotion::ValveMotion(const Parameters& prm) {
  const auto mode = prm.get_text("valve/motion");
  mode_ = mode == "none"            ? Mode::none
          : mode == "instantaneous" ? Mode::instantaneous
          : mode == "table"         ? Mode::table
                                    : Mode::full_fsi;
  on_off_ = prm.get_bool("valve/on-off");
  // The open fraction is the Full FSI valve's (the prescribed scenarios open as thesis 4.3).
  open_fraction_ = mode_ == Mode::full_fsi ? prm.get_real("valve/open fraction") : 1.0;
  t_open_ = prm.get_real("valve/opening time");
  t_close_ = prm.get_real("valve/closing time");
  ode_.valve_damping = prm.get_real("valve/valve damping");
  gamma_ = prm.get_real("valve/elasticity");
  implicit_ = mode_ == Mode::full_fsi && prm.get_text("valve/coupling") == "implicit";
  if (mode_ == Mode::instantaneous)
    require_input(t_close_ > t_open_, fmt::format("parameter 'valve/closing time' ({} s) must follow "
                                                  "'valve/opening time' ({} s)",
                                                  t_close_, t_open_));
  if (mode_ == Mode::table) {
    const auto file = prm.get_text("valve/opening table");
    require_input(!file.empty(), "parameter 'valve/opening table': the table mode needs a CSV file with t, c");
    table_ = read_csv(file);
    const auto& t = table_.column("t");
    const auto& c = table_.column("c");
    for (size_t i = 1; i < t.size(); ++i)
      require_input(t[i] > t[i - 1], fmt::format("'{}': times are not strictly increasing at row {}", file, i + 1));
    for (double v : c)
      require_input(v >= 0 && v <= 1, fmt::format("'{}': opening coefficient {} outside [0, 1]", file, v));
  }
}

double ValveMotion::prescribed(double t) const {
  switch (mode_) {
    case Mode::instantaneous:
      return t >= t_open_ - 1e-12 && t < t_close_ - 1e-12 ? 1.0 : 0.0;
    case Mode::table: {
      const auto& ts = table_.column("t");
      return interpolate(table_, "c", std::clamp(t, ts.front(), ts.back()));
    }
    default:
      return 0.0;
  }
}

std::vector<double> ValveMotion::instants() const {
  if (mode_ == Mode::instantaneous) return {std::min(t_open_, t_close_), std::max(t_open_, t_close_)};
  if (mode_ == Mode::table) return table_.column("t");
  return {};
}

ValveState ValveMotion::advance(const ValveState& s, double t_prev, double dt, const ValveIntegrals& in) const {
  ValveState next;
  next.c_previous = s.c;
  if (mode_ == Mode::full_fsi) {
    // Algorithm 1, step 2: one RK4 step with the integrals of step n-1 frozen.
    require_input(std::abs(in.mass) > 0,
                  "valve: the mass integral int rho_Gamma g.n delta vanishes (g = 0 or tangent to the leaflets); "
                  "the valve ODE cannot be advanced");
    const double forcing = (in.fluid - gamma_ * in.elastic) / in.mass;
    last_forcing_ = forcing;
#ifdef PULMO_HAVE_FSI_VALVE
    valve::ValveState v{s.c, s.dc_dt};
    const auto f = [forcing](double, double, double) { return forcing; };
    const auto r = valve::advance_valve_rk4(v, t_prev, dt, ode_, f);
    next.c = r.c;
    next.dc_dt = r.dc_dt;
    return next;
#else
    throw InputError("parameter 'valve/motion' = full-fsi needs the valve library (solver/fsi/valve), which this "
                     "pulmo-fsi was built without");
#endif
  }
  next.c = mode_ == Mode::none ? 0.0 : prescribed(t_prev + dt);
  next.dc_dt = (next.c - s.c) / dt;
  return next;
}

}  // namespace pulmo::fsi::riis
