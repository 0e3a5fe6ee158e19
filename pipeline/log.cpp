#include "pipeline/log.hpp"

#include <mpi.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

namespace pulmo::log {
namespace {
Level g_level = Level::info;
std::string g_stage = "pulmo";
std::unique_ptr<std::ofstream> g_file;
}  // namespace

void set_level(Level l) { g_level = l; }
Level level() { return g_level; }
void set_stage(const std::string& s) { g_stage = s; }
const std::string& stage() { return g_stage; }

void set_log_file(const std::string& path) {
  if (!is_root()) return;
  g_file = std::make_unique<std::ofstream>(path, std::ios::app);
}

bool is_root() {
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  if (!initialised || finalised) return true;
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank == 0;
}

void write(Level at_least, const std::string& line) {
  if (!is_root()) return;
  if (g_file) *g_file << line << '\n' << std::flush;
  if (static_cast<int>(g_level) < static_cast<int>(at_least)) return;
  std::cout << line << '\n' << std::flush;
}

void write_error(const std::string& line) {
  if (g_file && is_root()) *g_file << line << '\n' << std::flush;
  std::cerr << line + '\n' << std::flush;  // one write: lines of several ranks do not interleave
}

Progress::Progress(std::string what, long total, double interval_s)
    : what_(std::move(what)), total_(total), interval_s_(interval_s),
      start_(std::chrono::steady_clock::now()), last_print_(start_) {}

void Progress::step(long n) { set(done_ + n); }

void Progress::set(long done) {
  done_ = done;
  maybe_print(false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  maybe_print(true);
}

Progress::~Progress() { finish(); }

std::string Progress::line(const std::string& what, long done, long total, double elapsed_s) {
  const double fraction = total > 0 ? static_cast<double>(done) / total : 1.0;
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  std::string eta = "--";
  if (rate > 0 && total > done) eta = fmt::format("{:.0f} s", (total - done) / rate);
  if (done >= total) eta = "done";
  return fmt::format("{} {:3.0f}% ({}/{}) {:.3g}/s ETA {} (elapsed {:.1f} s)", what,
                     100.0 * fraction, done, total, rate, eta, elapsed_s);
}

void Progress::maybe_print(bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_print_).count();
  if (!force && since_last < interval_s_) return;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  // Short loops stay silent: progress is for loops that take seconds.
  if (force && elapsed < interval_s_ && last_print_ == start_) return;
  last_print_ = now;
  write(Level::info, g_stage + ": " + line(what_, done_, total_, elapsed));
}

}  // namespace pulmo::log
