// Logging with levels, printed by MPI rank 0 only, and a progress line with rate and ETA.
#pragma once
#include <chrono>
#include <string>

#include <fmt/format.h>

namespace pulmo::log {

enum class Level { quiet = 0, info = 1, verbose = 2 };

void set_level(Level level);
Level level();
// The stage name that prefixes every line ("pulmo-surface: ...").
void set_stage(const std::string& stage);
const std::string& stage();
// Optional file (run.log) that receives every line printed, on rank 0.
void set_log_file(const std::string& path);

bool is_root();  // true on MPI rank 0, or when MPI is not initialised

void write(Level at_least, const std::string& line);
void write_error(const std::string& line);  // always printed, on every rank, to stderr

template <class... Args>
void info(fmt::format_string<Args...> f, Args&&... args) {
  write(Level::info, fmt::format(f, std::forward<Args>(args)...));
}
template <class... Args>
void verbose(fmt::format_string<Args...> f, Args&&... args) {
  write(Level::verbose, fmt::format(f, std::forward<Args>(args)...));
}
template <class... Args>
void warning(fmt::format_string<Args...> f, Args&&... args) {
  write(Level::quiet, "warning: " + fmt::format(f, std::forward<Args>(args)...));
}

// Progress of a loop that may take more than a few seconds:
//   Progress p("remeshing", n); for (...) { ...; p.step(); }
// prints "remeshing  42% (420/1000) 12.3/s ETA 47 s" at most every `interval` seconds.
class Progress {
 public:
  Progress(std::string what, long total, double interval_s = 2.0);
  void step(long n = 1);
  void set(long done);
  void finish();
  ~Progress();
  // The text of the line for `done` items after `elapsed_s` seconds (tested directly).
  static std::string line(const std::string& what, long done, long total, double elapsed_s);

 private:
  void maybe_print(bool force);
  std::string what_;
  long total_;
  long done_ = 0;
  double interval_s_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace pulmo::log
