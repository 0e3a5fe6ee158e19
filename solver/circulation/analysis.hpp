// What one periodic beat says: the pressure-gradient inversions (p_RV against p_AR,PUL),
// pressure statistics, volumes and flows, and the physiological classification used by
// the sensitivity sweep (thesis 1.2, 1.3 and 4.2).
#pragma once
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/table.hpp"
#include "solver/circulation/model.hpp"
#include "solver/circulation/parameters.hpp"
#include "solver/circulation/simulate.hpp"

namespace pulmo::circulation {

// Every variable of one beat at every step: the states and the algebraic variables.
struct BeatSeries {
  std::vector<double> t;                               // s, beat-relative
  std::map<std::string, std::vector<double>> values;   // by name (state_names(), p_LV, Q_MV, ...)
  const std::vector<double>& operator[](const std::string& name) const { return values.at(name); }
};
BeatSeries beat_series(const Model& m, const BeatSamples& beat);
// Names of the algebraic variables, in circulation.csv's order.
const std::vector<std::string>& algebraic_names();

struct PressureStats {
  double min = 0, max = 0, mean = 0;  // mmHg; the mean is time-averaged over the beat
};

struct BeatAnalysis {
  // Times (beat-relative, linear interpolation between steps) where p_RV - p_AR_PUL
  // changes sign: rises above zero (the pulmonary valve's opening gradient) and falls
  // below it. `opening` is the first rise in the beat, `closing` the first fall after it
  // (NaN when absent).
  std::vector<double> rises, falls;
  double opening = 0, closing = 0;
  std::map<std::string, PressureStats> pressures;  // p_LA ... p_VEN_PUL
  double lv_edv = 0, lv_esv = 0, rv_edv = 0, rv_esv = 0;  // mL (max, min over the beat)
  double lv_stroke_volume = 0, rv_stroke_volume = 0;      // mL, EDV - ESV
  double aortic_forward_volume = 0, pulmonary_forward_volume = 0;  // mL, net flow over the beat
  double cardiac_output = 0;  // L/min, LV stroke volume x beats per minute
  double rv_edp = 0;  // mmHg, p_RV at the end of diastole: tricuspid closure before ejection
};
BeatAnalysis analyse_beat(const BeatSeries& beat, double period);

// Thesis 1.2/1.3: at rest the pulmonary arterial mean is 8-20 mmHg (above 25:
// hypertension) and the RV systolic (peak) pressure 20-30 mmHg.
struct PhysiologicalRanges {
  double pa_mean_min = 8, pa_mean_max = 20, pa_hypertensive = 25;
  double rv_systolic_min = 20, rv_systolic_max = 30;
};
struct Classification {
  std::string label;   // "physiological", "not physiological" or "unstable"
  std::string reason;  // which criterion failed, with the number
};
Classification classify(const RunResult& run, const BeatAnalysis* beat,
                        const PhysiologicalRanges& ranges = {});

// bc.csv: t [s], p_in = p_RV [Pa], p_out = p_AR_PUL [Pa], one beat at every step.
Table bc_table(const BeatSeries& beat);
// circulation.csv: t and every state and algebraic variable, model units, every n-th step.
Table circulation_table(const BeatSeries& beat, long stride);
// summary.json's content.
nlohmann::json summary_json(const Setup& setup, const RunResult& run, const BeatAnalysis& beat);

}  // namespace pulmo::circulation
