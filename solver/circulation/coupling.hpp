// The circulation as the 3D solver's partner in a two-way coupling (pulmo-fsi,
// 'circulation/coupling' = two-way): the 3D artery with its valve replaces the pulmonary
// valve (and, for resistance or RCR outlets, the arterial compartment), and the 0D state
// advances in lock-step with the 3D time steps with the flows the 3D step produced
// (ExternalFlows, model.hpp), by the same RK4 as pulmo-circulation.
//
// The pressures the 3D step needs at t^n depend on the flows it is solving for (the
// ventricle empties as it ejects): linearise() gives them as affine functions of the flows,
// p_RV^n(Q) = p_RV* + dp_RV/dQ (Q - Q*), from two RK4 steps per flow (finite differences),
// so that the 3D solve can take them implicitly, as resistance-like terms (svMultiPhysics'
// coupled Neumann treatment). Units are the model's: mmHg, mL, mL/s, s.
#pragma once
#include <string>

#include "solver/circulation/parameters.hpp"

namespace pulmo::circulation {

// The pressures at the end of a step as affine functions of the step's external flows.
struct StepLinearisation {
  double p_RV = 0, dp_RV_dvalve = 0;          // mmHg, mmHg s/mL (negative: ejecting lowers p_RV)
  double p_AR_PUL = 0, dp_AR_PUL_darterial = 0;  // mmHg, mmHg s/mL
  double p_VEN_PUL = 0;                        // mmHg, at the guessed flows
};

class CoupledCirculation {
 public:
  // The model of a pulmo-circulation parameter file (its circulation.used.prm, or any
  // .prm read on top of the regazzoni2020 preset) and the 3D step dt [s].
  CoupledCirculation(const Setup& setup, double dt);
  static Setup read_setup(const std::string& prm_file);

  const Model& model() const { return prepared_.model(); }
  int substeps() const { return substeps_; }
  // The state at absolute time t0 on the model's limit cycle: the 0D loop run alone until
  // periodic (pulmo-circulation's run()), sampled at t0 mod T. InputError if it does not
  // settle.
  State periodic_state(double t0) const;
  // One 3D step from (t, y): RK4 substeps with `flows` held over [t, t + dt].
  State step(double t, const State& y, const ExternalFlows& flows) const;
  StepLinearisation linearise(double t, const State& y, const ExternalFlows& guess) const;
  Algebraic algebraic(double t, const State& y) const { return prepared_.algebraic(t, y); }

 private:
  Setup setup_;
  PreparedModel prepared_;
  double dt_ = 0;
  int substeps_ = 1;
};

}  // namespace pulmo::circulation
