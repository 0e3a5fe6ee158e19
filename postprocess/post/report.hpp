// POST/report.html: case, parameters and provenance at the top, then the tables, plots
// and images of the run (self-contained apart from the PNGs beside it).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pulmo::post {

struct ValveEvent {  // as pulmo-fsi's summary.json states it
  std::string kind;
  double start = 0, end = 0, jump_at_start_Pa = 0;
};
struct PlotEntry {
  std::string title, file;
};
struct ImageEntry {
  double t = 0;
  std::string kind, file;
};

struct ReportInput {
  std::string case_name;
  nlohmann::json result, provenance, solver_provenance, solver_summary;
  std::string used_prm;
  std::vector<ValveEvent> events;
  std::vector<PlotEntry> plots;
  std::vector<ImageEntry> images;
  bool whole_cycle = false;
  double period = 0;
};

std::string report_html(const ReportInput& in);
std::string html_escape(const std::string& s);

}  // namespace pulmo::post
