// Numeric comparison of two outputs, the engine behind every golden-file test.
//
// Tolerance file (JSON):
//   {
//     "topology": "exact" | "invariants" | "none",
//     "invariants": { "count_percent": 2, "volume_rel": 1e-6, "area_rel": 1e-6,
//                     "quality_abs": 0.05, "cell_entity_ids": true, "hausdorff_abs": 2e-4 },
//     "fields": { "pressure": {"abs": 1e-8, "rel": 1e-6},
//                 "BoundaryNames": {"exact": true},
//                 "Points": {"abs": 1e-12, "rel": 0} }
//   }
// A value passes when |a - b| <= abs + rel * |b| (b the expected file). Every field in
// either file must have an entry, or the comparison fails. Under "exact" topology fields
// are compared value by value; under "invariants" (meshing outputs, whose exact points
// may change with a library version) by their per-component minimum, maximum and mean,
// and, with "hausdorff_abs", by the symmetric point-to-cell Hausdorff distance between
// the two surfaces (the surface goldens hold it to a tenth of their edge length).
// Every field is checked before the verdict; the report says how many values were off
// and the largest difference per field.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pulmo::compare {

struct FieldReport {
  std::string name;
  size_t compared = 0;
  size_t off = 0;
  double max_abs_diff = 0;
  double max_rel_diff = 0;
  std::string problem;  // non-empty: missing, no tolerance, shape mismatch, ...
  bool ok() const { return problem.empty() && off == 0; }
};

struct Report {
  std::vector<std::string> topology_problems;
  std::vector<std::string> notes;  // measured figures worth printing (e.g. the Hausdorff distance)
  std::vector<FieldReport> fields;
  bool ok() const;
  std::string text() const;
};

// Compares `actual` against `expected` (.vtu, .vtp, .csv or .h5, both the same kind).
Report compare_files(const std::string& actual, const std::string& expected,
                     const nlohmann::json& tolerances);
nlohmann::json read_tolerances(const std::string& path);  // InputError naming the file

}  // namespace pulmo::compare
