// ValveLevelSet: the valve at opening c, its signed distance, normal, opening field and
// curvature at any point, and the smeared delta.
#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <utility>

#include "pipeline/errors.hpp"
#include "pipeline/valve/surface_curvature.hpp"
#include "pipeline/valve/triangle_bvh.hpp"
#include "pipeline/valve/valve_geometry.hpp"

namespace pulmo::valve_geometry {

struct ValveLevelSet::Impl {
  Impl(const ValveSurface& s, const ValveLevelSetOptions& o)
      : surface(s), options(o), curvature_fit(static_cast<int>(s.closed_points.size()), s.triangles) {}

  ValveSurface surface;
  ValveLevelSetOptions options;
  SurfaceCurvature curvature_fit;
  double c = 0;
  // The tree's topology is built at the openings k * rebuild_drift only (the bin of c), and
  // refitted to c: the tree at a given c is then the same whatever c's history, so that a
  // restart continues bit for bit (a rebuild at the c reached would not).
  long built_bin = std::numeric_limits<long>::min();
  double area = 0;

  std::vector<Eigen::Vector3d> points;          // current vertex positions
  std::vector<Eigen::Vector3d> face_normals;    // unit, by winding
  std::vector<double> face_areas;
  std::vector<Eigen::Vector3d> vertex_pseudo;   // angle-weighted: the sign at a vertex
  std::vector<Eigen::Vector3d> vertex_normals;  // fitted (reported normal)
  std::vector<double> curvature, reference_curvature;

  // Edges: per triangle and local edge k (vertices k, k+1) the edge's index; per edge the
  // number of triangles holding it (1 = surface boundary) and their summed normals.
  std::vector<std::array<int, 3>> triangle_edges;
  std::vector<int> edge_triangle_count;
  std::vector<Eigen::Vector3d> edge_pseudo;
  std::vector<char> vertex_on_boundary;

  // One search tree per leaflet, each in a frame whose third axis is the leaflet's mean
  // normal: the boxes of a thin, tilted leaflet are then thin too, which halves the work
  // of a query on an open valve (an axis-aligned box of a tilted triangle is fat).
  struct LeafletTree {
    std::vector<int> triangles;       // global triangle index of each local one
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // global -> leaflet frame
    std::vector<Eigen::Vector3d> rotated;  // all points in this frame (only its own used)
    TriangleBvh tree;
  };
  std::vector<LeafletTree> trees;
  std::vector<std::pair<int, int>> tree_of_triangle;  // global -> (tree, local index)
  Eigen::Vector3d box_lo{0, 0, 0}, box_hi{0, 0, 0};

  void build_edges();
  void build_trees();
  void place_trees(bool rebuild, double c_topology);
  BvhHit closest(const Eigen::Vector3d& x, double limit, int hint_triangle) const;
  void move_to(double opening, bool rebuild_tree);
  Eigen::Vector3d sign_normal(int triangle, TriangleFeature feature) const;
  bool feature_on_boundary(int triangle, TriangleFeature feature) const;
  BandSample sample(const Eigen::Vector3d& x, const BvhHit& hit, double eps) const;
};

void ValveLevelSet::Impl::build_edges() {
  std::map<std::pair<int, int>, int> index;
  triangle_edges.resize(surface.triangles.size());
  for (size_t t = 0; t < surface.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = surface.triangles[t][k], b = surface.triangles[t][(k + 1) % 3];
      const auto key = std::minmax(a, b);
      auto [it, inserted] = index.emplace(key, static_cast<int>(edge_triangle_count.size()));
      if (inserted) edge_triangle_count.push_back(0);
      ++edge_triangle_count[it->second];
      triangle_edges[t][k] = it->second;
    }
  edge_pseudo.assign(edge_triangle_count.size(), Eigen::Vector3d::Zero());
  vertex_on_boundary.assign(surface.closed_points.size(), 0);
  for (const auto& [key, e] : index)
    if (edge_triangle_count[e] == 1) {
      vertex_on_boundary[key.first] = 1;
      vertex_on_boundary[key.second] = 1;
    }
}

void ValveLevelSet::Impl::move_to(double opening, bool rebuild_tree) {
  c = opening;
  const size_t n = surface.closed_points.size();
  points.resize(n);
  const bool has_g = surface.opening_field.size() == n;
  for (size_t i = 0; i < n; ++i)
    points[i] = has_g ? Eigen::Vector3d(surface.closed_points[i] + c * surface.opening_field[i])
                      : surface.closed_points[i];
  angle_weighted_normals(points, surface.triangles, vertex_pseudo, face_normals, face_areas);
  area = 0;
  for (double a : face_areas) area += a;
  for (auto& e : edge_pseudo) e.setZero();
  for (size_t t = 0; t < surface.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) edge_pseudo[triangle_edges[t][k]] += face_normals[t];
  if (options.curvature) {
    curvature_fit.compute(points, vertex_pseudo, curvature, vertex_normals);
  } else {
    vertex_normals = vertex_pseudo;
    curvature.assign(n, std::numeric_limits<double>::quiet_NaN());
  }
  box_lo = points.front();
  box_hi = points.front();
  for (const auto& p : points) {
    box_lo = box_lo.cwiseMin(p);
    box_hi = box_hi.cwiseMax(p);
  }
  const double drift = options.rebuild_drift > 0 ? options.rebuild_drift : 1.0;
  const long bin = static_cast<long>(std::floor(c / drift));
  place_trees(rebuild_tree || bin != built_bin, static_cast<double>(bin) * drift);
  built_bin = bin;
}

void ValveLevelSet::Impl::build_trees() {
  std::map<int, int> index;  // LeafletId -> tree
  // One tree per leaflet for a valve's handful of leaflets; a single tree otherwise (each
  // tree holds all points in its own frame, so many trees would cost many copies).
  constexpr size_t most_trees = 8;
  bool has_ids = surface.leaflet_id.size() == surface.closed_points.size();
  if (has_ids) {
    std::vector<int> ids(surface.leaflet_id);
    std::sort(ids.begin(), ids.end());
    has_ids = std::unique(ids.begin(), ids.end()) - ids.begin() <= static_cast<long>(most_trees);
  }
  tree_of_triangle.resize(surface.triangles.size());
  for (size_t t = 0; t < surface.triangles.size(); ++t) {
    const int id = has_ids ? surface.leaflet_id[surface.triangles[t][0]] : 0;
    auto [it, inserted] = index.emplace(id, static_cast<int>(trees.size()));
    if (inserted) trees.emplace_back();
    LeafletTree& lt = trees[it->second];
    tree_of_triangle[t] = {it->second, static_cast<int>(lt.triangles.size())};
    lt.triangles.push_back(static_cast<int>(t));
  }
}

// On a rebuild, each leaflet's frame and tree topology come from the valve at c_topology
// (the bin's opening), so they depend on the bin only; every update refits the boxes to
// the current points in that frame.
void ValveLevelSet::Impl::place_trees(bool rebuild, double c_topology) {
  const bool has_g = surface.opening_field.size() == points.size();
  std::vector<Eigen::Vector3d> at_bin;
  if (rebuild || trees.front().tree.empty()) {
    at_bin.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i)
      at_bin[i] = has_g ? Eigen::Vector3d(surface.closed_points[i] +
                                          c_topology * surface.opening_field[i])
                        : surface.closed_points[i];
  }
  for (LeafletTree& lt : trees) {
    if (!at_bin.empty()) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();  // twice the area-weighted normal
      for (int t : lt.triangles) {
        const auto& tri = surface.triangles[t];
        mean += (at_bin[tri[1]] - at_bin[tri[0]]).cross(at_bin[tri[2]] - at_bin[tri[0]]);
      }
      if (mean.norm() > 0) {
        const Eigen::Vector3d n = mean.normalized();
        const Eigen::Vector3d t1 = n.unitOrthogonal();
        lt.rotation.row(0) = t1;
        lt.rotation.row(1) = n.cross(t1);
        lt.rotation.row(2) = n;
      }
      std::vector<Eigen::Vector3d> rotated_bin(at_bin.size());
      for (size_t i = 0; i < at_bin.size(); ++i) rotated_bin[i] = lt.rotation * at_bin[i];
      std::vector<std::array<int, 3>> local(lt.triangles.size());
      for (size_t k = 0; k < local.size(); ++k) local[k] = surface.triangles[lt.triangles[k]];
      lt.tree.build(rotated_bin, local);
    }
    lt.rotated.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) lt.rotated[i] = lt.rotation * points[i];
    lt.tree.refit(lt.rotated);
  }
}

// The closest triangle over all leaflet trees, in global coordinates and indices.
BvhHit ValveLevelSet::Impl::closest(const Eigen::Vector3d& x, double limit, int hint_triangle) const {
  BvhHit best;
  best.distance_squared = limit;
  const int hint_tree = hint_triangle >= 0 ? tree_of_triangle[hint_triangle].first : -1;
  auto search = [&](int k, const Eigen::Vector3d& local) {
    const LeafletTree& lt = trees[k];
    const int hint = k == hint_tree ? tree_of_triangle[hint_triangle].second : -1;
    BvhHit hit = lt.tree.closest(local, best.distance_squared, hint);
    if (hit.triangle < 0) return;
    hit.triangle = lt.triangles[hit.triangle];
    hit.closest.point = lt.rotation.transpose() * hit.closest.point;
    best = hit;
  };
  if (hint_tree >= 0) search(hint_tree, trees[hint_tree].rotation * x);
  // The other trees nearest box first, so that a far leaflet is pruned at its root.
  constexpr int few = 8;
  const int n = static_cast<int>(trees.size());
  if (n > few) {
    for (int k = 0; k < n; ++k)
      if (k != hint_tree) search(k, trees[k].rotation * x);
    return best;
  }
  std::array<std::pair<double, int>, few> order;
  std::array<Eigen::Vector3d, few> local;
  int m = 0;
  for (int k = 0; k < n; ++k) {
    if (k == hint_tree) continue;
    local[k] = trees[k].rotation * x;
    order[m++] = {trees[k].tree.box_distance_squared(local[k]), k};
  }
  for (int j = 1; j < m; ++j)  // insertion sort of a handful
    for (int i = j; i > 0 && order[i].first < order[i - 1].first; --i) std::swap(order[i], order[i - 1]);
  for (int j = 0; j < m && order[j].first < best.distance_squared; ++j)
    search(order[j].second, local[order[j].second]);
  return best;
}

// The normal whose side decides the sign of phi: the face's inside a face; across an
// interior edge or at an interior vertex the pseudo-normal (sum of the faces', angle-
// weighted at a vertex), which gives the right sign on both sides of a crease; on a
// boundary edge the face's own normal (the free-edge rule: phi changes sign across the
// plane extending the leaflet past its edge).
Eigen::Vector3d ValveLevelSet::Impl::sign_normal(int t, TriangleFeature f) const {
  const auto& tri = surface.triangles[t];
  switch (f) {
    case TriangleFeature::face:
      return face_normals[t];
    case TriangleFeature::edge_ab:
    case TriangleFeature::edge_bc:
    case TriangleFeature::edge_ca: {
      const int e = triangle_edges[t][static_cast<int>(f) - 1];
      return edge_triangle_count[e] == 1 ? face_normals[t] : edge_pseudo[e];
    }
    default:
      return vertex_pseudo[tri[static_cast<int>(f) - 4]];
  }
}

bool ValveLevelSet::Impl::feature_on_boundary(int t, TriangleFeature f) const {
  switch (f) {
    case TriangleFeature::face:
      return false;
    case TriangleFeature::edge_ab:
    case TriangleFeature::edge_bc:
    case TriangleFeature::edge_ca:
      return edge_triangle_count[triangle_edges[t][static_cast<int>(f) - 1]] == 1;
    default:
      return vertex_on_boundary[surface.triangles[t][static_cast<int>(f) - 4]] != 0;
  }
}

BandSample ValveLevelSet::Impl::sample(const Eigen::Vector3d& x, const BvhHit& hit,
                                       double eps) const {
  BandSample s;
  if (hit.triangle < 0) {
    s.phi = std::numeric_limits<double>::infinity();
    return s;
  }
  const int t = hit.triangle;
  const auto& tri = surface.triangles[t];
  const Eigen::Vector3d& w = hit.closest.barycentric;
  const double d = std::sqrt(hit.distance_squared);
  const Eigen::Vector3d side = sign_normal(t, hit.closest.feature);
  s.triangle = t;
  s.closest_point = hit.closest.point;
  s.phi = (x - hit.closest.point).dot(side) >= 0 ? d : -d;
  s.in_band = d <= eps;
  s.on_boundary = feature_on_boundary(t, hit.closest.feature);
  Eigen::Vector3d n = w[0] * vertex_normals[tri[0]] + w[1] * vertex_normals[tri[1]] +
                      w[2] * vertex_normals[tri[2]];
  const double len = n.norm();
  s.normal = len > 0 ? Eigen::Vector3d(n / len) : face_normals[t];
  if (surface.opening_field.size() == surface.closed_points.size())
    s.g = w[0] * surface.opening_field[tri[0]] + w[1] * surface.opening_field[tri[1]] +
          w[2] * surface.opening_field[tri[2]];
  s.curvature = w[0] * curvature[tri[0]] + w[1] * curvature[tri[1]] + w[2] * curvature[tri[2]];
  s.reference_curvature = w[0] * reference_curvature[tri[0]] +
                          w[1] * reference_curvature[tri[1]] +
                          w[2] * reference_curvature[tri[2]];
  int nearest = 0;
  w.maxCoeff(&nearest);
  s.leaflet = surface.leaflet_id.size() == surface.closed_points.size() ? surface.leaflet_id[tri[nearest]] : 0;
  return s;
}

ValveLevelSet::ValveLevelSet(const ValveSurface& surface)
    : ValveLevelSet(surface, ValveLevelSetOptions{}) {}

ValveLevelSet::ValveLevelSet(const ValveSurface& surface, const ValveLevelSetOptions& options) {
  check_valve_surface(surface, false);
  impl_ = std::make_unique<Impl>(surface, options);
  impl_->build_edges();
  impl_->build_trees();
  // The reference curvature H-hat belongs to the closed shape: always fitted, once.
  Impl& m = *impl_;
  const bool wanted = m.options.curvature;
  m.options.curvature = true;
  m.move_to(0.0, true);
  m.reference_curvature = m.curvature;
  m.options.curvature = wanted;
  if (!wanted) {
    m.curvature.assign(m.points.size(), std::numeric_limits<double>::quiet_NaN());
    m.vertex_normals = m.vertex_pseudo;
  }
}

ValveLevelSet::~ValveLevelSet() = default;
ValveLevelSet::ValveLevelSet(ValveLevelSet&&) noexcept = default;
ValveLevelSet& ValveLevelSet::operator=(ValveLevelSet&&) noexcept = default;

void ValveLevelSet::update(double c) {
  if (!std::isfinite(c)) throw NumericalError("valve opening coefficient is not finite");
  impl_->move_to(c, false);
}

double ValveLevelSet::opening() const { return impl_->c; }

std::array<double, 6> ValveLevelSet::bounding_box(double margin) const {
  const Eigen::Vector3d& lo = impl_->box_lo;
  const Eigen::Vector3d& hi = impl_->box_hi;
  return {lo.x() - margin, hi.x() + margin, lo.y() - margin,
          hi.y() + margin, lo.z() - margin, hi.z() + margin};
}

BandSample ValveLevelSet::evaluate(const Eigen::Vector3d& x, double eps) const {
  const BvhHit hit = impl_->closest(x, std::numeric_limits<double>::infinity(), -1);
  return impl_->sample(x, hit, eps);
}

namespace {
// The squared search radius of a band-only query: eps^2 and a hair more, so that a point
// at exactly eps is found.
double band_limit(double eps) { return eps * eps * (1 + 1e-12) + std::numeric_limits<double>::min(); }
}  // namespace

BandSample ValveLevelSet::evaluate_in_band(const Eigen::Vector3d& x, double eps) const {
  const BvhHit hit = impl_->closest(x, band_limit(eps), -1);
  return impl_->sample(x, hit, eps);
}

void ValveLevelSet::evaluate_many(const std::vector<Eigen::Vector3d>& x, double eps,
                                  bool band_only, std::vector<BandSample>& out) const {
  out.resize(x.size());
  const double limit = band_only ? band_limit(eps) : std::numeric_limits<double>::infinity();
  int hint = -1;
  for (size_t i = 0; i < x.size(); ++i) {
    const BvhHit hit = impl_->closest(x[i], limit, hint);
    out[i] = impl_->sample(x[i], hit, eps);
    if (hit.triangle >= 0) hint = hit.triangle;
  }
}

bool ValveLevelSet::near(const Eigen::Vector3d& x, double radius) const {
  for (const auto& lt : impl_->trees)
    if (lt.tree.any_within(lt.rotation * x, radius * radius)) return true;
  return false;
}

const ValveSurface& ValveLevelSet::surface() const { return impl_->surface; }
const std::vector<Eigen::Vector3d>& ValveLevelSet::current_points() const { return impl_->points; }
const std::vector<Eigen::Vector3d>& ValveLevelSet::vertex_normals() const {
  return impl_->vertex_normals;
}
const std::vector<double>& ValveLevelSet::vertex_curvature() const { return impl_->curvature; }
const std::vector<double>& ValveLevelSet::reference_vertex_curvature() const {
  return impl_->reference_curvature;
}
double ValveLevelSet::area() const { return impl_->area; }

double smeared_delta(double phi, double eps) {
  if (!(std::abs(phi) <= eps)) return 0.0;  // also 0 for phi = +-infinity (out of band)
  constexpr double pi = 3.14159265358979323846;
  return (1.0 + std::cos(pi * phi / eps)) / (2.0 * eps);
}

}  // namespace pulmo::valve_geometry
