#include "postprocess/post/report.hpp"

#include <cmath>
#include <ctime>
#include <filesystem>

#include <fmt/format.h>

namespace pulmo::post {

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

namespace {
std::string row(const std::string& k, const std::string& v) {
  return fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", html_escape(k), html_escape(v));
}
std::string point(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3) return j.dump();
  return fmt::format("({:.5g}, {:.5g}, {:.5g}) m", j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
std::string direction(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3) return j.dump();
  return fmt::format("({:.4f}, {:.4f}, {:.4f})", j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
std::string value(const nlohmann::json& j, const char* key) {
  return !j.contains(key) ? "(absent)" : j[key].is_null() ? "- (not measured)" : j[key].dump();
}
std::string text_of(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : value(j, key);
}

// Page head: one column that fits a laptop screen (1366 px), images scaled to their box,
// long paths and command lines wrapped instead of widening the page.
std::string page_head(const std::string& case_name) {
  return "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width\">"
         "<title>pulmo-post: " +
         html_escape(case_name) +
         "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 8px}"
         "table{border-collapse:collapse;margin:8px 0;max-width:100%}"
         "th,td{border:1px solid #bbb;padding:3px 8px;text-align:left;overflow-wrap:anywhere}"
         "img{max-width:100%;height:auto;border:1px solid #ddd}figure{margin:0}"
         "pre{background:#f6f6f6;padding:6px;overflow-x:auto;font-size:85%;white-space:pre-wrap}"
         ".grid{display:grid;grid-template-columns:repeat(auto-fit,minmax(min(100%,420px),1fr));gap:8px}"
         ".plots{grid-template-columns:1fr}"
         ".warn{color:#a00}</style></head><body>\n";
}

std::string events_table(const std::vector<ValveEvent>& events) {
  if (events.empty()) return "<p>No valve events in RUN/summary.json.</p>\n";
  std::string h =
      "<table><tr><th>kind</th><th>start [s]</th><th>end [s]</th><th>duration [ms]</th><th>jump at start [Pa]</th>"
      "<th>[mmHg]</th></tr>\n";
  for (const auto& e : events)
    h += fmt::format("<tr><td>{}</td><td>{:.4f}</td><td>{}</td><td>{}</td><td>{:.4g}</td><td>{:.3g}</td></tr>\n",
                     html_escape(e.kind), e.start,
                     std::isfinite(e.end) ? fmt::format("{:.4f}", e.end) : std::string("under way when the run ended"),
                     std::isfinite(e.end) ? fmt::format("{:.1f}", 1e3 * (e.end - e.start)) : std::string("-"),
                     e.jump_at_start_Pa, e.jump_at_start_Pa / 133.322);
  return h + "</table>\n";
}

// The solver parameters a run changed from pulmo-fsi's defaults (RUN/fsi.provenance.json).
std::string changed_parameters_table(const nlohmann::json& solver_provenance) {
  const auto it = solver_provenance.find("parameters_changed");
  if (it == solver_provenance.end() || !it->is_array())
    return "<p>RUN/fsi.provenance.json lists no changed parameters (written by an older pulmo-fsi, or absent).</p>\n";
  if (it->empty()) return "<p>Every solver parameter has its default value.</p>\n";
  std::string h = "<table><tr><th>parameter</th><th>value</th><th>default</th><th>set in</th></tr>\n";
  for (const auto& c : *it) {
    // "file:line" as the file's name and line; a --set names itself.
    const std::string from = text_of(c, "from");
    const std::string where = from.rfind("--", 0) == 0 ? std::string("--set (command line)")
                                                        : std::filesystem::path(from).filename().string();
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", html_escape(text_of(c, "key")),
                     html_escape(text_of(c, "value")), html_escape(text_of(c, "default")),
                     html_escape(where));
  }
  return h + "</table>\n";
}

// Linear solves that stopped at their iteration limit (summary.json's unconverged_steps).
std::string convergence_line(const nlohmann::json& summary) {
  const auto it = summary.find("unconverged_steps");
  if (it == summary.end() || !it->is_number()) return "";
  const long n = it->get<long>();
  return n == 0 ? "<p>Every linear solve converged.</p>\n"
                : fmt::format("<p class=\"warn\"><b>{} step(s) ended with a linear solve at its iteration limit</b> "
                              "(monitor.csv column <code>converged</code>).</p>\n",
                              n);
}

// The boundary's outlet model as pulmo-fsi's summary.json gives it: resistance, RCR or none.
std::string outlet_model(const nlohmann::json& summary, const std::string& name) {
  const auto b = summary.find("boundaries");
  if (b == summary.end() || !b->contains(name) || !(*b)[name].contains("model")) return "-";
  const auto& m = (*b)[name]["model"];
  if (m.value("kind", "") == "resistance") return fmt::format("R = {:.3g} Pa s/m<sup>3</sup>", m.value("R", 0.0));
  return fmt::format("RCR: R<sub>p</sub> = {:.3g}, C = {:.3g} m<sup>3</sup>/Pa, R<sub>d</sub> = {:.3g}",
                     m.value("Rp", 0.0), m.value("C", 0.0), m.value("Rd", 0.0));
}

std::string flow_split_table(const std::vector<BoundaryMean>& boundaries, const nlohmann::json& summary) {
  if (boundaries.empty()) return "";
  std::string h = "<table><tr><th>boundary</th><th>mean flow out [mL/s]</th><th>mean pressure [mmHg]</th>"
                  "<th>share of the outflow</th><th>outlet model</th></tr>\n";
  for (const auto& b : boundaries)
    h += fmt::format("<tr><td>{} (tag {})</td><td>{:.4g}</td><td>{:.4g}</td><td>{}</td><td>{}</td></tr>\n",
                     html_escape(b.name), b.tag, 1e6 * b.flow, b.pressure / 133.322,
                     b.tag >= 3 && std::isfinite(b.share) ? fmt::format("{:.1f} %", 100 * b.share) : std::string("-"),
                     outlet_model(summary, b.name));
  return h + "</table>\n";
}

// What a reader asks first, at the top.
std::string summary_section(const ReportInput& in) {
  std::string h = "<h2>Summary</h2>\n<h3>Valve events (as pulmo-fsi computed them, summary.json)</h3>\n";
  h += events_table(in.events);
  h += convergence_line(in.solver_summary);
  h += "<h3>Flow split (means over the processed steps)</h3>\n" + flow_split_table(in.boundaries, in.solver_summary);
  h += "<h3>Solver parameters that differ from pulmo-fsi's defaults</h3>\n";
  h += changed_parameters_table(in.solver_provenance);
  return h;
}

std::string provenance_section(const ReportInput& in) {
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  const auto& r = in.result;
  std::string h = "<h2>Case and provenance</h2>\n<table>\n";
  h += row("case", in.case_name);
  h += row("run folder", text_of(r, "run"));
  h += row("mesh", text_of(r, "mesh"));
  h += row("generated", date);
  h += row("postprocessing", text_of(in.provenance, "stage") + " " + text_of(in.provenance, "pulmo_version") + " (commit " +
                                 text_of(in.provenance, "git_commit") + ")");
  h += row("command", text_of(in.provenance, "command_line"));
  if (!in.solver_provenance.empty()) {
    h += row("solver", text_of(in.solver_provenance, "stage") + " " + text_of(in.solver_provenance, "pulmo_version") +
                           " (commit " + text_of(in.solver_provenance, "git_commit") + ")");
    h += row("solver command", text_of(in.solver_provenance, "command_line"));
  } else {
    h += row("solver", "RUN/fsi.provenance.json absent");
  }
  if (!in.solver_summary.empty()) {
    h += row("solver steps", value(in.solver_summary, "steps"));
    h += row("solver final time [s]", value(in.solver_summary, "final_time"));
    h += row("solver wall time [s]", value(in.solver_summary, "wall_time_s"));
  }
  h += "</table>\n";
  const auto& iv = r["interval"];
  h += fmt::format("<p><b>Interval averaged</b> (TAWSS, OSI, RRT): [{:.5g}, {:.5g}] s over {} output steps{}.</p>\n",
                   iv[0].get<double>(), iv[1].get<double>(), r["steps_processed"].get<size_t>(),
                   in.whole_cycle ? ", at least one whole heartbeat"
                                  : fmt::format(" &mdash; <b>shorter than the period {} s: partial-cycle indices</b>",
                                                in.period));
  h += "<details><summary>Parameters used (pulmo-post .prm)</summary><pre>" + html_escape(in.used_prm) + "</pre></details>\n";
  return h;
}

std::string placement_section(const nlohmann::json& r) {
  std::string h = "<h2>Where the quantities are taken</h2>\n<table>\n";
  const auto& frame = r["frame"];
  const std::string frame_text = point(frame["centre"]) + " / " + direction(frame["normal"]) +
                                 fmt::format(" / {:.4g} m", frame["radius"].get<double>());
  if (!r["valve"].is_null()) {
    h += row("valve centre / axis / radius", frame_text);
    h += row("valve frame from", text_of(frame, "source"));
  } else {
    h += row("valve", "none in the run: no control volumes, pressure jump or valve band");
    h += row("frame of the slice and images (centre / axis / radius)", frame_text + " (" + text_of(frame, "source") + ")");
  }
  const auto& cv = r["control_volumes"];
  if (!cv.is_null()) {
    h += row("upstream control volume", point(cv["upstream"]) + fmt::format(", radius {:.4g} m", cv["radius"].get<double>()));
    h += row("downstream control volume",
             point(cv["downstream"]) + fmt::format(", radius {:.4g} m", cv["downstream_radius"].get<double>()));
  } else if (!r["valve"].is_null()) {
    h += row("control volumes", "skipped: they fit the geometry nowhere (see the log)");
  }
  if (!r["slice"].is_null()) {
    h += row("velocity slice origin (normal = the axis)", point(r["slice"]["origin"]));
    h += row("velocity slice disc radius [m]", value(r["slice"], "radius"));
  }
  if (!r["bifurcation"].is_null()) {
    h += row("bifurcation sphere", point(r["bifurcation"]["centre"]) +
                                       fmt::format(", radius {:.4g} m", r["bifurcation"]["radius"].get<double>()));
    h += row("bifurcation located by", text_of(r["bifurcation"], "source"));
  } else {
    h += row("bifurcation sphere", "none (fewer than two outlets, or it fits nowhere)");
  }
  h += row("viscosity [Pa s]", value(r, "viscosity_Pa_s"));
  h += row("WSS gradient recovery", text_of(r, "wss_gradient"));
  h += row("Q isosurface level [1/s^2]", value(r, "q_level"));
  if (r.contains("valve_band"))
    h += row("valve band lines (valve_band.csv)",
             fmt::format("{} lines parallel to the axis, +-{:.4g} m; band |phi| <= eps + h = {:.4g} + {:.4g} m",
                         r["valve_band"]["lines"].get<int>(), r["valve_band"]["half_length"].get<double>(),
                         r["valve_band"]["half_thickness"].get<double>(), r["valve_band"]["cell_size"].get<double>()));
  return h + "</table>\n";
}

std::string results_section(const nlohmann::json& r) {
  std::string h = "<h2>Results</h2>\n<table>\n";
  h += row("peak max |u| on the upstream slice [m/s]", value(r, "max_velocity_slice_peak"));
  h += row("peak pressure jump p_up - p_down [Pa]", value(r, "p_jump_peak"));
  h += row("mean TAWSS over the wall [Pa]", value(r, "tawss_mean"));
  h += row("max OSI", value(r, "osi_max"));
  h += "</table>\n";
  h += "<p>Tables: <a href=\"control_volumes.csv\">control_volumes.csv</a>, <a href=\"benchmarks.csv\">benchmarks.csv</a>, "
       "<a href=\"boundaries.csv\">boundaries.csv</a>, <a href=\"wss.csv\">wss.csv</a>, "
       "<a href=\"valve_events.csv\">valve_events.csv</a>. Fields for ParaView: volume.xdmf (Q, |u|), wss.pvd, "
       "q-isosurface.pvd, wall/wall-indices.vtp, snapshots/*.vtu, landmarks.vtp.</p>\n";
  return h;
}

std::string figures_section(const ReportInput& in) {
  std::string h = "<h2>Plots</h2>\n<div class=\"grid plots\">\n";  // one a row: gnuplot's text stays legible
  for (const auto& p : in.plots)
    h += fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n", p.file,
                     html_escape(p.title), html_escape(p.title));
  h += "</div>\n<h2>Images</h2>\n<div class=\"grid\">\n";
  for (const auto& i : in.images)
    h += fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{} (t = {:.4f} s)</figcaption></figure>\n", i.file,
                     html_escape(i.kind), html_escape(i.kind), i.t);
  return h + "</div>\n";
}

std::string definitions_section() {
  return "<h2>Definitions</h2>\n<ul>\n"
         "<li>WSS vector &tau;<sub>w</sub> = &minus;(I &minus; n n<sup>T</sup>) &mu; (&nabla;u + &nabla;u<sup>T</sup>) n, n "
         "the outward unit normal; WSS = |&tau;<sub>w</sub>| (thesis 4.5).</li>\n"
         "<li>TAWSS = (1/T)&int;|&tau;<sub>w</sub>|dt; OSI = &frac12;(1 &minus; |&int;&tau;<sub>w</sub>dt| / "
         "&int;|&tau;<sub>w</sub>|dt); RRT = 1/((1&minus;2 OSI) TAWSS); trapezoidal rule over the output steps.</li>\n"
         "<li>Q = &frac12;(|W|<sub>F</sub><sup>2</sup> &minus; |S|<sub>F</sub><sup>2</sup>), W and S the antisymmetric and "
         "symmetric parts of &nabla;u (the same as VTK's Q-criterion).</li>\n"
         "<li>p_jump = mean p in the upstream sphere &minus; mean p in the downstream sphere; &Delta;p = mean p on the "
         "inlet &minus; area-weighted mean p on the outlets.</li>\n</ul>\n";
}

}  // namespace

std::string report_html(const ReportInput& in) {
  std::string h = page_head(in.case_name);
  h += "<h1>Hemodynamics report: " + html_escape(in.case_name) + "</h1>\n";
  h += summary_section(in);
  h += provenance_section(in);
  h += placement_section(in.result);
  h += results_section(in.result);
  h += figures_section(in);
  h += definitions_section();
  return h + "</body></html>\n";
}

}  // namespace pulmo::post
