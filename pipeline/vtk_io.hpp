// Readers and writers for the geometry files stages hand each other (.vtu, .vtp) and
// the surfaces users bring (.stl, .ply, .obj). Every failure is an InputError naming the
// file; every write is atomic; what is written opens in ParaView as it is.
#pragma once
#include <string>

#include <vtkSmartPointer.h>

class vtkPolyData;
class vtkUnstructuredGrid;
class vtkDataObject;

namespace pulmo {

// VTK prints its own multi-line errors; stages report one sentence instead. After this,
// VTK messages are captured; last_vtk_message() returns (and clears) the latest one.
void silence_vtk_output();
std::string last_vtk_message();

// Surface: .vtp, .stl, .ply or .obj, chosen by extension. Triangles and polygons only.
vtkSmartPointer<vtkPolyData> read_surface(const std::string& path);
// Volume mesh: .vtu.
vtkSmartPointer<vtkUnstructuredGrid> read_volume_mesh(const std::string& path);

// Writes by extension (.vtp/.stl/.ply/.obj for surfaces, .vtu for volumes), atomically.
// XML files are written binary, appended, zlib-compressed.
void write_surface(vtkPolyData* surface, const std::string& path);
void write_volume_mesh(vtkUnstructuredGrid* mesh, const std::string& path);
// Any XML dataset (.vtp, .vtu, .vti) by extension, atomically.
void write_vtk_xml(vtkDataObject* data, const std::string& path);

std::string lowercase_extension(const std::string& path);  // ".vtp"

}  // namespace pulmo
