#include "solver/fsi/bc/boundary_conditions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <fmt/format.h>

#include "pipeline/tags.hpp"
#include "solver/fsi/kernels/q1_hex.hpp"

namespace pulmo::fsi::bc {

void declare_parameters(Parameters& prm) {
  prm.text("boundary conditions/wall", "wall", "boundaries with no-slip (names or tags, comma separated)")
      .text("boundary conditions/pressure", "",
            "pressure boundaries 'name: source; ...', source a bc.csv column, a number [Pa] or an expression "
            "of t; traction sigma n = -p n")
      .text("boundary conditions/flow", "",
            "velocity inlets from a flow rate into the domain 'name: source; ...' [m^3/s]")
      .selection("boundary conditions/flow profile", "developed", {"developed", "flat"},
                 "inlet profile: fully developed for the face's shape (-Lap w = 1, w = 0 on the rim) or flat")
      .text("boundary conditions/velocity", "",
            "velocity boundaries 'name: ux, uy, uz; ...', expressions of x, y, z, t [m/s]")
      .text("boundary conditions/resistance", "",
            "resistance outlets 'name: R; ...' [Pa s/m^3] on pressure boundaries: p = p_d + R Q, p_d the "
            "boundary's pressure source, Q its outflow (implicit)")
      .text("boundary conditions/rcr", "",
            "RCR (Windkessel) outlets 'name: Rp, C, Rd; ...' [Pa s/m^3, m^3/Pa, Pa s/m^3] on pressure boundaries: "
            "p = p_d + Rp Q + P_C, C dP_C/dt = Q - P_C / Rd (implicit, BDF1)")
      .real("boundary conditions/backflow beta", 1.0, "",
            "backflow stabilisation coefficient beta on pressure boundaries (thesis 2.5.1)", 0.0, 10.0)
      .selection("boundary conditions/inlet treatment", "backflow", {"backflow", "tangential", "total pressure", "none"},
                 "flow entering through a pressure inlet (the boundary named inlet, else tag 2): the thesis's "
                 "backflow term beta rho (u.n)_- u on the whole velocity (a loss of about beta rho u_n^2), on its "
                 "tangential part only, the inlet pressure taken as a total pressure p + rho |u|^2 / 2, or nothing "
                 "(solver/fsi/README.md 'Pressure inlets')");
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!trim(item).empty()) out.push_back(trim(item));
  return out;
}

// "name: value" -> (name, value)
std::pair<std::string, std::string> split_entry(const std::string& entry, const std::string& where) {
  const auto colon = entry.find(':');
  require_input(colon != std::string::npos,
                fmt::format("{}: entry '{}' needs the form 'boundary: value'", where, entry));
  return {trim(entry.substr(0, colon)), trim(entry.substr(colon + 1))};
}

std::set<GlobalIndex> face_nodes(const mesh::HexMesh& mesh, int tag) {
  std::set<GlobalIndex> s;
  for (const auto& f : mesh.faces)
    if (f.tag == tag) s.insert(f.nodes.begin(), f.nodes.end());
  return s;
}

std::set<GlobalIndex> rim_nodes(const mesh::HexMesh& mesh, int tag) {
  const auto mine = face_nodes(mesh, tag);
  std::set<GlobalIndex> rim;
  for (const auto& f : mesh.faces)
    if (f.tag != tag)
      for (auto n : f.nodes)
        if (mine.count(n)) rim.insert(n);
  return rim;
}

void face_geometry(const mesh::HexMesh& mesh, Boundary& b) {
  Vec3 normal = Vec3::Zero(), centroid = Vec3::Zero();
  double area = 0, flux = 0;
  for (const auto& f : mesh.faces) {
    if (f.tag != b.tag) continue;
    std::array<Vec3, 4> x;
    for (int a = 0; a < 4; ++a) x[a] = mesh.points[f.nodes[a]];
    for (const auto& qp : kernels::quad_gauss_2x2()) {
      const auto g = kernels::quad_geometry(x, qp.xi[0], qp.xi[1]);
      const double da = g.area_jac * qp.weight;
      area += da;
      normal += da * g.normal;
      centroid += da * g.x;
      if (!b.profile.empty())
        for (int a = 0; a < 4; ++a) flux += da * g.n[a] * b.profile.at(f.nodes[a]);
    }
  }
  b.area = area;
  b.centroid = centroid / area;
  b.mean_normal = normal.normalized();
  b.profile_flux = flux;
}

}  // namespace

std::map<GlobalIndex, double> flat_profile(const mesh::HexMesh& mesh, int tag) {
  const auto rim = rim_nodes(mesh, tag);
  std::map<GlobalIndex, double> w;
  for (auto n : face_nodes(mesh, tag)) w[n] = rim.count(n) ? 0.0 : 1.0;
  return w;
}

std::map<GlobalIndex, double> developed_profile(const mesh::HexMesh& mesh, int tag) {
  const auto nodes = face_nodes(mesh, tag);
  const auto rim = rim_nodes(mesh, tag);
  std::map<GlobalIndex, int> index;
  for (auto n : nodes)
    if (!rim.count(n)) index.emplace(n, static_cast<int>(index.size()));
  std::map<GlobalIndex, double> w;
  for (auto n : nodes) w[n] = 0.0;
  if (index.empty()) return w;
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(index.size()));
  for (const auto& f : mesh.faces) {
    if (f.tag != tag) continue;
    std::array<Vec3, 4> x;
    for (int a = 0; a < 4; ++a) x[a] = mesh.points[f.nodes[a]];
    for (const auto& qp : kernels::quad_gauss_2x2()) {
      const double s = qp.xi[0], t = qp.xi[1];
      const auto g = kernels::quad_geometry(x, s, t);
      const double ds[4] = {-(1 - t), 1 - t, t, -t}, dt[4] = {-(1 - s), -s, s, 1 - s};
      Eigen::Matrix2d m;
      m << g.ts.dot(g.ts), g.ts.dot(g.tt), g.tt.dot(g.ts), g.tt.dot(g.tt);
      const Eigen::Matrix2d minv = m.inverse();
      std::array<Vec3, 4> grad;
      for (int a = 0; a < 4; ++a) {
        const Eigen::Vector2d c = minv * Eigen::Vector2d(ds[a], dt[a]);
        grad[a] = c[0] * g.ts + c[1] * g.tt;
      }
      const double da = g.area_jac * qp.weight;
      for (int a = 0; a < 4; ++a) {
        auto ia = index.find(f.nodes[a]);
        if (ia == index.end()) continue;
        rhs[ia->second] += da * g.n[a];
        for (int b = 0; b < 4; ++b) {
          auto ib = index.find(f.nodes[b]);
          if (ib != index.end()) triplets.emplace_back(ia->second, ib->second, da * grad[a].dot(grad[b]));
        }
      }
    }
  }
  Eigen::SparseMatrix<double> k(rhs.size(), rhs.size());
  k.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(k);
  require_internal(solver.info() == Eigen::Success, "pulmo-fsi: the inlet-profile Poisson matrix is singular");
  const Eigen::VectorXd sol = solver.solve(rhs);
  for (const auto& [n, i] : index) w[n] = sol[i];
  return w;
}

BoundaryConditions::BoundaryConditions(const Parameters& prm, const mesh::HexMesh& mesh, const Table* bc_table,
                                       double t0, double t_end) {
  beta_ = prm.get_real("boundary conditions/backflow beta");
  inlet_treatment_ = prm.get_text("boundary conditions/inlet treatment");
  auto add = [&](const std::string& name, Kind kind, const std::string& where) -> Boundary& {
    const int tag = mesh.tag_of(name, where);
    require_input(!index_.count(tag), fmt::format("{}: boundary '{}' (tag {}) has two conditions", where,
                                                  mesh.name_of(tag), tag));
    index_[tag] = boundaries_.size();
    Boundary b;
    b.tag = tag;
    b.name = mesh.name_of(tag);
    b.kind = kind;
    boundaries_.push_back(std::move(b));
    return boundaries_.back();
  };
  const std::string w_where = "parameter 'boundary conditions/wall'";
  for (const auto& name : split(prm.get_text("boundary conditions/wall"), ',')) add(name, Kind::wall, w_where);
  const std::string p_where = "parameter 'boundary conditions/pressure'";
  const bool two_way = prm.has("circulation/coupling") && prm.get_text("circulation/coupling") == "two-way";
  for (const auto& e : split(prm.get_text("boundary conditions/pressure"), ';')) {
    const auto [name, source] = split_entry(e, p_where);
    auto& b = add(name, Kind::pressure, p_where);
    // Two-way: a 0D pressure name is the coupling's (CirculationLink), not a bc.csv column.
    const bool coupled = two_way && (source == source_rv || source == source_arterial || source == source_venous);
    if (coupled) b.circulation_source = source;
    b.signal.emplace(coupled ? std::string("0") : source, bc_table, p_where + " of " + name);
  }
  const std::string f_where = "parameter 'boundary conditions/flow'";
  const bool developed = prm.get_text("boundary conditions/flow profile") == "developed";
  for (const auto& e : split(prm.get_text("boundary conditions/flow"), ';')) {
    const auto [name, source] = split_entry(e, f_where);
    auto& b = add(name, Kind::flow, f_where);
    b.signal.emplace(source, bc_table, f_where + " of " + name);
    b.profile = developed ? developed_profile(mesh, b.tag) : flat_profile(mesh, b.tag);
  }
  const std::string v_where = "parameter 'boundary conditions/velocity'";
  for (const auto& e : split(prm.get_text("boundary conditions/velocity"), ';')) {
    const auto [name, source] = split_entry(e, v_where);
    add(name, Kind::velocity, v_where).velocity.emplace(source, v_where + " of " + name);
  }
  read_outlet_models(prm, mesh);
  for (int tag : mesh.tags())
    require_input(index_.count(tag),
                  fmt::format("{}: boundary '{}' (tag {}) has no condition in the parameter file (subsection "
                              "'boundary conditions': wall, pressure, flow or velocity)",
                              mesh.source, mesh.name_of(tag), tag));
  for (auto& b : boundaries_) {
    face_geometry(mesh, b);
    if (b.signal) b.signal->check_covers(t0, t_end);
    double low = 0, high = 0;
    for (int i = 0; b.signal && i <= 400; ++i) {
      const double v = (*b.signal)(t0 + (t_end - t0) * i / 400.0);
      low = i == 0 ? v : std::min(low, v);
      high = i == 0 ? v : std::max(high, v);
    }
    signal_range_.push_back(high - low);
    if (b.kind == Kind::flow)
      require_input(b.profile_flux > 0, fmt::format("{}: the inlet '{}' has no interior node for a flow profile",
                                                    mesh.source, b.name));
  }
  // Dirichlet nodes: inlets first, then walls override (no-slip wins on the rim).
  for (const auto& f : mesh.faces) {
    const auto& b = boundary(f.tag);
    if (b.kind == Kind::flow || b.kind == Kind::velocity)
      for (auto n : f.nodes) dirichlet_[n] = f.tag;
  }
  for (const auto& f : mesh.faces)
    if (boundary(f.tag).kind == Kind::wall)
      for (auto n : f.nodes) dirichlet_[n] = f.tag;
  // The inlet whose treatment 'inlet treatment' sets: named "inlet", else tag 2.
  for (const auto& b : boundaries_)
    if (b.name == "inlet" || (b.tag == tag_inlet && inlet_tag_ < 0)) inlet_tag_ = b.tag;
}

double BoundaryConditions::signal_change(double t, double t1) const {
  double change = 0;
  for (size_t i = 0; i < boundaries_.size(); ++i) {
    if (!(signal_range_[i] > 0)) continue;
    const TimeSignal& s = *boundaries_[i].signal;
    const double at = s(t);
    change = std::max({change, std::abs(s(t1) - at) / signal_range_[i], std::abs(s(0.5 * (t + t1)) - at) / signal_range_[i]});
  }
  return change;
}

void BoundaryConditions::read_outlet_models(const Parameters& prm, const mesh::HexMesh& mesh) {
  // name: numbers -> the pressure boundary's model; anything else names the bad entry.
  const auto read = [&](const std::string& key, size_t count, auto set) {
    const std::string where = "parameter 'boundary conditions/" + key + "'";
    for (const auto& e : split(prm.get_text("boundary conditions/" + key), ';')) {
      const auto [name, values] = split_entry(e, where);
      const int tag = mesh.tag_of(name, where);
      auto it = index_.count(tag) ? boundaries_.begin() + static_cast<std::ptrdiff_t>(index_.at(tag)) : boundaries_.end();
      require_input(it != boundaries_.end() && it->kind == Kind::pressure,
                    fmt::format("{}: '{}' is not a pressure boundary (its pressure source is the distal pressure p_d)",
                                where, name));
      require_input(it->outlet.kind == OutletModel::Kind::none,
                    fmt::format("{}: boundary '{}' has both a resistance and an RCR model", where, name));
      std::vector<double> v;
      for (const auto& x : split(values, ',')) {
        char* end = nullptr;
        v.push_back(std::strtod(x.c_str(), &end));
        require_input(end && *end == '\0' && std::isfinite(v.back()) && v.back() >= 0,
                      fmt::format("{}: '{}' of boundary '{}' is not a number >= 0", where, x, name));
      }
      require_input(v.size() == count, fmt::format("{}: boundary '{}' needs {} value{} ('{}')", where, name, count,
                                                   count > 1 ? "s" : "", values));
      set(it->outlet, v);
    }
  };
  read("resistance", 1, [](OutletModel& m, const std::vector<double>& v) {
    m.kind = OutletModel::Kind::resistance;
    m.r = v[0];
  });
  read("rcr", 3, [](OutletModel& m, const std::vector<double>& v) {
    m.kind = OutletModel::Kind::rcr;
    m.r_p = v[0];
    m.c = v[1];
    m.r_d = v[2];
  });
}

std::vector<int> BoundaryConditions::modelled_outlets() const {
  std::vector<int> tags;
  for (const auto& b : boundaries_)
    if (b.outlet.kind != OutletModel::Kind::none) tags.push_back(b.tag);
  return tags;
}

double OutletModel::implicit_resistance(double dt) const {
  if (kind == Kind::resistance) return r;
  if (kind == Kind::rcr) return r_p + r_d * dt / (r_d * c + dt);
  return 0;
}

double OutletModel::explicit_pressure(double dt, double capacitor_previous) const {
  return kind == Kind::rcr ? r_d * c * capacitor_previous / (r_d * c + dt) : 0.0;
}

double OutletModel::capacitor_pressure(double dt, double capacitor_previous, double flow) const {
  return kind == Kind::rcr ? (r_d * c * capacitor_previous + r_d * dt * flow) / (r_d * c + dt) : 0.0;
}

const Boundary& BoundaryConditions::boundary(int tag) const {
  auto it = index_.find(tag);
  require_internal(it != index_.end(), "pulmo-fsi: no boundary condition for tag " + std::to_string(tag));
  return boundaries_[it->second];
}

double BoundaryConditions::pressure(int tag, double t) const { return (*boundary(tag).signal)(t); }
double BoundaryConditions::flow_rate(int tag, double t) const { return (*boundary(tag).signal)(t); }

Vec3 BoundaryConditions::dirichlet_velocity(GlobalIndex input_node, const Vec3& x, double t) const {
  const auto& b = boundary(dirichlet_.at(input_node));
  switch (b.kind) {
    case Kind::wall:
      return Vec3::Zero();
    case Kind::velocity:
      return (*b.velocity)(x, t);
    case Kind::flow: {
      const double q = (*b.signal)(t);
      return -(q / b.profile_flux) * b.profile.at(input_node) * b.mean_normal;
    }
    case Kind::pressure:
      break;
  }
  throw InternalError("pulmo-fsi: a pressure boundary has no Dirichlet velocity");
}

kernels::FaceTreatment BoundaryConditions::face_treatment(int tag) const {
  if (tag != inlet_tag_ || inlet_treatment_ == "backflow") return {beta_, false, false};
  if (inlet_treatment_ == "tangential") return {beta_, true, false};
  if (inlet_treatment_ == "total pressure") return {0.0, false, true};
  return {0.0, false, false};  // none
}

}  // namespace pulmo::fsi::bc
