// fsi-kernel-bench: CPU time per call of the reference VMS element kernel, of the optimised
// one, and of the optimised one from a cell geometry computed beforehand (as the assembly
// keeps it; solver/fsi/kernels), for bench.sh's before/after table. Not a test.
// Usage: fsi-kernel-bench [CALLS]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "solver/fsi/kernels/vms_element.hpp"

namespace {
double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace pulmo::fsi;
  using namespace pulmo::fsi::kernels;
  const int calls = argc > 1 ? std::atoi(argv[1]) : 50000;
  std::array<Vec3, 8> x, u;
  for (int a = 0; a < 8; ++a) {
    x[a] = 1e-3 * hex_corner(a) + 1e-4 * Vec3(std::sin(a), std::cos(a), 0.0);
    u[a] = Vec3(0.1 * a, 0.2, 0.3);
  }
  FluidCoefficients k;
  ElementSystem es;
  const CellGeometry geometry = cell_geometry(x);
  double check = 0, us[3] = {1e300, 1e300, 1e300};
  for (int repeat = 0; repeat < 3; ++repeat)
    for (int v = 0; v < 3; ++v) {
      const double t0 = cpu_seconds();
      for (int i = 0; i < calls; ++i) {
        u[0][0] = 1e-6 * i;
        if (v == 0) assemble_vms_element_reference(x, u, k, nullptr, es);
        else if (v == 1) assemble_vms_element(x, u, k, nullptr, es);
        else assemble_vms_element(geometry, u, k, nullptr, es);
        check += es.matrix[i % 1024];
      }
      us[v] = std::min(us[v], 1e6 * (cpu_seconds() - t0) / calls);
    }
  std::printf("{\"reference_us\": %.3f, \"optimised_us\": %.3f, \"cached_geometry_us\": %.3f, \"check\": %.6g}\n",
              us[0], us[1], us[2], check);
  return 0;
}
