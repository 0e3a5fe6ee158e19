#include "solver/fsi/io/run_output.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>

#include <fmt/format.h>
#include <vtkDataArray.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/schemas.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::io {

RunOutput::RunOutput(MPI_Comm comm, std::string folder, const mesh::LocalMesh& mesh)
    : comm_(comm), folder_(std::move(folder)), mesh_(mesh) {
  MPI_Comm_rank(comm, &rank_);
  if (rank_ == 0) ensure_directory(folder_);
  MPI_Barrier(comm);
  xdmf_ = std::make_unique<XdmfWriter>(comm, folder_, "fields");
  XdmfMesh m;
  for (LocalIndex l = 0; l < mesh.n_owned; ++l)
    for (int d = 0; d < 3; ++d) m.points.push_back(mesh.points[l][d]);
  for (const auto& c : mesh.cells)
    for (auto n : c) m.cells.push_back(mesh.global_id[n]);
  xdmf_->write_mesh(m);
}

void RunOutput::write_fields(long index, double t, Vec solution, const std::vector<double>& phi,
                             const std::vector<double>& delta) {
  const PetscScalar* x = nullptr;
  PULMO_PETSC(VecGetArrayRead(solution, &x));
  XdmfField u{"velocity", 3, false, {}}, p{"pressure", 1, false, {}};
  for (LocalIndex l = 0; l < mesh_.n_owned; ++l) {
    for (int c = 0; c < 3; ++c) u.data.push_back(x[4 * l + c]);
    p.data.push_back(x[4 * l + 3]);
  }
  PULMO_PETSC(VecRestoreArrayRead(solution, &x));
  std::vector<XdmfField> fields{u, p};
  if (!phi.empty()) {
    fields.push_back({"phi", 1, false, std::vector<double>(phi.begin(), phi.begin() + mesh_.n_owned)});
    fields.push_back({"delta", 1, false, std::vector<double>(delta.begin(), delta.begin() + mesh_.n_owned)});
  }
  xdmf_->write_step(t, index, fields);
}

void RunOutput::write_valves(long index, const std::vector<std::string>& valve_files, double c, bool present) const {
  if (rank_ != 0) return;
  for (size_t k = 0; k < valve_files.size(); ++k) {
    auto surface = read_surface(valve_files[k]);
    auto g = surface->GetPointData()->GetArray(schema::open_displacement);
    if (g) {
      auto pts = surface->GetPoints();
      for (vtkIdType i = 0; i < pts->GetNumberOfPoints(); ++i) {
        double p[3], d[3];
        pts->GetPoint(i, p);
        g->GetTuple(i, d);
        pts->SetPoint(i, p[0] + c * d[0], p[1] + c * d[1], p[2] + c * d[2]);
      }
    }
    auto flag = vtkSmartPointer<vtkIntArray>::New();
    flag->SetName("ValvePresent");
    flag->InsertNextValue(present ? 1 : 0);
    surface->GetFieldData()->AddArray(flag);
    set_length_unit(surface, "m");
    const std::string name = valve_files.size() == 1 ? fmt::format("valve-{:06d}.vtp", index)
                                                     : fmt::format("valve{}-{:06d}.vtp", k, index);
    write_surface(surface, folder_ + "/" + name);
  }
}

Table RunOutput::continue_monitor(const std::string& previous_folder, double t_restart) {
  const std::string file = previous_folder + "/monitor.csv";
  if (!std::filesystem::exists(file)) return {};
  const Table all = read_csv(file, true);
  Table kept(all.columns());
  const auto& t = all.column("t");
  for (size_t r = 0; r < t.size(); ++r) {
    if (t[r] > t_restart + 1e-12 * std::max(1.0, std::abs(t_restart))) continue;
    std::vector<double> row;
    for (const auto& c : all.columns()) row.push_back(all.column(c)[r]);
    kept.add_row(row);
  }
  kept_monitor_ = kept;
  return kept;
}

void RunOutput::monitor_row(const std::vector<std::string>& columns, const std::vector<double>& values) {
  if (rank_ != 0) return;
  if (!monitor_) {
    monitor_ = std::make_unique<std::ofstream>(folder_ + "/monitor.csv", std::ios::trunc);
    if (!*monitor_) throw InputError(fmt::format("cannot write '{}/monitor.csv'", folder_));
    for (size_t i = 0; i < columns.size(); ++i) *monitor_ << (i ? "," : "") << columns[i];
    *monitor_ << "\n" << std::setprecision(17);
    // The earlier run's rows, column by column (NaN for a column it did not have).
    for (size_t r = 0; r < kept_monitor_.rows(); ++r) {
      for (size_t i = 0; i < columns.size(); ++i)
        *monitor_ << (i ? "," : "")
                  << (kept_monitor_.has(columns[i]) ? kept_monitor_.column(columns[i])[r] : std::nan(""));
      *monitor_ << "\n";
    }
  }
  *monitor_ << std::setprecision(17);
  for (size_t i = 0; i < values.size(); ++i) *monitor_ << (i ? "," : "") << values[i];
  *monitor_ << "\n";
  monitor_->flush();
}

void RunOutput::write_summary(const nlohmann::json& summary) const {
  if (rank_ == 0) write_text_file(folder_ + "/summary.json", summary.dump(2) + "\n");
}

}  // namespace pulmo::fsi::io
