// The closed-loop lumped model of the whole circulation (thesis 2.6; Regazzoni et al.
// 2020, arXiv 2011.15051), exactly as written in shared/docs/model-notes.md section 2:
// four time-varying elastance chambers, four non-ideal diode valves with the atan law,
// and RLC systemic and pulmonary circuits, 12 states and 8 algebraic variables.
//
// Units are the model's own, as in the published parameter sets: mmHg, mL, mL/s, s.
// Nothing here knows about files or parameters (see parameters.hpp for that).
#pragma once
#include <array>
#include <string>

namespace pulmo::circulation {

constexpr double pascal_per_mmhg = 133.322;

// Indices of the 12 states (model-notes order).
enum StateIndex : int {
  V_LA, V_LV, V_RA, V_RV,
  p_AR_SYS, p_VEN_SYS, p_AR_PUL, p_VEN_PUL,
  Q_AR_SYS, Q_VEN_SYS, Q_AR_PUL, Q_VEN_PUL,
  state_count
};
using State = std::array<double, state_count>;
const std::array<const char*, state_count>& state_names();
// Unit of each state: "mL", "mmHg" or "mL/s".
const char* state_unit(int index);

// One chamber: E(t) = EB + EA e(t), p = E (V - V0). The activation times are fractions of
// the heartbeat period, as the published parameter sets give them.
struct Chamber {
  double EA = 0, EB = 0, V0 = 0;  // mmHg/mL, mmHg/mL, mL
  double tC = 0, TC = 0, TR = 0;  // contraction start, contraction, relaxation [x T]
};

// A diode valve: R = 10^c between Rmin (open) and Rmax (closed), mmHg s/mL.
struct Valve {
  double Rmin = 0.0075, Rmax = 75006.2;
};

// An RLC compartment pair (arterial and venous) of one circuit.
struct Circuit {
  double R_AR = 0, C_AR = 0, R_VEN = 0, C_VEN = 0, L_AR = 0, L_VEN = 0;
};

enum ChamberIndex : int { LA, LV, RA, RV, chamber_count };
enum ValveIndex : int { MV, AV, TV, PV, valve_count };
const std::array<const char*, chamber_count>& chamber_names();
const std::array<const char*, valve_count>& valve_names();

struct Model {
  double period = 0.8;    // heartbeat T [s]
  double steepness = 200; // k of the valve law [1/mmHg]
  std::array<Chamber, chamber_count> chambers;
  std::array<Valve, valve_count> valves;
  Circuit systemic, pulmonary;
  // Floor applied to every valve's Rmin [mmHg s/mL]: log10(0) is undefined, so an
  // "ideal" open valve (Rmin = 0) is modelled by this small resistance instead.
  double rmin_floor = 1e-5;
};

// The activation e(t) in [0, 1] of a chamber: contraction 0.5(1 - cos(pi a/TC)) for
// 0 <= a < TC, relaxation 0.5(1 + cos(pi b/TR)) for 0 <= b < TR, a = (t - tC) mod T,
// b = (t - tC - TC) mod T; their sum, clipped to [0, 1]. Relaxation wraps past T.
double activation(const Chamber& c, double period, double t);
// E(t) = EB + EA e(t) [mmHg/mL].
double elastance(const Chamber& c, double period, double t);

// Resistance of a valve for the pressures upstream and downstream [mmHg s/mL]:
// R = 10^c, c = log10 Rmin + (log10 Rmax - log10 Rmin)(1/2 + atan(k pi/2 (p_down - p_up))/pi).
double valve_resistance(const Valve& v, double steepness, double rmin_floor, double p_up,
                        double p_down);

// The algebraic variables at (t, state).
struct Algebraic {
  double p_LA = 0, p_LV = 0, p_RA = 0, p_RV = 0;      // mmHg
  double Q_MV = 0, Q_AV = 0, Q_TV = 0, Q_PV = 0;      // mL/s
};
Algebraic algebraic(const Model& m, double t, const State& y);

// dy/dt at (t, y).
State rhs(const Model& m, double t, const State& y);

// The flows a 3D domain sets when it replaces the pulmonary valve and the proximal artery
// (pulmo-fsi, 'circulation/coupling' = two-way) [mL/s]: `valve` leaves V_RV in place of
// Q_PV, `arterial` (the pressure outlets' total) enters C_AR,PUL in place of Q_PV, and
// `venous` (the resistance and RCR outlets' total distal flow) enters C_VEN,PUL beside
// Q_AR,PUL. The equations stay the ones below: only those three flows change.
struct ExternalFlows {
  double valve = 0, arterial = 0, venous = 0;
};

// The model with the valves' log10 resistances computed once: what the time loop calls
// (the free functions above recompute them at every call).
class PreparedModel {
 public:
  explicit PreparedModel(const Model& m);
  const Model& model() const { return m_; }
  Algebraic algebraic(double t, const State& y) const;
  State rhs(double t, const State& y) const;
  // dy/dt with the pulmonary valve's flow replaced by `external`'s (see ExternalFlows).
  State rhs(double t, const State& y, const ExternalFlows& external) const;

 private:
  State rhs(double t, const State& y, const ExternalFlows* external) const;
  double flow(int valve, double p_up, double p_down) const;
  Model m_;
  std::array<double, valve_count> log_min_{}, log_span_{};
};

// Total blood volume: chambers plus the volume C p stored in each compliance [mL].
// The equations conserve it exactly.
double total_volume(const Model& m, const State& y);

// Largest rate (1/s) of the valve-open relaxation of pressure between two compartments:
// (E_up + E_down) / Rmin over the valves, with each compliance as an elastance 1/C. An
// explicit step dt with dt * rate beyond RK4's stability interval (about 2.78) blows up.
double stiffest_rate(const Model& m);

}  // namespace pulmo::circulation
