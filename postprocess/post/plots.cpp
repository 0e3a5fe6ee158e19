#include "postprocess/post/plots.hpp"

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"

namespace pulmo::post {
namespace {
std::string quoted(const std::string& s) {
  std::string q;
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return "'" + q + "'";
}
std::string shell_quoted(const std::string& s) {
  std::string q;
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return "'" + q + "'";
}
size_t column_number(const PlotSpec& spec, const std::string& name) {
  auto it = std::find(spec.columns.begin(), spec.columns.end(), name);
  require_internal(it != spec.columns.end(), fmt::format("plot {}: no column '{}' in {}", spec.png, name, spec.csv));
  return static_cast<size_t>(it - spec.columns.begin()) + 1;
}
}  // namespace

void plot_png(const PlotSpec& spec) {
  static const bool have_gnuplot = std::system("command -v gnuplot > /dev/null 2>&1") == 0;
  require_input(have_gnuplot, "gnuplot is not installed: install the Debian package 'gnuplot-nox'");
  std::string gp = fmt::format(
      "set terminal pngcairo size 900,520 noenhanced font 'DejaVu Sans,11'\n"
      "set output {}\nset datafile separator ','\nset grid\nset key outside right top\n"
      "set title {}\nset xlabel {}\nset ylabel {}\n",
      quoted(spec.png), quoted(spec.title), quoted(spec.x_label), quoted(spec.y_label));
  const size_t xc = column_number(spec, spec.x_column);
  gp += "plot ";
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const auto& s = spec.series[k];
    gp += fmt::format("{}{} every ::1 using {}:(${}*{:.17g}) with lines lw 2 title {}", k ? ", " : "",
                      quoted(spec.csv), xc, column_number(spec, s.column), s.scale, quoted(s.title));
  }
  gp += "\n";
  const std::string script = spec.png.substr(0, spec.png.size() - 4) + ".gp";
  write_text_file(spec.folder + "/" + script, gp);
  const int rc = std::system(
      fmt::format("cd {} && gnuplot {} > /dev/null 2>&1", shell_quoted(spec.folder), shell_quoted(script)).c_str());
  require_internal(rc == 0, fmt::format("gnuplot failed on {} (exit {})", script, rc));
}

}  // namespace pulmo::post
