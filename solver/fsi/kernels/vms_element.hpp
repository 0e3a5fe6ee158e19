// One hexahedron's contribution to the linear system of a BDF1 step (thesis eq. 2.18), or
// of a variable-step BDF2 step (mass factor a0 and the history velocity h below):
// Galerkin Navier-Stokes with semi-implicit convection u^{n-1}.grad u^n, the resistive
// term of the immersed valve, and SUPG-PSPG in the VMS form of eq. 2.17 with
//   tau_M = (rho^2/dt^2 + rho^2 w.G w + C_r mu^2 G:G + sigma^2)^(-1/2),
//   tau_C = (tau_M g.g)^(-1),        sigma = sum over valves of (R/eps) delta,
// G and g from the unit reference cube. Rows and columns are node-major with 4 dofs per
// node (u, v, w, p). Signs follow model-notes section 4: the momentum row carries
// -(p, div v), the continuity row +(div u, q) + tau_M (r_M, grad q), so the pressure
// block is positive and PETSc's selfp Schur approximation is fit for AMG.
// The viscous second derivatives in r_M vanish for Q1 on parallelepipeds and are
// dropped (as usual for trilinear elements). Pure function: no PETSc, no MPI.
#pragma once
#include <array>

#include "solver/fsi/kernels/q1_hex.hpp"

namespace pulmo::fsi::kernels {

constexpr int element_dofs = nodes_per_hex * dofs_per_node;  // 32

struct FluidCoefficients {
  double density = 1060;     // rho [kg/m^3]
  double viscosity = 3.5e-3;  // mu [Pa s]
  double dt = 1e-4;           // [s]
  // BDF: rho (a0 u^n - h)/dt with h = -(a1 u^{n-1} + a2 u^{n-2}) the history velocity
  // (time/bdf_scheme.hpp); BDF1: a0 = 1, h = u^{n-1}.
  double mass_factor = 1;     // a0
  double tau_dt = 0;          // [s] the time scale of tau_M's rho/dt term; 0: dt (thesis)
  double tau_dt_max = 0;      // [s] with tau_dt = 0: min(dt, this) (adaptive steps); 0: dt
  double c_r = 30;            // C_r = 60 * 2^(r-2) for r = 1
  bool symmetric_viscous = true;  // mu (grad u + grad u^T) : grad v, else mu grad u : grad v
  bool supg_pspg = true;
  bool resistive_tau = true;  // (R/eps)^2 delta^2 in tau_M (thesis eq. after 2.17)
};

// Valve data at the 8 Gauss points of one cell (zero away from the valves).
struct ResistiveData {
  std::array<double, 8> sigma{};     // sum of (R/eps) delta [kg/(m^3 s)]
  std::array<Vec3, 8> sigma_u_gamma;  // sum of (R/eps) delta u_Gamma [kg/(m^2 s^2)]
  bool active = false;
  ResistiveData() { sigma_u_gamma.fill(Vec3::Zero()); }
};

struct ElementSystem {
  std::array<double, element_dofs * element_dofs> matrix;  // row-major
  std::array<double, element_dofs> rhs;
};

// What the kernel needs of a cell's shape at its 8 Gauss points; fixed while the mesh is,
// so an assembly may compute it once per cell and keep it (2.2 kB a cell).
// Plain arrays, not Eigen's fixed vectorisable sizes: the kernels are compiled with
// -march=native (PULMO_NATIVE_KERNELS) and their callers are not, and Eigen aligns such
// members by the instruction set, so the struct's layout would differ between the two.
struct CellGeometry {
  std::array<double, 8 * 24> grad;  // column-major 8 x 24, row q: dN_a/dx, dN_a/dy, dN_a/dz
  std::array<double, 8> dv;         // det J x weight
  std::array<Mat3, 8> metric;       // G = J^-T J^-1
  std::array<double, 8> g_g;        // g.g, g = J^-T (1, 1, 1)
};
CellGeometry cell_geometry(const std::array<Vec3, nodes_per_hex>& x);

// x: node coordinates [m]; u_prev: the convecting velocity w at the nodes [m/s] (BDF1:
// u^{n-1}; BDF2: its extrapolation to t^n); history: the BDF history velocity h (null: h =
// u_prev, the BDF1 step).
void assemble_vms_element(const std::array<Vec3, nodes_per_hex>& x,
                          const std::array<Vec3, nodes_per_hex>& u_prev,
                          const FluidCoefficients& k, const ResistiveData* valve, ElementSystem& out,
                          const std::array<Vec3, nodes_per_hex>* history = nullptr);

// The same, from the cell's geometry computed beforehand (bitwise the same result).
void assemble_vms_element(const CellGeometry& geometry, const std::array<Vec3, nodes_per_hex>& u_prev,
                          const FluidCoefficients& k, const ResistiveData* valve, ElementSystem& out,
                          const std::array<Vec3, nodes_per_hex>* history = nullptr);

// The same element system, computed term by term per Gauss point and node pair (the
// first implementation, kept as the reference the optimised kernel is tested against).
void assemble_vms_element_reference(const std::array<Vec3, nodes_per_hex>& x,
                                    const std::array<Vec3, nodes_per_hex>& u_prev, const FluidCoefficients& k,
                                    const ResistiveData* valve, ElementSystem& out,
                                    const std::array<Vec3, nodes_per_hex>* history = nullptr);

// The part of the element right-hand side that the leaflet velocity contributes: the rhs
// of assemble_vms_element with r_M's known part reduced to sigma u_Gamma (no rho/dt
// u^{n-1}). The rhs is linear in u_Gamma, so the system of a step splits into
// A x = b0 + c' b1 with b1 from this (u_Gamma per unit c'); the implicit valve coupling
// solves for both parts. `valve` must be active.
std::array<double, element_dofs> valve_velocity_rhs(const std::array<Vec3, nodes_per_hex>& x,
                                                    const std::array<Vec3, nodes_per_hex>& u_prev,
                                                    const FluidCoefficients& k, const ResistiveData& valve);

// tau_M at one point (exposed for tests).
double tau_m(const FluidCoefficients& k, const Vec3& w, const Mat3& metric, double sigma);

// What a Neumann face adds for the flow that enters through it (w = u^{n-1}, n outward):
//   backflow_beta > 0: backflow stabilisation beta rho (w.n)_- u.v (thesis 2.5.1), of the
//                      whole velocity, or with `tangential_only` of its tangential part
//                      (u - (u.n) n).v, which leaves a normal inflow free;
//   total_pressure:    p is the total pressure p + rho |u|^2 / 2 (a chamber's pressure at
//                      an inlet): traction -(p - rho (w.u) / 2) n, which cancels the kinetic
//                      energy the convective term carries in through the face.
struct FaceTreatment {
  double backflow_beta = 0;
  bool tangential_only = false;
  bool total_pressure = false;
};

// Boundary face terms on a Neumann face (outward unit normal): traction sigma n = -p n
// (rhs -p n.v) and the face's treatment of inflow. 16 x 16 node-major block of the 4 face
// nodes, 4 dofs each.
constexpr int face_dofs = nodes_per_quad * dofs_per_node;
struct FaceSystem {
  std::array<double, face_dofs * face_dofs> matrix;
  std::array<double, face_dofs> rhs;
};
void assemble_neumann_face(const std::array<Vec3, nodes_per_quad>& x,
                           const std::array<Vec3, nodes_per_quad>& u_prev, double pressure,
                           const FaceTreatment& treatment, double density, FaceSystem& out);

// Scalar Q1 mass matrix of one hexahedron (tests: it sums to the volume).
std::array<double, 64> hex_mass_matrix(const std::array<Vec3, nodes_per_hex>& x);

// The pressure-space matrices of one hexahedron for the pressure convection-diffusion
// (PCD) Schur approximation, 8 x 8 row-major (row: test node a, column: trial node b):
//   laplacian           int grad N_a . grad N_b,
//   weighted_laplacian  int kappa grad N_a . grad N_b, kappa = m / (m + sigma), with m the
//                       mass coefficient rho a0/dt and sigma the valve's (R/eps) delta
//                       (kappa = 1 away from the valves or with valve = null),
//   mass                int N_a N_b,
//   convection          (int N_a (w . grad N_b) - int N_b (w . grad N_a)) / 2, w the
//                       convecting velocity at the nodes: the skew-symmetric form, equal to
//                       int N_a (w . grad N_b) for div w = 0 up to the boundary term
//                       int (w.n) N_a N_b / 2, whose inflow sign made the PCD
//                       preconditioner diverge (Womersley, T/80: 515 iterations by step 45).
struct PressureElement {
  std::array<double, 64> laplacian, weighted_laplacian, mass, convection;
};
PressureElement pressure_element(const std::array<Vec3, nodes_per_hex>& x, const std::array<Vec3, nodes_per_hex>& w,
                                 const ResistiveData* valve, double mass_coefficient);

}  // namespace pulmo::fsi::kernels
