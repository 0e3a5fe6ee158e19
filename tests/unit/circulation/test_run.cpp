// RK4 and the beat loop: blood volume conservation, order 4 on a smooth variant,
// self-convergence of the full model, periodic state, blow-up, Rmin = 0, and the
// pulmo-thesis preset's targets.
#include <gtest/gtest.h>

#include <cmath>

#include "solver/circulation/analysis.hpp"
#include "solver/circulation/parameters.hpp"
#include "solver/circulation/simulate.hpp"

using namespace pulmo::circulation;
namespace pc = pulmo::circulation;  // gtest has its own Setup

namespace {

double max_relative_difference(const State& a, const State& b) { return relative_change(a, b); }

// One beat from the preset's initial state at step dt.
State one_beat(const Model& m, const State& y0, double dt) {
  RunOptions o;
  o.dt = dt;
  o.beats = 1;
  const RunResult r = run(m, y0, o);
  EXPECT_EQ(r.status, RunStatus::ok) << r.failure;
  return r.final_state;
}

}  // namespace

TEST(CirculationRun, TotalVolumeConservedOverTenBeats) {
  const pc::Setup s = preset("regazzoni2020");
  RunOptions o;
  o.beats = 10;
  const RunResult r = run(s.model, s.initial, o);
  ASSERT_EQ(r.status, RunStatus::ok);
  EXPECT_EQ(r.beats, 10);
  // RK4 keeps linear invariants exactly; only rounding remains (about 1e-14).
  EXPECT_LT(r.volume_drift, 1e-9);
  EXPECT_NEAR(total_volume(s.model, r.final_state), total_volume(s.model, s.initial),
              1e-9 * total_volume(s.model, s.initial));
  std::printf("volume drift over ten beats: %.3g (relative)\n", r.volume_drift);
}

TEST(CirculationRun, Rk4IsFourthOrderOnTheSmoothVariant) {
  // k = 0.5 makes the valve law smooth; the activation's kinks sit at multiples of
  // 0.008 s, which every step below divides, so the full order shows.
  pc::Setup s = preset("regazzoni2020");
  s.model.steepness = 0.5;
  const double dts[] = {1e-3, 5e-4, 2.5e-4, 1.25e-4};
  State y[4];
  for (int i = 0; i < 4; ++i) y[i] = one_beat(s.model, s.initial, dts[i]);
  const double e1 = max_relative_difference(y[0], y[1]);
  const double e2 = max_relative_difference(y[1], y[2]);
  const double e3 = max_relative_difference(y[2], y[3]);
  std::printf("k = 0.5, successive differences over one beat: %.3e %.3e %.3e, ratios %.2f %.2f\n",
              e1, e2, e3, e1 / e2, e2 / e3);
  // Observed order log2(ratio): 4.19 and 4.10 here, approaching 4 as dt shrinks.
  EXPECT_NEAR(std::log2(e1 / e2), 4.0, 0.3);
  EXPECT_NEAR(std::log2(e2 / e3), 4.0, 0.15);
}

TEST(CirculationRun, FullModelSelfConverges) {
  // k = 200 switches a valve within a fraction of a step, so the order drops; the
  // solutions at dt and dt / 2 still agree closely over a periodic beat.
  const pc::Setup s = preset("regazzoni2020");
  RunOptions o;
  const RunResult periodic = run(s.model, s.initial, o);
  ASSERT_TRUE(periodic.periodic);
  RunOptions one = o;
  one.beats = 1;
  one.dt = 1e-4;
  const RunResult coarse = run(s.model, periodic.final_state, one);
  one.dt = 5e-5;
  const RunResult fine = run(s.model, periodic.final_state, one);
  const BeatSeries a = beat_series(s.model, coarse.last_beat), b = beat_series(s.model, fine.last_beat);
  double dp_rv = 0, dp_pa = 0;
  for (size_t k = 0; k < a.t.size(); ++k) {  // sample k of the coarse run is 2k of the fine one
    dp_rv = std::max(dp_rv, std::abs(a["p_RV"][k] - b["p_RV"][2 * k]));
    dp_pa = std::max(dp_pa, std::abs(a["p_AR_PUL"][k] - b["p_AR_PUL"][2 * k]));
  }
  const BeatAnalysis ia = analyse_beat(a, s.model.period), ib = analyse_beat(b, s.model.period);
  std::printf("dt 1e-4 vs 5e-5: max |dp_RV| %.3e, |dp_AR_PUL| %.3e mmHg, inversions %.3e %.3e s\n",
              dp_rv, dp_pa, std::abs(ia.opening - ib.opening), std::abs(ia.closing - ib.closing));
  // Measured: 7.3e-7 and 2.8e-7 mmHg, 2e-11 and 1.4e-7 s; the bounds leave a factor ~10.
  EXPECT_LT(dp_rv, 1e-5);
  EXPECT_LT(dp_pa, 1e-5);
  EXPECT_LT(std::abs(ia.opening - ib.opening), 1e-6);
  EXPECT_LT(std::abs(ia.closing - ib.closing), 2e-6);
}

TEST(CirculationRun, ReachesAPeriodicStateAndMatchesPublishedRanges) {
  // model-notes: at its limit cycle regazzoni2020 puts p_AR_PUL at about 34-40 mmHg,
  // baseline at about 24-31 (p_RV peak about 35).
  for (const char* name : {"regazzoni2020", "baseline"}) {
    const pc::Setup s = preset(name);
    const RunResult r = run(s.model, s.initial, s.run);
    ASSERT_EQ(r.status, RunStatus::ok);
    EXPECT_TRUE(r.periodic) << name;
    EXPECT_LT(r.beat_change.back(), s.run.periodic_tolerance);
    const BeatAnalysis a = analyse_beat(beat_series(s.model, r.last_beat), s.model.period);
    const auto& pa = a.pressures.at("p_AR_PUL");
    std::printf("%s: %ld beats, p_AR_PUL %.2f-%.2f, p_RV peak %.2f mmHg\n", name, r.beats, pa.min,
                pa.max, a.pressures.at("p_RV").max);
    if (std::string(name) == "regazzoni2020") {
      EXPECT_NEAR(pa.min, 34.5, 1.0);
      EXPECT_NEAR(pa.max, 40.0, 1.0);
    } else {
      EXPECT_NEAR(pa.min, 24.5, 1.0);
      EXPECT_NEAR(pa.max, 31.0, 1.0);
      EXPECT_NEAR(a.pressures.at("p_RV").max, 35.0, 1.5);
    }
  }
}

TEST(CirculationRun, BlowUpIsReportedNotThrown) {
  // dt = 0.02 s is far beyond RK4's stability for Rmin = 0.0075 (rate about 490 1/s).
  const pc::Setup s = preset("regazzoni2020");
  RunOptions o;
  o.dt = 0.02;
  o.beats = 5;
  o.adapt_substeps = false;
  const RunResult r = run(s.model, s.initial, o);
  EXPECT_EQ(r.status, RunStatus::unstable);
  EXPECT_FALSE(r.failure.empty());
  const Classification c = classify(r, nullptr);
  EXPECT_EQ(c.label, "unstable");
}

TEST(CirculationRun, RminZeroRunsOnTheFloorWithSubsteps) {
  pc::Setup s = preset("regazzoni2020");
  s.model.valves[PV].Rmin = 0;
  // Floor 1e-5: rate (0.6 + 0.1) / 1e-5 = 7e4 1/s, so dt = 1e-4 needs 4 substeps.
  EXPECT_EQ(stable_substeps(s.model, 1e-4), 4);
  const RunResult r = run(s.model, s.initial, s.run);
  ASSERT_EQ(r.status, RunStatus::ok) << r.failure;
  EXPECT_TRUE(r.periodic);
  EXPECT_LT(r.volume_drift, 1e-9);
}

TEST(CirculationRun, PulmoThesisPresetMeetsTheThesisTiming) {
  // The thesis's timing (4.2): at periodic state p_RV rises above p_AR_PUL at 0.1718 s and falls below at
  // 0.4069 s (each within 2 ms); p_AR_PUL in [8, 30] mmHg over the beat, p_RV peak in
  // [20, 35], RV end-diastolic pressure below 8.
  const pc::Setup s = preset("pulmo-thesis");
  const RunResult r = run(s.model, s.initial, s.run);
  ASSERT_EQ(r.status, RunStatus::ok);
  ASSERT_TRUE(r.periodic);
  const BeatAnalysis a = analyse_beat(beat_series(s.model, r.last_beat), s.model.period);
  std::printf("pulmo-thesis: opening %.5f s, closing %.5f s, p_AR_PUL %.2f-%.2f (mean %.2f), "
              "p_RV peak %.2f, RV EDP %.2f mmHg\n", a.opening, a.closing,
              a.pressures.at("p_AR_PUL").min, a.pressures.at("p_AR_PUL").max,
              a.pressures.at("p_AR_PUL").mean, a.pressures.at("p_RV").max, a.rv_edp);
  EXPECT_NEAR(a.opening, 0.1718, 2e-3);
  EXPECT_NEAR(a.closing, 0.4069, 2e-3);
  EXPECT_EQ(a.rises.size(), 1u);
  EXPECT_EQ(a.falls.size(), 1u);
  EXPECT_GE(a.pressures.at("p_AR_PUL").min, 8.0);
  EXPECT_LE(a.pressures.at("p_AR_PUL").max, 30.0);
  EXPECT_GE(a.pressures.at("p_RV").max, 20.0);
  EXPECT_LE(a.pressures.at("p_RV").max, 35.0);
  EXPECT_LT(a.rv_edp, 8.0);
}
