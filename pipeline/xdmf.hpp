// XDMF + HDF5 time series that ParaView opens directly (Debian's VTK 9.1 has no XDMF
// module, so the format is written here). Collective over `comm`: each rank writes its
// own slice of points, cells and fields with parallel HDF5.
//
// Layout in `folder`: <name>.xdmf (the index, rewritten atomically after each step so a
// run still going or killed opens as it stands), <name>-mesh.h5 (/points, /cells) and one
// <name>-NNNNNN.h5 per step (/<field> datasets).
#pragma once
#include <mpi.h>

#include <string>
#include <vector>

namespace pulmo {

struct XdmfMesh {
  std::vector<double> points;    // 3 x local points (owned by this rank)
  std::vector<long long> cells;  // nodes_per_cell x local cells, GLOBAL point numbers
  std::string topology = "Hexahedron";  // XDMF name: Hexahedron, Quadrilateral, Triangle, Tetrahedron
  int nodes_per_cell = 8;
};

struct XdmfField {
  std::string name;
  int components = 1;        // 1 scalar, 3 vector
  bool on_cells = false;     // false: one value per point (in the rank's point order)
  std::vector<double> data;  // components x local points (or cells)
};

class XdmfWriter {
 public:
  XdmfWriter(MPI_Comm comm, std::string folder, std::string name);
  void write_mesh(const XdmfMesh& mesh);
  // Appends step `t`; `index` names the step file. Steps with index >= a restarted run's
  // first new step replace what was there.
  void write_step(double t, long index, const std::vector<XdmfField>& fields);
  // For restart: forget steps after time t (they will be written again).
  void truncate_after(double t);
  std::string xdmf_path() const;

 private:
  void write_index() const;
  MPI_Comm comm_;
  std::string folder_, name_;
  long long n_points_ = 0, n_cells_ = 0, point_offset_ = 0, cell_offset_ = 0;
  long long local_points_ = 0, local_cells_ = 0;
  XdmfMesh shape_;
  struct Step {
    double t;
    std::string file;
    std::vector<std::pair<std::string, std::pair<int, bool>>> fields;  // name, (comps, on_cells)
  };
  std::vector<Step> steps_;
};

// Serial reads of HDF5 datasets (pulmo-compare, postprocessing, restart).
std::vector<std::string> h5_dataset_names(const std::string& file);  // recursive, "/a/b"
std::vector<double> h5_read_doubles(const std::string& file, const std::string& dataset,
                                    std::vector<unsigned long long>* dims = nullptr);

}  // namespace pulmo
