// The model's pieces against model-notes section 2: activation with wrap-around, the
// valve law, the right-hand side's conservation of blood volume.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/circulation/model.hpp"
#include "solver/circulation/coupling.hpp"
#include "solver/circulation/parameters.hpp"

using namespace pulmo::circulation;
namespace pc = pulmo::circulation;  // gtest has its own Setup

TEST(CirculationModel, LeftAtriumIsStillRelaxingAtTimeZero) {
  // model-notes: with regazzoni2020 and T = 0.8 s, E_LA(0) = 0.1548, not EB = 0.09.
  const pc::Setup s = preset("regazzoni2020");
  const double e_la = elastance(s.model.chambers[LA], s.model.period, 0.0);
  EXPECT_NEAR(e_la, 0.1548, 5e-5);
  // By hand: b = (0 - 0.776) mod 0.8 = 0.024, e = 0.5 (1 + cos(pi 0.024 / 0.136)).
  const double pi = std::acos(-1.0);
  EXPECT_NEAR(e_la, 0.09 + 0.07 * 0.5 * (1 + std::cos(pi * 0.024 / 0.136)), 1e-14);
}

TEST(CirculationModel, ActivationShapeAndPeriodicity) {
  const pc::Setup s = preset("regazzoni2020");
  const Chamber& lv = s.model.chambers[LV];  // tC = 0, TC = 0.34 T, TR = 0.17 T
  const double T = s.model.period;
  EXPECT_NEAR(activation(lv, T, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(activation(lv, T, 0.34 * T / 2), 0.5, 1e-12);    // half-way up
  EXPECT_NEAR(activation(lv, T, 0.34 * T), 1.0, 1e-12);        // peak
  EXPECT_NEAR(activation(lv, T, (0.34 + 0.085) * T), 0.5, 1e-12);  // half-way down
  EXPECT_NEAR(activation(lv, T, 0.6 * T), 0.0, 1e-15);         // diastole
  for (double t : {0.013, 0.2, 0.41, 0.79})
    for (int c = 0; c < chamber_count; ++c) {
      const double e = activation(s.model.chambers[c], T, t);
      EXPECT_GE(e, 0.0);
      EXPECT_LE(e, 1.0);
      EXPECT_NEAR(e, activation(s.model.chambers[c], T, t + 3 * T), 1e-12);
      EXPECT_NEAR(e, activation(s.model.chambers[c], T, t - T), 1e-12);
    }
  // Overlapping contraction and relaxation (TC + TR = T, tC late) stay clipped to [0, 1].
  const Chamber wide{1, 1, 0, 0.9, 0.5, 0.5};
  for (double t = 0; t < T; t += 0.01) EXPECT_LE(activation(wide, T, t), 1.0);
}

TEST(CirculationModel, ValveLawBetweenRminAndRmax) {
  const Valve v{0.0075, 75006.2};
  const double k = 200, floor = 1e-5;
  // Equal pressures: c halfway, R = sqrt(Rmin Rmax).
  EXPECT_NEAR(valve_resistance(v, k, floor, 10, 10), std::sqrt(0.0075 * 75006.2), 1e-9);
  // Forward gradient of 10 mmHg: open, R within 0.2 % of Rmin; backward: Rmax.
  EXPECT_NEAR(valve_resistance(v, k, floor, 20, 10) / v.Rmin, 1.0, 2e-3);
  EXPECT_NEAR(valve_resistance(v, k, floor, 10, 20) / v.Rmax, 1.0, 2e-3);
  // k = 200: a hundredth of a mmHg already moves the resistance most of the way.
  const double pi = std::acos(-1.0);
  const double c = 0.5 + std::atan(k * pi / 2 * (-0.01)) / pi;
  EXPECT_NEAR(std::log10(valve_resistance(v, k, floor, 10.01, 10)),
              std::log10(v.Rmin) + (std::log10(v.Rmax) - std::log10(v.Rmin)) * c, 1e-12);
  // Rmin = 0 is raised to the floor.
  const Valve ideal{0.0, 75006.2};
  EXPECT_NEAR(valve_resistance(ideal, k, floor, 30, 10) / floor, 1.0, 5e-3);
}

TEST(CirculationModel, PreparedModelMatchesTheFreeFunctions) {
  const pc::Setup s = preset("baseline");
  const PreparedModel pm(s.model);
  const State d1 = rhs(s.model, 0.123, s.initial), d2 = pm.rhs(0.123, s.initial);
  for (int i = 0; i < state_count; ++i) EXPECT_NEAR(d1[i], d2[i], 1e-10 * (1 + std::abs(d1[i])));
}

TEST(CirculationModel, RightHandSideConservesVolume) {
  // d/dt (sum V + sum C p) = 0 for any state: every flow leaves one compartment and
  // enters the next.
  const pc::Setup s = preset("regazzoni2020");
  State y = s.initial;
  y[Q_AR_SYS] = 80, y[Q_VEN_SYS] = 60, y[Q_AR_PUL] = 70, y[Q_VEN_PUL] = 90;
  for (double t : {0.0, 0.1, 0.3, 0.7}) {
    const State d = rhs(s.model, t, y);
    const double dvdt = d[V_LA] + d[V_LV] + d[V_RA] + d[V_RV] +
                        s.model.systemic.C_AR * d[p_AR_SYS] + s.model.systemic.C_VEN * d[p_VEN_SYS] +
                        s.model.pulmonary.C_AR * d[p_AR_PUL] + s.model.pulmonary.C_VEN * d[p_VEN_PUL];
    EXPECT_NEAR(dvdt, 0.0, 1e-9);
  }
}

TEST(CirculationModel, ExternalFlowsReplaceOnlyThePulmonaryValve) {
  // The two-way coupling's right-hand side: with the 3D flows equal to the model's own Q_PV
  // it is the model's; otherwise the volume changes by exactly what the 3D domain took in
  // and gave back, d/dt (sum V + sum C p) = arterial + venous - valve.
  const pc::Setup s = preset("regazzoni2020");
  const PreparedModel pm(s.model);
  State y = s.initial;
  y[Q_AR_PUL] = 70, y[Q_VEN_PUL] = 90;
  const double t = 0.3;
  const double q_pv = pm.algebraic(t, y).Q_PV;
  const State own = pm.rhs(t, y), same = pm.rhs(t, y, ExternalFlows{q_pv, q_pv, 0.0});
  for (int i = 0; i < state_count; ++i) EXPECT_DOUBLE_EQ(own[i], same[i]) << state_names()[i];
  const auto volume_rate = [&](const State& d) {
    return d[V_LA] + d[V_LV] + d[V_RA] + d[V_RV] + s.model.systemic.C_AR * d[p_AR_SYS] +
           s.model.systemic.C_VEN * d[p_VEN_SYS] + s.model.pulmonary.C_AR * d[p_AR_PUL] +
           s.model.pulmonary.C_VEN * d[p_VEN_PUL];
  };
  EXPECT_NEAR(volume_rate(pm.rhs(t, y, ExternalFlows{250, 240, 0})), -10.0, 1e-9);
  EXPECT_NEAR(volume_rate(pm.rhs(t, y, ExternalFlows{250, 0, 250})), 0.0, 1e-9);
  // Only V_RV, p_AR_PUL and p_VEN_PUL see the external flows.
  const State other = pm.rhs(t, y, ExternalFlows{123, 45, 6});
  for (int i : {V_LA, V_LV, V_RA, p_AR_SYS, p_VEN_SYS, Q_AR_SYS, Q_VEN_SYS, Q_AR_PUL, Q_VEN_PUL})
    EXPECT_DOUBLE_EQ(own[i], other[i]) << state_names()[i];
  EXPECT_NEAR(other[V_RV], own[V_RV] + q_pv - 123, 1e-12 * 123);
}

TEST(CirculationCoupling, LinearisationIsTheVentricleAndArteryCompliance) {
  // While the tricuspid is shut, p_RV^n = E_RV(t^n) (V_RV^{n-1} - dt Q_valve - V0): the
  // slope is -E_RV(t^n) dt; C_AR,PUL's is dt / C_AR to O(dt^2) (the inductor's Q_AR,PUL
  // moves within the step). And a step with constant flows conserves the volume exactly.
  const pc::Setup s = preset("regazzoni2020");
  const double dt = 4e-3, t = 0.3;
  const CoupledCirculation cc(s, dt);
  const State& y = s.initial;
  ASSERT_GT(cc.algebraic(t, y).p_RV, cc.algebraic(t, y).p_RA);
  const ExternalFlows guess{200, 180, 0};
  const StepLinearisation l = cc.linearise(t, y, guess);
  const double e = elastance(s.model.chambers[RV], s.model.period, t + dt);
  EXPECT_NEAR(l.dp_RV_dvalve, -e * dt, 1e-6 * e * dt);
  EXPECT_NEAR(l.dp_AR_PUL_darterial, dt / s.model.pulmonary.C_AR, 1e-3 * dt / s.model.pulmonary.C_AR);
  const State next = cc.step(t, y, guess);
  EXPECT_NEAR(total_volume(s.model, next) - total_volume(s.model, y), (guess.arterial - guess.valve) * dt, 1e-10);
  EXPECT_NEAR(cc.algebraic(t + dt, next).p_RV, l.p_RV, 1e-12);
}
