// Beat analysis, bc.csv, the Nelder-Mead optimiser, the targets file and the sweep.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/errors.hpp"
#include "pipeline/schemas.hpp"
#include "solver/circulation/calibrate.hpp"
#include "solver/circulation/sweep.hpp"

using namespace pulmo;
using namespace pulmo::circulation;
namespace pc = pulmo::circulation;  // gtest has its own Setup

namespace {

// A synthetic beat: p_RV - p_AR_PUL = sin(2 pi t / T) - 0.5 crosses zero upwards at
// T/12 and downwards at 5T/12.
BeatSeries synthetic_beat(double T, int n) {
  BeatSeries b;
  const double pi = std::acos(-1.0);
  for (int k = 0; k <= n; ++k) b.t.push_back(T * k / n);
  for (const auto* s : state_names()) b.values[s].assign(b.t.size(), 1.0);
  for (const auto& s : algebraic_names()) b.values[s].assign(b.t.size(), 1.0);
  for (size_t k = 0; k < b.t.size(); ++k) {
    b.values["p_AR_PUL"][k] = 15;
    b.values["p_RV"][k] = 15 + 10 * (std::sin(2 * pi * b.t[k] / T) - 0.5);
    b.values["p_RA"][k] = 5;
    b.values["V_RV"][k] = 100 + 20 * std::cos(2 * pi * b.t[k] / T);
  }
  return b;
}

}  // namespace

TEST(CirculationAnalysis, InversionsAndStatistics) {
  const double T = 0.8;
  const BeatAnalysis a = analyse_beat(synthetic_beat(T, 8000), T);
  ASSERT_EQ(a.rises.size(), 1u);
  ASSERT_EQ(a.falls.size(), 1u);
  EXPECT_NEAR(a.opening, T / 12, 1e-7);  // linear interpolation error ~ dt^2 curvature
  EXPECT_NEAR(a.closing, 5 * T / 12, 1e-7);
  EXPECT_NEAR(a.pressures.at("p_AR_PUL").mean, 15, 1e-9);
  EXPECT_NEAR(a.pressures.at("p_RV").mean, 10, 1e-6);  // 15 - 5: the sine averages out
  EXPECT_NEAR(a.pressures.at("p_RV").max, 20, 1e-6);
  EXPECT_NEAR(a.rv_edv - a.rv_esv, 40, 1e-6);
}

TEST(CirculationAnalysis, BcTableIsOneBeatInPascal) {
  const BeatSeries b = synthetic_beat(0.8, 800);
  const Table bc = bc_table(b);
  EXPECT_EQ(bc.columns(), (std::vector<std::string>{"t", "p_in", "p_out", "p_ven"}));
  EXPECT_EQ(bc.rows(), 801u);
  EXPECT_EQ(bc.column("t").front(), 0.0);
  EXPECT_NEAR(bc.column("t").back(), 0.8, 1e-15);
  EXPECT_NEAR(bc.column("p_out")[5], 15 * 133.322, 1e-9);
  EXPECT_NEAR(bc.column("p_ven")[5], b["p_VEN_PUL"][5] * 133.322, 1e-9);  // the distal pressure of modelled outlets
  EXPECT_NO_THROW(schema::check_bc_table(bc));
  const Table c = circulation_table(b, 7);
  EXPECT_EQ(c.columns().size(), 21u);  // t, 12 states, 8 algebraic
  EXPECT_NEAR(c.column("t").back(), 0.8, 1e-15);  // the end is kept whatever the stride
}

TEST(CirculationCalibration, NelderMeadFindsTheRosenbrockMinimum) {
  auto rosenbrock = [](const std::vector<double>& x) {
    return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
  };
  NelderMeadOptions o;
  o.max_evaluations = 4000;
  o.tolerance = 1e-16;
  const NelderMeadResult r = nelder_mead(rosenbrock, {-1.2, 1.0}, {0.5, 0.5}, o);
  EXPECT_NEAR(r.x[0], 1.0, 1e-4);
  EXPECT_NEAR(r.x[1], 1.0, 2e-4);
  EXPECT_LT(r.f, 1e-8);
  EXPECT_LE(r.evaluations, 4000 + 3);
}

TEST(CirculationCalibration, TargetsFileIsChecked) {
  Parameters p;
  declare_parameters(p, preset("regazzoni2020"));
  const auto spec = parse_calibration_spec(nlohmann::json::parse(R"({
      "name": "x", "parameters": [{"key": "chambers/RV/tC", "min": 0, "max": 0.4}],
      "targets": [{"kind": "opening", "value": 0.17, "tolerance": 0.002},
                  {"kind": "range", "signal": "p_AR_PUL", "min": 8, "max": 30, "margin": 1}]})"),
                                           "t.json", p);
  EXPECT_EQ(spec.parameters.size(), 1u);
  EXPECT_NEAR(spec.parameters[0].step, 0.04, 1e-15);  // a tenth of the range by default
  EXPECT_EQ(spec.targets[1].describe(), "p_AR_PUL over the beat in [8, 30] mmHg");
  auto bad = [&](const char* text) {
    try {
      parse_calibration_spec(nlohmann::json::parse(text), "t.json", p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(bad(R"({"name": "x", "parameters": [{"key": "chambers/RV/tc", "min": 0, "max": 1}],
                    "targets": [{"kind": "opening", "value": 0.1, "tolerance": 0.01}]})")
                .find("did you mean 'chambers/RV/tC'"), std::string::npos);
  EXPECT_NE(bad(R"({"name": "x", "parameters": [{"key": "chambers/RV/tC", "min": 0, "max": 1}],
                    "targets": [{"kind": "peek", "signal": "p_RV"}]})").find("kind 'peek'"),
            std::string::npos);
  EXPECT_NE(bad(R"({"name": "x", "parameters": [{"key": "chambers/RV/tC", "min": 1, "max": 0}],
                    "targets": [{"kind": "opening", "value": 0.1, "tolerance": 0.01}]})")
                .find("'min' < 'max'"), std::string::npos);
}

TEST(CirculationCalibration, EvaluateTargetsScoresAMeasuredBeat) {
  const pc::Setup s = preset("regazzoni2020");
  std::vector<Target> targets(2);
  targets[0].kind = "opening", targets[0].value = 0.111, targets[0].tolerance = 0.002;
  targets[1].kind = "range", targets[1].signal = "p_AR_PUL", targets[1].min = 8, targets[1].max = 30;
  const Evaluation e = evaluate_targets(s, targets);
  ASSERT_TRUE(e.ok);
  EXPECT_TRUE(e.outcomes[0].met);    // regazzoni2020 opens at 0.1110 s
  EXPECT_FALSE(e.outcomes[1].met);   // and its p_AR_PUL peaks near 40 mmHg
  EXPECT_NEAR(e.outcomes[1].achieved, 40.4, 0.5);
  // A warm start from the periodic state with the volume restored lands on the same beat.
  const Evaluation w = evaluate_targets(s, targets, &e.run.final_state);
  EXPECT_NEAR(w.outcomes[0].achieved, e.outcomes[0].achieved, 1e-5);
  EXPECT_LT(w.run.beats, e.run.beats);
}

TEST(CirculationSweep, ParsesKeyAndListAndClassifies) {
  Parameters p;
  declare_parameters(p, preset("regazzoni2020"));
  const SweepSpec s = parse_sweep("valves/pulmonary/Rmax=1000, 75006.2", p);
  EXPECT_EQ(s.key, "valves/pulmonary/Rmax");
  EXPECT_EQ(s.values, (std::vector<double>{1000, 75006.2}));
  EXPECT_THROW(parse_sweep("valves/pulmonary/Rmx=1", p), InputError);
  EXPECT_THROW(parse_sweep("valves/pulmonary/Rmax=1,x", p), InputError);
  EXPECT_THROW(parse_sweep("valves/pulmonary/Rmax", p), InputError);
  p.set_assignment("time/dt=4e-4");  // a coarse, quick sweep
  const auto rows = run_sweep(p, parse_sweep("valves/pulmonary/Rmin=0.0075,1e7", p));
  ASSERT_EQ(rows.size(), 2u);
  // regazzoni2020's PA mean of 37.6 mmHg is hypertensive by thesis 1.3.
  EXPECT_EQ(rows[0].classification.label, "not physiological");
  EXPECT_NE(rows[0].classification.reason.find("hypertensive"), std::string::npos);
  EXPECT_EQ(rows[1].classification.label, "invalid");  // Rmin above Rmax
  const std::string md = sweep_markdown(parse_sweep("valves/pulmonary/Rmin=0.0075,1e7", p), rows);
  EXPECT_NE(md.find("| 0.0075 | not physiological |"), std::string::npos);
}
