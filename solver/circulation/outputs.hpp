// Files pulmo-circulation writes: circulation.csv, bc.csv, summary.json, pressures.png
// (and the sweep's files, see sweep.hpp). Every write is atomic; the figures are drawn
// by gnuplot (pngcairo).
#pragma once
#include <string>
#include <vector>

#include "pipeline/gnuplot.hpp"
#include "solver/circulation/analysis.hpp"

namespace pulmo::circulation {

// Writes circulation.csv, bc.csv, summary.json and (if setup.output.plot) pressures.png
// into `dir`, all or none.
void write_run_outputs(const std::string& dir, const Setup& setup, const RunResult& run,
                       const BeatSeries& beat, const BeatAnalysis& analysis);

// Draws one of pulmo-circulation's figures with pipeline/gnuplot (a failure names
// output/plot = false as the way out).
void draw_figure(const std::string& script, const std::string& what);

}  // namespace pulmo::circulation
