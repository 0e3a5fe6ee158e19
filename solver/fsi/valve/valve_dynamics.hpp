// The reduced valve model (thesis eq. 2.9, Algorithm 1 step 2): the opening coefficient
// c(t) in [0, 1] obeys
//     c'' + beta c' = (F_fluid - gamma E_elastic) / M
// with the integrals F_fluid = int f.n delta, E_elastic = int (H - H_hat - H0) delta and
// M = int rho_Gamma g.n delta frozen over one step (computed by the solver at step n-1).
// One explicit RK4 step per time step; at a bound the velocity is set to zero (kinematic
// contact). No mesh in here.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::fsi::valve {

// The valve's geometry lives in pipeline/valve (shared with pulmo-post); the ODE reads it.
using valve_geometry::BandSample;
using valve_geometry::smeared_delta;
using valve_geometry::ValveLevelSet;
using valve_geometry::ValveSurface;

}  // namespace pulmo::fsi::valve

namespace pulmo::fsi::valve {

struct ValveState {
  double c = 0;      // opening coefficient
  double dc_dt = 0;  // [1/s]
};

struct ValveOdeParameters {
  double valve_damping = 0;  // beta [1/s] (not the backflow coefficient)
};

// Right-hand side of c'' = a(c, c', t) - beta c'. `acceleration` returns the forcing
// (F - gamma E)/M [1/s^2]; it may depend on c (the elastic term does through H).
using ValveForcing = std::function<double(double c, double dc_dt, double t)>;

// One classical RK4 step of size dt from t, then the bounds [0, 1] with zero velocity at
// a bound when it points outwards.
//
// The forcing is called with c clamped to [0, 1] (the surface
// exists only there; RK4's stage values can overshoot a bound by O(dt^2)). A non-finite
// result (forcing or state) is a NumericalError; dt must be > 0.
ValveState advance_valve_rk4(const ValveState& state, double t, double dt,
                             const ValveOdeParameters& p, const ValveForcing& forcing);

// The damped mode c' ~ exp(-beta t) is stable under one explicit RK4 step only while
// beta dt <= 2.7853 (the real-axis limit of RK4's stability polynomial); beyond it c'
// grows by a factor |R(-beta dt)| > 1 every step whatever the fluid does.
constexpr double rk4_real_stability_limit = 2.785293563405;
// Refuses (InputError naming both parameters) a valve damping whose RK4 step is unstable.
void check_damping_step(double valve_damping, double dt);

// ---------------------------------------------------------------------------------------
// the implicit-velocity coupling ('valve/coupling' = implicit).
// With eta > 0 the fluid sees the leaflet velocity (u_Gamma = eta c' g) and answers with
// a force that depends on c' at once: the blood next to a moving leaflet moves with it
// (an added mass) and is braked by the resistive layer. Lagging that force by one step
// (Algorithm 1's explicit coupling) is unstable at the small leaflet masses of the
// reduced model: the runs with eta = 0.1 and 1 chattered or stopped GMRES (calibrate
// README). The fluid step is linear in c' (A x = b0 + c' b1), so its solution is
// x0 + c' x1 and its force F0 + c' F1 with F1 = dF/dc' [N s]. One BDF1 step of the ODE,
// implicit in the velocity and explicit in the position (the surface the fluid sees):
//   c^n = clamp(c^{n-1} + dt c'^{n-1}),
//   M (c'^n - c'^{n-1}) / dt + beta M c'^n = F0 + F1 c'^n - gamma E      (at c^n),
// solved exactly for c'^n, then the contact rule at a bound. F1 < 0 (a resisting fluid)
// keeps it stable for any M > 0, including the quasi-static limit M -> 0.
// The second-order step of time/scheme = bdf2 (the fluid's variable-step BDF2): the
// position by Taylor to c'' (Adams-Bashforth 2 at equal steps),
//   c^n = clamp(c^{n-1} + dt c'^{n-1} + dt^2 c''/2),  c'' = (c'^{n-1} - c'^{n-2}) / dt_{n-1},
// and the velocity by BDF2, M (a0 c'^n - h) / dt with h = -(a1 c'^{n-1} + a2 c'^{n-2}) the
// history velocity (BDF1: a0 = 1, h = c'^{n-1}).
// ---------------------------------------------------------------------------------------

// c^n of the implicit-velocity step: c^{n-1} + dt c'^{n-1} + dt^2 acceleration / 2,
// clamped to [0, 1] (acceleration 0: the BDF1 step).
double implicit_valve_position(const ValveState& previous, double dt, double acceleration = 0);

struct ImplicitValveForces {
  double fluid_static = 0;        // F0: fluid force of the step's solution with c' = 0 [N]
  double fluid_per_velocity = 0;  // F1 = dF/dc' [N s]
  double elastic = 0;             // gamma E at c^n [N]
  double mass = 0;                // M at c^n [kg m]
};

// The right-hand side M h / dt + F0 - gamma E [N], h the history velocity (BDF1: c'^{n-1}):
// at a bound (c = 0 or 1) the valve stays put when it points outwards, whatever F1 (the
// solver then skips x1).
double implicit_valve_drive(double history_velocity, double dt, const ImplicitValveForces& f);
bool implicit_valve_stays_at_bound(double c, double drive);

// c'^n [1/s] at position c (contact rule applied), mass_factor the BDF a0 (BDF1: 1). A
// NumericalError when the denominator a0 M/dt + beta M - F1 is not positive (the fluid
// would feed the motion).
double implicit_valve_velocity(double c, double history_velocity, double dt, double valve_damping,
                               const ImplicitValveForces& f, double mass_factor = 1);

// ---------------------------------------------------------------------------------------
// The integrals of eq. 2.9 over the quadrature points of the band
// (thesis eqs. 2.13, 2.14), as pure functions. Not collective: each rank accumulates its
// own cells, the solver sums the four ValveIntegrals fields across ranks (MPI_SUM), then
// calls check_valve_mass / valve_forcing.
//
// Signs (model-notes section 4): phi > 0 downstream, n the downstream unit normal.
//   F = int 2 sign(phi) (sigma n).n delta               [N]
//     The factor 2 makes delta+- = 2 delta on each side one-sided deltas that integrate
//     to 1 across their half of the band, so that a normal stress uniform on each side
//     gives F = [(sigma n).n]^+_- |Gamma| exactly (the thesis writes delta+- without the
//     normalisation, which halves F). Pressure only, (sigma n).n = -p:
//     F = (p_up - p_down) |Gamma| > 0 in systole: a jump pushing downstream opens.
//     For a pressure that drops smoothly across the band (the resistive layer makes it
//     follow the smeared Heaviside), F measures half the jump; the calibrated
//     parameters absorb this, as in the thesis.
//   M = int rho_Gamma g.n delta,  rho_Gamma = s 2 eps rho   [kg m] (kg/m^2 x m x m^2)
//     > 0 for s > 0 when g.n > 0 (leaflets move downstream as they open).
//   E = int (H - H_hat - H0) delta                          [m] (1/m x m^2)
//     with H = -div n of the current shape and H_hat of the closed shape at the same
//     material point, H0 the initial curvature term [1/m]. gamma [N/m] multiplies it. Whether gamma E pulls towards closure depends on how the
//     leaflets bend as they open (see README.md): the solver checks the sign.
// The forcing of the ODE is (F - gamma E) / M [1/s^2], F = fluid_force(sums).
// ---------------------------------------------------------------------------------------

struct ValveIntegralParameters {
  double eps = 0;                 // half-thickness of the band [m]
  double blood_density = 0;       // rho [kg/m^3]
  double density_scaling = 1;     // s: rho_Gamma = s 2 eps rho (dimensionless, may be < 0)
  double initial_curvature = 0;   // H0 [1/m]
};

struct ValveIntegrals {
  double fluid = 0;       // F [N]
  double elastic = 0;     // E [m]
  double mass = 0;        // M [kg m]
  double mass_scale = 0;  // int |rho_Gamma| |g| delta [kg m]: what M is compared with
  double area = 0;        // int delta [m^2], the smeared area of the leaflets
  // for the gauge-invariant fluid force (fluid_force below).
  double side_weight = 0;    // int 2 sign(phi) delta [m^2]
  double stress_moment = 0;  // int (sigma n).n delta [N]
  ValveIntegrals& operator+=(const ValveIntegrals& o);
};

// The fluid force of the ODE, gauge invariant:
//   F = int 2 sign(phi) (sigma n).n delta - W <(sigma n).n>,
//   W = int 2 sign(phi) delta,  <(sigma n).n> = int (sigma n).n delta / int delta.
// The raw integral `fluid` is not: on a curved leaflet (or near the free edge) the band's
// two halves do not have equal weight, W != 0, and a uniform pressure p0 -- which exerts no
// force on the leaflets -- gives -p0 W. With the absolute pressures of the pulmonary
// artery (p0 ~ 2000 Pa) and W ~ 0.1 |Gamma| on the synthetic valves this offset (~ -0.2 N on
// patient-a) exceeded the jump's own force during the opening: the negative ode_fluid of
// the first Full FSI runs. Subtracting the band mean removes it exactly and leaves a
// uniform jump's force unchanged up to 4 I O / (I + O)^2 (I, O the halves' weights; 1 for
// a flat disc). [N]
double fluid_force(const ValveIntegrals& sums);

// (sigma n).n = -p + mu n.(grad u + grad u^T) n = -p + 2 mu n.(grad u) n, with
// grad_u(i, j) = d u_i / d x_j [1/s], p [Pa], mu [Pa s], n unit. [Pa]
double normal_stress(const Eigen::Matrix3d& grad_u, double p, double mu, const Eigen::Vector3d& n);

// Adds one quadrature point: `sample` from ValveLevelSet::evaluate at the point, `weight`
// its quadrature weight times Jacobian [m^3], `normal_stress` (sigma n).n there with
// n = sample.normal [Pa] (pressure-only: -p). Points outside the band add nothing.
void accumulate_valve_integrals(const BandSample& sample, double weight, double normal_stress,
                                const ValveIntegralParameters& p, ValveIntegrals& sums);

// Refuses (InputError naming `valve_file`) a valve whose mass integral vanishes: no band
// at all, g = 0, g tangent to the leaflets, or s = 0; |M| <= 1e-6 mass_scale counts as 0.
void check_valve_mass(const ValveIntegrals& sums, const std::string& valve_file);

// (F - gamma E) / M [1/s^2] after check_valve_mass, F = fluid_force(sums). gamma [N/m].
double valve_forcing(const ValveIntegrals& sums, double gamma, const std::string& valve_file);

// The same integrals on the surface itself, for the current shape of `level_set` (no
// mesh; the band integrals above tend to these as eps -> 0): int_Gamma (H - H_hat - H0) dA
// [m] and int_Gamma g.n dA [m^3]. For start-up checks of the signs, e.g. that
// gamma * elastic_surface_integral at c = 1 is > 0 (the elastic term closes the valve)
// and that the opening flux is > 0 (g moves the leaflets downstream).
double elastic_surface_integral(const ValveLevelSet& level_set, double initial_curvature);
double opening_flux_surface_integral(const ValveLevelSet& level_set);

}  // namespace pulmo::fsi::valve

namespace pulmo::fsi::valve {

// ---------------------------------------------------------------------------------------
// the shape of the valve's ODE coefficients as functions of c,
// on the surface itself (the eps -> 0 limit of the band integrals). Used by the start-up
// sign check of pulmo-fsi and by the calibration proxy (solver/fsi/valve/calibrate/).
// ---------------------------------------------------------------------------------------
struct ValveShapeRow {
  double c = 0;
  double area = 0;              // |Gamma(c)| [m^2]
  double curvature_change = 0;  // int_Gamma (H - H_hat) dA [m] (H0 = 0)
  double opening_flux = 0;      // int_Gamma g.n dA [m^3]
  double min_change = 0, max_change = 0;  // min/max of H - H_hat over interior vertices [1/m]
};

// Rows at c = 0, 1/n, ..., 1 (n >= 1). E(c; H0) = curvature_change - H0 area.
std::vector<ValveShapeRow> tabulate_valve_shape(const ValveSurface& surface, int n);

// The elastic sign rule (model-notes section 4): with gamma != 0, gamma E(c) must be > 0
// for every c in (0, 1] (the elastic force pulls towards closure), checked on the rows of
// tabulate_valve_shape. Throws InputError naming `valve_file`, the failing c and the
// initial curvature term that would make E of one sign. Returns min over c of E(c)/area(c)
// (the mean of H - H_hat - H0; > 0 when the check passes with gamma > 0) [1/m].
double check_elastic_sign(const std::vector<ValveShapeRow>& shape, double gamma, double initial_curvature,
                          const std::string& valve_file);

}  // namespace pulmo::fsi::valve
