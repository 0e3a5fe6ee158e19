// pulmo-post's work, callable from tests: read a run folder, compute every quantity of
// thesis 4.3-4.5 over the chosen output steps, write CSV tables, ParaView-readable fields,
// PNG plots, images and report.html into one output folder (all or nothing).
#pragma once
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace pulmo {
class Parameters;
}

namespace pulmo::post {

// Declares every parameter of pulmo-post (once).
void declare_post_parameters(Parameters& params);

struct PostPaths {
  std::string run;   // the pulmo-fsi run folder
  std::string mesh;  // the hex .vtu the solver read ("" = from RUN/fsi.provenance.json)
  std::string out;   // output folder
  // pulmo-circulation's circulation.csv (the 0D model alone, one beat), optional: its Q_PV
  // is plotted against the 3D inflow (thesis figs. 4.4, 4.7 with the 0D curve).
  std::string circulation;
};

// Provenance hooks from the Stage (each may be empty): `write_sidecars(path)` writes
// <path>.used.prm and <path>.provenance.json; `provenance()` goes to the top of the report.
struct ProvenanceHooks {
  std::function<void(const std::string&)> add_input;        // a file read (hashed in provenance)
  std::function<void(const nlohmann::json&)> record_facts;  // stage facts (viscosity, landmarks)
  std::function<void(const std::string&)> write_sidecars;
  std::function<nlohmann::json()> provenance;
  std::function<std::string()> used_prm;
};

// Returns the run-level results also written to POST/post.json. Builds everything in a
// hidden sibling folder and renames it to `paths.out` only when all succeeded.
nlohmann::json postprocess_run(const Parameters& params, const PostPaths& paths, const ProvenanceHooks& hooks);

}  // namespace pulmo::post
