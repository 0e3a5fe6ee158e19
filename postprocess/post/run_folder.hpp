// Reading a pulmo-fsi run folder (pipeline/README.md, "Run folder"): the XDMF index
// fields.xdmf, the mesh fields-mesh.h5 (/points, /cells) and one fields-NNNNNN.h5 per
// output step, plus the boundary quadrilaterals of the solver's input mesh (hex .vtu),
// whose points must be the run's points in the same order.
#pragma once
#include <array>
#include <map>
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

class vtkUnstructuredGrid;
class vtkDoubleArray;

namespace pulmo::post {

struct RunStep {
  double t = 0;                     // [s]
  long index = 0;                   // NNNNNN of fields-NNNNNN.h5 and valve-NNNNNN.vtp
  std::string file;                 // absolute path of the step's .h5
  std::vector<std::string> fields;  // point fields listed in the index
};

// Fields of one output step, one value (or 3) per mesh point.
struct StepFields {
  std::vector<double> velocity;  // 3 x N [m/s]
  std::vector<double> pressure;  // N [Pa]
  std::vector<double> phi;       // N [m], empty if the solver did not write it
};

class RunFolder {
 public:
  // Parses RUN/fields.xdmf and reads the mesh; every step file it lists must exist.
  explicit RunFolder(const std::string& folder);

  const std::string& folder() const { return folder_; }
  const std::vector<RunStep>& steps() const { return steps_; }
  const std::vector<double>& points() const { return points_; }      // 3 x N [m]
  const std::vector<long long>& hexes() const { return hexes_; }     // 8 x M, VTK order
  size_t n_points() const { return points_.size() / 3; }
  size_t n_cells() const { return hexes_.size() / 8; }

  StepFields read_fields(size_t step) const;
  // The hexahedral mesh as a VTK grid (no fields); built once, shared.
  vtkSmartPointer<vtkUnstructuredGrid> grid() const { return grid_; }
  // The grid with velocity, pressure (and phi) of `step` as point data (shares geometry).
  vtkSmartPointer<vtkUnstructuredGrid> read_step(size_t step) const;
  // RUN/valve-NNNNNN.vtp of the step (or valve0-NNNNNN.vtp, valve1-... with several
  // valves); empty when the solver wrote none. valve_file: the first of them, or "".
  std::vector<std::string> valve_files(size_t step) const;
  std::string valve_file(size_t step) const;
  std::string file(const std::string& name) const { return folder_ + "/" + name; }

 private:
  void parse_index();
  void read_mesh();
  std::string folder_;
  std::vector<RunStep> steps_;
  std::vector<double> points_;
  std::vector<long long> hexes_;
  vtkSmartPointer<vtkUnstructuredGrid> grid_;
};

// The tagged boundary quadrilaterals of the solver's input mesh, oriented so that their
// normal points out of the fluid domain.
struct BoundaryFaces {
  std::vector<std::array<long long, 4>> quads;  // global point ids (the run's numbering)
  std::vector<int> tags;                        // CellEntityIds: 1 wall, 2 inlet, 3.. outlets
  std::vector<long long> owner;                 // the hexahedron each quad bounds
  std::map<int, std::string> names;             // tag -> name (BoundaryNames, or "tag<k>")
  std::vector<int> tag_set() const;             // sorted distinct tags
  std::string name(int tag) const;
};

// Reads the boundary quads of `mesh_file` (the .vtu the solver read), numbered as the
// run's points. Its points should be the run's points in the same order; otherwise each
// is matched to the coincident run point (InputError when one has none).
BoundaryFaces read_boundary_faces(const std::string& mesh_file, const RunFolder& run);

// The mesh the solver read: `cli_choice` if given, else the first .vtu among the inputs
// of RUN/fsi.provenance.json. InputError when neither names one.
std::string resolve_mesh_file(const std::string& cli_choice, const RunFolder& run);

// A named VTK array of `comps` components holding `v` (tuples of comps values).
vtkSmartPointer<vtkDoubleArray> point_array(const std::string& name, int comps, const std::vector<double>& v);

}  // namespace pulmo::post
