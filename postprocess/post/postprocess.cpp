#include "postprocess/post/postprocess.hpp"

#include <unistd.h>

#include <algorithm>
#include <optional>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <vtkAppendPolyData.h>
#include <vtkContourFilter.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"
#include "pipeline/params.hpp"
#include "pipeline/table.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"
#include "pipeline/xdmf.hpp"
#include "postprocess/post/boundary.hpp"
#include "postprocess/post/kinematics.hpp"
#include "postprocess/post/landmarks.hpp"
#include "postprocess/post/plots.hpp"
#include "postprocess/post/probes.hpp"
#include "postprocess/post/render.hpp"
#include "postprocess/post/report.hpp"
#include "postprocess/post/run_folder.hpp"
#include "postprocess/post/valve_band.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace pulmo::post {

void declare_post_parameters(Parameters& p) {
  p.real_list("steps/interval", "", "s", "first and last time of the output steps to process, 't0, t1'; empty: the whole run")
      .integer("steps/stride", 1, "process every k-th output step of the interval", 1, 1000000)
      .real("physics/viscosity", 3.5e-3, "Pa s",
            "blood dynamic viscosity; when not set here, 'set viscosity = ...' of RUN/fsi.used.prm is used if present",
            1e-9, 1.0)
      .selection("wss/gradient", "quadratic_fit", {"quadratic_fit", "element"},
                 "wall gradients: quadratic least-squares fit over each boundary point's two-ring (exact for Poiseuille), "
                 "or the averaged trilinear element derivative (vtkGradientFilter's)")
      .real("wss/period", 0.8, "s", "heartbeat period: TAWSS/OSI/RRT over a shorter interval are flagged as partial", 0)
      .real("q_criterion/level", 300, "1/s^2", "Q isosurface level (thesis figure 4.24: 300)")
      .boolean("q_criterion/write_volume", true, "write Q and |u| per step as POST/volume.xdmf")
      .real_list("valve/centre", "", "m", "valve centre; empty: area-weighted centroid of the first processed valve-NNNNNN.vtp")
      .real_list("valve/normal", "", "", "downstream valve axis; empty: mean of the valve surface's Normals")
      .real("valve/radius", 0, "m", "valve radius; 0: largest distance of a valve point from its axis", 0)
      .real("control_volumes/offset", 0, "m",
            "distance of both control-volume centres from the valve centre along the axis; 0: the valve radius", 0)
      .real("control_volumes/radius", 0, "m", "control-volume radius; 0: 0.4 x valve radius", 0)
      .real_list("control_volumes/upstream_centre", "", "m", "upstream sphere centre; empty: valve centre - offset x axis")
      .real_list("control_volumes/downstream_centre", "", "m", "downstream sphere centre; empty: valve centre + offset x axis")
      .real("control_volumes/max_outside_fraction", 0.1, "",
            "largest fraction of a sphere's volume allowed outside the fluid domain (that part is left out)", 0, 0.9)
      .real("slice/offset", 0, "m", "distance of the velocity slice upstream of the valve centre; 0: 0.5 x valve radius", 0)
      .real("slice/radius", 0, "m", "radius of the slice disc around the axis; 0: 1.5 x valve radius", 0)
      .real_list("bifurcation/centre", "", "m",
                 "centre of the bifurcation sphere; empty: Fermat-Steiner point of the inlet and the two largest outlets")
      .real("bifurcation/radius", 0, "m", "bifurcation sphere radius; 0: half the centre's distance to the boundary", 0)
      .boolean("valve_band/enabled", true,
               "measure where the pressure drops across the valve: the share of the drop along lines through the valve "
               "disc that lies within |phi| <= eps + h of the leaflets (POST/valve_band.csv)")
      .real("valve_band/half_thickness", 0, "m",
            "eps of the resistive layer; 0: 'set half thickness' of RUN/fsi.used.prm, else 2.5e-3", 0)
      .real("valve_band/cell_size", 0, "m",
            "h added to eps; 0: mean diameter of the mesh cells the lines cross within eps of the first processed valve", 0)
      .real("valve_band/half_length", 0, "m",
            "line extent upstream and downstream of the valve centre; 0: the control-volume offset", 0)
      .real_list("valve_band/radii", "0.2, 0.45, 0.7", "", "line positions in the valve disc, fractions of the valve radius")
      .integer("valve_band/azimuths", 8, "lines per radius (equally spaced about the axis)", 1, 360)
      .boolean("images/enabled", true, "render PNG images (VTK off-screen, under xvfb-run without a DISPLAY)")
      .real_list("images/times", "", "s", "times of the images (nearest processed step); empty: first, middle and last step")
      .integer("images/width", 900, "image width in pixels", 100, 8000)
      .integer("images/height", 700, "image height in pixels", 100, 8000)
      .integer("images/streamline_seeds", 120, "streamline seeds on the upstream slice disc (0: none)", 0, 100000)
      .text("report/case", "", "case name shown in the report; empty: the run folder's name");
}

namespace {

// Output steps to process: steps/interval and steps/stride.
std::vector<size_t> select_steps(const RunFolder& run, const Parameters& p) {
  const auto& steps = run.steps();
  const double t_first = steps.front().t, t_last = steps.back().t;
  double t0 = t_first, t1 = t_last;
  const auto interval = p.get_real_list("steps/interval");
  if (!interval.empty()) {
    require_input(interval.size() == 2 && interval[0] <= interval[1],
                  "steps/interval must be two increasing times 't0, t1'");
    const double tol = 1e-9 * std::max(1.0, std::abs(t_last));
    require_input(interval[0] <= t_last + tol && interval[1] >= t_first - tol && interval[0] >= t_first - tol &&
                      interval[1] <= t_last + tol,
                  fmt::format("steps/interval [{}, {}] s lies outside the run's output times [{}, {}] s", interval[0],
                              interval[1], t_first, t_last));
    t0 = interval[0];
    t1 = interval[1];
  }
  std::vector<size_t> in;
  for (size_t i = 0; i < steps.size(); ++i)
    if (steps[i].t >= t0 - 1e-12 && steps[i].t <= t1 + 1e-12) in.push_back(i);
  std::vector<size_t> out;
  const auto stride = static_cast<size_t>(p.get_int("steps/stride"));
  for (size_t k = 0; k < in.size(); k += stride) out.push_back(in[k]);
  require_input(!out.empty(), fmt::format("steps/interval [{}, {}] s holds no output step of the run", t0, t1));
  return out;
}

// Image steps: the processed step nearest each requested time.
std::vector<size_t> select_image_steps(const RunFolder& run, const std::vector<size_t>& steps, const Parameters& p) {
  std::vector<size_t> out;
  auto times = p.get_real_list("images/times");
  if (times.empty()) {
    out = {steps.front(), steps[steps.size() / 2], steps.back()};
  } else {
    const double t_first = run.steps().front().t, t_last = run.steps().back().t;
    const double tol = 1e-9 * std::max(1.0, std::abs(t_last));
    for (double t : times) {
      require_input(t >= t_first - tol && t <= t_last + tol,
                    fmt::format("images/times: t = {} s lies outside the run's output times [{}, {}] s", t, t_first,
                                t_last));
      size_t best = steps.front();
      for (size_t s : steps)
        if (std::abs(run.steps()[s].t - t) < std::abs(run.steps()[best].t - t)) best = s;
      out.push_back(best);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// A number the solver ran with, from RUN/fsi.used.prm (read by path, subsections
// honoured); `from` names where it came from. NaN when the file or the key is absent.
double solver_setting(const RunFolder& run, const std::string& key, std::string& from) {
  const std::string used = run.file("fsi.used.prm");
  if (!fs::exists(used)) return std::nan("");
  const auto entries = read_prm_entries(used);
  const auto it = entries.find(key);
  if (it == entries.end()) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(it->second.value.c_str(), &end);
  require_input(end && *end == '\0', fmt::format("{}: '{}' = '{}' is not a number", it->second.where, key,
                                                 it->second.value));
  from = fmt::format("'{}' of {}", key, it->second.where);
  return v;
}

double viscosity_of(const Parameters& p, const RunFolder& run, json& facts) {
  double mu = p.get_real("physics/viscosity");
  std::string from = p.was_set("physics/viscosity") ? "the parameter physics/viscosity" : "the default";
  if (!p.was_set("physics/viscosity")) {
    std::string solver_from;
    const double solver_mu = solver_setting(run, "physics/viscosity", solver_from);
    if (!std::isnan(solver_mu)) mu = solver_mu, from = solver_from;
  }
  require_input(mu > 0 && std::isfinite(mu), fmt::format("viscosity {} Pa s from {} is not positive", mu, from));
  log::info("viscosity mu = {} Pa s (from {})", mu, from);
  facts["viscosity_Pa_s"] = mu;
  facts["viscosity_from"] = from;
  return mu;
}

// eps of the run's resistive layer: the parameter, else RUN/fsi.used.prm, else the thesis value.
double half_thickness_of(const Parameters& p, const RunFolder& run) {
  if (p.get_real("valve_band/half_thickness") > 0) return p.get_real("valve_band/half_thickness");
  std::string from = "the default (thesis 4.1)";
  double eps = solver_setting(run, "valve/half thickness", from);
  if (std::isnan(eps)) eps = 2.5e-3;
  require_input(eps > 0 && std::isfinite(eps), fmt::format("valve half thickness {} m from {} is not positive", eps, from));
  log::info("valve band: eps = {} m (from {})", eps, from);
  return eps;
}

// Every valve surface of an output step in one polydata (nullptr when the step has none).
vtkSmartPointer<vtkPolyData> step_valves(const RunFolder& run, size_t step) {
  const auto files = run.valve_files(step);
  if (files.empty()) return nullptr;
  auto append = vtkSmartPointer<vtkAppendPolyData>::New();
  for (const auto& f : files) append->AddInputData(read_surface(f));
  append->Update();
  vtkSmartPointer<vtkPolyData> out = append->GetOutput();
  return out;
}

std::vector<double> speed_of(const std::vector<double>& u) {
  std::vector<double> s(u.size() / 3);
  for (size_t i = 0; i < s.size(); ++i) s[i] = std::sqrt(u[3 * i] * u[3 * i] + u[3 * i + 1] * u[3 * i + 1] + u[3 * i + 2] * u[3 * i + 2]);
  return s;
}

// ParaView's time-series index over per-step files.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& files) {
  std::string x = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [t, f] : files) x += fmt::format("<DataSet timestep=\"{:.12g}\" part=\"0\" file=\"{}\"/>\n", t, f);
  x += "</Collection>\n</VTKFile>\n";
  write_text_file(path, x);
}

// The smallest principal axis of the mesh points: the normal of the plane the artery
// spreads in, i.e. the natural viewing direction and slice plane of figures 4.18-4.22.
Vec3 viewing_normal(const std::vector<double>& P, const Vec3& valve_axis, Vec3& centre) {
  const size_t n = P.size() / 3;
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) m += Eigen::Vector3d(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
  m /= static_cast<double>(n);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(P[3 * i], P[3 * i + 1], P[3 * i + 2]) - m;
    C += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Vector3d v = es.eigenvectors().col(0);
  const Eigen::Vector3d a(valve_axis[0], valve_axis[1], valve_axis[2]);
  Eigen::Vector3d w = v - v.dot(a) * a;  // the slice contains the valve axis
  if (w.norm() < 1e-6) w = es.eigenvectors().col(1) - es.eigenvectors().col(1).dot(a) * a;
  w.normalize();
  centre = {m[0], m[1], m[2]};
  return {w[0], w[1], w[2]};
}


std::string final_name_busy(const std::string& out) {
  if (!fs::exists(out)) return "";
  if (!fs::is_directory(out)) return "it exists and is not a folder";
  if (fs::is_empty(out) || fs::exists(fs::path(out) / "report.html")) return "";
  return "it exists, is not empty and is not a pulmo-post output (no report.html)";
}

// A number of a summary.json entry; NaN when it is absent or null (pulmo-fsi writes null for
// the end of an opening or closing still under way when the run stops).
double number_or_nan(const json& entry, const char* key) {
  const auto it = entry.find(key);
  return it != entry.end() && it->is_number() ? it->get<double>() : std::nan("");
}

// Reads the valve events pulmo-fsi computed (summary.json), never recomputing them.
std::vector<ValveEvent> read_valve_events(const std::string& summary, json& summary_json) {
  std::vector<ValveEvent> events;
  if (!fs::exists(summary)) return events;
  try {
    summary_json = json::parse(read_text_file(summary));
  } catch (const json::exception& e) {
    throw InputError(fmt::format("'{}' is not valid JSON: {}", summary, e.what()));
  }
  for (const auto& e : summary_json.value("valve_events", json::array())) {
    ValveEvent v;
    v.kind = e.value("kind", "");
    v.start = number_or_nan(e, "start");
    v.end = number_or_nan(e, "end");
    v.jump_at_start_Pa = number_or_nan(e, "jump_at_start_Pa");
    events.push_back(v);
  }
  return events;
}


// What one step's images are drawn from.
struct ImageScene {
  vtkUnstructuredGrid* grid;
  vtkPolyData* wall;
  vtkPolyData* wall_with_wss;
  vtkPolyData* q_isosurface;
  vtkPolyData* valve;  // may be null
};

// Figures 4.18-4.24 at one step: |u| on the slice with streamlines, p on the slice, WSS,
// Q isosurfaces with the valve.
std::vector<ImageEntry> render_step_images(ImageRenderer& renderer, const Landmarks& L, const View& view, int seeds,
                                           double q_level, const ImageScene& scene, const RunStep& step,
                                           const fs::path& tmp) {
  const std::string tt = fmt::format("t = {:.4f} s", step.t);
  const auto img = [&](const std::string& kind) { return fmt::format("images/{}-{:06d}.png", kind, step.index); };
  renderer.slice(scene.grid, scene.wall, L.valve.centre, view.normal, "velocity", "|u| [m/s]", seeds, L.slice_origin,
                 L.valve.normal, 0.8 * L.valve.radius, view, "velocity magnitude and streamlines, " + tt,
                 (tmp / img("velocity")).string());
  renderer.slice(scene.grid, scene.wall, L.valve.centre, view.normal, "pressure", "p [Pa]", 0, {}, {1, 0, 0}, 0, view,
                 "pressure on the slice, " + tt, (tmp / img("pressure")).string());
  renderer.surface(scene.wall_with_wss, "WSS_magnitude", "WSS [Pa]", view, "wall shear stress, " + tt,
                   (tmp / img("wss")).string());
  renderer.isosurface(scene.q_isosurface, scene.wall, scene.valve, "velocity_magnitude", "|u| [m/s]", view,
                      fmt::format("Q = {:g} 1/s^2 coloured by |u|, {}", q_level, tt), (tmp / img("q")).string());
  std::vector<ImageEntry> out;
  for (const char* kind : {"velocity", "pressure", "wss", "q"}) out.push_back({step.t, kind, img(kind)});
  return out;
}

struct StepTables {
  const Table &boundaries, &control_volumes, &benchmarks, &wss;
};

// The PNG plots of the tables (already written as CSV in `tmp`) and of monitor.csv.
std::vector<PlotEntry> write_plots(const fs::path& tmp, const StepTables& t, const BoundaryFaces& faces,
                                   const Table* monitor) {
  std::vector<PlotEntry> plots;
  constexpr double mmHg = 1.0 / 133.322;
  // A series of a probe that was skipped (all NaN) is left out, and a plot with none left.
  auto plot = [&](const std::string& csv, const Table& table, std::vector<PlotSeries> series, const std::string& title,
                  const std::string& ylabel, const std::string& name) {
    series.erase(std::remove_if(series.begin(), series.end(),
                                [&](const PlotSeries& s) {
                                  const auto& c = table.column(s.column);
                                  return std::none_of(c.begin(), c.end(), [](double v) { return std::isfinite(v); });
                                }),
                 series.end());
    if (series.empty()) return;
    PlotSpec spec;
    spec.folder = tmp.string();
    spec.csv = csv;
    spec.columns = table.columns();
    spec.series = std::move(series);
    spec.title = title;
    spec.y_label = ylabel;
    spec.png = "plots/" + name + ".png";
    plot_png(spec);
    plots.push_back({title, "plots/" + name + ".png"});
  };
  plot("control_volumes.csv", t.control_volumes,
       {{"p_jump", "p_jump (control volumes)", mmHg}, {"dp_overall", "p_in - p_out (boundaries)", mmHg}},
       "pressure jump across the valve (thesis fig. 4.12)", "[mmHg]", "pressure_jump");
  plot("benchmarks.csv", t.benchmarks, {{"max_velocity_slice", "max |u| on the slice upstream of the valve", 1}},
       "maximum velocity magnitude upstream of the valve (thesis fig. 4.9 left)", "[m/s]", "max_velocity_slice");
  plot("benchmarks.csv", t.benchmarks, {{"p_bifurcation", "mean p in the bifurcation sphere", mmHg}},
       "pressure at the bifurcation (thesis fig. 4.9 right)", "[mmHg]", "p_bifurcation");
  std::vector<PlotSeries> q;
  for (int tag : faces.tag_set()) q.push_back({"Q_" + faces.name(tag), faces.name(tag), 1e6});
  plot("boundaries.csv", t.boundaries, q, "flow rate out of each boundary", "[mL/s]", "flow_rates");
  plot("wss.csv", t.wss, {{"wss_mean", "mean WSS", 1}, {"wss_max", "max WSS", 1}}, "wall shear stress", "[Pa]", "wss");
  if (monitor) {
    if (monitor->has("c"))
      plot("monitor.csv", *monitor, {{"c", "c", 1}}, "valve opening coefficient c(t) (thesis fig. 4.11)", "c [-]",
           "opening_coefficient");
    if (monitor->has("0d_V_RV")) {
      // Two-way coupling: the 3D flows as the 0D model took them beside its own; a 3D flow
      // that is zero throughout (no outlet of that kind) is left out.
      const auto used = [&](const char* c) {
        const auto& v = monitor->column(c);
        return std::any_of(v.begin(), v.end(), [](double x) { return x != 0; });
      };
      std::vector<PlotSeries> flows = {{"0d_Q_valve", "3D inflow (V_RV drains it)", 1}};
      if (used("0d_Q_arterial")) flows.push_back({"0d_Q_arterial", "3D outflow (fills C_AR,PUL)", 1});
      if (used("0d_Q_venous"))
        flows.push_back({"0d_Q_venous", "3D distal outflow (fills C_VEN,PUL)", 1});
      flows.push_back({"0d_Q_TV", "0D Q_TV (fills V_RV)", 1});
      flows.push_back({"0d_Q_AR_PUL", "0D Q_AR,PUL", 1});
      plot("monitor.csv", *monitor, flows, "3D and 0D flows, two-way coupling (thesis figs. 4.4, 4.7)", "[mL/s]",
           "coupled_flows");
      plot("monitor.csv", *monitor,
           {{"0d_p_RV", "0D p_RV (the inlet's)", 1}, {"0d_p_AR_PUL", "0D p_AR,PUL", 1},
            {"0d_p_VEN_PUL", "0D p_VEN,PUL", 1}},
           "0D pressures, two-way coupling", "[mmHg]", "coupled_pressures");
      plot("monitor.csv", *monitor, {{"0d_V_RV", "0D V_RV", 1}}, "right-ventricular volume, two-way coupling",
           "[mL]", "coupled_volume");
    }
    if (monitor->has("dt")) {  // adaptive steps: where the run spent them
      const auto& dt = monitor->column("dt");
      if (!dt.empty() && *std::max_element(dt.begin(), dt.end()) > 1.0001 * *std::min_element(dt.begin(), dt.end()))
        plot("monitor.csv", *monitor, {{"dt", "dt", 1e3}}, "time step (time/adaptive)", "[ms]", "time_step");
    }
    if (monitor->has("ode_fluid"))
      plot("monitor.csv", *monitor, {{"ode_fluid", "fluid stress jump term", 1}},
           "transvalvular fluid stress jump (thesis fig. 4.13)", "[N]", "fluid_stress_jump");
  }
  return plots;
}

// The 3D inflow (monitor.csv's Q_inlet, into the domain) beside the 0D model's own
// pulmonary-valve flow Q_PV (circulation.csv, one beat, taken at t mod T), both in mL/s, as
// `tmp`/inflow_3d_0d.csv and its plot: how far the 3D artery's inflow is from the flow the
// 0D model gives with the same pressures (one-way), or from the 0D model alone (two-way).
// The --circulation table, read and checked before any work.
Table read_circulation_table(const std::string& file) {
  const Table zero_d = read_csv(file);
  require_input(zero_d.has("t") && zero_d.has("Q_PV") && zero_d.rows() > 1,
                fmt::format("--circulation {}: not a pulmo-circulation circulation.csv (needs columns t and Q_PV)", file));
  return zero_d;
}

std::vector<PlotEntry> plot_inflow_against_0d(const fs::path& tmp, const Table& monitor, const Table& zero_d,
                                              const std::string& file) {
  if (!monitor.has("Q_inlet")) {
    log::warning("--circulation {}: the run has no boundary named 'inlet'; no 3D-0D inflow plot", file);
    return {};
  }
  const double period = zero_d.column("t").back();
  Table out;
  const std::vector<double> t = monitor.column("t");
  std::vector<double> q3(t.size()), q0(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    q3[i] = -1e6 * monitor.column("Q_inlet")[i];
    q0[i] = interpolate(zero_d, "Q_PV", std::fmod(t[i], period));
  }
  out.add_column("t", t);
  out.add_column("Q_3D_inflow", q3);
  out.add_column("Q_PV_0D_alone", q0);
  write_csv(out, (tmp / "inflow_3d_0d.csv").string());
  PlotSpec spec;
  spec.folder = tmp.string();
  spec.csv = "inflow_3d_0d.csv";
  spec.columns = out.columns();
  spec.series = {{"Q_3D_inflow", "3D inflow (this run)", 1}, {"Q_PV_0D_alone", "0D model alone: Q_PV", 1}};
  spec.title = "inlet flow rate, 3D against the 0D model (thesis figs. 4.4, 4.7)";
  spec.y_label = "[mL/s]";
  spec.png = "plots/inflow_3d_0d.png";
  plot_png(spec);
  return {{spec.title, spec.png}};
}

// ---- The steps of postprocess_run, in order ----

// The run folder, the solver's mesh and its boundary faces; the files read go into the
// provenance.
struct RunInput {
  RunFolder run;
  std::string mesh_file;
  BoundaryFaces faces;
};

RunInput open_run(const PostPaths& paths, const ProvenanceHooks& hooks) {
  RunFolder run(paths.run);
  std::string mesh_file = resolve_mesh_file(paths.mesh, run);
  log::info("run folder {}: {} output steps in [{}, {}] s, {} points, {} hexahedra; mesh {}", run.folder(),
            run.steps().size(), run.steps().front().t, run.steps().back().t, run.n_points(), run.n_cells(), mesh_file);
  BoundaryFaces faces = read_boundary_faces(mesh_file, run);
  if (hooks.add_input) {
    hooks.add_input(mesh_file);
    for (const char* f : {"fields.xdmf", "fields-mesh.h5", "monitor.csv", "summary.json", "fsi.used.prm"})
      if (fs::exists(run.file(f))) hooks.add_input(run.file(f));
  }
  log::info("length unit: metres (the run folder is SI; {} matches its points)", mesh_file);
  return {std::move(run), std::move(mesh_file), std::move(faces)};
}

// Refusals before any work: images without a display, an output name taken by something else.
void check_output_and_display(const PostPaths& paths, bool images) {
  const char* display = std::getenv("DISPLAY");
  require_input(!images || (display && *display),
                "images need an X display and none is set (pulmo-post runs itself under xvfb-run when it is "
                "installed): install the Debian package 'xvfb', or set images/enabled = false");
  const std::string out_issue = final_name_busy(paths.out);
  require_input(out_issue.empty(), fmt::format("output folder '{}': {}", paths.out, out_issue));
}

// What depends on the mesh only, built once: boundary integrals, the wall surface, the
// nodal and the boundary gradient recoveries.
struct MeshTools {
  BoundaryIntegrator integrator;
  WallSurface wall;
  NodalGradient nodal;
  std::unique_ptr<QuadraticFitGradient> boundary_fit;  // null for wss/gradient = element

  MeshTools(const RunFolder& run, const BoundaryFaces& faces, const Parameters& p)
      : integrator(run.points(), faces),
        wall(make_wall_surface(run.points(), faces, integrator)),
        nodal(run.points(), run.hexes()) {
    if (p.get_text("wss/gradient") != "quadratic_fit") return;
    boundary_fit = std::make_unique<QuadraticFitGradient>(run.points(), run.hexes(), integrator.nodes());
    if (boundary_fit->linear_fallbacks())
      log::warning("{} boundary points have too few neighbours for a quadratic fit: linear fit there",
                   boundary_fit->linear_fallbacks());
  }
  // grad u at the boundary points: the fit's, else the nodal gradient's there.
  void boundary_gradient(const StepFields& f, const std::vector<double>& grad, std::vector<double>& bgrad) const {
    if (boundary_fit) {
      boundary_fit->compute(f.velocity.data(), bgrad);
      return;
    }
    bgrad.resize(integrator.nodes().size() * 9);
    for (size_t k = 0; k < integrator.nodes().size(); ++k) std::copy_n(&grad[9 * integrator.nodes()[k]], 9, &bgrad[9 * k]);
  }
};

// The valve band probe is an add-on: a geometry it cannot place its lines in (no valve
// files, lines outside the domain) is reported and skipped, not fatal.
std::unique_ptr<ValveBandProbe> make_band_probe(const Parameters& p, const RunFolder& run,
                                                const std::vector<size_t>& steps, const Landmarks& L,
                                                vtkUnstructuredGrid* grid, vtkStaticCellLocator* locator) {
  if (!p.get_bool("valve_band/enabled")) return nullptr;
  std::vector<std::string> first_valve;
  for (size_t s : steps)
    if (!(first_valve = run.valve_files(s)).empty()) break;
  if (first_valve.empty()) {
    log::warning("valve band: the run has no valve-NNNNNN.vtp for the processed steps; skipped");
    return nullptr;
  }
  ValveBandSettings vb;
  vb.half_thickness = half_thickness_of(p, run);
  vb.cell_size = p.get_real("valve_band/cell_size");
  const double cv_offset = p.get_real("control_volumes/offset");
  vb.half_length = p.get_real("valve_band/half_length") > 0 ? p.get_real("valve_band/half_length")
                   : cv_offset > 0                          ? cv_offset
                                                            : L.valve.radius;
  vb.radii = p.get_real_list("valve_band/radii");
  vb.azimuths = static_cast<int>(p.get_int("valve_band/azimuths"));
  require_input(!vb.radii.empty(), "valve_band/radii is empty: give fractions of the valve radius, e.g. '0.2, 0.45, 0.7'");
  for (double r : vb.radii)
    require_input(r >= 0 && r < 1, fmt::format("valve_band/radii: {} is not a fraction of the valve radius in [0, 1)", r));
  try {  // bad parameters stop above; a geometry the lines do not fit is only reported
    auto probe = std::make_unique<ValveBandProbe>(grid, locator, L.valve, vb, StepValves(first_valve), "valve band");
    log::info("valve band: {} lines of half length {:.4g} m, eps = {:.4g} m, h = {:.4g} m, band |phi| <= {:.4g} m",
              probe->line_count(), vb.half_length, vb.half_thickness, probe->cell_size(), probe->band());
    return probe;
  } catch (const InputError& e) {
    log::warning("valve band skipped: {}", e.what());
    return nullptr;
  }
}

// The probes of thesis 4.3-4.4, placed once: control volumes, the slice, the bifurcation
// sphere and the valve band. Each is null where the geometry has no place for it.
struct Probes {
  Landmarks landmarks;
  vtkSmartPointer<vtkUnstructuredGrid> grid;
  vtkSmartPointer<vtkStaticCellLocator> locator;
  std::unique_ptr<SphereMean> upstream, downstream, bifurcation;
  std::unique_ptr<SliceMax> slice;
  std::unique_ptr<ValveBandProbe> band;
  // The spheres as placed (LandmarkId 0 upstream, 1 downstream, 2 bifurcation).
  std::vector<std::pair<int, Sphere>> spheres() const {
    std::vector<std::pair<int, Sphere>> out;
    int id = 0;
    for (const SphereMean* m : {upstream.get(), downstream.get(), bifurcation.get()}) {
      if (m) out.push_back({id, m->sphere()});
      ++id;
    }
    return out;
  }
};

// A sphere placed automatically may not fit the geometry (a valve one inlet radius from the
// inlet puts the upstream control volume past the inlet): it is shrunk, then moved towards
// `towards`, until its centre is inside and no more than the allowed share of it is
// outside; a control volume never reaches the valve's own plane (it would average the
// jump it measures). One given by a parameter must fit as given. Null, with a warning,
// when nothing fits.
std::unique_ptr<SphereMean> fit_sphere(vtkUnstructuredGrid* grid, vtkStaticCellLocator* locator, const Sphere& wanted,
                                       const Vec3& towards, bool given, double max_out, const std::string& what) {
  if (given) return std::make_unique<SphereMean>(grid, locator, wanted, max_out, what);
  std::string first_reason;
  const double distance = (wanted.centre - towards).norm();
  for (double move : {1.0, 0.85, 0.7, 0.55, 0.4})
    for (double shrink : {1.0, 0.75, 0.5, 0.35}) {
      if (distance > 0 && move * distance < shrink * wanted.radius) continue;
      const Sphere s{towards + move * (wanted.centre - towards), shrink * wanted.radius};
      try {
        auto mean = std::make_unique<SphereMean>(grid, locator, s, max_out, what);
        if (move < 1 || shrink < 1)
          log::warning("{}: moved to {} m ({:.0f} % of the way from {}) and shrunk to radius {:.4g} m to fit the "
                       "geometry ({})",
                       what, format_point(s.centre), 100 * move, format_point(towards), s.radius, first_reason);
        return mean;
      } catch (const InputError& e) {
        if (first_reason.empty()) first_reason = e.what();
      }
    }
  log::warning("{} skipped: it fits the geometry nowhere between {} and {} ({})", what, format_point(wanted.centre),
               format_point(towards), first_reason);
  return nullptr;
}

std::unique_ptr<SliceMax> fit_slice(const RunFolder& run, const Landmarks& L) {
  if (L.valve.radius <= 0) return nullptr;
  try {
    return std::make_unique<SliceMax>(run.points(), run.hexes(), L.slice_origin, L.valve.normal, L.slice_radius,
                                      "velocity slice");
  } catch (const InputError& e) {
    log::warning("velocity slice skipped: {}", e.what());
    return nullptr;
  }
}

Probes place_probes(const Parameters& p, const RunInput& in, const std::vector<size_t>& steps, const MeshTools& tools) {
  Probes pr;
  pr.landmarks = place_landmarks(p, in.run, steps, in.faces, tools.integrator);
  const Landmarks& L = pr.landmarks;
  log_landmarks(L);
  pr.grid = in.run.grid();
  pr.locator = vtkSmartPointer<vtkStaticCellLocator>::New();
  pr.locator->SetDataSet(pr.grid);
  pr.locator->BuildLocator();
  const double max_out = p.get_real("control_volumes/max_outside_fraction");
  if (L.has_valve) {
    pr.upstream = fit_sphere(pr.grid, pr.locator, L.upstream, L.valve.centre,
                             !p.get_real_list("control_volumes/upstream_centre").empty(), max_out,
                             "upstream control volume");
    pr.downstream = fit_sphere(pr.grid, pr.locator, L.downstream, L.valve.centre,
                               !p.get_real_list("control_volumes/downstream_centre").empty(), max_out,
                               "downstream control volume");
    pr.band = make_band_probe(p, in.run, steps, L, pr.grid, pr.locator);
  }
  if (L.has_bifurcation)
    pr.bifurcation = fit_sphere(pr.grid, pr.locator, L.bifurcation, L.bifurcation.centre,
                                L.bifurcation_source == "parameters", max_out, "bifurcation sphere");
  pr.slice = fit_slice(in.run, L);
  for (const auto& [id, sphere] : pr.spheres())
    log::info("{} at {} m, radius {:.4g} m", id == 0 ? "upstream control volume" : id == 1 ? "downstream control volume"
                                                                                           : "bifurcation sphere",
              format_point(sphere.centre), sphere.radius);
  return pr;
}

// Everything is written into a hidden sibling of the output folder and renamed onto it at
// the end, so a failed run leaves no partial output where a reader would look.
class StagingFolder {
 public:
  explicit StagingFolder(const std::string& out)
      : final_(fs::absolute(out).lexically_normal()),
        tmp_(final_.parent_path() / fmt::format(".{}.partial-{}", final_.filename().string(), getpid())) {
    fs::remove_all(tmp_);
    ensure_directory(tmp_.string());
    for (const char* sub : {"wall", "q", "plots", "images", "snapshots"}) ensure_directory((tmp_ / sub).string());
  }
  ~StagingFolder() {
    std::error_code ec;
    if (!committed_) fs::remove_all(tmp_, ec);
  }
  const fs::path& path() const { return tmp_; }
  const fs::path& final_path() const { return final_; }
  // All written: replace the final folder in one rename.
  void commit() {
    if (fs::exists(final_)) fs::remove_all(final_);
    fs::rename(tmp_, final_);
    committed_ = true;
  }

 private:
  fs::path final_, tmp_;
  bool committed_ = false;
};

// The per-step tables (CSV) and series (.pvd) the loop fills.
struct StepRecords {
  Table boundaries, cvs, bench, wss_stats, band;
  WallShearIndices indices;
  std::vector<std::pair<double, std::string>> wall_files, iso_files;
  std::vector<ImageEntry> images;

  StepRecords(const BoundaryFaces& faces, size_t wall_nodes)
      : boundaries(boundary_columns(faces)),
        cvs({"t", "p_upstream", "p_downstream", "p_jump", "p_inlet", "p_outlet", "dp_overall"}),
        bench({"t", "max_velocity_slice", "p_bifurcation"}),
        wss_stats({"t", "wss_mean", "wss_max", "q_max"}),
        band({"t", "dp_lines", "dp_band", "band_fraction", "band_fraction_min", "band_fraction_max", "lines"}),
        indices(wall_nodes) {}

  static std::vector<std::string> boundary_columns(const BoundaryFaces& faces) {
    const auto tags = faces.tag_set();
    std::vector<std::string> c{"t"};
    for (int t : tags) c.push_back("Q_" + faces.name(t));
    for (int t : tags) c.push_back("p_" + faces.name(t));
    for (int t : tags)
      for (const char* part : {"Fp", "Fv"})
        for (const char* d : {"x", "y", "z"}) c.push_back(fmt::format("{}_{}_{}", part, faces.name(t), d));
    return c;
  }
};

// How the images are drawn: the renderer, the camera, the steps that get images.
struct ImageSetup {
  std::unique_ptr<ImageRenderer> renderer;  // null: images off
  View view;
  std::vector<size_t> steps;
  int seeds = 0;
};

ImageSetup image_setup(const Parameters& p, const RunFolder& run, const std::vector<size_t>& image_steps,
                       const Landmarks& L) {
  ImageSetup im;
  Vec3 mesh_centre = Vec3::Zero();
  const Vec3 view_normal = viewing_normal(run.points(), L.valve.normal, mesh_centre);
  im.view.focal = mesh_centre;
  im.view.normal = view_normal;
  im.view.up = L.valve.normal;
  im.steps = image_steps;
  im.seeds = static_cast<int>(p.get_int("images/streamline_seeds"));
  if (p.get_bool("images/enabled"))
    im.renderer = std::make_unique<ImageRenderer>(static_cast<int>(p.get_int("images/width")),
                                                  static_cast<int>(p.get_int("images/height")));
  return im;
}

// What one step's work reads: the run, the mesh tools, the probes, the output folder.
struct StepContext {
  const RunFolder& run;
  const BoundaryFaces& faces;
  const MeshTools& tools;
  const Probes& probes;
  const fs::path& tmp;
  double mu = 0, q_level = 0;
};

// The step's grid with velocity, pressure, |u| and Q, for the contour, the snapshot and
// the images.
vtkSmartPointer<vtkUnstructuredGrid> step_grid(const StepContext& c, const StepFields& f,
                                               const std::vector<double>& speed, const std::vector<double>& q) {
  auto g = vtkSmartPointer<vtkUnstructuredGrid>::New();
  g->ShallowCopy(c.probes.grid);
  g->GetPointData()->AddArray(point_array("velocity", 3, f.velocity));
  g->GetPointData()->AddArray(point_array("pressure", 1, f.pressure));
  g->GetPointData()->AddArray(point_array("velocity_magnitude", 1, speed));
  g->GetPointData()->AddArray(point_array("Q", 1, q));
  return g;
}

// Q isosurface coloured by |u| (q/q-isosurface-NNNNNN.vtp).
vtkSmartPointer<vtkPolyData> write_q_isosurface(const StepContext& c, vtkUnstructuredGrid* g, const RunStep& step,
                                                StepRecords& rec) {
  auto contour = vtkSmartPointer<vtkContourFilter>::New();
  contour->SetInputData(g);
  contour->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Q");
  contour->SetValue(0, c.q_level);
  contour->ComputeNormalsOff();
  contour->Update();
  auto iso = vtkSmartPointer<vtkPolyData>::New();
  iso->ShallowCopy(contour->GetOutput());
  iso->GetPointData()->RemoveArray("pressure");
  set_length_unit(iso, "m");
  const std::string iso_name = fmt::format("q/q-isosurface-{:06d}.vtp", step.index);
  write_vtk_xml(iso, (c.tmp / iso_name).string());
  rec.iso_files.push_back({step.t, iso_name});
  return iso;
}

// Wall shear stress (wall/wss-NNNNNN.vtp), its time integrals and its statistics row.
vtkSmartPointer<vtkPolyData> write_wall_shear_stress(const StepContext& c, const std::vector<double>& bgrad,
                                                     const std::vector<double>& q, const RunStep& step,
                                                     StepRecords& rec) {
  const auto tau = wall_shear_stress(c.tools.wall, c.tools.integrator, bgrad, c.mu);
  rec.indices.add(step.t, tau);
  auto wall_step = vtkSmartPointer<vtkPolyData>::New();
  wall_step->ShallowCopy(c.tools.wall.surface);
  wall_step->GetPointData()->AddArray(point_array("WSS", 3, tau));
  const auto wss_mag = speed_of(tau);
  wall_step->GetPointData()->AddArray(point_array("WSS_magnitude", 1, wss_mag));
  set_length_unit(wall_step, "m");
  const std::string wall_name = fmt::format("wall/wss-{:06d}.vtp", step.index);
  write_vtk_xml(wall_step, (c.tmp / wall_name).string());
  rec.wall_files.push_back({step.t, wall_name});
  double wmean = 0, wmax = 0;
  for (double v : wss_mag) wmean += v / wss_mag.size(), wmax = std::max(wmax, v);
  rec.wss_stats.add_row({step.t, wmean, wmax, *std::max_element(q.begin(), q.end())});
  return wall_step;
}

// Flow rates, mean pressures and forces per boundary; the control-volume and benchmark rows.
void add_boundary_rows(const StepContext& c, const StepFields& f, const std::vector<double>& bgrad, const RunStep& step,
                       StepRecords& rec) {
  const auto& I = c.tools.integrator;
  const auto tags = c.faces.tag_set();
  const auto Q = I.flow_rates(f.velocity);
  const auto pm = I.mean_pressures(f.pressure);
  const auto F = I.forces(f.pressure, bgrad, c.mu);
  std::vector<double> row{step.t};
  for (int t : tags) row.push_back(Q.at(t));
  for (int t : tags) row.push_back(pm.at(t));
  for (int t : tags) {
    for (double v : F.at(t).pressure) row.push_back(v);
    for (double v : F.at(t).viscous) row.push_back(v);
  }
  rec.boundaries.add_row(row);
  double p_out = 0, a_out = 0;
  for (int t : tags)
    if (t >= 3) p_out += pm.at(t) * I.area(t), a_out += I.area(t);
  const double p_in = pm.count(2) ? pm.at(2) : std::nan("");
  p_out = a_out > 0 ? p_out / a_out : std::nan("");
  const double nan = std::nan("");
  const double up = c.probes.upstream ? c.probes.upstream->mean(f.pressure) : nan;
  const double down = c.probes.downstream ? c.probes.downstream->mean(f.pressure) : nan;
  rec.cvs.add_row({step.t, up, down, up - down, p_in, p_out, p_in - p_out});
  rec.bench.add_row({step.t, c.probes.slice ? c.probes.slice->max_speed(f.velocity) : nan,
                     c.probes.bifurcation ? c.probes.bifurcation->mean(f.pressure) : nan});
}

// The share of the valve's pressure drop within its band (valve_band.csv); NaN for a step
// without a valve surface.
void add_band_row(const StepContext& c, const StepFields& f, size_t s, const RunStep& step, StepRecords& rec) {
  if (!c.probes.band) return;
  const auto files = c.run.valve_files(s);
  const double nan = std::nan("");
  if (files.empty()) {
    rec.band.add_row({step.t, nan, nan, nan, nan, nan, 0});
    return;
  }
  const ValveBandResult b = c.probes.band->evaluate(f.pressure, StepValves(files));
  rec.band.add_row({step.t, b.dp_total, b.dp_band, b.fraction, b.fraction_min, b.fraction_max, static_cast<double>(b.lines)});
}

// The snapshot (snapshots/fields-NNNNNN.vtu) and the four images of an image step.
void write_step_images(const StepContext& c, const ImageSetup& im, vtkUnstructuredGrid* g, vtkPolyData* wall_step,
                       vtkPolyData* iso, size_t s, const RunStep& step, StepRecords& rec) {
  const std::string snap = fmt::format("snapshots/fields-{:06d}.vtu", step.index);
  set_length_unit(g, "m");
  write_vtk_xml(g, (c.tmp / snap).string());
  const vtkSmartPointer<vtkPolyData> valve = step_valves(c.run, s);  // every valve of the step, in one surface
  const auto made = render_step_images(*im.renderer, c.probes.landmarks, im.view, im.seeds, c.q_level,
                                       {g, c.tools.wall.surface, wall_step, iso, valve}, step, c.tmp);
  rec.images.insert(rec.images.end(), made.begin(), made.end());
}

// One output step: every field derived from it, its table rows, its files and images.
void process_step(const StepContext& c, const ImageSetup& im, XdmfWriter* volume, size_t s, StepRecords& rec) {
  const RunStep& step = c.run.steps()[s];
  const StepFields f = c.run.read_fields(s);
  std::vector<double> grad, bgrad;
  c.tools.nodal.compute(f.velocity.data(), 3, grad);
  const auto q = q_criterion_field(grad);
  const auto speed = speed_of(f.velocity);
  c.tools.boundary_gradient(f, grad, bgrad);
  if (volume) volume->write_step(step.t, step.index, {{"Q", 1, false, q}, {"velocity_magnitude", 1, false, speed}});
  auto g = step_grid(c, f, speed, q);
  const auto iso = write_q_isosurface(c, g, step, rec);
  const auto wall_step = write_wall_shear_stress(c, bgrad, q, step, rec);
  add_boundary_rows(c, f, bgrad, step, rec);
  add_band_row(c, f, s, step, rec);
  if (std::find(im.steps.begin(), im.steps.end(), s) != im.steps.end())
    write_step_images(c, im, g, wall_step, iso, s, step, rec);
}

// TAWSS, OSI, RRT over the processed interval (wall/wall-indices.vtp and their images).
struct WallIndexResult {
  std::vector<double> tawss, osi;
  bool whole_cycle = false;
};

WallIndexResult write_wall_indices(const Parameters& p, const StepContext& c, const ImageSetup& im,
                                   const StepRecords& rec) {
  WallIndexResult w;
  std::vector<double> rrt, mean_vec;
  rec.indices.result(w.tawss, w.osi, rrt, mean_vec);
  auto wall_idx = vtkSmartPointer<vtkPolyData>::New();
  wall_idx->ShallowCopy(c.tools.wall.surface);
  wall_idx->GetPointData()->AddArray(point_array("TAWSS", 1, w.tawss));
  wall_idx->GetPointData()->AddArray(point_array("OSI", 1, w.osi));
  wall_idx->GetPointData()->AddArray(point_array("RRT", 1, rrt));
  wall_idx->GetPointData()->AddArray(point_array("WSS_time_average", 3, mean_vec));
  set_length_unit(wall_idx, "m");
  write_vtk_xml(wall_idx, (c.tmp / "wall/wall-indices.vtp").string());
  const double period = p.get_real("wss/period");
  w.whole_cycle = period > 0 && rec.indices.interval() >= period * (1 - 1e-6);
  if (!w.whole_cycle)
    log::warning("TAWSS, OSI and RRT average over [{}, {}] s, shorter than the period {} s: partial-cycle indices",
                 rec.indices.first_time(), rec.indices.last_time(), period);
  if (im.renderer) {
    im.renderer->surface(wall_idx, "TAWSS", "TAWSS [Pa]", im.view, "time-averaged WSS",
                         (c.tmp / "images/tawss.png").string());
    im.renderer->surface(wall_idx, "OSI", "OSI", im.view, "oscillatory shear index", (c.tmp / "images/osi.png").string());
  }
  return w;
}

// The series indices, the landmark spheres and the CSV tables.
void write_step_tables(const StepContext& c, const StepRecords& rec) {
  write_pvd((c.tmp / "wss.pvd").string(), rec.wall_files);
  write_pvd((c.tmp / "q-isosurface.pvd").string(), rec.iso_files);
  write_vtk_xml(landmark_spheres(c.probes.spheres()), (c.tmp / "landmarks.vtp").string());
  write_csv(rec.boundaries, (c.tmp / "boundaries.csv").string());
  write_csv(rec.cvs, (c.tmp / "control_volumes.csv").string());
  write_csv(rec.bench, (c.tmp / "benchmarks.csv").string());
  write_csv(rec.wss_stats, (c.tmp / "wss.csv").string());
  if (c.probes.band) write_csv(rec.band, (c.tmp / "valve_band.csv").string());
}

// Solver outputs shown as the solver computed them: monitor.csv copied (null when absent),
// the valve events of summary.json as valve_events.csv.
struct SolverRecords {
  std::unique_ptr<Table> monitor;
  json summary = json::object();
  std::vector<ValveEvent> events;
};

SolverRecords copy_solver_records(const RunFolder& run, const fs::path& tmp) {
  SolverRecords r;
  const std::string monitor_file = run.file("monitor.csv");
  if (fs::exists(monitor_file)) {
    r.monitor = std::make_unique<Table>(read_csv(monitor_file));
    write_csv(*r.monitor, (tmp / "monitor.csv").string());
  } else {
    log::warning("run folder has no monitor.csv: no c(t) or fluid stress jump plots");
  }
  r.events = read_valve_events(run.file("summary.json"), r.summary);
  std::string csv = "kind,start,end,jump_at_start_Pa\n";
  for (const auto& e : r.events) csv += fmt::format("{},{:.17g},{:.17g},{:.17g}\n", e.kind, e.start, e.end, e.jump_at_start_Pa);
  write_text_file((tmp / "valve_events.csv").string(), csv);
  return r;
}

json vector_json(const Vec3& v) { return json::array({v[0], v[1], v[2]}); }

// The largest finite value of a column; null when it has none (a probe that was skipped).
json peak_of(const std::vector<double>& column) {
  json peak = nullptr;
  for (double v : column)
    if (std::isfinite(v) && (peak.is_null() || v > peak.get<double>())) peak = v;
  return peak;
}

// post.json's sections for the places the quantities were taken (null where skipped).
void probe_sections(const Probes& pr, json& result) {
  const Landmarks& L = pr.landmarks;
  const json frame = {{"centre", vector_json(L.valve.centre)}, {"normal", vector_json(L.valve.normal)},
                      {"radius", L.valve.radius}, {"source", L.valve_source}};
  result["valve"] = L.has_valve ? frame : json(nullptr);
  result["frame"] = frame;
  const auto sphere_json = [](const SphereMean* m) {
    return m ? json{{"centre", vector_json(m->sphere().centre)}, {"radius", m->sphere().radius},
                    {"outside_fraction", m->outside_fraction()}}
             : json(nullptr);
  };
  if (pr.upstream && pr.downstream)
    result["control_volumes"] = {{"upstream", vector_json(pr.upstream->sphere().centre)},
                                 {"downstream", vector_json(pr.downstream->sphere().centre)},
                                 {"radius", pr.upstream->sphere().radius},
                                 {"downstream_radius", pr.downstream->sphere().radius},
                                 {"outside_fraction",
                                  {pr.upstream->outside_fraction(), pr.downstream->outside_fraction()}}};
  else
    result["control_volumes"] = nullptr;
  result["slice"] = pr.slice ? json{{"origin", vector_json(L.slice_origin)}, {"normal", vector_json(L.valve.normal)},
                                    {"radius", L.slice_radius}, {"cut_points", pr.slice->cut_points()}}
                             : json(nullptr);
  result["bifurcation"] = sphere_json(pr.bifurcation.get());
  if (pr.bifurcation) result["bifurcation"]["source"] = L.bifurcation_source;
}

// POST/post.json: where each quantity was taken and the run-level results.
json run_result(const Parameters& p, const RunInput& in, const Probes& pr, const StepRecords& rec,
                const WallIndexResult& w, size_t steps, double mu) {
  json result;
  result["unit"] = "SI";
  result["run"] = in.run.folder();
  result["mesh"] = fs::absolute(in.mesh_file).string();
  result["steps_processed"] = steps;
  result["interval"] = {rec.indices.first_time(), rec.indices.last_time()};
  result["whole_cycle"] = w.whole_cycle;
  result["viscosity_Pa_s"] = mu;
  probe_sections(pr, result);
  if (pr.band)
    result["valve_band"] = {{"half_thickness", pr.band->band() - pr.band->cell_size()},
                            {"cell_size", pr.band->cell_size()},
                            {"band", pr.band->band()},
                            {"lines", pr.band->line_count()},
                            {"half_length", pr.band->half_length()},
                            {"radii", p.get_real_list("valve_band/radii")},
                            {"azimuths", p.get_int("valve_band/azimuths")}};
  result["q_level"] = p.get_real("q_criterion/level");
  result["wss_gradient"] = p.get_text("wss/gradient");
  result["max_velocity_slice_peak"] = peak_of(rec.bench.column("max_velocity_slice"));
  result["p_jump_peak"] = peak_of(rec.cvs.column("p_jump"));
  double tawss_mean = 0;
  for (double v : w.tawss) tawss_mean += v / w.tawss.size();
  result["tawss_mean"] = tawss_mean;
  result["osi_max"] = *std::max_element(w.osi.begin(), w.osi.end());
  return result;
}

// Time average of a column over the processed steps (trapezoidal; the value for one step).
double time_mean(const std::vector<double>& t, const std::vector<double>& v) {
  if (t.size() == 1 || t.back() == t.front()) return v.front();
  double sum = 0;
  for (size_t k = 0; k + 1 < t.size(); ++k) sum += 0.5 * (v[k] + v[k + 1]) * (t[k + 1] - t[k]);
  return sum / (t.back() - t.front());
}

// Each open boundary's mean flow and pressure, and each outlet's share of the outflow.
std::vector<BoundaryMean> boundary_means(const BoundaryFaces& faces, const Table& boundaries) {
  std::vector<BoundaryMean> out;
  const auto& t = boundaries.column("t");
  double outflow = 0;
  for (int tag : faces.tag_set()) {
    if (tag < 2) continue;
    const std::string name = faces.name(tag);
    out.push_back({name, tag, time_mean(t, boundaries.column("Q_" + name)), time_mean(t, boundaries.column("p_" + name)),
                   0});
    if (tag >= 3) outflow += out.back().flow;
  }
  for (auto& b : out) b.share = outflow != 0 ? b.flow / outflow : std::nan("");
  return out;
}

// report.html (and its sidecars) from the results, the solver's records and the images;
// returns the number of images it shows.
size_t write_report(const Parameters& p, const RunInput& in, const ProvenanceHooks& hooks, const json& result,
                    SolverRecords& solver, const StepRecords& rec, std::vector<PlotEntry> plots, json& facts,
                    const fs::path& tmp) {
  const RunFolder& run = in.run;
  ReportInput rep;
  rep.case_name = p.get_text("report/case").empty() ? fs::path(run.folder()).filename().string() : p.get_text("report/case");
  rep.result = result;
  facts["interval_s"] = result["interval"];
  facts["length_unit_assumed"] = "m";
  if (hooks.record_facts) hooks.record_facts(facts);
  if (hooks.provenance) rep.provenance = hooks.provenance();
  if (hooks.used_prm) rep.used_prm = hooks.used_prm();
  const std::string solver_prov = run.file("fsi.provenance.json");
  if (fs::exists(solver_prov)) {
    try {
      rep.solver_provenance = json::parse(read_text_file(solver_prov));
    } catch (const json::exception&) {
      log::warning("'{}' is not valid JSON; left out of the report", solver_prov);
    }
  }
  rep.solver_summary = std::move(solver.summary);
  rep.events = std::move(solver.events);
  rep.plots = std::move(plots);
  rep.images = rec.images;
  rep.boundaries = boundary_means(in.faces, rec.boundaries);
  if (p.get_bool("images/enabled")) {
    rep.images.push_back({rec.indices.last_time(), "TAWSS", "images/tawss.png"});
    rep.images.push_back({rec.indices.last_time(), "OSI", "images/osi.png"});
  }
  rep.whole_cycle = result["whole_cycle"].get<bool>();
  rep.period = p.get_real("wss/period");
  write_text_file((tmp / "report.html").string(), report_html(rep));
  if (hooks.write_sidecars) hooks.write_sidecars((tmp / "report.html").string());
  return rep.images.size();
}

}  // namespace

json postprocess_run(const Parameters& p, const PostPaths& paths, const ProvenanceHooks& hooks) {
  json facts = json::object();
  const RunInput in = open_run(paths, hooks);
  const auto steps = select_steps(in.run, p);
  const bool images = p.get_bool("images/enabled");
  const auto image_steps = images ? select_image_steps(in.run, steps, p) : std::vector<size_t>{};
  check_output_and_display(paths, images);
  std::optional<Table> zero_d;
  if (!paths.circulation.empty()) zero_d = read_circulation_table(paths.circulation);
  const double mu = viscosity_of(p, in.run, facts);
  const MeshTools tools(in.run, in.faces, p);
  const Probes probes = place_probes(p, in, steps, tools);

  StagingFolder staging(paths.out);
  const StepContext context{in.run, in.faces, tools, probes, staging.path(), mu, p.get_real("q_criterion/level")};
  std::unique_ptr<XdmfWriter> volume;
  if (p.get_bool("q_criterion/write_volume")) {
    volume = std::make_unique<XdmfWriter>(MPI_COMM_SELF, staging.path().string(), "volume");
    volume->write_mesh({in.run.points(), in.run.hexes(), "Hexahedron", 8});
  }
  StepRecords records(in.faces, tools.wall.nodes.size());
  const ImageSetup image = image_setup(p, in.run, image_steps, probes.landmarks);
  log::Progress progress("postprocessing steps", static_cast<long>(steps.size()));
  for (size_t s : steps) {
    process_step(context, image, volume.get(), s, records);
    progress.step();
  }
  progress.finish();

  const WallIndexResult wall = write_wall_indices(p, context, image, records);
  write_step_tables(context, records);
  SolverRecords solver = copy_solver_records(in.run, staging.path());
  const StepTables tables{records.boundaries, records.cvs, records.bench, records.wss_stats};
  auto plots = write_plots(staging.path(), tables, in.faces, solver.monitor.get());
  if (zero_d && solver.monitor) {
    const auto extra = plot_inflow_against_0d(staging.path(), *solver.monitor, *zero_d, paths.circulation);
    plots.insert(plots.end(), extra.begin(), extra.end());
  }
  const size_t plot_count = plots.size();
  const json result = run_result(p, in, probes, records, wall, steps.size(), mu);
  write_text_file((staging.path() / "post.json").string(), result.dump(2) + "\n");
  const size_t image_count =
      write_report(p, in, hooks, result, solver, records, std::move(plots), facts, staging.path());
  staging.commit();
  log::info("wrote {} ({} steps, {} images, {} plots)", staging.final_path().string(), steps.size(), image_count,
            plot_count);
  return result;
}

}  // namespace pulmo::post
