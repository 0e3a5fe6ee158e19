// TetGen through libtet. TetGen reports failures by throwing an int (TETLIBRARY) but has
// paths that abort or loop on bad input, so by default it runs in a forked child that
// hands its arrays back through a pipe: whatever happens there, this process survives to
// diagnose the surface and name the triangles.
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <map>
#include <unordered_map>

#include <fmt/format.h>
#include <tetgen.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkIntArray.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>

#include "pipeline/face_key.hpp"
#include "pipeline/log.hpp"
#include "pipeline/tags.hpp"
#include "pipeline/units.hpp"
#include "preprocess/tetmesh/tetmesh.hpp"

namespace pulmo::tetmesh {
namespace {

// What TetGen hands back, in plain arrays (so it can cross a pipe).
struct TetgenResult {
  std::vector<double> points;  // 3 per point
  std::vector<int> tets;       // 4 per tetrahedron
  std::vector<int> faces;      // 3 per boundary triangle
  std::vector<int> markers;    // 1 per boundary triangle
};

enum class Outcome { ok, threw, crashed };
struct Run {
  Outcome outcome = Outcome::ok;
  int code = 0;        // TetGen's thrown int, or the signal / exit status of the child
  std::string detail;  // a sentence for the message
};

std::string tetgen_reason(int code) {
  switch (code) {
    case 1: return "out of memory";
    case 2: return "internal error (typically triggered by nearly degenerate or intersecting input)";
    case 3: return "self-intersection detected";
    case 4: return "very small input feature size (triangles far smaller than their neighbours)";
    case 5: return "two very close input facets";
    case 10: return "input error";
    default: return fmt::format("error code {}", code);
  }
}

void fill_tetgenio(const Surface& s, tetgenio& in, bool with_metric) {
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(s.points.size());
  in.pointlist = new REAL[3 * s.points.size()];
  for (size_t i = 0; i < s.points.size(); ++i)
    for (int k = 0; k < 3; ++k) in.pointlist[3 * i + k] = s.points[i][k];
  if (with_metric) {
    in.numberofpointmtrs = 1;
    in.pointmtrlist = new REAL[s.points.size()];
    for (size_t i = 0; i < s.points.size(); ++i) in.pointmtrlist[i] = s.edge_length[i];
  }
  in.numberoffacets = static_cast<int>(s.triangles.size());
  in.facetlist = new tetgenio::facet[s.triangles.size()];
  in.facetmarkerlist = new int[s.triangles.size()];
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    tetgenio::facet& f = in.facetlist[t];
    tetgenio::init(&f);
    f.numberofpolygons = 1;
    f.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&f.polygonlist[0]);
    f.polygonlist[0].numberofvertices = 3;
    f.polygonlist[0].vertexlist = new int[3];
    for (int k = 0; k < 3; ++k) f.polygonlist[0].vertexlist[k] = static_cast<int>(s.triangles[t][k]);
    in.facetmarkerlist[t] = s.tags[t];
  }
}

TetgenResult copy_out(const tetgenio& out) {
  TetgenResult r;
  r.points.assign(out.pointlist, out.pointlist + 3 * out.numberofpoints);
  if (out.numberofcorners == 4 && out.tetrahedronlist)
    r.tets.assign(out.tetrahedronlist, out.tetrahedronlist + 4 * out.numberoftetrahedra);
  if (out.trifacelist) r.faces.assign(out.trifacelist, out.trifacelist + 3 * out.numberoftrifaces);
  if (out.trifacemarkerlist)
    r.markers.assign(out.trifacemarkerlist, out.trifacemarkerlist + out.numberoftrifaces);
  return r;
}

void run_in_process(const std::string& switches, tetgenio& in, TetgenResult& result, Run& run) {
  tetgenio out;
  std::vector<char> sw(switches.begin(), switches.end());
  sw.push_back('\0');
  try {
    tetrahedralize(sw.data(), &in, &out);
    result = copy_out(out);
  } catch (int code) {
    run.outcome = Outcome::threw;
    run.code = code;
    run.detail = tetgen_reason(code);
  } catch (const std::exception& e) {
    run.outcome = Outcome::threw;
    run.code = -1;
    run.detail = e.what();
  }
}

template <class T>
bool write_vector(int fd, const std::vector<T>& v) {
  const uint64_t n = v.size();
  if (::write(fd, &n, sizeof n) != static_cast<ssize_t>(sizeof n)) return false;
  const char* p = reinterpret_cast<const char*>(v.data());
  size_t left = n * sizeof(T);
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w <= 0) return false;
    p += w, left -= static_cast<size_t>(w);
  }
  return true;
}

// How a read from TetGen's process ended.
enum class ReadEnd { done, closed, timed_out };

// Reads `bytes` unless `deadline` passes first (TetGen can also loop for ever, e.g. with
// quality bounds it cannot meet). A poll that times out counts as the deadline passing even
// when the clock says a fraction of a millisecond is left: poll's timeout is whole
// milliseconds, and treating that case as "closed" would wait for a child that never ends.
ReadEnd read_exact(int fd, char* p, size_t bytes, std::chrono::steady_clock::time_point deadline) {
  while (bytes > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return ReadEnd::timed_out;
    pollfd pfd{fd, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(std::min<long long>(left + 1, 1000000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) return ReadEnd::timed_out;
    if (ready < 0) return ReadEnd::closed;
    const ssize_t r = ::read(fd, p, bytes);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return ReadEnd::closed;
    p += r, bytes -= static_cast<size_t>(r);
  }
  return ReadEnd::done;
}

template <class T>
ReadEnd read_vector(int fd, std::vector<T>& v, std::chrono::steady_clock::time_point deadline) {
  uint64_t n = 0;
  const ReadEnd end = read_exact(fd, reinterpret_cast<char*>(&n), sizeof n, deadline);
  if (end != ReadEnd::done) return end;
  v.resize(n);
  return read_exact(fd, reinterpret_cast<char*>(v.data()), n * sizeof(T), deadline);
}

// The child runs TetGen and writes its arrays to the pipe; its exit status says how it
// ended: 0 done, 100 + code for a thrown int, 99 another exception, anything else a crash.
void run_isolated(const std::string& switches, tetgenio& in, TetgenResult& result, Run& run,
                  bool verbose, double timeout_s) {
  int fds[2];
  if (::pipe(fds) != 0) {
    log::warning("cannot open a pipe to TetGen's process ({}): running TetGen in this process",
                 std::strerror(errno));
    return run_in_process(switches, in, result, run);
  }
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid < 0) {
    log::warning("cannot start TetGen's process ({}): running TetGen in this process, without "
                 "tetgen/timeout", std::strerror(errno));
    ::close(fds[0]), ::close(fds[1]);
    return run_in_process(switches, in, result, run);
  }
  if (pid == 0) {
    ::close(fds[0]);
    if (!verbose) {
      const int null_fd = ::open("/dev/null", O_WRONLY);
      if (null_fd >= 0) ::dup2(null_fd, STDOUT_FILENO), ::dup2(null_fd, STDERR_FILENO);
    }
    int status = 0;
    tetgenio out;
    std::vector<char> sw(switches.begin(), switches.end());
    sw.push_back('\0');
    try {
      tetrahedralize(sw.data(), &in, &out);
      const TetgenResult r = copy_out(out);
      const bool ok = write_vector(fds[1], r.points) && write_vector(fds[1], r.tets) &&
                      write_vector(fds[1], r.faces) && write_vector(fds[1], r.markers);
      status = ok ? 0 : 98;
    } catch (int code) {
      status = 100 + std::clamp(code, 0, 100);
    } catch (...) {
      status = 99;
    }
    std::fflush(stdout);
    ::_exit(status);
  }
  ::close(fds[1]);
  TetgenResult r;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(1000 * timeout_s));
  ReadEnd end = read_vector(fds[0], r.points, deadline);
  if (end == ReadEnd::done) end = read_vector(fds[0], r.tets, deadline);
  if (end == ReadEnd::done) end = read_vector(fds[0], r.faces, deadline);
  if (end == ReadEnd::done) end = read_vector(fds[0], r.markers, deadline);
  ::close(fds[0]);
  const bool got = end == ReadEnd::done;
  const bool timed_out = end == ReadEnd::timed_out;
  // Killed also when it closed the pipe without its arrays, so waitpid below can never
  // wait on a process that is still running.
  if (!got) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    run.outcome = Outcome::crashed;
    run.code = -1;
    run.detail = fmt::format("it did not finish within tetgen/timeout = {:g} s; relax "
                             "tetgen/min_dihedral_angle or tetgen/max_radius_edge_ratio", timeout_s);
    return;
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && got) {
    result = std::move(r);
    return;
  }
  run.outcome = Outcome::threw;
  if (WIFEXITED(status) && WEXITSTATUS(status) >= 100) {
    run.code = WEXITSTATUS(status) - 100;
    run.detail = tetgen_reason(run.code);
  } else if (WIFSIGNALED(status)) {
    run.outcome = Outcome::crashed;
    run.code = WTERMSIG(status);
    run.detail = fmt::format("it crashed with signal {}, {}", run.code, strsignal(run.code));
  } else {
    run.outcome = Outcome::crashed;
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.detail = fmt::format("it stopped its process with exit status {}", run.code);
  }
}

Run run_tetgen(const std::string& switches, tetgenio& in, TetgenResult& result, const Options& o) {
  Run run;
  log::verbose("tetgen -{}", switches);
  if (o.isolate_tetgen)
    run_isolated(switches, in, result, run, o.verbose_tetgen, o.timeout_s);
  else
    run_in_process(switches, in, result, run);
  return run;
}

// TetGen's -d: which input triangles it finds intersecting. Returns input triangle ids.
std::vector<long> tetgen_detect_intersections(const Surface& s, const Options& o) {
  tetgenio in;
  fill_tetgenio(s, in, false);
  TetgenResult r;
  Options quiet = o;
  Run run = run_tetgen("pzQMd", in, r, quiet);
  std::vector<long> found;
  if (run.outcome != Outcome::ok || r.faces.empty()) return found;
  std::unordered_map<FaceKey, long, FaceKeyHash> triangle_of;
  for (size_t t = 0; t < s.triangles.size(); ++t)
    triangle_of[face_key(s.triangles[t][0], s.triangles[t][1], s.triangles[t][2])] = static_cast<long>(t);
  const long n_input = static_cast<long>(s.points.size());
  for (size_t f = 0; 3 * f + 2 < r.faces.size(); ++f) {
    const long a = r.faces[3 * f], b = r.faces[3 * f + 1], c = r.faces[3 * f + 2];
    if (a >= n_input || b >= n_input || c >= n_input) continue;
    auto it = triangle_of.find(face_key(a, b, c));
    if (it != triangle_of.end()) found.push_back(s.source_triangle[it->second]);
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  return found;
}

// When TetGen names nothing, the likeliest culprits: the worst-shaped triangles.
std::vector<long> worst_triangles(const Surface& s, size_t how_many) {
  std::vector<std::pair<double, long>> quality;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& a = s.points[s.triangles[t][0]];
    const auto& b = s.points[s.triangles[t][1]];
    const auto& c = s.points[s.triangles[t][2]];
    double e[3][3], l2 = 0;
    for (int k = 0; k < 3; ++k) e[0][k] = b[k] - a[k], e[1][k] = c[k] - a[k], e[2][k] = c[k] - b[k];
    const double cx = e[0][1] * e[1][2] - e[0][2] * e[1][1];
    const double cy = e[0][2] * e[1][0] - e[0][0] * e[1][2];
    const double cz = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    for (auto& v : e) l2 += v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    // 4 sqrt(3) area / sum of squared edges: 1 for equilateral, 0 for degenerate.
    quality.emplace_back(2.0 * std::sqrt(3.0) * std::sqrt(cx * cx + cy * cy + cz * cz) / l2,
                         s.source_triangle[t]);
  }
  std::sort(quality.begin(), quality.end());
  std::vector<long> out;
  for (size_t i = 0; i < quality.size() && i < how_many; ++i) out.push_back(quality[i].second);
  return out;
}

[[noreturn]] void diagnose_failure(const Surface& s, const Options& o, const Run& run,
                                   const std::string& file) {
  std::vector<long> tris = tetgen_detect_intersections(s, o);
  if (!tris.empty())
    throw SurfaceDefectError(
        fmt::format("'{}' cannot be meshed: TetGen failed ({}) and its -d check finds {} "
                    "intersecting triangles (written to the defects file); repair the surface",
                    file, run.detail, tris.size()),
        tris, "self-intersection");
  tris = worst_triangles(s, 20);
  throw SurfaceDefectError(
      fmt::format("'{}' cannot be meshed: TetGen failed ({}); no self-intersection was found, the "
                  "{} worst-shaped triangles are written to the defects file (remesh the surface, "
                  "or relax tetgen/min_dihedral_angle and tetgen/max_radius_edge_ratio)",
                  file, run.detail, tris.size()),
      tris, "tetgen");
}

double signed_volume(const double* a, const double* b, const double* c, const double* d) {
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = d[k] - a[k];
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
}

// Dihedral angles and edge lengths of the tetrahedra, for the report.
void measure_quality(const TetgenResult& r, TetMeshReport& rep) {
  const double pi = std::acos(-1.0);
  rep.min_dihedral_deg = 180, rep.max_dihedral_deg = 0;
  rep.min_edge = 1e300, rep.max_edge = 0;
  double edge_sum = 0;
  long edge_count = 0;
  const int pairs[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  for (size_t t = 0; 4 * t < r.tets.size(); ++t) {
    const double* p[4];
    for (int k = 0; k < 4; ++k) p[k] = &r.points[3 * static_cast<size_t>(r.tets[4 * t + k])];
    for (const auto& e : pairs) {
      double l2 = 0;
      for (int k = 0; k < 3; ++k) l2 += (p[e[0]][k] - p[e[1]][k]) * (p[e[0]][k] - p[e[1]][k]);
      const double l = std::sqrt(l2);
      rep.min_edge = std::min(rep.min_edge, l), rep.max_edge = std::max(rep.max_edge, l);
      edge_sum += l, edge_count++;
      // Dihedral angle at edge (i, j): between the faces' normals seen along the edge.
      int o2[2], n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != e[0] && k != e[1]) o2[n++] = k;
      double ed[3], u[3], w[3];
      for (int k = 0; k < 3; ++k)
        ed[k] = p[e[1]][k] - p[e[0]][k], u[k] = p[o2[0]][k] - p[e[0]][k], w[k] = p[o2[1]][k] - p[e[0]][k];
      auto cross = [](const double* x, const double* y, double* z) {
        z[0] = x[1] * y[2] - x[2] * y[1], z[1] = x[2] * y[0] - x[0] * y[2], z[2] = x[0] * y[1] - x[1] * y[0];
      };
      double n1[3], n2[3];
      cross(ed, u, n1), cross(ed, w, n2);
      const double d = n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2];
      const double m = std::sqrt((n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]) *
                                 (n2[0] * n2[0] + n2[1] * n2[1] + n2[2] * n2[2]));
      const double angle = std::acos(std::clamp(d / m, -1.0, 1.0)) * 180.0 / pi;
      rep.min_dihedral_deg = std::min(rep.min_dihedral_deg, angle);
      rep.max_dihedral_deg = std::max(rep.max_dihedral_deg, angle);
    }
  }
  rep.mean_edge = edge_count ? edge_sum / edge_count : 0;
}

// Builds the grid: tetrahedra first (positive volume), then the boundary triangles
// (outward: the tetrahedron behind each lies on its negative side), both on the points
// the tetrahedra use.
vtkSmartPointer<vtkUnstructuredGrid> build_grid(TetgenResult& r, const Surface& s,
                                                const std::string& file, TetMeshReport& rep) {
  const long n_points = static_cast<long>(r.points.size() / 3);
  const long n_tets = static_cast<long>(r.tets.size() / 4);
  std::vector<long> new_id(static_cast<size_t>(n_points), -1);
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  auto use = [&](int p) {
    if (new_id[p] < 0) {
      new_id[p] = points->InsertNextPoint(&r.points[3 * static_cast<size_t>(p)]);
    }
    return new_id[p];
  };
  auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
  grid->Allocate(n_tets + static_cast<long>(r.markers.size()));
  std::unordered_map<FaceKey, int, FaceKeyHash> opposite;  // boundary face -> vertex behind it
  for (size_t f = 0; f < r.markers.size(); ++f)
    opposite[face_key(r.faces[3 * f], r.faces[3 * f + 1], r.faces[3 * f + 2])] = -1;
  double volume = 0;
  for (long t = 0; t < n_tets; ++t) {
    int* v = &r.tets[4 * static_cast<size_t>(t)];
    const double vol = signed_volume(&r.points[3 * static_cast<size_t>(v[0])], &r.points[3 * static_cast<size_t>(v[1])],
                                     &r.points[3 * static_cast<size_t>(v[2])], &r.points[3 * static_cast<size_t>(v[3])]);
    if (vol < 0) std::swap(v[2], v[3]);
    volume += std::abs(vol);
    vtkIdType ids[4] = {use(v[0]), use(v[1]), use(v[2]), use(v[3])};
    grid->InsertNextCell(VTK_TETRA, 4, ids);
    for (int k = 0; k < 4; ++k) {
      auto it = opposite.find(face_key(v[(k + 1) % 4], v[(k + 2) % 4], v[(k + 3) % 4]));
      if (it != opposite.end()) it->second = v[k];
    }
  }
  std::vector<int> tags(static_cast<size_t>(n_tets), tag_volume);
  long untagged = 0, orphan = 0;
  for (size_t f = 0; f < r.markers.size(); ++f) {
    int* v = &r.faces[3 * f];
    const int behind = opposite.at(face_key(v[0], v[1], v[2]));
    if (behind < 0) {
      orphan++;
      continue;
    }
    if (r.markers[f] < tag_wall) untagged++;
    const double vol = signed_volume(&r.points[3 * static_cast<size_t>(v[0])], &r.points[3 * static_cast<size_t>(v[1])],
                                     &r.points[3 * static_cast<size_t>(v[2])], &r.points[3 * static_cast<size_t>(behind)]);
    if (vol > 0) std::swap(v[1], v[2]);
    vtkIdType ids[3] = {use(v[0]), use(v[1]), use(v[2])};
    grid->InsertNextCell(VTK_TRIANGLE, 3, ids);
    tags.push_back(r.markers[f]);
  }
  require_internal(orphan == 0, fmt::format("'{}': TetGen returned {} boundary triangles that bound no "
                                            "tetrahedron", file, orphan));
  if (untagged > 0)
    throw InputError(fmt::format("'{}': TetGen returned {} boundary triangles without a tag: the "
                                 "surface has facets inside the volume or was not closed", file, untagged));
  grid->SetPoints(points);
  set_cell_tags(grid, tags);
  set_boundary_names(grid, s.names);
  set_length_unit(grid, "m");
  rep.points = points->GetNumberOfPoints();
  rep.tetrahedra = n_tets;
  rep.boundary_triangles = static_cast<long>(tags.size()) - n_tets;
  rep.volume = volume;
  return grid;
}

}  // namespace

std::string tetgen_switches(const Options& o) {
  // p: piecewise linear complex; z: ids from 0; Q: quiet; M: keep coplanar input facets
  // as they are (caps are planar, their triangles stay the surface mesher's).
  std::string s = "pzQM";
  if (o.preserve_boundary) s += "Y";
  s += fmt::format("q{:g}/{:g}", o.max_radius_edge_ratio, o.min_dihedral_deg);
  if (o.max_volume > 0) s += fmt::format("a{:.10g}", o.max_volume);
  if (o.size_from_surface) s += "m";
  return s;
}

TetMesh generate_tet_mesh(const Surface& s, const Options& o, const std::string& file) {
  const auto start = std::chrono::steady_clock::now();
  if (o.tetgen_detection) {
    const auto tris = tetgen_detect_intersections(s, o);
    if (!tris.empty())
      throw SurfaceDefectError(fmt::format("'{}' intersects itself: TetGen's -d check finds {} "
                                           "intersecting triangles; repair the surface", file, tris.size()),
                               tris, "self-intersection");
  }
  tetgenio in;
  fill_tetgenio(s, in, o.size_from_surface);
  TetMesh mesh;
  mesh.report.switches = tetgen_switches(o);
  TetgenResult result;
  log::info("TetGen -{} on {} triangles ...", mesh.report.switches, s.triangles.size());
  const Run run = run_tetgen(mesh.report.switches, in, result, o);
  if (run.outcome != Outcome::ok) diagnose_failure(s, o, run, file);
  if (result.tets.empty()) {
    Run empty;
    empty.detail = "no tetrahedra came out";
    diagnose_failure(s, o, empty, file);
  }
  mesh.grid = build_grid(result, s, file, mesh.report);
  measure_quality(result, mesh.report);
  mesh.report.surface_volume = s.enclosed_volume;
  if (o.preserve_boundary && mesh.report.boundary_triangles != static_cast<long>(s.triangles.size()))
    log::warning("TetGen returned {} boundary triangles for {} input triangles",
                 mesh.report.boundary_triangles, s.triangles.size());
  mesh.report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return mesh;
}

vtkSmartPointer<vtkPolyData> defect_surface(vtkPolyData* input, const std::vector<long>& triangles) {
  auto out = vtkSmartPointer<vtkPolyData>::New();
  out->SetPoints(input->GetPoints());
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto ids = vtkSmartPointer<vtkIdList>::New();
  auto source = vtkSmartPointer<vtkIntArray>::New();
  source->SetName("InputTriangleId");
  for (long t : triangles) {
    if (t < 0 || t >= input->GetNumberOfCells()) continue;
    input->GetCellPoints(t, ids);
    polys->InsertNextCell(ids);
    source->InsertNextValue(static_cast<int>(t));
  }
  out->SetPolys(polys);
  out->GetCellData()->AddArray(source);
  set_length_unit(out, "m");  // the stage scaled the input to metres before meshing
  return out;
}

}  // namespace pulmo::tetmesh
