// The time loop of pulmo-fsi (thesis Algorithm 1 and nothing else): for n = 1..N,
//   1. the valve-ODE integrals from step n-1 (full-fsi mode only),
//   2. c^n from the prescribed law or one RK4 step of the ODE,
//   3. move the valve surfaces and update the narrow-band level set,
//   4. assemble and solve the linear system of the BDF1 step,
//   5. check the solution, write monitor, fields and checkpoints.
// With 'valve/coupling' = implicit (full-fsi) steps 1-2 become c^n = c^{n-1} + dt c'^{n-1},
// and c'^n is solved after step 4 together with the fluid (couple_valve_velocity).
// Set-up (partition, dofs, boundary conditions, input checks) happens in the
// constructor, before any step. Collective over `comm`.
#pragma once
#include <petscvec.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "solver/fsi/assembly/fluid_system.hpp"
#include "solver/fsi/bc/circulation_link.hpp"
#include "solver/fsi/io/checkpoint.hpp"
#include "solver/fsi/io/run_output.hpp"
#include "solver/fsi/riis/valve_motion.hpp"
#include "solver/fsi/solve/linear_solver.hpp"
#include "solver/fsi/time/time_stepper.hpp"

namespace pulmo::fsi::time {

struct SimulationInputs {
  mesh::HexMesh mesh;
  std::vector<std::unique_ptr<riis::ImmersedSurface>> surfaces;
  std::vector<std::string> valve_files;  // for valve-NNNNNN.vtp output (may be empty)
  const Table* bc_table = nullptr;
  std::string output_folder;
  std::string restart_folder;  // empty: start at rest
};

class Simulation {
 public:
  Simulation(MPI_Comm comm, const Parameters& prm, SimulationInputs inputs);
  ~Simulation();
  // Runs every step; returns the summary (also written to summary.json).
  nlohmann::json run();
  // The current solution in input order (u, v, w, p per node), on every rank.
  std::vector<double> solution() const;
  const mesh::HexMesh& global_mesh() const { return mesh_; }
  const mesh::LocalMesh& local_mesh() const { return local_; }
  long last_step() const { return step_; }

 private:
  void check_valves();
  void check_band_elastic_sign();
  double resolve_initial_curvature() const;  // 'valve/initial curvature term': a number or auto
  // The integrals of eq. 2.9 for the fluid state x (ghosted) on the band's current surface.
  riis::ValveIntegrals valve_integrals(Vec x) const;
  // The band's quadrature points with their shape functions and level-set samples, rebuilt
  // only when the band's geometry changed (a valve at rest, or the second integral of the
  // implicit coupling, reuses them: the closest-point and curvature evaluations were most of
  // the Full FSI extra cost).
  struct ValvePoint {
    std::array<LocalIndex, 8> nodes;
    std::array<double, 8> n;
    std::array<Vec3, 8> grad_n;
    double weight;  // quadrature weight x det J [m^3]
    valve_geometry::BandSample sample;
  };
  const std::vector<ValvePoint>& valve_points() const;
  // Implicit coupling, after x_ = x0 was solved with c' = 0 on the surface at c^n: c'^n,
  // and x1 (solved only while the valve moves) added as x_ += c'^n x1. Returns x1's solve
  // (iterations 0 when skipped); `integrals` gets F0 + c'^n F1, E and M.
  solve::LinearSolver::Result couple_valve_velocity(const riis::ValveState& before, riis::ValveIntegrals& integrals,
                                                    double& assembly_s);
  // Whether the implicit valve step from `before` is BDF2's (valve_dynamics.hpp): a BDF2
  // step of the fluid, the valve in motion.
  bool valve_second_order(const riis::ValveState& before) const;
  // The steps of run(), in order (thesis Algorithm 1).
  struct RunSettings {
    long every = 1, checkpoint_every = 1;
    bool fail_on_its = false, extrapolate = false, full_fsi = false, implicit = false;
  };
  struct StepTimes {
    double assembly = 0, level_set = 0, setup = 0, solve = 0, output = 0, total = 0;
  };
  // What the steps add up for summary.json.
  struct RunTotals {
    StepTimes time;
    long iterations_sum = 0, steps_done = 0, level_set_updates = 0, pc_builds = 0;
    long unconverged_steps = 0;  // accepted at the iteration limit ('fail on no convergence' = false)
    long rejected_steps = 0;     // adaptive: steps recomputed with a smaller dt
    double dt_smallest = 0, dt_largest = 0;
    long retried_steps = 0;      // solves repeated with a rebuilt preconditioner
    int last_its = 0, iterations_max = 0;
    double valve_ode_s = 0;  // Full FSI: time in the ODE integrals, summed over the steps
    double last_jump = 0;  // inlet minus area-weighted outlet pressure after the last step [Pa]
    nlohmann::json last_boundaries = nlohmann::json::object();
    void add(const StepTimes& st, int iterations);
  };
  RunSettings run_settings() const;
  // Adaptive steps and BDF2 (time_stepper.hpp). The step's dt, t and BDF order, chosen by
  // run_step; t of the fixed steps is t0 + n dt as it always was.
  struct StepChoice {
    TimeStepper::Step step;
    double t = 0;
    int order = 1;
  };
  StepChoice choose_step(long n, double t_prev) const;
  // The valve's, the flow's (Courant) and the boundary data's cap on the step from t
  // (infinite when none).
  double step_limit(double t) const;
  // The Courant limit 'time/courant number' / max_i |u_i| / h_i over the owned nodes of the
  // last accepted solution (x_), h_i the shortest edge at node i (infinite when off or at
  // rest). Collective.
  double courant_limit() const;
  // The largest |dc| of an adaptive step: 1 / 'time/steps per valve motion'.
  double valve_step_change() const;
  // The instants after t a step must land on: the prescribed valve's, the next output time,
  // the end time.
  std::vector<double> landing_targets(double t) const;
  // Sets coefficients_ and the step's convecting and history velocities for BDF order p.
  void prepare_bdf(int order);
  // The error norm of the step just solved (<= 1: accepted; 0: not estimated, too little
  // history), or infinite where the solution is not finite.
  double step_error(int order) const;
  // Why the adaptive step just tried is recomputed ("" if it is accepted): before its solve
  // (the Full FSI valve moved too far), after it (the solve or the error). Never at dt min.
  bool may_reject() const;
  std::string valve_rejection(const riis::ValveState& before) const;
  std::string rejection(const riis::ValveState& before, const solve::LinearSolver::Result& r, double error) const;
  bool valve_left_bound(const riis::ValveState& before) const;
  // Counts the rejection and shrinks the next proposal (to at most `cap`).
  void reject_step(const std::string& why, double error, RunTotals& totals, double cap);
  void accept_history();  // x_back_ <- u^{n-1} after an accepted step
  void accept_x1();       // x1_back_ <- x1 of the accepted step (implicit coupling)
  void start_x1(double r);  // x1's initial guess: the line through the last two accepted x1
  int history_needed() const;
  bool finished() const;
  bool is_last_step(long n, double t) const;
  bool output_due(long n, double t_prev, double t, const RunSettings& run) const;
  std::vector<std::string> monitor_columns(const RunSettings& run) const;
  void run_step(const RunSettings& run, const std::vector<std::string>& columns, RunTotals& totals);
  // Steps 1-2: c^n from the prescribed law, one RK4 step of the ODE, or (implicit coupling)
  // c^{n-1} + dt c'^{n-1}.
  void advance_valve(const RunSettings& run, const riis::ValveState& before, double t_prev,
                     riis::ValveIntegrals& integrals, RunTotals& totals);
  // Step 4: assemble and solve (with the valve-velocity solve of the implicit coupling).
  solve::LinearSolver::Result solve_fluid(const RunSettings& run, long n, double t, const riis::ValveState& before,
                                          riis::ValveIntegrals& integrals, StepTimes& st, RunTotals& totals);
  solve::LinearSolver::Result retry_solve(long n, double t, const solve::LinearSolver::Result& first, StepTimes& st,
                                          RunTotals& totals);
  static bool accepted(const RunSettings& run, const solve::LinearSolver::Result& r);
  // A solve that stopped short even after the retry: the run stops (exit 3) with the last
  // good state checkpointed and the likely cause named, or (fail on no convergence =
  // false) the step is accepted with a warning and counted.
  void check_convergence(const RunSettings& run, const solve::LinearSolver::Result& r, long n, double t,
                         double t_prev, const riis::ValveState& before, RunTotals& totals);
  std::string likely_divergence_cause() const;
  std::map<int, assembly::FluidSystem::BoundaryMeasures> measure_boundaries(RunTotals& totals);
  void write_step_outputs(const RunSettings& run, long n, double t_prev, double t);
  std::vector<Vec> history_vectors() const;  // the valid x_back_, for the checkpoint
  void write_monitor_row(const RunSettings& run, const std::vector<std::string>& columns, double t,
                         const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures,
                         const solve::LinearSolver::Result& r, const StepTimes& st, const riis::ValveIntegrals& integrals);
  nlohmann::json summary_json(const RunSettings& run, const RunTotals& totals, double wall) const;
  void start_valve_series(const std::string& restart_folder);
  void check_solution(long step, double t, const riis::ValveState& before);
  // Writes x^{n-1} and the valve of step n-1 (`before`) to OUTPUT/checkpoint after step n
  // failed, so that --restart resumes from the last good step.
  void save_last_good_state(long step, double t_previous, const riis::ValveState& before);
  io::CheckpointState checkpoint_state() const;
  void write_outputs(long step, double t);
  // Whether step n rebuilds the preconditioner (linear solver/preconditioner rebuild *):
  // on the first step of every run segment and after every checkpoint, so a restart
  // repeats the uninterrupted run's schedule exactly; otherwise when it is N steps old,
  // GMRES slowed down, or the valve moved.
  bool preconditioner_due(long n, int last_iterations) const;
  void preconditioner_built(long n, int iterations);

  MPI_Comm comm_;
  const Parameters& prm_;
  mesh::HexMesh mesh_;
  mesh::LocalMesh local_;
  std::unique_ptr<dofs::DofMap> dofs_;
  std::unique_ptr<bc::BoundaryConditions> bcs_;
  std::unique_ptr<riis::ValveBand> band_;
  std::unique_ptr<riis::ValveMotion> motion_;
  std::unique_ptr<assembly::FluidSystem> system_;
  std::unique_ptr<solve::LinearSolver> solver_;
  std::unique_ptr<io::RunOutput> output_;
  std::vector<std::string> valve_files_;
  kernels::FluidCoefficients coefficients_;
  Vec x_ = nullptr, x_prev_ = nullptr;
  Vec x_older_ = nullptr;      // x^(n-1), for the extrapolated initial guess
  // Adaptive steps, BDF2: u^{n-2} and u^{n-3} before step n (back_count_ of them valid), the
  // step's convecting and history velocities (BDF2), and what the velocities of step n are.
  std::unique_ptr<TimeStepper> stepper_;
  std::array<Vec, 2> x_back_{nullptr, nullptr};
  int back_count_ = 0;
  Vec x_convecting_ = nullptr, x_history_ = nullptr;
  Vec step_convecting_ = nullptr, step_history_ = nullptr;  // x_prev_ and null for BDF1
  double t_end_ = 0;
  double dc_dt_before_ = 0;  // c' of the step before the last (the valve limit's c'')
  double last_error_ = 0;    // the last accepted step's error norm
  int step_order_ = 1;       // the BDF order of the step being solved
  Vec b1_ = nullptr, x1_ = nullptr;  // implicit coupling: A x1 = b1, the response to c' = 1
  // x1 of the last two accepted steps, for x1's and x0's initial guesses; x1_steps_ of them
  // valid (accepted steps in a row that solved x1, at most 2; 0 after a checkpoint).
  std::array<Vec, 2> x1_back_{nullptr, nullptr};
  int x1_steps_ = 0;
  bool x1_solved_ = false;  // the step being solved solved x1
  double last_forcing_ = 0, last_fluid_per_velocity_ = 0;  // monitor (implicit coupling)
  int last_x1_iterations_ = 0;
  bool have_older_ = false;    // false on a run's first step and after a checkpoint
  riis::ValveState valve_;
  std::map<int, assembly::FluidSystem::BoundaryMeasures> last_measures_;  // of the last accepted step
  // RCR outlets: the capacitor pressure P_C above p_d [Pa] after the last accepted step, by tag.
  std::map<int, double> capacitor_;
  std::map<int, double> outlet_explicit_pressures() const;
  void advance_outlets(const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures);
  // Two-way coupling: the 0D model in lock-step (null in one-way mode), its beats (--cycles).
  std::unique_ptr<bc::CirculationLink> circulation_;
  long steps_per_cycle_ = 0;
  void start_circulation(double t_end, bool restarting);
  void advance_circulation(double t_prev, const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures);
  // The share of the inflow (the upstream boundary's) leaving through `tag`.
  double inflow_share(const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures, int tag) const;
  // c(t) and the inlet-outlet pressure difference of every step (and the start), for the events.
  struct ValveSeries {
    std::vector<double> t, c, jump;
  } series_;
  mutable std::vector<ValvePoint> valve_points_;
  mutable long valve_points_version_ = -1;
  double t0_ = 0, dt_ = 0, t_ = 0, max_velocity_ = 0, t_start_of_run_ = 0;
  double initial_curvature_ = 0;  // H0 [1/m], resolved once (auto: from the valve)
  long step_ = 0, n_steps_ = 0, outputs_written_ = 0;
  int upstream_tag_ = -1;
  std::vector<double> node_edge_;  // owned nodes: the shortest edge of their cells [m] (courant_limit)
  bool restarted_ = false;
  struct PreconditionerAge {
    bool force = true;  // first step of the segment, or a checkpoint was just written
    long built_step = 0;
    int iterations = 1;  // GMRES iterations of the step that built it
    double opening = 0;
    bool present = true;
    double mass = 1;  // a0 / dt of the matrix it was built from [1/s]
  } pc_;
};

}  // namespace pulmo::fsi::time
