// PNG plots of CSV columns with gnuplot (pngcairo terminal; Debian's gnuplot-nox).
#pragma once
#include <string>
#include <vector>

namespace pulmo::post {

struct PlotSeries {
  std::string column;  // CSV column name (y)
  std::string title;   // legend
  double scale = 1.0;  // y multiplier (e.g. Pa -> mmHg)
};

struct PlotSpec {
  std::string folder;                // csv and png are relative to it (so the .gp reruns there)
  std::string csv;                   // data file with a header line
  std::vector<std::string> columns;  // the CSV's header, to find the series
  std::string x_column = "t";
  std::vector<PlotSeries> series;
  std::string title, x_label = "t [s]", y_label;
  std::string png;                   // output path
};

// Runs gnuplot in `folder` on a generated script (kept beside the PNG as .gp, rerunnable
// from that folder), through pipeline/gnuplot. InputError when gnuplot is missing or fails.
void plot_png(const PlotSpec& spec);

}  // namespace pulmo::post
