#include "pipeline/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace fs = std::filesystem;

namespace pulmo {
namespace {
std::atomic<int> g_counter{0};
}

AtomicFile::AtomicFile(std::string final_path) : final_(std::move(final_path)) {
  const fs::path p(final_);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir))
    throw InputError(fmt::format("output folder '{}' does not exist", dir.string()));
  // Hidden, same folder (rename is atomic only within one file system), unique per process.
  // The extension is kept last: some writers (PLY) check it.
  temp_ = (dir / fmt::format(".{}.tmp.{}.{}{}", p.filename().string(), ::getpid(), g_counter++,
                             p.extension().string())).string();
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : final_(std::move(o.final_)), temp_(std::move(o.temp_)), committed_(o.committed_) {
  o.committed_ = true;
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  if (committed_) return;
  std::error_code ec;
  if (!fs::exists(temp_, ec))
    throw InternalError(fmt::format("output '{}' was never written", final_));
  fs::rename(temp_, final_, ec);
  if (ec) throw InputError(fmt::format("cannot write output '{}': {}", final_, ec.message()));
  committed_ = true;
}

const std::string& OutputSet::add(const std::string& final_path) {
  files_.push_back(std::make_unique<AtomicFile>(final_path));
  return files_.back()->temp_path();
}

void OutputSet::commit_all() {
  for (auto& f : files_) f->commit();
  files_.clear();
}

void write_text_file(const std::string& path, const std::string& content) {
  AtomicFile out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary);
    f << content;
    if (!f) throw InputError(fmt::format("cannot write output '{}'", path));
  }
  out.commit();
}

void require_readable_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(fmt::format("{} '{}' does not exist", what, path));
  if (fs::is_directory(path, ec))
    throw InputError(fmt::format("{} '{}' is a folder, not a file", what, path));
  std::ifstream f(path);
  if (!f) throw InputError(fmt::format("{} '{}' cannot be read", what, path));
}

std::string read_text_file(const std::string& path) {
  require_readable_file(path, "file");
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void ensure_directory(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path))
    throw InputError(fmt::format("cannot create output folder '{}': {}", path, ec.message()));
}

}  // namespace pulmo
