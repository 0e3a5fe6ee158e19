#include "solver/circulation/outputs.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/schemas.hpp"

namespace pulmo::circulation {
namespace {

std::string pressures_script(const std::string& data, const std::string& png,
                             const BeatAnalysis& a, double period) {
  std::string s = "set terminal pngcairo size 900,560 font 'Sans,11'\n";
  s += "set output " + gnuplot_quote(png) + "\n";
  s += "set datafile separator ','\n";
  s += "set title 'Boundary pressures from the 0D circulation (one periodic beat)'\n";
  s += "set xlabel 't [s]'\nset ylabel 'pressure [mmHg]'\nset grid\nset key top right\n";
  s += fmt::format("set xrange [0:{}]\n", period);
  int tag = 1;
  for (double t : a.rises)
    s += fmt::format("set arrow {} from {},graph 0 to {},graph 1 nohead dt 2 lc rgb '#2a9d8f'\n", tag++, t, t);
  for (double t : a.falls)
    s += fmt::format("set arrow {} from {},graph 0 to {},graph 1 nohead dt 2 lc rgb '#e76f51'\n", tag++, t, t);
  s += fmt::format("plot {} using 1:2 skip 1 with lines lw 2 lc rgb '#1d3557' title 'p_{{RV}} (p_{{in}})', \\\n", gnuplot_quote(data));
  s += fmt::format("     '' using 1:3 skip 1 with lines lw 2 lc rgb '#e63946' title 'p_{{AR,PUL}} (p_{{out}})'\n");
  return s;
}

}  // namespace

void draw_figure(const std::string& script, const std::string& what) {
  run_gnuplot(script, {what, "", "", "set output/plot = false"});
}

void write_run_outputs(const std::string& dir, const Setup& setup, const RunResult& run,
                       const BeatSeries& beat, const BeatAnalysis& analysis) {
  ensure_directory(dir);
  OutputSet outputs;
  const Table bc = bc_table(beat);
  schema::check_bc_table(bc);
  write_csv(bc, outputs.add(dir + "/bc.csv"));
  write_csv(circulation_table(beat, setup.output.csv_stride), outputs.add(dir + "/circulation.csv"));
  nlohmann::json summary = summary_json(setup, run, analysis);
  write_text_file(outputs.add(dir + "/summary.json"), summary.dump(2) + "\n");
  if (setup.output.plot) {
    // gnuplot reads the pressures in mmHg from a hidden file beside the outputs.
    Table mmhg({"t", "p_RV", "p_AR_PUL"});
    for (size_t k = 0; k < beat.t.size(); ++k)
      mmhg.add_row({beat.t[k], beat["p_RV"][k], beat["p_AR_PUL"][k]});
    AtomicFile data(dir + "/pressures-plot.csv");
    write_csv(mmhg, data.temp_path());
    draw_figure(pressures_script(data.temp_path(), outputs.add(dir + "/pressures.png"), analysis,
                                 setup.model.period),
                "pressures.png");
  }
  outputs.commit_all();
}

}  // namespace pulmo::circulation
