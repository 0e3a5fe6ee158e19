#include "preprocess/landmarks/centreline.hpp"

#include <chrono>
#include <limits>
#include <map>
#include <queue>
#include <string>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mean_curvature_flow_skeletonization.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/boost/graph/helpers.h>
#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPolyData.h>

#include "pipeline/errors.hpp"
#include "pipeline/log.hpp"

namespace pulmo::landmarks {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Skeletonization = CGAL::Mean_curvature_flow_skeletonization<Mesh>;
namespace SMS = CGAL::Surface_mesh_simplification;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Skeleton mcf_skeleton(vtkPolyData* closed, long max_triangles, const std::string& file) {
  Skeleton out;
  // The flow's own lengths are relative to the bounding box, but its Delaunay poles and
  // edge-collapse thresholds are happier in millimetres than in metres: scale up by the
  // box size, and back at the end.
  double b[6];
  closed->GetBounds(b);
  const double diagonal = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
                                    (b[5] - b[4]) * (b[5] - b[4]));
  require_input(diagonal > 0, file + ": the surface is empty");
  const double scale = 100.0 / diagonal;
  const Vec3 origin(b[0], b[2], b[4]);

  Mesh mesh;
  std::vector<Mesh::Vertex_index> v(size_t(closed->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < closed->GetNumberOfPoints(); ++i) {
    double p[3];
    closed->GetPoint(i, p);
    v[size_t(i)] = mesh.add_vertex(
        Kernel::Point_3((p[0] - origin.x()) * scale, (p[1] - origin.y()) * scale, (p[2] - origin.z()) * scale));
  }
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkCellArray* polys = closed->GetPolys();
  polys->InitTraversal();
  long faces = 0, refused = 0;
  while (polys->GetNextCell(ids))
    for (vtkIdType k = 1; k + 1 < ids->GetNumberOfIds(); ++k) {
      ++faces;
      if (mesh.add_face(v[size_t(ids->GetId(0))], v[size_t(ids->GetId(k))], v[size_t(ids->GetId(k + 1))]) ==
          Mesh::null_face())
        ++refused;
    }
  out.input_triangles = faces;
  require_input(refused == 0 && CGAL::is_closed(mesh),
                fmt::format("{}: the surface is not a closed, consistently oriented manifold ({} of {} triangles "
                            "refused, closed: {}), which the centreline (mean curvature flow) needs: give the "
                            "capped surface that pulmo-surface writes",
                            file, refused, faces, CGAL::is_closed(mesh) ? "yes" : "no"));
  // Unreferenced points (e.g. a point no triangle uses) would stay isolated in the flow.
  for (auto vi : mesh.vertices())
    if (mesh.is_isolated(vi)) mesh.remove_vertex(vi);
  mesh.collect_garbage();

  auto t0 = std::chrono::steady_clock::now();
  if (max_triangles > 0 && long(mesh.number_of_faces()) > max_triangles) {
    // A closed triangle mesh has 3/2 edges per face.
    SMS::Count_stop_predicate<Mesh> stop(size_t(1.5 * double(max_triangles)));
    // Shortest edge first, collapsed to its midpoint: much cheaper than Lindstrom-Turk, and the
    // flow only needs the shape at the scale of the vessel radius.
    SMS::edge_collapse(mesh, stop,
                       CGAL::parameters::get_cost(SMS::Edge_length_cost<Mesh>())
                           .get_placement(SMS::Midpoint_placement<Mesh>()));
    mesh.collect_garbage();
  }
  out.triangles_used = long(mesh.number_of_faces());
  out.decimation_s = seconds_since(t0);
  log::verbose("centreline: {} triangles decimated to {} in {:.2f} s", faces, out.triangles_used, out.decimation_s);

  t0 = std::chrono::steady_clock::now();
  Skeletonization::Skeleton skeleton;
  try {
    Skeletonization mcs(mesh);
    mcs(skeleton);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: the mean curvature flow skeletonization failed ({})", file, e.what()));
  }
  out.skeleton_s = seconds_since(t0);
  const size_t n = boost::num_vertices(skeleton);
  require_input(n >= 2, file + ": the mean curvature flow gave an empty skeleton");
  out.nodes.resize(n);
  out.adjacent.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& p = skeleton[i].point;
    out.nodes[i] = origin + Vec3(p.x(), p.y(), p.z()) / scale;
  }
  for (auto [e, end] = boost::edges(skeleton); e != end; ++e) {
    const int a = int(boost::source(*e, skeleton)), c = int(boost::target(*e, skeleton));
    out.adjacent[size_t(a)].push_back(c);
    out.adjacent[size_t(c)].push_back(a);
  }
  log::verbose("centreline: skeleton of {} nodes in {:.2f} s", n, out.skeleton_s);
  return out;
}

int nearest_node(const Skeleton& s, const Vec3& p) {
  int best = 0;
  double d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < s.nodes.size(); ++i)
    if ((s.nodes[i] - p).squaredNorm() < d) d = (s.nodes[i] - p).squaredNorm(), best = int(i);
  return best;
}

namespace {
std::vector<double> dijkstra(const Skeleton& s, int from, std::vector<int>& previous) {
  std::vector<double> dist(s.nodes.size(), std::numeric_limits<double>::infinity());
  previous.assign(s.nodes.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[size_t(from)] = 0;
  queue.push({0, from});
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[size_t(i)]) continue;
    for (int j : s.adjacent[size_t(i)]) {
      const double nd = d + (s.nodes[size_t(i)] - s.nodes[size_t(j)]).norm();
      if (nd < dist[size_t(j)]) dist[size_t(j)] = nd, previous[size_t(j)] = i, queue.push({nd, j});
    }
  }
  return dist;
}
}  // namespace

std::vector<int> skeleton_path(const Skeleton& s, int from, int to) {
  std::vector<int> previous;
  const auto dist = dijkstra(s, from, previous);
  if (!std::isfinite(dist[size_t(to)])) return {};
  std::vector<int> path;
  for (int i = to; i >= 0; i = previous[size_t(i)]) path.push_back(i);
  std::reverse(path.begin(), path.end());
  return path;
}

int farthest_node(const Skeleton& s, int from) {
  std::vector<int> previous;
  const auto dist = dijkstra(s, from, previous);
  int best = from;
  for (size_t i = 0; i < dist.size(); ++i)
    if (std::isfinite(dist[i]) && dist[i] > dist[size_t(best)]) best = int(i);
  return best;
}

}  // namespace pulmo::landmarks
