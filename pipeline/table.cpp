#include "pipeline/table.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/params.hpp"

namespace pulmo {

Table::Table(std::vector<std::string> columns)
    : columns_(std::move(columns)), data_(columns_.size()) {}

bool Table::has(const std::string& name) const {
  return std::find(columns_.begin(), columns_.end(), name) != columns_.end();
}

size_t Table::index_of(const std::string& name) const {
  const auto it = std::find(columns_.begin(), columns_.end(), name);
  if (it == columns_.end())
    throw InputError(fmt::format("table '{}' has no column '{}' (columns: {})",
                                 source.empty() ? "<memory>" : source, name,
                                 fmt::join(columns_, ", ")));
  return static_cast<size_t>(it - columns_.begin());
}

const std::vector<double>& Table::column(const std::string& name) const { return data_[index_of(name)]; }
std::vector<double>& Table::column(const std::string& name) { return data_[index_of(name)]; }

void Table::add_row(const std::vector<double>& values) {
  require_internal(values.size() == columns_.size(), "row size differs from the column count");
  for (size_t c = 0; c < values.size(); ++c) data_[c].push_back(values[c]);
}

void Table::add_column(const std::string& name, std::vector<double> values) {
  require_internal(columns_.empty() || values.size() == rows(), "column length differs");
  columns_.push_back(name);
  data_.push_back(std::move(values));
}

Table read_csv(const std::string& path, bool allow_nonfinite) {
  const std::string text = read_text_file(path);
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  Table table;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(trim(cell));
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (!have_header) {
      table = Table(cells);
      table.source = path;
      have_header = true;
      continue;
    }
    if (cells.size() != table.columns().size())
      throw InputError(fmt::format("{}:{}: {} values where the header has {} columns", path,
                                   line_no, cells.size(), table.columns().size()));
    std::vector<double> row(cells.size());
    for (size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      row[c] = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size())
        throw InputError(fmt::format("{}:{}: column '{}' value '{}' is not a number", path,
                                     line_no, table.columns()[c], cells[c]));
      if (!allow_nonfinite && !std::isfinite(row[c]))
        throw InputError(fmt::format("{}:{}: column '{}' is {}", path, line_no,
                                     table.columns()[c], cells[c]));
    }
    table.add_row(row);
  }
  if (!have_header || table.rows() == 0)
    throw InputError(fmt::format("'{}' holds no table rows", path));
  return table;
}

std::string to_csv(const Table& table) {
  std::string out = fmt::format("{}\n", fmt::join(table.columns(), ","));
  for (size_t r = 0; r < table.rows(); ++r) {
    for (size_t c = 0; c < table.columns().size(); ++c)
      out += fmt::format("{}{:.17g}", c ? "," : "", table.column(table.columns()[c])[r]);
    out += "\n";
  }
  return out;
}

void write_csv(const Table& table, const std::string& path) { write_text_file(path, to_csv(table)); }

double interpolate(const Table& table, const std::string& name, double t) {
  const auto& ts = table.column("t");
  const auto& ys = table.column(name);
  const double tol = 1e-12 * std::max(1.0, std::abs(ts.back()));
  if (t < ts.front() - tol || t > ts.back() + tol)
    throw InputError(fmt::format("'{}': time {} s lies outside its range [{}, {}] s", table.source,
                                 t, ts.front(), ts.back()));
  if (ts.size() == 1) return ys[0];
  auto it = std::upper_bound(ts.begin(), ts.end(), t);
  size_t i = static_cast<size_t>(std::clamp<long>(it - ts.begin(), 1, static_cast<long>(ts.size()) - 1));
  const double w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
  return (1 - w) * ys[i - 1] + w * ys[i];
}

}  // namespace pulmo
