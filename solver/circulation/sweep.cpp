#include "solver/circulation/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "solver/circulation/outputs.hpp"

namespace pulmo::circulation {
namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

std::string number_or_blank(double x, const char* format = "{:.4f}") {
  return std::isfinite(x) ? fmt::format(fmt::runtime(format), x) : std::string();
}

std::string csv_text(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

const PressureStats* stats(const SweepRow& r, const char* name) {
  if (!r.problem.empty() || r.run.status != RunStatus::ok) return nullptr;
  return &r.beat.pressures.at(name);
}

std::string sweep_csv(const SweepSpec& spec, const std::vector<SweepRow>& rows) {
  std::string out = fmt::format("{},classification,beats,periodic,opening_s,closing_s,p_RV_min_mmHg,"
                                "p_RV_max_mmHg,RV_EDP_mmHg,p_AR_PUL_min_mmHg,p_AR_PUL_max_mmHg,"
                                "p_AR_PUL_mean_mmHg,cardiac_output_L_per_min,reason\n", spec.key);
  for (const auto& r : rows) {
    const PressureStats* rv = stats(r, "p_RV");
    const PressureStats* pa = stats(r, "p_AR_PUL");
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.value,
                       csv_text(r.classification.label), r.run.beats, r.run.periodic ? 1 : 0,
                       number_or_blank(rv ? r.beat.opening : nan, "{:.6f}"),
                       number_or_blank(rv ? r.beat.closing : nan, "{:.6f}"),
                       number_or_blank(rv ? rv->min : nan), number_or_blank(rv ? rv->max : nan),
                       number_or_blank(rv ? r.beat.rv_edp : nan), number_or_blank(pa ? pa->min : nan),
                       number_or_blank(pa ? pa->max : nan), number_or_blank(pa ? pa->mean : nan),
                       number_or_blank(rv ? r.beat.cardiac_output : nan),
                       csv_text(r.classification.reason));
  }
  return out;
}

nlohmann::json sweep_json(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                          const PhysiologicalRanges& ranges) {
  nlohmann::json j;
  j["unit"] = "SI";
  j["units_note"] = "pressures in mmHg (keys _mmHg), times in s, beat-relative";
  j["key"] = spec.key;
  j["criteria"] = {{"pa_mean_mmHg", {ranges.pa_mean_min, ranges.pa_mean_max}},
                   {"pa_hypertensive_mean_mmHg", ranges.pa_hypertensive},
                   {"rv_systolic_mmHg", {ranges.rv_systolic_min, ranges.rv_systolic_max}}};
  j["rows"] = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json e = {{"value", r.value}, {"classification", r.classification.label},
                        {"reason", r.classification.reason}, {"beats", r.run.beats},
                        {"periodic", r.run.periodic}};
    if (const PressureStats* rv = stats(r, "p_RV")) {
      const PressureStats* pa = stats(r, "p_AR_PUL");
      auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
      e["opening_s"] = finite(r.beat.opening);
      e["closing_s"] = finite(r.beat.closing);
      e["p_RV_mmHg"] = {{"min", rv->min}, {"max", rv->max}, {"mean", rv->mean}};
      e["p_AR_PUL_mmHg"] = {{"min", pa->min}, {"max", pa->max}, {"mean", pa->mean}};
      e["RV_EDP_mmHg"] = r.beat.rv_edp;
      e["rk4_substeps"] = r.run.substeps;
    }
    j["rows"].push_back(e);
  }
  return j;
}

std::string pressures_script(const std::string& data, const std::string& png,
                             const SweepSpec& spec, const std::vector<const SweepRow*>& shown) {
  std::string s = "set terminal pngcairo size 1000,620 font 'Sans,11'\n";
  s += "set output " + gnuplot_quote(png) + "\nset datafile separator ','\n";
  s += fmt::format("set title 'p_{{RV}} (solid) and p_{{AR,PUL}} (dashed) for each {}'\n", spec.key);
  s += "set xlabel 't [s]'\nset ylabel 'pressure [mmHg]'\nset grid\n";
  s += "set key outside right top title 'value'\n";
  std::vector<std::string> curves;
  for (size_t i = 0; i < shown.size(); ++i) {
    const std::string color = fmt::format("lc palette frac {:.3f}",
                                          shown.size() > 1 ? double(i) / double(shown.size() - 1) : 0.0);
    curves.push_back(fmt::format("{} index {} using 1:2 with lines lw 2 {} title '{}'",
                                 i == 0 ? gnuplot_quote(data) : "''", i, color, shown[i]->value));
    curves.push_back(fmt::format("'' index {} using 1:3 with lines lw 2 dt 2 {} notitle", i, color));
  }
  s += "set palette defined (0 '#1d3557', 0.5 '#2a9d8f', 1 '#e63946')\nunset colorbox\n";
  s += "plot " + fmt::format("{}", fmt::join(curves, ", \\\n     ")) + "\n";
  return s;
}

std::string inversions_script(const std::string& data, const std::string& png,
                              const SweepSpec& spec, bool log_x) {
  std::string s = "set terminal pngcairo size 1100,480 font 'Sans,11'\n";
  s += "set output " + gnuplot_quote(png) + "\nset datafile separator ','\nset grid\n";
  if (log_x) s += "set logscale x\nset format x '10^{%L}'\n";
  s += "set multiplot layout 1,2 title 'Pressure-gradient inversions (p_{RV} against p_{AR,PUL})'\n";
  s += fmt::format("set xlabel '{}{}'\nset ylabel 't [s]'\n", spec.key, log_x ? " (log scale)" : "");
  s += fmt::format("set title 'first inversion (p_{{RV}} rises above)'\n"
                   "plot {} using 1:2 with linespoints pt 7 lw 2 lc rgb '#2a9d8f' notitle\n",
                   gnuplot_quote(data));
  s += "set title 'second inversion (p_{RV} falls below)'\n"
       "plot '' using 1:3 with linespoints pt 7 lw 2 lc rgb '#e76f51' notitle\n";
  s += "unset multiplot\n";
  return s;
}

}  // namespace

SweepSpec parse_sweep(const std::string& text, const Parameters& declared) {
  const auto eq = text.find('=');
  require_input(eq != std::string::npos,
                fmt::format("--sweep '{}': expected KEY=LIST, e.g. valves/pulmonary/Rmin=0,1e-4,5e-4", text));
  SweepSpec s;
  s.key = trim(text.substr(0, eq));
  require_input(declared.has(s.key),
                fmt::format("--sweep: unknown parameter '{}' (did you mean '{}'?)", s.key,
                            declared.closest_key(s.key)));
  const auto& decls = declared.declarations();
  const auto it = std::find_if(decls.begin(), decls.end(), [&](const ParamDecl& d) { return d.path == s.key; });
  require_input(it->kind == ParamKind::real, fmt::format("--sweep: '{}' is not a real parameter", s.key));
  std::string rest = text.substr(eq + 1);
  size_t start = 0;
  while (start <= rest.size()) {
    const size_t comma = std::min(rest.find(',', start), rest.size());
    const std::string item = trim(rest.substr(start, comma - start));
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    require_input(!item.empty() && end == item.c_str() + item.size() && std::isfinite(v),
                  fmt::format("--sweep {}: '{}' is not a number", s.key, item));
    s.values.push_back(v);
    start = comma + 1;
  }
  return s;
}

std::vector<SweepRow> run_sweep(const Parameters& base, const SweepSpec& spec,
                                const PhysiologicalRanges& ranges) {
  std::vector<SweepRow> rows;
  log::Progress progress("sweeping " + spec.key, static_cast<long>(spec.values.size()), 1.0);
  for (double value : spec.values) {
    SweepRow row;
    row.value = value;
    Parameters p = base;
    Setup setup;
    try {
      p.set(spec.key, fmt::format("{}", value), "--sweep " + spec.key);
      setup = setup_from_parameters(p);
    } catch (const InputError& e) {
      row.problem = e.what();
      row.classification = {"invalid", e.what()};
      rows.push_back(std::move(row));
      progress.step();
      continue;
    }
    row.run = run(setup.model, setup.initial, setup.run);
    if (row.run.status == RunStatus::ok) {
      row.series = beat_series(setup.model, row.run.last_beat);
      row.beat = analyse_beat(row.series, setup.model.period);
      row.classification = classify(row.run, &row.beat, ranges);
    } else {
      row.classification = classify(row.run, nullptr, ranges);
    }
    row.run.last_beat = {};  // the series keeps what the figures need
    log::verbose("sweep {} = {}: {} ({})", spec.key, value, row.classification.label,
                 row.classification.reason);
    rows.push_back(std::move(row));
    progress.step();
  }
  progress.finish();
  return rows;
}

std::string sweep_markdown(const SweepSpec& spec, const std::vector<SweepRow>& rows,
                           const PhysiologicalRanges& ranges) {
  std::string out = fmt::format(
      "Sensitivity of the 0D circulation to `{}` (periodic state). Criteria (thesis 1.2, 1.3): "
      "physiological when the PA mean is in [{}, {}] mmHg (above {}: hypertensive) and the RV "
      "systolic pressure in [{}, {}] mmHg; unstable when the run blew up.\n\n",
      spec.key, ranges.pa_mean_min, ranges.pa_mean_max, ranges.pa_hypertensive,
      ranges.rv_systolic_min, ranges.rv_systolic_max);
  out += "| value | classification | opening [s] | closing [s] | p_RV min-max [mmHg] | RV EDP "
         "[mmHg] | p_AR_PUL min-max (mean) [mmHg] | beats | reason |\n";
  out += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const PressureStats* rv = stats(r, "p_RV");
    const PressureStats* pa = stats(r, "p_AR_PUL");
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.value,
                       r.classification.label, rv ? number_or_blank(r.beat.opening) : "",
                       rv ? number_or_blank(r.beat.closing) : "",
                       rv ? fmt::format("{:.2f}-{:.2f}", rv->min, rv->max) : "",
                       rv ? fmt::format("{:.2f}", r.beat.rv_edp) : "",
                       pa ? fmt::format("{:.2f}-{:.2f} ({:.2f})", pa->min, pa->max, pa->mean) : "",
                       r.run.beats, r.classification.reason);
  }
  return out;
}

void write_sweep_outputs(const std::string& dir, const SweepSpec& spec,
                         const std::vector<SweepRow>& rows, bool plot, double rmin_floor,
                         const PhysiologicalRanges& ranges) {
  ensure_directory(dir);
  OutputSet outputs;
  write_text_file(outputs.add(dir + "/sweep.csv"), sweep_csv(spec, rows));
  write_text_file(outputs.add(dir + "/sweep.md"), sweep_markdown(spec, rows, ranges));
  write_text_file(outputs.add(dir + "/sweep.json"), sweep_json(spec, rows, ranges).dump(2) + "\n");
  if (plot) {
    std::vector<const SweepRow*> shown;
    for (const auto& r : rows)
      if (stats(r, "p_RV")) shown.push_back(&r);
    if (!shown.empty()) {
      std::string curves, inversions;
      for (const auto* r : shown) {
        for (size_t k = 0; k < r->series.t.size(); k += 10)
          curves += fmt::format("{},{},{}\n", r->series.t[k], r->series["p_RV"][k], r->series["p_AR_PUL"][k]);
        curves += "\n\n";  // gnuplot's block separator: one index per value
        // On a log axis Rmin = 0 is drawn at the floor it was raised to.
        const double x = r->value > 0 ? r->value : rmin_floor;
        inversions += fmt::format("{},{},{}\n", x, number_or_blank(r->beat.opening, "{:.6f}"),
                                  number_or_blank(r->beat.closing, "{:.6f}"));
      }
      const bool all_positive = std::all_of(spec.values.begin(), spec.values.end(), [](double v) { return v >= 0; });
      const auto [lo, hi] = std::minmax_element(spec.values.begin(), spec.values.end());
      const bool log_x = all_positive && *hi > 0 && *hi / std::max(*lo, rmin_floor) > 100;
      AtomicFile curve_data(dir + "/sweep-pressures-plot.csv");
      write_text_file(curve_data.temp_path(), curves);
      draw_figure(pressures_script(curve_data.temp_path(), outputs.add(dir + "/sweep-pressures.png"), spec, shown),
                  "sweep-pressures.png");
      AtomicFile inversion_data(dir + "/sweep-inversions-plot.csv");
      write_text_file(inversion_data.temp_path(), inversions);
      draw_figure(inversions_script(inversion_data.temp_path(), outputs.add(dir + "/sweep-inversions.png"), spec, log_x),
                  "sweep-inversions.png");
    }
  }
  outputs.commit_all();
}

}  // namespace pulmo::circulation
