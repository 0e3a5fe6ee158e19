// Provenance of every output: which stage, Pulmo version and commit, the resolved
// parameters and the SHA-256 of each input. Written beside the output as
//   <output>.used.prm          the resolved parameter file (re-runnable with --prm)
//   <output>.provenance.json   everything else
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pulmo {

struct Provenance {
  std::string stage;
  std::string command_line;
  std::string used_prm;  // Parameters::to_prm of the resolved set
  std::vector<std::string> inputs;  // files read; hashed when written
  nlohmann::json extra = nlohmann::json::object();  // stage-specific facts (length unit, ...)
  // The parameters whose value differs from the stage's defaults: [{key, value, default, from}].
  nlohmann::json changed = nlohmann::json::array();
};

nlohmann::json provenance_json(const Provenance& p);
// Writes both sidecars of `output` atomically.
void write_provenance(const std::string& output, const Provenance& p);

}  // namespace pulmo
