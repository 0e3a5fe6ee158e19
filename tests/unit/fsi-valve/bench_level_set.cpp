// Timing of the valve level set (not a test: no timing assertions in tests). Prints the
// cost of ValveLevelSet::update and of evaluating a band of points, for a valve of about
// 3000 triangles, as pulmo-fsi uses them once per time step.
//   build-dir/bin/bench-fsi-valve-level-set
#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>

#include "pipeline/valve/valve_geometry.hpp"
#include "test_meshes.hpp"

using namespace pulmo::valve_geometry;
namespace t = pulmo::valve_geometry::test;
using clock_type = std::chrono::steady_clock;

namespace {

double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// CPU time of this thread per call: on a machine shared with other jobs the wall time
// also counts the time the thread waited for a core. Both are printed at the end.
double wall_total = 0, cpu_total = 0;
template <class F>
double seconds_per_call(F f, int repeats) {
  f();  // warm-up
  const auto start = clock_type::now();
  const double cpu_start = thread_cpu_seconds();
  for (int i = 0; i < repeats; ++i) f();
  const double cpu = thread_cpu_seconds() - cpu_start;
  wall_total += std::chrono::duration<double>(clock_type::now() - start).count();
  cpu_total += cpu;
  return cpu / repeats;
}

}  // namespace

int main() {
  const double radius = 0.012, eps = 1e-3, cell = 0.8e-3;
  const auto surface = t::three_leaflets(radius, 22, 22, 5e-4);
  std::printf("valve: %zu triangles, %zu points; eps = %.1f mm\n", surface.triangles.size(),
              surface.closed_points.size(), 1e3 * eps);
  ValveLevelSet ls(surface);
  ValveLevelSetOptions no_curvature;
  no_curvature.curvature = false;
  ValveLevelSet ls_plain(surface, no_curvature);

  double c = 0;
  const double t_update = seconds_per_call([&] { ls.update(c += 1e-4); }, 200);
  c = 0;
  const double t_update_plain = seconds_per_call([&] { ls_plain.update(c += 1e-4); }, 200);
  ValveLevelSetOptions always_rebuild;
  always_rebuild.rebuild_drift = -1;
  ValveLevelSet ls_rebuild(surface, always_rebuild);
  c = 0;
  const double t_update_rebuild = seconds_per_call([&] { ls_rebuild.update(c += 1e-4); }, 200);
  std::printf("update(c): %.3f ms (refit + normals + curvature), %.3f ms without curvature, "
              "%.3f ms with a full tree rebuild\n",
              1e3 * t_update, 1e3 * t_update_plain, 1e3 * t_update_rebuild);

  for (double opening : {0.0, 0.5, 1.0}) {
    ls.update(opening);
    // Quadrature points (2x2x2 Gauss) of the hexahedra of side `cell` that cover the box
    // of the valve grown by eps, cell by cell as an assembly loop visits them.
    const auto box = ls.bounding_box(eps);
    std::vector<Eigen::Vector3d> all;
    const double g = 0.5 / std::sqrt(3.0);
    for (double z = box[4]; z < box[5]; z += cell)
      for (double y = box[2]; y < box[3]; y += cell)
        for (double x = box[0]; x < box[1]; x += cell)
          for (int q = 0; q < 8; ++q)
            all.emplace_back(x + cell * (0.5 + ((q & 1) ? g : -g)), y + cell * (0.5 + ((q & 2) ? g : -g)),
                             z + cell * (0.5 + ((q & 4) ? g : -g)));
    std::vector<BandSample> out;
    ls.evaluate_many(all, eps, true, out);  // also sizes `out` for the per-cell loop
    std::vector<Eigen::Vector3d> band;
    for (size_t i = 0; i < all.size(); ++i)
      if (out[i].in_band) band.push_back(all[i]);
    // A band of 20000 points (the brief's typical size), repeated from the real band.
    std::vector<Eigen::Vector3d> band20k;
    for (size_t i = 0; band20k.size() < 20000; ++i) band20k.push_back(band[i % band.size()]);

    const double t_box_many = seconds_per_call([&] { ls.evaluate_many(all, eps, true, out); }, 5);
    // The cell test first: a cell whose centre is farther than eps + half-diagonal from the
    // surface has no quadrature point in the band.
    const double half_diagonal = 0.5 * std::sqrt(3.0) * cell;
    size_t kept = 0;
    const double t_box_cells = seconds_per_call([&] {
      kept = 0;
      for (size_t k = 0; k < all.size(); k += 8) {
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        for (int q = 0; q < 8; ++q) centre += all[k + q] / 8;
        if (!ls.near(centre, eps + half_diagonal)) continue;
        for (int q = 0; q < 8; ++q) out[kept++] = ls.evaluate_in_band(all[k + q], eps);
      }
    }, 5);
    const double t_box_each = seconds_per_call([&] {
      for (const auto& x : all) out.resize(1), out[0] = ls.evaluate(x, eps);
    }, 3);
    const double t_band_many = seconds_per_call([&] { ls.evaluate_many(band20k, eps, true, out); }, 10);
    const double t_band_full = seconds_per_call([&] { ls.evaluate_many(band20k, eps, false, out); }, 10);
    const double t_band_each = seconds_per_call([&] {
      for (const auto& x : band20k) out.resize(1), out[0] = ls.evaluate(x, eps);
    }, 5);
    std::printf("c = %.1f: box of %zu quadrature points (%zu in band): evaluate_many(band only) %.2f ms, "
                "evaluate one by one %.2f ms, near() per cell then evaluate_in_band %.2f ms "
                "(%zu points evaluated)\n",
                opening, all.size(), band.size(), 1e3 * t_box_many, 1e3 * t_box_each,
                1e3 * t_box_cells, kept);
    std::printf("         20000 band points: evaluate_many(band only) %.2f ms, evaluate_many(full) "
                "%.2f ms, evaluate one by one %.2f ms (%.2f us/point)\n",
                1e3 * t_band_many, 1e3 * t_band_full, 1e3 * t_band_each, 1e6 * t_band_each / 20000);
  }
  std::printf("(times are thread CPU time; wall time was %.2f x the CPU time on this machine)\n",
              wall_total / cpu_total);
  return 0;
}
