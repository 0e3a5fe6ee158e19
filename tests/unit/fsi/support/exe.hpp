// Running the pulmo-fsi executable from a test (exit code and output captured).
#pragma once
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace pulmo::fsi::testing {

struct ExeResult {
  int code = -1;
  std::string output;
};

inline ExeResult run_command(const std::string& command, const std::string& log) {
  const int status = std::system((command + " > " + log + " 2>&1").c_str());
  ExeResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

inline std::string pulmo_fsi() {
  const char* bin = std::getenv("PULMO_BIN");
  return std::string(bin ? bin : PULMO_BINARY_DIR "/bin") + "/pulmo-fsi";
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

}  // namespace pulmo::fsi::testing
