#include "pipeline/gnuplot.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"

namespace pulmo {
namespace {

std::string shell_quoted(const std::string& s) {
  std::string q;
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return "'" + q + "'";
}

// gnuplot's exit status and everything it printed.
int run_capturing(const std::string& command, std::string& output) {
  int status = -1;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buffer[512];
    while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
    status = ::pclose(pipe);
  }
  return status;
}

}  // namespace

std::string gnuplot_quote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

void run_gnuplot(const std::string& script, const GnuplotRun& run) {
  namespace fs = std::filesystem;
  static const bool have_gnuplot = std::system("command -v gnuplot > /dev/null 2>&1") == 0;
  require_input(have_gnuplot, fmt::format("gnuplot is not installed, so {} cannot be drawn: install the Debian "
                                          "package 'gnuplot-nox'{}",
                                          run.what, run.hint.empty() ? "" : ", or " + run.hint));
  const fs::path folder = run.folder.empty() ? fs::current_path() : fs::path(run.folder);
  const fs::path file = run.keep_script.empty()
                            ? fs::temp_directory_path() / fmt::format("pulmo-{}-{}.gp", static_cast<long>(::getpid()),
                                                                      fs::path(run.what).stem().string())
                            : folder / run.keep_script;
  write_text_file(file.string(), script);
  std::string output;
  const int status =
      run_capturing(fmt::format("cd {} && gnuplot {} 2>&1", shell_quoted(folder.string()), shell_quoted(file.string())),
                    output);
  if (run.keep_script.empty()) {
    std::error_code ignored;
    fs::remove(file, ignored);
  }
  if (status != 0)
    throw InputError(fmt::format("gnuplot could not draw {} (exit status {}): {}{}", run.what, status,
                                 output.empty() ? "no output" : output,
                                 run.hint.empty() ? "" : " (" + run.hint + ")"));
}

}  // namespace pulmo
