// Lengths are metres inside Pulmo and in every file a stage writes (field data
// "LengthUnit" = "m"; JSON files carry "unit"). Stages that read outside geometry take
// --length-unit mm|cm|m, defaulting to the file's own unit, else an error asking for it.
#pragma once
#include <optional>
#include <string>
#include <vector>

class vtkDataObject;

namespace pulmo {

// Metres per unit: "m" -> 1, "cm" -> 0.01, "mm" -> 0.001. InputError for anything else.
double metres_per(const std::string& unit, const std::string& where);
std::optional<std::string> length_unit_of(vtkDataObject* data);  // field data LengthUnit
void set_length_unit(vtkDataObject* data, const std::string& unit);
// The unit to assume for `file`: the command-line choice if given, else the file's own
// LengthUnit; otherwise an InputError that asks for --length-unit.
std::string resolve_length_unit(const std::string& cli_choice, vtkDataObject* data,
                                const std::string& file);
// Multiplies all point coordinates by `factor`, and the point arrays that hold lengths
// (`length_arrays`, e.g. OpenDisplacement), then records LengthUnit = "m".
void scale_to_metres(vtkDataObject* data, double factor,
                     const std::vector<std::string>& length_arrays = {});

}  // namespace pulmo
