// Writes the test surfaces of tube_surface.hpp, for the golden cases and the shell tests:
//   make_test_surface tube|coarse-tube|open|untagged|crossing|tube-in-mm OUT.vtp
#include <iostream>
#include <string>

#include <vtkCellData.h>
#include <vtkPolyData.h>

#include "pipeline/vtk_io.hpp"
#include "tests/unit/tetmesh/tube_surface.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: make_test_surface tube|coarse-tube|open|untagged|crossing|tube-in-mm OUT.vtp\n";
    return 1;
  }
  const std::string kind = argv[1];
  vtkSmartPointer<vtkPolyData> s;
  if (kind == "tube" || kind == "untagged") {
    s = pulmo::test_surfaces::make_tube();
    if (kind == "untagged") s->GetCellData()->RemoveArray(pulmo::cell_entity_ids);
  } else if (kind == "open") {
    s = pulmo::test_surfaces::make_tube();
    s->BuildCells();
    s->DeleteCell(s->GetNumberOfCells() - 1);  // one cap triangle gone: a hole
    s->RemoveDeletedCells();
  } else if (kind == "coarse-tube") {
    pulmo::test_surfaces::TubeSpec spec;
    spec.around = 12, spec.along = 9, spec.cap_rings = 2;
    s = pulmo::test_surfaces::make_tube(spec);
  } else if (kind == "crossing") {
    s = pulmo::test_surfaces::make_crossing_tubes();
  } else if (kind == "tube-in-mm") {
    // The tube's numbers in millimetres, but LengthUnit still says metres.
    pulmo::test_surfaces::TubeSpec spec;
    spec.radius *= 1000, spec.length *= 1000;
    s = pulmo::test_surfaces::make_tube(spec);
  } else {
    std::cerr << "make_test_surface: unknown kind '" << kind << "'\n";
    return 1;
  }
  pulmo::write_surface(s, argv[2]);
  return 0;
}
