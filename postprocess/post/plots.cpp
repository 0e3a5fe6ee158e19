#include "postprocess/post/plots.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/gnuplot.hpp"

namespace pulmo::post {
namespace {
size_t column_number(const PlotSpec& spec, const std::string& name) {
  auto it = std::find(spec.columns.begin(), spec.columns.end(), name);
  require_internal(it != spec.columns.end(), fmt::format("plot {}: no column '{}' in {}", spec.png, name, spec.csv));
  return static_cast<size_t>(it - spec.columns.begin()) + 1;
}
}  // namespace

void plot_png(const PlotSpec& spec) {
  std::string gp = fmt::format(
      "set terminal pngcairo size 900,520 noenhanced font 'DejaVu Sans,11'\n"
      "set output {}\nset datafile separator ','\nset grid\nset key outside right top\n"
      "set title {}\nset xlabel {}\nset ylabel {}\n",
      gnuplot_quote(spec.png), gnuplot_quote(spec.title), gnuplot_quote(spec.x_label), gnuplot_quote(spec.y_label));
  const size_t xc = column_number(spec, spec.x_column);
  gp += "plot ";
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const auto& s = spec.series[k];
    gp += fmt::format("{}{} every ::1 using {}:(${}*{:.17g}) with lines lw 2 title {}", k ? ", " : "",
                      gnuplot_quote(spec.csv), xc, column_number(spec, s.column), s.scale, gnuplot_quote(s.title));
  }
  gp += "\n";
  run_gnuplot(gp, {spec.png, spec.folder, spec.png.substr(0, spec.png.size() - 4) + ".gp", ""});
}

}  // namespace pulmo::post
