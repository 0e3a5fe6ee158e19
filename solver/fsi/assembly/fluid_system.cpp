#include "solver/fsi/assembly/fluid_system.hpp"

#include <algorithm>
#include <memory>

#include "solver/fsi/petsc_check.hpp"

namespace pulmo::fsi::assembly {

FluidSystem::FluidSystem(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs,
                         bool direct_insertion, std::vector<std::vector<int>> coupled_columns,
                         bool cache_geometry)
    : mesh_(mesh),
      dofs_(dofs),
      bcs_(bcs),
      coupled_columns_(std::move(coupled_columns)),
      column_resistances_(coupled_columns_.size(), 0.0),
      direct_insertion_(direct_insertion),
      cache_geometry_(cache_geometry) {
  const PetscInt n_local = to_petsc<PetscInt>(dofs_per_node * static_cast<GlobalIndex>(mesh.n_owned));
  PULMO_PETSC(MatCreate(dofs.comm(), &matrix_));
  PULMO_PETSC(MatSetSizes(matrix_, n_local, n_local, PETSC_DETERMINE, PETSC_DETERMINE));
  PULMO_PETSC(MatSetType(matrix_, MATAIJ));
  PULMO_PETSC(MatSetBlockSize(matrix_, dofs_per_node));
  std::vector<PetscInt> d(mesh.diagonal_blocks.begin(), mesh.diagonal_blocks.end());
  std::vector<PetscInt> o(mesh.off_diagonal_blocks.begin(), mesh.off_diagonal_blocks.end());
  PULMO_PETSC(MatXAIJSetPreallocation(matrix_, dofs_per_node, d.data(), o.data(), nullptr, nullptr));
  PULMO_PETSC(MatSetLocalToGlobalMapping(matrix_, dofs.block_mapping(), dofs.block_mapping()));
  PULMO_PETSC(MatSetOption(matrix_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  PULMO_PETSC(MatSetOption(matrix_, MAT_KEEP_NONZERO_PATTERN, PETSC_TRUE));
  rhs_ = dofs.create_ghosted_vector();
  has_low_rank_ = !bcs.modelled_outlets().empty() || !coupled_columns_.empty();
  const auto& dn = bcs.dirichlet_nodes();
  for (LocalIndex l = 0; l < mesh.n_owned; ++l)
    if (dn.count(mesh.input_id[l])) {
      dirichlet_nodes_.push_back(l);
      for (int c = 0; c < 3; ++c) dirichlet_rows_.push_back(to_petsc<PetscInt>(dofs.global_dof(l, c)));
    }
}

FluidSystem::~FluidSystem() {
  MatDestroy(&coupled_);
  MatDestroy(&outlet_fluxes_);
  VecDestroy(&outlet_resistances_);
  MatDestroy(&matrix_);
  VecDestroy(&rhs_);
}

namespace {
// Zeroes the ghosted vector v (owned and ghost entries), lets add(b) add element
// contributions into its local form b (local node-major indices, ghosts included), then sums
// the ghosts' contributions into their owners (reverse scatter).
template <class Add>
void add_into_ghosted(Vec v, Add add) {
  Vec local;
  PULMO_PETSC(VecGhostGetLocalForm(v, &local));
  PULMO_PETSC(VecSet(local, 0.0));
  PetscScalar* b = nullptr;
  PULMO_PETSC(VecGetArray(local, &b));
  add(b);
  PULMO_PETSC(VecRestoreArray(local, &b));
  PULMO_PETSC(VecGhostRestoreLocalForm(v, &local));
  PULMO_PETSC(VecGhostUpdateBegin(v, ADD_VALUES, SCATTER_REVERSE));
  PULMO_PETSC(VecGhostUpdateEnd(v, ADD_VALUES, SCATTER_REVERSE));
}
}  // namespace

void FluidSystem::assemble(double t, Vec previous, const kernels::FluidCoefficients& k,
                           const riis::ValveBand* band, Vec guess, Vec history) {
  PULMO_PETSC(MatZeroEntries(matrix_));
  add_into_ghosted(rhs_, [&](PetscScalar* b) {
    dofs::GhostedArray prev(previous, true);
    std::unique_ptr<dofs::GhostedArray> hist;
    if (history) hist = std::make_unique<dofs::GhostedArray>(history, true);
    add_cells(prev, hist.get(), k, band, b);
    // Neumann faces: traction -p n and backflow stabilisation.
    kernels::FaceSystem fs;
    std::array<Vec3, 4> fx, fu;
    PetscInt fidx[4];
    for (const auto& f : mesh_.faces) {
      if (!bcs_.is_neumann(f.tag)) continue;
      for (int a = 0; a < 4; ++a) {
        fx[a] = mesh_.points[f.nodes[a]];
        fu[a] = prev.velocity(f.nodes[a]);
        fidx[a] = f.nodes[a];
      }
      const auto extra = outlet_pressure_.find(f.tag);
      const double p = bcs_.pressure(f.tag, t) + (extra == outlet_pressure_.end() ? 0.0 : extra->second);
      kernels::assemble_neumann_face(fx, fu, p, bcs_.face_treatment(f.tag), k.density, fs);
      PULMO_PETSC(MatSetValuesBlockedLocal(matrix_, 4, fidx, 4, fidx, fs.matrix.data(), ADD_VALUES));
      for (int a = 0; a < 4; ++a)
        for (int i = 0; i < 4; ++i) b[4 * f.nodes[a] + i] += fs.rhs[4 * a + i];
    }
  });
  PULMO_PETSC(MatAssemblyBegin(matrix_, MAT_FINAL_ASSEMBLY));
  PULMO_PETSC(MatAssemblyEnd(matrix_, MAT_FINAL_ASSEMBLY));
  if (direct_insertion_ && block_offset_.empty()) build_insertion_map();
  // Dirichlet rows: identity, value in the rhs and in the initial guess.
  std::vector<PetscScalar> values;
  values.reserve(dirichlet_rows_.size());
  for (auto l : dirichlet_nodes_) {
    const Vec3 v = bcs_.dirichlet_velocity(mesh_.input_id[l], mesh_.points[l], t);
    for (int c = 0; c < 3; ++c) values.push_back(v[c]);
  }
  const PetscInt nd = static_cast<PetscInt>(dirichlet_rows_.size());
  PULMO_PETSC(MatZeroRows(matrix_, nd, dirichlet_rows_.data(), 1.0, nullptr, nullptr));
  PULMO_PETSC(VecSetValues(rhs_, nd, dirichlet_rows_.data(), values.data(), INSERT_VALUES));
  PULMO_PETSC(VecAssemblyBegin(rhs_));
  PULMO_PETSC(VecAssemblyEnd(rhs_));
  PULMO_PETSC(VecSetValues(guess, nd, dirichlet_rows_.data(), values.data(), INSERT_VALUES));
  PULMO_PETSC(VecAssemblyBegin(guess));
  PULMO_PETSC(VecAssemblyEnd(guess));
  if (has_low_rank_ && (coupled_dt_ != k.dt || columns_changed_)) build_outlet_coupling(k.dt);
}

void FluidSystem::set_column_resistances(const std::vector<double>& c) {
  require_internal(c.size() == coupled_columns_.size(), "FluidSystem: one resistance per coupled column");
  columns_changed_ = columns_changed_ || c != column_resistances_;
  column_resistances_ = c;
}

std::vector<std::vector<int>> FluidSystem::low_rank_columns() const {
  std::vector<std::vector<int>> columns;
  for (int tag : bcs_.modelled_outlets()) columns.push_back({tag});
  columns.insert(columns.end(), coupled_columns_.begin(), coupled_columns_.end());
  return columns;
}

void FluidSystem::build_outlet_coupling(double dt) {
  const auto columns = low_rank_columns();
  const auto modelled = bcs_.modelled_outlets();
  const PetscInt m = static_cast<PetscInt>(columns.size());
  if (!outlet_fluxes_) {
    PetscInt n_local = 0;
    PULMO_PETSC(MatGetLocalSize(matrix_, &n_local, nullptr));
    PULMO_PETSC(MatCreateDense(dofs_.comm(), n_local, PETSC_DECIDE, PETSC_DETERMINE, m, nullptr, &outlet_fluxes_));
    Vec b = dofs_.create_ghosted_vector();
    for (PetscInt j = 0; j < m; ++j) {
      add_into_ghosted(b, [&](PetscScalar* v) {
        std::array<Vec3, 4> fx;
        const auto& tags = columns[static_cast<size_t>(j)];
        for (const auto& f : mesh_.faces) {
          if (std::find(tags.begin(), tags.end(), f.tag) == tags.end()) continue;
          for (int a = 0; a < 4; ++a) fx[a] = mesh_.points[f.nodes[a]];
          for (const auto& qp : kernels::quad_gauss_2x2()) {
            const auto g = kernels::quad_geometry(fx, qp.xi[0], qp.xi[1]);
            const double da = g.area_jac * qp.weight;
            for (int a = 0; a < 4; ++a)
              for (int i = 0; i < 3; ++i) v[4 * f.nodes[a] + i] += da * g.n[a] * g.normal[i];
          }
        }
      });
      zero_dirichlet_rows(b);
      Vec column;
      PULMO_PETSC(MatDenseGetColumnVecWrite(outlet_fluxes_, j, &column));
      PULMO_PETSC(VecCopy(b, column));
      PULMO_PETSC(MatDenseRestoreColumnVecWrite(outlet_fluxes_, j, &column));
    }
    VecDestroy(&b);
    PULMO_PETSC(MatAssemblyBegin(outlet_fluxes_, MAT_FINAL_ASSEMBLY));
    PULMO_PETSC(MatAssemblyEnd(outlet_fluxes_, MAT_FINAL_ASSEMBLY));
    // Sequential and the same on every rank (MatCreateLRC's convention for a parallel A).
    PULMO_PETSC(VecCreateSeq(PETSC_COMM_SELF, m, &outlet_resistances_));
  }
  for (PetscInt j = 0; j < m; ++j) {
    const size_t k = static_cast<size_t>(j);
    const double c = k < modelled.size() ? bcs_.boundary(modelled[k]).outlet.implicit_resistance(dt)
                                         : column_resistances_[k - modelled.size()];
    PULMO_PETSC(VecSetValue(outlet_resistances_, j, c, INSERT_VALUES));
  }
  PULMO_PETSC(VecAssemblyBegin(outlet_resistances_));
  PULMO_PETSC(VecAssemblyEnd(outlet_resistances_));
  MatDestroy(&coupled_);
  PULMO_PETSC(MatCreateLRC(matrix_, outlet_fluxes_, outlet_resistances_, nullptr, &coupled_));
  coupled_dt_ = dt;
  columns_changed_ = false;
}

void FluidSystem::assemble_valve_velocity_rhs(Vec previous, const kernels::FluidCoefficients& k,
                                              const riis::ValveBand& band, Vec b1) const {
  add_into_ghosted(b1, [&](PetscScalar* b) {
    dofs::GhostedArray prev(previous, true);
    std::array<Vec3, 8> x, u;
    for (size_t c = 0; c < mesh_.cells.size(); ++c) {
      if (!band.cell(static_cast<LocalIndex>(c))) continue;
      const auto& cell = mesh_.cells[c];
      for (int a = 0; a < 8; ++a) {
        x[a] = mesh_.points[cell[a]];
        u[a] = prev.velocity(cell[a]);
      }
      const auto rhs = kernels::valve_velocity_rhs(x, u, k, band.unit_velocity(static_cast<LocalIndex>(c)));
      for (int a = 0; a < 8; ++a)
        for (int i = 0; i < 4; ++i) b[4 * cell[a] + i] += rhs[4 * a + i];
    }
  });
  zero_dirichlet_rows(b1);
}

void FluidSystem::zero_dirichlet_rows(Vec v) const {
  const std::vector<PetscScalar> zeros(dirichlet_rows_.size(), 0.0);
  PULMO_PETSC(VecSetValues(v, static_cast<PetscInt>(zeros.size()), dirichlet_rows_.data(), zeros.data(), INSERT_VALUES));
  PULMO_PETSC(VecAssemblyBegin(v));
  PULMO_PETSC(VecAssemblyEnd(v));
}

namespace {
// The diagonal and off-diagonal SeqAIJ parts of the matrix (one part on one rank).
struct MatrixParts {
  Mat diagonal = nullptr, off_diagonal = nullptr;
  const PetscInt* off_columns = nullptr;  // global column of each off-diagonal column
};
MatrixParts matrix_parts(Mat m) {
  MatrixParts p;
  PetscBool mpi = PETSC_FALSE;
  PULMO_PETSC(PetscObjectBaseTypeCompare(reinterpret_cast<PetscObject>(m), MATMPIAIJ, &mpi));
  if (mpi)
    PULMO_PETSC(MatMPIAIJGetSeqAIJ(m, &p.diagonal, &p.off_diagonal, &p.off_columns));
  else
    p.diagonal = m;
  return p;
}

// Row starts and column indices of a SeqAIJ part (copies: PETSc's arrays stay PETSc's).
void csr_structure(Mat part, std::vector<PetscInt>& rows, std::vector<PetscInt>& columns) {
  PetscInt n = 0;
  const PetscInt *ia = nullptr, *ja = nullptr;
  PetscBool done = PETSC_FALSE;
  PULMO_PETSC(MatGetRowIJ(part, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done));
  require_internal(done == PETSC_TRUE, "pulmo-fsi: MatGetRowIJ gave no CSR structure");
  rows.assign(ia, ia + n + 1);
  columns.assign(ja, ja + ia[n]);
  PULMO_PETSC(MatRestoreRowIJ(part, 0, PETSC_FALSE, PETSC_FALSE, &n, &ia, &ja, &done));
}

// Offset of `column` in row `row` (sorted columns), or -1.
std::int32_t column_offset(const std::vector<PetscInt>& rows, const std::vector<PetscInt>& columns, PetscInt row,
                           PetscInt column) {
  const auto first = columns.begin() + rows[row], last = columns.begin() + rows[row + 1];
  const auto it = std::lower_bound(first, last, column);
  return it != last && *it == column ? static_cast<std::int32_t>(it - first) : -1;
}
}  // namespace

void FluidSystem::build_insertion_map() {
  const MatrixParts parts = matrix_parts(matrix_);
  std::vector<PetscInt> diagonal_columns, off_columns;
  csr_structure(parts.diagonal, diagonal_rows_, diagonal_columns);
  if (parts.off_diagonal) csr_structure(parts.off_diagonal, off_diagonal_rows_, off_columns);
  // Off-diagonal columns are local indices into off_columns (sorted global numbers).
  std::vector<PetscInt> off_global(off_columns.size());
  for (size_t i = 0; i < off_columns.size(); ++i) off_global[i] = parts.off_columns[off_columns[i]];
  PetscInt first_row = 0, end_row = 0;
  PULMO_PETSC(MatGetOwnershipRange(matrix_, &first_row, &end_row));
  block_offset_.assign(64 * mesh_.cells.size(), -1);
  for (size_t c = 0; c < mesh_.cells.size(); ++c) {
    const auto& cell = mesh_.cells[c];
    for (int a = 0; a < 8; ++a) {
      if (cell[a] >= mesh_.n_owned) continue;  // a ghost row: PETSc's stash
      const PetscInt row = dofs_per_node * cell[a];
      require_internal(dofs_.global_dof(cell[a], 0) == first_row + row, "pulmo-fsi: owned rows are not contiguous");
      for (int b = 0; b < 8; ++b) {
        const auto column = static_cast<PetscInt>(dofs_.global_dof(cell[b], 0));
        std::int32_t& slot = block_offset_[64 * c + 8 * a + b];
        if (column >= first_row && column < end_row) {
          slot = column_offset(diagonal_rows_, diagonal_columns, row, column - first_row);
        } else {
          const std::int32_t o = column_offset(off_diagonal_rows_, off_global, row, column);
          slot = o < 0 ? -1 : -2 - o;
        }
        require_internal(slot != -1, "pulmo-fsi: a cell's node block is missing from the matrix pattern");
      }
    }
  }
}

void FluidSystem::add_cells(const dofs::GhostedArray& prev, const dofs::GhostedArray* history,
                            const kernels::FluidCoefficients& k, const riis::ValveBand* band, PetscScalar* b) {
  const bool direct = !block_offset_.empty();
  MatrixParts parts;
  PetscScalar *diagonal = nullptr, *off_diagonal = nullptr;
  if (direct) {
    parts = matrix_parts(matrix_);
    PULMO_PETSC(MatSeqAIJGetArray(parts.diagonal, &diagonal));
    if (parts.off_diagonal) PULMO_PETSC(MatSeqAIJGetArray(parts.off_diagonal, &off_diagonal));
  }
  if (cache_geometry_ && geometry_.empty()) {
    geometry_.reserve(mesh_.cells.size());
    std::array<Vec3, 8> x;
    for (const auto& cell : mesh_.cells) {
      for (int a = 0; a < 8; ++a) x[a] = mesh_.points[cell[a]];
      geometry_.push_back(kernels::cell_geometry(x));
    }
  }
  kernels::ElementSystem es;
  std::array<Vec3, 8> x, u, h;
  PetscInt idx[8];
  constexpr int nd = kernels::element_dofs;
  for (size_t c = 0; c < mesh_.cells.size(); ++c) {
    const auto& cell = mesh_.cells[c];
    for (int a = 0; a < 8; ++a) {
      u[a] = prev.velocity(cell[a]);
      if (history) h[a] = history->velocity(cell[a]);
      idx[a] = cell[a];
    }
    const kernels::ResistiveData* valve = band ? band->cell(static_cast<LocalIndex>(c)) : nullptr;
    if (cache_geometry_) {
      kernels::assemble_vms_element(geometry_[c], u, k, valve, es, history ? &h : nullptr);
    } else {
      for (int a = 0; a < 8; ++a) x[a] = mesh_.points[cell[a]];
      kernels::assemble_vms_element(x, u, k, valve, es, history ? &h : nullptr);
    }
    for (int a = 0; a < 8; ++a)
      for (int i = 0; i < 4; ++i) b[4 * cell[a] + i] += es.rhs[4 * a + i];
    if (!direct) {
      PULMO_PETSC(MatSetValuesBlockedLocal(matrix_, 8, idx, 8, idx, es.matrix.data(), ADD_VALUES));
      continue;
    }
    const std::int32_t* offset = &block_offset_[64 * c];
    for (int a = 0; a < 8; ++a) {
      if (offset[8 * a] == -1) {  // ghost row: its 4 rows x 32 columns are contiguous in es
        PULMO_PETSC(MatSetValuesBlockedLocal(matrix_, 1, &idx[a], 8, idx, &es.matrix[4 * a * nd], ADD_VALUES));
        continue;
      }
      for (int i = 0; i < 4; ++i) {
        const PetscInt row = 4 * cell[a] + i;
        const double* e = &es.matrix[(4 * a + i) * nd];
        PetscScalar* drow = diagonal + diagonal_rows_[row];
        PetscScalar* orow = off_diagonal ? off_diagonal + off_diagonal_rows_[row] : nullptr;
        for (int bn = 0; bn < 8; ++bn) {
          const std::int32_t o = offset[8 * a + bn];
          PetscScalar* dst = o >= 0 ? drow + o : orow + (-2 - o);
          for (int j = 0; j < 4; ++j) dst[j] += e[4 * bn + j];
        }
      }
    }
  }
  if (direct) {
    PULMO_PETSC(MatSeqAIJRestoreArray(parts.diagonal, &diagonal));
    if (parts.off_diagonal) PULMO_PETSC(MatSeqAIJRestoreArray(parts.off_diagonal, &off_diagonal));
  }
}

std::map<int, FluidSystem::BoundaryMeasures> FluidSystem::measure_boundaries(Vec x) const {
  std::map<int, BoundaryMeasures> m;
  for (const auto& b : bcs_.boundaries()) m[b.tag] = {};
  {
    dofs::GhostedArray u(x, true);
    for (const auto& f : mesh_.faces) {
      std::array<Vec3, 4> fx;
      for (int a = 0; a < 4; ++a) fx[a] = mesh_.points[f.nodes[a]];
      auto& bm = m[f.tag];
      for (const auto& qp : kernels::quad_gauss_2x2()) {
        const auto g = kernels::quad_geometry(fx, qp.xi[0], qp.xi[1]);
        const double da = g.area_jac * qp.weight;
        Vec3 uq = Vec3::Zero();
        double pq = 0;
        for (int a = 0; a < 4; ++a) {
          uq += g.n[a] * u.velocity(f.nodes[a]);
          pq += g.n[a] * u.pressure(f.nodes[a]);
        }
        bm.flow_rate += da * uq.dot(g.normal);
        bm.mean_pressure += da * pq;
        bm.area += da;
        if (uq.dot(g.normal) < 0) bm.inflow_area += da;
      }
    }
  }
  std::vector<double> local, global;
  for (const auto& [tag, bm] : m) local.insert(local.end(), {bm.flow_rate, bm.mean_pressure, bm.area, bm.inflow_area});
  global.resize(local.size());
  MPI_Allreduce(local.data(), global.data(), static_cast<int>(local.size()), MPI_DOUBLE, MPI_SUM, dofs_.comm());
  size_t i = 0;
  for (auto& [tag, bm] : m) {
    bm.flow_rate = global[i];
    bm.mean_pressure = global[i + 1] / std::max(global[i + 2], 1e-300);
    bm.area = global[i + 2];
    bm.inflow_area = global[i + 3];
    i += 4;
  }
  return m;
}

}  // namespace pulmo::fsi::assembly
