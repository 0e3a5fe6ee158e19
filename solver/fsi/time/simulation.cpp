#include "solver/fsi/time/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "solver/fsi/fsi_parameters.hpp"
#include "solver/fsi/petsc_check.hpp"
#include "pipeline/valve/valve_geometry.hpp"
#include "pipeline/valve_events.hpp"

namespace pulmo::fsi::time {
namespace {

double allreduce(MPI_Comm comm, double v, MPI_Op op) {
  double r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, op, comm);
  return r;
}

// The boundary the blood comes from: one named "inlet", else tag 2, else the first
// velocity or flow boundary.
int upstream_boundary(const mesh::HexMesh& mesh, const bc::BoundaryConditions& bcs) {
  for (const auto& b : bcs.boundaries())
    if (b.name == "inlet") return b.tag;
  for (const auto& b : bcs.boundaries())
    if (b.tag == tag_inlet && b.kind != bc::Kind::wall) return b.tag;
  for (const auto& b : bcs.boundaries())
    if (b.kind == bc::Kind::flow || b.kind == bc::Kind::velocity) return b.tag;
  return -1;
}

StepControl step_control(const Parameters& prm) {
  StepControl c;
  c.adaptive = prm.get_bool("time/adaptive");
  c.order = prm.get_text("time/scheme") == "bdf2" ? 2 : 1;
  c.dt = prm.get_real("time/time step");
  c.dt_min = prm.get_real("time/dt min");
  c.dt_max = prm.get_real("time/dt max");
  c.tolerance = prm.get_real("time/tolerance");
  c.absolute_tolerance = prm.get_real("time/absolute tolerance");
  c.courant_number = prm.get_real("time/courant number");
  require_input(!c.adaptive || (c.dt_min <= c.dt && c.dt <= c.dt_max),
                fmt::format("parameters 'time/dt min' = {} s, 'time/time step' = {} s (the first step) and 'time/dt "
                            "max' = {} s: time/adaptive needs dt min <= time step <= dt max",
                            c.dt_min, c.dt, c.dt_max));
  return c;
}

}  // namespace

Simulation::Simulation(MPI_Comm comm, const Parameters& prm, SimulationInputs in)
    : comm_(comm), prm_(prm), mesh_(std::move(in.mesh)), valve_files_(std::move(in.valve_files)) {
  coefficients_ = fluid_coefficients(prm);
  t0_ = prm.get_real("time/start time");
  dt_ = prm.get_real("time/time step");
  const double t_end = prm.get_real("time/end time");
  stepper_ = std::make_unique<TimeStepper>(step_control(prm));
  const bool adaptive = stepper_->control().adaptive;
  n_steps_ = std::lround((t_end - t0_) / dt_);
  require_input(adaptive ? t_end > t0_ : n_steps_ >= 1,
                fmt::format("parameters 'time/start time' ({} s), 'time/end time' ({} s) and 'time/time step' ({} s) "
                            "give no time step",
                            t0_, t_end, dt_));
  start_circulation(t_end, !in.restart_folder.empty());
  const double t_last = adaptive ? t_end : t0_ + n_steps_ * dt_;
  t_end_ = t_last;
  log::info("pulmo-fsi: mesh '{}': {} hexahedra, {} nodes, {} unknowns, length unit m", mesh_.source,
            mesh_.n_cells(), mesh_.n_nodes(), 4 * mesh_.n_nodes());
  // 1. Boundary conditions first: a bad parameter file should fail before partitioning.
  bcs_ = std::make_unique<bc::BoundaryConditions>(prm, mesh_, in.bc_table, t0_, t_last);
  upstream_tag_ = upstream_boundary(mesh_, *bcs_);
  if (circulation_) circulation_->attach(*bcs_, upstream_tag_);
  for (int tag : bcs_->modelled_outlets())
    if (bcs_->boundary(tag).outlet.kind == bc::OutletModel::Kind::rcr) capacitor_[tag] = 0.0;  // starts at p_d
  // 2. Partition and local view, dofs.
  const auto part = mesh::partition_cells(comm, mesh_);
  local_ = mesh::distribute(comm, mesh_, part);
  if (stepper_->control().courant_number > 0) {
    // From the whole mesh: the same on any number of ranks, and so the steps it chooses.
    const auto h = mesh::shortest_edge_at_nodes(mesh_);
    node_edge_.resize(local_.n_owned);
    for (LocalIndex l = 0; l < local_.n_owned; ++l) node_edge_[l] = h[local_.input_id[l]];
  }
  dofs_ = std::make_unique<dofs::DofMap>(comm, local_);
  // 3. Valve.
  motion_ = std::make_unique<riis::ValveMotion>(prm);
  if (motion_->mode() == riis::ValveMotion::Mode::none) in.surfaces.clear();
  require_input(motion_->mode() == riis::ValveMotion::Mode::none || !in.surfaces.empty(),
                fmt::format("parameter 'valve/motion' = {} needs a valve surface (--valve valve.vtp), or set it to "
                            "none",
                            prm.get_text("valve/motion")));
  riis::BandParameters bp;
  bp.resistance = prm.get_real("valve/resistance");
  bp.half_thickness = prm.get_real("valve/half thickness");
  bp.velocity_fraction = prm.get_real("valve/velocity fraction");
  bp.open_fraction = motion_->open_fraction();
  bp.band_shortcuts = prm.get_bool("valve/band shortcuts");
  band_ = std::make_unique<riis::ValveBand>(local_, std::move(in.surfaces), bp);
  initial_curvature_ = resolve_initial_curvature();
  // 4. State: at rest, or from a checkpoint.
  x_ = dofs_->create_ghosted_vector();
  x_prev_ = dofs_->create_ghosted_vector();
  x_older_ = dofs_->create_ghosted_vector();
  if (motion_->implicit_coupling()) {
    b1_ = dofs_->create_ghosted_vector();
    x1_ = dofs_->create_ghosted_vector();
    for (Vec& v : x1_back_) v = dofs_->create_ghosted_vector();
  }
  for (int k = 0; k < history_needed(); ++k) x_back_[k] = dofs_->create_ghosted_vector();
  if (stepper_->control().order == 2) {
    x_convecting_ = dofs_->create_ghosted_vector();
    x_history_ = dofs_->create_ghosted_vector();
  }
  valve_.c = motion_->mode() == riis::ValveMotion::Mode::full_fsi ? prm.get_real("valve/initial opening")
                                                                  : motion_->prescribed(t0_);
  if (motion_->mode() == riis::ValveMotion::Mode::none) valve_.c = 0;
  valve_.c_previous = valve_.c;
  t_ = t0_;
  if (!in.restart_folder.empty()) {
    const std::vector<Vec> history(x_back_.begin(), x_back_.begin() + history_needed());
    const auto s = io::read_checkpoint(in.restart_folder, local_, x_, history);
    // Adaptive runs check t0 only: their dt is the controller's.
    require_input((adaptive || std::abs(s.dt - dt_) <= 1e-12 * dt_) && std::abs(s.t0 - t0_) <= 1e-12 * std::max(1.0, t0_),
                  fmt::format("--restart {}: the checkpoint ran with t0 = {} s, dt = {} s but the parameters say "
                              "t0 = {} s, dt = {} s",
                              in.restart_folder, s.t0, s.dt, t0_, dt_));
    require_input(adaptive ? s.t < t_end_ - 1e-9 * stepper_->control().dt_min : s.step < n_steps_,
                  fmt::format("--restart {}: the checkpoint is at step {} (t = {} s), already at or past the end time",
                              in.restart_folder, s.step, s.t));
    back_count_ = std::min(s.history_count, history_needed());
    if (!s.time_steps.empty() && s.time_control.size() >= 2) {
      stepper_->restore(s.time_steps, s.time_control[0]);
      dc_dt_before_ = s.time_control[1];
      if (adaptive) dt_ = s.dt;
    }
    require_input(s.outlet_capacitors.size() == capacitor_.size(),
                  fmt::format("--restart {}: the checkpoint holds {} RCR capacitor pressure(s) but the parameters "
                              "declare {} RCR outlet(s) ('boundary conditions/rcr')",
                              in.restart_folder, s.outlet_capacitors.size(), capacitor_.size()));
    size_t k = 0;
    for (auto& [tag, pc] : capacitor_) pc = s.outlet_capacitors[k++];
    require_input(s.circulation.empty() == !circulation_,
                  fmt::format("--restart {}: the checkpoint {} a two-way coupling's 0D state but the parameters say "
                              "'circulation/coupling' = {}",
                              in.restart_folder, s.circulation.empty() ? "holds no" : "holds",
                              prm.get_text("circulation/coupling")));
    if (circulation_) circulation_->restore(s.circulation, "--restart " + in.restart_folder);
    step_ = s.step;
    t_ = s.t;
    valve_.c = s.c;
    valve_.dc_dt = s.dc_dt;
    valve_.c_previous = s.c_previous;
    outputs_written_ = s.outputs_written;
    restarted_ = true;
    log::info("pulmo-fsi: restarting from '{}' at step {} (t = {} s)", in.restart_folder, step_, t_);
  }
  check_valves();
  system_ = std::make_unique<assembly::FluidSystem>(
      local_, *dofs_, *bcs_, prm.get_bool("linear solver/direct matrix insertion"),
      circulation_ ? circulation_->columns() : std::vector<std::vector<int>>{},
      prm.get_bool("linear solver/cached cell geometry"));
  solver_ = std::make_unique<solve::LinearSolver>(local_, *dofs_, *bcs_, prm);
  output_ = std::make_unique<io::RunOutput>(comm, in.output_folder, local_);
  start_valve_series(in.restart_folder);
}

void Simulation::start_circulation(double t_end, bool restarting) {
  const long cycles = prm_.get_int("circulation/cycles");
  if (!bc::two_way_coupling(prm_)) {
    require_input(cycles == 1, fmt::format("parameter 'circulation/cycles' = {} (--cycles) needs 'circulation/coupling' "
                                           "= two-way: a one-way run repeats bc.csv's beat",
                                           cycles));
    return;
  }
  require_input(!prm_.get_bool("time/adaptive"),
                "parameter 'time/adaptive' = true: the two-way coupling ('circulation/coupling' = two-way) advances "
                "its 0D model with the fixed 'time/time step' only; set time/adaptive = false");
  circulation_ = std::make_unique<bc::CirculationLink>(prm_, t0_, dt_, restarting);
  const double period = circulation_->period();
  const bool one_period = std::abs(t_end - t0_ - period) <= 1e-9 * period;
  if (one_period) steps_per_cycle_ = n_steps_;  // a beat's end is recorded, also for a restart's sake
  if (cycles == 1) return;
  require_input(one_period,
                fmt::format("--cycles {}: the window 'time/start time' = {} s to 'time/end time' = {} s must be one "
                            "period of the 0D model ({} s)",
                            cycles, t0_, t_end, period));
  const auto motion = prm_.get_text("valve/motion");
  require_input(motion == "full-fsi" || motion == "none",
                fmt::format("--cycles {}: 'valve/motion' = {} prescribes c(t) over one window only; use full-fsi or none",
                            cycles, motion));
  n_steps_ *= cycles;
}

void Simulation::advance_circulation(double t_prev,
                                     const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures) {
  std::map<int, double> outflow;
  for (const auto& [tag, m] : measures) outflow[tag] = m.flow_rate;
  circulation_->advance(t_prev, outflow, capacitor_);
  if (steps_per_cycle_ > 0 && step_ % steps_per_cycle_ == 0) circulation_->end_beat(t_);
}

void Simulation::start_valve_series(const std::string& restart_folder) {
  // The valve events come from the whole c(t) of the run, a restarted one's earlier steps
  // included (its monitor.csv rows up to the checkpoint), and the state it started from.
  const double c0 = motion_->mode() == riis::ValveMotion::Mode::full_fsi ? prm_.get_real("valve/initial opening")
                    : motion_->mode() == riis::ValveMotion::Mode::none  ? 0.0
                                                                         : motion_->prescribed(t0_);
  series_ = {{t0_}, {c0}, {0.0}};
  if (restart_folder.empty()) return;
  const Table kept = output_->continue_monitor(restart_folder, t_);
  if (kept.rows() == 0 || !kept.has("c")) return;
  const auto& t = kept.column("t");
  for (size_t r = 0; r < kept.rows(); ++r) {
    if (!(t[r] > series_.t.back())) continue;
    series_.t.push_back(t[r]);
    series_.c.push_back(kept.column("c")[r]);
    series_.jump.push_back(kept.has("dp_in_out") && std::isfinite(kept.column("dp_in_out")[r]) ? kept.column("dp_in_out")[r]
                                                                                                : 0.0);
  }
}

Simulation::~Simulation() {
  VecDestroy(&x_);
  VecDestroy(&x_prev_);
  VecDestroy(&x_older_);
  VecDestroy(&b1_);
  VecDestroy(&x1_);
  for (Vec& v : x1_back_) VecDestroy(&v);
  for (Vec& v : x_back_) VecDestroy(&v);
  VecDestroy(&x_convecting_);
  VecDestroy(&x_history_);
}

void Simulation::check_valves() {
  if (band_->empty()) return;
  const auto box = mesh::bounding_box(mesh_);
  const double margin = 0.1 * std::hypot(box[1] - box[0], box[3] - box[2], box[5] - box[4]);
  for (const auto& s : band_->surfaces()) {
    const auto vb = s->bounding_box(0.0);
    bool inside = true;
    for (int d = 0; d < 3; ++d) inside = inside && vb[2 * d] >= box[2 * d] - margin && vb[2 * d + 1] <= box[2 * d + 1] + margin;
    require_input(inside, fmt::format("valve '{}' lies outside the mesh '{}' (valve box [{:.4g}, {:.4g}] x [{:.4g}, "
                                      "{:.4g}] x [{:.4g}, {:.4g}] m, mesh box [{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] x "
                                      "[{:.4g}, {:.4g}] m); is it in the mesh's frame and in metres?",
                                      s->source(), mesh_.source, vb[0], vb[1], vb[2], vb[3], vb[4], vb[5], box[0],
                                      box[1], box[2], box[3], box[4], box[5]));
    if (upstream_tag_ >= 0) {
      const Vec3 from_inlet = s->centroid() - bcs_->boundary(upstream_tag_).centroid;
      require_input(s->mean_normal().dot(from_inlet) > 0,
                    fmt::format("valve '{}': its normals point upstream (towards '{}'); Pulmo's valve normals point "
                                "downstream (pipeline/README.md): flip the triangles' orientation",
                                s->source(), bcs_->boundary(upstream_tag_).name));
    }
  }
#ifdef PULMO_HAVE_FSI_VALVE
  // Full FSI: the valve damping must keep the explicit RK4 step stable, and the
  // elastic term must pull towards closure for every c in (0, 1] (model-notes section 4);
  // refuse parameters that would push the valve open instead.
  if (motion_->needs_integrals()) {
    if (!motion_->implicit_coupling())
      valve::check_damping_step(prm_.get_real("valve/valve damping"),
                                stepper_->control().adaptive ? stepper_->control().dt_max : dt_);
    check_band_elastic_sign();
  }
#endif
  band_->update(motion_->geometric_opening(valve_.c), true, 0.0);
  const double cells = allreduce(comm_, static_cast<double>(band_->cells_in_band()), MPI_SUM);
  require_input(cells > 0, fmt::format("the valve band (|phi| <= eps = {} m) meets no cell of the mesh '{}': the valve "
                                       "lies outside the mesh",
                                       band_->parameters().half_thickness, mesh_.source));
  log::info("pulmo-fsi: valve band of the closed valve: {} cells", static_cast<long>(cells));
}

const std::vector<Simulation::ValvePoint>& Simulation::valve_points() const {
  // The band's own samples (the level set was evaluated there when the band was rebuilt);
  // only the shape functions are added.
  if (valve_points_version_ == band_->geometry_version()) return valve_points_;
  valve_points_.clear();
  const auto& quad = kernels::hex_gauss_2x2x2();
  for (const auto& s : band_->samples()) {
    const auto& cell = local_.cells[s.cell];
    std::array<Vec3, 8> pts;
    for (int a = 0; a < 8; ++a) pts[a] = local_.points[cell[a]];
    const auto geo = kernels::hex_geometry(pts, quad[s.q].xi);
    ValvePoint p{{}, geo.n, geo.grad_n, geo.det_j * quad[s.q].weight, s.sample};
    for (int a = 0; a < 8; ++a) p.nodes[a] = cell[a];
    p.sample.g *= band_->parameters().open_fraction;  // d(position)/dc = f g (mass term)
    valve_points_.push_back(p);
  }
  valve_points_version_ = band_->geometry_version();
  return valve_points_;
}

double Simulation::resolve_initial_curvature() const {
  const std::string text = prm_.get_text("valve/initial curvature term");
  if (text != "auto") {
    char* end = nullptr;
    const double h0 = std::strtod(text.c_str(), &end);
    require_input(end != text.c_str() && *end == '\0' && std::isfinite(h0),
                  fmt::format("parameter 'valve/initial curvature term' = '{}' is neither a number [1/m] nor auto", text));
    return h0;
  }
  if (!motion_->needs_integrals() || valve_files_.empty()) return 0.0;
#ifdef PULMO_HAVE_FSI_VALVE
  // The calibration's rule (solver/fsi/valve/calibrate): H0 = the smallest mean of
  // H - H_hat over c on the valve's surface less a margin, so that the elastic term pulls
  // towards closure at every opening; derived from each valve, so that no case sets it.
  double bound = std::numeric_limits<double>::infinity();
  for (const auto& file : valve_files_)
    for (const auto& row : valve::tabulate_valve_shape(valve_geometry::read_valve_surface(file, true), 20))
      if (row.area > 0) bound = std::min(bound, row.curvature_change / row.area);
  const double h0 = bound - prm_.get_real("valve/initial curvature margin");
  log::info("pulmo-fsi: initial curvature term auto: the valve's bound {:.6g} 1/m less the margin: H0 = {:.6g} 1/m",
            bound, h0);
  return h0;
#else
  return 0.0;
#endif
}

void Simulation::check_band_elastic_sign() {
#ifdef PULMO_HAVE_FSI_VALVE
  // The elastic term the ODE integrates is the band integral E(c) = int (H - H_hat - H0)
  // delta, not its eps -> 0 limit on the surface: on the synthetic valves the band sees
  // only part of the surface's curvature change (the hinge lies outside the fluid), so the
  // two can disagree in sign. The sign rule (model-notes section 4) is checked on what
  // the solver uses: the band at c = 0, 0.1, ..., 1 on this mesh.
  const double gamma = motion_->elasticity(), h0 = initial_curvature_;
  std::vector<valve::ValveShapeRow> rows;
  std::string table;
  for (int i = 0; i <= 10; ++i) {
    valve::ValveShapeRow r;
    r.c = 0.1 * i;
    band_->update(motion_->geometric_opening(r.c), true, 0.0);
    const auto in = valve_integrals(x_);
    r.area = in.area;
    r.curvature_change = in.elastic + h0 * in.area;  // int (H - H_hat) delta
    rows.push_back(r);
    table += fmt::format(" {:.1f}: {:.4g}", r.c, r.area > 0 ? r.curvature_change / r.area : 0.0);
  }
  const std::string name = valve_files_.empty() ? std::string("valve") : valve_files_.front();
  log::info("pulmo-fsi: valve band, mean of H - H_hat over c [1/m]:{}", table);
  const double mean = valve::check_elastic_sign(rows, gamma, h0, name);
  log::info("pulmo-fsi: valve '{}': in the band, mean of H - H_hat - H0 >= {:.4g} 1/m over c in (0, 1]; the closed "
            "valve opens once the fluid force exceeds gamma E(0) = {:.4g} N; the open valve starts closing once it "
            "drops below gamma E(1) = {:.4g} N",
            name, mean, gamma * (rows[0].curvature_change - h0 * rows[0].area),
            gamma * (rows[10].curvature_change - h0 * rows[10].area));
#endif
}

riis::ValveIntegrals Simulation::valve_integrals(Vec state) const {
  // Algorithm 1, step 1: the integrals of eq. 2.9 at the band's Gauss points from the
  // fluid state (u^{n-1}, p^{n-1} in the explicit coupling) and the band's current surface
  // (thesis eqs. 2.13, 2.14), summed over ranks.
  riis::ValveIntegrals in;
#ifdef PULMO_HAVE_FSI_VALVE
  const bool pressure_only = prm_.get_text("valve/fluid stress") == "pressure";
  valve::ValveIntegralParameters vp;
  vp.eps = band_->parameters().half_thickness;
  vp.blood_density = coefficients_.density;
  vp.density_scaling = prm_.get_real("valve/density factor");
  vp.initial_curvature = initial_curvature_;
  valve::ValveIntegrals sums;
  dofs::GhostedArray x(state, true);
  for (const auto& point : valve_points()) {
    double p = 0;
    kernels::Mat3 grad_u = kernels::Mat3::Zero();
    for (int a = 0; a < 8; ++a) {
      p += point.n[a] * x.pressure(point.nodes[a]);
      grad_u += x.velocity(point.nodes[a]) * point.grad_n[a].transpose();
    }
    const double snn = pressure_only ? -p : valve::normal_stress(grad_u, p, coefficients_.viscosity, point.sample.normal);
    valve::accumulate_valve_integrals(point.sample, point.weight, snn, vp, sums);
  }
  double local[7] = {sums.fluid,      sums.elastic,     sums.mass,         sums.mass_scale,
                     sums.area,       sums.side_weight, sums.stress_moment},
         global[7];
  MPI_Allreduce(local, global, 7, MPI_DOUBLE, MPI_SUM, comm_);
  sums.fluid = global[0];
  sums.elastic = global[1];
  sums.mass = global[2];
  sums.mass_scale = global[3];
  sums.area = global[4];
  sums.side_weight = global[5];
  sums.stress_moment = global[6];
  valve::check_valve_mass(sums, valve_files_.empty() ? std::string("valve") : valve_files_.front());
  in.fluid = valve::fluid_force(sums);  // gauge invariant (valve_dynamics.hpp)
  in.elastic = sums.elastic;
  in.mass = sums.mass;
  in.area = sums.area;
#endif
  return in;
}

bool Simulation::valve_second_order(const riis::ValveState& before) const {
  // Not from rest or from a bound (c'^{n-1} = 0): the stop at a bound is no smooth motion
  // that c'^{n-2} could extrapolate, and the first motion after it starts as BDF1 does.
  return step_order_ == 2 && before.dc_dt != 0 && !stepper_->history().empty();
}

solve::LinearSolver::Result Simulation::couple_valve_velocity(const riis::ValveState& before,
                                                              riis::ValveIntegrals& integrals, double& assembly_s) {
  // valve_dynamics.hpp (implicit-velocity coupling): x_ holds x0, the step's solution with
  // c' = 0 on the surface at c^n. While the valve moves, x1 (A x1 = b1, the response to
  // c' = 1) is solved from the last x1 to 'valve/velocity solve tolerance' (1e-2: a third of
  // x0's iterations; c' x1 is a few percent of the solution, see the parameter's help).
  integrals = valve_integrals(x_);
  valve::ImplicitValveForces f;
  f.fluid_static = integrals.fluid;
  f.elastic = motion_->elasticity() * integrals.elastic;
  f.mass = integrals.mass;
  solve::LinearSolver::Result r1;
  r1.converged = true;
  x1_solved_ = false;
  double history = before.dc_dt, a0 = 1;  // BDF1
  if (valve_second_order(before)) {
    const BdfCoefficients a = bdf_coefficients(2, dt_, stepper_->history().back());
    history = -(a.a1 * before.dc_dt + a.a2 * dc_dt_before_);
    a0 = a.a0;
  }
  const double drive = valve::implicit_valve_drive(history, dt_, f);
  const bool eta = band_->parameters().velocity_fraction > 0 && motion_->leaflet_velocity_scale() > 0;
  if (eta && !valve::implicit_valve_stays_at_bound(valve_.c, drive)) {
    const double t0 = MPI_Wtime();
    system_->assemble_valve_velocity_rhs(step_convecting_, coefficients_, *band_, b1_);
    assembly_s += MPI_Wtime() - t0;
    x1_solved_ = true;
    r1 = solver_->solve(system_->op(), system_->matrix(), b1_, x1_, false, prm_.get_real("valve/velocity solve tolerance"));
    system_->zero_dirichlet_rows(x1_);  // a loose solve need not leave them at b1's 0
    f.fluid_per_velocity = valve_integrals(x1_).fluid;
  }
  valve_.dc_dt = valve::implicit_valve_velocity(valve_.c, history, dt_, motion_->valve_damping(), f, a0);
  if (valve_.dc_dt != 0 && eta) {
    PULMO_PETSC(VecAXPY(x_, valve_.dc_dt, x1_));
    band_->update(motion_->geometric_opening(valve_.c), motion_->surface_present(valve_.c), valve_.dc_dt);
  }
  integrals.fluid = f.fluid_static + valve_.dc_dt * f.fluid_per_velocity;
  last_fluid_per_velocity_ = f.fluid_per_velocity;
  last_forcing_ = (integrals.fluid - f.elastic) / f.mass;
  return r1;
}

void Simulation::save_last_good_state(long step, double t_previous, const riis::ValveState& before) {
  // Step n failed: x_prev_ holds x^{n-1}, `before` the valve of step n-1 with its own
  // velocity (the implicit step restarts from both).
  std::swap(x_, x_prev_);
  auto s = checkpoint_state();
  s.step = step - 1;
  s.t = t_previous;
  s.c = before.c;
  s.dc_dt = before.dc_dt;
  s.c_previous = before.c_previous;
  io::write_checkpoint(comm_, output_->folder() + "/checkpoint", local_, x_, s, history_vectors());
  std::swap(x_, x_prev_);
}

void Simulation::check_solution(long step, double t, const riis::ValveState& before) {
  // A collective decision: every rank learns the worst value and where it is, so all
  // ranks stop together and nobody waits in a collective call.
  const PetscScalar* x = nullptr;
  PULMO_PETSC(VecGetArrayRead(x_, &x));
  struct {
    double value;
    int rank;
  } mine{0.0, local_.rank}, worst{0, 0};
  LocalIndex where = 0;
  for (LocalIndex l = 0; l < local_.n_owned; ++l) {
    const Vec3 u(x[4 * l], x[4 * l + 1], x[4 * l + 2]);
    double m = u.norm();
    if (!std::isfinite(m) || !std::isfinite(x[4 * l + 3])) m = std::numeric_limits<double>::infinity();
    if (m > mine.value) {
      mine.value = m;
      where = l;
    }
  }
  PULMO_PETSC(VecRestoreArrayRead(x_, &x));
  MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm_);
  max_velocity_ = worst.value;
  const double bound = prm_.get_real("output/max velocity");
  if (worst.value <= bound) return;
  double loc[3] = {0, 0, 0};
  if (local_.rank == worst.rank && local_.n_owned > 0)
    for (int d = 0; d < 3; ++d) loc[d] = local_.points[where][d];
  MPI_Bcast(loc, 3, MPI_DOUBLE, worst.rank, comm_);
  save_last_good_state(step, t - dt_, before);
  throw NumericalError(fmt::format("step {} (t = {:.6g} s): {} at x = ({:.4g}, {:.4g}, {:.4g}) m (bound 'output/max "
                                   "velocity' = {} m/s); the last good state (step {}) is in {}/checkpoint",
                                   step, t, std::isfinite(worst.value) ? fmt::format("|u| = {:.4g} m/s", worst.value)
                                                                       : std::string("NaN or Inf in the solution"),
                                   loc[0], loc[1], loc[2], bound, step - 1, output_->folder()));
}

io::CheckpointState Simulation::checkpoint_state() const {
  io::CheckpointState s;
  s.t = t_;
  s.dt = dt_;
  s.t0 = t0_;
  s.step = step_;
  s.c = valve_.c;
  s.dc_dt = valve_.dc_dt;
  s.c_previous = valve_.c_previous;
  s.outputs_written = outputs_written_;
  s.n_nodes = mesh_.n_nodes();
  s.n_cells = mesh_.n_cells();
  for (const auto& [tag, pc] : capacitor_) s.outlet_capacitors.push_back(pc);
  if (circulation_) s.circulation = circulation_->checkpoint();
  s.time_steps = stepper_->history();
  s.time_control = {stepper_->proposal(), dc_dt_before_};
  return s;
}

std::vector<Vec> Simulation::history_vectors() const {
  return std::vector<Vec>(x_back_.begin(), x_back_.begin() + back_count_);
}

void Simulation::write_outputs(long step, double t) {
  std::vector<double> phi, delta;
  const bool valves = !band_->empty();
  if (valves && prm_.get_bool("output/level set")) band_->node_fields(phi, delta);
  output_->write_fields(step, t, x_, phi, delta);
  if (!valve_files_.empty())
    output_->write_valves(step, valve_files_, motion_->geometric_opening(valve_.c), motion_->surface_present(valve_.c));
  ++outputs_written_;
}

bool Simulation::preconditioner_due(long n, int last_iterations) const {
  if (pc_.force || n - pc_.built_step >= prm_.get_int("linear solver/preconditioner rebuild every")) return true;
  if (last_iterations > prm_.get_real("linear solver/preconditioner rebuild growth") * pc_.iterations) return true;
  // The mass term rho a0 / dt dominates the velocity block: a changed step is a changed matrix.
  const double mass = coefficients_.mass_factor / dt_;
  if (std::abs(std::log(mass / pc_.mass)) > std::log1p(prm_.get_real("linear solver/preconditioner rebuild dt change")))
    return true;
  if (band_->empty()) return false;
  return motion_->surface_present(valve_.c) != pc_.present ||
         std::abs(motion_->geometric_opening(valve_.c) - pc_.opening) >
             prm_.get_real("linear solver/preconditioner rebuild opening change");
}

void Simulation::preconditioner_built(long n, int iterations) {
  pc_.force = false;
  pc_.built_step = n;
  pc_.iterations = std::max(1, iterations);
  pc_.mass = coefficients_.mass_factor / dt_;
  pc_.opening = motion_->geometric_opening(valve_.c);
  pc_.present = motion_->surface_present(valve_.c);
}

std::vector<double> Simulation::solution() const { return io::gather_solution(comm_, local_, x_); }

Simulation::RunSettings Simulation::run_settings() const {
  RunSettings r;
  r.every = prm_.get_int("output/every");
  r.checkpoint_every = prm_.get_int("output/checkpoint every");
  r.fail_on_its = prm_.get_bool("linear solver/fail on no convergence");
  r.extrapolate = prm_.get_bool("linear solver/extrapolated initial guess");
  r.full_fsi = motion_->needs_integrals();
  r.implicit = motion_->implicit_coupling();
  return r;
}

std::vector<std::string> Simulation::monitor_columns(const RunSettings& run) const {
  // Monitor columns (pipeline/README.md).
  std::vector<std::string> columns = {"t", "dt", "c", "dc_dt"};
  for (const auto& b : bcs_->boundaries()) columns.push_back("Q_" + b.name);
  for (const auto& b : bcs_->boundaries()) columns.push_back("p_" + b.name);
  for (const auto& b : bcs_->boundaries())
    if (b.kind == bc::Kind::pressure && b.tag != upstream_tag_) columns.push_back("share_" + b.name);
  for (const auto& [tag, pc] : capacitor_) columns.push_back("pC_" + bcs_->boundary(tag).name);
  columns.push_back("u_max");
  columns.push_back("dp_in_out");
  for (const char* c : {"krylov_its", "converged", "step_s", "assembly_s", "level_set_s", "pc_setup_s", "solve_s",
                        "output_s", "step_error"})
    columns.push_back(c);
  if (circulation_)
    for (const auto& c : circulation_->monitor_columns()) columns.push_back(c);
  if (run.full_fsi)
    for (const char* c : {"ode_fluid", "ode_elastic", "ode_mass", "ode_rhs", "ode_dF_dv", "x1_its"}) columns.push_back(c);
  return columns;
}

void Simulation::advance_valve(const RunSettings& run, const riis::ValveState& before, double t_prev,
                               riis::ValveIntegrals& integrals, RunTotals& totals) {
  if (run.implicit) {
    // c^n from c'^{n-1} (and c'' with BDF2); c'^n with the fluid solve of step n
    // (couple_valve_velocity).
    valve_.c_previous = before.c;
    const double acceleration =
        valve_second_order(before) ? (before.dc_dt - dc_dt_before_) / stepper_->history().back() : 0.0;
    valve_.c = valve::implicit_valve_position({before.c, before.dc_dt}, dt_, acceleration);
    valve_.dc_dt = 0;
    return;
  }
  if (run.full_fsi) {
    const double t_ode = MPI_Wtime();
    integrals = valve_integrals(x_);
    totals.valve_ode_s += MPI_Wtime() - t_ode;  // the Full FSI extra cost (bench)
  }
  valve_ = motion_->advance(valve_, t_prev, dt_, integrals);
  last_forcing_ = motion_->last_forcing();
}

solve::LinearSolver::Result Simulation::solve_fluid(const RunSettings& run, long n, double t,
                                                   const riis::ValveState& before, riis::ValveIntegrals& integrals,
                                                   StepTimes& st, RunTotals& totals) {
  PULMO_PETSC(VecCopy(x_, x_prev_));
  prepare_bdf(step_order_);
  if (run.extrapolate && have_older_) {
    // The line through the last two solutions, at this step's end: x^{n-1} + r (x^{n-1} -
    // x^{n-2}) with r = dt_n / dt_{n-1} (2 x^{n-1} - x^{n-2} at a fixed step, bitwise).
    const double r = stepper_->history().empty() ? 1.0 : dt_ / stepper_->history().back();
    PULMO_PETSC(VecAXPBY(x_, -r, 1.0 + r, x_older_));
    // Implicit coupling: this solve is x0 (c' = 0 on the leaflets) and x = x0 + c' x1, so
    // x0 starts from the line less the valve's share at the line's c' (with the last accepted
    // x1): without it the start is off by c' x1, a few percent of x, and a moving step took
    // five times the still step's iterations (26 against 5; 16 with it).
    if (run.implicit && x1_steps_ > 0 && before.dc_dt != 0) {
      const double dc_dt_line = before.dc_dt + r * (before.dc_dt - dc_dt_before_);
      PULMO_PETSC(VecAXPY(x_, -dc_dt_line, x1_back_[0]));
    }
    if (run.implicit) start_x1(r);
  }
  const double t1 = MPI_Wtime();
  auto sources = outlet_explicit_pressures();
  if (circulation_) {
    const auto terms = circulation_->prepare(t - dt_);
    for (const auto& [tag, p] : terms.pressure) sources[tag] += p;
    system_->set_column_resistances(terms.resistance);
  }
  system_->set_outlet_pressures(sources);
  const riis::ValveBand* band = band_->empty() ? nullptr : band_.get();
  system_->assemble(t, step_convecting_, coefficients_, band, x_, step_history_);
  solver_->set_step_state(step_convecting_, coefficients_, band);
  st.assembly = MPI_Wtime() - t1;
  auto r = solver_->solve(system_->op(), system_->matrix(), system_->rhs(), x_, preconditioner_due(n, totals.last_its));
  st.setup = r.setup_s;
  st.solve = r.solve_s;
  if (!r.converged) r = retry_solve(n, t, r, st, totals);
  if (run.implicit && accepted(run, r)) {
    const double t_ode = MPI_Wtime(), assembly_before = st.assembly;
    const auto r1 = couple_valve_velocity(before, integrals, st.assembly);
    last_x1_iterations_ = r1.iterations;
    totals.valve_ode_s += MPI_Wtime() - t_ode - r1.solve_s - r1.setup_s - (st.assembly - assembly_before);
    st.solve += r1.solve_s + r1.setup_s;
    if (!accepted(run, r1)) {
      r.converged = false;
      r.reason = "the valve-velocity solve x1: " + r1.reason;
    } else if (!r1.converged) {
      log::warning("step {} (t = {:.6g} s): the valve-velocity solve x1 stopped at its iteration limit ({} "
                   "iterations)",
                   n, t, r1.iterations);
    }
  }
  totals.last_its = r.iterations;
  if (r.preconditioner_rebuilt) {
    preconditioner_built(n, r.iterations);
    ++totals.pc_builds;
  }
  return r;
}

// A solve that stopped short is tried once more from x^n with a freshly built
// preconditioner (a stale one is the common cause); the step's times include both.
solve::LinearSolver::Result Simulation::retry_solve(long n, double t, const solve::LinearSolver::Result& first,
                                                    StepTimes& st, RunTotals& totals) {
  log::warning("step {} (t = {:.6g} s): GMRES did not converge ({} after {} iterations); rebuilding the "
               "preconditioner and solving again from the previous step's solution",
               n, t, first.reason, first.iterations);
  PULMO_PETSC(VecCopy(x_prev_, x_));
  auto r = solver_->solve(system_->op(), system_->matrix(), system_->rhs(), x_, true);
  st.setup += r.setup_s;
  st.solve += r.solve_s;
  r.iterations += first.iterations;
  ++totals.retried_steps;
  return r;
}

bool Simulation::accepted(const RunSettings& run, const solve::LinearSolver::Result& r) {
  // With 'fail on no convergence' = false a step stopped at the iteration limit is accepted
  // (a warning, counted in summary.json's unconverged_steps): the valve couples on every
  // accepted step.
  return r.converged || (!run.fail_on_its && r.reason == "DIVERGED_ITS");
}

std::string Simulation::likely_divergence_cause() const {
  // Inflow through a traction boundary with nothing against the kinetic energy it brings in
  // (thesis 2.5.1, model-notes 5): the formulation itself, not the solver, goes unstable.
  std::string cause;
  for (const auto& [tag, m] : last_measures_) {
    if (!bcs_->is_neumann(tag) || m.area <= 0 || m.inflow_area <= 0.05 * m.area) continue;
    const auto ft = bcs_->face_treatment(tag);
    if (ft.total_pressure || (ft.backflow_beta > 0 && !ft.tangential_only)) continue;
    cause += fmt::format("{}inflow through the traction boundary '{}' ({:.0f} % of its area) with {}",
                         cause.empty() ? "" : "; ", bcs_->boundary(tag).name, 100 * m.inflow_area / m.area,
                         ft.tangential_only ? "only its tangential velocity stabilised"
                                            : "no backflow stabilisation ('boundary conditions/backflow beta' = 0)");
  }
  if (!cause.empty())
    return "likely cause: " + cause +
           "; for a pressure inlet set 'boundary conditions/inlet treatment' = tangential (or backflow, the "
           "thesis's), elsewhere a backflow beta > 0";
  return "likely causes: a time step too large for the flow, or a mesh or valve the solver cannot resolve; the "
         "monitor's krylov_its column shows when the solves began to slow";
}

void Simulation::check_convergence(const RunSettings& run, const solve::LinearSolver::Result& r, long n, double t,
                                   double t_prev, const riis::ValveState& before, RunTotals& totals) {
  if (r.converged) return;
  if (!accepted(run, r)) {
    save_last_good_state(n, t_prev, before);
    throw NumericalError(fmt::format("step {} (t = {:.6g} s): GMRES did not converge ({} after {} iterations, the "
                                     "preconditioner rebuilt and the solve retried); the last good state (step {}) is "
                                     "in {}/checkpoint; {}",
                                     n, t, r.reason, r.iterations, n - 1, output_->folder(), likely_divergence_cause()));
  }
  ++totals.unconverged_steps;
  log::warning("step {} (t = {:.6g} s): GMRES stopped at its iteration limit ({} iterations) and the step is accepted "
               "('linear solver/fail on no convergence' = false; {} such steps so far)",
               n, t, r.iterations, totals.unconverged_steps);
}

std::map<int, assembly::FluidSystem::BoundaryMeasures> Simulation::measure_boundaries(RunTotals& totals) {
  const auto measures = system_->measure_boundaries(x_);
  last_measures_ = measures;
  if (upstream_tag_ >= 0) {
    double down = 0, area = 0;
    for (const auto& [tag, m] : measures)
      if (tag != upstream_tag_ && !(bcs_->boundary(tag).kind == bc::Kind::wall)) {
        down += m.mean_pressure * m.area;
        area += m.area;
      }
    totals.last_jump = measures.at(upstream_tag_).mean_pressure - (area > 0 ? down / area : 0.0);
  }
  for (const auto& b : bcs_->boundaries()) {
    auto& j = totals.last_boundaries[b.name];
    j = {{"flow_rate", measures.at(b.tag).flow_rate},
         {"mean_pressure", measures.at(b.tag).mean_pressure},
         {"inflow_area_fraction", measures.at(b.tag).inflow_area / std::max(measures.at(b.tag).area, 1e-300)}};
    if (b.kind == bc::Kind::pressure && b.tag != upstream_tag_) j["inflow_share"] = inflow_share(measures, b.tag);
    if (b.outlet.kind == bc::OutletModel::Kind::resistance) j["model"] = {{"kind", "resistance"}, {"R", b.outlet.r}};
    if (b.outlet.kind == bc::OutletModel::Kind::rcr)
      j["model"] = {{"kind", "rcr"}, {"Rp", b.outlet.r_p}, {"C", b.outlet.c}, {"Rd", b.outlet.r_d},
                    {"capacitor_pressure", capacitor_.at(b.tag)}};
  }
  return measures;
}

double Simulation::inflow_share(const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures,
                                int tag) const {
  const double inflow = upstream_tag_ >= 0 ? -measures.at(upstream_tag_).flow_rate : 0.0;
  return inflow != 0 ? measures.at(tag).flow_rate / inflow : 0.0;
}

std::map<int, double> Simulation::outlet_explicit_pressures() const {
  std::map<int, double> p;
  for (const auto& [tag, pc] : capacitor_) p[tag] = bcs_->boundary(tag).outlet.explicit_pressure(dt_, pc);
  return p;
}

void Simulation::advance_outlets(const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures) {
  // The same BDF1 step as the fluid's, with the flow the implicit term saw (the accepted Q^n).
  for (auto& [tag, pc] : capacitor_) pc = bcs_->boundary(tag).outlet.capacitor_pressure(dt_, pc, measures.at(tag).flow_rate);
}

void Simulation::write_step_outputs(const RunSettings& run, long n, double t_prev, double t) {
  const bool last = is_last_step(n, t);
  if (output_due(n, t_prev, t, run) || last) write_outputs(n, t);
  if (n % run.checkpoint_every == 0 || last) {
    io::write_checkpoint(comm_, output_->folder() + "/checkpoint", local_, x_, checkpoint_state(), history_vectors());
    pc_.force = true;  // a run restarted from here builds its preconditioner afresh: so do we
    have_older_ = false;  // and has no x^(n-1) for its first initial guess: nor do we
    if (x1_) PULMO_PETSC(VecSet(x1_, 0.0));  // nor the previous x1 (implicit coupling)
    x1_steps_ = 0;
  }
}

void Simulation::write_monitor_row(const RunSettings& run, const std::vector<std::string>& columns, double t,
                                   const std::map<int, assembly::FluidSystem::BoundaryMeasures>& measures,
                                   const solve::LinearSolver::Result& r, const StepTimes& st,
                                   const riis::ValveIntegrals& integrals) {
  std::vector<double> row = {t, dt_, valve_.c, valve_.dc_dt};
  for (const auto& b : bcs_->boundaries()) row.push_back(measures.at(b.tag).flow_rate);
  for (const auto& b : bcs_->boundaries()) row.push_back(measures.at(b.tag).mean_pressure);
  for (const auto& b : bcs_->boundaries())
    if (b.kind == bc::Kind::pressure && b.tag != upstream_tag_) row.push_back(inflow_share(measures, b.tag));
  for (const auto& [tag, pc] : capacitor_) row.push_back(pc);
  row.push_back(max_velocity_);
  row.push_back(series_.jump.back());
  row.insert(row.end(), {static_cast<double>(r.iterations), r.converged ? 1.0 : 0.0, st.total, st.assembly,
                         st.level_set, st.setup, st.solve, st.output, last_error_});
  if (circulation_) {
    const auto zero_d = circulation_->monitor_values(t);
    row.insert(row.end(), zero_d.begin(), zero_d.end());
  }
  if (run.full_fsi)
    row.insert(row.end(), {integrals.fluid, prm_.get_real("valve/elasticity") * integrals.elastic, integrals.mass,
                           last_forcing_, last_fluid_per_velocity_, static_cast<double>(last_x1_iterations_)});  // ode_elastic = gamma E [N] (pipeline/README.md)
  output_->monitor_row(columns, row);
}

void Simulation::RunTotals::add(const StepTimes& st, int iterations) {
  time.assembly += st.assembly;
  time.level_set += st.level_set;
  time.setup += st.setup;
  time.solve += st.solve;
  time.output += st.output;
  time.total += st.total;
  iterations_sum += iterations;
  iterations_max = std::max(iterations_max, iterations);
  ++steps_done;
}

void Simulation::run_step(const RunSettings& run, const std::vector<std::string>& columns, RunTotals& totals) {
  const double step_start = MPI_Wtime();
  StepTimes st;
  const long n = step_ + 1;
  const double t_prev = t_;
  const riis::ValveState before = valve_;
  riis::ValveIntegrals integrals;
  solve::LinearSolver::Result r;
  StepChoice choice;
  double error = 0;
  for (;;) {  // adaptive: until a step is accepted
    choice = choose_step(n, t_prev);
    dt_ = choice.step.dt;
    step_order_ = choice.order;
    // Algorithm 1, steps 1-2.
    valve_ = before;
    integrals = {};
    advance_valve(run, before, t_prev, integrals, totals);
    if (const std::string why = valve_rejection(before); !why.empty()) {
      reject_step(why, std::numeric_limits<double>::infinity(), totals, dt_);
      continue;
    }
    // Step 3: move the surface, update the level set.
    double t1 = MPI_Wtime();
    if (band_->update(motion_->geometric_opening(valve_.c), motion_->surface_present(valve_.c),
                      motion_->leaflet_velocity_scale() * valve_.dc_dt))
      ++totals.level_set_updates;
    st.level_set += MPI_Wtime() - t1;
    // Step 4: assemble and solve.
    r = solve_fluid(run, n, choice.t, before, integrals, st, totals);
    error = stepper_->control().adaptive ? step_error(choice.order) : 0.0;
    const std::string why = rejection(before, r, error);
    if (why.empty()) break;
    PULMO_PETSC(VecCopy(x_prev_, x_));
    reject_step(why, r.converged ? error : std::numeric_limits<double>::infinity(), totals,
                valve_left_bound(before) ? prm_.get_real("time/valve event step") : dt_);
  }
  const double t = choice.t;
  step_ = n;
  t_ = t;
  // Step 5: checks (collective), monitor, outputs.
  check_solution(n, t, before);
  check_convergence(run, r, n, t, t_prev, before, totals);
  stepper_->accepted(choice.step, error, choice.order);
  last_error_ = error;
  dc_dt_before_ = before.dc_dt;
  accept_history();
  if (run.implicit) accept_x1();
  // x^{n-1} for the next step's initial guess, once the step is accepted (a rejected
  // attempt's retry extrapolates from the same two solutions as the attempt).
  if (run.extrapolate) PULMO_PETSC(VecCopy(x_prev_, x_older_));
  have_older_ = run.extrapolate;
  totals.dt_smallest = totals.steps_done ? std::min(totals.dt_smallest, dt_) : dt_;
  totals.dt_largest = std::max(totals.dt_largest, dt_);
  double t1 = MPI_Wtime();
  const auto measures = measure_boundaries(totals);
  advance_outlets(measures);
  if (circulation_) advance_circulation(t_prev, measures);
  series_.t.push_back(t);
  series_.c.push_back(valve_.c);
  series_.jump.push_back(totals.last_jump);
  write_step_outputs(run, n, t_prev, t);
  st.output = MPI_Wtime() - t1;
  st.total = MPI_Wtime() - step_start;
  write_monitor_row(run, columns, t, measures, r, st, integrals);
  totals.add(st, r.iterations);
}

Simulation::StepChoice Simulation::choose_step(long n, double t_prev) const {
  StepChoice c;
  const bool adaptive = stepper_->control().adaptive;
  c.step = stepper_->next_step(t_prev, adaptive ? step_limit(t_prev) : 0.0, adaptive ? landing_targets(t_prev)
                                                                                      : std::vector<double>{});
  c.t = !adaptive ? t0_ + n * c.step.dt : c.step.target >= 0 ? c.step.target : t_prev + c.step.dt;
  if (adaptive) c.step.dt = c.t - t_prev;  // the step that lands exactly
  c.order = stepper_->control().order == 2 && back_count_ >= 1 ? 2 : 1;
  return c;
}

double Simulation::valve_step_change() const {
  return 1.0 / static_cast<double>(prm_.get_int("time/steps per valve motion"));
}

double Simulation::step_limit(double t) const {
  const StepControl& control = stepper_->control();
  double limit = std::numeric_limits<double>::infinity();
  const double dc_max = valve_step_change();
  // The probes below look no further than the end: the step lands there anyway, and a
  // bc.csv or opening table need cover no more than the run (a probe past a table that
  // ends at the end time stopped a beat run).
  const double remaining = t_end_ - t;
  // The valve: |dc| <= 1/N per step, from c' and c'' (Full FSI) or from c(t) itself (table).
  if (motion_->mode() == riis::ValveMotion::Mode::full_fsi) {
    const double speed = std::abs(valve_.dc_dt);
    const double dt_last = stepper_->history().empty() ? control.dt : stepper_->history().back();
    const double acceleration = std::abs(valve_.dc_dt - dc_dt_before_) / dt_last;
    if (speed > 0) limit = std::min(limit, dc_max / speed);
    if (acceleration > 0) limit = std::min(limit, std::sqrt(2 * dc_max / acceleration));
  } else if (motion_->mode() == riis::ValveMotion::Mode::table) {
    double dt = std::min({stepper_->proposal(), control.dt_max, remaining});
    while (dt > control.dt_min && std::abs(motion_->prescribed(t + dt) - motion_->prescribed(t)) > dc_max) dt *= 0.5;
    limit = std::min(limit, dt);
  }
  limit = std::min(limit, courant_limit());
  // The boundary data: each signal changes by at most the given fraction of its range.
  const double fraction = prm_.get_real("time/boundary change per step");
  double dt = std::min({stepper_->proposal(), control.dt_max, limit, remaining});
  while (dt > control.dt_min && bcs_->signal_change(t, t + dt) > fraction) dt *= 0.7;
  return std::min(limit, dt);
}

double Simulation::courant_limit() const {
  const double courant = stepper_->control().courant_number;
  if (courant <= 0) return std::numeric_limits<double>::infinity();
  const PetscScalar* x = nullptr;
  PULMO_PETSC(VecGetArrayRead(x_, &x));
  double rate = 0;  // max |u_i| / h_i [1/s]
  for (LocalIndex l = 0; l < local_.n_owned; ++l)
    rate = std::max(rate, Vec3(x[4 * l], x[4 * l + 1], x[4 * l + 2]).norm() / node_edge_[l]);
  PULMO_PETSC(VecRestoreArrayRead(x_, &x));
  rate = allreduce(comm_, rate, MPI_MAX);
  return rate > 0 ? courant / rate : std::numeric_limits<double>::infinity();
}

std::vector<double> Simulation::landing_targets(double t) const {
  std::vector<double> targets = motion_->instants();
  // An instantaneous jump happens in the step that ends on its instant: that step is at
  // most 'valve event step' long, so that the event's start (the last sample at the bound,
  // pipeline/valve_events.hpp) is placed to that accuracy.
  if (motion_->mode() == riis::ValveMotion::Mode::instantaneous)
    for (double instant : motion_->instants()) targets.push_back(instant - prm_.get_real("time/valve event step"));
  const double interval = prm_.get_real("output/interval");
  if (interval > 0) targets.push_back(t0_ + (std::floor((t - t0_) / interval + 1e-9) + 1) * interval);
  targets.push_back(t_end_);
  std::sort(targets.begin(), targets.end());
  std::vector<double> after;
  for (double target : targets)
    if (target > t && target <= t_end_) after.push_back(target);
  return after;
}

void Simulation::prepare_bdf(int order) {
  coefficients_.dt = dt_;
  if (order == 1) {
    coefficients_.mass_factor = 1;
    step_convecting_ = x_prev_;
    step_history_ = nullptr;
    return;
  }
  const BdfCoefficients a = bdf_coefficients(2, dt_, stepper_->history().back());
  coefficients_.mass_factor = a.a0;
  PULMO_PETSC(VecCopy(x_prev_, x_convecting_));
  PULMO_PETSC(VecAXPBY(x_convecting_, a.w2, a.w1, x_back_[0]));  // w1 u^{n-1} + w2 u^{n-2}
  PULMO_PETSC(VecCopy(x_prev_, x_history_));
  PULMO_PETSC(VecAXPBY(x_history_, -a.a2, -a.a1, x_back_[0]));  // -(a1 u^{n-1} + a2 u^{n-2})
  step_convecting_ = x_convecting_;
  step_history_ = x_history_;
}

double Simulation::step_error(int order) const {
  // The predictor needs order + 1 earlier solutions: u^{n-1} and back_count_ more.
  if (back_count_ < order) return 0.0;
  std::vector<double> steps = {dt_};
  const auto& history = stepper_->history();
  for (int k = 0; k < order; ++k) steps.push_back(history[history.size() - 1 - k]);
  const ErrorEstimator e = error_estimator(order, steps);
  const std::array<Vec, 3> past = {x_prev_, x_back_[0], x_back_[1]};
  const PetscScalar* x = nullptr;
  std::array<const PetscScalar*, 3> p{};
  PULMO_PETSC(VecGetArrayRead(x_, &x));
  for (int j = 0; j <= order; ++j) PULMO_PETSC(VecGetArrayRead(past[j], &p[j]));
  // The root mean square of e over the velocity dofs (CVODE's norm): a maximum would be
  // ruled by the few nodes the moving leaflets sweep, where the velocity is not smooth in
  // time at a fixed node (their resolution is the valve limit's, step_limit).
  double sums[2] = {0, 0}, largest = 0;  // sum of e^2, count; max |u|
  for (LocalIndex l = 0; l < local_.n_owned; ++l)
    for (int c = 0; c < 3; ++c) {
      const PetscInt i = 4 * l + c;
      double predicted = 0;
      for (int j = 0; j <= order; ++j) predicted += e.weights[j] * p[j][i];
      const double err = e.factor * (x[i] - predicted);
      sums[0] += err * err;
      sums[1] += 1;
      largest = std::max(largest, std::abs(x[i]));
    }
  for (int j = 0; j <= order; ++j) PULMO_PETSC(VecRestoreArrayRead(past[j], &p[j]));
  PULMO_PETSC(VecRestoreArrayRead(x_, &x));
  double total[2];
  MPI_Allreduce(sums, total, 2, MPI_DOUBLE, MPI_SUM, comm_);
  largest = allreduce(comm_, largest, MPI_MAX);
  const double rms = std::sqrt(total[0] / std::max(total[1], 1.0));
  return std::isfinite(rms) ? stepper_->error_norm(rms, largest) : std::numeric_limits<double>::infinity();
}

bool Simulation::may_reject() const {
  const StepControl& control = stepper_->control();
  return control.adaptive && dt_ > control.dt_min * (1 + 1e-9);
}

std::string Simulation::valve_rejection(const riis::ValveState& before) const {
  // Full FSI: c^n comes before the solve; a step that moved the valve more than twice the
  // limit is shortened before it costs a solve.
  const double dc_max = valve_step_change();
  if (!may_reject() || motion_->mode() != riis::ValveMotion::Mode::full_fsi ||
      std::abs(valve_.c - before.c) <= 2 * dc_max)
    return "";
  return fmt::format("the valve moved by {:.3g} (limit 2 / 'time/steps per valve motion')", std::abs(valve_.c - before.c));
}

std::string Simulation::rejection(const riis::ValveState& before, const solve::LinearSolver::Result& r,
                                  double error) const {
  if (!may_reject()) return "";
  if (!r.converged) return fmt::format("GMRES did not converge ({} after {} iterations)", r.reason, r.iterations);
  if (!(error <= 1)) return fmt::format("local error {:.3g} x the tolerance", error);
  if (valve_left_bound(before) && dt_ > prm_.get_real("time/valve event step") * (1 + 1e-9))
    return "the valve left its bound in this step (longer than 'time/valve event step')";
  return "";
}

bool Simulation::valve_left_bound(const riis::ValveState& before) const {
  // Full FSI (the prescribed motions land on their instants): the valve rested at 0 or 1
  // and moves off it after the step, in c or (implicit coupling) in c'.
  if (motion_->mode() != riis::ValveMotion::Mode::full_fsi) return false;
  constexpr double tol = 1e-6;  // the event detector's (pipeline/valve_events.hpp)
  const bool closed = before.c <= tol && before.dc_dt <= 0, open = before.c >= 1 - tol && before.dc_dt >= 0;
  return (closed && (valve_.c > tol || valve_.dc_dt > 0)) || (open && (valve_.c < 1 - tol || valve_.dc_dt < 0));
}

void Simulation::reject_step(const std::string& why, double error, RunTotals& totals, double cap) {
  ++totals.rejected_steps;
  stepper_->rejected(dt_, error, step_order_, cap);
  log::verbose("step {} (t = {:.6g} s, dt = {:.3g} s) rejected: {}; retried with dt = {:.3g} s", step_ + 1, t_ + dt_,
             dt_, why, stepper_->proposal());
}

int Simulation::history_needed() const {
  const StepControl& control = stepper_->control();
  return control.adaptive ? control.order : control.order - 1;
}

void Simulation::accept_history() {
  // u^{n-1} becomes u^{n-2} of the next step; u^{n-2} its u^{n-3}.
  const int needed = history_needed();
  if (needed == 0) return;
  if (needed == 2) std::swap(x_back_[0], x_back_[1]);
  PULMO_PETSC(VecCopy(x_prev_, x_back_[0]));
  back_count_ = std::min(back_count_ + 1, needed);
}

void Simulation::accept_x1() {
  if (!x1_solved_) {
    x1_steps_ = 0;  // the valve stood still: the next motion starts from the last x1 as it is
    return;
  }
  std::swap(x1_back_[0], x1_back_[1]);
  PULMO_PETSC(VecCopy(x1_, x1_back_[0]));
  x1_steps_ = std::min(x1_steps_ + 1, 2);
}

void Simulation::start_x1(double r) {
  // x1 moves with the leaflets' band: the line through the last two accepted x1 at this
  // step's end (x's ratio r) starts GMRES closer than the last x1 alone (a rejected
  // attempt's retry starts from the same guess).
  if (x1_steps_ == 0) return;
  PULMO_PETSC(VecCopy(x1_back_[0], x1_));
  if (x1_steps_ == 2) PULMO_PETSC(VecAXPBY(x1_, -r, 1.0 + r, x1_back_[1]));
}

bool Simulation::finished() const {
  return stepper_->control().adaptive ? is_last_step(step_, t_) : step_ >= n_steps_;
}

bool Simulation::is_last_step(long n, double t) const {
  return stepper_->control().adaptive ? t >= t_end_ - 1e-9 * stepper_->control().dt_min : n == n_steps_;
}

bool Simulation::output_due(long n, double t_prev, double t, const RunSettings& run) const {
  // 'output/interval': the first step at or past each t0 + k interval (adaptive steps land
  // on them); else every K steps.
  const double interval = prm_.get_real("output/interval");
  if (interval <= 0) return n % run.every == 0;
  const auto index = [&](double time) { return std::floor((time - t0_) / interval + 1e-9); };
  return index(t) > index(t_prev);
}

nlohmann::json Simulation::summary_json(const RunSettings& run, const RunTotals& totals, double wall) const {
  // Valve events (pipeline/README.md, summary.json) from the whole c(t), by the tested detector.
  const nlohmann::json events = band_->empty() ? nlohmann::json::array()
                                               : valve_events_json(detect_valve_events(
                                                     series_.t, series_.c, series_.jump, 1e-6, "pulmo-fsi's c(t)"));
  MatInfo matrix_info;
  PULMO_PETSC(MatGetInfo(system_->matrix(), MAT_GLOBAL_SUM, &matrix_info));
  const double per = totals.steps_done > 0 ? 1.0 / totals.steps_done : 0.0;
  const StepTimes& total = totals.time;
  nlohmann::json summary = {{"unit", "SI"},
                            {"steps", step_},
                            {"steps_this_run", totals.steps_done},
                            {"final_time", t_},
                            {"wall_time_s", wall},
                            {"ranks", local_.size},
                            {"cells", mesh_.n_cells()},
                            {"nodes", mesh_.n_nodes()},
                            {"unknowns", 4 * mesh_.n_nodes()},
                            {"valve_events", events},
                            {"boundaries", totals.last_boundaries},
                            {"krylov_its_mean", static_cast<double>(totals.iterations_sum) * per},
                            {"krylov_its_max", totals.iterations_max},
                            {"unconverged_steps", totals.unconverged_steps},
                            {"retried_steps", totals.retried_steps},
                            {"level_set_updates", totals.level_set_updates},
                            {"preconditioner_builds", totals.pc_builds},
                            {"matrix_nonzeros", static_cast<double>(matrix_info.nz_used)},
                            {"mean_step_s",
                             {{"total", total.total * per},
                              {"assembly", total.assembly * per},
                              {"level_set", total.level_set * per},
                              {"pc_setup", total.setup * per},
                              {"solve", total.solve * per},
                              {"output", total.output * per}}}};
  const StepControl& control = stepper_->control();
  summary["time_stepping"] = {{"scheme", control.order == 2 ? "bdf2" : "bdf1"},
                              {"adaptive", control.adaptive},
                              {"rejected_steps", totals.rejected_steps},
                              {"dt_smallest", totals.dt_smallest},
                              {"dt_largest", totals.dt_largest},
                              {"dt_mean", totals.steps_done > 0 ? (t_ - t_start_of_run_) * per : 0.0}};
  if (run.full_fsi) summary["mean_step_s"]["valve_ode"] = totals.valve_ode_s * per;
  if (run.full_fsi) summary["initial_curvature_term"] = initial_curvature_;
  summary["circulation"] = circulation_ ? circulation_->summary() : nlohmann::json{{"coupling", "one-way"}};
  return summary;
}

nlohmann::json Simulation::run() {
  const double wall_start = MPI_Wtime();
  const RunSettings settings = run_settings();
  const auto columns = monitor_columns(settings);
  if (!restarted_) write_outputs(0, t_);
  RunTotals totals;
  std::unique_ptr<log::Progress> progress;
  // Adaptive runs count simulated microseconds: their number of steps is not known ahead.
  const bool adaptive = stepper_->control().adaptive;
  const auto microseconds = [](double s) { return std::lround(s * 1e6); };
  t_start_of_run_ = t_;
  if (prm_.get_bool("output/progress"))
    progress = adaptive ? std::make_unique<log::Progress>("simulated microseconds", microseconds(t_end_ - t_))
                        : std::make_unique<log::Progress>("time steps", n_steps_ - step_);
  while (!finished()) {
    run_step(settings, columns, totals);
    if (progress) adaptive ? progress->set(microseconds(t_ - t_start_of_run_)) : progress->step();
  }
  if (progress) progress->finish();
  const double wall = MPI_Wtime() - wall_start;
  const nlohmann::json summary = summary_json(settings, totals, wall);
  output_->write_summary(summary);
  const double per = totals.steps_done > 0 ? 1.0 / totals.steps_done : 0.0;
  log::info("pulmo-fsi: {} steps to t = {:.6g} s in {:.1f} s ({:.3f} s/step, {:.1f} GMRES iterations/step)",
            totals.steps_done, t_, wall, totals.time.total * per, static_cast<double>(totals.iterations_sum) * per);
  return summary;
}

}  // namespace pulmo::fsi::time
