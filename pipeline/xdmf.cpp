#include "pipeline/xdmf.hpp"

#include <hdf5.h>

#include <filesystem>

#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"

namespace pulmo {
namespace {

long long exscan(MPI_Comm comm, long long local) {
  long long offset = 0;
  MPI_Exscan(&local, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  return rank == 0 ? 0 : offset;
}

long long allsum(MPI_Comm comm, long long local) {
  long long total = 0;
  MPI_Allreduce(&local, &total, 1, MPI_LONG_LONG, MPI_SUM, comm);
  return total;
}

hid_t create_parallel_file(MPI_Comm comm, const std::string& path) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL);
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (file < 0) throw InputError(fmt::format("cannot create HDF5 file '{}'", path));
  return file;
}

// Writes rows [offset, offset + local) of a (global x width) dataset, collectively.
template <class T>
void write_rows(hid_t file, const std::string& name, hid_t type, const T* data,
                long long global_rows, long long offset, long long local_rows, int width) {
  hsize_t gdims[2] = {static_cast<hsize_t>(global_rows), static_cast<hsize_t>(width)};
  hid_t filespace = H5Screate_simple(2, gdims, nullptr);
  hid_t dset = H5Dcreate2(file, name.c_str(), type, filespace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t start[2] = {static_cast<hsize_t>(offset), 0};
  hsize_t count[2] = {static_cast<hsize_t>(local_rows), static_cast<hsize_t>(width)};
  H5Sselect_hyperslab(filespace, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t memspace = H5Screate_simple(2, count, nullptr);
  hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
  H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE);
  const herr_t status = H5Dwrite(dset, type, memspace, filespace, dxpl, data);
  H5Pclose(dxpl);
  H5Sclose(memspace);
  H5Dclose(dset);
  H5Sclose(filespace);
  if (status < 0) throw InputError(fmt::format("HDF5 write of '{}' failed", name));
}

std::string attribute_type(int components) { return components == 1 ? "Scalar" : components == 3 ? "Vector" : "Matrix"; }

}  // namespace

XdmfWriter::XdmfWriter(MPI_Comm comm, std::string folder, std::string name)
    : comm_(comm), folder_(std::move(folder)), name_(std::move(name)) {}

std::string XdmfWriter::xdmf_path() const { return folder_ + "/" + name_ + ".xdmf"; }

void XdmfWriter::write_mesh(const XdmfMesh& mesh) {
  shape_.topology = mesh.topology;
  shape_.nodes_per_cell = mesh.nodes_per_cell;
  local_points_ = static_cast<long long>(mesh.points.size() / 3);
  local_cells_ = static_cast<long long>(mesh.cells.size() / mesh.nodes_per_cell);
  point_offset_ = exscan(comm_, local_points_);
  cell_offset_ = exscan(comm_, local_cells_);
  n_points_ = allsum(comm_, local_points_);
  n_cells_ = allsum(comm_, local_cells_);
  const std::string path = folder_ + "/" + name_ + "-mesh.h5";
  hid_t file = create_parallel_file(comm_, path);
  write_rows(file, "/points", H5T_NATIVE_DOUBLE, mesh.points.data(), n_points_, point_offset_,
             local_points_, 3);
  write_rows(file, "/cells", H5T_NATIVE_LLONG, mesh.cells.data(), n_cells_, cell_offset_,
             local_cells_, mesh.nodes_per_cell);
  H5Fclose(file);
}

void XdmfWriter::write_step(double t, long index, const std::vector<XdmfField>& fields) {
  const std::string file_name = fmt::format("{}-{:06d}.h5", name_, index);
  hid_t file = create_parallel_file(comm_, folder_ + "/" + file_name);
  Step step{t, file_name, {}};
  for (const auto& f : fields) {
    const long long rows = f.on_cells ? n_cells_ : n_points_;
    const long long offset = f.on_cells ? cell_offset_ : point_offset_;
    const long long local = f.on_cells ? local_cells_ : local_points_;
    require_internal(static_cast<long long>(f.data.size()) == local * f.components,
                     "XDMF field " + f.name + " has the wrong local size");
    write_rows(file, "/" + f.name, H5T_NATIVE_DOUBLE, f.data.data(), rows, offset, local, f.components);
    step.fields.push_back({f.name, {f.components, f.on_cells}});
  }
  H5Fclose(file);
  while (!steps_.empty() && steps_.back().t >= t) steps_.pop_back();
  steps_.push_back(std::move(step));
  write_index();
}

void XdmfWriter::truncate_after(double t) {
  while (!steps_.empty() && steps_.back().t > t) steps_.pop_back();
}

void XdmfWriter::write_index() const {
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  if (rank != 0) return;
  std::string x = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
                  "<Grid Name=\"TimeSeries\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  const std::string mesh = name_ + "-mesh.h5";
  for (const auto& s : steps_) {
    x += fmt::format("<Grid Name=\"mesh\" GridType=\"Uniform\">\n<Time Value=\"{:.12g}\"/>\n", s.t);
    x += fmt::format("<Topology TopologyType=\"{}\" NumberOfElements=\"{}\">\n"
                     "<DataItem Dimensions=\"{} {}\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">{}:/cells</DataItem>\n"
                     "</Topology>\n",
                     shape_.topology, n_cells_, n_cells_, shape_.nodes_per_cell, mesh);
    x += fmt::format("<Geometry GeometryType=\"XYZ\">\n"
                     "<DataItem Dimensions=\"{} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}:/points</DataItem>\n"
                     "</Geometry>\n", n_points_, mesh);
    for (const auto& [fname, shape] : s.fields) {
      const auto [comps, on_cells] = shape;
      const long long rows = on_cells ? n_cells_ : n_points_;
      x += fmt::format("<Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n"
                       "<DataItem Dimensions=\"{} {}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}:/{}</DataItem>\n"
                       "</Attribute>\n",
                       fname, attribute_type(comps), on_cells ? "Cell" : "Node", rows, comps, s.file, fname);
    }
    x += "</Grid>\n";
  }
  x += "</Grid>\n</Domain>\n</Xdmf>\n";
  write_text_file(xdmf_path(), x);
}

// ---- serial reading ------------------------------------------------------------------

namespace {
herr_t collect(hid_t, const char* name, const H5O_info_t* info, void* out) {
  if (info->type == H5O_TYPE_DATASET)
    static_cast<std::vector<std::string>*>(out)->push_back(std::string("/") + name);
  return 0;
}

hid_t open_for_reading(const std::string& file) {
  require_readable_file(file, "HDF5 file");
  H5E_auto2_t old_func;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
  if (f < 0) throw InputError(fmt::format("'{}' is not a readable HDF5 file", file));
  return f;
}
}  // namespace

std::vector<std::string> h5_dataset_names(const std::string& file) {
  hid_t f = open_for_reading(file);
  std::vector<std::string> names;
  H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &names, H5O_INFO_BASIC);
  H5Fclose(f);
  return names;
}

std::vector<double> h5_read_doubles(const std::string& file, const std::string& dataset,
                                    std::vector<unsigned long long>* dims) {
  hid_t f = open_for_reading(file);
  H5E_auto2_t old_func;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
  if (d < 0) {
    H5Fclose(f);
    throw InputError(fmt::format("'{}' has no dataset '{}'", file, dataset));
  }
  hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> shape(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space, shape.data(), nullptr);
  size_t n = 1;
  for (auto s : shape) n *= s;
  std::vector<double> out(n);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  if (dims) dims->assign(shape.begin(), shape.end());
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return out;
}

}  // namespace pulmo
