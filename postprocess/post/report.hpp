// POST/report.html: at the top what a reader asks first (the valve events, the solver
// parameters that differ from its defaults, the solves that stopped short, the flow split
// per outlet), then case and provenance, the tables, plots and images of the run
// (self-contained apart from the PNGs beside it).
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
// A boundary's flow over the processed steps (time averages, trapezoidal rule).
struct BoundaryMean {
  std::string name;
  int tag = 0;
  double flow = 0;      // [m^3/s], out of the domain positive
  double pressure = 0;  // [Pa]
  double share = 0;     // of the summed outlet flow (outlets only; NaN when it vanishes)
};

struct ReportInput {
  std::string case_name;
  nlohmann::json result, provenance, solver_provenance, solver_summary;
  std::string used_prm;
  std::vector<ValveEvent> events;
  std::vector<PlotEntry> plots;
  std::vector<ImageEntry> images;
  std::vector<BoundaryMean> boundaries;  // inlet first, then the outlets by tag
  bool whole_cycle = false;
  double period = 0;
};

std::string report_html(const ReportInput& in);
std::string html_escape(const std::string& s);

}  // namespace pulmo::post
