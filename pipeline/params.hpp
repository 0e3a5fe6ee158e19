// Parameter files in the deal.II / lifex .prm syntax, each key declared once.
//
//   subsection time
//     set dt = 1e-4     # comments run to the end of the line
//   end
//
// A key is addressed by its path: subsections, a slash, the key ("time/dt"); the same
// syntax is used by `--set time/dt=5e-5`. A declaration (kind, default, unit, range, one
// line of doc) drives parsing, validation, --help and --print-parameters. Unknown keys,
// wrong types and out-of-range values are InputErrors naming the file, line, key and the
// closest valid key.
#pragma once
#include <array>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace pulmo {

enum class ParamKind { boolean, integer, real, text, selection, real_list };

struct ParamDecl {
  std::string path;           // "subsection/.../key"
  ParamKind kind = ParamKind::text;
  std::string default_value;  // as a .prm file would write it
  std::string unit;           // SI unit or "" (dimensionless), shown in brackets
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  // selection only
  std::string doc;
};

class Parameters {
 public:
  static constexpr double inf = std::numeric_limits<double>::infinity();

  // Declarations. Each returns *this so a stage can chain them in one place.
  Parameters& real(const std::string& path, double default_value, const std::string& unit,
                   const std::string& doc, double min = -inf, double max = inf);
  Parameters& integer(const std::string& path, long default_value, const std::string& doc,
                      long min = std::numeric_limits<long>::min(),
                      long max = std::numeric_limits<long>::max());
  Parameters& boolean(const std::string& path, bool default_value, const std::string& doc);
  Parameters& text(const std::string& path, const std::string& default_value,
                   const std::string& doc);
  Parameters& selection(const std::string& path, const std::string& default_value,
                        const std::vector<std::string>& choices, const std::string& doc);
  // Comma-separated reals, e.g. a point "0, 0.01, 0" or a list of times.
  Parameters& real_list(const std::string& path, const std::string& default_value,
                        const std::string& unit, const std::string& doc, double min = -inf,
                        double max = inf);

  // Reading. `source` names the file in messages.
  void read_file(const std::string& file);
  void read_string(const std::string& text, const std::string& source);
  // "subsection/key=value" (the --set syntax).
  void set_assignment(const std::string& assignment, const std::string& source = "--set");
  void set(const std::string& path, const std::string& value, const std::string& where);

  // Access. Asking for an undeclared key or the wrong kind is an InternalError.
  double get_real(const std::string& path) const;
  long get_int(const std::string& path) const;
  bool get_bool(const std::string& path) const;
  std::string get_text(const std::string& path) const;
  std::vector<double> get_real_list(const std::string& path) const;
  std::array<double, 3> get_point(const std::string& path) const;
  bool was_set(const std::string& path) const;  // by a file or --set, not the default
  // Every key whose value differs from its declared default (numbers compared as numbers),
  // in declaration order, with where it was set: what a report shows first.
  struct Change {
    std::string path, value, default_value, from;
  };
  std::vector<Change> changes_from_defaults() const;
  bool has(const std::string& path) const;

  // The whole set as a .prm file: declaration order, grouped by subsection, each key with
  // its doc, unit and range as comments. With defaults_only, the declared defaults.
  std::string to_prm(const std::string& header, bool defaults_only = false) const;
  const std::vector<ParamDecl>& declarations() const { return decls_; }
  // The declared key closest to `path` (for "did you mean" messages).
  std::string closest_key(const std::string& path) const;

 private:
  Parameters& declare(ParamDecl decl);
  const ParamDecl& decl_of(const std::string& path, ParamKind kind) const;
  std::string validated(const ParamDecl& decl, const std::string& value,
                        const std::string& where) const;
  std::vector<ParamDecl> decls_;
  std::map<std::string, size_t> index_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::string> set_from_;
};

// One assignment of a .prm file read with no declarations.
struct PrmEntry {
  std::string value;  // trimmed, as written
  std::string where;  // "file:line"
};
// The assignments of a .prm file by path ("subsection/.../key"), subsections honoured, a
// later assignment of a key winning; no declarations, so no key is refused. For reading
// what another stage wrote (its <output>.used.prm); a stage's own input goes through
// Parameters, whose declarations check every key. InputError for a file that cannot be
// opened or a line that is not .prm syntax.
std::map<std::string, PrmEntry> read_prm_entries(const std::string& file);

// Levenshtein distance, for "did you mean" suggestions.
size_t edit_distance(const std::string& a, const std::string& b);
std::string trim(const std::string& s);

}  // namespace pulmo
