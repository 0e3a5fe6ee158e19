// CSV tables: the bc.csv, monitor.csv and other per-time files stages hand each other.
// A header line of column names, then rows of numbers; '#' lines are comments.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace pulmo {

class Table {
 public:
  Table() = default;
  explicit Table(std::vector<std::string> columns);

  const std::vector<std::string>& columns() const { return columns_; }
  size_t rows() const { return columns_.empty() ? 0 : data_[0].size(); }
  bool has(const std::string& column) const;
  // Column by name; InputError naming `source` if absent.
  const std::vector<double>& column(const std::string& name) const;
  std::vector<double>& column(const std::string& name);
  void add_row(const std::vector<double>& values);
  void add_column(const std::string& name, std::vector<double> values);
  std::string source;  // file it came from, for messages

 private:
  size_t index_of(const std::string& name) const;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> data_;  // column-major
};

// Reads a CSV of numbers. InputError (with file and line) for a ragged row, a non-number,
// or an empty table. NaN or Inf entries are errors unless allow_nonfinite.
Table read_csv(const std::string& path, bool allow_nonfinite = false);
// Writes atomically with full double precision (17 significant digits).
void write_csv(const Table& table, const std::string& path);
std::string to_csv(const Table& table);

// Linear interpolation of column `name` at time t over column "t" (sorted); InputError
// if t lies outside the table's time range.
double interpolate(const Table& table, const std::string& name, double t);

}  // namespace pulmo
