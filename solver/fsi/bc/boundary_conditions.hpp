// Boundary conditions chosen per CellEntityIds in the parameter file (subsection
// "boundary conditions"):
//   wall      = wall                        no-slip
//   pressure  = inlet: p_in; outlet_lpa: p_out; outlet_rpa: 0
//             traction sigma n = -p n, n outward (model-notes sign table); p a bc.csv
//             column, a number [Pa] or an expression of t
//   flow      = inlet: Q_in                 velocity inlet from a flow rate [m^3/s] into the
//             domain (column, number or expression), profile flat or fully developed for
//             the face's own shape (-Lap w = 1 on the face, w = 0 on its rim)
//   velocity  = inlet: 0, 0, 0.1*sin(pi*t)  velocity expressions of x, y, z, t [m/s]
//   resistance = outlet_1: 1.2e8; ...       a pressure boundary's distal resistance R [Pa s/m^3]:
//             p = p_d(t) + R Q, p_d its pressure source, Q = int u.n out of the domain
//   rcr       = outlet_1: Rp, C, Rd; ...    a pressure boundary's Windkessel [Pa s/m^3, m^3/Pa,
//             Pa s/m^3]: p = p_d + Rp Q + P_C, C dP_C/dt = Q - P_C / Rd (solver/fsi/README.md
//             'Outlet resistances')
// Boundaries are named by BoundaryNames or by tag number; every tag of the mesh needs
// exactly one condition. Pressure boundaries are the Neumann ones (backflow stabilised).
#pragma once
#include <map>
#include <optional>
#include <vector>

#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "solver/fsi/bc/time_signal.hpp"
#include "solver/fsi/kernels/vms_element.hpp"
#include "solver/fsi/mesh/hex_mesh.hpp"

namespace pulmo::fsi::bc {

void declare_parameters(Parameters& prm);

enum class Kind { wall, pressure, flow, velocity };

// The distal model of a pressure outlet. Both act implicitly (FluidSystem adds R b b^T,
// b_i = int N_i n dA, as a low-rank term); BDF1 for the capacitor, consistent with the
// fluid's scheme: P_C^n = (Rd C P_C^{n-1} + Rd dt Q^n) / (Rd C + dt), so that
// p^n = p_d + implicit_resistance(dt) Q^n + explicit_pressure(dt, P_C^{n-1}).
struct OutletModel {
  enum class Kind { none, resistance, rcr } kind = Kind::none;
  double r = 0;                  // resistance [Pa s/m^3]
  double r_p = 0, c = 0, r_d = 0;  // RCR: proximal [Pa s/m^3], compliance [m^3/Pa], distal [Pa s/m^3]
  double implicit_resistance(double dt) const;
  double explicit_pressure(double dt, double capacitor_previous) const;
  double capacitor_pressure(double dt, double capacitor_previous, double flow) const;  // P_C^n [Pa]
};

// The 0D pressures a pressure boundary may take in the two-way coupling (circulation_link.hpp).
inline constexpr const char* source_rv = "p_RV";
inline constexpr const char* source_arterial = "p_AR_PUL";
inline constexpr const char* source_venous = "p_VEN_PUL";

struct Boundary {
  int tag = 0;
  std::string name;
  Kind kind = Kind::wall;
  std::optional<TimeSignal> signal;              // pressure [Pa] or flow rate [m^3/s]
  std::optional<VelocityExpression> velocity;    // Kind::velocity
  std::map<GlobalIndex, double> profile;         // flow: input node -> shape w (0 on the rim)
  double profile_flux = 0;                       // int_face w dA [m^2]
  Vec3 mean_normal{0, 0, 0};                     // outward, unit
  double area = 0;                               // [m^2]
  Vec3 centroid{0, 0, 0};                        // [m]
  OutletModel outlet;                            // Kind::pressure only
  // Two-way coupling: the 0D pressure the boundary takes (p_RV, p_AR_PUL or p_VEN_PUL;
  // circulation_link.hpp), its signal then 0; "" otherwise.
  std::string circulation_source;
};

class BoundaryConditions {
 public:
  // `bc_table` may be null (then only numbers and expressions are allowed).
  BoundaryConditions(const Parameters& prm, const mesh::HexMesh& mesh, const Table* bc_table, double t0,
                     double t_end);
  const std::vector<Boundary>& boundaries() const { return boundaries_; }
  const Boundary& boundary(int tag) const;
  bool is_neumann(int tag) const { return boundary(tag).kind == Kind::pressure; }
  double pressure(int tag, double t) const;
  double flow_rate(int tag, double t) const;  // into the domain [m^3/s]
  // Dirichlet nodes (input numbering) and which boundary sets them; a node on both a
  // wall and an inlet is a wall node.
  const std::map<GlobalIndex, int>& dirichlet_nodes() const { return dirichlet_; }
  Vec3 dirichlet_velocity(GlobalIndex input_node, const Vec3& x, double t) const;
  double backflow_beta() const { return beta_; }
  // The pressure boundaries with a resistance or RCR model, by tag.
  std::vector<int> modelled_outlets() const;
  // What the pressure boundary `tag` adds for the flow entering through it: the inlet (the
  // boundary named "inlet", else tag 2) gets 'boundary conditions/inlet treatment', every
  // other one the thesis's backflow stabilisation with 'backflow beta'.
  kernels::FaceTreatment face_treatment(int tag) const;
  // The largest change of a boundary signal from t to t1 (at t1 and halfway), relative to
  // the signal's range over the run (sampled at 400 intervals); 0 without varying signals.
  // The adaptive step's boundary-data limit ('time/boundary change per step').
  double signal_change(double t, double t1) const;

 private:
  void read_outlet_models(const Parameters& prm, const mesh::HexMesh& mesh);
  std::vector<Boundary> boundaries_;
  std::map<int, size_t> index_;
  std::map<GlobalIndex, int> dirichlet_;
  std::vector<double> signal_range_;  // per boundary (0: constant or none)
  double beta_ = 1;
  std::string inlet_treatment_ = "backflow";
  int inlet_tag_ = -1;
};

// The fully developed profile of a face: -Lap_s w = 1 on the tagged quads, w = 0 on
// nodes shared with other boundaries (the rim). Returns input node -> w [m^2].
std::map<GlobalIndex, double> developed_profile(const mesh::HexMesh& mesh, int tag);
// Flat profile: 1 inside, 0 on the rim.
std::map<GlobalIndex, double> flat_profile(const mesh::HexMesh& mesh, int tag);

}  // namespace pulmo::fsi::bc
