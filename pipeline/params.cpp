#include "pipeline/params.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "pipeline/errors.hpp"

namespace pulmo {
namespace {

const char* kind_name(ParamKind k) {
  switch (k) {
    case ParamKind::boolean: return "a boolean (true/false)";
    case ParamKind::integer: return "an integer";
    case ParamKind::real: return "a real number";
    case ParamKind::text: return "a text";
    case ParamKind::selection: return "one of the listed choices";
    case ParamKind::real_list: return "a comma-separated list of real numbers";
  }
  return "a value";
}

bool parse_double(const std::string& s, double& out) {
  const std::string t = trim(s);
  if (t.empty()) return false;
  char* end = nullptr;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(out);
}

bool parse_long(const std::string& s, long& out) {
  const std::string t = trim(s);
  if (t.empty()) return false;
  char* end = nullptr;
  out = std::strtol(t.c_str(), &end, 10);
  return end == t.c_str() + t.size();
}

bool parse_bool(const std::string& s, bool& out) {
  const std::string t = trim(s);
  if (t == "true" || t == "1" || t == "yes" || t == "on") return out = true, true;
  if (t == "false" || t == "0" || t == "no" || t == "off") return out = false, true;
  return false;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(trim(part));
  return parts;
}

std::string format_range(const ParamDecl& d) {
  const bool lo = std::isfinite(d.min), hi = std::isfinite(d.max);
  if (!lo && !hi) return "";
  if (lo && hi) return fmt::format("range [{}, {}]", d.min, d.max);
  if (lo) return fmt::format("range [{}, inf)", d.min);
  return fmt::format("range (-inf, {}]", d.max);
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

}  // namespace

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

Parameters& Parameters::declare(ParamDecl decl) {
  require_internal(!index_.count(decl.path), "parameter declared twice: " + decl.path);
  require_internal(decl.path.find('=') == std::string::npos, "'=' in key " + decl.path);
  index_[decl.path] = decls_.size();
  values_[decl.path] = validated(decl, decl.default_value, "the declaration of " + decl.path);
  decls_.push_back(std::move(decl));
  return *this;
}

Parameters& Parameters::real(const std::string& path, double def, const std::string& unit,
                             const std::string& doc, double min, double max) {
  return declare({path, ParamKind::real, fmt::format("{}", def), unit, min, max, {}, doc});
}

Parameters& Parameters::integer(const std::string& path, long def, const std::string& doc,
                                long min, long max) {
  ParamDecl d{path, ParamKind::integer, std::to_string(def), "", -inf, inf, {}, doc};
  if (min != std::numeric_limits<long>::min()) d.min = static_cast<double>(min);
  if (max != std::numeric_limits<long>::max()) d.max = static_cast<double>(max);
  return declare(std::move(d));
}

Parameters& Parameters::boolean(const std::string& path, bool def, const std::string& doc) {
  return declare({path, ParamKind::boolean, def ? "true" : "false", "", -inf, inf, {}, doc});
}

Parameters& Parameters::text(const std::string& path, const std::string& def,
                             const std::string& doc) {
  return declare({path, ParamKind::text, def, "", -inf, inf, {}, doc});
}

Parameters& Parameters::selection(const std::string& path, const std::string& def,
                                  const std::vector<std::string>& choices,
                                  const std::string& doc) {
  return declare({path, ParamKind::selection, def, "", -inf, inf, choices, doc});
}

Parameters& Parameters::real_list(const std::string& path, const std::string& def,
                                  const std::string& unit, const std::string& doc,
                                  double min, double max) {
  return declare({path, ParamKind::real_list, def, unit, min, max, {}, doc});
}

std::string Parameters::validated(const ParamDecl& d, const std::string& raw,
                                  const std::string& where) const {
  const std::string value = trim(raw);
  auto bad = [&](const std::string& why) {
    return InputError(fmt::format("{}: '{}' = '{}' is not valid: {}", where, d.path, value, why));
  };
  auto check_range = [&](double x) {
    if (x < d.min || x > d.max) throw bad(fmt::format("out of {}", format_range(d)));
  };
  switch (d.kind) {
    case ParamKind::boolean: {
      bool b;
      if (!parse_bool(value, b)) throw bad("expected " + std::string(kind_name(d.kind)));
      return b ? "true" : "false";
    }
    case ParamKind::integer: {
      long i;
      if (!parse_long(value, i)) throw bad("expected " + std::string(kind_name(d.kind)));
      check_range(static_cast<double>(i));
      return std::to_string(i);
    }
    case ParamKind::real: {
      double x;
      if (!parse_double(value, x)) throw bad("expected " + std::string(kind_name(d.kind)));
      check_range(x);
      return value;
    }
    case ParamKind::real_list: {
      if (value.empty()) return value;
      for (const auto& item : split(value, ',')) {
        double x;
        if (!parse_double(item, x))
          throw bad("expected " + std::string(kind_name(d.kind)) + ", '" + item + "' is not a number");
        check_range(x);
      }
      return value;
    }
    case ParamKind::selection: {
      if (std::find(d.choices.begin(), d.choices.end(), value) != d.choices.end()) return value;
      std::string best;
      size_t best_d = std::string::npos;
      for (const auto& c : d.choices) {
        const size_t dist = edit_distance(c, value);
        if (dist < best_d) best_d = dist, best = c;
      }
      throw bad(fmt::format("choose one of {}{}", join(d.choices, ", "),
                            best.empty() ? "" : " (did you mean '" + best + "'?)"));
    }
    case ParamKind::text: return value;
  }
  return value;
}

std::string Parameters::closest_key(const std::string& path) const {
  std::string best;
  size_t best_d = std::string::npos;
  for (const auto& d : decls_) {
    const size_t dist = edit_distance(d.path, path);
    if (dist < best_d) best_d = dist, best = d.path;
  }
  return best;
}

void Parameters::set(const std::string& path, const std::string& value, const std::string& where) {
  const auto it = index_.find(path);
  if (it == index_.end()) {
    const std::string near = closest_key(path);
    throw InputError(fmt::format("{}: unknown parameter '{}'{}", where, path,
                                 near.empty() ? "" : " (did you mean '" + near + "'?)"));
  }
  values_[path] = validated(decls_[it->second], value, where);
  set_from_[path] = where;
}

void Parameters::set_assignment(const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw InputError(fmt::format("{} '{}': expected subsection/key=value", source, assignment));
  set(trim(assignment.substr(0, eq)), assignment.substr(eq + 1), source);
}

namespace {

std::string file_text(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("parameter file '{}' cannot be opened", file));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The one .prm syntax reader: calls assign(path, value, "source:line") for every 'set'
// line, in order, with the path of its enclosing subsections.
void parse_prm(const std::string& text, const std::string& source,
               const std::function<void(const std::string&, const std::string&, const std::string&)>& assign) {
  std::vector<std::string> sections;
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string where = fmt::format("{}:{}", source, line_no);
    std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    if (line.rfind("subsection", 0) == 0 && (line.size() == 10 || std::isspace(line[10]))) {
      const std::string name = trim(line.substr(10));
      if (name.empty()) throw InputError(where + ": 'subsection' without a name");
      sections.push_back(name);
    } else if (line == "end") {
      if (sections.empty()) throw InputError(where + ": 'end' without a matching 'subsection'");
      sections.pop_back();
    } else if (line.rfind("set", 0) == 0 && line.size() > 3 && std::isspace(line[3])) {
      const auto eq = line.find('=');
      if (eq == std::string::npos) throw InputError(where + ": expected 'set key = value'");
      std::string path;
      for (const auto& s : sections) path += s + "/";
      path += trim(line.substr(3, eq - 3));
      assign(path, line.substr(eq + 1), where);
    } else {
      throw InputError(fmt::format("{}: cannot read '{}' (expected 'subsection NAME', "
                                   "'set key = value' or 'end')", where, line));
    }
  }
  if (!sections.empty())
    throw InputError(fmt::format("{}: subsection '{}' is never closed with 'end'", source,
                                 sections.back()));
}

}  // namespace

void Parameters::read_file(const std::string& file) { read_string(file_text(file), file); }

void Parameters::read_string(const std::string& text, const std::string& source) {
  parse_prm(text, source, [this](const std::string& path, const std::string& value, const std::string& where) {
    set(path, value, where);
  });
}

std::map<std::string, PrmEntry> read_prm_entries(const std::string& file) {
  std::map<std::string, PrmEntry> out;
  parse_prm(file_text(file), file, [&out](const std::string& path, const std::string& value, const std::string& where) {
    out[path] = {trim(value), where};
  });
  return out;
}

const ParamDecl& Parameters::decl_of(const std::string& path, ParamKind kind) const {
  const auto it = index_.find(path);
  require_internal(it != index_.end(), "undeclared parameter read: " + path);
  const ParamDecl& d = decls_[it->second];
  require_internal(d.kind == kind || (kind == ParamKind::text && d.kind == ParamKind::selection),
                   "parameter read as the wrong kind: " + path);
  return d;
}

double Parameters::get_real(const std::string& path) const {
  decl_of(path, ParamKind::real);
  return std::strtod(values_.at(path).c_str(), nullptr);
}

long Parameters::get_int(const std::string& path) const {
  decl_of(path, ParamKind::integer);
  return std::strtol(values_.at(path).c_str(), nullptr, 10);
}

bool Parameters::get_bool(const std::string& path) const {
  decl_of(path, ParamKind::boolean);
  return values_.at(path) == "true";
}

std::string Parameters::get_text(const std::string& path) const {
  decl_of(path, ParamKind::text);
  return values_.at(path);
}

std::vector<double> Parameters::get_real_list(const std::string& path) const {
  decl_of(path, ParamKind::real_list);
  std::vector<double> out;
  const std::string v = values_.at(path);
  if (trim(v).empty()) return out;
  for (const auto& item : split(v, ',')) out.push_back(std::strtod(item.c_str(), nullptr));
  return out;
}

std::array<double, 3> Parameters::get_point(const std::string& path) const {
  const auto v = get_real_list(path);
  if (v.size() != 3) {
    const auto from = set_from_.count(path) ? set_from_.at(path) : "the default";
    throw InputError(fmt::format("{}: '{}' must have 3 components, has {}", from, path, v.size()));
  }
  return {v[0], v[1], v[2]};
}

bool Parameters::was_set(const std::string& path) const { return set_from_.count(path) > 0; }

namespace {
// Whether two values of a declared kind mean the same ("1e-4" and "0.0001" do).
bool same_value(const ParamDecl& d, const std::string& a, const std::string& b) {
  if (d.kind != ParamKind::real && d.kind != ParamKind::real_list) return trim(a) == trim(b);
  const auto xs = split(a, ','), ys = split(b, ',');
  if (xs.size() != ys.size()) return trim(a).empty() && trim(b).empty();
  for (size_t i = 0; i < xs.size(); ++i) {
    double x = 0, y = 0;
    if (!parse_double(xs[i], x) || !parse_double(ys[i], y)) {
      if (xs[i] != ys[i]) return false;
    } else if (x != y) {
      return false;
    }
  }
  return true;
}
}  // namespace

std::vector<Parameters::Change> Parameters::changes_from_defaults() const {
  std::vector<Change> out;
  for (const auto& d : decls_) {
    const auto from = set_from_.find(d.path);
    if (from == set_from_.end()) continue;
    const std::string& value = values_.at(d.path);
    if (same_value(d, value, validated(d, d.default_value, d.path))) continue;
    out.push_back({d.path, value, d.default_value, from->second});
  }
  return out;
}
bool Parameters::has(const std::string& path) const { return index_.count(path) > 0; }

std::string Parameters::to_prm(const std::string& header, bool defaults_only) const {
  std::string out;
  for (const auto& line : split(header, '\n')) out += "# " + line + "\n";
  // Group keys by their subsection path, keeping first-declaration order of groups.
  std::vector<std::string> groups;
  std::map<std::string, std::vector<const ParamDecl*>> members;
  for (const auto& d : decls_) {
    const auto slash = d.path.rfind('/');
    const std::string group = slash == std::string::npos ? "" : d.path.substr(0, slash);
    if (!members.count(group)) groups.push_back(group);
    members[group].push_back(&d);
  }
  for (const auto& group : groups) {
    const auto sections = group.empty() ? std::vector<std::string>{} : split(group, '/');
    out += "\n";
    std::string indent;
    for (const auto& s : sections) {
      out += indent + "subsection " + s + "\n";
      indent += "  ";
    }
    for (const ParamDecl* d : members[group]) {
      std::string note = d->doc;
      if (!d->unit.empty()) note += " [" + d->unit + "]";
      const std::string range = format_range(*d);
      if (!range.empty() && d->kind != ParamKind::boolean) note += ", " + range;
      if (d->kind == ParamKind::selection) note += ", one of: " + join(d->choices, " | ");
      out += indent + "# " + note + "\n";
      const std::string key = d->path.substr(group.empty() ? 0 : group.size() + 1);
      const std::string value = defaults_only ? d->default_value : values_.at(d->path);
      out += indent + "set " + key + " = " + value + "\n";
    }
    for (size_t i = sections.size(); i-- > 0;) {
      indent.resize(indent.size() - 2);
      out += indent + "end\n";
    }
  }
  return out;
}

}  // namespace pulmo
