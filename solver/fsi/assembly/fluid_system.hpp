// The linear system of one time step, assembled from the element kernels into PETSc
// objects: an MPIAIJ matrix of block size 4 (4 x 4 node blocks inserted with
// MatSetValuesBlockedLocal), its sparsity preallocated once from the mesh and kept for
// every step (MAT_KEEP_NONZERO_PATTERN, new nonzeros are an error), and a ghosted
// right-hand side. Then the boundary conditions: traction and backflow on pressure
// faces, Dirichlet rows (wall, inlets) replaced by identity rows. Collective.
// The cells' geometry at the Gauss points is computed once and kept ('linear solver/cached
// cell geometry', 2.2 kB a cell). Direct insertion: the pattern never changes, so after the first assembly each
// cell's 8 x 8 node blocks get their positions in PETSc's CSR value arrays once, and from
// then on the element matrices of owned rows are added there directly (rows of ghost nodes
// still go through MatSetValuesBlockedLocal and PETSc's stash). Same values, same order.
// Resistance and RCR outlets (bc::OutletModel): their implicit part R Q couples every row
// of an outlet face, R b b^T with b_i = int N_i n dA, which lies outside the mesh's pattern;
// it stays out of it, as a low-rank term A + U diag(R) U^T (PETSc MATLRC, U's columns the
// outlets' b): GMRES applies operator(), the preconditioner is built from matrix().
#pragma once
#include <petscmat.h>

#include <cstdint>
#include <map>
#include <vector>

#include "solver/fsi/bc/boundary_conditions.hpp"
#include "solver/fsi/dofs/dof_map.hpp"
#include "solver/fsi/kernels/vms_element.hpp"
#include "solver/fsi/riis/valve_band.hpp"

namespace pulmo::fsi::assembly {

class FluidSystem {
 public:
  // `coupled_columns`: more columns of the low-rank term, each the summed flux vector of
  // its boundaries, with resistances set per step (set_column_resistances; the two-way
  // circulation coupling's inlet and pressure outlets).
  FluidSystem(const mesh::LocalMesh& mesh, const dofs::DofMap& dofs, const bc::BoundaryConditions& bcs,
              bool direct_insertion = true, std::vector<std::vector<int>> coupled_columns = {},
              bool cache_geometry = true);
  ~FluidSystem();
  FluidSystem(const FluidSystem&) = delete;
  FluidSystem& operator=(const FluidSystem&) = delete;

  // Assembles the step to time t from the convecting velocity `previous` (a ghosted
  // vector; BDF1: u^{n-1}) and the BDF history velocity `history` (null: `previous`, see
  // kernels::FluidCoefficients::mass_factor) and sets `guess`'s Dirichlet entries to their
  // values at t.
  void assemble(double t, Vec previous, const kernels::FluidCoefficients& k, const riis::ValveBand* band,
                Vec guess, Vec history = nullptr);
  // The leaflet-velocity part b1 of the rhs (A x = b0 + c' b1; implicit valve coupling)
  // into `b1` (a ghosted vector of this system's layout): the band cells' terms
  // for u_Gamma = eta g, zero on the Dirichlet rows. Same `previous`, k and band as the
  // assemble() of the step. Collective.
  void assemble_valve_velocity_rhs(Vec previous, const kernels::FluidCoefficients& k, const riis::ValveBand& band,
                                   Vec b1) const;
  // Sets the Dirichlet rows of v (this system's layout) to 0. Collective.
  void zero_dirichlet_rows(Vec v) const;
  Mat matrix() const { return matrix_; }
  // The system's operator: matrix() plus the outlets' low-rank term when there are any.
  Mat op() const { return coupled_ ? coupled_ : matrix_; }
  // The pressures added to the modelled outlets' sources in the traction of the next
  // assemble() (the RCR capacitors' explicit part), by tag.
  void set_outlet_pressures(const std::map<int, double>& extra) { outlet_pressure_ = extra; }
  // The coupled columns' resistances [Pa s/m^3] for the next assemble(), in their order.
  void set_column_resistances(const std::vector<double>& c);
  Vec rhs() const { return rhs_; }

  // Per boundary tag: flow rate int u.n [m^3/s] (positive out of the domain), mean
  // pressure [Pa], area and the part of it where the flow enters (u.n < 0) [m^2] of the
  // solution `x` (ghosted). Collective.
  struct BoundaryMeasures {
    double flow_rate = 0, mean_pressure = 0, area = 0, inflow_area = 0;
  };
  std::map<int, BoundaryMeasures> measure_boundaries(Vec x) const;

 private:
  const mesh::LocalMesh& mesh_;
  const dofs::DofMap& dofs_;
  const bc::BoundaryConditions& bcs_;
  void add_cells(const dofs::GhostedArray& prev, const dofs::GhostedArray* history, const kernels::FluidCoefficients& k,
                 const riis::ValveBand* band, PetscScalar* b);
  void build_insertion_map();
  // U (the modelled outlets' b vectors, then the coupled columns' summed ones, Dirichlet
  // rows zero) and the MATLRC operator for the time step dt; rebuilt only when dt or a
  // coupled column's resistance changes.
  void build_outlet_coupling(double dt);
  std::vector<std::vector<int>> low_rank_columns() const;
  Mat outlet_fluxes_ = nullptr, coupled_ = nullptr;
  Vec outlet_resistances_ = nullptr;
  double coupled_dt_ = 0;
  bool has_low_rank_ = false;  // modelled outlets or coupled columns, found once: assemble() runs every step
  std::vector<std::vector<int>> coupled_columns_;
  std::vector<double> column_resistances_;
  bool columns_changed_ = false;
  std::map<int, double> outlet_pressure_;
  bool direct_insertion_ = true;
  // Per cell, the kernel's geometry at its Gauss points, computed at the first assembly
  // and kept (the mesh does not move): a fifth of the kernel's time (fsi-kernel-bench).
  bool cache_geometry_ = true;
  std::vector<kernels::CellGeometry> geometry_;
  // Per cell and node pair (a, b), row-major: the offset of the block's first column in
  // its row of the diagonal part (>= 0), of the off-diagonal part (-2 - offset), or -1
  // for a ghost row. Row starts of both parts, local rows.
  std::vector<std::int32_t> block_offset_;
  std::vector<PetscInt> diagonal_rows_, off_diagonal_rows_;
  Mat matrix_ = nullptr;
  Vec rhs_ = nullptr;
  std::vector<LocalIndex> dirichlet_nodes_;  // owned local nodes
  std::vector<PetscInt> dirichlet_rows_;     // their global velocity dofs
};

}  // namespace pulmo::fsi::assembly
