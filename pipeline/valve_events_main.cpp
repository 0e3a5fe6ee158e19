// pulmo-valve-events: the valve events of c(t) series in a CSV file, by the same tested
// detector pulmo-fsi writes summary.json's valve_events with (pipeline/valve_events.hpp),
// for scripts that have a c(t) of their own (the calibration's proxy model). Prints JSON:
// {"<column>": [events...]} for every column named `c` or starting with `c_`, with the
// column `t` as time and, when present, `dp_in_out` as the pressure jump.
//   pulmo-valve-events SERIES.csv
#include <cstdio>
#include <exception>

#include <nlohmann/json.hpp>

#include "pipeline/errors.hpp"
#include "pipeline/stage.hpp"
#include "pipeline/table.hpp"
#include "pipeline/valve_events.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: pulmo-valve-events SERIES.csv (columns t, c or c_*, optional dp_in_out)\n");
    return 1;
  }
  try {
    const pulmo::Table table = pulmo::read_csv(argv[1]);
    const auto& t = table.column("t");
    const std::vector<double> no_jump;
    const auto& jump = table.has("dp_in_out") ? table.column("dp_in_out") : no_jump;
    nlohmann::json out = nlohmann::json::object();
    for (const auto& name : table.columns())
      if (name == "c" || name.rfind("c_", 0) == 0)
        out[name] = pulmo::valve_events_json(pulmo::detect_valve_events(t, table.column(name), jump, 1e-6, name));
    std::printf("%s\n", out.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pulmo-valve-events: error: %s\n", e.what());
    return pulmo::exit_code_for(e);
  }
}
