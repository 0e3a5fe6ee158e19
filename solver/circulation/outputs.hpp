// Files pulmo-circulation writes: circulation.csv, bc.csv, summary.json, pressures.png
// (and the sweep's files, see sweep.hpp). Every write is atomic; the figures are drawn
// by gnuplot (pngcairo).
#pragma once
#include <string>
#include <vector>

#include "solver/circulation/analysis.hpp"

namespace pulmo::circulation {

// Writes circulation.csv, bc.csv, summary.json and (if setup.output.plot) pressures.png
// into `dir`, all or none.
void write_run_outputs(const std::string& dir, const Setup& setup, const RunResult& run,
                       const BeatSeries& beat, const BeatAnalysis& analysis);

// Runs gnuplot on `script`; InputError with gnuplot's own message if it fails (gnuplot
// missing: install gnuplot-nox, or set output/plot = false).
void run_gnuplot(const std::string& script, const std::string& what);

// A gnuplot string literal for a path (single quotes, which gnuplot does not expand).
std::string gnuplot_quote(const std::string& path);

}  // namespace pulmo::circulation
