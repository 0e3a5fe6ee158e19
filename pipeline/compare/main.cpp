// pulmo-compare: compares two outputs field by field under a tolerance file.
//
// Sample runs:
//   pulmo-compare out/hex.vtu expected/hex.vtu --tolerances tolerances/hex.vtu.json
//
// Exit 0 when every field and the topology agree, 1 when anything differs (or an input
// is wrong); the report lists every field before the verdict.
#include <iostream>

#include "pipeline/compare/compare.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"

int main(int argc, char** argv) {
  pulmo::Stage stage({"pulmo-compare", "compare two outputs (.vtu .vtp .csv .h5) under per-field tolerances",
                      "Every field present in either file needs a tolerance; topology is compared\n"
                      "exactly or by invariants (counts, volume, area, quality, tag set).",
                      "  pulmo-compare actual.vtu expected.vtu --tolerances tol.json"});
  std::string actual, expected, tolerances;
  stage.input("actual", actual, "the output to check");
  stage.input("expected", expected, "the stored expected output");
  stage.input("-t,--tolerances", tolerances, "tolerance file (JSON)");
  return stage.run(argc, argv, [&] {
    const auto report = pulmo::compare::compare_files(actual, expected,
                                                      pulmo::compare::read_tolerances(tolerances));
    pulmo::log::info("pulmo-compare: {} against {}\n{}", actual, expected, report.text());
    if (report.ok()) {
      pulmo::log::info("pulmo-compare: PASS");
      return 0;
    }
    throw pulmo::InputError(actual + " differs from " + expected + " beyond tolerance (see the report above)");
  });
}
