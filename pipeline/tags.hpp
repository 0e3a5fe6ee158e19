// Boundary tags (vmtk's convention): a cell array CellEntityIds on surfaces and on the
// boundary faces of volume meshes. Volume cells carry 0, the wall 1, the inlet 2, the
// outlets 3, 4, ... Names are kept in field data BoundaryNames, a string array whose
// entry k names tag k + 1 ("wall", "inlet", "outlet_rpa", ...).
#pragma once
#include <map>
#include <string>
#include <vector>

class vtkDataSet;
class vtkDataObject;

namespace pulmo {

constexpr const char* cell_entity_ids = "CellEntityIds";
constexpr const char* boundary_names = "BoundaryNames";
constexpr int tag_volume = 0;
constexpr int tag_wall = 1;
constexpr int tag_inlet = 2;
constexpr int tag_first_outlet = 3;

std::vector<int> read_cell_tags(vtkDataSet* data, const std::string& file);  // InputError if absent
void set_cell_tags(vtkDataSet* data, const std::vector<int>& tags);
// tag -> name, from BoundaryNames (empty map if absent)
std::map<int, std::string> read_boundary_names(vtkDataObject* data);
void set_boundary_names(vtkDataObject* data, const std::map<int, std::string>& names);

}  // namespace pulmo
