// A minimal stage used only by the tests of the stage contract: it reads a parameter
// file and an input, and writes one output with its provenance sidecars.
#include <fstream>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/stage.hpp"

int main(int argc, char** argv) {
  pulmo::Stage stage({"pulmo-contract-check", "test stage of the stage contract", "", ""});
  stage.parameters()
      .real("physics/density", 1060, "kg/m^3", "fluid density", 1, 1e5)
      .integer("time/steps", 10, "number of steps", 1, 1000)
      .selection("valve/mode", "full-fsi", {"full-fsi", "prescribed"}, "valve motion");
  std::string input, output;
  stage.input("-i,--input", input, "any input file");
  stage.output("-o,--output", output, "output text file");
  return stage.run(argc, argv, [&] {
    const auto& p = stage.parameters();
    if (p.get_int("time/steps") == 13) throw pulmo::NumericalError("step 13 diverged (test)");
    pulmo::write_text_file(output, pulmo::read_text_file(input) + std::to_string(p.get_real("physics/density")));
    stage.write_provenance(output);
    return 0;
  });
}
