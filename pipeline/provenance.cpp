#include "pipeline/provenance.hpp"

#include <chrono>
#include <ctime>
#include <filesystem>

#include "pipeline/atomic_file.hpp"
#include "pipeline/sha256.hpp"
#include "pipeline/version.hpp"

namespace pulmo {

nlohmann::json provenance_json(const Provenance& p) {
  nlohmann::json j;
  j["stage"] = p.stage;
  j["pulmo_version"] = version();
  j["git_commit"] = git_commit();
  j["command_line"] = p.command_line;
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  j["written_utc"] = stamp;
  j["inputs"] = nlohmann::json::array();
  for (const auto& in : p.inputs) {
    j["inputs"].push_back({{"path", std::filesystem::absolute(in).string()},
                           {"sha256", sha256_of_file(in)}});
  }
  j["parameters"] = p.used_prm;
  j["parameters_changed"] = p.changed;
  j["facts"] = p.extra;
  return j;
}

void write_provenance(const std::string& output, const Provenance& p) {
  write_text_file(output + ".used.prm", p.used_prm);
  write_text_file(output + ".provenance.json", provenance_json(p).dump(2) + "\n");
}

}  // namespace pulmo
