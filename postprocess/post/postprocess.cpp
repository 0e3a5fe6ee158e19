#include "postprocess/post/postprocess.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <vtkAppendPolyData.h>
#include <vtkContourFilter.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSphereSource.h>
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

std::string fmt_point(const Vec3& x) { return fmt::format("({:.5g}, {:.5g}, {:.5g})", x[0], x[1], x[2]); }

Vec3 normalised(Vec3 v, const std::string& what) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  require_input(l > 0, what + " is the zero vector");
  for (double& x : v) x /= l;
  return v;
}

Vec3 along(const Vec3& c, const Vec3& n, double s) { return {c[0] + s * n[0], c[1] + s * n[1], c[2] + s * n[2]}; }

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

double viscosity_of(const Parameters& p, const RunFolder& run, json& facts) {
  double mu = p.get_real("physics/viscosity");
  std::string from = p.was_set("physics/viscosity") ? "the parameter physics/viscosity" : "the default";
  const std::string used = run.file("fsi.used.prm");
  if (!p.was_set("physics/viscosity") && fs::exists(used)) {
    std::istringstream in(read_text_file(used));
    std::string line;
    const std::regex key(R"(^\s*set\s+(dynamic_)?viscosity\s*=\s*([-+0-9.eE]+))");
    std::smatch m;
    while (std::getline(in, line))
      if (std::regex_search(line, m, key)) {
        mu = std::stod(m[2]);
        from = used;
        break;
      }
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
  const std::string used = run.file("fsi.used.prm");
  double eps = 2.5e-3;
  std::string from = "the default (thesis 4.1)";
  if (fs::exists(used)) {
    std::istringstream in(read_text_file(used));
    std::string line;
    const std::regex key(R"(^\s*set\s+half thickness\s*=\s*([-+0-9.eE]+))");
    std::smatch m;
    while (std::getline(in, line))
      if (std::regex_search(line, m, key)) {
        eps = std::stod(m[1]);
        from = used;
        break;
      }
  }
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

struct Landmarks {
  ValveFrame valve;
  std::string valve_source;
  Sphere upstream, downstream, bifurcation;
  std::string bifurcation_source;
  Vec3 slice_origin{};
  double slice_radius = 0;
};

Landmarks place_landmarks(const Parameters& p, const RunFolder& run, const std::vector<size_t>& steps,
                          const BoundaryFaces& faces, const BoundaryIntegrator& integrator) {
  Landmarks L;
  std::string valve_file;
  for (size_t s : steps)
    if (!(valve_file = run.valve_file(s)).empty()) break;
  if (!valve_file.empty()) {
    auto valve = read_surface(valve_file);
    L.valve = valve_frame(valve, valve_file);
    L.valve_source = valve_file;
  }
  const bool given = !p.get_real_list("valve/centre").empty();
  if (given) {
    L.valve.centre = p.get_point("valve/centre");
    L.valve_source = "parameters";
  }
  if (!p.get_real_list("valve/normal").empty()) L.valve.normal = normalised(p.get_point("valve/normal"), "valve/normal");
  if (p.get_real("valve/radius") > 0) L.valve.radius = p.get_real("valve/radius");
  require_input(!valve_file.empty() || (given && !p.get_real_list("valve/normal").empty() && L.valve.radius > 0),
                fmt::format("run folder '{}' holds no valve-NNNNNN.vtp for the processed steps: give valve/centre, "
                            "valve/normal and valve/radius",
                            run.folder()));
  const double R = L.valve.radius;
  require_input(R > 0, "the valve radius is zero: give valve/radius");
  const double offset = p.get_real("control_volumes/offset") > 0 ? p.get_real("control_volumes/offset") : R;
  const double radius = p.get_real("control_volumes/radius") > 0 ? p.get_real("control_volumes/radius") : 0.4 * R;
  L.upstream = {p.get_real_list("control_volumes/upstream_centre").empty()
                    ? along(L.valve.centre, L.valve.normal, -offset)
                    : p.get_point("control_volumes/upstream_centre"),
                radius};
  L.downstream = {p.get_real_list("control_volumes/downstream_centre").empty()
                      ? along(L.valve.centre, L.valve.normal, offset)
                      : p.get_point("control_volumes/downstream_centre"),
                  radius};
  const double slice_offset = p.get_real("slice/offset") > 0 ? p.get_real("slice/offset") : 0.5 * R;
  L.slice_origin = along(L.valve.centre, L.valve.normal, -slice_offset);
  L.slice_radius = p.get_real("slice/radius") > 0 ? p.get_real("slice/radius") : 1.5 * R;
  if (!p.get_real_list("bifurcation/centre").empty()) {
    L.bifurcation.centre = p.get_point("bifurcation/centre");
    L.bifurcation_source = "parameters";
    L.bifurcation.radius = p.get_real("bifurcation/radius");
    require_input(L.bifurcation.radius > 0, "bifurcation/centre is given: give bifurcation/radius too");
  } else {
    std::vector<long long> inlet;
    std::vector<std::pair<double, std::vector<long long>>> outlets;
    for (int t : faces.tag_set()) {
      std::vector<long long> nodes;
      for (size_t f = 0; f < faces.quads.size(); ++f)
        if (faces.tags[f] == t) nodes.insert(nodes.end(), faces.quads[f].begin(), faces.quads[f].end());
      if (t == 2) inlet = nodes;
      if (t >= 3) outlets.push_back({integrator.area(t), nodes});
    }
    require_input(!inlet.empty(), "the mesh has no inlet (CellEntityIds 2): give bifurcation/centre");
    std::sort(outlets.begin(), outlets.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<std::vector<long long>> ends;
    for (auto& o : outlets) ends.push_back(o.second);
    const auto b = find_bifurcation(run.points(), run.hexes(), inlet, ends, integrator.nodes());
    L.bifurcation.centre = b.centre;
    L.bifurcation.radius = p.get_real("bifurcation/radius") > 0 ? p.get_real("bifurcation/radius") : 0.5 * b.wall_distance;
    L.bifurcation_source = "automatic (Fermat-Steiner point of inlet and two largest outlets)";
  }
  return L;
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

vtkSmartPointer<vtkPolyData> landmark_spheres(const Landmarks& L) {
  auto append = vtkSmartPointer<vtkAppendPolyData>::New();
  int id = 0;
  for (const Sphere* s : {&L.upstream, &L.downstream, &L.bifurcation}) {
    auto src = vtkSmartPointer<vtkSphereSource>::New();
    src->SetCenter(s->centre[0], s->centre[1], s->centre[2]);
    src->SetRadius(s->radius);
    src->SetThetaResolution(24);
    src->SetPhiResolution(16);
    src->Update();
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->ShallowCopy(src->GetOutput());
    poly->GetPointData()->Initialize();
    std::vector<double> tag(poly->GetNumberOfPoints(), id++);
    poly->GetPointData()->AddArray(point_array("LandmarkId", 1, tag));
    append->AddInputData(poly);
  }
  append->Update();
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->ShallowCopy(append->GetOutput());
  set_length_unit(out, "m");
  return out;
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
  auto plot = [&](const std::string& csv, const Table& table, std::vector<PlotSeries> series, const std::string& title,
                  const std::string& ylabel, const std::string& name) {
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
    if (monitor->has("ode_fluid"))
      plot("monitor.csv", *monitor, {{"ode_fluid", "fluid stress jump term", 1}},
           "transvalvular fluid stress jump (thesis fig. 4.13)", "[N]", "fluid_stress_jump");
  }
  return plots;
}

}  // namespace

json postprocess_run(const Parameters& p, const PostPaths& paths, const ProvenanceHooks& hooks) {
  json facts = json::object();
  RunFolder run(paths.run);
  const std::string mesh_file = resolve_mesh_file(paths.mesh, run);
  log::info("run folder {}: {} output steps in [{}, {}] s, {} points, {} hexahedra; mesh {}", run.folder(),
            run.steps().size(), run.steps().front().t, run.steps().back().t, run.n_points(), run.n_cells(), mesh_file);
  const BoundaryFaces faces = read_boundary_faces(mesh_file, run);
  if (hooks.add_input) {
    hooks.add_input(mesh_file);
    for (const char* f : {"fields.xdmf", "fields-mesh.h5", "monitor.csv", "summary.json", "fsi.used.prm"})
      if (fs::exists(run.file(f))) hooks.add_input(run.file(f));
  }
  log::info("length unit: metres (the run folder is SI; {} matches its points)", mesh_file);
  const auto steps = select_steps(run, p);
  const bool images = p.get_bool("images/enabled");
  const auto image_steps = images ? select_image_steps(run, steps, p) : std::vector<size_t>{};
  const char* display = std::getenv("DISPLAY");
  require_input(!images || (display && *display),
                "images need an X display and none is set (pulmo-post runs itself under xvfb-run when it is "
                "installed): install the Debian package 'xvfb', or set images/enabled = false");
  const std::string out_issue = final_name_busy(paths.out);
  require_input(out_issue.empty(), fmt::format("output folder '{}': {}", paths.out, out_issue));
  const double mu = viscosity_of(p, run, facts);

  // Geometry-only set-up, once.
  const BoundaryIntegrator integrator(run.points(), faces);
  const WallSurface wall = make_wall_surface(run.points(), faces, integrator);
  const NodalGradient nodal(run.points(), run.hexes());
  const bool fit = p.get_text("wss/gradient") == "quadratic_fit";
  std::unique_ptr<QuadraticFitGradient> boundary_fit;
  if (fit) {
    boundary_fit = std::make_unique<QuadraticFitGradient>(run.points(), run.hexes(), integrator.nodes());
    if (boundary_fit->linear_fallbacks())
      log::warning("{} boundary points have too few neighbours for a quadratic fit: linear fit there",
                   boundary_fit->linear_fallbacks());
  }
  const Landmarks L = place_landmarks(p, run, steps, faces, integrator);
  auto grid = run.grid();
  auto locator = vtkSmartPointer<vtkStaticCellLocator>::New();
  locator->SetDataSet(grid);
  locator->BuildLocator();
  const double max_out = p.get_real("control_volumes/max_outside_fraction");
  const SphereMean cv_up(grid, locator, L.upstream, max_out, "upstream control volume");
  const SphereMean cv_down(grid, locator, L.downstream, max_out, "downstream control volume");
  const SphereMean cv_bif(grid, locator, L.bifurcation, max_out, "bifurcation sphere");
  const SliceMax slice(run.points(), run.hexes(), L.slice_origin, L.valve.normal, L.slice_radius, "velocity slice");
  // The valve band probe is an add-on: a geometry it cannot place its lines in (no valve
  // files, lines outside the domain) is reported and skipped, not fatal.
  std::unique_ptr<ValveBandProbe> band_probe;
  if (p.get_bool("valve_band/enabled")) {
    vtkSmartPointer<vtkPolyData> first_valve;
    for (size_t s : steps)
      if ((first_valve = step_valves(run, s))) break;
    if (!first_valve) {
      log::warning("valve band: the run has no valve-NNNNNN.vtp for the processed steps; skipped");
    } else {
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
        band_probe = std::make_unique<ValveBandProbe>(grid, locator, L.valve, vb, first_valve, "valve band");
        log::info("valve band: {} lines of half length {:.4g} m, eps = {:.4g} m, h = {:.4g} m, band |phi| <= {:.4g} m",
                  band_probe->line_count(), vb.half_length, vb.half_thickness, band_probe->cell_size(),
                  band_probe->band());
      } catch (const InputError& e) {
        log::warning("valve band skipped: {}", e.what());
      }
    }
  }
  log::info("valve centre {} m, axis {}, radius {:.4g} m (from {})", fmt_point(L.valve.centre), fmt_point(L.valve.normal),
            L.valve.radius, L.valve_source);
  log::info("control volumes: upstream {} m, downstream {} m, radius {:.4g} m", fmt_point(L.upstream.centre),
            fmt_point(L.downstream.centre), L.upstream.radius);
  log::info("bifurcation sphere {} m, radius {:.4g} m ({})", fmt_point(L.bifurcation.centre), L.bifurcation.radius,
            L.bifurcation_source);

  // Everything is written into a hidden sibling folder, renamed at the end.
  const fs::path final_out = fs::absolute(paths.out).lexically_normal();
  const fs::path tmp = final_out.parent_path() / fmt::format(".{}.partial-{}", final_out.filename().string(), getpid());
  fs::remove_all(tmp);
  ensure_directory(tmp.string());
  struct Cleanup {
    fs::path dir;
    bool keep = false;
    ~Cleanup() {
      std::error_code ec;
      if (!keep) fs::remove_all(dir, ec);
    }
  } cleanup{tmp};
  for (const char* sub : {"wall", "q", "plots", "images", "snapshots"}) ensure_directory((tmp / sub).string());

  std::unique_ptr<XdmfWriter> volume;
  if (p.get_bool("q_criterion/write_volume")) {
    volume = std::make_unique<XdmfWriter>(MPI_COMM_SELF, tmp.string(), "volume");
    volume->write_mesh({run.points(), run.hexes(), "Hexahedron", 8});
  }

  // Tables.
  const auto tags = faces.tag_set();
  std::vector<std::string> bcols{"t"};
  for (int t : tags) bcols.push_back("Q_" + faces.name(t));
  for (int t : tags) bcols.push_back("p_" + faces.name(t));
  for (int t : tags)
    for (const char* part : {"Fp", "Fv"})
      for (const char* c : {"x", "y", "z"}) bcols.push_back(fmt::format("{}_{}_{}", part, faces.name(t), c));
  Table boundaries(bcols);
  Table cvs({"t", "p_upstream", "p_downstream", "p_jump", "p_inlet", "p_outlet", "dp_overall"});
  Table bench({"t", "max_velocity_slice", "p_bifurcation"});
  Table wss_stats({"t", "wss_mean", "wss_max", "q_max"});
  Table band_table({"t", "dp_lines", "dp_band", "band_fraction", "band_fraction_min", "band_fraction_max", "lines"});
  WallShearIndices indices(wall.nodes.size());
  std::vector<std::pair<double, std::string>> wall_files, iso_files;
  std::vector<ImageEntry> image_list;
  std::unique_ptr<ImageRenderer> renderer;
  Vec3 mesh_centre{};
  const Vec3 view_normal = viewing_normal(run.points(), L.valve.normal, mesh_centre);
  View view;
  view.focal = mesh_centre;
  view.normal = view_normal;
  view.up = L.valve.normal;
  if (images)
    renderer = std::make_unique<ImageRenderer>(static_cast<int>(p.get_int("images/width")),
                                               static_cast<int>(p.get_int("images/height")));
  const double q_level = p.get_real("q_criterion/level");
  std::vector<double> grad, bgrad;
  log::Progress progress("postprocessing steps", static_cast<long>(steps.size()));
  for (size_t s : steps) {
    const RunStep& step = run.steps()[s];
    const StepFields f = run.read_fields(s);
    nodal.compute(f.velocity.data(), 3, grad);
    const auto q = q_criterion_field(grad);
    const auto speed = speed_of(f.velocity);
    if (fit) {
      boundary_fit->compute(f.velocity.data(), bgrad);
    } else {
      bgrad.resize(integrator.nodes().size() * 9);
      for (size_t k = 0; k < integrator.nodes().size(); ++k)
        std::copy_n(&grad[9 * integrator.nodes()[k]], 9, &bgrad[9 * k]);
    }
    if (volume) volume->write_step(step.t, step.index, {{"Q", 1, false, q}, {"velocity_magnitude", 1, false, speed}});

    // Q isosurface coloured by |u|.
    auto g = vtkSmartPointer<vtkUnstructuredGrid>::New();
    g->ShallowCopy(grid);
    g->GetPointData()->AddArray(point_array("velocity", 3, f.velocity));
    g->GetPointData()->AddArray(point_array("pressure", 1, f.pressure));
    g->GetPointData()->AddArray(point_array("velocity_magnitude", 1, speed));
    g->GetPointData()->AddArray(point_array("Q", 1, q));
    auto contour = vtkSmartPointer<vtkContourFilter>::New();
    contour->SetInputData(g);
    contour->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Q");
    contour->SetValue(0, q_level);
    contour->ComputeNormalsOff();
    contour->Update();
    auto iso = vtkSmartPointer<vtkPolyData>::New();
    iso->ShallowCopy(contour->GetOutput());
    iso->GetPointData()->RemoveArray("pressure");
    set_length_unit(iso, "m");
    const std::string iso_name = fmt::format("q/q-isosurface-{:06d}.vtp", step.index);
    write_vtk_xml(iso, (tmp / iso_name).string());
    iso_files.push_back({step.t, iso_name});

    // Wall shear stress.
    const auto tau = wall_shear_stress(wall, integrator, bgrad, mu);
    indices.add(step.t, tau);
    auto wall_step = vtkSmartPointer<vtkPolyData>::New();
    wall_step->ShallowCopy(wall.surface);
    wall_step->GetPointData()->AddArray(point_array("WSS", 3, tau));
    const auto wss_mag = speed_of(tau);
    wall_step->GetPointData()->AddArray(point_array("WSS_magnitude", 1, wss_mag));
    set_length_unit(wall_step, "m");
    const std::string wall_name = fmt::format("wall/wss-{:06d}.vtp", step.index);
    write_vtk_xml(wall_step, (tmp / wall_name).string());
    wall_files.push_back({step.t, wall_name});
    double wmean = 0, wmax = 0;
    for (double v : wss_mag) wmean += v / wss_mag.size(), wmax = std::max(wmax, v);
    wss_stats.add_row({step.t, wmean, wmax, *std::max_element(q.begin(), q.end())});

    // Boundary integrals.
    const auto Q = integrator.flow_rates(f.velocity);
    const auto pm = integrator.mean_pressures(f.pressure);
    const auto F = integrator.forces(f.pressure, bgrad, mu);
    std::vector<double> row{step.t};
    for (int t : tags) row.push_back(Q.at(t));
    for (int t : tags) row.push_back(pm.at(t));
    for (int t : tags) {
      for (double v : F.at(t).pressure) row.push_back(v);
      for (double v : F.at(t).viscous) row.push_back(v);
    }
    boundaries.add_row(row);
    double p_out = 0, a_out = 0;
    for (int t : tags)
      if (t >= 3) p_out += pm.at(t) * integrator.area(t), a_out += integrator.area(t);
    const double p_in = pm.count(2) ? pm.at(2) : std::nan("");
    p_out = a_out > 0 ? p_out / a_out : std::nan("");
    const double up = cv_up.mean(f.pressure), down = cv_down.mean(f.pressure);
    cvs.add_row({step.t, up, down, up - down, p_in, p_out, p_in - p_out});
    bench.add_row({step.t, slice.max_speed(f.velocity), cv_bif.mean(f.pressure)});
    if (band_probe) {
      const auto valves = step_valves(run, s);
      const ValveBandResult b = valves ? band_probe->evaluate(f.pressure, valves) : ValveBandResult{};
      const double nan = std::nan("");
      if (valves)
        band_table.add_row({step.t, b.dp_total, b.dp_band, b.fraction, b.fraction_min, b.fraction_max,
                            static_cast<double>(b.lines)});
      else
        band_table.add_row({step.t, nan, nan, nan, nan, nan, 0});
    }

    if (std::find(image_steps.begin(), image_steps.end(), s) != image_steps.end()) {
      const std::string snap = fmt::format("snapshots/fields-{:06d}.vtu", step.index);
      set_length_unit(g, "m");
      write_vtk_xml(g, (tmp / snap).string());
      vtkSmartPointer<vtkPolyData> valve;  // every valve of the step, in one surface
      if (const auto vfs = run.valve_files(s); !vfs.empty()) {
        auto append = vtkSmartPointer<vtkAppendPolyData>::New();
        for (const auto& vf : vfs) append->AddInputData(read_surface(vf));
        append->Update();
        valve = append->GetOutput();
      }
      const auto made = render_step_images(*renderer, L, view, static_cast<int>(p.get_int("images/streamline_seeds")),
                                           q_level, {g, wall.surface, wall_step, iso, valve}, step, tmp);
      image_list.insert(image_list.end(), made.begin(), made.end());
    }
    progress.step();
  }
  progress.finish();

  // Time-averaged wall indices.
  std::vector<double> tawss, osi, rrt, mean_vec;
  indices.result(tawss, osi, rrt, mean_vec);
  auto wall_idx = vtkSmartPointer<vtkPolyData>::New();
  wall_idx->ShallowCopy(wall.surface);
  wall_idx->GetPointData()->AddArray(point_array("TAWSS", 1, tawss));
  wall_idx->GetPointData()->AddArray(point_array("OSI", 1, osi));
  wall_idx->GetPointData()->AddArray(point_array("RRT", 1, rrt));
  wall_idx->GetPointData()->AddArray(point_array("WSS_time_average", 3, mean_vec));
  set_length_unit(wall_idx, "m");
  write_vtk_xml(wall_idx, (tmp / "wall/wall-indices.vtp").string());
  const double period = p.get_real("wss/period");
  const bool whole_cycle = period > 0 && indices.interval() >= period * (1 - 1e-6);
  if (!whole_cycle)
    log::warning("TAWSS, OSI and RRT average over [{}, {}] s, shorter than the period {} s: partial-cycle indices",
                 indices.first_time(), indices.last_time(), period);
  if (images) {
    renderer->surface(wall_idx, "TAWSS", "TAWSS [Pa]", view, "time-averaged WSS", (tmp / "images/tawss.png").string());
    renderer->surface(wall_idx, "OSI", "OSI", view, "oscillatory shear index", (tmp / "images/osi.png").string());
  }
  write_pvd((tmp / "wss.pvd").string(), wall_files);
  write_pvd((tmp / "q-isosurface.pvd").string(), iso_files);
  write_vtk_xml(landmark_spheres(L), (tmp / "landmarks.vtp").string());

  write_csv(boundaries, (tmp / "boundaries.csv").string());
  write_csv(cvs, (tmp / "control_volumes.csv").string());
  write_csv(bench, (tmp / "benchmarks.csv").string());
  write_csv(wss_stats, (tmp / "wss.csv").string());
  if (band_probe) write_csv(band_table, (tmp / "valve_band.csv").string());
  const StepTables tables{boundaries, cvs, bench, wss_stats};

  // Solver outputs shown as the solver computed them.
  Table monitor;
  const std::string monitor_file = run.file("monitor.csv");
  const bool have_monitor = fs::exists(monitor_file);
  if (have_monitor) {
    monitor = read_csv(monitor_file);
    write_csv(monitor, (tmp / "monitor.csv").string());
  } else {
    log::warning("run folder has no monitor.csv: no c(t) or fluid stress jump plots");
  }
  json summary_json = json::object();
  const auto events = read_valve_events(run.file("summary.json"), summary_json);
  {
    std::string csv = "kind,start,end,jump_at_start_Pa\n";
    for (const auto& e : events) csv += fmt::format("{},{:.17g},{:.17g},{:.17g}\n", e.kind, e.start, e.end, e.jump_at_start_Pa);
    write_text_file((tmp / "valve_events.csv").string(), csv);
  }

  const auto plots = write_plots(tmp, tables, faces, have_monitor ? &monitor : nullptr);

  // Run-level results.
  json result;
  result["unit"] = "SI";
  result["run"] = run.folder();
  result["mesh"] = fs::absolute(mesh_file).string();
  result["steps_processed"] = steps.size();
  result["interval"] = {indices.first_time(), indices.last_time()};
  result["whole_cycle"] = whole_cycle;
  result["viscosity_Pa_s"] = mu;
  result["valve"] = {{"centre", L.valve.centre}, {"normal", L.valve.normal}, {"radius", L.valve.radius},
                     {"source", L.valve_source}};
  result["control_volumes"] = {{"upstream", L.upstream.centre}, {"downstream", L.downstream.centre},
                               {"radius", L.upstream.radius},
                               {"outside_fraction", {cv_up.outside_fraction(), cv_down.outside_fraction()}}};
  result["slice"] = {{"origin", L.slice_origin}, {"normal", L.valve.normal}, {"radius", L.slice_radius},
                     {"cut_points", slice.cut_points()}};
  result["bifurcation"] = {{"centre", L.bifurcation.centre}, {"radius", L.bifurcation.radius},
                           {"source", L.bifurcation_source}, {"outside_fraction", cv_bif.outside_fraction()}};
  if (band_probe)
    result["valve_band"] = {{"half_thickness", band_probe->band() - band_probe->cell_size()},
                            {"cell_size", band_probe->cell_size()},
                            {"band", band_probe->band()},
                            {"lines", band_probe->line_count()},
                            {"half_length", band_probe->half_length()},
                            {"radii", p.get_real_list("valve_band/radii")},
                            {"azimuths", p.get_int("valve_band/azimuths")}};
  result["q_level"] = q_level;
  result["wss_gradient"] = p.get_text("wss/gradient");
  const auto& mv = bench.column("max_velocity_slice");
  const auto& pj = cvs.column("p_jump");
  result["max_velocity_slice_peak"] = *std::max_element(mv.begin(), mv.end());
  result["p_jump_peak"] = *std::max_element(pj.begin(), pj.end());
  double tawss_mean = 0;
  for (double v : tawss) tawss_mean += v / tawss.size();
  result["tawss_mean"] = tawss_mean;
  result["osi_max"] = *std::max_element(osi.begin(), osi.end());
  write_text_file((tmp / "post.json").string(), result.dump(2) + "\n");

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
  rep.solver_summary = summary_json;
  rep.events = events;
  rep.plots = plots;
  rep.images = image_list;
  if (images) {
    rep.images.push_back({indices.last_time(), "TAWSS", "images/tawss.png"});
    rep.images.push_back({indices.last_time(), "OSI", "images/osi.png"});
  }
  rep.whole_cycle = whole_cycle;
  rep.period = period;
  write_text_file((tmp / "report.html").string(), report_html(rep));
  if (hooks.write_sidecars) hooks.write_sidecars((tmp / "report.html").string());

  // All written: replace the final folder in one rename.
  if (fs::exists(final_out)) fs::remove_all(final_out);
  fs::rename(tmp, final_out);
  cleanup.keep = true;
  log::info("wrote {} ({} steps, {} images, {} plots)", final_out.string(), steps.size(), rep.images.size(), plots.size());
  return result;
}

}  // namespace pulmo::post
