#include "preprocess/valve-place/surface_tools.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <limits>
#include <queue>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellLocator.h>
#include <vtkCutter.h>
#include <vtkGenericCell.h>
#include <vtkIdList.h>
#include <vtkImplicitPolyDataDistance.h>
#include <vtkNew.h>
#include <vtkPlane.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataNormals.h>
#include <vtkStripper.h>

#include "pipeline/errors.hpp"
#include "pipeline/tags.hpp"

namespace pulmo::valve {

std::vector<Triangle> triangles_of(vtkPolyData* s) {
  std::vector<Triangle> tris;
  vtkCellArray* polys = s->GetPolys();
  if (!polys) return tris;
  vtkNew<vtkIdList> ids;
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k)
      tris.push_back({ids->GetId(0), ids->GetId(k), ids->GetId(k + 1)});
  }
  return tris;
}

SurfaceGraph build_graph(vtkPolyData* surface) {
  SurfaceGraph g;
  g.neighbours.resize(size_t(surface->GetNumberOfPoints()));
  for (const auto& t : triangles_of(surface))
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (a != b) g.neighbours[size_t(t[a])].push_back(int(t[b]));
  for (auto& n : g.neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return g;
}

Points points_of(vtkPolyData* surface) {
  Points p(size_t(surface->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < surface->GetNumberOfPoints(); ++i) surface->GetPoint(i, p[size_t(i)].data());
  return p;
}

void set_points(vtkPolyData* surface, const Points& p) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(vtkIdType(p.size()));
  for (size_t i = 0; i < p.size(); ++i) pts->SetPoint(vtkIdType(i), p[i].data());
  surface->SetPoints(pts);
}

Points smooth_field(const SurfaceGraph& graph, const Points& field, const std::vector<char>& pinned,
                    int iterations, double relaxation) {
  require_internal(field.size() == graph.size() && pinned.size() == graph.size(),
                   "smooth_field: field, graph and pin mask differ in size");
  Points current = field, next = field;
  for (int it = 0; it < iterations; ++it) {
    for (size_t i = 0; i < graph.size(); ++i) {
      const auto& nb = graph.neighbours[i];
      if (pinned[i] || nb.empty()) {
        next[i] = current[i];
        continue;
      }
      Vec3 mean = Vec3::Zero();
      for (int j : nb) mean += current[size_t(j)];
      mean /= double(nb.size());
      next[i] = current[i] + relaxation * (mean - current[i]);
    }
    std::swap(current, next);
  }
  return current;
}

std::vector<double> graph_distance(const SurfaceGraph& graph, const Points& x,
                                   const std::vector<char>& sources, std::vector<int>* nearest) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d(graph.size(), inf);
  std::vector<int> from(graph.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (size_t i = 0; i < graph.size(); ++i)
    if (sources[i]) {
      d[i] = 0;
      from[i] = int(i);
      queue.push({0.0, int(i)});
    }
  while (!queue.empty()) {
    const auto [di, i] = queue.top();
    queue.pop();
    if (di > d[size_t(i)]) continue;
    for (int j : graph.neighbours[size_t(i)]) {
      const double dj = di + (x[size_t(i)] - x[size_t(j)]).norm();
      if (dj < d[size_t(j)]) {
        d[size_t(j)] = dj;
        from[size_t(j)] = from[size_t(i)];
        queue.push({dj, j});
      }
    }
  }
  if (nearest) *nearest = std::move(from);
  return d;
}

std::vector<std::pair<vtkIdType, vtkIdType>> boundary_edges(vtkPolyData* surface) {
  std::map<std::pair<vtkIdType, vtkIdType>, int> edge_count;
  for (const auto& t : triangles_of(surface))
    for (int a = 0; a < 3; ++a) {
      vtkIdType i = t[size_t(a)], j = t[size_t((a + 1) % 3)];
      if (i > j) std::swap(i, j);
      ++edge_count[{i, j}];
    }
  std::vector<std::pair<vtkIdType, vtkIdType>> edges;
  for (const auto& [e, count] : edge_count)
    if (count == 1) edges.push_back(e);
  return edges;
}

std::vector<char> boundary_points(vtkPolyData* surface) {
  std::vector<char> on(size_t(surface->GetNumberOfPoints()), 0);
  for (const auto& [i, j] : boundary_edges(surface)) on[size_t(i)] = on[size_t(j)] = 1;
  return on;
}

std::vector<int> connected_components(const SurfaceGraph& graph, int* count) {
  std::vector<int> label(graph.size(), -1);
  int next = 0;
  for (size_t seed = 0; seed < graph.size(); ++seed) {
    if (label[seed] >= 0) continue;
    std::vector<int> stack{int(seed)};
    label[seed] = next;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int j : graph.neighbours[size_t(i)])
        if (label[size_t(j)] < 0) {
          label[size_t(j)] = next;
          stack.push_back(j);
        }
    }
    ++next;
  }
  if (count) *count = next;
  return label;
}

Points point_normals(vtkPolyData* surface) {
  const Points x = points_of(surface);
  Points n(x.size(), Vec3::Zero());
  for (const auto& t : triangles_of(surface)) {
    const Vec3 a = x[size_t(t[0])], b = x[size_t(t[1])], c = x[size_t(t[2])];
    const Vec3 area_normal = 0.5 * (b - a).cross(c - a);  // length = area
    for (auto i : t) n[size_t(i)] += area_normal;
  }
  for (auto& v : n) {
    const double len = v.norm();
    if (len > 0) v /= len;
  }
  return n;
}

std::vector<int> folded_triangles(const std::vector<Triangle>& triangles, const Points& x) {
  std::vector<Vec3> winding(triangles.size());
  Points n(x.size(), Vec3::Zero());
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Triangle& tri = triangles[t];
    const Vec3& a = x[size_t(tri[0])];
    winding[t] = (x[size_t(tri[1])] - a).cross(x[size_t(tri[2])] - a);  // twice the area
    for (auto i : tri) n[size_t(i)] += winding[t];
  }
  for (auto& v : n) {
    const double len = v.norm();
    if (len > 0) v /= len;
  }
  std::vector<int> folded;
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Triangle& tri = triangles[t];
    const Vec3 given = n[size_t(tri[0])] + n[size_t(tri[1])] + n[size_t(tri[2])];
    if (winding[t].dot(given) < 0) folded.push_back(int(t));
  }
  return folded;
}

namespace {
Vec3 tagged_centre(vtkPolyData* s, const std::vector<int>& tags, int tag, double* area_out) {
  Vec3 sum = Vec3::Zero();
  double area = 0;
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < s->GetNumberOfCells(); ++c) {
    if (tags[size_t(c)] != tag) continue;
    s->GetCellPoints(c, ids);
    Vec3 p0, pk, pk1;
    s->GetPoint(ids->GetId(0), p0.data());
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k) {
      s->GetPoint(ids->GetId(k), pk.data());
      s->GetPoint(ids->GetId(k + 1), pk1.data());
      const double a = 0.5 * (pk - p0).cross(pk1 - p0).norm();
      sum += a * (p0 + pk + pk1) / 3.0;
      area += a;
    }
  }
  if (area_out) *area_out = area;
  return area > 0 ? Vec3(sum / area) : Vec3(Vec3::Zero());
}
}  // namespace

Lumen::Lumen(vtkPolyData* capped, const std::string& file) {
  const std::vector<int> tags = read_cell_tags(capped, file);
  wall_ = vtkSmartPointer<vtkPolyData>::New();
  wall_->SetPoints(capped->GetPoints());
  vtkNew<vtkCellArray> polys;
  vtkNew<vtkIdList> ids;
  int max_tag = 0;
  bool has_inlet = false;
  for (vtkIdType c = 0; c < capped->GetNumberOfCells(); ++c) {
    max_tag = std::max(max_tag, tags[size_t(c)]);
    has_inlet |= tags[size_t(c)] == tag_inlet;
    if (tags[size_t(c)] != tag_wall) continue;
    capped->GetCellPoints(c, ids);
    polys->InsertNextCell(ids);
  }
  wall_->SetPolys(polys);
  require_input(wall_->GetNumberOfCells() > 0,
                fmt::format("'{}' has no wall cells (CellEntityIds {})", file, tag_wall));
  require_input(has_inlet && max_tag >= tag_first_outlet,
                fmt::format("'{}' needs an inlet (CellEntityIds {}) and an outlet ({}+) to tell "
                            "downstream from upstream", file, tag_inlet, tag_first_outlet));
  wall_locator_ = vtkSmartPointer<vtkCellLocator>::New();
  wall_locator_->SetDataSet(wall_);
  wall_locator_->BuildLocator();

  inlet_centre_ = tagged_centre(capped, tags, tag_inlet, nullptr);
  int outlets = 0;
  for (int t = tag_first_outlet; t <= max_tag; ++t) {
    double area = 0;
    const Vec3 c = tagged_centre(capped, tags, t, &area);
    if (area > 0) {
      outlets_centre_ += c;
      ++outlets;
    }
  }
  outlets_centre_ /= double(std::max(outlets, 1));

  // Consistent outward orientation so the implicit distance is negative inside.
  vtkNew<vtkPolyDataNormals> orient;
  orient->SetInputData(capped);
  orient->ConsistencyOn();
  orient->AutoOrientNormalsOn();
  orient->SplittingOff();
  orient->ComputeCellNormalsOn();
  orient->ComputePointNormalsOff();
  orient->Update();
  closed_ = orient->GetOutput();
  distance_ = vtkSmartPointer<vtkImplicitPolyDataDistance>::New();
  distance_->SetInput(closed_);
}

Vec3 Lumen::closest_wall_point(const Vec3& x, double* distance) const {
  double closest[3], d2 = 0;
  vtkIdType cell = -1;
  int sub = 0;
  vtkNew<vtkGenericCell> scratch;
  wall_locator_->FindClosestPoint(x.data(), closest, scratch, cell, sub, d2);
  if (distance) *distance = std::sqrt(d2);
  return Vec3(closest[0], closest[1], closest[2]);
}

double Lumen::signed_distance(const Vec3& x) const {
  double p[3] = {x.x(), x.y(), x.z()};
  return distance_->EvaluateFunction(p);
}

Vec3 Lumen::outward_normal(const Vec3& x) const {
  double p[3] = {x.x(), x.y(), x.z()}, g[3];
  distance_->EvaluateGradient(p, g);
  Vec3 n(g[0], g[1], g[2]);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : n;
}

bool Lumen::first_wall_crossing(const Vec3& from, const Vec3& to, Vec3* hit) const {
  double a[3] = {from.x(), from.y(), from.z()}, b[3] = {to.x(), to.y(), to.z()};
  double t = 0, x[3], pcoords[3];
  int sub = 0;
  vtkIdType cell = -1;
  vtkNew<vtkGenericCell> scratch;
  // vtkCellLocator returns the intersection nearest to `from`.
  if (!wall_locator_->IntersectWithLine(a, b, 0.0, t, x, pcoords, sub, cell, scratch)) return false;
  if (hit) *hit = Vec3(x[0], x[1], x[2]);
  return true;
}

namespace {
// Winding number of a closed loop around `centre` in the plane basis (e1, e2).
int winding_number(const Points& loop, const Vec3& centre, const Vec3& e1, const Vec3& e2) {
  double total = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Vec3 a = loop[i] - centre, b = loop[(i + 1) % loop.size()] - centre;
    const double aa = std::atan2(a.dot(e2), a.dot(e1)), bb = std::atan2(b.dot(e2), b.dot(e1));
    total += std::remainder(bb - aa, 2 * M_PI);
  }
  return int(std::lround(total / (2 * M_PI)));
}
}  // namespace

Points cross_section_loop(vtkPolyData* wall, const Plane& plane, const std::string& file) {
  vtkNew<vtkPlane> cut_plane;
  cut_plane->SetOrigin(plane.point.data());
  cut_plane->SetNormal(plane.normal.data());
  vtkNew<vtkCutter> cutter;
  cutter->SetInputData(wall);
  cutter->SetCutFunction(cut_plane);
  vtkNew<vtkStripper> stripper;
  stripper->SetInputConnection(cutter->GetOutputPort());
  stripper->JoinContiguousSegmentsOn();
  stripper->Update();
  vtkPolyData* lines = stripper->GetOutput();
  require_input(lines->GetNumberOfLines() > 0,
                fmt::format("'{}': the ring plane (point {:.4g} {:.4g} {:.4g} m) misses the artery wall",
                            file, plane.point.x(), plane.point.y(), plane.point.z()));
  Vec3 e1, e2;
  plane_basis(plane.normal, e1, e2);
  Points best;
  double best_distance = std::numeric_limits<double>::infinity();
  vtkNew<vtkIdList> ids;
  vtkCellArray* cells = lines->GetLines();
  cells->InitTraversal();
  while (cells->GetNextCell(ids)) {
    Points loop;
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) {
      Vec3 p;
      lines->GetPoint(ids->GetId(k), p.data());
      loop.push_back(p);
    }
    if (loop.size() > 1 && (loop.front() - loop.back()).norm() == 0) loop.pop_back();
    if (loop.size() < 3 || winding_number(loop, plane.point, e1, e2) == 0) continue;
    double mean = 0;
    for (const auto& p : loop) mean += (p - plane.point).norm();
    mean /= double(loop.size());
    if (mean < best_distance) {
      best_distance = mean;
      best = loop;
    }
  }
  require_input(!best.empty(),
                fmt::format("'{}': no closed wall cross-section at the ring plane surrounds the ring "
                            "point ({:.4g} {:.4g} {:.4g} m): the plane misses the artery", file,
                            plane.point.x(), plane.point.y(), plane.point.z()));
  return best;
}

double loop_area(const Points& loop, const Vec3& normal) {
  Vec3 sum = Vec3::Zero();
  for (size_t i = 0; i < loop.size(); ++i) sum += loop[i].cross(loop[(i + 1) % loop.size()]);
  return 0.5 * std::abs(sum.dot(normal.normalized()));
}

Vec3 loop_centroid(const Points& loop) {
  const Vec3 o = centroid(loop);
  Vec3 sum = Vec3::Zero();
  double area = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Vec3& a = loop[i];
    const Vec3& b = loop[(i + 1) % loop.size()];
    const double t = 0.5 * (a - o).cross(b - o).norm();
    sum += t * (o + a + b) / 3.0;
    area += t;
  }
  return area > 0 ? Vec3(sum / area) : o;
}

Points resample_loop(const Points& loop, int n) {
  std::vector<double> s(loop.size() + 1, 0.0);
  for (size_t i = 0; i < loop.size(); ++i) s[i + 1] = s[i] + (loop[(i + 1) % loop.size()] - loop[i]).norm();
  const double total = s.back();
  Points out;
  size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double target = total * k / n;
    while (seg + 1 < loop.size() && s[seg + 1] < target) ++seg;
    const double len = s[seg + 1] - s[seg];
    const double f = len > 0 ? (target - s[seg]) / len : 0.0;
    out.push_back(loop[seg] + f * (loop[(seg + 1) % loop.size()] - loop[seg]));
  }
  return out;
}

}  // namespace pulmo::valve
