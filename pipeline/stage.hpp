// The stage contract: every pulmo-<stage> executable is a thin main over a Stage.
//
//   int main(int argc, char** argv) {
//     pulmo::Stage stage({"pulmo-x", "one-line purpose", "description", "sample runs"});
//     declare_x_parameters(stage.parameters());
//     std::string in, out;
//     stage.input("-i,--input", in, "the input surface");
//     stage.output("-o,--output", out, "the output surface");
//     return stage.run(argc, argv, [&] { ...; return 0; });
//   }
//
// run() handles --help, --version, --print-parameters, --prm FILE, repeated
// --set subsection/key=value, --quiet, --verbose; checks that inputs exist; and turns
// exceptions into one line "pulmo-x: error: ..." and the exit codes of errors.hpp.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"
#include "pipeline/provenance.hpp"

namespace CLI {
class App;
}

namespace pulmo {

struct StageInfo {
  std::string name;         // "pulmo-circulation"
  std::string purpose;      // one line
  std::string description;  // what it does, which thesis section
  std::string sample_runs;  // example command lines
};

class Stage {
 public:
  explicit Stage(StageInfo info);
  ~Stage();

  Parameters& parameters() { return params_; }
  const Parameters& parameters() const { return params_; }
  CLI::App& cli();  // for stage-specific options that are not files
  const StageInfo& info() const { return info_; }

  // A file the stage reads: its existence is checked before the body runs, and its
  // SHA-256 goes into every output's provenance.
  void input(const std::string& flags, std::string& path, const std::string& doc,
             bool required = true);
  // A file or folder the stage writes.
  void output(const std::string& flags, std::string& path, const std::string& doc,
              bool required = true);
  // Inputs only known after parsing (a file named in the parameter file, a case folder).
  void add_input_file(const std::string& path) { extra_inputs_.push_back(path); }

  // Parse, validate, run `body`, map errors to exit codes. Collective under MPI: a rank
  // that fails aborts the whole job, so no rank is left waiting in a collective call.
  int run(int argc, char** argv, const std::function<int()>& body);

  // Stage-specific facts recorded in provenance (e.g. {"length_unit_assumed": "mm"}).
  nlohmann::json& facts() { return facts_; }
  Provenance provenance() const;
  // Writes <output>.used.prm and <output>.provenance.json.
  void write_provenance(const std::string& output) const;
  std::string used_prm() const;

 private:
  int parse(int argc, char** argv);  // -1: continue; otherwise the exit code
  std::string help_text() const;

  StageInfo info_;
  Parameters params_;
  std::unique_ptr<CLI::App> app_;
  std::vector<std::string> prm_files_;
  std::vector<std::string> sets_;
  bool print_parameters_ = false, show_version_ = false, quiet_ = false, verbose_ = false;
  std::vector<std::pair<std::string*, std::string>> inputs_;  // path, doc
  std::vector<std::string> extra_inputs_;
  std::string command_line_;
  nlohmann::json facts_ = nlohmann::json::object();
};

// Exit code for an exception (used by run(), and by stages that catch to clean up first).
int exit_code_for(const std::exception& e);

}  // namespace pulmo
