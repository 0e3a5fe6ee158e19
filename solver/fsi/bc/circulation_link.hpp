// Two-way 3D-0D coupling ('circulation/coupling' = two-way): the 3D artery with its valve
// replaces the closed-loop model's pulmonary valve and proximal artery
// (solver/circulation/coupling.hpp). Each pressure boundary names the 0D pressure it takes:
//   the inlet             p_RV       the 3D inflow drains V_RV
//   a pressure outlet     p_AR_PUL   the outlets' total flow fills C_AR,PUL
//   a resistance or RCR   p_VEN_PUL  its distal pressure p_d; its distal flow (Q, or an RCR
//   outlet                           outlet's P_C / Rd) fills C_VEN,PUL
// The 0D state advances once per 3D step with the step's accepted flows (RK4, the same code
// as pulmo-circulation). p_RV and p_AR_PUL enter the 3D step implicitly, linearised in the
// flows (CoupledCirculation::linearise): the inlet's flux and the pressure outlets' summed
// flux are two more columns of the outlets' low-rank term (FluidSystem, MATLRC), with
// c = -dp_RV/dQ and dp_AR/dQ. p_VEN_PUL is taken at the guessed flows (C_VEN,PUL is large).
// SI outside (Pa, m^3/s), the model's units (mmHg, mL) inside.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/params.hpp"
#include "solver/circulation/coupling.hpp"
#include "solver/fsi/bc/boundary_conditions.hpp"

namespace pulmo::fsi::bc {

void declare_circulation_parameters(Parameters& prm);
bool two_way_coupling(const Parameters& prm);

class CirculationLink {
 public:
  // Reads the 0D model ('circulation/parameter file') and its state at t0 (the limit cycle,
  // or the file's initial state; none when `restarting`: restore() gives it). InputError for
  // a missing file or bad values.
  CirculationLink(const Parameters& prm, double t0, double dt, bool restarting);
  double period() const { return circulation_->model().period; }
  // Checks that every pressure boundary names a 0D pressure it may take (upstream: p_RV;
  // pressure outlets: p_AR_PUL; resistance and RCR outlets: p_VEN_PUL) and fixes the columns.
  void attach(const BoundaryConditions& bcs, int upstream_tag);
  // The boundaries whose summed flux vector is one low-rank column (FluidSystem), in order.
  std::vector<std::vector<int>> columns() const;

  // What step t_prev -> t_prev + dt imposes: pressure sources by tag [Pa] and each column's
  // implicit resistance [Pa s/m^3], from the state and the last step's flows.
  struct StepTerms {
    std::map<int, double> pressure;
    std::vector<double> resistance;
  };
  StepTerms prepare(double t_prev);
  // Advances the 0D state with the step's accepted flows: `outflow` by tag [m^3/s, out of the
  // domain] (the inlet's drains V_RV, the pressure outlets' fill C_AR,PUL, a resistance
  // outlet's fills C_VEN,PUL) and the RCR capacitors' pressures P_C^n by tag [Pa] (their
  // P_C / Rd fills C_VEN,PUL, their C P_C is blood).
  void advance(double t_prev, const std::map<int, double>& outflow, const std::map<int, double>& capacitors);

  const circulation::State& state() const { return state_; }
  // The 0D compartments plus the RCR capacitors [mL] (the rigid 3D volume is constant).
  double blood_volume() const { return volume_; }
  // Monitor columns: the 12 states (0d_V_RV, ...), p_RV and Q_TV, the step's 3D flows as the
  // 0D model took them (0d_Q_valve out of the ventricle, 0d_Q_arterial into C_AR,PUL,
  // 0d_Q_venous into C_VEN,PUL) [mL/s], and the blood volume [mL].
  // A coupled beat ended at t (--cycles): records the change of V_RV and of the whole state
  // over it, the periodicity measure of the coupled run.
  void end_beat(double t);
  std::vector<std::string> monitor_columns() const;
  std::vector<double> monitor_values(double t) const;
  nlohmann::json summary() const;
  // Checkpoint: the state, the last flows and the run's running figures.
  std::vector<double> checkpoint() const;
  void restore(const std::vector<double>& values, const std::string& where);

 private:
  std::unique_ptr<circulation::CoupledCirculation> circulation_;
  circulation::State state_{};
  circulation::ExternalFlows last_{};         // the last accepted step's flows [mL/s]
  circulation::StepLinearisation lin_{};      // of the step being solved
  const BoundaryConditions* bcs_ = nullptr;
  int inlet_tag_ = -1;
  std::vector<int> arterial_tags_, venous_tags_;
  double dt_ = 0;
  double volume_ = 0, volume_start_ = 0, volume_drift_ = 0;  // mL, mL, relative
  double mismatch_ = 0;       // largest |p_RV the 3D saw - the 0D's p_RV| [mmHg]
  double ejected_ = 0;        // int Q_valve dt over the run [mL]
  double p_rv_max_ = 0, p_ar_max_ = 0, q_valve_max_ = 0;
  circulation::State beat_start_{};
  struct Beat {
    double end_time, v_rv_change, state_change;
  };
  std::vector<Beat> beats_;
};

}  // namespace pulmo::fsi::bc
