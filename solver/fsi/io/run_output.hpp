// The run folder (pipeline/README.md, run folder): fields.xdmf + HDF5 every K steps
// (velocity, pressure, optional phi and delta), valve-NNNNNN.vtp at the same steps,
// monitor.csv one row per step (appended and flushed, so a running or failed run shows
// its history), summary.json at the end. Collective where it says so.
#pragma once
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <petscvec.h>

#include "pipeline/table.hpp"
#include "pipeline/xdmf.hpp"
#include "solver/fsi/mesh/partition.hpp"

namespace pulmo::fsi::io {

class RunOutput {
 public:
  RunOutput(MPI_Comm comm, std::string folder, const mesh::LocalMesh& mesh);
  const std::string& folder() const { return folder_; }
  // Collective. phi and delta may be empty (not written).
  void write_fields(long index, double t, Vec solution, const std::vector<double>& phi,
                    const std::vector<double>& delta);
  // Rank 0: the valve surfaces (input .vtp files) at opening c.
  void write_valves(long index, const std::vector<std::string>& valve_files, double c, bool present) const;
  // Rank 0: monitor.csv, header on first call, then the rows kept by continue_monitor.
  void monitor_row(const std::vector<std::string>& columns, const std::vector<double>& values);
  // A restart: the earlier run's monitor.csv rows up to t_restart (its steps before the
  // checkpoint) start this run's monitor.csv, so that it, and the valve events found in it,
  // cover the whole run. Returns them (empty when the earlier run has none). Every rank.
  Table continue_monitor(const std::string& previous_folder, double t_restart);
  void write_summary(const nlohmann::json& summary) const;  // rank 0, atomic

 private:
  MPI_Comm comm_;
  std::string folder_;
  const mesh::LocalMesh& mesh_;
  std::unique_ptr<XdmfWriter> xdmf_;
  std::unique_ptr<std::ofstream> monitor_;
  Table kept_monitor_;
  int rank_ = 0;
};

}  // namespace pulmo::fsi::io
