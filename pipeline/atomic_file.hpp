// Atomic outputs: a stage writes to a temporary file in the same folder and renames it
// to the final name only when everything succeeded, so a failed or killed stage never
// leaves a partial file where the next stage would read it.
#pragma once
#include <memory>
#include <string>
#include <vector>

namespace pulmo {

class AtomicFile {
 public:
  explicit AtomicFile(std::string final_path);
  AtomicFile(AtomicFile&&) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless committed

  const std::string& temp_path() const { return temp_; }
  const std::string& final_path() const { return final_; }
  void commit();  // rename over the final name; InputError if that fails

 private:
  std::string final_, temp_;
  bool committed_ = false;
};

// Several outputs that appear together or not at all: each is written to its temporary
// path, and commit_all() renames them once every write succeeded.
class OutputSet {
 public:
  const std::string& add(const std::string& final_path);  // returns the temporary path
  void commit_all();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

void write_text_file(const std::string& path, const std::string& content);  // atomic
std::string read_text_file(const std::string& path);  // InputError naming the file
void require_readable_file(const std::string& path, const std::string& what);
void ensure_directory(const std::string& path);

}  // namespace pulmo
