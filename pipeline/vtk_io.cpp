#include "pipeline/vtk_io.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <mutex>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataSet.h>
#include <vtkCleanPolyData.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkLogger.h>
#include <vtkOBJReader.h>
#include <vtkOBJWriter.h>
#include <vtkOutputWindow.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLDataSetWriter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>
#include <vtkXMLWriter.h>
#include <vtkObjectFactory.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"

namespace pulmo {
namespace {

// Keeps VTK's messages instead of printing them: stages report one sentence of their own.
class CapturingOutputWindow : public vtkOutputWindow {
 public:
  static CapturingOutputWindow* New();
  vtkTypeMacro(CapturingOutputWindow, vtkOutputWindow)
  void DisplayText(const char* text) override { keep(text); }
  void DisplayErrorText(const char* text) override { keep(text); }
  void DisplayWarningText(const char* text) override { keep(text); }
  void DisplayGenericWarningText(const char* text) override { keep(text); }
  void DisplayDebugText(const char* text) override { keep(text); }
  std::string take() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string out;
    out.swap(last_);
    return out;
  }

 private:
  void keep(const char* text) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string t = text ? text : "";
    // VTK prefixes "ERROR: In file, line N\nvtkClass (0x...): message": keep the message.
    const auto colon = t.rfind("): ");
    if (colon != std::string::npos) t = t.substr(colon + 3);
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
    last_ = t;
  }
  std::mutex mutex_;
  std::string last_;
};
vtkStandardNewMacro(CapturingOutputWindow);

vtkSmartPointer<CapturingOutputWindow> g_window;

std::string vtk_reason() {
  const std::string m = last_vtk_message();
  return m.empty() ? "" : " (" + m + ")";
}

void require_nonempty_file(const std::string& path, const std::string& what) {
  require_readable_file(path, what);
  if (std::filesystem::file_size(path) == 0)
    throw InputError(fmt::format("{} '{}' is empty", what, path));
}

template <class Writer>
void write_xml_with(vtkDataObject* data, const std::string& path) {
  AtomicFile out(path);
  auto w = vtkSmartPointer<Writer>::New();
  w->SetInputData(data);
  w->SetFileName(out.temp_path().c_str());
  w->SetDataModeToAppended();
  w->SetCompressorTypeToZLib();
  w->EncodeAppendedDataOff();
  if (w->Write() != 1)
    throw InputError(fmt::format("cannot write '{}'{}", path, vtk_reason()));
  out.commit();
}

}  // namespace

void silence_vtk_output() {
  if (!g_window) {
    g_window = vtkSmartPointer<CapturingOutputWindow>::New();
    vtkOutputWindow::SetInstance(g_window);
    // VTK 9 also logs every error to stderr through vtkLogger, beside the window.
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
  }
}

std::string last_vtk_message() { return g_window ? g_window->take() : ""; }

std::string lowercase_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

vtkSmartPointer<vtkPolyData> read_surface(const std::string& path) {
  require_nonempty_file(path, "surface");
  const std::string ext = lowercase_extension(path);
  last_vtk_message();
  vtkSmartPointer<vtkPolyData> out;
  auto run = [&](auto reader) {
    reader->SetFileName(path.c_str());
    reader->Update();
    out = reader->GetOutput();
  };
  if (ext == ".vtp") {
    run(vtkSmartPointer<vtkXMLPolyDataReader>::New());
  } else if (ext == ".stl") {
    run(vtkSmartPointer<vtkSTLReader>::New());
  } else if (ext == ".ply") {
    run(vtkSmartPointer<vtkPLYReader>::New());
  } else if (ext == ".obj") {
    run(vtkSmartPointer<vtkOBJReader>::New());
  } else {
    throw InputError(fmt::format("surface '{}': unknown format '{}' (use .vtp, .stl, .ply or .obj)",
                                 path, ext));
  }
  if (!out || out->GetNumberOfPoints() == 0 || out->GetNumberOfPolys() == 0)
    throw InputError(fmt::format("surface '{}' has no triangles: not a readable {} file{}", path,
                                 ext, vtk_reason()));
  auto copy = vtkSmartPointer<vtkPolyData>::New();
  copy->DeepCopy(out);
  return copy;
}

vtkSmartPointer<vtkUnstructuredGrid> read_volume_mesh(const std::string& path) {
  require_nonempty_file(path, "mesh");
  const std::string ext = lowercase_extension(path);
  if (ext != ".vtu")
    throw InputError(fmt::format("mesh '{}': expected a .vtu file, got '{}'", path, ext));
  last_vtk_message();
  auto reader = vtkSmartPointer<vtkXMLUnstructuredGridReader>::New();
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (!grid || grid->GetNumberOfPoints() == 0 || grid->GetNumberOfCells() == 0)
    throw InputError(fmt::format("mesh '{}' has no cells: not a readable .vtu file{}", path,
                                 vtk_reason()));
  auto copy = vtkSmartPointer<vtkUnstructuredGrid>::New();
  copy->DeepCopy(grid);
  return copy;
}

void write_vtk_xml(vtkDataObject* data, const std::string& path) {
  if (lowercase_extension(path) == ".vtp") return write_xml_with<vtkXMLPolyDataWriter>(data, path);
  if (lowercase_extension(path) == ".vtu")
    return write_xml_with<vtkXMLUnstructuredGridWriter>(data, path);
  write_xml_with<vtkXMLDataSetWriter>(data, path);
}

void write_surface(vtkPolyData* surface, const std::string& path) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".vtp") return write_xml_with<vtkXMLPolyDataWriter>(surface, path);
  AtomicFile out(path);
  bool ok = false;
  if (ext == ".stl") {
    auto w = vtkSmartPointer<vtkSTLWriter>::New();
    w->SetInputData(surface);
    w->SetFileName(out.temp_path().c_str());
    w->SetFileTypeToBinary();
    ok = w->Write() == 1;
  } else if (ext == ".ply") {
    auto w = vtkSmartPointer<vtkPLYWriter>::New();
    w->SetInputData(surface);
    w->SetFileName(out.temp_path().c_str());
    ok = w->Write() == 1;
  } else if (ext == ".obj") {
    auto w = vtkSmartPointer<vtkOBJWriter>::New();
    w->SetInputData(surface);
    w->SetFileName(out.temp_path().c_str());
    ok = w->Write() == 1;
  } else {
    throw InputError(fmt::format("cannot write surface '{}': unknown format '{}' (use .vtp, .stl, .ply or .obj)",
                                 path, ext));
  }
  if (!ok) throw InputError(fmt::format("cannot write '{}'{}", path, vtk_reason()));
  out.commit();
}

void write_volume_mesh(vtkUnstructuredGrid* mesh, const std::string& path) {
  if (lowercase_extension(path) != ".vtu")
    throw InputError(fmt::format("cannot write mesh '{}': expected a .vtu file name", path));
  write_xml_with<vtkXMLUnstructuredGridWriter>(mesh, path);
}

// ---- units -------------------------------------------------------------------------

double metres_per(const std::string& unit, const std::string& where) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  throw InputError(fmt::format("{}: length unit '{}' is not one of mm, cm, m", where, unit));
}

std::optional<std::string> length_unit_of(vtkDataObject* data) {
  auto* fd = data->GetFieldData();
  auto* arr = fd ? vtkStringArray::SafeDownCast(fd->GetAbstractArray("LengthUnit")) : nullptr;
  if (!arr || arr->GetNumberOfValues() == 0) return std::nullopt;
  return arr->GetValue(0);
}

void set_length_unit(vtkDataObject* data, const std::string& unit) {
  auto arr = vtkSmartPointer<vtkStringArray>::New();
  arr->SetName("LengthUnit");
  arr->InsertNextValue(unit);
  data->GetFieldData()->RemoveArray("LengthUnit");
  data->GetFieldData()->AddArray(arr);
}

std::string resolve_length_unit(const std::string& cli_choice, vtkDataObject* data,
                                const std::string& file) {
  if (!cli_choice.empty()) {
    metres_per(cli_choice, "--length-unit");
    return cli_choice;
  }
  if (auto u = length_unit_of(data)) {
    metres_per(*u, file + " (field data LengthUnit)");
    return *u;
  }
  throw InputError(fmt::format("'{}' does not say its length unit: give --length-unit mm|cm|m", file));
}

void scale_to_metres(vtkDataObject* data, double factor, const std::vector<std::string>& length_arrays) {
  auto* ds = vtkDataSet::SafeDownCast(data);
  require_internal(ds != nullptr, "scale_to_metres on a non-dataset");
  if (factor != 1.0) {
    vtkPoints* pts = nullptr;
    if (auto* pd = vtkPolyData::SafeDownCast(ds)) pts = pd->GetPoints();
    if (auto* ug = vtkUnstructuredGrid::SafeDownCast(ds)) pts = ug->GetPoints();
    require_internal(pts != nullptr, "scale_to_metres: no points");
    for (vtkIdType i = 0; i < pts->GetNumberOfPoints(); ++i) {
      double p[3];
      pts->GetPoint(i, p);
      pts->SetPoint(i, p[0] * factor, p[1] * factor, p[2] * factor);
    }
    pts->Modified();
    for (const auto& name : length_arrays) {
      vtkDataArray* a = ds->GetPointData()->GetArray(name.c_str());
      if (!a) continue;
      for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
        for (int c = 0; c < a->GetNumberOfComponents(); ++c)
          a->SetComponent(i, c, a->GetComponent(i, c) * factor);
    }
  }
  set_length_unit(data, "m");
}

// ---- tags --------------------------------------------------------------------------

std::vector<int> read_cell_tags(vtkDataSet* data, const std::string& file) {
  vtkDataArray* a = data->GetCellData()->GetArray(cell_entity_ids);
  if (!a)
    throw InputError(fmt::format("'{}' has no {} cell array: boundaries are not tagged", file,
                                 cell_entity_ids));
  std::vector<int> tags(static_cast<size_t>(a->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) tags[i] = static_cast<int>(a->GetTuple1(i));
  return tags;
}

void set_cell_tags(vtkDataSet* data, const std::vector<int>& tags) {
  auto arr = vtkSmartPointer<vtkIntArray>::New();
  arr->SetName(cell_entity_ids);
  arr->SetNumberOfValues(static_cast<vtkIdType>(tags.size()));
  for (size_t i = 0; i < tags.size(); ++i) arr->SetValue(static_cast<vtkIdType>(i), tags[i]);
  data->GetCellData()->RemoveArray(cell_entity_ids);
  data->GetCellData()->AddArray(arr);
}

std::map<int, std::string> read_boundary_names(vtkDataObject* data) {
  std::map<int, std::string> names;
  auto* arr = vtkStringArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(boundary_names));
  if (!arr) return names;
  for (vtkIdType k = 0; k < arr->GetNumberOfValues(); ++k)
    if (!arr->GetValue(k).empty()) names[static_cast<int>(k) + 1] = arr->GetValue(k);
  return names;
}

void set_boundary_names(vtkDataObject* data, const std::map<int, std::string>& names) {
  auto arr = vtkSmartPointer<vtkStringArray>::New();
  arr->SetName(boundary_names);
  const int max_tag = names.empty() ? 0 : names.rbegin()->first;
  arr->SetNumberOfValues(max_tag);
  for (int t = 1; t <= max_tag; ++t) arr->SetValue(t - 1, names.count(t) ? names.at(t) : "");
  data->GetFieldData()->RemoveArray(boundary_names);
  data->GetFieldData()->AddArray(arr);
}

}  // namespace pulmo
