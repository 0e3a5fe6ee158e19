// Sensitivity sweep (--sweep KEY=LIST, thesis 4.2 and Table 4.1): the model run to its
// periodic state for each value of one parameter (the pulmonary valve's Rmin or Rmax in
// the thesis), each run classified physiological / not physiological / unstable.
#pragma once
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "solver/circulation/analysis.hpp"

namespace pulmo::circulation {

struct SweepSpec {
  std::string key;
  std::vector<double> values;
};
// "valves/pulmonary/Rmin=0,1e-4,5e-4": InputError for an unknown or non-real key, an
// empty list or a non-number.
SweepSpec parse_sweep(const std::string& text, const Parameters& declared);

struct SweepRow {
  double value = 0;
  std::string problem;  // the value was rejected as a parameter (e.g. Rmin > Rmax)
  RunResult run;
  BeatAnalysis beat;
  BeatSeries series;    // the last beat, for the figures (empty when unstable)
  Classification classification;
};
std::vector<SweepRow> run_sweep(const Parameters& base, const SweepSpec& spec,
                                const PhysiologicalRanges& ranges = {});

// sweep.csv, sweep.md (the Table 4.1 analogue), sweep.json and, with plots, the figures
// sweep-pressures.png (4.2 / 4.5) and sweep-inversions.png (4.3 / 4.6), all or none.
void write_sweep_outputs(const std::string& dir, const SweepSpec& spec,
                         const std::vector<SweepRow>& rows, bool plot, double rmin_floor,
                         const PhysiologicalRanges& ranges = {});
std::string sweep_markdown(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                           const PhysiologicalRanges& ranges = {});

}  // namespace pulmo::circulation
